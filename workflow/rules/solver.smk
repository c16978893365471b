# Each time loop of the solver is compiled once, in its own job, before the simulations that
# run it (the two loops at once on two cores), instead of by every job that starts with a cold
# numba cache. The simulations take its marker as ancient(): recompiling reruns nothing else.
# A local rule: through Slurm it would add a queued stage before every simulation; where the
# compute nodes' CPUs differ from the submitting machine's, numba recompiles there, once per node.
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
    localrule: True
    threads: 1
    script:
        "../scripts/compile_solver.py"

