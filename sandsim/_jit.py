"""How the solver's numba functions are compiled: one place for the options.

The time loops (``sandsim.solver.kernel.advance`` and the planar slug's) are
built from small functions that must cost nothing to call.  They are inlined
by LLVM (``forceinline``: the function gets LLVM's ``alwaysinline``), not by
numba's own inliner (``inline="always"``), which copies and re-types each
callee's untyped IR at every call site: on a 2-core machine the general
loop compiled in 28 s that way and takes 15-16 s this way (the planar slug's
21 s and 10 s), with the same results to the bit and the same speed.

Every one of them fixes the options that numba would otherwise take from the
function that first compiles it: no reference counting and IEEE division
(``error_model="numpy"``), as the time loops.  Without that, a function first
called from Python (a test, a scene's setup) would be compiled with Python's
division semantics and then linked into the loop, and the cached loop would
depend on the order in which a process called things.
"""

from numba import njit

LOOP_OPTIONS = {"cache": True, "_nrt": False, "error_model": "numpy"}
"""Options of the time loops and of everything inlined into them."""

inlined = njit(forceinline=True, no_cpython_wrapper=True, no_cfunc_wrapper=True, **LOOP_OPTIONS)
"""A piece of a time loop, inlined where it is called; not callable from Python."""

inlined_callable = njit(forceinline=True, **LOOP_OPTIONS)
"""As :data:`inlined`, and also callable from Python (a formula of ``sandsim.materials``,
or a stage that a scene or a test calls on its own)."""

time_loop = njit(**LOOP_OPTIONS)
"""A time loop, called from Python once per run."""

formula = time_loop
"""A formula of ``sandsim.materials`` that the loops call (LLVM inlines it where it is small): compiled
as a time loop is."""

called = njit(no_cpython_wrapper=True, no_cfunc_wrapper=True, **LOOP_OPTIONS)
"""A stage that the loop runs seldom or only in some scenes: a function call of its own,
which costs nothing in a step that does not make it and keeps the loop's code small."""
