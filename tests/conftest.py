"""Test configuration shared by the suite."""

import contextlib
import os
from unittest import mock

from hypothesis import settings
from numba import njit

from sandsim.solver import integrate
from sandsim.solver import kernel as K

# CI draws the same examples on every run (a failure there is reproducible and never a coin toss); locally
# hypothesis keeps drawing new ones, which is how it finds corners.
settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


@contextlib.contextmanager
def no_time_loop():
    """Fail if a run gets as far as its time loop (the kernel's compilation): "refused before any work"
    checked by what ran, not by a wall-clock time that a loaded machine can exceed."""
    def reached(*args, **kwargs):
        raise AssertionError("the run reached its time loop: the check must come before any work")

    with mock.patch.object(integrate, "compile_kernel", reached):
        yield


@njit
def element_stage(materials, nodes, elements, bodies, work, ledger, settings, x_new, dt, n_elements):
    """The kernel's element stage on its own: the gas work volumes of the move to ``x_new`` over ``dt``
    (from ``nodes.x`` at velocities ``nodes.v``), then the element update; returns its (status, dt_next).
    The kernel's stages are compiled to be inlined into the time loop and cannot be called from Python."""
    K.gas_work_volumes(materials, nodes, elements, bodies, work, False, dt)
    nodes.x[:] = x_new
    return K.update_elements(materials, nodes, elements, work, ledger, settings, dt, False, False, n_elements)


@njit
def element_step(thickness, visc_a, c2, rate, limit, floor):
    """The kernel's stable step of one element (``kernel._element_step``), callable from a test."""
    return K._element_step(thickness, visc_a, c2, rate, limit, floor)


@njit
def stiffness_stage(materials, nodes, elements, bodies, work, settings, dt, dt_avg, spherical):
    """The kernel's implicit stiffness solve on its own (``kernel.implicit_stiffness``): the nodes' velocities
    are the explicit predictor on entry and the solution on return."""
    K.implicit_stiffness(materials, nodes, elements, bodies, work, settings, dt, dt_avg, spherical)
