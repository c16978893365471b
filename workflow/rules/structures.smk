# Structures: what the sand does to a panel (sandsim.structures).
#   snakemake structures   the FSI study of free and sandwich plates in the slug scene
#                          (results/structures/fsi.nc) and the plate deflections of the section 5.1
#                          experiments, the Fig. 10b analogue (results/structures/plates.nc), with
#                          their figures (results/figures/structures_*.png|pdf)
# The physics lives in sandsim.structures; the scripts only call it.  Configuration, checks and
# the extension of the default study are in structures_common.smk.


include: "structures_common.smk"


rule structures:
    input:
        f"{OUT}/structures/fsi.nc",
        f"{OUT}/structures/plates.nc",
        structures_figure_files(),


rule structures_fsi:
    input:
        solver=compiled("planar_slug"),
    output:
        nc=f"{OUT}/structures/fsi.nc",
    log:
        f"{OUT}/logs/structures_fsi.log",
    params:
        fsi=STRUCTURES["fsi"],
        sandsim_version=SANDSIM_VERSION,
        physics_hash=PHYSICS_HASH,
        structures_hash=STRUCTURES_HASH,
    priority: 1
    threads: 1
    resources:
        runtime=10,
    script:
        "../scripts/structures_fsi.py"


rule structures_plates:
    input:
        solver=compiled("general"),
    output:
        nc=f"{OUT}/structures/plates.nc",
    log:
        f"{OUT}/logs/structures_plates.log",
    params:
        plates=STRUCTURES["plates"],
        sandsim_version=SANDSIM_VERSION,
        physics_hash=PHYSICS_HASH,
        structures_hash=STRUCTURES_HASH,
    priority: 3
    threads: 1
    resources:
        runtime=10,
    script:
        "../scripts/structures_plates.py"


rule plot_structures:
    input:
        fsi=f"{OUT}/structures/fsi.nc",
        plates=f"{OUT}/structures/plates.nc",
    output:
        **figure_outputs(STRUCTURES_FIGURES, "Structures"),
    log:
        f"{OUT}/logs/plot_structures.log",
    params:
        dpi=PLOTS["dpi"],
        structures_hash=STRUCTURES_HASH,
    localrule: True
    priority: 4
    threads: 1
    script:
        "../scripts/plot_structures.py"
