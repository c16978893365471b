# Load histories for FE codes (sandsim.loads, as 'sandsim export' writes them), outside the default study:
#   snakemake loads    every slug run's target pressure and every charge run's p_d (one curve per stand-off)
# The format and units come from config loads.format / loads.units (LOADS_EXT, LOADS_UNITS in common.smk).

rule load_slug_chunk:
    input:
        chunk=f"{OUT}/slug/chunks/rho_init~{{rho_init}}/e~{{es}}/v0~{{v0s}}.nc",
    output:
        curves=directory(f"{OUT}/loads/slug/rho_init~{{rho_init}}/e~{{es}}/v0~{{v0s}}"),
    log:
        f"{OUT}/logs/loads/slug/rho_init~{{rho_init}}/e~{{es}}/v0~{{v0s}}.log",
    params:
        ext=LOADS_EXT,
        units=LOADS_UNITS,
    localrule: True
    threads: 1
    script:
        "../scripts/export_loads.py"


rule load_charge:
    input:
        run=f"{OUT}/charge/{{run}}.nc",
    output:
        curves=f"{OUT}/loads/charge/{{run}}{LOADS_EXT}",
    log:
        f"{OUT}/logs/loads/charge/{{run}}.log",
    params:
        ext=LOADS_EXT,
        units=LOADS_UNITS,
    localrule: True
    threads: 1
    script:
        "../scripts/export_loads.py"


rule loads:
    input:
        load_files,
