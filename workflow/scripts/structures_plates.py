"""Run the plate experiments of section 5.1 (sandsim.structures.plates), the Fig. 10b analogue.

A Snakemake ``script:``: output.nc, params.plates (the ``structures.plates`` config), log.
"""


def main(smk, log):
    from sandsim import io
    from sandsim.structures import plates

    cfg = smk.params.plates
    charge_kwargs = {key: int(cfg[key]) for key in ("n_elements_gas", "n_elements_sand") if cfg[key] is not None}
    ds = plates.run_experiments(
        [float(r) for r in cfg["distances"]], tuple(cfg["cases"]), plate=plates.ClampedPlate(**cfg["plate"]),
        spacing=float(cfg["gauge_spacing"]), n_points=int(cfg["n_points"]),
        glass_density=float(cfg["glass_density"]), **charge_kwargs)
    io.write_netcdf(ds, smk.output.nc)
    for case in ds.case.values:
        deflection = ds.deflection.sel(case=case).values
        row = ", ".join(f"R={R:g} m: {d * 1e3:.1f} mm" for R, d in zip(ds.R.values, deflection))
        print(f"{case}: {row}", file=log, flush=True)
    print(f"wet > dry > bare at every R: {bool(ds.attrs['ordering_wet_dry_bare'])}; wrote {smk.output.nc}",
          file=log, flush=True)


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
