"""Test configuration shared by the suite."""

import contextlib
import os
from unittest import mock

from hypothesis import settings

from sandsim.solver import integrate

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
