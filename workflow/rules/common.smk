# Configuration, validation and the helpers the rules share.
#
# Nothing stale, nothing silently wrong: the config is checked against the schema, for repeated
# keys and for NaN, and every planned run is set up (not run) through the library's own checks,
# so that a dry run fails on what a job would fail on.  Every output records the inputs it was
# computed from; when the DAG is built, each existing chunk, charge run and collected file is
# compared with what the config asks for (attributes and coordinates only), and one that differs
# or cannot be read is recomputed, whatever Snakemake's metadata or rerun triggers say.

import os
import sys
from pathlib import Path

from snakemake import __version__ as SNAKEMAKE_VERSION
from snakemake.utils import validate

import sandsim
from sandsim import plots, study


def config_error(key, message):
    raise ValueError(f"config key {key}: {message}")


# YAML keeps the last of repeated keys silently: a repeated key in any config file is an error
for _path in workflow.configfiles:
    if os.path.exists(_path):
        study.check_yaml_keys(_path)

validate(config, schema="../schemas/config.schema.yaml")
for _key, _value in study.non_finite_numbers(config):
    config_error(_key, f"{_value} is not a finite number")

OUT = os.path.normpath(config["outdir"])
SLUG = config["slug"]
CHARGE = config["charge"]
PLOTS = config["plots"]
SANDSIM_VERSION = sandsim.__version__
# A change of the physics sources (solver, scenes, materials, reference) reruns the simulations.
PHYSICS_HASH = study.physics_source_hash()
_PKG = Path(sandsim.__file__).parent
STUDY_FILES = sorted((_PKG / "study").glob("*.py"))
# A change of the figure code (sandsim/plots/paper.py) or of the grid bookkeeping redraws the figures.
PLOTS_HASH = study.source_hash([_PKG / "plots" / "__init__.py", _PKG / "plots" / "paper.py"] + STUDY_FILES)
# A change of the grid bookkeeping (sandsim/study/) re-collects (simulations are not rerun).
STUDY_HASH = study.source_hash(STUDY_FILES)
# A change of the quality-study code (sandsim/quality/ and its figures) reruns the quality targets.
QUALITY_HASH = study.source_hash(sorted((_PKG / "quality").rglob("*.py"))
                                 + [_PKG / "plots" / "work_precision.py", _PKG / "plots" / "robustness.py"])

# numba caches compiled kernels; key the cache to the physics sources, since a cached kernel
# does not notice edits to the modules it calls.  An explicit NUMBA_CACHE_DIR wins.
os.environ.setdefault("NUMBA_CACHE_DIR", str(Path(workflow.basedir) / ".numba_cache" / PHYSICS_HASH[:16]))


def config_error(key, message):
    raise ValueError(f"config key {key}: {message}")


SLUG_GRID = {key: sorted(float(v) for v in SLUG[key]) for key in ("rho_init", "e", "v0")}
for _key, _values in SLUG_GRID.items():
    if len(set(_values)) != len(_values):
        config_error(f"slug.{_key}", f"repeated values in {SLUG[_key]}")
for _i, _point in enumerate(SLUG["profiles"]):
    for _key in ("rho_init", "e", "v0"):
        if float(_point[_key]) not in SLUG_GRID[_key]:
            config_error(f"slug.profiles[{_i}].{_key}", f"{_point[_key]} is not on the grid slug.{_key} = {SLUG[_key]}")

# Points whose velocity/density profiles are kept: those the figures need plus slug.profiles.
PROFILE_POINTS = plots.figure_profile_points(SLUG_GRID, PLOTS)
for _point in SLUG["profiles"]:
    _p = (float(_point["rho_init"]), float(_point["e"]), float(_point["v0"]))
    if _p not in PROFILE_POINTS:
        PROFILE_POINTS.append(_p)

# Everything a slug run depends on besides its grid point (a change reruns the chunks).
SLUG_RUN = dict(
    mass_per_area=float(SLUG["mass_per_area"]),
    n_elements=None if SLUG["n_elements"] is None else int(SLUG["n_elements"]),
    # the wall-clock limit changes no result: not an input of the chunks (simulate_slug reads it from the config)
    solver={key: float(value) for key, value in sorted(SLUG["solver"].items()) if key != "wall_time_limit"},
)

SHELLS = [shell for shell in ("bare", "dry", "wet") if shell in CHARGE["shells"]]
STANDOFFS = sorted(float(s) for s in CHARGE["standoffs"])
if len(set(STANDOFFS)) != len(STANDOFFS):
    config_error("charge.standoffs", f"repeated values in {CHARGE['standoffs']}")
CHARGE_RUN = {key: CHARGE[key] for key in ("n_elements_gas", "n_elements_sand", "gamma", "cfl")}
# The engineering inputs: a list of values each (several sweep it) or null (the scene's default).
CHARGE_SWEEP = {key: None if CHARGE.get(key) is None else sorted(float(v) for v in CHARGE[key])
                for key in study.CHARGE_SWEEP_KEYS}
for _key, _values in CHARGE_SWEEP.items():
    if _values is not None and len(set(_values)) != len(_values):
        config_error(f"charge.{_key}", f"repeated values in {CHARGE[_key]}")
# Swept inputs (more than one value) become dims of charge.nc and parts of the run labels.
CHARGE_SWEPT = study.swept_keys(CHARGE_SWEEP)
# label -> (shell, inputs): one run per shell and combination (bare: the charge's own inputs only)
CHARGE_CASES = {label: (shell, inputs) for label, shell, inputs in study.charge_cases(CHARGE_SWEEP, SHELLS)}

# Every run the study plans, set up through the library's own checks (nothing is run).
study.check_slug_points(SLUG_GRID, SLUG_RUN)
study.check_charge_runs(SHELLS, STANDOFFS, CHARGE_RUN,
                        cases=[(label, shell, inputs) for label, (shell, inputs) in CHARGE_CASES.items()])

# The inputs each output records (attribute `config`) and is compared with when the DAG is built.
SLUG_STUDY_INPUTS = dict(scene="slug", grid=SLUG_GRID, profiles=[list(p) for p in PROFILE_POINTS], **SLUG_RUN,
                         sandsim_version=SANDSIM_VERSION, physics_hash=PHYSICS_HASH, study_hash=STUDY_HASH)
CHARGE_STUDY_INPUTS = dict(scene="charge", shells=SHELLS, standoffs=STANDOFFS, **CHARGE_RUN, sweep=CHARGE_SWEEP,
                           sandsim_version=SANDSIM_VERSION, physics_hash=PHYSICS_HASH, study_hash=STUDY_HASH)


def slug_chunk_inputs(rho_init, es, v0s):
    """The inputs of the chunk of one rho_init holding every pair of ``es`` and ``v0s``: grid values, the
    (e, v0) pairs whose profiles are kept, mesh, solver, physics."""
    es = sorted(float(e) for e in es)
    v0s = sorted(float(v) for v in v0s)
    profiles = [[e, v] for e in es for v in v0s if (rho_init, e, v) in PROFILE_POINTS]
    return dict(scene="slug", rho_init=rho_init, e=es, v0=v0s, profiles=profiles, **SLUG_RUN,
                sandsim_version=SANDSIM_VERSION, physics_hash=PHYSICS_HASH)


def charge_run_inputs(label):
    """The inputs of one charge run (every stand-off): the shell, the options and its engineering inputs."""
    shell, inputs = CHARGE_CASES[label]
    return dict(scene="charge", shell=shell, standoffs=STANDOFFS, **CHARGE_RUN, **inputs,
                sandsim_version=SANDSIM_VERSION, physics_hash=PHYSICS_HASH)


# --- existing outputs that no longer match the config ---------------------------------

_REPORTED = set()


def stale(path, expected, coords=None):
    """True if the existing file ``path`` records other inputs than ``expected`` or cannot be read.

    Such a file is marked for rerun in the DAG being built (as ``--forcerun`` would), with one
    line on stderr naming it and the differing keys; a missing file is not stale (it is built).
    """
    if not os.path.exists(path):
        return False
    reason = stale_reason(path, expected, coords)
    if reason is None:
        return False
    if path not in _REPORTED:
        _REPORTED.add(path)
        print(f"sandsim: {path} {reason}; it is marked for rerun", file=sys.stderr)
    force_rerun(path)
    return True


_REASONS = {}


def stale_reason(path, expected, coords=None):
    """sandsim.study.stale_reason, remembered while the file is unchanged (the DAG asks more than once)."""
    info = os.stat(path)
    key = (path, info.st_mtime_ns, info.st_size, repr(study.normalise(expected)), repr(coords))
    if key not in _REASONS:
        _REASONS[key] = study.stale_reason(path, expected, coords)
    return _REASONS[key]


def force_rerun(path):
    """Mark ``path`` for rerun in the DAG being built (Snakemake's own ``--forcerun`` set)."""
    dag = workflow.dag
    if dag is None:
        return  # no DAG is being built (e.g. --lint)
    forced = getattr(dag, "forcefiles", None)
    if not isinstance(forced, set):
        raise RuntimeError(f"{path} is out of date, and this Snakemake ({SNAKEMAKE_VERSION}) offers no way to "
                           "rerun it from the workflow: delete it and run again")
    forced.add(path)

SLUG_FIGURES = plots.available_figures("slug")
CHARGE_FIGURES = plots.available_figures("charge", SHELLS)


# --- slug chunks ------------------------------------------------------------------------


def slug_row_dir(rho_init):
    """Folder of the chunk folders of one rho_init (one ``e~<e values>`` folder per list of e values)."""
    return f"{OUT}/slug/chunks/rho_init~{study.format_value(rho_init)}"


def chunk_file(rho_init, es, v0s):
    return f"{slug_row_dir(rho_init)}/e~{study.chunk_label(es)}/v0~{study.chunk_label(v0s)}.nc"


def chunk_coords(rho_init, es, v0s):
    return dict(rho_init=[rho_init], e=sorted(es), v0=sorted(v0s))


def plan_row(rho_init):
    """Chunks (e values, v0 values) of one rho_init: current chunks re-used first, then out-of-date ones
    (rerun), then new."""
    current, outdated = [], []
    for es, v0s in study.find_product_chunks(slug_row_dir(rho_init)):
        path = chunk_file(rho_init, es, v0s)
        reason = stale_reason(path, slug_chunk_inputs(rho_init, es, v0s), chunk_coords(rho_init, es, v0s))
        (current if reason is None else outdated).append((es, v0s))
    grid = [(e, v) for e in SLUG_GRID["e"] for v in SLUG_GRID["v0"]]
    plan = study.plan_product_chunks(grid, current, SLUG["chunk_size"])
    kept = [chunk for chunk in plan if chunk in set(current)]
    held = {(e, v) for es, v0s in kept for e in es for v in v0s}
    rest = [pair for pair in grid if pair not in held]
    return kept + study.plan_product_chunks(rest, outdated, SLUG["chunk_size"])


def slug_plan():
    """[(rho_init, e values, v0 values)]: the chunks that together hold the slug grid (see sandsim.study.grids)."""
    return [(rho_init, es, v0s) for rho_init in SLUG_GRID["rho_init"] for es, v0s in plan_row(rho_init)]


def slug_chunk_files(wildcards):
    """Chunk files of the slug grid; out-of-date chunks and slug.nc are marked for rerun."""
    files = []
    for rho_init, es, v0s in slug_plan():
        path = chunk_file(rho_init, es, v0s)
        stale(path, slug_chunk_inputs(rho_init, es, v0s), chunk_coords(rho_init, es, v0s))
        files.append(path)
    stale(f"{OUT}/slug.nc", SLUG_STUDY_INPUTS, dict(SLUG_GRID))
    return files


def slug_chunk_records(wildcards):
    """(file, inputs, coordinates) of every chunk, in the order of slug_chunk_files: collect_slug checks them."""
    return [(chunk_file(rho_init, es, v0s), slug_chunk_inputs(rho_init, es, v0s), chunk_coords(rho_init, es, v0s))
            for rho_init, es, v0s in slug_plan()]


def chunk_inputs(wildcards):
    """The inputs of the chunk named by the wildcards (recorded in its file)."""
    return slug_chunk_inputs(float(wildcards.rho_init), study.parse_values(wildcards.es),
                             study.parse_values(wildcards.v0s))


# --- charges ----------------------------------------------------------------------------


def charge_file(label):
    """A charge run's file: results/charge/<shell>.nc, or <shell>__<key>~<value>....nc in a sweep."""
    return f"{OUT}/charge/{label}.nc"


def charge_run_files(wildcards):
    """The per-run charge files; out-of-date runs and charge.nc are marked for rerun."""
    for label in CHARGE_CASES:
        stale(charge_file(label), charge_run_inputs(label), dict(standoff=STANDOFFS))
    stale(f"{OUT}/charge.nc", CHARGE_STUDY_INPUTS, dict(shell=SHELLS, standoff=STANDOFFS))
    return [charge_file(label) for label in CHARGE_CASES]


def charge_inputs(wildcards):
    """The inputs of the charge run named by the wildcards (recorded in its file)."""
    return charge_run_inputs(wildcards.run)


def charge_run_records(wildcards):
    """(file, inputs, coordinates) of every charge run, in the order of charge_run_files."""
    return [(charge_file(label), charge_run_inputs(label), dict(standoff=STANDOFFS)) for label in CHARGE_CASES]


# --- load curves (the loads target) ------------------------------------------------------

LOADS_EXT = f".{config['loads']['format']}"
LOADS_UNITS = config["loads"]["units"]


def load_files(wildcards):
    """One folder of curves per slug chunk, one file per charge run (out-of-date runs are marked for rerun)."""
    slug_chunk_files(wildcards)
    if SHELLS:
        charge_run_files(wildcards)
    slug = [f"{OUT}/loads/slug/rho_init~{study.format_value(r)}/e~{study.chunk_label(es)}/v0~{study.chunk_label(v0s)}"
            for r, es, v0s in slug_plan()]
    return slug + [f"{OUT}/loads/charge/{label}{LOADS_EXT}" for label in CHARGE_CASES]


# --- figures ----------------------------------------------------------------------------


def figure_outputs(names, category):
    """Named PNG (in the report, with its caption) and PDF outputs of a plotting rule."""
    outputs = {}
    for name in names:
        outputs[f"{name}_png"] = report(
            f"{OUT}/figures/{name}.png",
            caption=f"../report/{name}.rst",
            category=category,
            labels={"figure": name},
        )
        outputs[f"{name}_pdf"] = f"{OUT}/figures/{name}.pdf"
    return outputs


def figure_files():
    names = SLUG_FIGURES + (CHARGE_FIGURES if SHELLS else [])
    return [f"{OUT}/figures/{name}.{ext}" for name in names for ext in ("png", "pdf")]


def all_targets():
    targets = [f"{OUT}/slug.nc"]
    if SHELLS:
        targets.append(f"{OUT}/charge.nc")
    return targets + figure_files() + [f"{OUT}/report.html"]



def compiled(*loops):
    """The markers of ``loops`` compiled (rule compile_solver in solver.smk), as inputs that never rerun
    their consumer."""
    return [ancient(f"{OUT}/solver/{loop}.compiled") for loop in loops]
