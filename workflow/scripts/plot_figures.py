"""Draw the figures of one collected dataset (sandsim.plots) as PNG and PDF."""

import time


def main(smk, log):
    import xarray as xr

    from sandsim import plots

    with xr.open_dataset(smk.input.data) as ds:
        ds = ds.load()
    for name in smk.params.figures:
        t0 = time.perf_counter()
        fig = plots.make_figure(name, ds, smk.params.plots)
        plots.save_figure(fig, smk.output[f"{name}_png"], smk.output[f"{name}_pdf"], dpi=smk.params.plots["dpi"])
        print(f"{name}: {time.perf_counter() - t0:.2f} s", file=log, flush=True)


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
