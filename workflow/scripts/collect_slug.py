"""Collect the slug chunk files into one (rho_init, e, v0) dataset: results/slug.nc."""

import json
import time


def main(smk, log):
    from sandsim import io, study

    start = time.perf_counter()
    grid = smk.params.grid
    # every chunk must hold what the config asks for: grid values, mesh, solver, physics, version
    for path, inputs, coords in smk.params.chunk_records:
        study.check_record(path, inputs, coords, what="slug chunk")
    ds = study.collect_slug(smk.input.chunks, grid["rho_init"], grid["e"], grid["v0"],
                            profile_points=smk.params.profiles)
    effective = smk.params.inputs
    ds.attrs.update(io.provenance_attrs("sandsim slug-impact study on a rigid target "
                                        "(Deshpande et al. 2009, section 4)"))
    ds.attrs.update(
        config_hash=io.config_hash(effective),
        config=json.dumps(effective, sort_keys=True),
        **{f"solver_{key}": value for key, value in smk.params.run["solver"].items()},
        comment=("Scalars on (rho_init, e, v0). p_target(rho_init, e, v0, time) is on one common time axis "
                 "(time since impact; see the time coordinate and time_step): averages over its intervals of "
                 "each run's own output intervals, which keeps every impulse, and 0 after a run's end. The "
                 "runs' own traces are in the chunk files. Profiles are kept for the points labelled on the "
                 "profile dimension."),
    )
    io.write_netcdf(study.compress(ds), smk.output.slug)
    print(f"collected {ds.sizes['rho_init']} x {ds.sizes['e']} x {ds.sizes['v0']} points from "
          f"{len(smk.input.chunks)} chunk(s) in {time.perf_counter() - start:.2f} s -> {smk.output.slug}",
          file=log, flush=True)


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
