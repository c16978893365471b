"""Choosing the library defaults from the work-precision study.

:func:`run_default_candidates` runs the library defaults of each family and,
in the full study, a few meshes off the ladder (charges: the gas and the
sand/air refined separately, with their merge floors), and measures their
errors against the ladder's references.  :func:`choose_defaults` picks the
cheapest case, ladder or candidate, with every trusted QoI within the
tolerance; the library defaults (``DEFAULT_N_ELEMENTS``/``DEFAULT_CFL`` of
the slug, ``DEFAULT_MESH`` of the charges) are that choice, and the study
reports their measured error and time.  :func:`choose_slug_defaults` makes the
one joint choice the slug scene needs.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import xarray as xr

from ... import SolverSettings
from ...scenes.charge import CHARGE_SAND_VISCOSITY, LOW_CHARGE_VISCOSITY
from .cases import log_line, median_call
from .families import STANDOFFS, VERIFICATION_FAMILIES, qoi_values
from .references import DEFAULT_TOLERANCE, relative_change

SELECTION_MARGIN = 0.95
"""A case qualifies for the defaults with every trusted error within this fraction of the
tolerance (0.95 %): the reference is itself an estimate, and a case at 0.99 % is not a
setting that keeps 1 % when the reference moves by a few hundredths of a percent."""
TIME_TIE = 1.10
"""Qualifying cases within this factor of the cheapest one's wall time are tied (the
machine's timing noise); among tied cases the most accurate is chosen."""


def _within_here_and_finer(err, wall, limit):
    """(option, level) mask: error within ``limit`` there and at every finer level run with that option."""
    ran = np.isfinite(err) & np.isfinite(wall)
    within = ran & (err <= limit)
    return within & np.flip(np.cumprod(np.flip(within | ~ran, axis=1), axis=1), axis=1).astype(bool)


class _Case(NamedTuple):
    """One case the defaults are chosen among: a ladder (option, level) or a candidate (level -1)."""

    name: str
    level: int
    n_elements: float
    cfl: float
    merge_dt: float
    wall_time: float
    error: float
    qualifies: bool


def _cheapest(cases):
    """The choice among ``cases`` (:class:`_Case`) and whether one qualified.

    The cheapest qualifying case, except that qualifying cases within
    :data:`TIME_TIE` of its time are tied and the most accurate of them wins;
    with none qualifying, the most accurate case.
    """
    good = [c for c in cases if c.qualifies]
    if not good:
        return min(cases, key=lambda c: c.error), 0
    t_min = min(c.wall_time for c in good)
    return min((c for c in good if c.wall_time <= TIME_TIE * t_min), key=lambda c: c.error), 1


def choose_slug_defaults(ds, tolerance=None, families=("loose_slug", "dense_slug")):
    """One setting for the slug scene: the cheapest ladder case that meets the tolerance for every slug family.

    ``run_slug`` has one default mesh and CFL for every (ρ̄_init, e, v0), so
    the loose and the dense slug are chosen jointly: a ladder (option, level)
    qualifies when every family's trusted errors are within the selection
    limit there and at every finer level; its cost is the sum of the
    families' wall times.  Returns a dataset of scalars ``slug_chosen_*`` and
    ``slug_library_default_is_chosen`` (whether the choice is the library's
    ``DEFAULT_N_ELEMENTS`` at ``DEFAULT_CFL``).
    """
    from ...scenes.slug import DEFAULT_CFL, DEFAULT_N_ELEMENTS

    tolerance = ds.attrs.get("tolerance", DEFAULT_TOLERANCE) if tolerance is None else tolerance
    limit = SELECTION_MARGIN * tolerance
    fams = [f for f in families if f in ds.family.values]
    if not fams:
        return xr.Dataset()
    err = np.stack([ds.max_rel_error.sel(family=f).values for f in fams])
    wall = np.stack([ds.wall_time.sel(family=f).values for f in fams])
    ok = np.all([_within_here_and_finer(err[i], wall[i], limit) for i in range(len(fams))], axis=0)
    ran = np.all(np.isfinite(err) & np.isfinite(wall), axis=0)
    cases = [_Case(str(ds.option.values[j]), int(k), float(ds.n_elements.sel(family=fams[0]).values[j, k]),
                   float(ds.cfl.sel(family=fams[0]).values[j, k]), 0.0, float(wall[:, j, k].sum()),
                   float(err[:, j, k].max()), bool(ok[j, k])) for j, k in zip(*np.nonzero(ran))]
    best, within = _cheapest(cases)
    n_el, cfl = best.n_elements, best.cfl

    def scalar(value, units, long_name):
        return xr.DataArray(value, attrs=dict(units=units, long_name=long_name))

    return xr.Dataset(dict(
        slug_chosen_option=xr.DataArray(best.name, attrs=dict(
            units="", long_name=f"slug scene: cheapest ladder option with every slug family within "
                                f"{SELECTION_MARGIN * tolerance:g} (joint choice of {', '.join(fams)})")),
        slug_chosen_level=scalar(best.level, "1", "its level"),
        slug_chosen_n_elements=scalar(n_el, "1", "its element count"),
        slug_chosen_cfl=scalar(cfl, "1", "its CFL number"),
        slug_chosen_wall_time=scalar(best.wall_time, "s", "its wall time summed over the slug families"),
        slug_chosen_max_rel_error=scalar(best.error, "1", "its largest trusted relative error over the slug families"),
        slug_chosen_within_tolerance=scalar(int(within), "1", "1: meets the selection limit"),
        slug_library_default_is_chosen=scalar(int(n_el == DEFAULT_N_ELEMENTS and math.isclose(cfl, DEFAULT_CFL)), "1",
                                              "1: the choice is run_slug's DEFAULT_N_ELEMENTS at DEFAULT_CFL"),
    ))


def choose_defaults(ds, tolerance=None):
    """For each scene family, the cheapest case whose every trusted QoI is within ``tolerance``.

    The cases are the ladder's (option, level) pairs and, where the dataset
    has them, the candidates of :func:`run_default_candidates`.  A ladder case
    qualifies when its largest relative error over the trusted QoIs is within
    the tolerance *and stays so at every finer level of the same option
    set*: an option whose error grows under refinement (a coarse mesh that
    is accurate by a cancellation of errors) is not a setting to rely on.
    A candidate qualifies by its own error.  "Within" means within
    :data:`SELECTION_MARGIN` × ``tolerance``; cost is the median warm wall
    time, with near-ties (:data:`TIME_TIE`) going to the more accurate case.
    The verification families (Sod, Noh) are left out.  Returns a dataset on
    ``family`` with the choice, its error, time, CFL and merge floor, and the
    library defaults' error and time (the
    ``library_defaults`` candidate; without candidates, the ladder's default
    option at the paper-mesh level).  Where no case qualifies,
    ``chosen_within_tolerance`` is 0 and the most accurate case is reported.
    """
    tolerance = ds.attrs.get("tolerance", DEFAULT_TOLERANCE) if tolerance is None else tolerance
    limit = SELECTION_MARGIN * tolerance
    fams = ds.family.values
    out = {k: [] for k in ("option", "level", "n_elements", "wall_time", "max_rel_error", "within", "default_wall_time",
                           "default_max_rel_error", "default_within", "n_untrusted", "speedup", "cfl", "merge_dt",
                           "is_library")}
    has_candidates = "candidate" in ds.dims
    for f in fams:
        if f in VERIFICATION_FAMILIES:  # no scene default to choose
            for key, value in dict(option="(verification problem)", level=-1, within=0, default_within=0, is_library=0,
                                   n_untrusted=0).items():
                out[key].append(value)
            for key in ("n_elements", "wall_time", "max_rel_error", "default_wall_time", "default_max_rel_error",
                        "speedup", "cfl", "merge_dt"):
                out[key].append(math.nan)
            continue
        err = ds.max_rel_error.sel(family=f).values  # option, level
        wall = ds.wall_time.sel(family=f).values
        ran = np.isfinite(err) & np.isfinite(wall)
        ok = _within_here_and_finer(err, wall, limit)
        cases = []
        for j, k in zip(*np.nonzero(ran)):
            cases.append(_Case(str(ds.option.values[j]), int(k), float(ds.n_elements.sel(family=f).values[j, k]),
                          float(ds.cfl.sel(family=f).values[j, k]) if "cfl" in ds else math.nan,
                          float(ds.merge_dt.sel(family=f).values[j, k]) if "merge_dt" in ds else math.nan,
                          float(wall[j, k]), float(err[j, k]), bool(ok[j, k])))
        library = None
        if has_candidates:
            for i in np.nonzero(ds.candidate_family.values == f)[0]:
                e, t = float(ds.candidate_max_rel_error.values[i]), float(ds.candidate_wall_time.values[i])
                if not (np.isfinite(e) and np.isfinite(t)):
                    continue
                case = _Case(str(ds.candidate.values[i]).split(":", 1)[1], -1,
                             float(ds.candidate_n_elements.values[i]), float(ds.candidate_cfl.values[i]),
                             float(ds.candidate_merge_dt.values[i]), t, e, e <= limit)
                cases.append(case)
                if int(ds.candidate_is_library_default.values[i]):
                    library = case
        if library is None:
            kd = int(ds.default_level.sel(family=f))
            jd = list(ds.option.values).index("default")
            library = _Case("default", kd, math.nan, math.nan, math.nan, float(wall[jd, kd]), float(err[jd, kd]),
                            bool(err[jd, kd] <= limit))
        best, within_flag = _cheapest(cases)
        out["option"].append(best.name)
        out["level"].append(best.level)
        out["n_elements"].append(best.n_elements)
        out["cfl"].append(best.cfl)
        out["merge_dt"].append(best.merge_dt)
        out["wall_time"].append(best.wall_time)
        out["max_rel_error"].append(best.error)
        out["within"].append(within_flag)
        out["default_wall_time"].append(library.wall_time)
        out["default_max_rel_error"].append(library.error)
        out["default_within"].append(int(library.error <= tolerance))
        out["n_untrusted"].append(int(np.count_nonzero(np.isfinite(ds.reference.sel(family=f).values)
                                                       & (ds.trusted.sel(family=f).values == 0))))
        out["speedup"].append(float(library.wall_time / best.wall_time))
        # the ladder's default option at the library's mesh and CFL is the library defaults too
        same_setup = (best.name == "default" and library.name == LIBRARY_DEFAULTS
                      and best.n_elements == library.n_elements and math.isclose(best.cfl, library.cfl))
        out["is_library"].append(int(best is library or best.name == LIBRARY_DEFAULTS or same_setup))
    D = ("family",)

    def var(data, units, long_name):
        return xr.DataArray(np.asarray(data), dims=D, attrs=dict(units=units, long_name=long_name))

    return xr.Dataset(dict(
        chosen_option=var(out["option"], "", f"cheapest case (ladder option set, or candidate) with every trusted QoI "
                          f"within {tolerance:g} of the reference (ladder: at this and every finer level of the "
                          "option)"),
        chosen_level=var(out["level"], "1", "its ladder level (-1: a candidate off the ladder)"),
        chosen_n_elements=var(out["n_elements"], "1", "its element count"),
        chosen_cfl=var(out["cfl"], "1", "its CFL number"),
        chosen_merge_dt=var(out["merge_dt"], "s", "its merge floor (0: never merge)"),
        chosen_wall_time=var(out["wall_time"], "s", "its median warm wall time"),
        chosen_max_rel_error=var(out["max_rel_error"], "1", "its largest relative error over the trusted QoIs"),
        chosen_within_tolerance=var(out["within"], "1",
                                    "1: meets the tolerance; 0: nothing did, the most accurate case is given"),
        library_default_wall_time=var(out["default_wall_time"], "s", "wall time of the library defaults"),
        library_default_max_rel_error=var(out["default_max_rel_error"], "1",
                                          "largest relative error of the library defaults"),
        library_default_within_tolerance=var(out["default_within"], "1", "1: the library defaults meet the tolerance"),
        n_untrusted=var(out["n_untrusted"], "1", "quantities excluded from the criterion (unresolved by the ladder)"),
        chosen_speedup=var(out["speedup"], "1",
                           "library-default wall time over the chosen case's (1: the defaults are the choice)"),
        chosen_is_library_default=var(out["is_library"], "1", "1: the chosen case is the library defaults"),
    ), coords=dict(family=ds.family))


LIBRARY_DEFAULTS = "library_defaults"
SAND_CANDIDATES = tuple((100, n, m, CHARGE_SAND_VISCOSITY) for n in (600, 800) for m in (2e-8, 1.5e-8, 1e-8)) + tuple(
    (n_gas, n, m, LOW_CHARGE_VISCOSITY)
    for n_gas, n, m in ((25, 200, 8e-8), (25, 300, 5e-8), (25, 400, 4e-8), (50, 400, 4e-8)))
"""(n_elements_gas, n_elements_sand, merge_dt [s], viscosity of gas and sand) tried for
the dry and wet shells: the paper's 100 gas elements with finer sand meshes and floors (the
shells' errors come from the sand mesh and the merge floor, not from the gas), and coarse
meshes with the halved viscosity (0.1, 1.0), which thins the dry shell's compaction front."""
BARE_CANDIDATES = ((200, 1.0e-3), (300, 1.0e-3), (400, 1.0e-3), (300, 0.7e-3), (400, 0.7e-3))
"""(n_elements_gas, air spacing [m]) tried for the bare charge: its i_so error
comes from the TNT mesh (100 gas elements: 2.4 % at any air spacing).  The
library default (``DEFAULT_MESH["bare"]``: 400 gas, 0.55 mm air) is the
cheapest with p_so_peak, i_so and t_arrival within 1 % of the finite-volume
reference at every stand-off; it is measured as the library defaults."""


def default_candidates(family, quick=False):
    """(name, description, scene keyword arguments) of the runs measured against the ladder's references.

    Always the library defaults (the scene called with the family's parameters
    only); in the full study also the charge meshes of :data:`SAND_CANDIDATES`
    and :data:`BARE_CANDIDATES`.
    """
    lib = [(LIBRARY_DEFAULTS, "library defaults", {})]
    if quick or family.kind != "charge":
        return lib
    from ...scenes.charge import DEFAULT_MESH

    shell = family.params["shell"]
    out = list(lib)
    if shell == "bare":
        from ...scenes.charge import air_element_count

        for n_gas, spacing in BARE_CANDIDATES:
            n_air = air_element_count(spacing, STANDOFFS)
            out.append((f"bare_gas{n_gas}_air{spacing * 1e3:g}mm", f"{n_gas} gas, {spacing * 1e3:g} mm air "
                        f"({n_air} elements), the library's merge rule",
                        dict(n_elements_gas=n_gas, n_elements_air=n_air)))
    else:
        lib_mesh = DEFAULT_MESH[shell]
        for n_gas, n_sand, merge, visc in SAND_CANDIDATES:
            if ((n_gas, n_sand) == (lib_mesh.n_elements_gas, lib_mesh.n_elements_sand)
                    and math.isclose(merge, lib_mesh.merge_dt) and visc == lib_mesh.sand_viscosity):
                continue  # the library defaults themselves
            q = f"{visc.linear:g}, {visc.quadratic:g}"
            out.append((f"{shell}_gas{n_gas}_sand{n_sand}_merge{merge:g}_q{q.replace(', ', '_')}",
                        f"{n_gas} gas + {n_sand} sand, merge_dt {merge:g} s, viscosity ({q})",
                        dict(n_elements_gas=n_gas, n_elements_sand=n_sand, settings=SolverSettings(merge_dt=merge),
                             gas_viscosity=visc, sand_viscosity=visc)))
    return out


def run_default_candidates(families, ds, repeats=3, quick=False, log=None):
    """Run :func:`default_candidates` of the slug and charge families; errors vs ``ds.reference``.

    Returns a dataset on ``candidate`` (and ``candidate × quantity``): the
    family, the mesh and settings, the median warm wall time of ``repeats``
    calls, the steps, and the relative error of each QoI against the ladder's
    reference, with its maximum over the family's trusted QoIs.
    """
    from ... import run_charge, run_slug

    labels = list(ds.quantity.values)
    rows = []
    for fam in families:
        if fam.kind not in ("slug", "charge") or fam.name not in ds.family.values:
            continue
        ref = ds.reference.sel(family=fam.name)
        ref_rich = ds.reference_richardson.sel(family=fam.name) if "reference_richardson" in ds else ref
        trusted = ds.trusted.sel(family=fam.name)
        for name, description, over in default_candidates(fam, quick):
            if fam.kind == "slug":
                call = functools.partial(run_slug, **fam.params, record_profiles=False, **over)
            else:
                call = functools.partial(run_charge, **fam.params, standoffs=STANDOFFS, n_snapshots=0, **over)
            wall, out = median_call(call, repeats)
            values = qoi_values(fam, out)
            err = np.full(len(labels), np.nan)
            err_rich = np.full(len(labels), np.nan)
            for lab, v in values.items():
                err[labels.index(lab)] = float(relative_change(v, float(ref.sel(quantity=lab))))
                err_rich[labels.index(lab)] = float(relative_change(v, float(ref_rich.sel(quantity=lab))))
            use = err[(trusted.values == 1) & np.isfinite(err)]
            a = out.attrs
            n_outer = int(a.get("n_elements_sand", 0)) + int(a.get("n_elements_air", 0))
            rows.append(dict(name=f"{fam.name}:{name}", family=fam.name, description=description,
                             library=name == LIBRARY_DEFAULTS, wall=wall, steps=int(a["n_steps"]),
                             n_elements=int(a["n_elements"]), n_gas=int(a.get("n_elements_gas", 0)), n_outer=n_outer,
                             cfl=float(a["cfl"]), merge_dt=float(a.get("merge_dt", 0.0)), err=err, err_rich=err_rich,
                             max_err=float(use.max()) if use.size else math.nan,
                             worst=str(labels[int(np.nanargmax(np.where((trusted.values == 1), err, np.nan)))])
                             if use.size else ""))
            log_line(log, f"[defaults] {rows[-1]['name']}: {wall:.3f} s, max error {rows[-1]['max_err']:.2e} "
                          f"({rows[-1]['worst']})")
    D = ("candidate",)

    def arr(key, units, long_name, dtype=float):
        return xr.DataArray(np.array([r[key] for r in rows], dtype=dtype), dims=D,
                            attrs=dict(units=units, long_name=long_name))

    return xr.Dataset(dict(
        candidate_wall_time=arr("wall", "s", "median warm wall time of the candidate"),
        candidate_n_steps=arr("steps", "1", "time steps"),
        candidate_n_elements=arr("n_elements", "1", "elements in all bodies"),
        candidate_n_elements_gas=arr("n_gas", "1", "TNT elements (charges; slug: 0)"),
        candidate_n_elements_outer=arr("n_outer", "1", "sand or air elements (charges; slug: 0)"),
        candidate_cfl=arr("cfl", "1", "CFL number"),
        candidate_merge_dt=arr("merge_dt", "s", "merge floor (0: never merge)"),
        candidate_max_rel_error=arr("max_err", "1", "largest relative error over the family's trusted QoIs"),
        candidate_rel_error=xr.DataArray(np.array([r["err"] for r in rows]).reshape(len(rows), len(labels)),
                                         dims=("candidate", "quantity"), attrs=dict(
            units="1", long_name="relative error of each QoI against the family reference (the independent "
                                 "solution where one exists, else the ladder's Richardson estimate)")),
        candidate_rel_error_richardson=xr.DataArray(
            np.array([r["err_rich"] for r in rows]).reshape(len(rows), len(labels)), dims=("candidate", "quantity"),
            attrs=dict(units="1", long_name="relative error of each QoI against the ladder's Richardson estimate "
                                            "(reference_richardson)")),
    ), coords=dict(
        candidate=xr.DataArray([r["name"] for r in rows], dims=D, attrs=dict(long_name="family:candidate")),
        candidate_family=xr.DataArray([r["family"] for r in rows], dims=D, attrs=dict(long_name="family")),
        candidate_description=xr.DataArray([r["description"] for r in rows], dims=D,
                                           attrs=dict(long_name="mesh and settings")),
        candidate_is_library_default=xr.DataArray(np.array([int(r["library"]) for r in rows]), dims=D,
                                                  attrs=dict(units="1", long_name="1: the library's default settings")),
        candidate_worst_quantity=xr.DataArray([r["worst"] for r in rows], dims=D,
                                              attrs=dict(long_name="the quantity of candidate_max_rel_error")),
    ))
