# Configuration, validation and the helpers the rules share.

import os
from pathlib import Path

from snakemake.utils import validate

import sandsim
from sandsim import plots, study


validate(config, schema="../schemas/config.schema.yaml")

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
    n_elements=int(SLUG["n_elements"]),
    solver={key: float(value) for key, value in sorted(SLUG["solver"].items())},
)

SHELLS = [shell for shell in ("bare", "dry", "wet") if shell in CHARGE["shells"]]
STANDOFFS = sorted(float(s) for s in CHARGE["standoffs"])
CHARGE_RUN = {key: CHARGE[key] for key in ("n_elements_gas", "n_elements_sand", "gamma", "cfl")}

SLUG_FIGURES = plots.available_figures("slug")
CHARGE_FIGURES = plots.available_figures("charge", SHELLS)


# --- slug chunks ------------------------------------------------------------------------


def slug_cell_dir(rho_init, e):
    """Folder of the chunk files of one (rho_init, e) pair."""
    return f"{OUT}/slug/chunks/rho_init~{study.format_value(rho_init)}/e~{study.format_value(e)}"


def slug_chunk_files(wildcards):
    """Chunk files that together hold the slug grid (existing chunks re-used, see sandsim.study)."""
    files = []
    for rho_init in SLUG_GRID["rho_init"]:
        for e in SLUG_GRID["e"]:
            cell = slug_cell_dir(rho_init, e)
            chunks = study.plan_chunks(SLUG_GRID["v0"], study.find_chunks(cell), SLUG["chunk_size"])
            files.extend(f"{cell}/v0~{study.chunk_label(chunk)}.nc" for chunk in chunks)
    return files


def chunk_profile_v0(wildcards):
    """The v0 values of one chunk whose profiles are kept."""
    rho_init, e = float(wildcards.rho_init), float(wildcards.e)
    v0s = study.parse_values(wildcards.v0s)
    return sorted(v for v in v0s if (rho_init, e, v) in PROFILE_POINTS)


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
