# Section 5: one run per charge configuration (shell, and each combination of swept engineering
# inputs); each run serves every stand-off.


wildcard_constraints:
    run=r"(bare|dry|wet)(__[a-z_]+~[0-9.]+)*",


rule simulate_charge:
    input:
        solver=compiled("general"),
    output:
        run=f"{OUT}/charge/{{run}}.nc",
    log:
        f"{OUT}/logs/charge/{{run}}.log",
    params:
        standoffs=STANDOFFS,
        run=CHARGE_RUN,
        # everything the run is computed from, recorded in it (see stale() in common.smk)
        inputs=charge_inputs,
    # job order on a few cores (priority: higher first): the long runs (charges, plate experiments) as soon as
    # the general loop is compiled, then the slug chunks, the FSI study last; collecting, plots and the report
    # as soon as they can, so that the last figures are drawn while the last runs end
    priority: 3
    threads: 1
    resources:
        mem_mb=2000,
        runtime=60,
    script:
        "../scripts/simulate_charge.py"


rule collect_charge:
    input:
        runs=charge_run_files,
    output:
        charge=f"{OUT}/charge.nc",
    log:
        f"{OUT}/logs/collect_charge.log",
    params:
        shells=SHELLS,
        standoffs=STANDOFFS,
        run=CHARGE_RUN,
        sweep=CHARGE_SWEPT,
        inputs=CHARGE_STUDY_INPUTS,
        run_records=charge_run_records,
    localrule: True
    priority: 4
    threads: 1
    script:
        "../scripts/collect_charge.py"
