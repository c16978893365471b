"""Run one charge (bare, dry or wet shell) with sandsim.run_charge for every stand-off."""

import inspect
import json
import time


def charge_kwargs(run_charge, options):
    """The configured options (None: scene default) that run_charge accepts, or a clear error."""
    chosen = {key: value for key, value in options.items() if value is not None}
    parameters = inspect.signature(run_charge).parameters
    if not any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values()):
        unknown = sorted(set(chosen) - set(parameters))
        if unknown:
            raise ValueError(f"config key(s) {['charge.' + k for k in unknown]} are not parameters of "
                             f"sandsim.run_charge{inspect.signature(run_charge)}; set them to null")
    return chosen


def main(smk, log):
    import sandsim
    from sandsim import io, study

    run_charge = getattr(sandsim, "run_charge", None)
    if run_charge is None:
        raise RuntimeError(f"sandsim {sandsim.__version__} has no run_charge; the charge study needs it "
                           "(or set charge.shells: [] to skip it)")
    inputs = smk.params.inputs
    shell, label = inputs["shell"], smk.wildcards.run
    standoffs = [float(s) for s in smk.params.standoffs]
    # the options, then the engineering inputs of this run (charge mass, shell, sand)
    engineering = {k: inputs[k] for k in study.CHARGE_SWEEP_KEYS if k in inputs}
    kwargs = charge_kwargs(run_charge, dict(smk.params.run, **engineering))
    print(f"[charge {label}] start: standoffs={standoffs} m, options={kwargs}, sandsim {sandsim.__version__}",
          file=log, flush=True)
    t0 = time.perf_counter()
    if "wall_time_limit" in inspect.signature(run_charge).parameters:
        kwargs.setdefault("wall_time_limit", float(smk.config.get("charge", {}).get("wall_time_limit", 3600.0)))
    from sandsim.progress import TenPercentLines
    from sandsim.solver import integrate

    integrate.default_progress = TenPercentLines(f"[charge {label}]", file=log)
    ds = run_charge(shell=shell, standoffs=standoffs, **kwargs)
    print(f"[charge {label}] done: {ds.attrs.get('n_steps', '?')} steps, t_end={ds.attrs.get('t_end', '?')} s, "
          f"{time.perf_counter() - t0:.1f} s", file=log, flush=True)
    effective = smk.params.inputs
    ds.attrs.update(io.provenance_attrs(f"sandsim {shell} charge (Deshpande et al. 2009, section 5)"))
    ds.attrs.update(config_hash=io.config_hash(effective), config=json.dumps(effective, sort_keys=True),
                    physics_hash=effective["physics_hash"])
    io.write_netcdf(study.compress(ds), smk.output.run)


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
