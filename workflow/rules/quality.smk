# Issue 5: "fast and accurate".  Two named targets, outside the default study:
#   snakemake benchmark   work-precision study, cost growth and the measured savings
#   snakemake stress      stability stress matrix over extreme but valid inputs
# The physics and numerics live in sandsim.workprecision and sandsim.stress; the
# scripts only parse arguments and write files.  They are timing runs, so each
# takes both cores of a workstation (threads: 2).  The interpreter is the one
# running Snakemake, so a virtual environment need not be on PATH.

import sys

PYTHON = sys.executable


rule benchmark:
    output:
        nc=f"{OUT}/benchmark.nc",
        figures=report(
            directory(f"{OUT}/figures/benchmark"),
            patterns=["{name}.png"],
            caption="../report/benchmark.rst",
            category="Work precision",
        ),
    log:
        f"{OUT}/logs/benchmark.log",
    params:
        quick="--quick" if config["quality"]["quick"] else "",
        sandsim_version=SANDSIM_VERSION,
        physics_hash=PHYSICS_HASH,
        quality_hash=QUALITY_HASH,
    threads: 2
    resources:
        runtime=40,
    shell:
        f"{PYTHON} workflow/scripts/benchmark.py --out {{output.nc}} --figures {{output.figures}} {{params.quick}} > {{log}} 2>&1"


rule stress:
    output:
        nc=f"{OUT}/stress.nc",
        figures=report(
            directory(f"{OUT}/figures/stress"),
            patterns=["{name}.png"],
            caption="../report/stress.rst",
            category="Stability",
        ),
    log:
        f"{OUT}/logs/stress.log",
    params:
        quick="--quick" if config["quality"]["quick"] else "",
        workers=config["quality"]["stress_workers"],
        sandsim_version=SANDSIM_VERSION,
        physics_hash=PHYSICS_HASH,
        quality_hash=QUALITY_HASH,
    threads: 2
    resources:
        runtime=40,
    shell:
        f"{PYTHON} workflow/scripts/stress.py --out {{output.nc}} --figures {{output.figures}} {{params.quick}}"
        " --workers {params.workers} > {log} 2>&1"
