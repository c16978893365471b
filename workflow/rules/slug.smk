# Section 4: the slug-impact grid, simulated in chunks: every (e, v0) pair of a list of e values and a list
# of v0 values, for one rho_init.


wildcard_constraints:
    rho_init=r"[0-9]+(\.[0-9]+)?",
    es=r"[0-9]+(\.[0-9]+)?(_[0-9]+(\.[0-9]+)?)*",
    v0s=r"[0-9]+(\.[0-9]+)?(_[0-9]+(\.[0-9]+)?)*",


rule simulate_slug:
    input:
        solver=compiled("planar_slug"),
    output:
        chunk=f"{OUT}/slug/chunks/rho_init~{{rho_init}}/e~{{es}}/v0~{{v0s}}.nc",
    log:
        f"{OUT}/logs/slug/rho_init~{{rho_init}}/e~{{es}}/v0~{{v0s}}.log",
    params:
        # everything the chunk is computed from, recorded in it (see stale() in common.smk)
        inputs=chunk_inputs,
    priority: 2
    threads: 1
    resources:
        mem_mb=1000,
        runtime=30,
    script:
        "../scripts/simulate_slug.py"


rule collect_slug:
    input:
        chunks=slug_chunk_files,
    output:
        slug=f"{OUT}/slug.nc",
    log:
        f"{OUT}/logs/collect_slug.log",
    params:
        grid=SLUG_GRID,
        profiles=PROFILE_POINTS,
        run=SLUG_RUN,
        inputs=SLUG_STUDY_INPUTS,
        chunk_records=slug_chunk_records,
    localrule: True
    priority: 4
    threads: 1
    script:
        "../scripts/collect_slug.py"
