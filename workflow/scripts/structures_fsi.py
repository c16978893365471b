"""Run the FSI study of free and sandwich plates (sandsim.structures.study) and write its dataset.

A Snakemake ``script:``: output.nc, params.fsi (the ``structures.fsi`` config), log.
"""


def main(smk, log):
    from sandsim import io
    from sandsim.structures import study

    fsi = smk.params.fsi
    ds = study.run_fsi_study(
        mass_ratios=[float(x) for x in fsi["mass_ratios"]], core_strengths=[float(x) for x in fsi["core_strengths"]],
        v0s=[float(x) for x in fsi["v0"]], sands=list(fsi["sands"]), mass_per_area=float(fsi["mass_per_area"]),
        n_elements=int(fsi["n_elements"]), front_ratio=float(fsi["front_ratio"]),
        back_ratio=float(fsi["back_ratio"]), core_thickness=float(fsi["core_thickness"]),
        densification=float(fsi["densification"]), progress=lambda line: print(line, file=log, flush=True))
    io.write_netcdf(ds, smk.output.nc)
    print(f"wrote {smk.output.nc}: {ds.attrs['n_steps']} steps, solver {ds.attrs['wall_time_s']:.2f} s, "
          f"total {ds.attrs['wall_time_total_s']:.2f} s", file=log, flush=True)


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
