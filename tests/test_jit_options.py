"""Every compiled function of the solver and the materials is compiled as the time loops are.

numba gives a function that does not fix an option the value of the function
that compiles it first.  A formula first called from Python (a test, a scene's
setup) would then be compiled with Python's division semantics and reference
counting, and linked so into a loop compiled later in the same process and
cached: the cached loop would depend on what the process called first.
"""

import importlib
import math

import pytest
from numba.core.registry import CPUDispatcher

from sandsim import _jit
from sandsim.materials import granular, ideal_gas

MODULES = [
    "sandsim.materials.granular",
    "sandsim.materials.drucker_prager",
    "sandsim.materials.ideal_gas",
    "sandsim.solver.kernel",
    "sandsim.solver.planar_slug",
]


def _dispatchers():
    for name in MODULES:
        module = importlib.import_module(name)
        for attr, value in vars(module).items():
            if isinstance(value, CPUDispatcher) and value.py_func.__module__ == name:
                yield f"{name}.{attr}", value


def test_the_modules_hold_compiled_functions():
    names = [name for name, _ in _dispatchers()]
    assert len(names) > 60, names  # 86 when written: a rename of the modules must not empty the check below
    assert "sandsim.solver.kernel.advance" in names


@pytest.mark.parametrize("name,dispatcher", list(_dispatchers()), ids=lambda v: v if isinstance(v, str) else "")
def test_compiled_with_the_loops_options(name, dispatcher):
    options = dispatcher.targetoptions
    for key, value in _jit.LOOP_OPTIONS.items():
        if key == "cache":
            assert type(dispatcher._cache).__name__ == "FunctionCache", f"{name}: not cached on disk"
        else:
            assert options.get(key) == value, f"{name}: {key}={options.get(key)!r}, the loops use {value!r}"
    # numba's own inliner re-types the callee at every call site: the general loop took 29 s to compile with it
    assert options.get("inline", "never") == "never", f"{name}: inline={options['inline']!r}; use sandsim._jit.inlined"


def test_a_formula_called_from_python_divides_as_the_loop_does():
    # IEEE division, as in the loops: 1/0 is inf, not a ZeroDivisionError
    assert granular.linear_concentration_from_root(1.0) == math.inf
    assert math.isnan(ideal_gas.gas_energy_update(1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 1.4))
