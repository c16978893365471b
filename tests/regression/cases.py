"""Regression cases: small, fast runs of every scene through the public interface.

Each case is a scene name and its keyword inputs (JSON-serialisable, so that
the generator can record them in the stored file).  :func:`run_case` runs one
and returns an ``xarray.Dataset`` holding only the numbers to guard:

* every numeric data variable and coordinate of the scene's dataset
  (traces, scalars, profiles, energy-ledger entries);
* every numeric attribute of the scene's dataset as a scalar variable
  ``attr_<name>`` (``attr_n_steps``: the step count, compared exactly, like
  every integer variable), except timing and provenance (``wall_time_s``,
  versions, git, dates);
* for Sod and Noh (which return a tuple): the element centres, density and
  pressure, and the numeric run statistics (``stats_*``, the energy ledger as
  a vector), again without ``wall_time_s``.

Non-numeric attributes (units, long names, titles) are dropped.

The charges run to a short *fixed* end time, not to their stop criterion.
:func:`run_charge_to` is the one place that knows how: today it wraps
``sandsim.workprecision.fixed_end_time``; a refactor may swap it for a keyword
of ``run_charge`` without touching the stored data.
"""

from __future__ import annotations

import copy
import json

import numpy as np
import xarray as xr

import sandsim
from sandsim.scenes import gas_verification

# ---------------------------------------------------------------------------
# the table
# ---------------------------------------------------------------------------

SLUG_MESH = 60
BARE_T_END = 2.0e-4
"""Fixed end time [s] of the bare charge: the air shock has passed both gauges (0.1 and
0.3 m: arrival at 0.07 and 0.17 ms) and the positive phase is over at the first."""
SAND_T_END = 4.0e-4
"""Fixed end time [s] of the dry and wet charges: the products have pushed the shell out and
its leading edge has reached the 0.05 m gauge (dry: the 0.1 m one too)."""

CASES = {
    "slug_loose": dict(scene="slug", kwargs=dict(rho_init=0.1, e=0.9, v0=500.0, n_elements=SLUG_MESH)),
    "slug_dense": dict(scene="slug", kwargs=dict(rho_init=0.6, e=0.01, v0=500.0, n_elements=SLUG_MESH)),
    "slug_loose_thin_front": dict(scene="slug", kwargs=dict(rho_init=0.1, e=0.01, v0=100.0, n_elements=SLUG_MESH)),
    "slug_viscous": dict(scene="slug", kwargs=dict(rho_init=0.1, e=0.9, v0=500.0, n_elements=SLUG_MESH,
                                                  viscosity=dict(linear=0.2, quadratic=2.0))),
    "charge_bare": dict(scene="charge", kwargs=dict(shell="bare", standoffs=[0.1, 0.3], n_elements_gas=30,
                                                   n_elements_air=120, n_snapshots=200, t_end=BARE_T_END)),
    # the merge floors and viscosity the stored data were made with (the dry and wet defaults have since moved;
    # a given merge floor runs at SolverSettings' CFL 0.5, as the stored data did)
    "charge_dry": dict(scene="charge", kwargs=dict(shell="dry", standoffs=[0.05, 0.1], n_elements_gas=20,
                                                  n_elements_sand=40, n_snapshots=200, t_end=SAND_T_END,
                                                  merge_dt=8.75e-8, viscosity=dict(linear=0.2, quadratic=2.0))),
    "charge_wet": dict(scene="charge", kwargs=dict(shell="wet", standoffs=[0.05, 0.1], n_elements_gas=20,
                                                  n_elements_sand=40, n_snapshots=200, t_end=SAND_T_END,
                                                  merge_dt=5e-8)),
    "sod": dict(scene="sod", kwargs=dict(n_elements=100)),
    "noh": dict(scene="noh", kwargs=dict(n_elements=100)),
}
"""name -> scene ("slug", "charge", "sod", "noh") and its keyword inputs.

Charges: ``t_end`` is the fixed end time (see :func:`run_charge_to`).
Slug: ``viscosity`` is given as the ``ArtificialViscosity`` fields."""

EXCLUDED_ATTRS = ("wall_time_s", "compile_time_s")
"""Numeric attributes (and Sod/Noh statistics) that are timing, not results; so is any
name ending in ``_time_s`` (machine seconds)."""
EXCLUDED_ATTR_WORDS = ("version", "git", "date", "history", "clock")
"""Attributes whose name contains one of these are provenance, not results."""


def case_inputs(name):
    """The case's scene and inputs as a JSON string (recorded in the stored file)."""
    return json.dumps(CASES[name], sort_keys=True)


# ---------------------------------------------------------------------------
# running
# ---------------------------------------------------------------------------


def run_charge_to(t_end, **kw):
    """``sandsim.run_charge(**kw)`` run to the fixed end time ``t_end`` [s] (no stop criterion)."""
    return sandsim.run_charge(t_end=t_end, stop="time", **kw)


def _numeric_attr(value):
    if isinstance(value, (bool, np.bool_)):
        return np.int64(value)
    if isinstance(value, (int, np.integer)):
        return np.int64(value)
    if isinstance(value, (float, np.floating)):
        return np.float64(value)
    return None


def _is_timing(key):
    return key in EXCLUDED_ATTRS or key.endswith("_time_s")


def _guard_attr(key):
    return not _is_timing(key) and not any(w in key.lower() for w in EXCLUDED_ATTR_WORDS)


def _guarded(ds):
    """Numeric variables and coordinates of a scene dataset, numeric attributes as ``attr_*`` scalars."""
    out = xr.Dataset()
    for name, var in ds.variables.items():
        if not np.issubdtype(var.dtype, np.number):
            continue
        values = np.asarray(var.values)
        values = values.astype(np.int64) if np.issubdtype(values.dtype, np.integer) else values.astype(np.float64)
        if name in ds.coords:
            out = out.assign_coords({name: (var.dims, values)})
        else:
            out[name] = (var.dims, values)
    for key, value in ds.attrs.items():
        v = _numeric_attr(value)
        if v is not None and _guard_attr(key):
            out[f"attr_{key}"] = ((), v)
    return out


def _gas_dataset(result):
    x, rho, p, stats = result
    out = xr.Dataset(
        data_vars=dict(density=("element", np.asarray(rho, dtype=np.float64)),
                       pressure=("element", np.asarray(p, dtype=np.float64))),
        coords=dict(x=("element", np.asarray(x, dtype=np.float64))),
    )
    for key, value in stats.items():
        if _is_timing(key):
            continue
        v = _numeric_attr(value)
        if v is not None:
            out[f"stats_{key}"] = ((), v)
        elif isinstance(value, np.ndarray):
            out[f"stats_{key}"] = (f"stats_{key}_index", value.astype(np.float64))
    return out


def run_case(name):
    """Run case ``name`` and return the dataset of guarded numbers (float64 / int64)."""
    case = CASES[name]
    kw = copy.deepcopy(case["kwargs"])
    scene = case["scene"]
    if scene == "slug":
        if "viscosity" in kw:
            kw["viscosity"] = sandsim.ArtificialViscosity(**kw["viscosity"])
        return _guarded(sandsim.run_slug(**kw))
    if scene == "charge":
        t_end = kw.pop("t_end")
        if "merge_dt" in kw:
            kw["settings"] = sandsim.SolverSettings(merge_dt=kw.pop("merge_dt"))
        if "viscosity" in kw:
            kw["gas_viscosity"] = kw["sand_viscosity"] = sandsim.ArtificialViscosity(**kw.pop("viscosity"))
        return _guarded(run_charge_to(t_end, **kw))
    if scene == "sod":
        return _gas_dataset(gas_verification.run_sod(**kw))
    if scene == "noh":
        return _gas_dataset(gas_verification.run_noh(**kw))
    raise ValueError(f"unknown scene {scene!r} in case {name!r}")


# ---------------------------------------------------------------------------
# comparison
# ---------------------------------------------------------------------------

RTOL = 1e-10
"""Tolerance: relative to the variable's largest finite |stored value|."""

ROUND_OFF_VARIABLES = ("energy_balance_error", "momentum_balance_error", "structure_energy_balance_error")
"""Balances that are round-off by construction (fractions of the initial energy or momentum, ~1e-12): their
value is the round-off itself, so they are compared absolutely, to ``ROUND_OFF_ATOL``."""
ROUND_OFF_ATOL = 1e-9

CASE_RTOL = {"charge_wet": (1e-2, 1e-6)}
"""Cases whose numbers follow last-bit differences of the math library, (rtol, round-off atol).  The wet shell
merges elements: on two CPUs whose libm takes different code paths (pow, log) the same commit gave 5271 and
5263 steps, I_s 4.7e-6 apart, traces up to 0.36 % apart and energy balances 6.4e-9 apart; the case is compared
to 1 % (its step count too, its balance to 1e-6) so that it holds on any machine and still catches a change of
the physics."""


def tolerance(name):
    """(rtol, step-count rtol, round-off atol) of case ``name``."""
    if name in CASE_RTOL:
        rtol, atol = CASE_RTOL[name]
        return rtol, rtol, atol
    return RTOL, 0.0, ROUND_OFF_ATOL


def compare(stored, new, rtol=RTOL, atol=ROUND_OFF_ATOL):
    """Compare two guarded datasets; returns ``(rows, failures)``.

    ``rows``: one ``(variable, max_rel_diff, note)`` per variable of either
    dataset (``max_rel_diff`` is max |new - stored| / max |stored| over the
    finite entries; absolute when the stored values are all zero; NaN when not
    comparable).  ``failures``: the rows that break the contract, i.e. a
    variable missing or extra, a different shape or dimensions, NaN/inf in
    different places, an integer variable not equal, or a float variable off
    by more than ``rtol``.
    """
    rows, failures = [], []
    names = sorted(set(stored.variables) | set(new.variables))
    for name in names:
        if name not in new.variables:
            row = (name, np.nan, "missing from the new run")
            rows.append(row), failures.append(row)
            continue
        if name not in stored.variables:
            row = (name, np.nan, "not in the stored data")
            rows.append(row), failures.append(row)
            continue
        a = np.asarray(stored[name].values)
        b = np.asarray(new[name].values)
        if a.shape != b.shape or stored[name].dims != new[name].dims:
            row = (name, np.nan, f"shape {dict(zip(stored[name].dims, a.shape))} stored, "
                                 f"{dict(zip(new[name].dims, b.shape))} new")
            rows.append(row), failures.append(row)
            continue
        if (np.issubdtype(a.dtype, np.integer) or np.issubdtype(b.dtype, np.integer)) and not (
                rtol > RTOL and name in ("attr_n_steps", "stats_n_steps")):
            diff = float(np.max(np.abs(a.astype(np.float64) - b.astype(np.float64)))) if a.size else 0.0
            scale = float(np.max(np.abs(a))) if a.size else 0.0
            rel = diff / scale if scale > 0 else diff
            note = "exact" if diff == 0 else f"integer differs (stored {a.tolist()}, new {b.tolist()})"
            row = (name, rel, note)
            rows.append(row)
            if diff != 0:
                failures.append(row)
            continue
        a = a.astype(np.float64)
        b = b.astype(np.float64)
        fa = np.isfinite(a)
        # NaN where NaN was, +inf / -inf where the same infinity was
        bad = (np.isnan(a) != np.isnan(b)) | (np.isinf(a) != np.isinf(b)) | (np.isinf(a) & (a != b))
        if np.any(bad):
            n_bad = int(np.count_nonzero(bad))
            row = (name, np.nan, f"NaN/inf in different places ({n_bad} entries)")
            rows.append(row), failures.append(row)
            continue
        if not np.any(fa):
            rows.append((name, 0.0, "no finite values"))
            continue
        diff = float(np.max(np.abs(a[fa] - b[fa])))
        if name in ROUND_OFF_VARIABLES:
            row = (name, diff, f"absolute (a round-off measure, to {atol:g})")
            rows.append(row)
            if not diff <= atol:
                failures.append(row)
            continue
        scale = float(np.max(np.abs(a[fa])))
        rel = diff / scale if scale > 0 else diff
        row = (name, rel, "" if scale > 0 else "absolute (stored all zero)")
        rows.append(row)
        if not rel <= rtol:
            failures.append(row)
    return rows, failures


# ---------------------------------------------------------------------------
# storage: the scalars of a case packed into two vectors (HDF5 spends ~1 kB on
# every variable; a case has ~50 scalars), unpacked on reading
# ---------------------------------------------------------------------------

PACKED = {"float": ("scalars_float", "scalar_float"), "int": ("scalars_int", "scalar_int")}


def pack(ds):
    """Dataset to store: 0-d variables gathered into ``scalars_float(scalar_float)`` and
    ``scalars_int(scalar_int)`` (coordinates: the variable names)."""
    scalars = [v for v in ds.data_vars if ds[v].ndim == 0]
    out = ds.drop_vars(scalars)
    for kind, (var, dim) in PACKED.items():
        names = [v for v in scalars if (ds[v].dtype.kind == "i") == (kind == "int")]
        dtype = np.int64 if kind == "int" else np.float64
        out[var] = (dim, np.array([ds[v].values for v in names], dtype=dtype))
        out = out.assign_coords({dim: (dim, np.array(names, dtype=object))})
    return out


def unpack(stored):
    """Inverse of :func:`pack`."""
    out = stored.drop_vars([name for pair in PACKED.values() for name in pair])
    for var, dim in PACKED.values():
        for name, value in zip(stored[dim].values, stored[var].values):
            out[str(name)] = ((), value)
    return out


def format_rows(rows):
    """A table of ``compare`` rows."""
    width = max([len(r[0]) for r in rows] + [8])
    lines = [f"{'variable':<{width}}  {'max rel diff':>12}  note"]
    for name, rel, note in rows:
        lines.append(f"{name:<{width}}  {rel:12.3e}  {note}")
    return "\n".join(lines)
