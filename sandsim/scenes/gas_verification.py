"""Gas-dynamics verification scenes: the Sod shock tube and the Noh implosion.

They run the same kernel as the charges (ideal gas, Eqs. 5.1-5.2, with the
charge scenes' artificial viscosity) so that the exact solutions in
:mod:`sandsim.reference` can score the gas solver.
"""

import numpy as np

from ..input_checks import check_int, check_positive
from ..materials.ideal_gas import gas_specific_energy
from ..materials.presets import GasParameters
from ..solver import kernel as K
from ..solver.integrate import Problem, Recorder, SolverSettings, run
from ..solver.mesh import Body, build_mesh
from .charge import CHARGE_GAS_VISCOSITY


def _element_centres_and_density(mesh):
    x = mesh.nodes.x
    left = mesh.elements.left
    centres = 0.5 * (x[left] + x[left + 1])
    return centres, mesh.elements.mass / mesh.elements.vol, mesh.elements.p_gas


def _to_time(mesh, t_end, dt_first, settings):
    """The configured run of ``mesh`` to the fixed time ``t_end`` (50 output intervals, no gauges)."""
    recorder = Recorder(t_bin=t_end / 50.0, n_bins=64, gauge_r=np.zeros(0), gauge_body=np.zeros(0, dtype=np.int64))
    return Problem(mesh, settings, recorder, K.STOP_TIME, t_end=t_end, dt_first=dt_first, dt_max=t_end / 50.0)


def run_sod(n_elements=200, t_end=0.2, gamma=1.4, viscosity=CHARGE_GAS_VISCOSITY, settings=None):
    """Sod (1978) tube on [0, 1], diaphragm at 0.5, walls at both ends (planar).

    Each half has n_elements/2 equal elements, so the right-hand elements are
    8× lighter (Lagrangian).  Returns (x_centres, density, pressure, stats).
    """
    check_int("n_elements", n_elements, 4)
    check_positive("t_end", t_end)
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
    stats = run(_to_time(mesh, t_end, 1e-3 / n_elements, settings or SolverSettings()))
    return (*_element_centres_and_density(mesh), stats)


def run_noh(n_elements=200, t_end=0.6, gamma=5.0 / 3.0, radius=1.0, viscosity=CHARGE_GAS_VISCOSITY, settings=None):
    """Spherical Noh (1987) implosion: cold gas (ρ = 1, p = 0) moving inward at 1.

    The outer surface is free (the exterior pressure is zero).  Returns
    (r_centres, density, pressure, stats).
    """
    check_int("n_elements", n_elements, 4)
    check_positive("t_end", t_end)
    gas = GasParameters(density=1.0, specific_energy=0.0, gamma=gamma)
    nodes = np.linspace(0.0, radius, n_elements + 1)
    velocity = np.full(nodes.size, -1.0)
    velocity[0] = 0.0
    bodies = [Body("gas", gas, nodes, velocity, viscosity=viscosity, density=1.0, specific_energy=0.0,
                   fixed_first_node=True)]
    mesh = build_mesh(bodies, spherical=True)
    stats = run(_to_time(mesh, t_end, 0.01 * radius / n_elements, settings or SolverSettings()))
    return (*_element_centres_and_density(mesh), stats)
