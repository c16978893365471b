"""Compile one of the solver's time loops into numba's cache (sandsim.scenes.warm_up) and record it."""

import os
import time


def main(smk, log):
    from sandsim.scenes.warm_up import compile_solver

    loop = smk.wildcards.loop
    start = time.perf_counter()
    seconds = compile_solver(loop)
    total = time.perf_counter() - start
    text = (f"{loop}: compiled or loaded in {seconds:.1f} s ({total:.1f} s with the warm-up run), "
            f"cache {os.environ.get('NUMBA_CACHE_DIR', '(next to the sources)')}, physics {smk.params.physics_hash}")
    print(text, file=log, flush=True)
    with open(smk.output.marker, "w") as handle:
        handle.write(text + "\n")


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
