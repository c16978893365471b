"""Run the work-precision study (sandsim.quality.work_precision) and draw its figures.

Usage::

    export NUMBA_CACHE_DIR="$PWD/.numba_cache"
    python workflow/scripts/work_precision.py --out results/work_precision.nc --figures results/figures/work_precision
        [--quick] [--repeats N] [--families loose_slug,wet,...] [--no-skip] [--replot]
        [--baseline OLD.nc [--baseline-label LABEL]]

Writes the study dataset to ``--out`` (netCDF, atomically, via
``sandsim.io.write_netcdf``), and into the ``--figures`` folder
``work_precision``, ``work_precision_worst``, ``work_precision_convergence``,
``work_precision_cost`` and ``work_precision_skip`` as PNG and PDF, plus
``work_precision_table.txt`` (the tables printed to stdout).  Progress lines
go to stdout.  ``--quick``: coarse ladders and one repeat (CI, < 3 min); the
full study takes ≈ 15 min on 2 cores.  Exit status 0 on success, 2 on bad
arguments.  ``--replot`` redraws the figures and tables from an existing
``--out`` file without running anything (the defaults are re-chosen from the
stored measurements; the file itself is not changed).  Also usable as a
Snakemake ``script:`` (output.nc, output.figures (a folder), params.quick, log).
``--baseline OLD.nc``: also draw ``work_precision_before_after`` (this study
and the one in OLD.nc, e.g. run on an earlier commit on the same machine, on
the same axes).
"""

import argparse
import sys
import time
from pathlib import Path


def draw(ds, figures, say, baseline=None, baseline_label="baseline"):
    """Write every figure (PNG + PDF) and work_precision_table.txt into the folder ``figures``; returns the report."""
    import xarray as xr

    from sandsim import plots
    from sandsim.plots import work_precision as plots_wp
    from sandsim.quality import work_precision

    figures = Path(figures)
    figures.mkdir(parents=True, exist_ok=True)
    written = []
    drawn = plots_wp.make_all(ds)
    if baseline is not None:
        with xr.open_dataset(baseline) as old:
            drawn["work_precision_before_after"] = plots_wp.before_after(old.load(), ds, baseline_label)
    for stem, fig in drawn.items():
        written += plots.save_figure(fig, figures / f"{stem}.png", figures / f"{stem}.pdf", dpi=150)
    report = work_precision.full_report(ds)
    table = figures / "work_precision_table.txt"
    table.write_text(report)
    say("")
    say(report)
    say(f"wrote {table} and {len(written)} figure files in {figures}")
    return report


def run(out, figures, quick, repeats=None, families=None, skip=True, log=None, replot=False, baseline=None,
        baseline_label="baseline"):
    import xarray as xr

    from sandsim import io
    from sandsim.quality import work_precision

    log = log or sys.stdout

    def say(text):
        print(text, file=log, flush=True)

    start = time.perf_counter()
    if replot:
        with xr.open_dataset(out) as stored:
            ds = stored.load()
        # the choice is a function of the stored measurements: redo it with this version's rule
        chosen = ("chosen_", "library_default_", "n_untrusted", "slug_chosen_", "slug_library_")
        ds = work_precision.apply_reporting_rules(ds.drop_vars([v for v in ds.data_vars if str(v).startswith(chosen)]))
        ds = ds.merge(work_precision.choose_defaults(ds)).merge(work_precision.choose_slug_defaults(ds))
        draw(ds, figures, say, baseline, baseline_label)
        return ds
    say(f"work-precision study ({'quick' if quick else 'full'}) -> {out}, figures in {figures}")
    ds = work_precision.run_study(quick=quick, repeats=repeats, families=families, skip=skip, log=say)
    io.write_netcdf(ds, out)
    draw(ds, figures, say, baseline, baseline_label)
    say(f"done in {time.perf_counter() - start:.1f} s; wrote {out}")
    return ds


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, help="netCDF file of the study")
    parser.add_argument("--figures", required=True, help="folder for the PNG/PDF figures and work_precision_table.txt")
    parser.add_argument("--quick", action="store_true", help="coarse ladders, 1 repeat (CI, < 3 min)")
    parser.add_argument("--repeats", type=int, default=None, help="timing repeats (default 3; quick 1)")
    parser.add_argument("--families", default=None, help="comma-separated subset of families (default all)")
    parser.add_argument("--no-skip", action="store_true", help="leave out the skip measurements")
    parser.add_argument("--replot", action="store_true", help="redraw figures and tables from an existing --out file")
    parser.add_argument("--baseline", default=None, help="another study's netCDF file: also draw both on one figure")
    parser.add_argument("--baseline-label", default="baseline", help="its label in that figure")
    args = parser.parse_args(argv)
    if args.baseline is not None and not Path(args.baseline).is_file():
        parser.error(f"--baseline {args.baseline!r}: no such file")
    if args.repeats is not None and args.repeats < 1:
        parser.error("--repeats must be >= 1")
    families = [f.strip() for f in args.families.split(",") if f.strip()] if args.families else None
    try:
        run(args.out, args.figures, args.quick, args.repeats, families, not args.no_skip, replot=args.replot,
            baseline=args.baseline, baseline_label=args.baseline_label)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


def snakemake_main(smk, log):
    return run(smk.output.nc, smk.output.figures, bool(smk.params.get("quick", False)), log=log)


if __name__ == "__main__":
    if "snakemake" in globals():
        from _joblog import run_job

        run_job(snakemake_main, snakemake)  # noqa: F821 (injected by Snakemake)
    else:
        sys.exit(main())
