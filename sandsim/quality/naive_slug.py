"""A straightforward explicit solver of the section 4 slug, for comparison with the kernel.

The same model (Eqs. 3.8-3.24 through :mod:`sandsim.materials`; planar,
uniaxial strain, elastic consolidation, no artificial viscosity, as in the
paper's section 4) written the way one would write it first: one numba loop,
central differences, the Bagnold stress explicit (so its viscous limit
Δt <= ρ h² / (2 μ_t) sets the step), every element updated every step, a
kinematic stop at the rigid wall.  It shares no code with
:mod:`sandsim.solver` and serves two purposes:

* an independent check: its converged I_t/I_0 is a reference the kernel's
  value can disagree with (:func:`compare`);
* the baseline of the speed comparison: the kernel against this loop at equal
  accuracy of I_t/I_0, as a ratio measured in one process.

The slug [-L, 0] moves at +v0 towards a rigid wall at x = 0; I_t is the
momentum per area the wall removes (Eq. 4.1), the run ends when the slug has
left the wall (nothing consolidated, no momentum toward the wall) or come to
rest on it (kinetic + stored energy below 1e-8 of the initial kinetic
energy), or at ``t_max`` (an error).
"""

import math
import statistics
import time

import numpy as np
from numba import njit

from ..materials.granular import (
    bagnold_g,
    bagnold_prefactor,
    bagnold_stress,
    consolidation_energy,
    consolidation_stress,
    linear_concentration,
    relative_density,
)
from ..materials.presets import SAND_SECTION4

DEFAULT_MASS_PER_AREA = 8.0


@njit(cache=True)
def _explicit_slug(x, v, mass_node, vol0, params, cfl, t_max, max_steps, rest):
    """The time loop; ``params`` = (ρ̄_init, ρ̄_crit, g prefactor, α, β, κ, ρ_solid), ``rest`` = (energy,
    momentum) below which the slug counts as at rest or gone.  Returns
    (impulse on the wall [Pa s], time, steps, status: 0 done, 1 t_max, 2 max_steps)."""
    rho_init, rho_crit, prefactor, alpha, beta, kappa, rho_solid = params
    n_el = x.size - 1
    sig = np.zeros(n_el)
    force = np.zeros(n_el + 1)
    dt_el = np.full(n_el, 1e300)
    inv_mass = 1.0 / mass_node
    vol_crit_ratio = rho_init / rho_crit
    mass_el = vol0 * rho_solid * rho_init
    impulse = 0.0
    t = 0.0
    steps = 0
    h0 = vol0[0]
    # first step: the elastic wave speed of consolidated sand on the first element
    dt = cfl * h0 / math.sqrt(kappa / (rho_solid * rho_crit))
    while True:
        # forces from the element stresses (tension positive)
        for i in range(n_el + 1):
            force[i] = 0.0
        for k in range(n_el):
            force[k] += sig[k]
            force[k + 1] -= sig[k]
        # step: the smallest element step, at most 2 % growth
        dt_new = 1e300
        for k in range(n_el):
            if dt_el[k] < dt_new:
                dt_new = dt_el[k]
        dt_new *= cfl
        if dt_new > 1.02 * dt:
            dt_new = 1.02 * dt
        dt = dt_new
        # momentum, the wall's kinematic stop, positions
        for i in range(n_el + 1):
            v[i] += dt * force[i] * inv_mass[i]
        last = n_el
        if x[last] + dt * v[last] > 0.0:
            v_stop = -x[last] / dt
            impulse += mass_node[last] * (v[last] - v_stop)
            v[last] = v_stop
        for i in range(n_el + 1):
            x[i] += dt * v[i]
        t += dt
        steps += 1
        # stresses and stable steps at the mid-step rates
        consolidated = False
        for k in range(n_el):
            h = x[k + 1] - x[k]
            rate = (v[k + 1] - v[k]) / (h - 0.5 * dt * (v[k + 1] - v[k]))
            vol_crit = vol0[k] * vol_crit_ratio
            rho_bar = relative_density(h, vol0[k], rho_init, rho_crit)
            g = bagnold_g(linear_concentration(rho_bar), prefactor)
            s_dyn, _, _, tangent = bagnold_stress(rate, 0.0, g, alpha, beta)
            s_con = consolidation_stress(h, vol_crit, kappa)
            sig[k] = s_dyn + s_con
            rho_mix = mass_el[k] / h
            a = tangent / (rho_mix * h)
            c2 = kappa / rho_mix if h < vol_crit * (1.0 + 0.2) else 0.0
            step = h / (a + math.sqrt(a * a + c2)) if (a > 0.0 or c2 > 0.0) else 1e300
            if rate != 0.0 and 0.2 / abs(rate) < step:
                step = 0.2 / abs(rate)
            dt_el[k] = step
            consolidated = consolidated or h < (1.0 - 1e-6) * vol_crit
        if impulse > 0.0:
            # gone: nothing stored and no momentum toward the wall; or at rest: kinetic + stored energy negligible
            toward = 0.0
            energy = 0.0
            for i in range(n_el + 1):
                if v[i] > 0.0:
                    toward += mass_node[i] * v[i]
                energy += 0.5 * mass_node[i] * v[i] * v[i]
            for k in range(n_el):
                energy += consolidation_energy(x[k + 1] - x[k], vol0[k] * vol_crit_ratio, kappa)
            if (not consolidated and toward <= rest[1]) or energy < rest[0]:
                return impulse, t, steps, 0
        if t >= t_max:
            return impulse, t, steps, 1
        if steps >= max_steps:
            return impulse, t, steps, 2


def run_naive_slug(rho_init=0.1, e=0.9, v0=500.0, n_elements=120, cfl=0.5, mass_per_area=DEFAULT_MASS_PER_AREA,
                   sand=SAND_SECTION4, max_steps=200_000_000):
    """The section 4 slug with the explicit loop: dict(I_t, I_ratio, t_end, n_steps, wall_time_s).

    ``wall_time_s`` is the loop alone (compiled before the clock starts)."""
    for name, value, low, high in (("rho_init", rho_init, 0.0, sand.rho_crit), ("e", e, 0.0, 1.0),
                                   ("v0", v0, 0.0, 1e4), ("cfl", cfl, 0.0, 1.0)):
        if not (low < value <= high):
            raise ValueError(f"{name}={value!r} must be in ({low:g}, {high:g}]")
    if int(n_elements) != n_elements or not 4 <= n_elements <= 100_000:
        raise ValueError(f"n_elements={n_elements!r} must be an integer in [4, 100000]")
    n_elements = int(n_elements)
    length = mass_per_area / (sand.rho_solid * rho_init)
    x = np.linspace(-length, 0.0, n_elements + 1)
    v = np.full(n_elements + 1, float(v0))
    vol0 = np.diff(x)
    mass_el = vol0 * sand.rho_solid * rho_init
    mass_node = np.zeros(n_elements + 1)
    mass_node[:-1] += 0.5 * mass_el
    mass_node[1:] += 0.5 * mass_el
    params = (rho_init, sand.rho_crit, bagnold_prefactor(e, sand.rho_solid, sand.diameter), sand.alpha, sand.beta,
              sand.kappa, sand.rho_solid)
    t_pulse = length * (1.0 - rho_init / sand.rho_crit) / v0 if rho_init < sand.rho_crit else length / v0
    t_max = 200.0 * max(t_pulse, length / v0)
    rest = (1e-8 * 0.5 * mass_per_area * v0 ** 2, 1e-9 * mass_per_area * v0)
    _explicit_slug(x[:5].copy(), v[:5].copy(), mass_node[:5].copy(), vol0[:4].copy(), params, cfl, 0.0, 1, rest)
    start = time.perf_counter()
    impulse, t, steps, status = _explicit_slug(x, v, mass_node, vol0, params, cfl, t_max, max_steps, rest)
    wall = time.perf_counter() - start
    if status != 0:
        raise RuntimeError(f"explicit slug (rho_init={rho_init}, e={e}, v0={v0}, n_elements={n_elements}) did not "
                           f"finish: {'t_max' if status == 1 else 'max_steps'} reached at t={t:.4g} s")
    return dict(I_t=impulse, I_ratio=impulse / (mass_per_area * v0), t_end=t, n_steps=int(steps),
                n_elements=n_elements, wall_time_s=wall)


def _cost_at(ladder, levels, reference, tolerance):
    """(index, elements) of the cheapest level within ``tolerance`` of ``reference``, else (None, None)."""
    for i, (n, r) in enumerate(zip(levels, ladder)):
        if abs(r["I_ratio"] / reference - 1.0) <= tolerance:
            return i, n
    return None, None


SPEED_CASES = tuple((r, e, v) for r in (0.1, 0.6) for e in (0.9, 0.01) for v in (100.0, 500.0, 1000.0))
"""The twelve section 4 cases (ρ̄_init, e, v0)."""

SPEED_LEVELS = (30, 60, 120, 240, 480)
"""The mesh ladder of :func:`compare` [elements]."""


def _run_kernel(rho_init, e, v0, n_elements):
    from .. import run_slug

    ds = run_slug(rho_init, e, v0, n_elements=n_elements, record_profiles=False)
    return dict(I_ratio=float(ds.I_ratio), wall_time_s=float(ds.attrs["wall_time_s"]),
                n_steps=int(ds.attrs["n_steps"]))


def _median_cost(run, args, repeats):
    """The median loop time of ``repeats`` warm runs ``run(*args)`` (a dict with ``wall_time_s``) and the last
    run's dict."""
    times = []
    for _ in range(repeats):
        result = run(*args)
        times.append(result["wall_time_s"])
    return statistics.median(times), result


def compare(cases=SPEED_CASES, levels=SPEED_LEVELS, tolerance=2e-3, repeats=1, log=print):
    """The kernel (``sandsim.run_slug`` at its default CFL) and the explicit loop on the same mesh ladder.

    The reference of each case is the explicit loop's finest level, extrapolated (Richardson, from the three
    finest levels, when they converge monotonically).  Per solver, the cost of ``tolerance`` is the loop time
    (compilation excluded) of the cheapest level whose |I_t/I_0 - reference| / reference is within it: the
    median of ``repeats`` warm runs of that level (the ladder itself is run once).  Returns one dict per case
    with both ladders and ``speedup`` = explicit cost / kernel cost at the tolerance; where only the kernel
    gets there, ``speedup`` is the lower bound explicit finest-level time / kernel cost and ``bound`` is
    True (``naive_timed_s`` is the explicit time the ratio uses); NaN where the kernel does not get there.
    ``coarsest`` is True where both solvers get there on the
    ladder's first level: the ratio is then one of costs per step and step counts on a mesh both resolve,
    not of resolution, and a coarser first level would lower it.  Each row also gives the steps and the ns
    per step of both solvers at their levels.
    """
    if int(repeats) != repeats or repeats < 1:
        raise ValueError(f"repeats={repeats!r} must be an integer >= 1")
    rows = []
    for rho_init, e, v0 in cases:
        naive = [run_naive_slug(rho_init, e, v0, n_elements=n) for n in levels]
        kernel = [_run_kernel(rho_init, e, v0, n) for n in levels]
        f1, f2, f3 = (r["I_ratio"] for r in naive[-3:])
        reference = f3
        if (f2 - f1) * (f3 - f2) > 0.0 and abs(f3 - f2) < abs(f2 - f1):
            ratio = (f2 - f1) / (f3 - f2)
            order = math.log(ratio) / math.log(2.0)
            reference = f3 + (f3 - f2) / (2.0 ** order - 1.0)

        i_naive, n_naive = _cost_at(naive, levels, reference, tolerance)
        i_kernel, n_kernel = _cost_at(kernel, levels, reference, tolerance)
        bound = bool(n_kernel and not n_naive)
        t_naive = t_kernel = float("nan")
        steps_naive = steps_kernel = None
        if n_kernel:
            t_kernel, last = ((kernel[i_kernel]["wall_time_s"], kernel[i_kernel]) if repeats == 1 else
                              _median_cost(_run_kernel, (rho_init, e, v0, n_kernel), repeats))
            steps_kernel = last["n_steps"]
        i_timed = i_naive if n_naive else (len(levels) - 1 if bound else None)
        if i_timed is not None:
            t_naive, last = ((naive[i_timed]["wall_time_s"], naive[i_timed]) if repeats == 1 else
                             _median_cost(run_naive_slug, (rho_init, e, v0, levels[i_timed]), repeats))
            steps_naive = last["n_steps"]
        speedup = t_naive / t_kernel if n_kernel else float("nan")
        row = dict(case=(rho_init, e, v0), reference=reference, naive=naive, kernel=kernel,
                   naive_cost_s=t_naive if n_naive else float("nan"), naive_timed_s=t_naive, naive_n=n_naive,
                   naive_steps=steps_naive,
                   kernel_cost_s=t_kernel, kernel_n=n_kernel, kernel_steps=steps_kernel,
                   naive_ns_per_step=t_naive / steps_naive * 1e9 if steps_naive else float("nan"),
                   kernel_ns_per_step=t_kernel / steps_kernel * 1e9 if steps_kernel else float("nan"),
                   speedup=speedup, bound=bound, coarsest=bool(n_naive == levels[0] and n_kernel == levels[0]),
                   repeats=int(repeats))
        rows.append(row)
        if log is not None:
            log(f"rho_init={rho_init:g} e={e:g} v0={v0:g}: reference I_t/I_0 {reference:.6f}; within "
                f"{tolerance:.1%}: explicit loop {n_naive} el. {t_naive:.4f} s ({steps_naive} steps), kernel "
                f"{n_kernel} el. {t_kernel:.4f} s ({steps_kernel} steps), ratio {'>' if bound else ''}"
                f"{speedup:.2f}{' (both on the coarsest level)' if row['coarsest'] else ''}; kernel at "
                f"{levels[-1]}: {kernel[-1]['I_ratio'] / reference - 1.0:+.2e}")
    if log is not None:
        log(f"median ratio over the cases where the kernel gets within {tolerance:.1%}: {median_speedup(rows):.2f}")
    return rows


def median_speedup(rows):
    """The median ``speedup`` over the rows where it is defined (lower bounds counted at their value)."""
    values = [r["speedup"] for r in rows if r["speedup"] == r["speedup"]]
    return statistics.median(values) if values else float("nan")
