# sandsim study pipeline: the slug-impact grid (Deshpande et al. 2009, section 4) and the
# bare, dry and wet charges (section 5), collected into results/slug.nc and results/charge.nc,
# drawn as figures and bundled in results/report.html.
#
#   snakemake --workflow-profile workflow/profiles/default            # local, 2 cores
#   snakemake --workflow-profile workflow/profiles/slurm              # on a Slurm cluster
#   snakemake --workflow-profile workflow/profiles/default --configfile config/ci.yaml
#   snakemake --workflow-profile workflow/profiles/default work_precision   # cost of accuracy, defaults, shortcuts
#   snakemake --workflow-profile workflow/profiles/default robustness       # robustness (stability) matrix
#   snakemake --workflow-profile workflow/profiles/default loads            # load curves for FE codes
#
# The physics lives in the sandsim package; the rules only call it.

configfile: "config/config.yaml"


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/solver.smk"
include: "workflow/rules/structures.smk"
include: "workflow/rules/slug.smk"
include: "workflow/rules/charge.smk"
include: "workflow/rules/plots.smk"
include: "workflow/rules/quality.smk"
include: "workflow/rules/loads.smk"


rule all:
    default_target: True
    input:
        all_targets(),
