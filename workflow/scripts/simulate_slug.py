"""Run one chunk of slug grid points with sandsim.run_slug and write them as one netCDF file.

A chunk is every (e, v0) pair of its lists of e and v0 values, for one rho_init.  Snakemake
passes everything the chunk is computed from in params.inputs: the grid values (rho_init, e,
v0), the (e, v0) pairs whose profiles are kept (profiles), the mesh, the solver settings, the
sandsim version and the physics hash.  The file records them (attributes
``config`` and ``config_hash``), so a chunk says what it holds and the workflow can tell when
it no longer matches the config.  The log gets a line per 10 % of each run and one per grid point.
"""

import json
import time


def main(smk, log):
    import sandsim
    from sandsim import io, study

    run = smk.params.inputs
    rho_init = float(run["rho_init"])
    es, v0s = [float(e) for e in run["e"]], [float(v) for v in run["v0"]]
    if es != study.parse_values(smk.wildcards.es) or v0s != study.parse_values(smk.wildcards.v0s):
        raise ValueError(f"params.inputs e={es}, v0={v0s} do not match the chunk's path "
                         f"e~{smk.wildcards.es}/v0~{smk.wildcards.v0s}")
    limit = float(smk.config.get("slug", {}).get("solver", {}).get("wall_time_limit", 3600.0))
    settings = sandsim.SolverSettings(**run["solver"], wall_time_limit=limit)
    profiles = {(float(e), float(v)) for e, v in run["profiles"]}
    points = [(e, v0) for e in es for v0 in v0s]
    tag = f"slug rho_init={study.format_value(rho_init)}"
    print(f"[{tag}] {len(points)} point(s): e = {smk.wildcards.es.replace('_', ', ')}; "
          f"v0 = {smk.wildcards.v0s.replace('_', ', ')} m/s; "
          f"n_elements={run['n_elements']}, solver={run['solver']}, sandsim {sandsim.__version__}",
          file=log, flush=True)

    from sandsim.progress import TenPercentLines
    from sandsim.solver import integrate

    runs = []
    start = time.perf_counter()
    for i, (e, v0) in enumerate(points, 1):
        integrate.default_progress = TenPercentLines(f"[{tag}] point {i}/{len(points)}", file=log)
        t0 = time.perf_counter()
        ds = sandsim.run_slug(rho_init, e, v0, mass_per_area=run["mass_per_area"], n_elements=run["n_elements"],
                              settings=settings, record_profiles=True)
        runs.append(ds)
        print(f"[{tag}] point {i}/{len(points)} e={study.format_value(e)} v0={study.format_value(v0)} m/s: "
              f"I_t/I_0={float(ds.I_ratio):.4f}, "
              f"p_peak={float(ds.p_peak) / 1e6:.4g} MPa, {int(ds.attrs['n_steps'])} steps, "
              f"{time.perf_counter() - t0:.2f} s", file=log, flush=True)

    out = study.slug_runs_to_dataset(runs, profile_points=[(rho_init, e, v) for e, v in sorted(profiles)])
    effective = run
    out.attrs.update(io.provenance_attrs("sandsim slug impact on a rigid target, one chunk of the study grid "
                                         "(Deshpande et al. 2009, section 4)"))
    out.attrs.update(
        config_hash=io.config_hash(effective),
        config=json.dumps(effective, sort_keys=True),
        physics_hash=run["physics_hash"],
        **{f"solver_{key}": value for key, value in run["solver"].items()},
    )
    io.write_netcdf(study.compress(out), smk.output.chunk)
    print(f"[{tag}] done: {len(points)} point(s) in {time.perf_counter() - start:.2f} s -> {smk.output.chunk}",
          file=log, flush=True)


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
