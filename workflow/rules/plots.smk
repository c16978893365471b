# Figures (sandsim.plots) and the HTML report.


rule plot_slug:
    input:
        data=f"{OUT}/slug.nc",
    output:
        **figure_outputs(SLUG_FIGURES, "Slug impact (section 4)"),
    log:
        f"{OUT}/logs/plot_slug.log",
    params:
        figures=SLUG_FIGURES,
        plots=PLOTS,
        plots_hash=PLOTS_HASH,
    localrule: True
    priority: 4
    threads: 1
    script:
        "../scripts/plot_figures.py"


if SHELLS:

    rule plot_charge:
        input:
            data=f"{OUT}/charge.nc",
        output:
            **figure_outputs(CHARGE_FIGURES, "Charges (section 5)"),
        log:
            f"{OUT}/logs/plot_charge.log",
        params:
            figures=CHARGE_FIGURES,
            plots=PLOTS,
            plots_hash=PLOTS_HASH,
        localrule: True
        priority: 4
        threads: 1
        script:
            "../scripts/plot_figures.py"


rule report:
    input:
        data=[f"{OUT}/slug.nc"] + ([f"{OUT}/charge.nc"] if SHELLS else []),
        figures=figure_files(),
    output:
        html=f"{OUT}/report.html",
    log:
        f"{OUT}/logs/report.log",
    params:
        snakefile=workflow.main_snakefile,
    localrule: True
    priority: 5
    threads: 1
    script:
        "../scripts/make_report.py"
