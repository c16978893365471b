"""Timing benchmark of the solver: ``python -m sandsim.bench slug|charge`` (entry point ``sandsim/bench.py``).

Usage::

    export NUMBA_CACHE_DIR="$PWD/.numba_cache"
    python -m sandsim.bench slug [--mesh paper|default] [--repeats 5] [--json out.json]
    python -m sandsim.bench charge [--mesh paper|default] [--repeats 3] [--json out.json]
    python -m sandsim.bench explicit [--repeats 5] [--json out.json]

``slug`` times the twelve section 4 reference cases (ρ̄_init ∈ {0.1, 0.6} ×
e ∈ {0.9, 0.01} × v0 ∈ {100, 500, 1000} m s-1).  ``charge`` times the
section 5 charges (shells bare, dry and wet); it is offered only when this
installation has :func:`sandsim.run_charge`.  ``--mesh paper`` (the default)
runs the paper's meshes, on which the speed targets are stated: slug 120
elements at CFL 0.5; charges 100 gas + 400 sand elements, bare 1 mm air, merge
floor 2e-8 s.  ``--mesh default`` runs the library defaults, which the
work-precision study chose for 1 % accuracy (slug 480 elements at CFL 0.5;
dry 25 + 400 with viscosity (0.1, 1.0), wet 100 + 700 at CFL 0.9; bare 400 gas + 0.55 mm air).  A fourth
charge case is the wet shell with ``SolverSettings(merge_dt=1e-7, implicit_stiffness=True)`` on the same
mesh.

``explicit`` sets the kernel against the independent explicit loop of
:mod:`sandsim.quality.naive_slug` on the twelve slug cases at equal accuracy
of I_t/I_0 (:func:`~sandsim.quality.naive_slug.compare`: each solver on the
cheapest mesh of 30-480 elements within 0.2 % of the converged value, that
mesh timed ``--repeats`` times, the median): per case both meshes, steps, the
ns per step, the ratio, and whether both solvers got there on the ladder's
coarsest mesh, where the ratio is one of costs per step.

Procedure: one warm-up call first, timed and reported separately (it includes
the numba JIT compilation, or loading the compiled code from the cache), then
``--repeats`` warm calls of every case.  Reported per case: the median solver
time (the dataset attribute ``wall_time_s``: the numba kernel only), the
median time of the whole call (set-up, kernel and post-processing), the
number of steps (``n_steps``) and the cost per element-step,
``wall_time_s / n_steps / n_elements × 1e9`` ns, with the initial element
count (charges that merge elements end with fewer).  Summary lines give the
median case, the slowest case, the median ns/element-step and the machine.

Before and after.  ``--baseline DIR`` also loads the sandsim package found in
``DIR`` (a checkout of another commit, e.g. ``git worktree add /tmp/base
<commit>``) under the name ``sandsim_baseline`` and runs every case with both,
alternating within each repeat, in this one process: the table then gives the
ratio of the medians (this tree over the baseline) per case, steps and cost
per element-step of both, and the median ratio.  Absolute times on a shared
machine mean little; the ratio of two runs interleaved in one process does.
The baseline is named by its git commit (``git describe``) where ``DIR`` is a
checkout: an unbuilt checkout's package reports the installed sandsim's version.
Of the two copies of the package, the one whose time loop is called second pays
about 0.7 ms of numba dispatch per kernel call (the first 16-28 µs); the
baseline is warmed up first, so this tree carries it: 14 % of a 5 ms run, under
1 % of the default meshes' runs.

This is a measuring script, not a test: nothing is asserted about the times.

numba cache.  The kernels are compiled with ``cache=True``.  Numba stores the
compiled code next to the sources, or in ``NUMBA_CACHE_DIR`` when it is set;
set it to a writable folder (e.g. ``$PWD/.numba_cache``) so that only the very
first run compiles (≈10-20 s) and the warm-up of later runs only loads the
cache.  The warm-up time reported therefore depends on the cache state, which
is printed with it.
"""

import argparse
import itertools
import json
import os
import platform
import statistics
import subprocess
import sys
import time

SLUG_RHO_INIT = (0.1, 0.6)
SLUG_E = (0.9, 0.01)
SLUG_V0 = (100.0, 500.0, 1000.0)
SLUG_N_ELEMENTS = 120  # the paper's mesh (PAPER_N_ELEMENTS)
SLUG_PAPER_CFL = 0.5
CHARGE_SHELLS = ("bare", "dry", "wet")
MIN_REPEATS = 3


def machine_info():
    """Platform, CPU count and library versions of this machine."""
    import numba
    import numpy

    from .._version import __version__

    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = os.cpu_count()
    return dict(
        platform=platform.platform(),
        processor=platform.processor() or platform.machine(),
        python=platform.python_version(),
        cpu_count=os.cpu_count(),
        cpu_usable=usable,
        numba=numba.__version__,
        numpy=numpy.__version__,
        sandsim=__version__,
        numba_cache_dir=os.environ.get("NUMBA_CACHE_DIR", "(unset: next to the sources)"),
        numba_num_threads=numba.config.NUMBA_NUM_THREADS,
    )


def slug_cases(mesh="paper"):
    """The twelve section 4 reference cases as (label, kwargs); ``mesh``: "paper" or "default"."""
    cases = []
    for rho_init, e, v0 in itertools.product(SLUG_RHO_INIT, SLUG_E, SLUG_V0):
        label = f"rho_init={rho_init:g} e={e:g} v0={v0:g}"
        kwargs = dict(rho_init=rho_init, e=e, v0=v0)
        if mesh == "paper":
            kwargs.update(n_elements=SLUG_N_ELEMENTS, cfl=SLUG_PAPER_CFL)
        cases.append((label, kwargs))
    return cases


def charge_cases(mesh="paper", package=None):
    """(label, kwargs) of the three shells; ``mesh``: "paper" (100 + 400, 1 mm air) or "default".

    Where the package has the implicit stiffness, a fourth case: the wet shell with it, at its merge floor
    ``scenes.charge.IMPLICIT_WET_MERGE_DT`` (a baseline without it has three cases; the comparison pairs the
    first three).  ``package``: the sandsim package whose classes the arguments are made of (default:
    this one)."""
    import importlib

    root = package.__name__ if package is not None else __name__.split(".")[0]
    SolverSettings = importlib.import_module(root).SolverSettings
    charge = importlib.import_module(f"{root}.scenes.charge")
    cases = []
    for shell in CHARGE_SHELLS:
        kwargs = dict(shell=shell)
        if mesh == "paper":
            kwargs.update(n_elements_gas=charge.PAPER_N_ELEMENTS_GAS,
                          settings=SolverSettings(merge_dt=charge.PAPER_MERGE_DT))
            if shell == "bare":
                kwargs["n_elements_air"] = charge.air_element_count(charge.PAPER_AIR_SPACING)
            else:
                kwargs["n_elements_sand"] = charge.PAPER_N_ELEMENTS_SAND
        cases.append((f"shell={shell}", kwargs))
    merge_dt = getattr(charge, "IMPLICIT_WET_MERGE_DT", None)
    if merge_dt is not None:
        kwargs = dict(shell="wet", settings=SolverSettings(merge_dt=merge_dt, implicit_stiffness=True))
        if mesh == "paper":
            kwargs.update(n_elements_gas=charge.PAPER_N_ELEMENTS_GAS, n_elements_sand=charge.PAPER_N_ELEMENTS_SAND)
        cases.append(("shell=wet implicit_stiffness", kwargs))
    return cases


def element_count(ds):
    """Initial element count of a run, from its attributes."""
    if "n_elements" in ds.attrs:
        return int(ds.attrs["n_elements"])
    return sum(int(ds.attrs.get(name, 0)) for name in ("n_elements_gas", "n_elements_sand", "n_elements_air"))


def load_run_charge():
    """``sandsim.run_charge``, or None when this installation has no charge scene."""
    import sandsim

    run = getattr(sandsim, "run_charge", None)
    if run is not None:
        return run
    try:
        from ..scenes.charge import run_charge
    except ImportError:
        return None
    return run_charge


def _timed(run, kwargs):
    start = time.perf_counter()
    ds = run(**kwargs)
    return ds, time.perf_counter() - start


def bench(run, cases, repeats, out=sys.stdout):
    """Warm up once, then time every case ``repeats`` times; return the results."""

    def log(text=""):
        print(text, file=out, flush=True)

    label0, kwargs0 = cases[0]
    ds, first_call = _timed(run, kwargs0)
    warmup = dict(case=label0, call_s=first_call, solver_s=float(ds.attrs.get("wall_time_s", float("nan"))))
    log(f"warm-up (JIT compile or cache load + first run), {label0}: "
        f"call {first_call:.3f} s, of which solver {warmup['solver_s']:.3f} s")
    log()

    rows = []
    for label, kwargs in cases:
        solver, call, steps, n_el = [], [], [], None
        for _ in range(repeats):
            ds, elapsed = _timed(run, kwargs)
            solver.append(float(ds.attrs["wall_time_s"]))
            call.append(elapsed)
            steps.append(int(ds.attrs["n_steps"]))
            n_el = element_count(ds)
        solver_med = statistics.median(solver)
        n_steps = steps[-1]
        ns = solver_med / n_steps / n_el * 1e9 if n_steps and n_el else float("nan")
        rows.append(dict(case=label, kwargs=kwargs, solver_s=solver, call_s=call, n_steps=n_steps,
                         steps_all=steps, n_elements=n_el, solver_median_s=solver_med,
                         call_median_s=statistics.median(call), ns_per_element_step=ns))
    return dict(warmup=warmup, cases=rows, repeats=repeats)


def tree_label(path, module):
    """What the baseline in ``path`` is: its git commit when ``path`` is a checkout, else its package version.

    A checkout that was never built has no recorded version of its own, and its package then reports
    the installed sandsim's (importlib.metadata), another commit's; git says which commit it is.
    """
    try:
        out = subprocess.run(["git", "-C", str(path), "describe", "--always", "--dirty", "--tags"],
                             capture_output=True, text=True, timeout=30, check=False)
    except (OSError, subprocess.SubprocessError):
        out = None
    if out is not None and out.returncode == 0 and out.stdout.strip():
        return f"git {out.stdout.strip()}"
    return f"sandsim {module.__version__}"


def load_baseline(path):
    """The sandsim package in ``path`` (a checkout, or its ``sandsim`` folder) as module ``sandsim_baseline``."""
    import importlib.util
    from pathlib import Path

    folder = Path(path)
    if (folder / "sandsim" / "__init__.py").is_file():
        folder = folder / "sandsim"
    if not (folder / "__init__.py").is_file():
        raise ValueError(f"--baseline {path!r}: no sandsim package there (expected {folder / '__init__.py'})")
    spec = importlib.util.spec_from_file_location("sandsim_baseline", folder / "__init__.py",
                                                  submodule_search_locations=[str(folder)])
    module = importlib.util.module_from_spec(spec)
    sys.modules["sandsim_baseline"] = module
    spec.loader.exec_module(module)
    return module


def bench_against(runs, cases, repeats, out=sys.stdout):
    """Every case with the baseline and this tree alternately, ``repeats`` times each, after one warm-up of
    each; ``runs`` and ``cases`` are (baseline, this tree) pairs.  Returns the rows with both medians."""
    for run, case_list in zip(runs, cases):
        _timed(run, case_list[0][1])  # compile or load from the cache, and a first run
    rows = []
    for (label, kw_base), (_, kw_new) in zip(*cases):
        solver = ([], [])
        steps = [0, 0]
        n_el = [0, 0]
        over_cfl = [float("nan"), float("nan")]
        for _ in range(repeats):
            for which, kw in ((0, kw_base), (1, kw_new)):
                ds, _ = _timed(runs[which], kw)
                solver[which].append(float(ds.attrs["wall_time_s"]))
                steps[which] = int(ds.attrs["n_steps"])
                n_el[which] = element_count(ds)
                if "steps_over_cfl_minimum" in ds:
                    over_cfl[which] = float(ds["steps_over_cfl_minimum"])
        med = [statistics.median(solver[0]), statistics.median(solver[1])]
        rows.append(dict(case=label, baseline_s=med[0], new_s=med[1], ratio=med[1] / med[0],
                         steps=tuple(steps), n_elements=tuple(n_el), steps_over_cfl_minimum=tuple(over_cfl),
                         ns=tuple(m / s / n * 1e9 for m, s, n in zip(med, steps, n_el))))
        print(f"{label}: ratio {med[1] / med[0]:.3f}", file=out, flush=True)
    return rows


def print_comparison(rows, baseline_label, out=sys.stdout):
    width = max(len("case"), *(len(r["case"]) for r in rows))
    head = (f"{'case':<{width}}  {'new/base':>8}  {'steps base':>10}  {'steps new':>9}  {'el base':>7}  "
            f"{'el new':>6}  {'ns base':>7}  {'ns new':>6}  {'/CFL base':>9}  {'/CFL new':>8}")
    print(head, file=out)
    print("-" * len(head), file=out)
    for r in rows:
        print(f"{r['case']:<{width}}  {r['ratio']:>8.3f}  {r['steps'][0]:>10d}  {r['steps'][1]:>9d}  "
              f"{r['n_elements'][0]:>7d}  {r['n_elements'][1]:>6d}  {r['ns'][0]:>7.2f}  {r['ns'][1]:>6.2f}  "
              f"{r['steps_over_cfl_minimum'][0]:>9.2f}  {r['steps_over_cfl_minimum'][1]:>8.2f}", file=out)
    print(file=out)
    ratios = [r["ratio"] for r in rows]
    print(f"median ratio (this tree / baseline, {baseline_label}): {statistics.median(ratios):.3f}; "
          f"range {min(ratios):.3f}-{max(ratios):.3f}; ns = solver time per step per initial element; /CFL = steps "
          "over the CFL minimum (the dataset's steps_over_cfl_minimum)", file=out)


def summarise(results):
    rows = results["cases"]
    solver = [r["solver_median_s"] for r in rows]
    call = [r["call_median_s"] for r in rows]
    slowest = max(rows, key=lambda r: r["solver_median_s"])
    return dict(
        median_case_solver_s=statistics.median(solver),
        median_case_call_s=statistics.median(call),
        slowest_case=slowest["case"],
        slowest_case_solver_s=slowest["solver_median_s"],
        slowest_case_call_s=slowest["call_median_s"],
        median_ns_per_element_step=statistics.median(r["ns_per_element_step"] for r in rows),
        total_solver_s=sum(solver),
        total_call_s=sum(call),
    )


def print_table(results, summary, machine, out=sys.stdout):
    rows = results["cases"]
    width = max(len("case"), *(len(r["case"]) for r in rows))
    head = f"{'case':<{width}}  {'solver [s]':>10}  {'call [s]':>9}  {'steps':>9}  {'elements':>8}  {'ns/el-step':>10}"
    print(head, file=out)
    print("-" * len(head), file=out)
    for r in rows:
        print(f"{r['case']:<{width}}  {r['solver_median_s']:>10.4f}  {r['call_median_s']:>9.4f}  "
              f"{r['n_steps']:>9d}  {r['n_elements']:>8d}  {r['ns_per_element_step']:>10.2f}", file=out)
    print(file=out)
    print(f"medians over {results['repeats']} warm repeats per case; solver = dataset attr wall_time_s "
          f"(kernel only), call = whole scene call", file=out)
    print(f"median case:  solver {summary['median_case_solver_s']:.4f} s, call {summary['median_case_call_s']:.4f} s",
          file=out)
    print(f"slowest case: {summary['slowest_case']}: solver {summary['slowest_case_solver_s']:.4f} s, "
          f"call {summary['slowest_case_call_s']:.4f} s", file=out)
    print(f"median cost:  {summary['median_ns_per_element_step']:.2f} ns per element-step", file=out)
    print(f"all cases:    solver {summary['total_solver_s']:.3f} s, call {summary['total_call_s']:.3f} s", file=out)
    print(f"machine:      {machine['platform']}; {machine['processor']}; {machine['cpu_count']} CPUs "
          f"({machine['cpu_usable']} usable); Python {machine['python']}, numba {machine['numba']}, "
          f"numpy {machine['numpy']}, sandsim {machine['sandsim']}", file=out)
    print(f"numba cache:  {machine['numba_cache_dir']}", file=out)


def explicit_comparison(repeats, json_path=None, cases=None, levels=None, out=None):
    """The kernel against the explicit loop (:func:`~sandsim.quality.naive_slug.compare`), as a table
    (on ``out``, default standard output)."""
    from . import naive_slug

    def log(text=""):
        print(text, file=out or sys.stdout, flush=True)

    cases = naive_slug.SPEED_CASES if cases is None else cases
    levels = naive_slug.SPEED_LEVELS if levels is None else levels
    log(f"sandsim bench explicit: {len(cases)} slug cases, the kernel against the explicit loop at I_t/I_0 within "
        f"0.2 %, meshes {', '.join(map(str, levels))}; the chosen mesh of each timed {repeats}× (median)")
    rows = naive_slug.compare(cases, levels=levels, repeats=repeats, log=None)
    log()
    log("| case (rho_init / e / v0) | explicit loop: elements, steps, ms, ns/step | kernel: elements, steps, ms, "
        "ns/step | ratio |")
    log("| --- | --- | --- | --- |")
    def cells(n, steps, seconds, ns):
        if steps is None:
            return f"{n}, —, —, —"
        return f"{n}, {steps}, {seconds * 1e3:.3g}, {ns:.0f}"

    for r in rows:
        rho_init, e, v0 = r["case"]
        n_naive = r["naive_n"] if r["naive_n"] else f">{levels[-1]}"
        n_kernel = r["kernel_n"] if r["kernel_n"] else f">{levels[-1]}"
        note = " (coarsest mesh)" if r["coarsest"] else (" (lower bound)" if r["bound"] else "")
        ratio = f"{r['speedup']:.3g}{note}" if r["speedup"] == r["speedup"] else "— (the kernel does not get there)"
        log(f"| {rho_init:g} / {e:g} / {v0:g} | "
            f"{cells(n_naive, r['naive_steps'], r['naive_timed_s'], r['naive_ns_per_step'])} | "
            f"{cells(n_kernel, r['kernel_steps'], r['kernel_cost_s'], r['kernel_ns_per_step'])} | {ratio} |")
    median = naive_slug.median_speedup(rows)
    log()
    log(f"median ratio {median:.2f} over {len(rows)} cases ({sum(r['coarsest'] for r in rows)} on the coarsest "
        f"mesh for both solvers)")
    if json_path:
        with open(json_path, "w") as fh:
            json.dump(dict(scene="explicit", machine=machine_info(), repeats=repeats, levels=list(levels),
                           median_speedup=median, cases=rows), fh, indent=2, default=str)
        log(f"timings written to {json_path}")
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m sandsim.bench",
        description="Time the sandsim solver on the paper's reference cases (no assertions).",
        epilog="Set NUMBA_CACHE_DIR to a writable folder so that compiled kernels are reused.",
    )
    parser.add_argument("scene", choices=("slug", "charge", "explicit"),
                        help="which reference set to time; explicit: the slug against the explicit loop at equal "
                             "accuracy")
    parser.add_argument("--mesh", choices=("paper", "default"), default=None,
                        help="the paper's meshes (where the speed targets are stated; default) or the library "
                             "defaults (slug and charge)")
    parser.add_argument("--repeats", type=int, default=None,
                        help=f"warm repeats per case, >= {MIN_REPEATS} (default: 5 for slug, 3 for charge)")
    parser.add_argument("--json", metavar="PATH", default=None, help="also write all timings to this JSON file")
    parser.add_argument("--baseline", metavar="DIR", default=None,
                        help="also time the sandsim package in DIR (another commit's checkout), interleaved in this "
                             "process, and report the ratios")
    args = parser.parse_args(argv)
    repeats = args.repeats if args.repeats is not None else (3 if args.scene == "charge" else 5)
    if repeats < MIN_REPEATS:
        parser.error(f"--repeats must be >= {MIN_REPEATS}")
    if args.scene == "explicit":
        if args.mesh is not None or args.baseline:
            parser.error("explicit takes neither --mesh (it runs its own mesh ladder) nor --baseline")
        return explicit_comparison(repeats, args.json)
    args.mesh = args.mesh or "paper"

    if args.scene == "slug":
        from .. import run_slug as run

        cases = slug_cases(args.mesh)
    else:
        run = load_run_charge()
        if run is None:
            print("python -m sandsim.bench: error: the charge scene (sandsim.run_charge) is not available "
                  "in this installation", file=sys.stderr)
            return 1
        cases = charge_cases(args.mesh)

    if args.baseline:
        base = load_baseline(args.baseline)
        base_run = base.run_slug if args.scene == "slug" else base.run_charge
        base_cases = slug_cases(args.mesh) if args.scene == "slug" else charge_cases(args.mesh, base)
        base_label = tree_label(args.baseline, base)
        print(f"sandsim bench {args.scene} ({args.mesh} meshes) against the baseline in {args.baseline} "
              f"({base_label}): {len(cases)} cases, {repeats} interleaved repeats each", flush=True)
        rows = bench_against((base_run, run), (base_cases, cases), repeats)
        print_comparison(rows, base_label)
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(dict(scene=args.scene, mesh=args.mesh, baseline=args.baseline, baseline_label=base_label,
                               machine=machine_info(), cases=rows), fh, indent=2, default=str)
        return 0

    machine = machine_info()
    print(f"sandsim bench {args.scene} ({args.mesh} meshes): {len(cases)} cases, 1 warm-up call + {repeats} warm "
          "repeats each", flush=True)
    results = bench(run, cases, repeats)
    summary = summarise(results)
    print_table(results, summary, machine)
    if args.json:
        doc = dict(scene=args.scene, mesh=args.mesh, machine=machine, summary=summary, **results)
        with open(args.json, "w") as fh:
            json.dump(doc, fh, indent=2, default=str)
        print(f"timings written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
