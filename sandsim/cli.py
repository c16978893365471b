"""Command-line interface: ``sandsim slug`` and ``sandsim charge``.

Every run writes one netCDF file atomically (:func:`sandsim.io.write_netcdf`)
and prints a one-line summary.  Exit status:

* 0 - success, the output file was written;
* 1 - the requested scene is not available in this installation, or the
  output file could not be written;
* 2 - bad input (argparse usage errors and the library's ``ValueError``);
* 3 - the solver failed (:class:`sandsim.SolverError`), or the run passed
  the wall-clock limit ``--time-limit``;
* 130 - interrupted (Ctrl-C).

On a non-zero status no output file is written.  Ctrl-C stops a run within
about a second.
"""

import argparse
import math
import os
import sys
import textwrap
import time
from pathlib import Path

from ._version import __version__

PROG = "sandsim"

EXIT_OK = 0
EXIT_UNAVAILABLE = 1
EXIT_BAD_INPUT = 2
EXIT_SOLVER = 3
EXIT_INTERRUPTED = 130
DEFAULT_TIME_LIMIT = 600.0
"""Default wall-clock limit of a CLI run [s] (the library's own default is 3600 s)."""

DESCRIPTION = f"""\
sandsim {__version__}: sand-ejecta loads on structures from landmines and
buried charges, after Deshpande, McMeeking, Wadley & Evans (2009), J. Mech.
Phys. Solids 57, 1139-1164.  A granular constitutive model (Bagnold-type
dynamic stresses plus a consolidation branch) is integrated by a fast 1D
Lagrangian solver (numba).

scenes:
  slug     a 1D sand slug of mass per area m hitting a rigid, stationary
           target at speed v0 (paper section 4): the target pressure
           p_target(t), the transmitted impulse ratio I_t/I_0, profiles
  charge   a TNT sphere (0.454 kg), bare or in a 12 cm shell of dry or wet
           sand, with gauges at stand-offs s (paper section 5): stagnation
           and static pressures p_d(t), p_s(t), impulse I_s

All inputs and outputs are SI: m, s, kg, Pa, m s-1, kg m-2.  Pressure is
positive in compression, stress positive in tension.  Results are netCDF
(CF-1.10) files; read them with xarray.open_dataset.  Use
'sandsim <scene> --help' for a scene's options.
"""

EPILOG = """\
examples:
  sandsim slug --rho-init 0.1 --e 0.9 --v0 500 --out slug.nc
  sandsim slug --rho-init 0.6 --e 0.01 --v0 1000 --n-elements 240 --out dense.nc
  sandsim charge --shell wet --standoff 0.1 0.3 0.9 --out wet.nc
  sandsim charge --shell bare --charge-mass 3.632 --json --quiet --out bare.nc

A run longer than a few seconds shows a progress bar on stderr (--quiet: none);
--json prints the summary as one JSON object on stdout.

exit status: 0 written, 1 scene unavailable or output not writable,
2 bad input (also a run too large to finish within the limits), 3 solver
failure or --time-limit passed, 130 interrupted (Ctrl-C stops a run within
about a second; no output file is written on failure).  The first run in a fresh
environment compiles the solver (about 20 s, announced on stderr); set
NUMBA_CACHE_DIR to a writable folder to keep the compiled code between runs.
Without --out, a run writes slug_rho<R>_e<E>_v<V>.nc or charge_<shell>.nc in
the working directory; --out must end in .nc.
"""


def _wrap(text):
    return textwrap.fill(text, width=78)


def build_parser():
    parser = argparse.ArgumentParser(prog=PROG, description=DESCRIPTION, epilog=EPILOG, allow_abbrev=False,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="{slug,charge,export}", title="subcommands")

    slug = sub.add_parser(
        "slug", allow_abbrev=False,
        help="section 4: a sand slug hitting a rigid target",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=_wrap("Run the section 4 slug impact (uniaxial strain, rigid stationary target at x = 0) "
                    "and write p_target(time), I_ratio, p_plateau, t_pulse, profiles and diagnostics "
                    "to a netCDF file.  Sand defaults are the paper's section 4 values "
                    "(D = 200 um, rho = 2700 kg m-3, rho_crit = 0.65, alpha = 0.1, beta = 0.3, "
                    "kappa = 1.7 GPa, m = 8 kg m-2, no artificial viscosity); the mesh defaults to 480 elements "
                    "at CFL 0.5, chosen by the work-precision study for 1 % accuracy, or more where the steady "
                    "densification front is thinner than two elements (the paper used 120).  "
                    "SI units."),
        epilog="example:\n  sandsim slug --rho-init 0.6 --e 0.01 --v0 500 --out slug.nc",
    )
    slug.add_argument("--rho-init", type=float, default=0.1, metavar="R",
                      help="initial relative density rho_init [1], in (0, rho_crit] (default: 0.1)")
    slug.add_argument("--e", type=float, default=0.9, metavar="E",
                      help="coefficient of restitution e [1], in (0, 1] (default: 0.9)")
    slug.add_argument("--v0", type=float, default=500.0, metavar="V",
                      help="impact speed v0 [m s-1], > 0 (default: 500)")
    slug.add_argument("--out", default=None, metavar="PATH.nc",
                      help="output netCDF file, written atomically (default: slug_rho<R>_e<E>_v<V>.nc in the "
                           "working directory)")
    slug.add_argument("--n-elements", type=int, default=None, metavar="N",
                      help="number of elements (default: 480, or enough for 2 elements across the steady "
                           "densification front where it is thinner: 521 at e = 0.01; paper: 120)")
    slug.add_argument("--cfl", type=float, default=None, metavar="C",
                      help="CFL safety factor in (0, 1] (default: 0.5)")
    slug.add_argument("--mass-per-area", type=float, default=None, metavar="M",
                      help="slug mass per area m [kg m-2] (default: 8)")
    slug.add_argument("--kappa", type=float, default=None, metavar="K",
                      help="consolidation bulk modulus kappa [Pa] (default: 1.7e9)")
    slug.add_argument("--diameter", type=float, default=None, metavar="D",
                      help="particle diameter D [m] (default: 200e-6)")
    slug.add_argument("--rho-crit", type=float, default=None, metavar="R",
                      help="critical relative density rho_crit [1], < 0.74 (default: 0.65)")
    slug.add_argument("--viscosity-linear", type=float, default=0.0, metavar="X",
                      help="linear artificial viscosity coefficient [1] (default: 0, off)")
    slug.add_argument("--viscosity-quadratic", type=float, default=0.0, metavar="Y",
                      help="quadratic artificial viscosity coefficient [1] (default: 0, off)")
    _add_time_limit(slug)
    _add_output_options(slug)
    slug.set_defaults(func=_cmd_slug)

    charge = sub.add_parser(
        "charge", allow_abbrev=False,
        help="section 5: a TNT charge, bare or in a dry or wet sand shell",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=_wrap("Run the section 5 spherical charge (default 0.454 kg TNT; bare in air, or in a 12 cm "
                    "shell of dry or water-saturated sand) with pressure gauges at stand-offs s measured from the "
                    "surface of the undeformed shell, and write the results to a netCDF file, with the scaled "
                    "distance Z = R/W^(1/3) [m kg-1/3] of each gauge (R from the charge centre).  Options "
                    "left out take the library's defaults (the paper's section 5 values; meshes chosen by the "
                    "work-precision study for 1 % accuracy).  SI units."),
        epilog="example:\n  sandsim charge --shell wet --standoff 0.1 0.3 0.9 --out wet.nc",
    )
    charge.add_argument("--shell", choices=("bare", "dry", "wet"), required=True, help="charge surround")
    charge.add_argument("--standoff", type=float, nargs="+", default=None, metavar="S",
                        help="gauge stand-offs s [m] from the undeformed shell surface (default: the library's)")
    charge.add_argument("--out", default=None, metavar="PATH.nc",
                        help="output netCDF file, written atomically (default: charge_<shell>.nc in the "
                             "working directory)")
    charge.add_argument("--n-elements-gas", type=int, default=None, metavar="N",
                        help="elements in the detonation products (default: 100 dry/wet, 400 bare; paper: 100)")
    charge.add_argument("--n-elements-sand", type=int, default=None, metavar="N",
                        help="elements in the sand shell (default: 800 dry, 600 wet; paper: 400)")
    charge.add_argument("--gamma", type=float, default=None, metavar="G",
                        help="ratio of specific heats of the detonation products [1] (default: 1.4)")
    charge.add_argument("--charge-mass", type=float, default=None, metavar="W",
                        help="charge mass W [kg TNT], in (0, 1000] (default: 0.454)")
    charge.add_argument("--charge-density", type=float, default=None, metavar="RHO",
                        help="charge density [kg m-3], in [100, 5000] (default: 1600); with W it sets the radius")
    charge.add_argument("--shell-thickness", type=float, default=None, metavar="H",
                        help="sand shell thickness h [m], in (0, 10] (default: 0.12); bare: places the gauges "
                             "like the shells', 0 measures s from the charge surface")
    charge.add_argument("--rho-init", type=float, default=None, metavar="R",
                        help="initial relative density rho_init of the shell sand [1], in (0, rho_crit] "
                             "(default: 0.6; dry/wet only)")
    charge.add_argument("--e", type=float, default=None, metavar="E",
                        help="coefficient of restitution e of the shell sand [1], in (0, 1] (default: 0.9; dry/wet "
                             "only)")
    charge.add_argument("--kappa", type=float, default=None, metavar="K",
                        help="consolidation bulk modulus kappa of the shell sand [Pa], > 0 (default: 1.7e9 dry, "
                             "10.7e9 wet; dry/wet only)")
    charge.add_argument("--diameter", type=float, default=None, metavar="D",
                        help="grain diameter D of the shell sand [m], > 0 (default: 200e-6; dry/wet only)")
    charge.add_argument("--cfl", type=float, default=None, metavar="C", help="CFL safety factor in (0, 1]")
    _add_time_limit(charge)
    _add_output_options(charge)
    charge.set_defaults(func=_cmd_charge)

    export = sub.add_parser(
        "export", allow_abbrev=False,
        help="write a run's load history as a curve for an FE code",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=_wrap("Write the load history of one run file (from 'sandsim slug' or 'sandsim charge') as a "
                          "piecewise-linear load curve whose integral equals the run's stored impulse: the slug's "
                          "target pressure, or p_d at every stand-off of a charge (one curve each).  The extension "
                          "of --out picks the format: .csv, .k (LS-DYNA *DEFINE_CURVE), .inp (Abaqus *AMPLITUDE), "
                          ".rad (OpenRadioss /FUNCT)."),
        epilog="example:\n  sandsim export wet.nc --out wet.k --units mm-ms-kg",
    )
    export.add_argument("run", metavar="RUN.nc", help="a run file written by 'sandsim slug' or 'sandsim charge'")
    export.add_argument("--out", required=True, metavar="FILE", help="output file: .csv, .k, .inp or .rad")
    export.add_argument("--units", default="SI", choices=("SI", "mm-ms-kg", "mm-s-tonne"),
                        help="unit system: SI (s, Pa), mm-ms-kg (ms, GPa) or mm-s-tonne (s, MPa) (default: SI)")
    export.add_argument("--json", action="store_true",
                        help="print the curves' summary as one JSON object on stdout (for scripts)")
    export.set_defaults(func=_cmd_export)
    return parser


def _add_output_options(sub):
    sub.add_argument("--quiet", action="store_true",
                     help="no progress bar and no notices on stderr (errors are still reported)")
    sub.add_argument("--json", action="store_true",
                     help="print the summary as one JSON object on stdout (for scripts) instead of a line")


def _add_time_limit(sub):
    sub.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT, metavar="SECONDS",
                     help="wall-clock limit of the solver [s]: a run estimated to need longer is refused "
                          "(exit 2), one that passes it stops (exit 3); nothing is written "
                          f"(default: {DEFAULT_TIME_LIMIT:g})")


def _error(message, code):
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return code


def _given(args, names):
    """The options among ``names`` that were given on the command line."""
    return {name: getattr(args, name) for name in names if getattr(args, name) is not None}


def _output_path(out, default):
    """The output path: ``out`` or ``default`` in the working directory.

    Checked before any work: a ValueError unless it ends in .nc and can be
    written (not a directory; its folder, where it exists, writable).
    """
    path = Path(out) if out is not None else Path.cwd() / default
    if path.suffix != ".nc":
        raise ValueError(f"--out must name a netCDF file ending in .nc, got {str(out)!r}")
    if path.is_dir():
        raise ValueError(f"--out={str(path)!r} is a directory; name a file ending in .nc")
    folder = next((p for p in path.resolve().parents if p.exists()), None)
    if folder is None or not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"--out={str(path)!r}: the folder {str(folder)!r} is not writable")
    return path


def _notice(message):
    print(message, file=sys.stderr, flush=True)


def _run_notice(t, steps, seconds):
    _notice(f"{PROG}: solver running (t={t:.3g} s after {steps} steps); Ctrl-C stops it")


def _run_and_write(run, out, quiet=False, description="sandsim"):
    """Call ``run()``; write its dataset to ``out`` only when it succeeds.

    Unless ``quiet``: the compile and run notices, and a progress bar on stderr
    for a run that lasts more than a few seconds (:class:`sandsim.progress.ProgressBar`).
    """
    from .io import write_netcdf
    from .solver import integrate
    from .solver.integrate import SolverError

    integrate.compile_notice = None if quiet else _notice
    integrate.run_notice = None if quiet else _run_notice
    bar = None
    if not quiet:
        from .progress import ProgressBar

        bar = ProgressBar(description)
    integrate.default_progress = bar
    start = time.perf_counter()
    try:
        ds = run()
    except ValueError as exc:
        return None, _error(str(exc), EXIT_BAD_INPUT), 0.0
    except SolverError as exc:
        return None, _error(f"solver failed: {exc}", EXIT_SOLVER), 0.0
    finally:
        integrate.default_progress = None
        if bar is not None:
            bar.close()
    elapsed = time.perf_counter() - start
    try:
        write_netcdf(ds, out)
    except OSError as exc:
        return None, _error(f"cannot write {out}: {exc}", EXIT_UNAVAILABLE), elapsed
    return ds, EXIT_OK, elapsed


def _attr(ds, name, default=float("nan")):
    return ds.attrs.get(name, default)


def _number(value, spec):
    """``value`` formatted with ``spec``; NaN as "undefined", ±inf as "inf"/"-inf" (never an exception)."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        return "undefined"
    if math.isnan(value):
        return "undefined"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return format(value, spec)


def _figure(ds, name, spec):
    """A scalar of the dataset, formatted (``_number``); "undefined" when absent or not a scalar."""
    if name not in ds or ds[name].size != 1:
        return "undefined"
    return _number(ds[name].values.reshape(()), spec)


def _steps(ds):
    return _number(_attr(ds, "n_steps"), ".0f")


def _cmd_slug(args):
    from .scenes.slug import run_slug
    from .solver.mesh import ArtificialViscosity

    kwargs = _given(args, ("n_elements", "cfl", "mass_per_area", "kappa", "diameter", "rho_crit"))
    kwargs["wall_time_limit"] = args.time_limit
    if args.viscosity_linear or args.viscosity_quadratic:
        kwargs["viscosity"] = ArtificialViscosity(linear=args.viscosity_linear, quadratic=args.viscosity_quadratic)

    try:
        out = _output_path(args.out, f"slug_rho{args.rho_init:g}_e{args.e:g}_v{args.v0:g}.nc")
    except ValueError as exc:
        return _error(str(exc), EXIT_BAD_INPUT)
    ds, code, elapsed = _run_and_write(lambda: run_slug(args.rho_init, args.e, args.v0, **kwargs), out,
                                       quiet=args.quiet, description="slug")
    if code:
        return code
    if args.json:
        return _print_json(ds, out, elapsed, ("I_t", "I_0", "I_ratio", "p_peak", "p_plateau", "t_pulse",
                                              "p_analytic", "t_pulse_analytic"))
    print(
        f"slug rho_init={args.rho_init:g} e={args.e:g} v0={args.v0:g} m s-1: "
        f"I_ratio={_figure(ds, 'I_ratio', '.4f')} p_plateau={_figure(ds, 'p_plateau', '.4g')} Pa "
        f"t_pulse={_figure(ds, 't_pulse', '.4g')} s steps={_steps(ds)} "
        f"solver {_number(_attr(ds, 'wall_time_s'), '.3g')} s (call {elapsed:.3g} s) -> {out}"
    )
    return EXIT_OK


def _load_run_charge():
    """``sandsim.run_charge``, or None when this installation has no charge scene."""
    import sandsim

    run_charge = getattr(sandsim, "run_charge", None)
    if run_charge is not None:
        return run_charge
    try:
        from .scenes.charge import run_charge
    except ModuleNotFoundError as exc:
        if exc.name in ("sandsim.scenes.charge",):
            return None
        raise
    except ImportError as exc:
        if "run_charge" in str(exc):
            return None
        raise
    return run_charge


def _charge_summary(ds):
    """Short per-gauge figures for the summary line, from whatever the dataset holds."""
    parts = []
    for name in ("I_s", "p_d_peak", "p_s_peak", "t_arrival"):
        if name in ds.data_vars and ds[name].ndim == 1 and ds[name].size <= 12:
            units = ds[name].attrs.get("units", "")
            values = ",".join(_number(v, ".4g") for v in ds[name].values)
            parts.append(f"{name}=[{values}]{' ' + units if units else ''}")
    return " ".join(parts)


def _cmd_charge(args):
    run_charge = _load_run_charge()
    if run_charge is None:
        return _error("the charge scene (sandsim.run_charge) is not available in this installation "
                      f"of sandsim {__version__}", EXIT_UNAVAILABLE)
    kwargs = _given(args, ("n_elements_gas", "n_elements_sand", "gamma", "charge_mass", "charge_density",
                           "shell_thickness", "rho_init", "e", "kappa", "diameter", "cfl"))
    kwargs["wall_time_limit"] = args.time_limit
    if args.standoff is not None:
        kwargs["standoffs"] = list(args.standoff)

    try:
        out = _output_path(args.out, f"charge_{args.shell}.nc")
    except ValueError as exc:
        return _error(str(exc), EXIT_BAD_INPUT)
    ds, code, elapsed = _run_and_write(lambda: run_charge(shell=args.shell, **kwargs), out, quiet=args.quiet,
                                       description=f"charge {args.shell}")
    if code:
        return code
    if args.json:
        return _print_json(ds, out, elapsed, ("I_s", "p_d_peak", "p_s_peak", "p_avg", "t_arrival", "t_departure"))
    # the dataset's own stand-off order, which the per-gauge values follow
    standoffs = ",".join(f"{float(s):g}" for s in ds["standoff"].values) if "standoff" in ds.coords else "default"
    figures = _charge_summary(ds)
    print(
        f"charge shell={args.shell} standoffs=[{standoffs}] m: "
        f"{figures + ' ' if figures else ''}steps={_steps(ds)} "
        f"solver {_number(_attr(ds, 'wall_time_s'), '.3g')} s (call {elapsed:.3g} s) -> {out}"
    )
    return EXIT_OK


def _json_value(value):
    """A number for JSON: NaN and infinities as null (JSON has none)."""
    value = float(value)
    return value if math.isfinite(value) else None


def _print_json(ds, out, elapsed, names):
    """The run's summary as one JSON object on stdout: scene, file, inputs, statistics and results in SI."""
    import json

    import numpy as np

    results = {}
    for name in names:
        if name not in ds:
            continue
        values = np.asarray(ds[name].values, dtype=float)
        results[name] = dict(units=ds[name].attrs.get("units", ""),
                             value=_json_value(values) if values.ndim == 0 else [_json_value(v) for v in values])
    coords = {name: [float(v) for v in ds[name].values] for name in ("standoff", "gauge_radius", "scaled_distance")
              if name in ds.coords}
    attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in ds.attrs.items()
             if isinstance(v, (int, float, str, np.number)) and k not in ("history", "references", "title")}
    summary = dict(scene=ds.attrs.get("scene"), out=str(out), call_time_s=elapsed, results=results,
                   coordinates=coords, attributes=attrs)
    print(json.dumps(summary, sort_keys=True, default=str, allow_nan=False))
    return EXIT_OK


def _cmd_export(args):
    import xarray as xr

    from .loads import write_load_curves

    try:
        with xr.open_dataset(args.run) as ds:
            written = write_load_curves(ds.load(), args.out, units=args.units)
    except (OSError, ValueError) as exc:
        return _error(f"cannot export {args.run}: {exc}", EXIT_BAD_INPUT)
    if args.json:
        import json

        print(json.dumps(dict(out=str(args.out), units=args.units, curves=written), sort_keys=True))
        return EXIT_OK
    for curve in written:
        print(f"{curve['name']}: {curve['points']} points, integral {curve['integral']:.6g} Pa s "
              f"(stored impulse {curve['impulse']:.6g} Pa s) -> {args.out}")
    return EXIT_OK


def main(argv=None):
    """Run the CLI with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else EXIT_BAD_INPUT)
    if args.command is None:
        parser.print_usage(sys.stderr)
        return _error("choose a subcommand: slug, charge or export (see 'sandsim --help')", EXIT_BAD_INPUT)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; nothing was written", file=sys.stderr, flush=True)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
