r"""An independent peer for the bare charge: a standard second-order finite-volume solver.

The bare TNT charge of §5.3 (ideal-gas products and air, both γ = 1.4) solved
on a fixed Eulerian mesh with PyClaw (Ketcheson et al. 2012, SIAM J. Sci.
Comput. 34, C210), the classic wave-propagation method of LeVeque (2002,
*Finite Volume Methods for Hyperbolic Problems*, Ch. 15) — second order with a
minmod limiter and the HLLE Riemann solver (Einfeldt 1988), which keeps density
and pressure positive at the fast products/air contact where the Roe solver and
sharper limiters produce negative pressures. Spherical symmetry enters as the
geometric source term of the radial Euler equations,

    q_t + f(q)_r = -(2/r) [ρu, ρu², u(E + p)],

Strang-split from the flux update and integrated with u and (E + p)/E frozen
over the step (exponential factors that keep ρ and E positive next to r = 0).

The charge occupies r < a with ρ = 1600 kg m⁻³, E = 4.2 MJ kg⁻¹; the cell that
holds r = a gets the volume-weighted mixture, so the mass and energy of the
charge are exact. The gauges are Eulerian stations sampled at every step (linear
interpolation between cell centres), so their peaks are true peaks of the
discrete solution, not bin averages. Definitions match the Lagrangian scene's:
arrival is the first time the overpressure exceeds 1e-3 of ambient; p_so_peak is
the largest overpressure; i_so integrates the overpressure from arrival to its
first zero crossing (the positive phase).

Needs the optional ``clawpack`` package (``pip install "sandsim[peer]"``, which
compiles Fortran: ``gfortran`` must be installed).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

__all__ = ["BareFVResult", "run_bare_fv"]


class _AllPhasesDone(Exception):
    """Raised from the step hook once every gauge has seen its positive phase end."""


@dataclass
class BareFVResult:
    """Gauge quantities and cost of one finite-volume run of the bare charge."""

    cell_size: float
    n_cells: int
    n_steps: int
    wall_time_s: float
    standoffs: np.ndarray
    p_so_peak: np.ndarray
    t_arrival: np.ndarray
    i_so: np.ndarray
    t_end: float


def run_bare_fv(cell_size, standoffs=None, cfl=0.9, t_limit=5e-3):
    """Run the bare charge on uniform cells of ``cell_size`` [m]; return a :class:`BareFVResult`.

    The mesh reaches the bare scene's air extent
    (:func:`sandsim.scenes.charge.air_outer_radius`); the run stops once every
    gauge's positive phase has ended (or at ``t_limit``, an error).
    """
    from clawpack import pyclaw, riemann

    from ..materials.presets import AIR_SECTION5, TNT_SECTION5
    from ..scenes.charge import CHARGE_MASS, DEFAULT_STANDOFFS, SHELL_THICKNESS, air_outer_radius, charge_radius

    gamma = TNT_SECTION5.gamma
    if not math.isclose(AIR_SECTION5.gamma, gamma):
        raise ValueError("the one-fluid peer needs the same gamma for products and air")
    standoffs = np.asarray(DEFAULT_STANDOFFS if standoffs is None else standoffs, dtype=float)
    radius = charge_radius(CHARGE_MASS, TNT_SECTION5.density)
    gauge_r = radius + SHELL_THICKNESS + standoffs
    r_out = air_outer_radius(float(gauge_r.max()))
    n = int(round(r_out / cell_size))
    p_ambient = AIR_SECTION5.pressure

    solver = pyclaw.ClawSolver1D(riemann.euler_hlle_1D)
    solver.kernel_language = "Fortran"
    solver.limiters = pyclaw.limiters.tvd.minmod
    solver.bc_lower[0] = pyclaw.BC.wall
    solver.bc_upper[0] = pyclaw.BC.extrap
    solver.cfl_max = 1.0
    solver.cfl_desired = cfl
    solver.source_split = 2
    solver.max_steps = 10**8
    solver.verbosity = 0

    def geometric_source(solver, state, dt):
        q = state.q
        r = state.grid.x.centers
        rho, mom, energy = q[0], q[1], q[2]
        u = mom / rho
        p = (gamma - 1.0) * (energy - 0.5 * rho * u * u)
        decay = np.exp(-2.0 * u / r * dt)
        q[0] = rho * decay
        q[1] = mom * decay
        q[2] = energy * np.exp(-2.0 * u / r * dt * (energy + p) / energy)

    solver.step_source = geometric_source

    x = pyclaw.Dimension(0.0, r_out, n, name="x")
    domain = pyclaw.Domain([x])
    state = pyclaw.State(domain, 3)
    state.problem_data["gamma"] = gamma
    state.problem_data["gamma1"] = gamma - 1.0
    centres = state.grid.x.centers
    edges = np.linspace(0.0, r_out, n + 1)
    inner = np.minimum(edges, radius) ** 3
    fraction = (inner[1:] - inner[:-1]) / (edges[1:] ** 3 - edges[:-1] ** 3)
    state.q[0] = fraction * TNT_SECTION5.density + (1.0 - fraction) * AIR_SECTION5.density
    state.q[1] = 0.0
    state.q[2] = (fraction * TNT_SECTION5.density * TNT_SECTION5.specific_energy
                  + (1.0 - fraction) * AIR_SECTION5.density * AIR_SECTION5.specific_energy)

    cell = np.searchsorted(centres, gauge_r) - 1
    weight = (gauge_r - centres[cell]) / (centres[cell + 1] - centres[cell])
    n_g = gauge_r.size
    peak = np.zeros(n_g)
    arrival = np.full(n_g, np.nan)
    impulse = np.zeros(n_g)
    done = np.zeros(n_g, dtype=bool)
    last = {"t": 0.0, "p": np.zeros(n_g), "steps": 0}

    def sample(solver, state):
        q = state.q
        u = q[1] / q[0]
        p = (gamma - 1.0) * (q[2] - 0.5 * q[0] * u * u)
        over = (1.0 - weight) * p[cell] + weight * p[cell + 1] - p_ambient
        t = state.t
        dt = t - last["t"]
        arrived = ~np.isnan(arrival)
        live = arrived & ~done
        impulse[live] += 0.5 * (last["p"][live] + np.maximum(over[live], 0.0)) * dt
        done[live & (over < 0.0)] = True
        new = ~arrived & (over > 1e-3 * p_ambient)
        arrival[new] = t
        np.maximum(peak, np.where(done, peak, over), out=peak)
        last["t"], last["p"], last["steps"] = t, over, last["steps"] + 1
        if done.all():
            raise _AllPhasesDone

    solver.before_step = sample
    claw = pyclaw.Controller()
    claw.solution = pyclaw.Solution(state, domain)
    claw.solver = solver
    claw.tfinal = t_limit
    claw.num_output_times = 1
    claw.output_format = None
    claw.keep_copy = False
    claw.verbosity = 0
    start = time.perf_counter()
    try:
        claw.run()
    except _AllPhasesDone:
        pass
    wall = time.perf_counter() - start
    if not done.all():
        raise RuntimeError(f"positive phase not over at every gauge by t_limit={t_limit} s")
    return BareFVResult(cell_size=float(cell_size), n_cells=n, n_steps=last["steps"], wall_time_s=wall,
                        standoffs=standoffs, p_so_peak=peak, t_arrival=arrival, i_so=impulse, t_end=last["t"])


def converged_reference(cell_sizes=(5e-4, 2.5e-4, 1.25e-4, 6.25e-5), cfl=0.9):
    """The peer's converged gauge values: Richardson extrapolation over its three finest cells.

    Each halving of the cell must shrink the change (a monotone, converging
    ladder); the observed order p then gives the estimate f + (f - f_coarse)/(2^p - 1)
    from the finest level f. Returns a JSON-ready dict with every level, the
    orders, the estimates and the finest level's difference from them.
    """
    import clawpack

    sizes = sorted(cell_sizes, reverse=True)
    if len(sizes) < 3 or any(not math.isclose(a / b, 2.0) for a, b in zip(sizes, sizes[1:])):
        raise ValueError(f"cell_sizes={cell_sizes!r} must be >= 3 halvings")
    runs = [run_bare_fv(h, cfl=cfl) for h in sizes]
    out = {"solver": f"PyClaw {clawpack.__version__} classic, HLLE, minmod, CFL {cfl}",
           "standoffs": runs[0].standoffs.tolist(),
           "levels": [dict(cell_size=r.cell_size, n_cells=r.n_cells, n_steps=r.n_steps,
                           wall_time_s=r.wall_time_s, p_so_peak=r.p_so_peak.tolist(),
                           t_arrival=r.t_arrival.tolist(), i_so=r.i_so.tolist()) for r in runs]}
    for name in ("p_so_peak", "t_arrival", "i_so"):
        f2, f1, f0 = (np.asarray(getattr(r, name)) for r in runs[-3:])
        d_coarse, d_fine = f1 - f2, f0 - f1
        ratio = np.where(d_fine != 0.0, d_coarse / np.where(d_fine != 0.0, d_fine, 1.0), np.inf)
        order = np.where(ratio > 1.0, np.log2(np.abs(ratio)), np.nan)
        estimate = np.where(np.isfinite(order), f0 + d_fine / (2.0 ** np.nan_to_num(order, nan=1.0) - 1.0), f0)
        out[name] = dict(estimate=estimate.tolist(), observed_order=order.tolist(),
                         finest_minus_estimate_rel=((f0 - estimate) / estimate).tolist())
    return out


def main(argv=None):
    import argparse
    import json

    parser = argparse.ArgumentParser(description="Converged finite-volume reference of the bare charge (PyClaw)")
    parser.add_argument("--cells", type=float, nargs="+", default=[5e-4, 2.5e-4, 1.25e-4, 6.25e-5],
                        help="cell sizes [m], halving (default: 0.5 to 0.0625 mm)")
    parser.add_argument("--out", default=None, help="JSON file to write (default: print)")
    args = parser.parse_args(argv)
    reference = converged_reference(args.cells)
    text = json.dumps(reference, indent=1)
    if args.out:
        with open(args.out, "w") as handle:
            handle.write(text + "\n")
    else:
        print(text)


if __name__ == "__main__":
    main()


def largest_error(values, reference):
    """Largest relative error over the gauges of each of p_so_peak, t_arrival and i_so against ``reference``."""
    return {name: float(np.max(np.abs(np.asarray(values[name]) / np.asarray(reference[name]["estimate"]) - 1.0)))
            for name in ("p_so_peak", "t_arrival", "i_so")}


def side_by_side(reference, fv_cells=(2.5e-4, 1.25e-4, 6.25e-5), sandsim_meshes=(None,), repeats=1):
    """Both solvers on the same problem in one process: cost and largest error against ``reference``.

    ``reference``: the peer's converged values (:func:`converged_reference`,
    e.g. the stored JSON). ``sandsim_meshes``: keyword dicts for
    :func:`sandsim.run_charge` (None: its defaults). Returns rows (solver, mesh,
    wall time [s], steps, cells, errors); sandsim's time is its solver time
    (compilation excluded, warm), the peer's the whole PyClaw run.
    """
    import sandsim

    rows = []
    for mesh in sandsim_meshes:  # wall_time_s excludes the first run's compilation
        times = []
        for _ in range(repeats):
            ds = sandsim.run_charge("bare", **(mesh or {}))
            times.append(float(ds.attrs["wall_time_s"]))
        # t_arrival has the peer's definition (overpressure above 1e-3 of ambient); t_so_arrival is Kingery-Bulmash's
        values = {"p_so_peak": ds["p_so_peak"].values, "i_so": ds["i_so"].values, "t_arrival": ds["t_arrival"].values}
        rows.append(dict(solver="sandsim", mesh=mesh or "defaults", wall_time_s=float(np.median(times)),
                         n_steps=int(ds.attrs["n_steps"]), n_cells=int(ds.attrs["n_elements"]),
                         errors=largest_error(values, reference)))
    for h in fv_cells:
        times = []
        for _ in range(repeats):
            r = run_bare_fv(h)
            times.append(r.wall_time_s)
        values = {"p_so_peak": r.p_so_peak, "t_arrival": r.t_arrival, "i_so": r.i_so}
        rows.append(dict(solver="PyClaw", mesh=f"{h * 1e3:g} mm", wall_time_s=float(np.median(times)),
                         n_steps=r.n_steps, n_cells=r.n_cells, errors=largest_error(values, reference)))
    return rows
