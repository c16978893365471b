"""Collecting simulation runs into the study's datasets.

Chunk files
-----------
:func:`slug_runs_to_dataset` stacks the runs of one chunk as they ran:
scalars on ``(rho_init, e, v0)``, ``p_target`` on each run's own output
intervals, indexed by ``sample`` with ``time(rho_init, e, v0, sample)`` and
NaN past the end of a run (the per-run raw traces of the study).

Collected datasets
------------------
:func:`collect_slug` and :func:`collect_charge` put every trace on one
1-D, increasing ``time`` coordinate per scene (:func:`time_coordinate`:
CF ``standard_name: time``, ``axis: T``): t = 0, then the centres of
common intervals of width ``time_step`` (:func:`common_time_step`).
Pressures are averaged over those intervals from the runs' own interval
averages (:func:`rebin`, conservative) and carry the first interval's value
at t = 0 (:func:`on_time_axis`), so the trapezoidal integral over ``time``
is each run's impulse; after a run's end they are 0.  Fronts are
interpolated, NaN after a run's end.  Slug profiles are kept only for
selected points, on a ``profile`` dimension labelled by the point; charges
have per-gauge values on ``(shell, standoff)`` and swept engineering inputs
as dims after ``shell``.
"""

from __future__ import annotations

import json
import math
import numbers

import numpy as np

from .provenance import PROVENANCE_ATTRS

#: Attributes that describe one run only (they become variables when stacked).
RUN_ATTRS = {
    "t_bin": ("s", "output interval of the recorded traces"),
    "n_steps": ("1", "number of time steps taken"),
    "wall_time_s": ("s", "wall-clock time of the solver's time loop (JIT compilation excluded)"),
    "compile_time_s": ("s", "wall-clock time spent compiling or loading the solver before this run "
                            "(0: already compiled)"),
    "t_end": ("s", "simulated time at which the run stopped"),
    "slug_length": ("m", "slug length L = m / (rho rho_init)"),
}

SETTING_ATTRS = {
    "n_elements": ("1", "number of elements of the slug mesh"),
}
"""Run settings kept as one global attribute where every run shares them, and as a variable on the grid
where they differ (the slug scene's default mesh is finer where the front is thinner, e.g. e = 0.01)."""


def _run_attr_meaning(name):
    """(units, long_name) of a run attribute kept as a variable."""
    return RUN_ATTRS.get(name, SETTING_ATTRS.get(name, ("1", f"run attribute {name}")))


def _da(data, dims, units, long_name, **extra):
    import xarray as xr

    return xr.DataArray(data, dims=dims, attrs=dict(units=units, long_name=long_name, **extra))


# ---------------------------------------------------------------------------
# the common time axis of a collected study
# ---------------------------------------------------------------------------

MAX_TIME_SAMPLES = 20_000
"""Most output intervals on a collected scene's common time axis: where the finest run's own interval
would need more to span the longest record, the common interval is coarser (see :func:`common_time_step`)."""


def _nice_ceil(x):
    """The smallest 1, 2 or 5 times a power of ten that is >= ``x`` (> 0)."""
    exponent = math.floor(math.log10(x))
    for mantissa in (1.0, 2.0, 5.0, 10.0):
        value = mantissa * 10.0**exponent
        if value >= x * (1.0 - 1e-12):
            return value
    return 10.0 ** (exponent + 1)


def common_time_step(t_bins, t_record, max_samples=MAX_TIME_SAMPLES):
    """The output interval [s] of a scene's common time axis.

    The finest of the runs' own intervals ``t_bins`` when ``max_samples`` of
    them span the longest record ``t_record``; otherwise the smallest 1-2-5
    value that does (the runs' averages are then averaged further, which keeps
    every impulse: see :func:`rebin`).
    """
    finest = float(np.min(t_bins))
    if not (finest > 0.0 and math.isfinite(finest)):
        raise ValueError(f"output intervals {t_bins!r} must be positive and finite")
    if t_record / finest <= max_samples:
        return finest
    return _nice_ceil(t_record / max_samples)


def common_time_count(t_record, dt):
    """Intervals of width ``dt`` that cover ``t_record`` with one to spare (the last is 0 for every run)."""
    return int(math.ceil(t_record / dt * (1.0 - 1e-12))) + 1


def rebin(levels, t_bin, dt, n_out):
    """Averages over [j dt, (j+1) dt), j < ``n_out``, of the staircase of ``levels`` (bins of ``t_bin`` from 0).

    Conservative: the integral of the result equals ``t_bin * levels.sum()``
    wherever ``n_out * dt`` covers the record; past its end the level is 0.
    With ``dt == t_bin`` the levels are copied unchanged.
    """
    levels = np.asarray(levels, dtype=float)
    n = levels.shape[-1]
    out = np.zeros(levels.shape[:-1] + (n_out,))
    if dt == t_bin:
        m = min(n, n_out)
        out[..., :m] = levels[..., :m]
        return out
    cumulative = np.concatenate([np.zeros(levels.shape[:-1] + (1,)), np.cumsum(levels, axis=-1) * t_bin], axis=-1)
    edges = np.arange(n + 1) * t_bin
    new_edges = np.arange(n_out + 1) * dt
    flat = cumulative.reshape(-1, n + 1)
    at_edges = np.stack([np.interp(new_edges, edges, row) for row in flat]).reshape(levels.shape[:-1] + (n_out + 1,))
    return np.diff(at_edges, axis=-1) / dt


def time_axis(dt, n_out):
    """The common time axis: 0, then the centres of ``n_out`` intervals of width ``dt``."""
    return np.concatenate([[0.0], (np.arange(n_out) + 0.5) * dt])


def on_time_axis(levels, t_bin, dt, n_out):
    """``levels`` (bin averages of one run) on :func:`time_axis`: the common intervals' averages at their
    centres and, at t = 0, the first one's.  The trapezoidal integral over the axis is then the sum of the
    intervals, i.e. the run's impulse."""
    binned = rebin(levels, t_bin, dt, n_out)
    return np.concatenate([binned[..., :1], binned], axis=-1)


def time_coordinate(dt, n_out, origin):
    """The ``time`` coordinate (CF: standard_name time, axis T) of a collected scene."""
    return _da(time_axis(dt, n_out), ("time",), "s", f"time since {origin}", standard_name="time", axis="T",
               comment=(f"common to every run of the file: 0, then the centres of output intervals of {dt:.6g} s "
                        "(time_step). Traces hold each interval's average of the run's own interval averages, "
                        "and at t = 0 the first interval's, so that the trapezoidal integral over time (xarray's "
                        "integrate) equals the run's impulse"))


def time_step_variable(dt, own):
    return _da(float(dt), (), "s", "output interval of the common time axis",
               comment=f"the finest run's own interval ({own}) unless {MAX_TIME_SAMPLES} of those would not span "
                       "the longest record; then the smallest 1-2-5 value that does")


def _split_attrs(attr_dicts, varying_as_variables):
    """Attributes equal in every run, and the numeric ones that differ (name -> list)."""
    keys = []
    for attrs in attr_dicts:
        keys.extend(k for k in attrs if k not in keys)
    common, varying = {}, {}
    for key in keys:
        if key in PROVENANCE_ATTRS:
            continue
        values = [attrs.get(key) for attrs in attr_dicts]
        same = all(_equal(v, values[0]) for v in values[1:])
        if same and key not in varying_as_variables:
            common[key] = values[0]
        elif all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in values):
            varying[key] = [float(v) for v in values]
        else:
            common[key] = json.dumps(sorted({str(v) for v in values}))
    return common, varying


def _equal(a, b):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(np.asarray(a), np.asarray(b))
    return a == b


def _coord_attrs():
    return {
        "rho_init": dict(units="1", long_name="initial relative density of the slug"),
        "e": dict(units="1", long_name="coefficient of restitution"),
        "v0": dict(units="m s-1", long_name="impact speed of the slug"),
        "sample": dict(units="1", long_name="index of the output interval within each run"),
        "snapshot": dict(units="1", long_name="index of a profile snapshot"),
        "element": dict(units="1", long_name="element index from the impacted end"),
    }


def _profile_coordinate(points):
    """The ``profile`` coordinate: one label ``rho_init=R e=E v0=V`` per point, e.g. for ``.sel(profile=...)``."""
    from .grids import format_value

    labels = [f"rho_init={format_value(p[0])} e={format_value(p[1])} v0={format_value(p[2])}" for p in points]
    da = _da(np.asarray(labels, dtype=object), ("profile",), None,
             "grid point (rho_init, e, v0) whose profiles were recorded")
    del da.attrs["units"]
    return da


def slug_runs_to_dataset(runs, profile_points=()):
    """Stack ``sandsim.run_slug`` datasets into one ``(rho_init, e, v0)`` hypercube.

    Parameters
    ----------
    runs : list of xarray.Dataset
        One ``run_slug`` result per grid point; their ``rho_init``, ``e`` and
        ``v0`` attributes must span a full hypercube (a chunk: one rho_init,
        one e, several v0).
    profile_points : iterable of (rho_init, e, v0)
        Points whose ``velocity`` and ``rel_density`` profiles are kept.

    Returns
    -------
    xarray.Dataset
        Scalars on ``(rho_init, e, v0)``; ``p_target`` and ``time`` on
        ``(rho_init, e, v0, sample)``, NaN-padded; profiles on
        ``(profile, snapshot, element)``; attributes equal in every run as
        global attributes, per-run numbers (``t_bin``, ``n_steps``...) as
        variables.
    """
    import xarray as xr

    if not runs:
        raise ValueError("slug_runs_to_dataset() needs at least one run")
    keys = [(float(r.attrs["rho_init"]), float(r.attrs["e"]), float(r.attrs["v0"])) for r in runs]
    if len(set(keys)) != len(keys):
        raise ValueError("duplicate grid points among the runs")
    axes = [sorted({k[i] for k in keys}) for i in range(3)]
    shape = tuple(len(a) for a in axes)
    if np.prod(shape) != len(runs):
        raise ValueError(f"the runs do not span a full (rho_init, e, v0) hypercube: {len(runs)} runs, axes {axes}")
    index = {k: tuple(a.index(v) for a, v in zip(axes, k)) for k in keys}

    scalar_names = [n for n in runs[0].data_vars if runs[0][n].dims == ()]
    n_sample = max(r.sizes["time"] for r in runs)
    out = {}
    for name in scalar_names:
        arr = np.full(shape, np.nan)
        for k, r in zip(keys, runs):
            arr[index[k]] = float(r[name])
        out[name] = _da(arr, ("rho_init", "e", "v0"), **_units(runs[0][name]))
    p = np.full(shape + (n_sample,), np.nan)
    t = np.full(shape + (n_sample,), np.nan)
    for k, r in zip(keys, runs):
        n = r.sizes["time"]
        p[index[k] + (slice(0, n),)] = r["p_target"].values
        t[index[k] + (slice(0, n),)] = r["time"].values
    out["p_target"] = _da(p, ("rho_init", "e", "v0", "sample"), **_units(runs[0]["p_target"]),
                          comment="NaN past the end of the run; see time")
    n_samples = np.zeros(shape, dtype=np.int64)
    for k, r in zip(keys, runs):
        n_samples[index[k]] = r.sizes["time"]
    out["n_samples"] = _da(n_samples, ("rho_init", "e", "v0"), "1", "number of valid samples of p_target")

    common, varying = _split_attrs([dict(r.attrs) for r in runs], RUN_ATTRS)
    for grid_key in ("rho_init", "e", "v0"):
        common.pop(grid_key, None)
        varying.pop(grid_key, None)
    for name, values in varying.items():
        arr = np.full(shape, np.nan)
        for k, v in zip(keys, values):
            arr[index[k]] = v
        units, long_name = _run_attr_meaning(name)
        out[name] = _da(arr, ("rho_init", "e", "v0"), units, long_name)

    coords = {name: _da(np.asarray(axis), (name,), **_coord_attrs()[name])
              for name, axis in zip(("rho_init", "e", "v0"), axes)}
    coords["time"] = _da(t, ("rho_init", "e", "v0", "sample"), "s",
                         "time since impact (centre of the output interval); NaN past the end of the run")
    ds = xr.Dataset(out, coords=coords)
    ds = ds.merge(_slug_profiles(runs, keys, profile_points), compat="no_conflicts", join="outer",
                  combine_attrs="override")
    ds.attrs.update(common)
    return ds


def _units(da):
    return dict(units=da.attrs.get("units", "1"), long_name=da.attrs.get("long_name", da.name))


def _slug_profiles(runs, keys, profile_points):
    """velocity, rel_density, snapshot_time and X of the selected runs on a ``profile`` dim."""
    import xarray as xr

    wanted = {tuple(float(v) for v in p) for p in profile_points}
    chosen = [(k, r) for k, r in zip(keys, runs) if k in wanted and "velocity" in r]
    if not chosen:
        return xr.Dataset()
    n_snap = max(r.sizes["snapshot"] for _, r in chosen)
    n_el = max(r.sizes["X"] for _, r in chosen)
    m = len(chosen)
    vel = np.full((m, n_snap, n_el), np.nan)
    rho = np.full((m, n_snap, n_el), np.nan)
    snap_t = np.full((m, n_snap), np.nan)
    X = np.full((m, n_el), np.nan)
    for i, (_, r) in enumerate(chosen):
        s, n = r.sizes["snapshot"], r.sizes["X"]
        vel[i, :s, :n] = r["velocity"].values
        rho[i, :s, :n] = r["rel_density"].values
        snap_t[i, :s] = r["snapshot_time"].values
        X[i, :n] = r["X"].values
    c = _coord_attrs()
    r0 = chosen[0][1]
    return xr.Dataset(
        dict(
            velocity=_da(vel, ("profile", "snapshot", "element"), **_units(r0["velocity"])),
            rel_density=_da(rho, ("profile", "snapshot", "element"), **_units(r0["rel_density"])),
        ),
        coords=dict(
            profile=_profile_coordinate([k for k, _ in chosen]),
            profile_rho_init=_da(np.array([k[0] for k, _ in chosen]), ("profile",), **c["rho_init"]),
            profile_e=_da(np.array([k[1] for k, _ in chosen]), ("profile",), **c["e"]),
            profile_v0=_da(np.array([k[2] for k, _ in chosen]), ("profile",), **c["v0"]),
            snapshot_time=_da(snap_t, ("profile", "snapshot"), "s", "snapshot time since impact; NaN: no snapshot"),
            X=_da(X, ("profile", "element"), "m", "undeformed distance of the element centre from the impacted end"),
        ),
    )


# ---------------------------------------------------------------------------
# collecting chunks
# ---------------------------------------------------------------------------


def collect_slug(chunks, rho_init, e, v0, profile_points=()):
    """Assemble the requested slug grid from chunk datasets (or paths to them).

    Parameters
    ----------
    chunks : iterable of xarray.Dataset or path
        Outputs of :func:`slug_runs_to_dataset`; together they must hold every
        requested point (a point held by several chunks is taken from the first).
    rho_init, e, v0 : iterables of float
        The grid to assemble (sorted on output).
    profile_points : iterable of (rho_init, e, v0)
        Profiles to keep; each must be in some chunk.

    Returns
    -------
    xarray.Dataset with the layout of :func:`slug_runs_to_dataset`.
    """
    import xarray as xr

    axes = [sorted({float(v) for v in a}) for a in (rho_init, e, v0)]
    shape = tuple(len(a) for a in axes)
    datasets = [_open(c) for c in chunks]
    if not datasets:
        raise ValueError("collect_slug() needs at least one chunk")
    where = {}
    for ci, ds in enumerate(datasets):
        for i, r in enumerate(ds["rho_init"].values):
            for j, ee in enumerate(ds["e"].values):
                for k, v in enumerate(ds["v0"].values):
                    if not np.isnan(ds["I_t"].values[i, j, k]):
                        where.setdefault((float(r), float(ee), float(v)), (ci, i, j, k))
    missing = [(r, ee, v) for r in axes[0] for ee in axes[1] for v in axes[2] if (r, ee, v) not in where]
    if missing:
        raise ValueError(f"no chunk holds the grid point(s) (rho_init, e, v0) = {missing[:10]}"
                         + (f" and {len(missing) - 10} more" if len(missing) > 10 else ""))

    ref = datasets[0]
    # per-point numbers: a chunk's variables, and the run settings that a chunk holds as one attribute but
    # that differ between chunks (e.g. n_elements of e = 0.01 rows) or are a variable in another chunk
    common, varying = _split_attrs([dict(ds.attrs) for ds in datasets], ())
    per_point, units = [], {}
    for ds in datasets:
        for n in ds.data_vars:
            if ds[n].dims == ("rho_init", "e", "v0") and n != "n_samples" and n not in per_point:
                per_point.append(n)
                units[n] = _units(ds[n])
    for n in varying:
        if n not in per_point:
            per_point.append(n)
            units[n] = dict(zip(("units", "long_name"), _run_attr_meaning(n)))
    for n in per_point:
        common.pop(n, None)
    out = {n: np.full(shape, np.nan) for n in per_point}
    traces = {}
    for a, r in enumerate(axes[0]):
        for b, ee in enumerate(axes[1]):
            for c, v in enumerate(axes[2]):
                ci, i, j, k = where[(r, ee, v)]
                ds = datasets[ci]
                for n in per_point:
                    if n in ds.data_vars:
                        out[n][a, b, c] = ds[n].values[i, j, k]
                    elif isinstance(ds.attrs.get(n), numbers.Real):
                        out[n][a, b, c] = ds.attrs[n]
                valid = np.isfinite(ds["time"].values[i, j, k])
                traces[(a, b, c)] = (ds["p_target"].values[i, j, k][valid], float(ds["t_bin"].values[i, j, k]))
    t_record = max(levels.size * t_bin for levels, t_bin in traces.values())
    dt = common_time_step([t_bin for _, t_bin in traces.values()], t_record)
    n_out = common_time_count(t_record, dt)
    p = np.zeros(shape + (n_out + 1,))
    for index, (levels, t_bin) in traces.items():
        p[index] = on_time_axis(levels, t_bin, dt, n_out)
    variables = {n: _da(out[n], ("rho_init", "e", "v0"), **units[n]) for n in per_point}
    variables["p_target"] = _da(p, ("rho_init", "e", "v0", "time"), **_units(ref["p_target"]),
                                comment="on the common time axis (see time: the impulse I_t is kept); 0 after the "
                                        "run's end t_end, when the slug has left the target for good or come to rest "
                                        "on it (no load acts)")
    variables["time_step"] = time_step_variable(dt, "t_bin")
    coords = {name: _da(np.asarray(axis), (name,), **_coord_attrs()[name])
              for name, axis in zip(("rho_init", "e", "v0"), axes)}
    coords["time"] = time_coordinate(dt, n_out, "impact")
    result = xr.Dataset(variables, coords=coords)

    # profiles
    wanted = [tuple(float(x) for x in pnt) for pnt in profile_points]
    if wanted:
        pieces = []
        for pnt in wanted:
            piece = None
            for ds in datasets:
                if "profile" not in ds.dims:
                    continue
                hit = np.nonzero((ds["profile_rho_init"].values == pnt[0]) & (ds["profile_e"].values == pnt[1])
                                 & (ds["profile_v0"].values == pnt[2]))[0]
                if hit.size:
                    names = ["velocity", "rel_density", "snapshot_time", "X", "profile_rho_init", "profile_e",
                             "profile_v0"]
                    piece = ds[names].isel(profile=int(hit[0])).drop_vars("profile", errors="ignore")
                    break
            if piece is None:
                raise ValueError(f"no chunk holds the profiles of (rho_init, e, v0) = {pnt}")
            pieces.append(piece)
        n_snap = max(pc.sizes["snapshot"] for pc in pieces)
        n_el = max(pc.sizes["element"] for pc in pieces)
        prof = {}
        for name, dims in (("velocity", ("snapshot", "element")), ("rel_density", ("snapshot", "element")),
                           ("snapshot_time", ("snapshot",)), ("X", ("element",))):
            sizes = {"snapshot": n_snap, "element": n_el}
            arr = np.full((len(pieces),) + tuple(sizes[d] for d in dims), np.nan)
            for i, pc in enumerate(pieces):
                vals = pc[name].values
                arr[(i,) + tuple(slice(0, s) for s in vals.shape)] = vals
            prof[name] = _da(arr, ("profile",) + dims, **_units(pieces[0][name]))
        c = _coord_attrs()
        prof_ds = xr.Dataset(
            {k: prof[k] for k in ("velocity", "rel_density")},
            coords=dict(
                profile=_profile_coordinate(wanted),
                profile_rho_init=_da(np.array([pt[0] for pt in wanted]), ("profile",), **c["rho_init"]),
                profile_e=_da(np.array([pt[1] for pt in wanted]), ("profile",), **c["e"]),
                profile_v0=_da(np.array([pt[2] for pt in wanted]), ("profile",), **c["v0"]),
                snapshot_time=prof["snapshot_time"], X=prof["X"],
            ),
        )
        result = result.merge(prof_ds, compat="no_conflicts", join="outer", combine_attrs="override")

    common.pop("config_hash", None)
    common.pop("config", None)
    result.attrs.update(common)
    for ds in datasets:
        ds.close()
    return result


def _open(item):
    import xarray as xr

    if isinstance(item, xr.Dataset):
        return item
    try:
        return xr.load_dataset(item)
    except Exception as exc:
        raise OSError(f"cannot read {item}: {type(exc).__name__}: {exc}") from exc


_SHELL_ORDER = ("bare", "dry", "wet")

#: Run attributes of the charge scenes: name -> (units, long_name).  Each becomes a variable on ``shell``.
CHARGE_ATTRS = {
    "gamma": ("1", "ratio of specific heats of the detonation products"),
    "charge_mass": ("kg", "mass of the TNT charge"),
    "charge_radius": ("m", "radius of the TNT charge"),
    "charge_density": ("kg m-3", "density of the TNT charge"),
    "charge_specific_energy": ("J kg-1", "specific energy of the detonation products"),
    "ambient_pressure": ("Pa", "ambient pressure of the detonation products' equation of state (bare: 0, the "
                               "ambient is carried by the air)"),
    "shell_thickness": ("m", "thickness of the sand shell (bare: the value used to place the gauges like the "
                             "shells')"),
    "n_elements_gas": ("1", "number of elements of the detonation products"),
    "n_elements_sand": ("1", "number of elements of the sand shell (0: bare)"),
    "n_elements_air": ("1", "number of elements of the air (0: sand shells)"),
    "n_elements": ("1", "number of elements at the start"),
    "n_elements_final": ("1", "number of elements at the end (after merging)"),
    "n_merges": ("1", "number of element merges"),
    "merge_dt": ("s", "merge floor: elements whose stable step falls below this are merged"),
    "cfl": ("1", "Courant number"),
    "dt_growth": ("1", "largest ratio of consecutive time steps"),
    "volume_limit": ("1", "largest relative volume change of an element in one step"),
    "stiff_volume_fraction": ("1", "volume limit of consolidated sand as a fraction of volume_limit"),
    "implicit_stiffness": ("1", "1: the sand's elastic stress and artificial viscosity implicit in the velocity "
                                "update; 0: explicit"),
    "stiffness_theta": ("1", "the implicit elastic stress taken at x + theta dt v (acts only with "
                             "implicit_stiffness = 1)"),
    "viscosity_gas_linear": ("1", "linear artificial-viscosity coefficient in the gases"),
    "viscosity_gas_quadratic": ("1", "quadratic artificial-viscosity coefficient in the gases"),
    "viscosity_sand_linear": ("1", "linear artificial-viscosity coefficient in the sand"),
    "viscosity_sand_quadratic": ("1", "quadratic artificial-viscosity coefficient in the sand"),
    "air_density": ("kg m-3", "initial air density (bare)"),
    "air_specific_energy": ("J kg-1", "initial specific internal energy of the air (bare)"),
    "air_gamma": ("1", "ratio of specific heats of the air (bare)"),
    "rho_init": ("1", "initial relative density of the sand"),
    "e": ("1", "coefficient of restitution of the sand"),
    "kappa": ("Pa", "consolidation bulk modulus of the sand (Eq. 3.23)"),
    "sand_rho_init": ("1", "initial relative density of the sand"),
    "sand_e": ("1", "coefficient of restitution of the sand"),
    "sand_rho_solid": ("kg m-3", "density of the sand grains"),
    "sand_diameter": ("m", "sand grain diameter"),
    "sand_rho_crit": ("1", "critical (consolidated) relative density of the sand"),
    "sand_alpha": ("1", "Bagnold parameter alpha (Eq. 3.15)"),
    "sand_beta": ("1", "Bagnold parameter beta (Eq. 3.15)"),
    "sand_kappa": ("Pa", "consolidation bulk modulus of the sand (Eq. 3.23)"),
    "sand_pore_fluid_density": ("kg m-3", "density of the fluid filling the voids of the sand"),
    "sand_youngs_modulus": ("Pa", "Young's modulus of the consolidated sand (App. B1)"),
    "sand_poisson_ratio": ("1", "Poisson's ratio of the consolidated sand (App. B1)"),
    "sand_yield_strength": ("Pa", "yield strength of the consolidated sand (App. B1)"),
    "sand_friction": ("1", "friction constant of the consolidated sand (App. B1)"),
    "sand_ref_strain_rate": ("s-1", "reference strain rate of the consolidated sand (App. B1)"),
    "sand_rate_exponent": ("1", "rate exponent of the consolidated sand (App. B1)"),
    **{k: v for k, v in RUN_ATTRS.items() if k != "slug_length"},
}

#: Text run attributes of the charge scenes: name -> long_name.
CHARGE_TEXT_ATTRS = {
    "sand_consolidation": "consolidation model of the sand (empty: no sand)",
}

#: Shell-neutral long names of charge variables whose per-run long names differ between shells.
CHARGE_LONG_NAMES = {
    "I_s": "impulse per unit area at the gauge: Eq. 5.5 (sand, t_a to t_e) or Eq. 5.7 (bare, whole record)",
    "t_arrival": "arrival time at the gauge (sand front or air shock): sand, the sand's leading edge reaches the "
                 "gauge; bare, overpressure first above 1e-3 of ambient",
    "t_departure": "end of the load at the gauge: sand, the sand's trailing edge leaves the gauge; bare, end of the "
                   "positive phase (first negative overpressure)",
    "p_avg": "average pressure at the gauge: sand, I_s/(t_departure - t_arrival) (Eq. 5.6); bare, "
             "I_s_positive/(t_positive_end - t_arrival)",
}


#: Charge traces that hold averages over output intervals (rebinned conservatively on the common time axis).
CHARGE_BIN_AVERAGES = ("p_s", "p_d")
CHARGE_TRACE_COMMENT = ("on the common time axis (see time: the impulse is kept); 0 after the shell's t_end (sand: the "
                        "sheet has left every gauge; bare: the negative phase is over at every gauge, the overpressure "
                        "after it is taken as 0)")
CHARGE_FRONT_COMMENT = ("interpolated to the common time axis; at t = 0 the initial radius; NaN after the shell's "
                        "t_end (not computed)")
#: Initial radius of each front, from a charge run's attributes.
CHARGE_INITIAL_FRONTS = {
    "r_gas": lambda attrs: float(attrs["charge_radius"]),
    "r_trailing": lambda attrs: float(attrs["charge_radius"]),
    "r_shock": lambda attrs: float(attrs["charge_radius"]),
    "r_leading": lambda attrs: float(attrs["charge_radius"]) + float(attrs["shell_thickness"]),
}


def collect_charge(runs, sweep=()):
    """Stack ``sandsim.run_charge`` datasets along a ``shell`` dimension.

    Parameters
    ----------
    runs : mapping shell -> xarray.Dataset (or path), or a list of them
        Each with coords ``time`` and ``standoff`` and the attribute ``shell``;
        all with the same stand-offs.
    sweep : the swept inputs (keys of :data:`~sandsim.study.grids.CHARGE_SWEEP_KEYS`):
        each becomes a dimension, its values read from the runs' attributes;
        a shell needs a run at every combination of the keys that apply to it
        (the bare charge's one run per charge serves every sand value).

    Returns
    -------
    xarray.Dataset
        Per-gauge values on ``(shell, standoff)``; the per-gauge coordinates
        (``gauge_radius``, ``scaled_distance``) on ``standoff``, or on
        ``(shell, standoff)`` where the shells differ; traces on
        ``(shell, standoff, time)`` and fronts on ``(shell, time)``, with one
        common ``time`` axis (:func:`time_coordinate`): the pressures p_s and
        p_d as averages over its intervals (conservative, 0 after a shell's
        ``t_end``), the fronts interpolated to its times (their initial radii
        at t = 0, NaN after ``t_end``).  Variables a shell lacks (``r_shock``
        for sand shells, ``r_leading`` for the bare charge...) are NaN there.
        Numeric attributes that differ between shells become variables on
        ``shell``.  Swept inputs add their dimensions after ``shell`` (every
        variable of a shell's run then lies on them; the bare charge's repeat
        along the sand's); all runs share one time axis.
    """
    if isinstance(runs, dict):
        items = [(str(k), _open(v)) for k, v in runs.items()]
    else:
        items = [(str(ds.attrs.get("shell")), ds) for ds in map(_open, runs)]
    if not items:
        raise ValueError("collect_charge() needs at least one run")
    items.sort(key=lambda kv: (_SHELL_ORDER.index(kv[0]) if kv[0] in _SHELL_ORDER else 99, kv[0]))
    sweep = list(sweep)
    shells = list(dict.fromkeys(k for k, _ in items))
    standoffs = np.asarray(items[0][1]["standoff"].values, dtype=float)
    for shell, ds in items[1:]:
        if not np.array_equal(np.asarray(ds["standoff"].values, dtype=float), standoffs):
            raise ValueError(f"shell {shell!r} has stand-offs {ds['standoff'].values}, expected {standoffs}")
    t_bins = [_run_t_bin(ds) for _, ds in items]
    t_record = max(ds.sizes.get("time", 0) * t_bin for (_, ds), t_bin in zip(items, t_bins))
    dt = common_time_step(t_bins, t_record)
    n_out = common_time_count(t_record, dt)
    if not sweep:
        if len(shells) != len(items):
            raise ValueError(f"duplicate shells {[k for k, _ in items]}")
        return _collect_shells(items, standoffs, dt, n_out)
    return _collect_sweep(items, standoffs, dt, n_out, sweep)


def _sweep_value(ds, key):
    from .grids import CHARGE_SWEEP_ATTRS

    value = ds.attrs.get(CHARGE_SWEEP_ATTRS[key])
    return None if value is None else float(value)


def _collect_sweep(items, standoffs, dt, n_out, sweep):
    """One dataset per combination of the swept values, combined on their dims."""
    import itertools

    import xarray as xr

    from .grids import CHARGE_SWEEP_ATTRS, SAND_SWEEP_KEYS

    axes = {key: sorted({v for _, ds in items if (v := _sweep_value(ds, key)) is not None}) for key in sweep}
    empty = [key for key, values in axes.items() if not values]
    if empty:
        raise ValueError(f"no run records the swept input(s) {empty} (attributes "
                         f"{[CHARGE_SWEEP_ATTRS[k] for k in empty]})")
    shells = list(dict.fromkeys(k for k, _ in items))
    pieces = []
    for combo in itertools.product(*(axes[k] for k in sweep)):
        point = dict(zip(sweep, combo))
        chosen = []
        for shell in shells:
            applies = [k for k in sweep if shell != "bare" or k not in SAND_SWEEP_KEYS]
            hits = [ds for s, ds in items if s == shell and all(_sweep_value(ds, k) == point[k] for k in applies)]
            if len(hits) != 1:
                raise ValueError(f"shell {shell!r}: {len(hits)} runs at {point}, expected one")
            chosen.append((shell, hits[0]))
        piece = _collect_shells(chosen, standoffs, dt, n_out).drop_vars([k for k in sweep], errors="ignore")
        for key in reversed(sweep):
            units, long_name = CHARGE_ATTRS[CHARGE_SWEEP_ATTRS[key]]
            piece = piece.expand_dims({key: [point[key]]})
        pieces.append(piece)
    combined = xr.combine_by_coords(pieces, combine_attrs="drop_conflicts", data_vars="all", coords="different",
                                    compat="no_conflicts", join="outer")
    for key in sweep:
        units, long_name = CHARGE_ATTRS[CHARGE_SWEEP_ATTRS[key]]
        combined[key].attrs.update(units=units, long_name=long_name + " (swept)")
    combined["time_step"] = time_step_variable(dt, "t_bin")  # one axis for every run
    order = ["shell", *sweep]
    return combined.transpose(*order, ...)


def _collect_shells(items, standoffs, dt, n_out):
    """The runs of distinct shells (one each) on the common time axis (dt, n_out)."""
    import xarray as xr

    shells = [k for k, _ in items]
    t_bins = [_run_t_bin(ds) for _, ds in items]
    common_t = time_axis(dt, n_out)
    n_sh, n_so = len(items), standoffs.size

    names = []
    for _, ds in items:
        names.extend(n for n in ds.variables if n not in names and n not in ("time", "standoff"))
    out = {}
    for name in names:
        ref = next(ds[name] for _, ds in items if name in ds.variables)
        dims = ref.dims
        if not set(dims) <= {"standoff", "time"} or not np.issubdtype(ref.dtype, np.number):
            continue  # profiles or other extras are not part of the collected study
        sizes = {"standoff": n_so, "time": n_out + 1}
        keep_int = (np.issubdtype(ref.dtype, np.integer) and "time" not in dims
                    and all(name in ds.variables for _, ds in items))
        arr = np.full((n_sh,) + tuple(sizes[d] for d in dims), 0 if keep_int else np.nan,
                      dtype=ref.dtype if keep_int else float)
        for i, ((_, ds), t_bin) in enumerate(zip(items, t_bins)):
            if name not in ds.variables:
                continue
            vals = ds[name].transpose(*dims).values.astype(arr.dtype)
            if "time" not in dims:
                arr[i] = vals
            elif name in CHARGE_BIN_AVERAGES:
                arr[i] = on_time_axis(vals, t_bin, dt, n_out)
            else:
                arr[i] = _instantaneous(name, vals, ds, common_t)
        extra = {k: v for k, v in ref.attrs.items() if k not in ("units", "long_name")}
        if "time" in dims:
            extra["comment"] = (CHARGE_TRACE_COMMENT if name in CHARGE_BIN_AVERAGES else CHARGE_FRONT_COMMENT)
        out[name] = _da(arr, ("shell",) + dims, **_charge_units(name, items), **extra)
    per_gauge_coords = {}
    for name in [n for n in names if n in out and out[n].dims == ("shell", "standoff")
                 and any(n in ds.coords for _, ds in items)]:
        da = out.pop(name)
        same = bool(np.all(da.values == da.values[:1]))
        per_gauge_coords[name] = da.isel(shell=0, drop=True) if same else da
    so_ref = items[0][1]["standoff"]

    common, settings = _charge_settings(items)
    out.update(settings)
    coords = dict(
        shell=_da(np.asarray(shells, dtype=object), ("shell",), "1",
                  "charge configuration (bare, dry or wet sand shell)"),
        standoff=_da(standoffs, ("standoff",), so_ref.attrs.get("units", "m"),
                     so_ref.attrs.get("long_name", "stand-off from the surface of the undeformed shell")),
        time=time_coordinate(dt, n_out, "detonation"),
        **per_gauge_coords,
    )
    out["time_step"] = time_step_variable(dt, "t_bin")
    ds = xr.Dataset(out, coords=coords)
    ds.attrs.update(common)
    return ds


def _run_t_bin(ds):
    """A charge run's output interval [s]: its ``t_bin``, else the spacing of its interval centres."""
    if "t_bin" in ds.attrs:
        return float(ds.attrs["t_bin"])
    return 2.0 * float(ds["time"].values[0])


def _instantaneous(name, values, ds, times):
    """A front (an instantaneous value per output interval of one run) at the common ``times``: its initial
    value at t = 0, linear in between, NaN after the run's record."""
    initial = CHARGE_INITIAL_FRONTS.get(name)
    try:
        start = initial(ds.attrs) if initial is not None else values[..., 0]
    except KeyError:  # a run without its charge geometry: hold the first value
        start = values[..., 0]
    t_run = np.concatenate([[0.0], ds["time"].values])
    v_run = np.concatenate([[start], values])
    return np.interp(times, t_run, v_run, right=np.nan)


def _charge_units(name, items):
    """units and a long_name of variable ``name`` true for every collected shell."""
    having = [(shell, ds[name]) for shell, ds in items if name in ds.variables]
    units = {da.attrs.get("units", "1") for _, da in having}
    if len(units) > 1:
        raise ValueError(f"variable {name!r} has different units in the shells: "
                         + ", ".join(f"{shell}: {da.attrs.get('units')}" for shell, da in having))
    names = {}
    for shell, da in having:
        names.setdefault(da.attrs.get("long_name", name), []).append(shell)
    if len(names) == 1:
        long_name = next(iter(names))
    elif name in CHARGE_LONG_NAMES:
        long_name = CHARGE_LONG_NAMES[name]
    else:
        long_name = "; ".join(f"{', '.join(shells)}: {text}" for text, shells in names.items())
    missing = [shell for shell, ds in items if name not in ds.variables]
    if missing:
        long_name += f" ({', '.join(s for s, _ in having)} only; NaN for {', '.join(missing)})"
    return dict(units=units.pop(), long_name=long_name)


def _is_number(value):
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _charge_settings(items):
    """Global attributes (text equal in every shell) and the per-shell settings as variables on ``shell``.

    ``config`` and ``config_hash`` are left out: the collecting step writes those of the study; so is
    ``featureType`` (a run's gauges are one CF time series each; the stack over shells is not).
    """
    keys = []
    for _, ds in items:
        keys.extend(k for k in ds.attrs if k not in keys and k not in PROVENANCE_ATTRS
                    and k not in ("shell", "config", "config_hash", "featureType"))
    common, variables = {}, {}
    for key in keys:
        values = [ds.attrs.get(key) for _, ds in items]
        present = [v for v in values if v is not None]
        missing = [shell for (shell, _), v in zip(items, values) if v is None]
        suffix = f" (NaN for {', '.join(missing)})" if missing else ""
        if all(_is_number(v) for v in present):
            units, long_name = CHARGE_ATTRS.get(key, (None, f"run attribute {key} (units not known)"))
            all_int = not missing and all(isinstance(v, numbers.Integral) for v in present)
            arr = np.asarray(values if all_int else [math.nan if v is None else float(v) for v in values])
            attrs = dict(long_name=long_name + suffix)
            if units is not None:
                attrs["units"] = units
            variables[key] = _da(arr, ("shell",), **attrs)
        elif not missing and all(_equal(v, values[0]) for v in values[1:]):
            common[key] = values[0]
        else:
            long_name = CHARGE_TEXT_ATTRS.get(key, f"run attribute {key}")
            text = np.asarray(["" if v is None else str(v) for v in values], dtype=object)
            variables[key] = _da(text, ("shell",), None, long_name + (f" (empty for {', '.join(missing)})"
                                                                       if missing else ""))
            del variables[key].attrs["units"]
    return common, variables


def compress(ds, min_size=1000, complevel=4):
    """Ask netCDF for zlib compression of every variable larger than ``min_size`` values.

    Sets ``encoding`` in place (the NaN padding of the traces compresses to
    almost nothing) and returns ``ds``.
    """
    for name in ds.variables:
        if ds[name].size >= min_size and np.issubdtype(ds[name].dtype, np.number):
            ds[name].encoding.update(zlib=True, complevel=complevel)
    return ds
