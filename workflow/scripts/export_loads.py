"""Write the load curves of one charge run, or of every slug run in one chunk (sandsim.loads): one file
per run, ``e~<e>__v0~<v0>`` in the chunk's folder."""

from pathlib import Path


def main(smk, log):
    import xarray as xr

    from sandsim import loads, study

    units, ext = smk.params.units, smk.params.ext
    if smk.rule == "load_charge":
        with xr.open_dataset(smk.input.run) as ds:
            jobs = [(ds.load(), Path(smk.output.curves))]
    else:
        with xr.open_dataset(smk.input.chunk) as chunk:
            chunk = chunk.load()
        folder = Path(smk.output.curves)
        folder.mkdir(parents=True, exist_ok=True)
        rho_init = float(smk.wildcards.rho_init)
        jobs = [(loads.chunk_run(chunk, rho_init, e, v0),
                 folder / f"e~{study.format_value(e)}__v0~{study.format_value(v0)}{ext}")
                for e in study.parse_values(smk.wildcards.es) for v0 in study.parse_values(smk.wildcards.v0s)]
    for ds, path in jobs:
        for curve in loads.write_load_curves(ds, path, units=units):
            error = curve["integral"] / curve["impulse"] - 1.0 if curve["impulse"] else float("nan")
            print(f"{path.name} {curve['name']}: {curve['points']} points, integral {curve['integral']:.6g} Pa s, "
                  f"stored impulse {curve['impulse']:.6g} Pa s (relative difference {error:.2e})",
                  file=log, flush=True)


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
