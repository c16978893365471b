"""Running the cases of the work-precision study: one scene call per (family, option, level), and the ladders.

Timing.  Every case is run once more than it is timed: a first call of each
scene kind in the process (numba compilation or cache load) is timed on its
own and reported as ``jit_time`` (:func:`warm_up`); then each case is called
``repeats`` times (3 in the full study, 1 in quick mode) and the median wall
time of the whole call (set-up, kernel, post-processing: what a user waits
for) is reported, with the kernel-only time (``wall_time_s`` of the scene)
and the step count.  The repeats also check that the solver is deterministic
(identical QoIs).
"""

from __future__ import annotations

import math
import statistics
import time

import numpy as np

from ... import ArtificialViscosity, SolverSettings
from .families import GAS_N_ELEMENTS, GAS_T_END, STANDOFFS, family_quantities
from .references import gas_density_error


class BaseSizes:
    """Element counts of each family at ladder scale 1: the paper's meshes (scene constants).

    The ladder is anchored there, not at the library defaults, so that the
    defaults can be chosen from it without moving it.
    """

    def __init__(self):
        from ...scenes import charge, slug

        self.slug = slug.PAPER_N_ELEMENTS
        self.gas = charge.PAPER_N_ELEMENTS_GAS
        self.sand = charge.PAPER_N_ELEMENTS_SAND
        self.sod = GAS_N_ELEMENTS
        self.noh = GAS_N_ELEMENTS

    def air(self, standoffs=STANDOFFS):
        """Air elements of the bare charge at the paper spacing (``PAPER_AIR_SPACING``, 1 mm) for ``standoffs``."""
        from ...scenes import charge

        return charge.air_element_count(charge.PAPER_AIR_SPACING, standoffs)

    def air_geometry(self, standoffs=STANDOFFS):
        """r_charge, r_outer of the bare air mesh and the shell thickness [m], as ``run_charge`` builds them."""
        from ... import TNT_SECTION5
        from ...scenes import charge

        r_charge = charge.charge_radius(charge.CHARGE_MASS, TNT_SECTION5.density)
        thickness = charge.SHELL_THICKNESS
        return dict(r_charge=r_charge, r_outer=charge.air_outer_radius(r_charge + thickness + max(standoffs)),
                    shell_thickness=thickness)


def scaled_count(n, scale):
    return max(2, int(round(n * scale)))


def case_kwargs(family, option, scale, sizes):
    """Keyword arguments of the scene call for ``family`` at level ``scale`` with ``option``."""
    from ...scenes.charge import CHARGE_GAS_VISCOSITY, CHARGE_SAND_VISCOSITY, PAPER_MERGE_DT
    from ...scenes.slug import DEFAULT_SETTINGS

    if family.kind == "slug":
        kw = dict(family.params, n_elements=scaled_count(sizes.slug, scale), record_profiles=False,
                  settings=option.settings(DEFAULT_SETTINGS))
        return kw
    if family.kind == "charge":
        kw = dict(family.params, standoffs=STANDOFFS, n_elements_gas=scaled_count(sizes.gas, scale), n_snapshots=0,
                  settings=option.settings(SolverSettings(merge_dt=option.charge_merge_dt(scale / family.default_scale,
                                                                                           PAPER_MERGE_DT))))
        if family.params["shell"] == "bare":
            kw["n_elements_air"] = scaled_count(sizes.air(), scale)
        else:
            kw["n_elements_sand"] = scaled_count(sizes.sand, scale)
        if option.viscosity is not None:
            kw["gas_viscosity"] = ArtificialViscosity(*option.viscosity)
            kw["sand_viscosity"] = ArtificialViscosity(*option.viscosity)
        else:
            kw["gas_viscosity"] = CHARGE_GAS_VISCOSITY
            kw["sand_viscosity"] = CHARGE_SAND_VISCOSITY
        return kw
    base = sizes.sod if family.params["problem"] == "sod" else sizes.noh
    kw = dict(n_elements=scaled_count(base, scale), settings=option.settings(SolverSettings()))
    if option.viscosity is not None:
        kw["viscosity"] = ArtificialViscosity(*option.viscosity)
    return kw


def cfl_step_estimate(family, kwargs, t_end, sizes):
    """Steps a run would take at CFL × the stable step of the stiffest state it must pass through.

    ``t_end / (cfl · min Δx/c)`` with (Δx, c):

    * slug: consolidated sand, Δx = (L/n) ρ̄_init/ρ̄_crit, c = √(κ/ρ_consolidated)
      (``sandsim.scenes.slug.consolidated_stable_step``, the same state as the slug
      dataset's ``steps_over_cfl_minimum``);
    * charges: the initial mesh, TNT at c = √(γ(γ-1)E), sand consolidated at
      c = √(κ/ρ_smeared) (ρ̄_init = ρ̄_crit), ambient air;
    * Sod: the exact solution at t_end (thinnest-and-fastest Lagrangian element);
    * Noh: the post-shock state, whose elements are 1/4 of their initial width
      (r0 = 4 r behind the shock) with c = √(γ(γ-1)u0²/2).

    The ratio of the actual step count to this estimate shows what the step
    growth limit, the viscous and volume limits, and thinning elements cost.
    """
    from ... import AIR_SECTION5, DRY_SAND_SECTION5, SAND_SECTION4, TNT_SECTION5, WET_SAND_SECTION5
    from ...scenes.charge import CHARGE_MASS, SHELL_THICKNESS, charge_radius
    from ...scenes.flags import cfl_step_estimate as steps_at_cfl
    from ...scenes.slug import DEFAULT_MASS_PER_AREA, consolidated_stable_step

    cfl = kwargs["settings"].cfl
    if family.kind == "slug":
        sand = SAND_SECTION4.replace(rho_init=family.params["rho_init"], e=family.params["e"])
        dt = consolidated_stable_step(sand, DEFAULT_MASS_PER_AREA, kwargs["n_elements"])
    elif family.kind == "charge":
        tnt = TNT_SECTION5
        r_c = charge_radius(CHARGE_MASS, tnt.density)
        dts = [r_c / kwargs["n_elements_gas"] / math.sqrt(tnt.gamma * (tnt.gamma - 1) * tnt.specific_energy)]
        if family.params["shell"] == "bare":
            geo = sizes.air_geometry()
            air = AIR_SECTION5
            dts.append((geo["r_outer"] - r_c) / kwargs["n_elements_air"]
                       / math.sqrt(air.gamma * (air.gamma - 1) * air.specific_energy))
        else:
            sand = DRY_SAND_SECTION5 if family.params["shell"] == "dry" else WET_SAND_SECTION5
            dts.append(SHELL_THICKNESS / kwargs["n_elements_sand"] / math.sqrt(sand.kappa / sand.smeared_density))
        dt = min(dts)
    elif family.params["problem"] == "sod":
        from ...reference import sod_exact

        n = kwargs["n_elements"]
        x = np.linspace(0.0, 1.0, 20001)
        sol = sod_exact(x, t_end)
        gamma = 1.4
        contact = 0.5 + sol.star_velocity * t_end
        rho0 = np.where(x < contact, 1.0, 0.125)
        c = np.sqrt(gamma * sol.pressure / sol.density)
        dt = float(np.min((rho0 / sol.density) * (0.5 / (n // 2)) / c))
    else:
        gamma = 5.0 / 3.0
        dt = 0.25 * (1.0 / kwargs["n_elements"]) / math.sqrt(gamma * (gamma - 1) * 0.5)
    return steps_at_cfl(t_end, cfl, dt)


def run_case(family, option, scale, sizes):
    """Run one case once; returns QoI values, steps, times and element count."""
    from ... import run_charge, run_slug
    from ...scenes.gas_verification import run_noh, run_sod

    kwargs = case_kwargs(family, option, scale, sizes)
    quantities = family_quantities(family)
    start = time.perf_counter()
    if family.kind == "slug":
        ds = run_slug(**kwargs)
        wall = time.perf_counter() - start
        values = [float(ds[q]) for q, _ in quantities]
        attrs = ds.attrs
        out = dict(n_steps=int(attrs["n_steps"]), solver_time=float(attrs["wall_time_s"]), t_end=float(attrs["t_end"]),
                   n_elements=int(kwargs["n_elements"]), n_merges=0,
                   analytic=dict(p_plateau=float(ds["p_analytic"]), t_pulse=float(ds["t_pulse_analytic"]))
                   if family.analytic else {})
    elif family.kind == "charge":
        ds = run_charge(**kwargs)
        wall = time.perf_counter() - start
        values = [float(ds[q].sel(standoff=s)) for q, s in quantities]
        attrs = ds.attrs
        out = dict(n_steps=int(attrs["n_steps"]), solver_time=float(attrs["wall_time_s"]), t_end=float(attrs["t_end"]),
                   n_elements=int(attrs["n_elements"]), n_merges=int(attrs["n_merges"]), analytic={})
    else:
        problem = family.params["problem"]
        runner = run_sod if problem == "sod" else run_noh
        t_end = GAS_T_END[problem]
        x, rho, _, stats = runner(**kwargs, t_end=t_end)
        wall = time.perf_counter() - start
        values = [gas_density_error(problem, x, rho, t_end)]
        out = dict(n_steps=int(stats["n_steps"]), solver_time=float(stats["wall_time_s"]), t_end=float(stats["time"]),
                   n_elements=int(kwargs["n_elements"]), n_merges=int(stats["n_merges"]), analytic={})
    out.update(values=np.asarray(values, dtype=float), wall_time=wall, merge_dt=float(kwargs["settings"].merge_dt),
               cfl=float(kwargs["settings"].cfl),
               n_steps_estimate=cfl_step_estimate(family, kwargs, out["t_end"], sizes))
    return out


def timed_case(family, option, scale, sizes, repeats):
    """Run a case ``repeats`` times: QoIs of the first run, median and all wall times, determinism flag."""
    runs = [run_case(family, option, scale, sizes) for _ in range(max(1, repeats))]
    first = runs[0]
    same = all(np.array_equal(r["values"], first["values"], equal_nan=True) and r["n_steps"] == first["n_steps"]
               for r in runs[1:])
    first = dict(first)
    first["wall_times"] = [r["wall_time"] for r in runs]
    first["wall_time"] = statistics.median(first["wall_times"])
    first["solver_time"] = statistics.median(r["solver_time"] for r in runs)
    first["deterministic"] = bool(same)
    return first


def warm_up(kind, sizes):
    """First call of a scene kind in this process: numba compilation or cache load, timed.

    A tiny case (the solve itself takes milliseconds), so the time is the JIT.
    """
    from ... import run_charge, run_slug
    from ...scenes.gas_verification import run_sod

    start = time.perf_counter()
    if kind == "slug":
        run_slug(0.1, 0.9, 500.0, n_elements=8, record_profiles=False)
    elif kind == "charge":
        sizes.air()  # reads the bare mesh (no solve)
        run_charge("wet", n_elements_gas=4, n_elements_sand=8, n_snapshots=0, stop="time", t_end=1e-6)
    else:
        run_sod(8)
    return time.perf_counter() - start


def median_call(func, repeats):
    """Median wall time of ``repeats`` calls of ``func``; the first call's result."""
    times, result = [], None
    for r in range(max(1, repeats)):
        start = time.perf_counter()
        out = func()
        times.append(time.perf_counter() - start)
        if r == 0:
            result = out
    return statistics.median(times), result


def run_ladders(families, repeats=3, log=None, sizes=None):
    """Run every (family, option, level); returns the raw results and JIT times.

    ``{"results": {(family, option, level): case}, "jit": {family: seconds}}``.
    """
    sizes = sizes or BaseSizes()
    results, jit, warmed = {}, {}, set()
    for fam in families:
        if fam.kind not in warmed:
            jit[fam.name] = warm_up(fam.kind, sizes)
            warmed.add(fam.kind)
            log_line(log, f"[{fam.name}] first {fam.kind} call (JIT/cache load): {jit[fam.name]:.2f} s")
        else:
            jit[fam.name] = 0.0
        for opt in fam.options:
            for k in fam.levels(opt):
                case = timed_case(fam, opt, fam.scales[k], sizes, repeats)
                results[(fam.name, opt.name, k)] = case
                log_line(log, f"[{fam.name}] {opt.name:16s} level {k} n={case['n_elements']:5d}: "
                              f"{case['wall_time']:8.3f} s, {case['n_steps']:8d} steps"
                              + ("" if case["deterministic"] else "  (QoIs differ between repeats!)"))
    return dict(results=results, jit=jit, sizes=sizes)


def log_line(log, text):
    if log is not None:
        log(text)
