"""Draw the structures figures (sandsim.plots.structures) from the FSI study and the plate experiments.

A Snakemake ``script:``: input.fsi, input.plates, output.<name>_png / <name>_pdf, params.dpi, log.
"""


def main(smk, log):
    import xarray as xr

    from sandsim.plots import save_figure, structures

    with xr.open_dataset(smk.input.fsi) as fsi, xr.open_dataset(smk.input.plates) as exp:
        for name, fig in (("structures_fsi", structures.fsi_figure(fsi)),
                          ("structures_plates", structures.plate_deflection_figure(exp))):
            save_figure(fig, smk.output[f"{name}_png"], smk.output[f"{name}_pdf"], dpi=int(smk.params.dpi))
            print(f"wrote {name}", file=log, flush=True)


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
