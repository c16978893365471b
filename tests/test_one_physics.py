"""The kernel runs the materials functions: what tests/test_granular.py and the ideal-gas tests check is what runs.

Each test takes one element through one kernel stage (``kernel.update_elements``)
and compares its new state, exactly (==), with the materials function applied
to the same inputs.
"""

import numpy as np
from conftest import element_stage

from sandsim.materials.granular import (
    bagnold_g,
    bagnold_prefactor,
    bagnold_stress,
    consolidation_stress,
    linear_concentration,
    relative_density,
)
from sandsim.materials.ideal_gas import gas_energy_from_work, gas_energy_update, gas_pressure
from sandsim.materials.presets import SAND_SECTION4, GasParameters
from sandsim.solver import kernel as K
from sandsim.solver.integrate import Problem, Recorder, SolverSettings, _work_arrays, no_gauges
from sandsim.solver.mesh import Body, build_mesh


def _step(mesh, dt, skip_free_flight=True):
    gauge_r, gauge_body = no_gauges()
    recorder = Recorder(t_bin=1.0, n_bins=4, gauge_r=gauge_r, gauge_body=gauge_body)
    settings = Problem(mesh, SolverSettings(skip_free_flight=skip_free_flight), recorder, K.STOP_TIME, t_end=1.0,
                       dt_first=dt).settings_vector()
    work = _work_arrays(mesh)  # from rest: v^{n-1/2} = 0
    x_new = mesh.nodes.x.copy()
    mesh.nodes.x[:] = x_new - dt * mesh.nodes.v
    status, _ = element_stage(mesh.materials, mesh.nodes, mesh.elements, mesh.bodies, work, np.zeros(K.N_ENERGY),
                              settings, x_new, dt, mesh.n_elements)
    assert status == K.STATUS_RUNNING


def test_gas_energy_update_is_the_materials_function():
    """A compressed ideal-gas element: the stored E is ideal_gas.gas_energy_from_work over the work volume
    of the momentum update; p_new = ideal_gas.gas_pressure of gas_energy_update from mid-step to the end."""
    gas = GasParameters(density=1.3, specific_energy=2.5e5, gamma=1.4)
    mesh = build_mesh([Body("gas", gas, np.linspace(0.0, 1.0, 3), 0.0, density=gas.density,
                            specific_energy=gas.specific_energy)], spherical=False)
    el = mesh.elements
    e_old, p_old, mass = float(el.energy[0]), float(el.p_gas[0]), float(el.mass[0])
    dt = 1e-4
    mesh.nodes.x[1] -= 0.01  # element 0 compressed by 2 % in the step
    mesh.nodes.v[1] = -0.01 / dt
    _step(mesh, dt)
    vol_new = float(el.vol[0])
    assert vol_new == 0.49
    work_volume = dt * 0.5 * (-0.01 / dt)  # Δt (v_old + v_new)/2 at the node that moved
    e_half = gas_energy_from_work(e_old, p_old, 0.0, work_volume, mass)
    assert el.energy[0] == e_half
    vol_mid = 0.495
    e_now = gas_energy_update(e_half, gas_pressure(mass / vol_mid, e_half, gas.gamma), float(el.q[0]), vol_mid,
                              vol_new, mass, gas.gamma)
    assert el.p_gas[0] == gas_pressure(mass / vol_new, e_now, gas.gamma)
    assert el.sig_r[0] == -(el.p_gas[0] - gas.ambient_pressure)


def test_consolidation_stress_is_the_materials_function():
    """A sand element at rest below V_crit: σ = granular.consolidation_stress (Eq. 3.23)."""
    sand = SAND_SECTION4
    mesh = build_mesh([Body("sand", sand, np.linspace(0.0, 1e-3, 3), 0.0, density=sand.smeared_density)],
                      spherical=False)
    el = mesh.elements
    vol_crit = float(el.vol0[0]) * sand.rho_init / sand.rho_crit
    mesh.nodes.x[1] = mesh.nodes.x[0] + 0.98 * vol_crit  # 2 % below V_crit, at rest
    _step(mesh, 1e-9)
    expected = consolidation_stress(float(el.vol[0]), float(el.vol0[0]) * mesh.materials[0, K.M_CRIT_RATIO],
                                    sand.kappa)
    assert expected < 0.0
    assert el.sig_r[0] == expected and el.sig_t[0] == expected


def test_bagnold_stress_is_the_materials_function():
    """A loose sand element compressing in uniaxial strain: σ^D = granular.bagnold_stress with
    g = λ(ρ̄)² e ζ ρ D² (Eqs. 3.8, 3.18, 3.24) at the mid-step rate."""
    sand = SAND_SECTION4
    mesh = build_mesh([Body("sand", sand, np.linspace(0.0, 1e-3, 3), 0.0, density=sand.smeared_density)],
                      spherical=False)
    el = mesh.elements
    dt = 1e-8
    mesh.nodes.v[0] = 10.0  # element 0 closes at 10 m/s
    mesh.nodes.x[0] += dt * 10.0
    _step(mesh, dt, skip_free_flight=False)
    xa, xb = mesh.nodes.x[0], mesh.nodes.x[1]
    d_r = (0.0 - 10.0) / ((xb - 0.5 * dt * 0.0) - (xa - 0.5 * dt * 10.0))
    rho_bar = relative_density(float(el.vol[0]), float(el.vol0[0]), sand.rho_init, sand.rho_crit)
    g = bagnold_g(linear_concentration(rho_bar), bagnold_prefactor(sand.e, sand.rho_solid, sand.diameter))
    sig_r, sig_t, _, _ = bagnold_stress(d_r, 0.0, g, sand.alpha, sand.beta)
    assert sig_r < 0.0
    assert el.sig_dynamic_r[0] == sig_r and el.sig_dynamic_t[0] == sig_t
    assert el.sig_r[0] == sig_r  # loose: no consolidation stress
