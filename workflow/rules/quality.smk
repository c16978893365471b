# Quality targets, outside the default study:
#   snakemake work_precision   what each digit of accuracy costs (meshes and solver options against
#                              Richardson references), the library defaults chosen from it, the
#                              cost growth and the measured savings of each shortcut a scene takes
#   snakemake robustness       robustness (stability) matrix over extreme but valid inputs: every
#                              run completes or stops with a clear error
# The physics and numerics live in sandsim.quality.work_precision and sandsim.quality.robustness;
# the scripts only parse arguments and write files.  They are timing runs, so each takes both
# cores of a workstation (threads: 2).  The interpreter is the one running Snakemake, so a
# virtual environment need not be on PATH.

import sys

PYTHON = sys.executable


rule work_precision:
    input:
        solver=compiled("general", "planar_slug"),
    output:
        nc=f"{OUT}/work_precision.nc",
        figures=report(
            directory(f"{OUT}/figures/work_precision"),
            patterns=["{name}.png"],
            caption="../report/work_precision.rst",
            category="Work precision",
        ),
    log:
        f"{OUT}/logs/work_precision.log",
    params:
        quick="--quick" if config["quality"]["quick"] else "",
        sandsim_version=SANDSIM_VERSION,
        physics_hash=PHYSICS_HASH,
        quality_hash=QUALITY_HASH,
    threads: 2
    resources:
        runtime=40,
    shell:
        f"{PYTHON} workflow/scripts/work_precision.py --out {{output.nc}} --figures {{output.figures}} {{params.quick}}"
        " > {log} 2>&1"


rule robustness:
    input:
        solver=compiled("general", "planar_slug"),
    output:
        nc=f"{OUT}/robustness.nc",
        figures=report(
            directory(f"{OUT}/figures/robustness"),
            patterns=["{name}.png"],
            caption="../report/robustness.rst",
            category="Robustness",
        ),
    log:
        f"{OUT}/logs/robustness.log",
    params:
        quick="--quick" if config["quality"]["quick"] else "",
        workers=config["quality"]["robustness_workers"],
        sandsim_version=SANDSIM_VERSION,
        physics_hash=PHYSICS_HASH,
        quality_hash=QUALITY_HASH,
    threads: 2
    resources:
        runtime=40,
    shell:
        f"{PYTHON} workflow/scripts/robustness.py --out {{output.nc}} --figures {{output.figures}} {{params.quick}}"
        " --workers {params.workers} > {log} 2>&1"
