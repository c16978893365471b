"""Collect the per-shell charge runs into one (shell, standoff) dataset: results/charge.nc."""

import json


def main(smk, log):
    from sandsim import io, study

    # every run must hold what the config asks for: stand-offs, mesh, solver, physics, version
    for path, inputs, coords in smk.params.run_records:
        study.check_record(path, inputs, coords, what="charge run")
    ds = study.collect_charge(list(smk.input.runs), sweep=smk.params.sweep)
    effective = smk.params.inputs
    ds.attrs.update(io.provenance_attrs("sandsim charge study: bare, dry and wet sand shells "
                                        "(Deshpande et al. 2009, section 5)"))
    ds.attrs.update(
        config_hash=io.config_hash(effective),
        config=json.dumps(effective, sort_keys=True),
        comment=("Per-gauge values on (shell, standoff). Traces (shell, standoff, time) and fronts (shell, "
                 "time) are on one common time axis (time since detonation; see the time coordinate and "
                 "time_step): pressures as averages over its intervals (every impulse kept), 0 after a "
                 "shell's end; fronts interpolated, NaN after it. The runs' own traces are in the per-shell "
                 "files. Variables a shell lacks are NaN there. Swept engineering inputs (config charge.charge_mass, "
                 "..., charge.diameter with several values) are dims after shell; the bare charge repeats "
                 "along the sand's."),
    )
    io.write_netcdf(study.compress(ds), smk.output.charge)
    swept = {key: ds.sizes[key] for key in smk.params.sweep}
    print(f"collected shells {list(ds['shell'].values)} at {ds.sizes['standoff']} stand-offs"
          f"{f', swept {swept}' if swept else ''} from {len(smk.input.runs)} run(s) -> {smk.output.charge}",
          file=log, flush=True)


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
