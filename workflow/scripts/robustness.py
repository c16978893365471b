"""Run the robustness (stability) matrix (sandsim.quality.robustness) and draw its figure.

Usage::

    export NUMBA_CACHE_DIR="$PWD/.numba_cache"
    python workflow/scripts/robustness.py --out results/robustness.nc --figures results/figures/robustness [--quick]
        [--workers 2] [--timeout 300]

Writes the matrix dataset to ``--out`` (netCDF, atomically) and
``robustness_matrix.png`` / ``.pdf`` into the ``--figures`` folder; one
progress line per cell and a summary go to stdout.  Exit status 0 whatever
the cells give (a failing cell is a finding, recorded in the dataset), 2 on
bad arguments.  Also usable as a Snakemake ``script:`` (output.nc,
output.figures (a folder), params.quick/workers/timeout, log).
"""

import argparse
import sys
import time
from pathlib import Path


def run(out, figures_png, figures_pdf, quick, workers, timeout, log):
    from sandsim import io, plots
    from sandsim.plots import robustness as plots_robustness
    from sandsim.quality import robustness

    start = time.perf_counter()
    cells = robustness.build_cells(quick=quick)
    print(f"robustness matrix: {len(cells)} cells ({'quick' if quick else 'full'}), {workers} worker(s), "
          f"timeout {timeout:g} s per cell", file=log, flush=True)

    def progress(done, total, cell, result):
        print(f"[{done}/{total}] {cell.row} = {cell.label}: {robustness.STATUS_NAMES[result['status']]} "
              f"({result['wall_time']:.2f} s, dE={result['energy_error']:.2e}) {result['reason'] or result['message']}",
              file=log, flush=True)

    results = robustness.run_matrix(cells, max_workers=workers, timeout=timeout, progress=progress)
    elapsed = time.perf_counter() - start
    config = dict(quick=bool(quick), workers=int(workers), timeout=float(timeout))
    ds = robustness.to_dataset(cells, results, config=config)
    ds.attrs["total_wall_time_s"] = elapsed
    io.write_netcdf(ds, out)
    fig = plots_robustness.robustness_matrix(ds)
    plots.save_figure(fig, figures_png, figures_pdf, dpi=150)
    summ = robustness.summary(ds)
    print(f"done in {elapsed:.1f} s: {summ['n_pass']} pass, {summ['n_clear_error']} clear-error, "
          f"{summ['n_fail']} fail of {summ['n_cells']} (pass fraction {summ['pass_fraction']:.3f}); "
          f"largest |energy error| {abs(summ['max_abs_energy_error']):.3g} at {summ['max_abs_energy_error_cell']}",
          file=log, flush=True)
    for line in robustness.failures(ds):
        print("  " + line, file=log, flush=True)
    print(f"wrote {out}, {figures_png}, {figures_pdf}", file=log, flush=True)
    return ds


def run_into(out, figures, quick, workers, timeout, log):
    """:func:`run` with the figure written as ``robustness_matrix.png`` / ``.pdf`` into the folder ``figures``."""
    folder = Path(figures)
    folder.mkdir(parents=True, exist_ok=True)
    return run(out, folder / "robustness_matrix.png", folder / "robustness_matrix.pdf", quick, workers, timeout, log)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, help="netCDF file of the matrix")
    parser.add_argument("--figures", required=True, help="folder for robustness_matrix.png / .pdf")
    parser.add_argument("--quick", action="store_true", help="2-3 values per axis (CI, < 3 min)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--timeout", type=float, default=300.0, help="wall-clock guard per cell [s] (default 300)")
    args = parser.parse_args(argv)
    if args.workers < 1 or args.timeout <= 0:
        parser.error("--workers must be >= 1 and --timeout > 0")
    run_into(args.out, args.figures, args.quick, args.workers, args.timeout, sys.stdout)
    return 0


def snakemake_main(smk, log):
    return run_into(smk.output.nc, smk.output.figures, bool(smk.params.get("quick", False)),
                    int(smk.params.get("workers", 2)), float(smk.params.get("timeout", 300.0)), log)


if __name__ == "__main__":
    if "snakemake" in globals():
        from _joblog import run_job

        run_job(snakemake_main, snakemake)  # noqa: F821 (injected by Snakemake)
    else:
        sys.exit(main())
