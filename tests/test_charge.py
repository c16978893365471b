"""§5 charge scenes against the paper's numbers (Figs. 12-17), Kingery-Bulmash and conservation."""

import json
from pathlib import Path

import numpy as np
import pytest

import sandsim
from sandsim.reference import kingery_bulmash
from sandsim.scenes.charge import DEFAULT_MESH
from sandsim.solver.integrate import SolverSettings

STANDOFFS = (0.1, 0.3, 0.9)


@pytest.fixture(scope="module")
def runs():
    return {shell: sandsim.run_charge(shell=shell, standoffs=STANDOFFS) for shell in ("bare", "dry", "wet")}


def _at(ds, name, t):
    return float(ds[name].sel(time=t, method="nearest"))


def test_dry_leading_edge_waits_for_the_compression_wave(runs):
    """§5.2: the dry shell's leading edge stays put until ≈110 µs (± 15 %)."""
    ds = runs["dry"]
    r0 = float(ds.r_leading.isel(time=0))
    moved = ds.time[(ds.r_leading - r0) > 1e-5]
    assert float(moved[0]) == pytest.approx(110e-6, rel=0.15)


def test_dry_shell_spreads_and_segregates(runs):
    """§5.2: thickness at 2 ms > 10 cm; sand gathers at the trailing and leading edges (density
    there well above the minimum in between)."""
    ds = runs["dry"]
    assert _at(ds, "r_leading", 2e-3) - _at(ds, "r_trailing", 2e-3) > 0.10
    snap = int(np.argmin(np.abs(ds.snapshot_time.values - 2e-3)))
    rho = ds.rel_density.isel(snapshot=snap).values
    interior = rho[5:-5]
    assert rho[:5].mean() > 10.0 * interior.min()
    assert rho[-3:].mean() > 1.5 * interior.min()


def test_wet_at_0p1m(runs):
    """§5.2, Fig. 13: arrival 0.52 ms ± 10 %, peak p_d 200 MPa ± 20 %, peak p_s 12 MPa ± 40 %."""
    ds = runs["wet"].sel(standoff=0.1)
    assert float(ds.t_arrival) == pytest.approx(0.52e-3, rel=0.10)
    assert float(ds.p_d_peak) == pytest.approx(200e6, rel=0.20)
    assert float(ds.p_s_peak) == pytest.approx(12e6, rel=0.40)
    assert 0.02e-3 < float(ds.t_departure - ds.t_arrival) < 0.3e-3


def test_wet_clumps(runs):
    """§5.2, Fig. 12b: thickness at 2 ms below 1 cm; density near-constant: at 2 ms the mean
    relative density is within 5 % of 0.6 and 99 % of the shell (by original element) is above
    80 % of it (dry: ~1e-3).  The free-surface element itself loosens (0.44 at 800 elements)."""
    ds = runs["wet"]
    assert _at(ds, "r_leading", 2e-3) - _at(ds, "r_trailing", 2e-3) < 0.01
    snap = int(np.argmin(np.abs(ds.snapshot_time.values - 2e-3)))
    rho = ds.rel_density.isel(snapshot=snap).values
    assert abs(rho.mean() - 0.6) < 0.05 * 0.6
    assert np.mean(rho > 0.8 * 0.6) > 0.99
    assert rho.min() > 0.6 * 0.6


def test_orderings(runs):
    """Fig. 17: I_s wet > dry > bare at every stand-off; Fig. 15: p_avg wet >> dry, dry falls steeply."""
    wet, dry, bare = (runs[s] for s in ("wet", "dry", "bare"))
    assert np.all(wet.I_s.values > dry.I_s.values)
    assert np.all(dry.I_s.values > bare.I_s.values)
    assert np.all(wet.p_avg.values > 3.0 * dry.p_avg.values)
    assert float(dry.p_avg[0] / dry.p_avg[-1]) > 10.0
    assert float(wet.p_avg[0] / wet.p_avg[-1]) < 2.0


@pytest.mark.parametrize("shell", ["dry", "wet"])
def test_impulse_equals_momentum(runs, shell):
    """A momentum check of the gauges: I_s r_g² equals the sand's radial momentum per steradian within 2 %
    for s ≥ 0.3 m."""
    ratio = runs[shell].momentum_ratio.sel(standoff=[0.3, 0.9]).values
    assert np.all(np.abs(ratio - 1.0) < 0.02), ratio


@pytest.mark.parametrize("shell", ["bare", "dry", "wet"])
def test_energy_conserved(runs, shell):
    """Kinetic + internal + stored + dissipated + work against p_a is conserved to 0.5 %."""
    assert abs(float(runs[shell].energy_balance_error)) < 0.005


def test_bare_against_kingery_bulmash(runs):
    """§5.3: an ideal-gas charge falls short close in and agrees within ≈15 % beyond ≈0.5 m (ratios reported)."""
    ds = runs["bare"]
    kb = kingery_bulmash(ds.gauge_radius.values, 0.454)
    ratio_p = ds.p_so_peak.values / kb.peak_incident_overpressure
    ratio_t = ds.t_so_arrival.values / kb.arrival_time
    ratio_i = ds.i_so.values / kb.incident_impulse
    far = ds.gauge_radius.values > 0.5
    assert np.all(np.abs(ratio_p[far] - 1.0) < 0.2), ratio_p
    assert np.all(np.abs(ratio_t[far] - 1.0) < 0.2), ratio_t
    assert np.all(np.abs(ratio_i[far] - 1.0) < 0.3), ratio_i
    assert ratio_p[0] < 1.0


def test_contract(runs):
    """Interface: dims, units and long names, attributes, bare-only variables."""
    for shell, ds in runs.items():
        assert ds.p_s.dims == ("standoff", "time") and ds.p_d.dims == ("standoff", "time")
        for name in list(ds.data_vars) + list(ds.coords):
            assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, (shell, name)
        for key in ("shell", "gamma", "charge_mass", "shell_thickness", "n_elements_gas", "n_elements_sand",
                    "n_steps", "wall_time_s", "sandsim_version", "cfl"):
            assert key in ds.attrs
        assert np.all(np.isfinite(ds.p_d.values))
    assert "r_shock" in runs["bare"] and "p_so_peak" in runs["bare"]
    assert "r_trailing" in runs["dry"] and "r_leading" in runs["wet"]


def test_default_meshes_are_the_scene_defaults(runs):
    """The runs use DEFAULT_MESH (elements, merge floor, viscosity); the paper's mesh stays one argument away.
    The bare charge's air is 0.55 mm wide to just past the farthest gauge, then grows."""
    for shell, ds in runs.items():
        mesh = DEFAULT_MESH[shell]
        assert ds.attrs["n_elements_gas"] == mesh.n_elements_gas
        assert ds.attrs["n_elements_sand"] == mesh.n_elements_sand
        assert ds.attrs["merge_dt"] == pytest.approx(mesh.merge_dt)
        assert ds.attrs["cfl"] == mesh.cfl
        assert ds.attrs["viscosity_sand_linear"] == mesh.sand_viscosity.linear
        assert ds.attrs["viscosity_gas_quadratic"] == mesh.gas_viscosity.quadratic
    r_far = runs["bare"].gauge_radius.values.max()
    uniform = (1.15 * r_far - 0.0408) / 0.55e-3  # 0.55 mm to just past the farthest gauge
    assert uniform < runs["bare"].attrs["n_elements_air"] < uniform + 300  # then the growing elements
    paper = sandsim.build_charge(shell="dry", n_elements_gas=100, n_elements_sand=400)
    assert paper.mesh.n_elements == 500


LADDER_STANDOFFS = (0.1, 0.2, 0.3, 0.5, 0.7, 0.9)


@pytest.mark.parametrize("shell", ["dry", "wet"])
def test_shell_defaults_against_the_converged_ladder(shell):
    """The dry and wet shells at their default settings: t_a, I_s and peak p_d within 1 % of the Richardson
    estimate of a ladder refined past them at all six stand-offs (100 + 400, 200 + 800, 400 + 1600 elements,
    merge floors 2e-8, 1e-8, 5e-9 s, viscosity (0.2, 2.0): ``tests/data/<shell>_ladder_reference.json``,
    written by ``python -m sandsim.quality.shell_reference``).

    One exception, pinned: the dry shell's peak p_d at 0.1 m, which the ladder itself does not converge (its
    finest level is more than 5 % from the estimate: the thin compacted sheet that sweeps the nearest station
    thins with the mesh); the default stays below the finest level there.
    """
    ref = json.loads((Path(__file__).parent / "data" / f"{shell}_ladder_reference.json").read_text())
    assert ref["standoffs"] == list(LADDER_STANDOFFS)
    ds = sandsim.run_charge(shell=shell, standoffs=LADDER_STANDOFFS, n_snapshots=0)
    for name in ("t_arrival", "I_s", "p_d_peak"):
        estimate = np.asarray(ref[name]["estimate"])
        error = ds[name].values / estimate - 1.0
        if shell == "dry" and name == "p_d_peak":
            assert abs(ref[name]["finest_minus_estimate_rel"][0]) > 0.05
            assert ds[name].values[0] < ref["levels"][-1][name][0]
            error = error[1:]
        assert np.all(np.abs(error) < 0.01), (name, error)


WET_NEIGHBOURS = [dict(n_elements_gas=80), dict(n_elements_gas=120), dict(n_elements_sand=600),
                  dict(n_elements_sand=800), dict(merge_dt=2e-8), dict(merge_dt=2.5e-8), dict(cfl=0.8), dict(cfl=1.0)]


@pytest.mark.slow
@pytest.mark.parametrize("change", WET_NEIGHBOURS, ids=lambda c: "_".join(f"{k}{v:g}" for k, v in c.items()))
def test_the_wet_default_is_not_a_lucky_point(change):
    """The wet shell's neighbours in each of its four settings (20 gas and 100 sand elements, 0.25e-8 s of
    merge floor, 0.1-0.2 of CFL away from 100 + 700, 2.25e-8 s, CFL 0.9) hold t_a, I_s and peak p_d within
    1 % of the converged ladder at all six stand-offs too (measured: 0.69-0.97 %, the largest peak p_d at
    0.1 m), so the default is inside a region that holds 1 %, not a point of its scatter."""
    ref = json.loads((Path(__file__).parent / "data" / "wet_ladder_reference.json").read_text())
    mesh = DEFAULT_MESH["wet"]
    kwargs = dict(n_elements_gas=mesh.n_elements_gas, n_elements_sand=mesh.n_elements_sand)
    settings = dict(merge_dt=mesh.merge_dt, cfl=mesh.cfl)
    for key, value in change.items():
        (settings if key in settings else kwargs)[key] = value
    ds = sandsim.run_charge(shell="wet", standoffs=LADDER_STANDOFFS, n_snapshots=0, **kwargs,
                            settings=SolverSettings(**settings))
    for name in ("t_arrival", "I_s", "p_d_peak"):
        error = ds[name].values / np.asarray(ref[name]["estimate"]) - 1.0
        assert np.all(np.abs(error) < 0.01), (name, error)


@pytest.mark.parametrize(
    "kwargs,name",
    [(dict(shell="mud"), "shell"), (dict(standoffs=[-0.1]), "standoff"), (dict(gamma=0.9), "gamma"),
     (dict(rho_init=0.7), "rho_init"), (dict(e=0.0), "e"), (dict(n_elements_sand=1), "n_elements_sand")],
)
def test_bad_input(kwargs, name):
    """Bad inputs raise ValueError naming the parameter."""
    base = dict(shell="dry", standoffs=[0.1])
    base.update(kwargs)
    with pytest.raises(ValueError, match=name):
        sandsim.run_charge(**base)


@pytest.mark.parametrize("shell", ["dry", "wet"])
def test_gauges_pass_exactly_the_shell_mass(runs, shell):
    """Mass conservation at the Eulerian gauges: ∫ρ v dt r_g² equals the sand mass (1e-9)."""
    assert np.allclose(runs[shell].mass_flux_ratio.values, 1.0, rtol=1e-9, atol=0)


@pytest.mark.slow
@pytest.mark.parametrize("shell", ["dry", "wet"])
def test_mesh_convergence(runs, shell):
    """t_a, I_s and peak p_d change < 2 % between the default mesh and twice the elements.

    Except the dry shell's true peak p_d at 0.1 m, which is not converged at the default mesh (164 MPa, 175 MPa
    with twice the elements): there the thin, compacted sheet sweeps the station within a few steps and the
    per-step sample of rho_c v^2 grows as its elements thin. The test pins that this stays the only exception.
    """
    mesh = DEFAULT_MESH[shell]
    fine = sandsim.run_charge(shell=shell, standoffs=STANDOFFS, n_elements_gas=2 * mesh.n_elements_gas,
                              n_elements_sand=2 * mesh.n_elements_sand)
    assert fine.attrs["merge_dt"] == pytest.approx(0.5 * mesh.merge_dt)  # the floor follows the mesh
    for name in ("t_arrival", "I_s", "p_d_peak"):
        change = np.abs(fine[name].values / runs[shell][name].values - 1.0)
        if shell == "dry" and name == "p_d_peak":
            unconverged = np.asarray(STANDOFFS) < 0.15
            assert np.all(change[unconverged] < 0.2), (name, change)
            change = change[~unconverged]
        assert np.all(change < 0.02), (name, change)


FV_REFERENCE = Path(__file__).parent / "data" / "bare_fv_reference.json"


def test_bare_against_the_finite_volume_reference(runs):
    """The bare charge at the default mesh: p_so_peak, i_so and t_arrival within 1 % of the Richardson estimate
    of an independent converged finite-volume solution (PyClaw, HLLE, 0.5-0.0625 mm; its finest level is within
    0.1-0.6 % of the estimate, 1.1 % for p_so at 0.5 m), with the reference's definitions: arrival at 1e-3 of
    ambient, the largest overpressure sampled every step, i_so to the first zero crossing."""
    ref = json.loads(FV_REFERENCE.read_text())
    ds = runs["bare"]
    index = [ref["standoffs"].index(s) for s in STANDOFFS]
    for name in ("p_so_peak", "i_so", "t_arrival"):
        estimate = np.asarray(ref[name]["estimate"])[index]
        error = ds[name].values / estimate - 1.0
        assert np.all(np.abs(error) < 0.01), (name, error)


def test_bare_impulse_is_the_integral_of_its_p_d(runs):
    """Eq. 5.7: the bare I_s is ∫ p_d dt over the whole record (its own trace, to round-off), past the positive
    phase: the record ends after the negative phase at every gauge."""
    ds = runs["bare"]
    integral = ds.p_d.sum("time").values * ds.attrs["t_bin"]
    assert np.allclose(ds.I_s.values, integral, rtol=1e-9, atol=0)
    assert np.all(ds.t_negative_end.values > ds.t_positive_end.values)
    assert np.all(ds.i_so_negative.values < 0.0)


def test_bare_record_leaves_a_negligible_rest_of_the_impulse(runs):
    """Eq. 5.7 integrates to infinity: the same run continued to twice the record adds under 0.25 % to I_s at
    every gauge (measured 0.004-0.07 %; the residual overpressure decays as ~1/t², so what lies beyond the
    record is about twice what the second record adds: under 0.5 %)."""
    ds = runs["bare"]
    longer = sandsim.run_charge(shell="bare", standoffs=STANDOFFS, stop="time", t_end=2.0 * ds.attrs["t_end"])
    rest = longer.I_s.values / ds.I_s.values - 1.0
    assert np.all(np.abs(rest) < 0.0025), rest


@pytest.mark.parametrize("shell", ["bare", "dry", "wet"])
def test_impulse_falls_with_standoff(runs, shell):
    """I_s decreases with stand-off for every shell (Fig. 17)."""
    assert np.all(np.diff(runs[shell].I_s.values) < 0.0), runs[shell].I_s.values


@pytest.mark.parametrize("shell", ["bare", "dry", "wet"])
def test_peaks_are_sampled_every_step(runs, shell):
    """The peaks are the element state at the station every step: never below the largest interval average
    (a bin average cannot exceed the values it averages, up to the flux form of p_d), with times in the
    record."""
    ds = runs[shell]
    assert np.all(ds.p_s_peak.values >= ds.p_s.max("time").values * (1 - 1e-12))
    assert np.all(np.isfinite(ds.t_p_d_peak.values)) and np.all(ds.t_p_d_peak.values <= ds.attrs["t_end"])
    if shell != "bare":
        assert np.all(ds.t_p_d_peak.values >= ds.t_arrival.values)
        assert np.all(ds.t_p_d_peak.values <= ds.t_departure.values + ds.attrs["t_bin"])


@pytest.mark.parametrize("shell", ["bare", "dry"])
def test_a_record_that_ends_before_the_load_reports_nan(runs, shell):
    """stop="time" with the load past the first gauge only (bare: 0.12 ms, the shock's positive phase at 0.1 m
    not over; dry: 0.5 ms, the sand arrived at 0.1 m, not departed): the gauges it has not reached report NaN,
    never a time of -1 s, a round-off "peak" or an impulse from an arrival that has not happened; the first
    gauge reports the full run's arrival (and the bare charge's peak, which it has passed): the same steps up
    to then, to 1e-9; its unfinished phase is integrated to the end of the record, less than the full run's."""
    t_end = 1.2e-4 if shell == "bare" else 5e-4
    ds = sandsim.run_charge(shell=shell, standoffs=STANDOFFS, stop="time", t_end=t_end, n_snapshots=0)
    full = runs[shell]
    reached = np.isfinite(ds.t_arrival.values)
    assert list(reached) == [True, False, False]
    assert np.all(full.t_arrival.values[~reached] > t_end)
    for name, var in ds.data_vars.items():
        if var.dims != ("standoff",):
            continue
        if var.attrs["units"] == "s":
            assert not np.any(var.values < 0.0), (name, var.values)
        if name.startswith(("t_", "p_", "i_", "I_")) and name != "I_s_tail":
            assert np.all(np.isnan(var.values[~reached])), (name, var.values)
    np.testing.assert_allclose(ds.t_arrival.values[0], full.t_arrival.values[0], rtol=1e-9)
    if shell == "bare":
        assert np.isnan(ds.t_positive_end.values[0]) and 0.0 < ds.i_so.values[0] < full.i_so.values[0]
        for name in ("t_so_arrival", "p_so_peak", "t_p_so_peak"):
            np.testing.assert_allclose(ds[name].values[0], full[name].values[0], rtol=1e-9, err_msg=name)
    else:
        assert np.isnan(ds.t_departure.values[0]) and 0.0 < ds.I_s.values[0] < full.I_s.values[0]


def test_a_bare_record_that_ends_before_any_arrival():
    """The shock reaches no gauge by 20 µs (it reaches 0.1 m at 72 µs): every gauge reports NaN
    (this raised IndexError when the positive phase was looked for)."""
    ds = sandsim.run_charge(shell="bare", standoffs=STANDOFFS, stop="time", t_end=2e-5, n_snapshots=0)
    for name in ("t_arrival", "t_so_arrival", "p_so_peak", "i_so", "I_s", "I_s_positive", "p_d_peak"):
        assert np.all(np.isnan(ds[name].values)), (name, ds[name].values)
