"""Compile the solver's time loops ahead of a sweep, once, instead of in every job.

numba compiles a kernel on its first call and keeps it in its on-disk cache
(``NUMBA_CACHE_DIR``).  Parallel jobs that start with a cold cache would each
compile the same kernel; the Snakemake study instead compiles each time loop
in its own job first (``compile_solver``), both at once, and the simulations
then load them.  Each loop is compiled by running a tiny scene through it,
so that the signature is exactly the one the scenes use.
"""

from __future__ import annotations

LOOPS = ("planar_slug", "general")
"""The time loops: the planar slug's fused loop (a rigid wall or a movable target), and the general loop
(charges, the slug with artificial viscosity)."""


def compile_solver(loop):
    """Compile ``loop`` (or load it from numba's cache); return the seconds spent on it.

    ``planar_slug``: an 8-element slug on the rigid wall; ``general``: a wet
    charge of 4 gas and 8 sand elements, gauge at 0.1 m.  Either takes well
    under a second once compiled.
    """
    from .charge import run_charge
    from .slug import run_slug

    if loop == "planar_slug":
        ds = run_slug(0.6, 0.9, 100.0, n_elements=8, record_profiles=False)
        if ds.attrs["time_loop"] != loop:
            raise RuntimeError(f"the warm-up slug ran the {ds.attrs['time_loop']!r} loop, not {loop!r}")
    elif loop == "general":
        ds = run_charge("wet", standoffs=[0.1], n_elements_gas=4, n_elements_sand=8, n_snapshots=0)
    else:
        raise ValueError(f"loop={loop!r}: valid: {', '.join(map(repr, LOOPS))}")
    return float(ds.attrs["compile_time_s"])
