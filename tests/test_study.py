"""Tests of sandsim.study (grid values, stable chunks, collection, checks) and sandsim.plots.

The collection and plotting tests use small synthetic datasets with the layout
of ``sandsim.run_slug`` and of the ``sandsim.run_charge`` contract (coords
``time`` and ``standoff``; ``p_s``, ``p_d`` per gauge; fronts; bare-only
``p_so_peak``, ``i_so``, ``t_so_arrival``), so they check the bookkeeping, not
the physics. One test runs the real ``run_slug`` on a coarse mesh.
"""

import math

import numpy as np
import pytest
import xarray as xr

import sandsim
from sandsim import plots, study
from sandsim.io import write_netcdf

# ---------------------------------------------------------------------------
# synthetic datasets
# ---------------------------------------------------------------------------


def fake_slug(rho_init, e, v0, n_time=None, n_snap=5, n_el=8, profiles=True):
    """A dataset shaped like sandsim.run_slug's: a rectangular pulse and simple profiles."""
    n_time = n_time or int(20 + v0 // 50)
    t_bin = 1e-6 * 100.0 / v0
    time = (np.arange(n_time) + 0.5) * t_bin
    p = np.where(np.arange(n_time) < n_time - 3, 1e4 * v0, 0.0)
    length = 8.0 / (2700.0 * rho_init)
    X = (np.arange(n_el) + 0.5) * length / n_el
    scalars = dict(I_t=(float(p.sum() * t_bin), "Pa s"), I_0=(8.0 * v0, "Pa s"), p_peak=(float(p.max()), "Pa"),
                   p_analytic=(1e4 * v0, "Pa"), t_pulse_analytic=((n_time - 3) * t_bin, "s"),
                   t_contact_end=((n_time - 3) * t_bin, "s"))
    data = {k: xr.DataArray(v, attrs=dict(units=u, long_name=k)) for k, (v, u) in scalars.items()}
    data["I_ratio"] = xr.DataArray(data["I_t"].item() / data["I_0"].item(), attrs=dict(units="1", long_name="ratio"))
    data["p_target"] = xr.DataArray(p, dims="time", attrs=dict(units="Pa", long_name="target pressure"))
    snaps = n_snap if profiles else 0
    vel = np.tile(np.linspace(0, v0, n_el), (snaps, 1))
    data["velocity"] = xr.DataArray(vel, dims=("snapshot", "X"), attrs=dict(units="m s-1", long_name="velocity"))
    data["rel_density"] = xr.DataArray(np.full((snaps, n_el), rho_init), dims=("snapshot", "X"),
                                       attrs=dict(units="1", long_name="relative density"))
    coords = dict(time=xr.DataArray(time, dims="time", attrs=dict(units="s", long_name="time")),
                  X=xr.DataArray(X, dims="X", attrs=dict(units="m", long_name="X")),
                  snapshot_time=xr.DataArray(np.linspace(0, time[-1], snaps), dims="snapshot",
                                             attrs=dict(units="s", long_name="snapshot time")))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(Conventions="CF-1.10", title="fake", source="test", history="now", references="none",
                    scene="slug", rho_init=rho_init, e=e, v0=float(v0), n_elements=n_el, cfl=0.5,
                    t_bin=t_bin, n_steps=int(100 + v0), wall_time_s=0.01, slug_length=length, t_end=time[-1],
                    sandsim_version="0.0.test")
    return ds


def fake_charge(shell, standoffs=(0.1, 0.3, 0.9), n_time=None):
    """A dataset shaped like the sandsim.run_charge contract (not physics: smooth pulses)."""
    n_time = n_time or {"bare": 300, "dry": 400, "wet": 350}[shell]
    standoffs = np.asarray(standoffs, dtype=float)
    time = (np.arange(n_time) + 0.5) * 1e-5
    arrival = 2e-4 + 1e-3 * standoffs
    width = 2e-4 if shell != "wet" else 1e-4
    shape = np.exp(-(((time[None, :] - arrival[:, None] - width) / width) ** 2))
    amp = {"bare": 2e6, "dry": 5e7, "wet": 2e8}[shell]
    p_d = amp * shape
    p_s = 0.1 * p_d
    dims = ("standoff", "time")
    a = lambda units, name: dict(units=units, long_name=name)  # noqa: E731
    data = dict(
        p_d=xr.DataArray(p_d, dims=dims, attrs=a("Pa", "stagnation pressure")),
        p_s=xr.DataArray(p_s, dims=dims, attrs=a("Pa", "static pressure")),
        I_s=xr.DataArray(p_d.sum(axis=1) * 1e-5, dims="standoff", attrs=a("Pa s", "impulse")),
        p_avg=xr.DataArray(p_d.mean(axis=1), dims="standoff", attrs=a("Pa", "average pressure")),
        p_d_peak=xr.DataArray(p_d.max(axis=1), dims="standoff", attrs=a("Pa", "peak p_d")),
        p_s_peak=xr.DataArray(p_s.max(axis=1), dims="standoff", attrs=a("Pa", "peak p_s")),
        t_arrival=xr.DataArray(arrival, dims="standoff", attrs=a("s", "arrival")),
        t_departure=xr.DataArray(arrival + 3 * width, dims="standoff", attrs=a("s", "departure")),
        r_gas=xr.DataArray(0.04 + 0.3 * np.sqrt(time / time[-1]), dims="time", attrs=a("m", "gas front")),
    )
    if shell == "bare":
        data["r_shock"] = xr.DataArray(0.04 + 2.0 * time / time[-1], dims="time", attrs=a("m", "air shock"))
        data["p_so_peak"] = xr.DataArray(p_s.max(axis=1), dims="standoff", attrs=a("Pa", "peak overpressure"))
        data["i_so"] = xr.DataArray(p_s.sum(axis=1) * 1e-5, dims="standoff", attrs=a("Pa s", "side-on impulse"))
        data["t_so_arrival"] = xr.DataArray(arrival, dims="standoff", attrs=a("s", "shock arrival"))
    else:
        data["r_trailing"] = xr.DataArray(0.04 + 0.5 * time / time[-1], dims="time", attrs=a("m", "trailing"))
        data["r_leading"] = xr.DataArray(0.16 + 0.6 * time / time[-1], dims="time", attrs=a("m", "leading"))
    coords = dict(time=xr.DataArray(time, dims="time", attrs=a("s", "time since detonation")),
                  standoff=xr.DataArray(standoffs, dims="standoff", attrs=a("m", "stand-off")))
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update(Conventions="CF-1.10", title="fake", source="test", history="now", references="none",
                    scene="charge", shell=shell, gamma=1.4, charge_mass=0.454,
                    charge_radius=(3 * 0.454 / (4 * math.pi * 1600.0)) ** (1 / 3), t_bin=1e-5,
                    t_end=float(n_time * 1e-5),
                    shell_thickness=0.0 if shell == "bare" else 0.12, n_elements_gas=100,
                    n_elements_sand=0 if shell == "bare" else 400, n_steps={"bare": 10, "dry": 20, "wet": 30}[shell])
    return ds


def fake_slug_grid(rho=(0.1, 0.6), e=(0.01, 0.9), v0=(200.0, 500.0, 1000.0), profile_points=()):
    runs = [fake_slug(r, ee, v) for r in rho for ee in e for v in v0]
    chunks = []
    for r in rho:
        for ee in e:
            cell = [run for run in runs if run.attrs["rho_init"] == r and run.attrs["e"] == ee]
            chunks.append(study.slug_runs_to_dataset(cell, profile_points))
    return study.collect_slug(chunks, rho, e, v0, profile_points)


# ---------------------------------------------------------------------------
# grid values and chunk planning
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("value, text", [(100, "100"), (100.0, "100"), (0.45, "0.45"), (0.1, "0.1"),
                                         (1e-5, "0.00001"), (2.5e3, "2500"), (0, "0"), (0.30000000000000004,
                                                                                         "0.30000000000000004")])
def test_format_value_is_exact_and_short(value, text):
    assert study.format_value(value) == text
    assert float(text) == float(value)


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf, "1", True])
def test_format_value_rejects_what_cannot_be_a_file_name(bad):
    with pytest.raises(ValueError):
        study.format_value(bad)


def test_chunk_label_round_trips_and_sorts():
    label = study.chunk_label([300, 100.0, 0.5])
    assert label == "0.5_100_300"
    assert study.parse_values(label) == [0.5, 100.0, 300.0]
    with pytest.raises(ValueError):
        study.chunk_label([1, 1.0])
    with pytest.raises(ValueError, match="chunk label"):
        study.parse_values("1e3_2")


def test_plan_chunks_fresh_grid_is_sorted_and_balanced():
    chunks = study.plan_chunks([1000, 100, 500, 300, 200, 400, 600], chunk_size=3)
    assert chunks == [(100.0, 200.0), (300.0, 400.0), (500.0, 600.0, 1000.0)] or \
        [len(c) for c in chunks] in ([3, 2, 2], [2, 3, 2], [2, 2, 3])
    flat = [v for c in chunks for v in c]
    assert flat == sorted(flat) and len(flat) == 7
    assert max(len(c) for c in chunks) <= 3


def test_plan_chunks_adding_one_value_adds_one_chunk_and_keeps_the_others():
    v0 = [100.0 * i for i in range(1, 11)]
    first = study.plan_chunks(v0, chunk_size=4)
    second = study.plan_chunks(v0 + [550.0], existing=first, chunk_size=4)
    assert second[:len(first)] == first
    assert second[len(first):] == [(550.0,)]


def test_plan_chunks_reuses_existing_chunks_whatever_their_size():
    existing = [(100.0, 200.0, 300.0, 900.0)]
    plan = study.plan_chunks([100, 200, 300], existing=existing, chunk_size=1)
    assert plan == [existing[0]]  # a value dropped from the grid does not force a recompute
    plan = study.plan_chunks([100, 200, 400, 500], existing=existing + [(7.0,)], chunk_size=1)
    assert plan == [existing[0], (400.0,), (500.0,)]


def test_plan_chunks_prefers_the_chunk_that_covers_most():
    plan = study.plan_chunks([1, 2, 3], existing=[(1.0,), (1.0, 2.0, 3.0)], chunk_size=5)
    assert plan == [(1.0, 2.0, 3.0)]


def test_plan_chunks_keeps_file_names_short():
    values = [1000.123456 + i for i in range(100)]
    plan = study.plan_chunks(values, chunk_size=100, max_label_length=120)
    assert all(len(study.chunk_label(c)) <= 120 for c in plan)
    assert sorted(v for c in plan for v in c) == sorted(values)


@pytest.mark.parametrize("size", [0, -1, 1.5, True])
def test_plan_chunks_rejects_bad_chunk_size(size):
    with pytest.raises(ValueError, match="chunk_size"):
        study.plan_chunks([1.0], chunk_size=size)


def test_find_chunks_ignores_temporary_and_foreign_files(tmp_path):
    for name in ("v0~100_200.nc", "v0~300.nc", "v0~300.nc.abc.tmp", "v0~bad.nc", "other.nc"):
        (tmp_path / name).write_text("x")
    assert sorted(study.find_chunks(tmp_path)) == [(100.0, 200.0), (300.0,)]
    assert study.find_chunks(tmp_path / "missing") == []


V0_ROW = [100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0, 900.0, 1000.0]
E_ROW = [0.01, 0.5, 0.9]


def grid_pairs(es, v0s):
    return [(e, v) for e in es for v in v0s]


def held_pairs(plan):
    held = [(e, v) for es, v0s in plan for e in es for v in v0s]
    assert len(held) == len(set(held)), f"a pair is in two chunks: {plan}"
    return set(held)


@pytest.mark.parametrize("size, expected", [
    (30, [((0.01, 0.5, 0.9), tuple(V0_ROW))]),
    (20, [((0.01, 0.5), tuple(V0_ROW)), ((0.9,), tuple(V0_ROW))]),
    (10, [((e,), tuple(V0_ROW)) for e in E_ROW]),
])
def test_plan_product_chunks_takes_whole_rows_of_v0_for_as_many_e_as_fit(size, expected):
    assert study.plan_product_chunks(grid_pairs(E_ROW, V0_ROW), chunk_size=size) == expected


def test_plan_product_chunks_cuts_a_row_longer_than_a_chunk_as_plan_chunks_cuts_a_list():
    plan = study.plan_product_chunks(grid_pairs(E_ROW, V0_ROW), chunk_size=4)
    assert plan == [((e,), part) for e in E_ROW for part in study.plan_chunks(V0_ROW, chunk_size=4)]
    assert held_pairs(plan) == set(grid_pairs(E_ROW, V0_ROW)) and max(len(v) for _, v in plan) <= 4


def test_plan_product_chunks_adding_a_v0_or_an_e_adds_one_chunk_and_keeps_the_others():
    first = study.plan_product_chunks(grid_pairs(E_ROW, V0_ROW), chunk_size=30)
    more_v0 = study.plan_product_chunks(grid_pairs(E_ROW, V0_ROW + [550.0]), existing=first, chunk_size=30)
    assert more_v0 == first + [((0.01, 0.5, 0.9), (550.0,))]
    more_e = study.plan_product_chunks(grid_pairs(E_ROW + [0.3], V0_ROW), existing=first, chunk_size=30)
    assert more_e == first + [((0.3,), tuple(V0_ROW))]


def test_plan_product_chunks_reuses_one_e_chunks_and_fills_only_the_gaps():
    # chunks of one e each (chunk_size 10), then the grid asked for with chunk_size 30: nothing recomputed
    old = study.plan_product_chunks(grid_pairs(E_ROW, V0_ROW), chunk_size=10)
    assert study.plan_product_chunks(grid_pairs(E_ROW, V0_ROW), existing=old, chunk_size=30) == old
    # a chunk covering part of the grid: the rest is grouped by the v0 values each e still needs
    part = [((0.01, 0.5), (100.0, 200.0))]
    plan = study.plan_product_chunks(grid_pairs(E_ROW, V0_ROW), existing=part, chunk_size=30)
    assert plan[0] == part[0] and held_pairs(plan) == set(grid_pairs(E_ROW, V0_ROW))
    assert plan[1:] == [((0.01, 0.5), tuple(V0_ROW[2:])), ((0.9,), tuple(V0_ROW))]


def test_plan_product_chunks_ignores_chunks_that_hold_nothing_requested_and_rejects_bad_sizes():
    plan = study.plan_product_chunks(grid_pairs([0.9], [200.0]), existing=[((0.5,), (200.0,))], chunk_size=5)
    assert plan == [((0.9,), (200.0,))]
    with pytest.raises(ValueError, match="chunk_size"):
        study.plan_product_chunks(grid_pairs([0.9], [200.0]), chunk_size=0)


def test_find_product_chunks_reads_e_folders_and_ignores_foreign_ones(tmp_path):
    for folder, name in (("e~0.01_0.5", "v0~100_200.nc"), ("e~0.9", "v0~300.nc"), ("e~0.9", "v0~300.nc.x.tmp"),
                         ("e~bad", "v0~100.nc"), ("other", "v0~100.nc")):
        (tmp_path / folder).mkdir(exist_ok=True)
        (tmp_path / folder / name).write_text("x")
    assert study.find_product_chunks(tmp_path) == [((0.01, 0.5), (100.0, 200.0)), ((0.9,), (300.0,))]
    assert study.find_product_chunks(tmp_path / "missing") == []


def test_collect_slug_keeps_a_setting_that_differs_between_chunks_on_the_grid():
    """n_elements of one e row differs (the default mesh is finer where the front is thinner): in slug.nc it
    is a variable on (rho_init, e, v0), with its units and long name; where every run shares it, an attribute."""
    v0 = (200.0, 500.0)
    runs = {(ee, v): fake_slug(0.1, ee, v, n_el=12 if ee == 0.01 else 8) for ee in (0.01, 0.9) for v in v0}
    one_e = [study.slug_runs_to_dataset([runs[(ee, v)] for v in v0]) for ee in (0.01, 0.9)]
    mixed = [study.slug_runs_to_dataset(list(runs.values()))]
    for chunks in (one_e, mixed, one_e[::-1]):
        ds = study.collect_slug(chunks, [0.1], [0.01, 0.9], v0)
        assert "n_elements" not in ds.attrs
        assert ds["n_elements"].dims == ("rho_init", "e", "v0")
        assert ds["n_elements"].attrs == dict(units="1", long_name="number of elements of the slug mesh")
        assert ds["n_elements"].sel(e=0.01).values.tolist() == [[12.0, 12.0]]
        assert ds["n_elements"].sel(e=0.9).values.tolist() == [[8.0, 8.0]]
    same = study.collect_slug([study.slug_runs_to_dataset([fake_slug(0.1, ee, v) for v in v0]) for ee in (0.01, 0.9)],
                              [0.1], [0.01, 0.9], v0)
    assert same.attrs["n_elements"] == 8 and "n_elements" not in same.data_vars


def test_nearest():
    assert study.nearest([0.1, 0.3, 0.6], 0.5) == 0.6
    with pytest.raises(ValueError):
        study.nearest([], 1.0)


def test_physics_hash_is_stable_and_covers_the_solver(tmp_path):
    assert study.physics_source_hash() == study.physics_source_hash()
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("x = 1\n")
    b.write_text("y = 2\n")
    h = study.source_hash([a, b])
    b.write_text("y = 3\n")
    assert study.source_hash([a, b]) != h


# ---------------------------------------------------------------------------
# stacking and collecting
# ---------------------------------------------------------------------------


def test_slug_runs_to_dataset_pads_traces_and_keeps_selected_profiles():
    runs = [fake_slug(0.1, 0.9, v) for v in (200.0, 1000.0)]
    ds = study.slug_runs_to_dataset(runs, profile_points=[(0.1, 0.9, 1000.0)])
    assert dict(ds.sizes)["v0"] == 2 and ds.sizes["sample"] == max(r.sizes["time"] for r in runs)
    short = ds["p_target"].sel(v0=200.0).squeeze()
    n = runs[0].sizes["time"]
    np.testing.assert_array_equal(short.values[:n], runs[0]["p_target"].values)
    assert np.all(np.isnan(short.values[n:])) and np.all(np.isnan(ds["time"].sel(v0=200.0).values[..., n:]))
    assert int(ds["n_samples"].sel(v0=200.0).squeeze()) == n
    assert ds.sizes["profile"] == 1 and float(ds["profile_v0"][0]) == 1000.0
    assert list(ds["profile"].values) == ["rho_init=0.1 e=0.9 v0=1000"]
    # per-run attributes become variables, shared ones stay global
    assert ds["t_bin"].dims == ("rho_init", "e", "v0") and ds["t_bin"].attrs["units"] == "s"
    assert ds.attrs["cfl"] == 0.5 and "v0" not in ds.attrs and "history" not in ds.attrs
    for name in ds.variables:
        needed = {"units", "long_name"} if ds[name].dtype.kind in "biuf" else {"long_name"}  # text: no units
        assert needed <= set(ds[name].attrs), name


def test_slug_runs_to_dataset_rejects_a_partial_hypercube():
    runs = [fake_slug(0.1, 0.9, 200.0), fake_slug(0.3, 0.5, 500.0)]
    with pytest.raises(ValueError, match="hypercube"):
        study.slug_runs_to_dataset(runs)


def test_collect_slug_assembles_the_grid_from_files(tmp_path):
    paths = []
    for v0s in ((200.0, 500.0), (1000.0,)):
        for e in (0.01, 0.9):
            ds = study.slug_runs_to_dataset([fake_slug(0.1, e, v) for v in v0s], [(0.1, 0.9, 1000.0)])
            paths.append(write_netcdf(study.compress(ds), tmp_path / f"c{e}_{len(paths)}.nc"))
    out = study.collect_slug(paths, [0.1], [0.9, 0.01], [1000.0, 200.0, 500.0], [(0.1, 0.9, 1000.0)])
    assert out["I_t"].dims == ("rho_init", "e", "v0") and out["I_t"].shape == (1, 2, 3)
    assert list(out["v0"].values) == [200.0, 500.0, 1000.0] and list(out["e"].values) == [0.01, 0.9]
    ref = fake_slug(0.1, 0.01, 500.0)
    assert float(out["I_t"].sel(rho_init=0.1, e=0.01, v0=500.0)) == pytest.approx(float(ref["I_t"]))
    assert out.sizes["profile"] == 1
    assert out["velocity"].sel(profile="rho_init=0.1 e=0.9 v0=1000").dims == ("snapshot", "element")
    study.check_dataset(out, dict(rho_init=1, e=2, v0=3, time=None), finite=["I_t", "p_target"],
                        required_attrs=())
    # one 1-D, increasing time axis; the runs' impulses are kept (reference: I_t = sum of the run's bins
    # times t_bin; trapezoidal integral on the new axis within 1e-9: the rebinning is exact to round-off)
    assert out["time"].dims == ("time",) and np.all(np.diff(out["time"].values) > 0) and out["time"][0] == 0.0
    assert out["p_target"].dims == ("rho_init", "e", "v0", "time")
    np.testing.assert_allclose(out["p_target"].integrate("time").values, out["I_t"].values, rtol=1e-9)


def test_collect_slug_names_missing_points():
    chunk = study.slug_runs_to_dataset([fake_slug(0.1, 0.9, 200.0)])
    with pytest.raises(ValueError, match=r"\(0\.1, 0\.9, 300\.0\)"):
        study.collect_slug([chunk], [0.1], [0.9], [200.0, 300.0])
    with pytest.raises(ValueError, match="profiles"):
        study.collect_slug([chunk], [0.1], [0.9], [200.0], [(0.1, 0.9, 200.0)])


def test_collect_charge_puts_every_shell_on_one_time_axis(tmp_path):
    runs = {s: fake_charge(s) for s in ("wet", "bare", "dry")}
    paths = [write_netcdf(ds, tmp_path / f"{s}.nc") for s, ds in runs.items()]
    ds = study.collect_charge(paths)
    assert list(ds["shell"].values) == ["bare", "dry", "wet"]
    # the runs share t_bin = 10 us, so the common axis is theirs: 0, then the 400 centres of the longest run
    # and one zero interval
    assert ds["p_d"].dims == ("shell", "standoff", "time") and ds.sizes["time"] == 1 + 401
    assert ds["I_s"].dims == ("shell", "standoff") and ds["r_gas"].dims == ("shell", "time")
    assert float(ds["time_step"]) == 1e-5 and ds["time"].attrs["standard_name"] == "time"
    bare = ds.sel(shell="bare")
    np.testing.assert_array_equal(bare["p_d"].values[:, 1:301], runs["bare"]["p_d"].values)
    assert np.all(bare["p_d"].values[:, 301:] == 0.0)  # no load after the run's end
    np.testing.assert_array_equal(bare["p_d"].values[:, 0], runs["bare"]["p_d"].values[:, 0])
    assert np.all(np.isnan(bare["r_gas"].values[302:]))
    assert float(bare["r_gas"][0]) == runs["bare"].attrs["charge_radius"]  # the initial radius at t = 0
    # the stored impulses come back from the trapezoidal integral on the axis (round-off: 1e-12)
    np.testing.assert_allclose(ds["p_d"].integrate("time").values, ds["I_s"].values, rtol=1e-12)
    assert np.all(np.isnan(ds["r_leading"].sel(shell="bare").values))
    assert np.all(np.isnan(ds["p_so_peak"].sel(shell="wet").values))
    assert ds["shell_thickness"].dims == ("shell",) and ds["shell_thickness"].attrs["units"] == "m"
    np.testing.assert_array_equal(ds["charge_mass"].values, 0.454)
    assert ds["charge_mass"].attrs["units"] == "kg" and "charge_mass" not in ds.attrs
    assert ds["n_elements_sand"].dtype.kind == "i" and list(ds["n_elements_sand"].values) == [0, 400, 400]
    study.check_dataset(ds, dict(shell=3, standoff=3, time=None), finite=["I_s", "p_d"], required_attrs=())


def test_rebin_keeps_the_integral_on_coarser_and_finer_grids():
    """Conservative rebinning (reference: the staircase's exact integral, t_bin * sum; tolerance 1e-12)."""
    rng = np.random.default_rng(3)
    levels = rng.uniform(0.0, 5.0, size=(2, 97))
    t_bin = 3e-7
    for dt in (1e-7, 3e-7, 7e-7, 2e-6):
        n_out = study.common_time_count(97 * t_bin, dt)
        on_axis = study.on_time_axis(levels, t_bin, dt, n_out)
        integral = np.trapezoid(on_axis, study.time_axis(dt, n_out), axis=-1)
        np.testing.assert_allclose(integral, levels.sum(axis=1) * t_bin, rtol=1e-12)
    # the finest interval while max_samples of it span the record, else the 1-2-5 step that does (1e-3/2e4 = 5e-8)
    assert study.common_time_step([3e-7, 1e-6], 1e-3, max_samples=20_000) == 3e-7
    assert study.common_time_step([3e-9, 1e-6], 1e-3, max_samples=20_000) == 5e-8
    assert study.common_time_step([3e-9], 1e-3, max_samples=10_000) == 1e-7


def test_collect_charge_long_names_are_true_for_every_shell():
    runs = {s: fake_charge(s) for s in ("bare", "dry", "wet")}
    runs["bare"]["I_s"].attrs["long_name"] = "stagnation impulse, Eq. 5.7"
    runs["bare"]["p_s"].attrs["long_name"] = "static overpressure"
    runs["bare"].attrs["air_gamma"] = 1.4
    for shell in ("dry", "wet"):
        runs[shell].attrs.update(rho_init=0.6, sand_consolidation="elastic")
    ds = study.collect_charge(runs)
    assert ds["I_s"].attrs["long_name"] == study.CHARGE_LONG_NAMES["I_s"]
    assert ds["p_s"].attrs["long_name"] == "bare: static overpressure; dry, wet: static pressure"
    assert ds["p_so_peak"].attrs["long_name"].endswith("(bare only; NaN for dry, wet)")
    assert ds["r_leading"].attrs["long_name"].endswith("(dry, wet only; NaN for bare)")
    assert ds["rho_init"].dims == ("shell",) and np.isnan(ds["rho_init"].values[0])
    assert "NaN for bare" in ds["rho_init"].attrs["long_name"] and ds["rho_init"].attrs["units"] == "1"
    assert "NaN for dry, wet" in ds["air_gamma"].attrs["long_name"]
    assert list(ds["sand_consolidation"].values) == ["", "elastic", "elastic"]
    assert not any(isinstance(v, str) and v.startswith("[") for v in ds.attrs.values())  # no JSON lists


@pytest.fixture(scope="module")
def small_charges():
    """Small real charge runs (coarse meshes, two gauges)."""
    return {"bare": sandsim.run_charge("bare", standoffs=[0.1, 0.3], n_elements_gas=20),
            "dry": sandsim.run_charge("dry", standoffs=[0.1, 0.3], n_elements_gas=20, n_elements_sand=40)}


def test_collect_charge_of_real_runs_puts_every_setting_on_shell_with_known_units(small_charges):
    ds = study.collect_charge(small_charges)
    run_attrs = set().union(*(r.attrs for r in small_charges.values())) - set(study.PROVENANCE_ATTRS)
    numeric = {k for k in run_attrs if any(isinstance(r.attrs.get(k), (int, float, np.number))
                                           for r in small_charges.values())}
    unknown = sorted(numeric - set(study.CHARGE_ATTRS))
    assert not unknown, f"run attributes without a units entry in CHARGE_ATTRS: {unknown}"
    for name in numeric:
        assert ds[name].dims == ("shell",) and ds[name].attrs["units"] == study.CHARGE_ATTRS[name][0], name
        assert name not in ds.attrs
    units = {n: ds[n].attrs["units"] for n in ("ambient_pressure", "merge_dt", "t_bin", "charge_density",
                                               "sand_kappa", "charge_specific_energy")}
    assert units == dict(ambient_pressure="Pa", merge_dt="s", t_bin="s", charge_density="kg m-3", sand_kappa="Pa",
                         charge_specific_energy="J kg-1")
    np.testing.assert_array_equal(ds["merge_dt"].values, [r.attrs["merge_dt"] for r in small_charges.values()])
    assert not any(isinstance(v, str) and v.startswith("[") for v in ds.attrs.values())
    for name in ds.data_vars:
        if "shell" in ds[name].dims and ds[name].dtype.kind == "f":
            assert "units" in ds[name].attrs, name
    for name in ("I_s", "t_arrival", "t_departure", "p_avg"):
        assert ds[name].attrs["long_name"] == study.CHARGE_LONG_NAMES[name]
    assert "bare: " in ds["p_d_peak"].attrs["long_name"] and "dry: " in ds["p_d_peak"].attrs["long_name"]


def test_collect_charge_rejects_mismatched_standoffs():
    with pytest.raises(ValueError, match="stand-offs"):
        study.collect_charge({"dry": fake_charge("dry", (0.1, 0.2)), "wet": fake_charge("wet", (0.1, 0.3))})


def test_check_dataset_reports_every_problem():
    ds = xr.Dataset(dict(a=xr.DataArray([1.0, np.nan], dims="x")))
    with pytest.raises(ValueError) as info:
        study.check_dataset(ds, dict(x=3, y=None), finite=["a", "b"])
    text = str(info.value)
    for piece in ("'x' has size 2", "missing dimension 'y'", "'Conventions'", "lacks ['units', 'long_name']",
                  "'a' has non-finite", "missing variable 'b'"):
        assert piece in text


def test_real_slug_chunk_round_trip(tmp_path):
    import sandsim

    runs = [sandsim.run_slug(0.3, 0.5, v, n_elements=16) for v in (300.0, 600.0)]
    ds = study.slug_runs_to_dataset(runs, [(0.3, 0.5, 600.0)])
    path = write_netcdf(study.compress(ds), tmp_path / "chunk.nc")
    back = study.collect_slug([path], [0.3], [0.5], [300.0, 600.0], [(0.3, 0.5, 600.0)])
    for v, run in zip((300.0, 600.0), runs):
        assert float(back["I_ratio"].sel(rho_init=0.3, e=0.5, v0=v)) == float(run["I_ratio"])
        # the impulse on the common axis: reference the run's stored I_t, tolerance 0.1 %
        trace = back["p_target"].sel(rho_init=0.3, e=0.5, v0=v)
        assert float(trace.integrate("time")) == pytest.approx(float(run["I_t"]), rel=1e-3)
    # the finer run keeps its own bins (the common step is the finest t_bin), so its trace is unchanged
    fine = runs[1]
    assert float(back["time_step"]) == fine.attrs["t_bin"]
    got = back["p_target"].sel(rho_init=0.3, e=0.5, v0=600.0).values
    np.testing.assert_array_equal(got[1:fine.sizes["time"] + 1], fine["p_target"].values)
    assert back.attrs["n_elements"] == 16


def test_collected_files_work_with_cf_xarray_and_pint(tmp_path):
    """cf_xarray finds the time axis from the file's attributes; pint-xarray reads every units string."""
    import cf_xarray  # noqa: F401 (registers ds.cf)
    import pint_xarray  # noqa: F401 (registers ds.pint)

    from sandsim.io import open_dataset, unit_registry

    slug = write_netcdf(fake_slug_grid(profile_points=[(0.1, 0.9, 1000.0)]), tmp_path / "slug.nc")
    charge = write_netcdf(study.collect_charge({s: fake_charge(s) for s in ("bare", "dry")}), tmp_path / "c.nc")
    for path in (slug, charge):
        ds = open_dataset(path)
        assert ds.cf.axes == {"T": ["time"]}
        assert ds.cf["T"].name == "time" and ds.cf.standard_names["time"] == ["time"]
        quantified = ds.pint.quantify()
        assert str(quantified["time"].pint.units) in ("second", "s")
        registry = unit_registry()
        assert quantified["p_d" if "p_d" in ds else "p_target"].pint.units == registry.Pa
        ds.sel(time=slice(0.0, 1e-4))  # a monotonic index


# ---------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------


def test_figure_profile_points_snap_to_the_grid():
    grid = dict(rho_init=[0.1, 0.6], e=[0.01, 0.9], v0=[200.0, 1000.0])
    points = plots.figure_profile_points(grid, dict(loose_profile_v0=950, dense_profile_v0=500))
    assert points == [(0.1, 0.9, 1000.0), (0.1, 0.01, 1000.0), (0.6, 0.01, 200.0)]


def test_available_figures_follow_the_shells():
    assert "fig06a_loose_pressure" in plots.available_figures("slug")
    assert plots.available_figures("charge", []) == []
    wet_only = plots.available_figures("charge", ["wet"])
    assert "fig13_wet_pressure" in wet_only and "fig14_dry_pressure" not in wet_only
    assert "bare_kingery_bulmash" not in wet_only


@pytest.mark.parametrize("name", sorted(plots.FIGURES))
def test_every_figure_draws_and_saves(name, tmp_path):
    spec = plots.FIGURES[name]
    if spec.dataset == "slug":
        grid = dict(rho_init=[0.1, 0.6], e=[0.01, 0.9], v0=[200.0, 500.0, 1000.0])
        ds = fake_slug_grid(**{k if k != "rho_init" else "rho": v for k, v in grid.items()},
                            profile_points=plots.figure_profile_points(grid, {}))
    else:
        ds = study.collect_charge({s: fake_charge(s) for s in ("bare", "dry", "wet")})
    fig = plots.make_figure(name, ds, {})
    assert fig.axes
    assert all(ax.get_xlabel() or not ax.get_xticks().size for ax in fig.axes if ax.get_label() != "<colorbar>")
    written = plots.save_figure(fig, tmp_path / f"{name}.png", tmp_path / f"{name}.pdf", dpi=50)
    assert all(p.stat().st_size > 1000 for p in written)


def test_charge_figures_cope_with_a_missing_shell():
    ds = study.collect_charge({"wet": fake_charge("wet")})
    for name in plots.FIGURES:
        if plots.FIGURES[name].dataset == "charge":
            plots.make_figure(name, ds, {})


def test_kingery_bulmash_overlay_uses_charge_radius_plus_standoff():
    ds = study.collect_charge({"bare": fake_charge("bare")})
    radii = plots.paper._gauge_radius(ds, "bare")
    r_charge = (3 * 0.454 / (4 * math.pi * 1600.0)) ** (1 / 3)
    np.testing.assert_allclose(radii, r_charge + np.array([0.1, 0.3, 0.9]))  # fake bare: shell_thickness 0
    with_radius = fake_charge("bare").assign_coords(
        gauge_radius=("standoff", np.array([1.0, 2.0, 3.0]), dict(units="m", long_name="gauge radius")))
    collected = study.collect_charge({"bare": with_radius})
    assert collected["gauge_radius"].dims == ("standoff",)  # a coordinate of the stand-offs, equal in every shell
    assert "gauge_radius" in collected.coords
    np.testing.assert_allclose(plots.paper._gauge_radius(collected, "bare"), [1.0, 2.0, 3.0])
    dry = study.collect_charge({"dry": fake_charge("dry")})
    np.testing.assert_allclose(plots.paper._gauge_radius(dry, "dry"), r_charge + 0.12 + np.array([0.1, 0.3, 0.9]))


def test_unknown_figure_is_an_error():
    with pytest.raises(ValueError, match="unknown figure"):
        plots.make_figure("fig99", xr.Dataset(), {})


def test_charge_cases_label_only_the_swept_inputs():
    sweep = dict(charge_mass=[1.0, 0.454], charge_density=[1600.0], rho_init=[0.55, 0.6])
    cases = study.charge_cases(sweep, ["bare", "wet"])
    assert [label for label, _, _ in cases] == [
        "bare__charge_mass~0.454", "bare__charge_mass~1",
        "wet__charge_mass~0.454__rho_init~0.55", "wet__charge_mass~0.454__rho_init~0.6",
        "wet__charge_mass~1__rho_init~0.55", "wet__charge_mass~1__rho_init~0.6"]
    assert cases[0][2] == dict(charge_mass=0.454, charge_density=1600.0)  # bare: no sand inputs
    assert study.swept_keys(sweep) == ["charge_mass", "rho_init"]
    assert [label for label, _, _ in study.charge_cases(dict(charge_mass=[0.454]), ["dry"])] == ["dry"]
    with pytest.raises(ValueError, match="unknown charge sweep"):
        study.charge_cases(dict(mass=[1.0]), ["dry"])


def test_collect_charge_puts_swept_inputs_on_dims():
    runs = []
    for mass in (0.454, 1.0):
        for shell in ("bare", "dry"):
            ds = fake_charge(shell)
            ds.attrs["charge_mass"] = mass
            radius = ds["standoff"].values + 0.1 * mass
            runs.append(ds.assign_coords(gauge_radius=("standoff", radius, dict(units="m", long_name="R"))))
    ds = study.collect_charge(runs, sweep=["charge_mass"])
    assert ds["p_d"].dims == ("shell", "charge_mass", "standoff", "time")
    assert ds["charge_mass"].attrs["units"] == "kg" and list(ds["charge_mass"].values) == [0.454, 1.0]
    assert ds["gauge_radius"].dims == ("charge_mass", "standoff") and "gauge_radius" in ds.coords
    assert ds["time_step"].dims == ()
    np.testing.assert_allclose(ds["p_d"].integrate("time").values, ds["I_s"].values, rtol=1e-12)
    with pytest.raises(ValueError, match="expected one"):
        study.collect_charge(runs[:3], sweep=["charge_mass"])
