"""Gas-dynamics verification scenes: the Sod shock tube, the Noh implosion and the Sedov-Taylor blast.

They run the same kernel as the charges (ideal gas, Eqs. 5.1-5.2, with the
charge scenes' artificial viscosity) so that the exact solutions in
:mod:`sandsim.reference` can score the gas solver.
"""

import numpy as np

from ..input_checks import check_instance, check_int, check_positive, check_range, check_viscosity
from ..materials.ideal_gas import gas_pressure, gas_specific_energy
from ..materials.presets import GasParameters
from ..solver import kernel as K
from ..solver.integrate import Problem, Recorder, SolverSettings, check_budget, run
from ..solver.mesh import Body, build_mesh
from .charge import CHARGE_GAS_VISCOSITY


def _element_centres_and_density(mesh):
    x = mesh.nodes.x
    left = mesh.elements.left
    centres = 0.5 * (x[left] + x[left + 1])
    return centres, mesh.elements.mass / mesh.elements.vol, mesh.elements.p_gas


MAX_ELEMENTS = 1_000_000
MAX_T_END = 100.0
"""Longest end time accepted [s] (the exact solutions are scored at t of order 1)."""


def _checked_inputs(n_elements, t_end, gamma, viscosity, settings):
    """The common inputs of Sod and Noh, checked by type and range; returns the settings (default if None)."""
    check_int("n_elements", n_elements, 4, MAX_ELEMENTS)
    check_range("t_end", t_end, 0.0, MAX_T_END)
    check_range("gamma", gamma, 1.0, 5.0)
    check_viscosity("viscosity", viscosity)
    if settings is None:
        settings = SolverSettings()
    check_instance("settings", settings, SolverSettings, "a SolverSettings (or None)")
    return settings.validate()


def _to_time(mesh, t_end, dt_first, settings, inputs="the run"):
    """The configured run of ``mesh`` to the fixed time ``t_end`` (50 output intervals, no gauges), checked."""
    recorder = Recorder(t_bin=t_end / 50.0, n_bins=64, gauge_r=np.zeros(0), gauge_body=np.zeros(0, dtype=np.int64))
    problem = Problem(mesh, settings, recorder, K.STOP_TIME, t_end=t_end, dt_first=dt_first, dt_max=t_end / 50.0)
    check_budget(problem, inputs)
    return problem


def run_sod(n_elements=200, t_end=0.2, gamma=1.4, viscosity=CHARGE_GAS_VISCOSITY, settings=None):
    """Sod (1978) tube on [0, 1], diaphragm at 0.5, walls at both ends (planar).

    Each half has n_elements/2 equal elements (n_elements even, in [4, 1e6]),
    so the right-hand elements are 8× lighter (Lagrangian); t_end in (0, 100],
    gamma in (1, 5], viscosity an :class:`ArtificialViscosity`, settings a
    :class:`SolverSettings` (all checked, ValueError naming the input).
    Returns (x_centres, density, pressure, stats).
    """
    settings = _checked_inputs(n_elements, t_end, gamma, viscosity, settings)
    if n_elements % 2:
        raise ValueError(f"n_elements={n_elements!r} must be even (two equal halves)")
    half = n_elements // 2
    left = GasParameters(density=1.0, specific_energy=gas_specific_energy(1.0, 1.0, gamma), gamma=gamma)
    right = GasParameters(density=0.125, specific_energy=gas_specific_energy(0.1, 0.125, gamma), gamma=gamma)
    bodies = [
        Body("left", left, np.linspace(0.0, 0.5, half + 1), 0.0, viscosity=viscosity, density=1.0,
             specific_energy=left.specific_energy, fixed_first_node=True),
        Body("right", right, np.linspace(0.5, 1.0, half + 1), 0.0, viscosity=viscosity, density=0.125,
             specific_energy=right.specific_energy, fixed_last_node=True),
    ]
    mesh = build_mesh(bodies, spherical=False)
    stats = run(_to_time(mesh, t_end, 1e-3 / n_elements, settings, f"n_elements={n_elements}, t_end={t_end:g}"))
    return (*_element_centres_and_density(mesh), stats)


def run_noh(n_elements=200, t_end=0.6, gamma=5.0 / 3.0, radius=1.0, viscosity=CHARGE_GAS_VISCOSITY, settings=None):
    """Spherical Noh (1987) implosion: cold gas (ρ = 1, p = 0) moving inward at 1.

    The outer surface is free (the exterior pressure is zero).  n_elements in
    [4, 1e6], t_end in (0, 100], gamma in (1, 5], radius in (0, 1e3],
    viscosity an :class:`ArtificialViscosity`, settings a
    :class:`SolverSettings` (all checked, ValueError naming the input).
    Returns (r_centres, density, pressure, stats).
    """
    settings = _checked_inputs(n_elements, t_end, gamma, viscosity, settings)
    check_range("radius", radius, 0.0, 1e3)
    gas = GasParameters(density=1.0, specific_energy=0.0, gamma=gamma)
    nodes = np.linspace(0.0, radius, n_elements + 1)
    velocity = np.full(nodes.size, -1.0)
    velocity[0] = 0.0
    bodies = [Body("gas", gas, nodes, velocity, viscosity=viscosity, density=1.0, specific_energy=0.0,
                   fixed_first_node=True)]
    mesh = build_mesh(bodies, spherical=True)
    stats = run(_to_time(mesh, t_end, 0.01 * radius / n_elements, settings,
                         f"n_elements={n_elements}, t_end={t_end:g}, radius={radius:g}"))
    return (*_element_centres_and_density(mesh), stats)


SEDOV_STATIONS = (0.3, 0.5, 0.7)
"""Gauge radii of the Sedov-Taylor scene (domain radius 1, E0 = 1, ρ0 = 1)."""


def _sedov_settings():
    """Default settings with the step limits lifted: the hot core's first steps are orders of magnitude
    shorter than the rest (it expands by orders of magnitude), so a step count estimated from them is far
    too high."""
    from ..solver.integrate import WALL_TIME_LIMIT_MAX

    return SolverSettings(max_steps=10**10, wall_time_limit=WALL_TIME_LIMIT_MAX)


def run_sedov(n_elements=400, energy=1.0, rho0=1.0, gamma=1.4, radius=1.0, n_deposit=2, stations=SEDOV_STATIONS,
              t_end=None, n_bins=4000, viscosity=CHARGE_GAS_VISCOSITY, settings=None):
    """Sedov-Taylor point blast (spherical): energy ``energy`` deposited in the first ``n_deposit`` elements of
    a uniform cold gas (ρ0, p = 0, at rest), outer surface free; Eulerian gauges at ``stations``.

    The exact solution (:mod:`sandsim.reference.sedov`) holds for a point
    release into a pressureless gas, so the gas is cold (specific energy 0)
    and there is no ambient pressure.  One body: the hot core is its first
    elements (a contact between a hot and a cold body would dissipate
    energy at the first impact of the two).  ``t_end`` defaults to the time the exact shock reaches 0.85
    ``radius``.

    Returns a dict: stations; t_arrival (the overpressure first reaches half
    its peak, from the traces averaged over ``n_bins`` output intervals);
    p_peak (the largest overpressure, sampled every step at the station);
    t_peak; n_steps; wall_time_s; energy_error (total energy change over E0).
    """
    from ..reference.sedov import sedov_xi0

    check_int("n_elements", n_elements, 8)
    check_int("n_deposit", n_deposit, 1, n_elements // 4)
    check_positive("energy", energy)
    stations = np.asarray(stations, dtype=float)
    if t_end is None:
        t_end = (0.85 * radius / sedov_xi0(gamma)) ** 2.5 * np.sqrt(rho0 / energy)
    check_positive("t_end", t_end)
    nodes = np.linspace(0.0, radius, n_elements + 1)
    r_core = nodes[n_deposit]
    core_energy = energy / (4.0 * np.pi) / (rho0 * r_core**3 / 3.0)  # per steradian over the core's mass
    gas = GasParameters(density=rho0, specific_energy=0.0, gamma=gamma)
    mesh = build_mesh([Body("gas", gas, nodes, 0.0, viscosity=viscosity, density=rho0, specific_energy=0.0,
                            fixed_first_node=True)], spherical=True)
    el = mesh.elements
    el.energy[:n_deposit] = core_energy
    el.p_gas[:n_deposit] = gas_pressure(rho0, core_energy, gamma)
    el.sig_r[:n_deposit] = -el.p_gas[:n_deposit]
    el.sig_t[:n_deposit] = -el.p_gas[:n_deposit]
    t_bin = t_end / n_bins
    recorder = Recorder(t_bin=t_bin, n_bins=n_bins + 2, gauge_r=stations.copy(),
                        gauge_body=np.full(stations.size, -1, dtype=np.int64), p_gauge_ambient=0.0)
    c_core = np.sqrt(gamma * (gamma - 1.0) * core_energy)
    problem = Problem(mesh, settings or _sedov_settings(), recorder, K.STOP_TIME, t_end=t_end,
                      dt_first=0.05 * r_core / n_deposit / c_core, dt_max=t_bin)
    stats = run(problem)
    p_s = recorder.gauge_bins[0::3] / t_bin
    times = (np.arange(p_s.shape[1]) + 0.5) * t_bin
    t_arrival = np.full(stations.size, np.nan)
    for g in range(stations.size):
        p = p_s[g]
        k_peak = int(np.argmax(p))
        half = 0.5 * p[k_peak]
        k = int(np.nonzero(p[: k_peak + 1] >= half)[0][0])
        t_arrival[g] = np.interp(half, [p[k - 1], p[k]], [times[k - 1], times[k]]) if k > 0 else times[0]
    e_kin = 0.5 * float(np.sum(mesh.nodes.mass * mesh.nodes.v ** 2))
    e_int = float(np.sum(mesh.elements.mass * mesh.elements.energy))
    return dict(stations=stations, t_arrival=t_arrival, p_peak=recorder.gauge_state[K.G_PS_PEAK].copy(),
                t_peak=recorder.gauge_state[K.G_PS_PEAK_T].copy(), n_steps=stats["n_steps"],
                wall_time_s=stats["wall_time_s"], energy_error=(4.0 * np.pi * (e_kin + e_int) - energy) / energy)
