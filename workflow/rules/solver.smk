# Each time loop of the solver is compiled once, in its own job, before the simulations that
# run it (the two loops at once on two cores), instead of by every job that starts with a cold
# numba cache. The simulations take its marker as ancient(): recompiling reruns nothing else.
wildcard_constraints:
    loop="planar_slug|general",


rule compile_solver:
    output:
        marker=f"{OUT}/solver/{{loop}}.compiled",
    log:
        f"{OUT}/logs/compile_solver/{{loop}}.log",
    params:
        physics_hash=PHYSICS_HASH,
        sandsim_version=SANDSIM_VERSION,
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    script:
        "../scripts/compile_solver.py"

