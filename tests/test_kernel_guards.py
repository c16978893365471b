"""The kernel's guards stop a run with a clear status instead of writing garbage."""

import numpy as np
import pytest
from conftest import element_stage, element_step

import sandsim
from sandsim.materials.presets import GasParameters
from sandsim.solver import kernel as K
from sandsim.solver.integrate import Problem, Recorder, SolverSettings, _work_arrays, run
from sandsim.solver.mesh import Body, build_mesh


def _gas_bar(gamma=3.0):
    gas = GasParameters(density=1.0, specific_energy=1.0, gamma=gamma)
    return build_mesh([Body("gas", gas, np.linspace(0.0, 1.0, 3), 0.0, density=1.0, specific_energy=1.0)], False)


def _settings_vector(mesh):
    rec = Recorder(t_bin=1e-3, n_bins=10, gauge_r=np.zeros(0), gauge_body=np.zeros(0, dtype=np.int64))
    return Problem(mesh, SolverSettings(), rec, K.STOP_TIME, t_end=1.0, dt_first=1e-3).settings_vector()


def _update(mesh, x_new, dt):
    """Move the nodes to ``x_new`` in one step of ``dt`` from rest and run the element stage."""
    ledger = np.zeros(K.N_ENERGY)
    work = _work_arrays(mesh)
    mesh.nodes.v[:] = (np.asarray(x_new) - mesh.nodes.x) / dt
    return element_stage(mesh.materials, mesh.nodes, mesh.elements, mesh.bodies, work, ledger, _settings_vector(mesh),
                         np.asarray(x_new, dtype=float), dt, mesh.n_elements)[0]


def test_negative_gas_energy_is_caught():
    """An expansion by 10× in one step (adiabatic energy would go below zero for γ = 3) returns
    STATUS_NEGATIVE_ENERGY rather than a negative pressure (Eq. 5.2 guard)."""
    mesh = _gas_bar()
    assert _update(mesh, [0.0, 5.0, 10.0], 1.0) == K.STATUS_NEGATIVE_ENERGY  # each element grows from 0.5 to 5


def test_inverted_element_is_caught():
    """Nodes that cross give STATUS_INVERTED, not a negative volume."""
    mesh = _gas_bar(1.4)
    assert _update(mesh, [0.0, 0.6, 0.5], 1e-3) == K.STATUS_INVERTED


def test_nan_is_caught():
    """A NaN position gives STATUS_NAN."""
    mesh = _gas_bar(1.4)
    assert _update(mesh, [0.0, np.nan, 1.0], 1e-3) == K.STATUS_NAN


def test_a_sound_update_keeps_running():
    """A small, regular step gives STATUS_RUNNING: the stage reports no reason to stop."""
    mesh = _gas_bar(1.4)
    assert _update(mesh, [0.0, 0.5 - 1e-5, 1.0], 1e-3) == K.STATUS_RUNNING


def test_solver_error_message_and_no_dataset():
    """run turns a failure status into SolverError with the time, step and cause."""
    mesh = _gas_bar(1.4)
    rec = Recorder(t_bin=1e-3, n_bins=10, gauge_r=np.zeros(0), gauge_body=np.zeros(0, dtype=np.int64))
    with pytest.raises(sandsim.SolverError, match="time step collapsed"):
        run(Problem(mesh, SolverSettings(dt_min=1.0), rec, K.STOP_TIME, t_end=1.0, dt_first=1e-3))


def test_element_step_cases():
    """The step formula Δr / (a + sqrt(a² + c²)), then the floor, then the volume limit (module docstring)."""
    assert element_step(1e-3, 0.0, 1e6, 0.0, 0.1, 0.0) == 1e-3 / 1e3
    assert element_step(1e-3, 3.0, 16.0, 0.0, 0.1, 0.0) == 1e-3 / (3.0 + 5.0)
    assert element_step(1e-3, 0.0, 0.0, 0.0, 0.1, 0.0) == 1e300  # neither viscosity nor stiffness: unbounded
    assert element_step(1e-3, 0.0, 0.0, 2.0, 0.1, 0.0) == 0.1 / 2.0  # ... but for the volume limit
    assert element_step(1e-3, 0.0, 1e6, 0.0, 0.1, 1e-5) == 1e-5  # held at the floor
    assert element_step(1e-3, 0.0, 1e6, 1e6, 0.1, 0.0) == 0.1 / 1e6  # the volume limit below the formula
    assert np.isnan(element_step(1e-3, np.nan, 1e6, 0.0, 0.1, 0.0))  # a NaN reaches the loop's NaN guard
