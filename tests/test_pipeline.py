"""Tests of the Snakemake study pipeline (Snakefile, workflow/): validation, job counts, reruns.

Every test runs Snakemake in a temporary working directory (``--directory``) with
a small config, so nothing is written into the repository.  The real runs use a
coarse slug grid without charges; the CI script (workflow/scripts/ci_pipeline.sh)
runs the whole CI study.
"""

import math
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from sandsim.scenes import slug as slug_scene

yaml = pytest.importorskip("yaml")

REPO = Path(__file__).resolve().parents[1]
SNAKEFILE = REPO / "Snakefile"

pytestmark = pytest.mark.skipif(
    shutil.which("snakemake") is None and subprocess.run([sys.executable, "-c", "import snakemake"]).returncode,
    reason="snakemake is not installed (pip install .[workflow])",
)


def snakemake(workdir, config, *args, check=True, timeout=240, config_text=None):
    """Run snakemake on the repository's Snakefile in ``workdir`` with ``config`` (a dict, or ``config_text``)."""
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    cfg = workdir / "test-config.yaml"
    cfg.write_text(config_text if config_text is not None else yaml.safe_dump(config))
    exe = shutil.which("snakemake")
    cmd = ([exe] if exe else [sys.executable, "-m", "snakemake"]) + [
        "--snakefile", str(SNAKEFILE), "--directory", str(workdir), "--configfile", str(cfg), "--cores", "2",
        *args,
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"snakemake failed ({proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    return proc


def job_counts(proc):
    """{rule: count} from the 'Job stats' table of a (dry) run."""
    text = proc.stdout + proc.stderr
    if "Job stats:" not in text:
        return {}
    table = text.split("Job stats:", 1)[1]
    counts = {}
    for line in table.splitlines()[3:]:
        m = re.match(r"^(\w+)\s+(\d+)\s*$", line)
        if not m:
            break
        counts[m.group(1)] = int(m.group(2))
    return counts


def small_config(**slug):
    grid = dict(rho_init=[0.1], e=[0.9], v0=[200, 400], n_elements=16, chunk_size=2)
    grid.update(slug)
    return {"outdir": "results", "slug": grid, "charge": {"shells": []}, "plots": {"dpi": 50},
            "structures": {"in_report": False}}


TINY_STRUCTURES = {
    "fsi": {"sands": ["loose"], "v0": [300], "mass_ratios": [1], "core_strengths": [1000000], "n_elements": 16},
    "plates": {"distances": [0.1], "cases": ["dry"], "gauge_spacing": 0.05, "n_points": 4, "n_elements_gas": 10,
               "n_elements_sand": 20},
}


# ---------------------------------------------------------------------------
# the schema and the shipped configs
# ---------------------------------------------------------------------------


def _walk(schema, path="config"):
    yield path, schema
    for key, sub in schema.get("properties", {}).items():
        yield from _walk(sub, f"{path}.{key}")
    if isinstance(schema.get("items"), dict):
        yield from _walk(schema["items"], f"{path}[]")


def test_every_schema_key_has_a_description_and_a_default():
    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    for path, sub in _walk(schema):
        if path.endswith("[]"):
            continue  # array items are described by their array
        assert sub.get("description"), f"{path} has no description"
        assert "default" in sub, f"{path} has no default"
        if sub.get("type") == "object":
            assert sub.get("additionalProperties") is False, f"{path} allows unknown keys"


def test_schema_defaults_are_the_shipped_default_config():
    """config/config.yaml only spells the defaults out: running without it gives the same study."""
    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    config = yaml.safe_load((REPO / "config" / "config.yaml").read_text())

    def compare(sub, value, path):
        if isinstance(value, dict):
            assert set(value) == set(sub["properties"]), f"{path}: keys differ from the schema"
            for key, item in value.items():
                compare(sub["properties"][key], item, f"{path}.{key}")
        else:
            assert sub["default"] == value, f"{path}: schema default {sub['default']!r}, config {value!r}"

    compare(schema, config, "config")


# ---------------------------------------------------------------------------
# configuration errors fail before any job, naming the key
# ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    "config, names",
    [
        ({"slug": {"v0_max": 3}}, ["v0_max", "Additional properties"]),
        ({"plot": {}}, ["plot", "Additional properties"]),
        ({"slug": {"rho_init": [0.1, 0.9]}}, ["rho_init", "0.9"]),
        ({"slug": {"v0": [-100]}}, ["v0", "-100"]),
        ({"slug": {"n_elements": "many"}}, ["n_elements", "many"]),
        ({"charge": {"shells": ["damp"]}}, ["shells", "damp"]),
        ({"slug": {"chunk_size": 0}}, ["chunk_size"]),
        ({"slug": {"solver": {"cfl": 1.5}}}, ["cfl", "1.5"]),
        ({"structures": {"fsi": {"sands": ["medium"]}}}, ["sands", "medium"]),
        ({"structures": {"plates": {"plate": {"flow_stress": -1}}}}, ["flow_stress", "-1"]),
    ],
)
def test_bad_config_fails_naming_the_key(tmp_path, config, names):
    proc = snakemake(tmp_path, config, "-n", check=False)
    assert proc.returncode != 0
    text = proc.stdout + proc.stderr
    assert "Error validating config" in text
    for name in names:
        assert name in text, (name, text[-2000:])
    assert not (tmp_path / "results").exists()


@pytest.mark.parametrize(
    "config, key",
    [
        ({"slug": {"solver": {"cfl": math.nan}}}, "slug.solver.cfl"),
        ({"slug": {"mass_per_area": math.nan}}, "slug.mass_per_area"),
        ({"slug": {"mass_per_area": math.inf}}, "slug.mass_per_area"),
        ({"charge": {"gamma": math.nan}}, "charge.gamma"),
        ({"charge": {"cfl": math.nan}}, "charge.cfl"),
        ({"charge": {"standoffs": [0.1, math.nan]}}, "charge.standoffs[1]"),
        ({"slug": {"v0": [200, math.nan]}}, "slug.v0[1]"),
    ],
)
def test_nan_fails_the_dry_run_naming_the_key(tmp_path, config, key):
    """JSON-schema bounds let NaN through; the workflow does not."""
    proc = snakemake(tmp_path, config, "-n", check=False)
    assert proc.returncode != 0
    text = proc.stdout + proc.stderr
    assert f"config key {key}: nan is not a finite number" in text or f"config key {key}: inf" in text, text[-2000:]
    assert not (tmp_path / "results").exists()


@pytest.mark.parametrize(
    "config, names",
    [
        ({"charge": {"n_elements_gas": 10_000_000}}, ["n_elements_gas", "10000000", "maximum of 100000"]),
        ({"charge": {"n_elements_sand": 10_000_000}}, ["n_elements_sand", "10000000", "maximum of 100000"]),
        ({"slug": {"n_elements": 30_000}}, ["n_elements", "30000"]),
        ({"charge": {"standoffs": [0.1, 10]}}, ["standoffs", "10", "maximum of 3"]),
        ({"structures": {"plates": {"distances": [0.05]}}}, ["config key structures.plates", "distances", "0.05"]),
        ({"structures": {"plates": {"plate": {"thickness": 0.1}}}}, ["config key structures.plates", "thickness"]),
    ],
)
def test_values_a_job_would_fail_on_fail_the_dry_run(tmp_path, config, names):
    """The schema mirrors the library's limits (and the slug's and the charge scene's practical ones)."""
    proc = snakemake(tmp_path, config, "-n", check=False)
    assert proc.returncode != 0
    text = proc.stdout + proc.stderr
    for name in names:
        assert name in text, (name, text[-2000:])
    assert not (tmp_path / "results").exists()


def test_repeated_config_key_fails_naming_it(tmp_path):
    text = ("outdir: results\nslug:\n  rho_init: [0.1]\n  e: [0.9]\n  v0: [200, 400]\n  n_elements: 16\n"
            "  chunk_size: 2\n  n_elements: 24\ncharge:\n  shells: []\n")
    proc = snakemake(tmp_path, None, "-n", check=False, config_text=text)
    assert proc.returncode != 0
    out = proc.stdout + proc.stderr
    assert "key 'n_elements' appears twice (lines 6 and 8)" in out and "test-config.yaml" in out, out[-2000:]


def test_profile_point_off_the_grid_fails_naming_the_key(tmp_path):
    config = small_config(profiles=[{"rho_init": 0.1, "e": 0.9, "v0": 250}])
    proc = snakemake(tmp_path, config, "-n", check=False)
    assert proc.returncode != 0
    assert "slug.profiles[0].v0" in proc.stdout + proc.stderr


# ---------------------------------------------------------------------------
# job counts
# ---------------------------------------------------------------------------


def test_dry_run_of_a_10000_point_grid_is_fast_and_chunked(tmp_path):
    config = {
        "slug": {"rho_init": [round(0.05 * i, 2) for i in range(1, 11)], "e": [round(0.1 * i, 1) for i in range(1, 11)],
                 "v0": [10 * i for i in range(1, 101)], "chunk_size": 10},
        "charge": {"shells": ["bare", "dry", "wet"]},
    }
    start = time.perf_counter()
    proc = snakemake(tmp_path, config, "-n", "--quiet", "rules")
    elapsed = time.perf_counter() - start
    counts = job_counts(proc)
    assert counts["simulate_slug"] == 10 * 10 * 100 // 10
    assert counts["simulate_charge"] == 3
    for rule in ("collect_slug", "collect_charge", "plot_slug", "plot_charge", "report", "all"):
        assert counts[rule] == 1
    assert elapsed < 30.0, f"dry run took {elapsed:.1f} s"


def test_default_config_dry_run(tmp_path):
    """The shipped config: the two time loops compiled first, 4 chunks of 30 points (every e and v0 of one
    rho_init), 3 charges, both collections, figures, report, and the structures study, experiments and figures."""
    proc = snakemake(tmp_path, yaml.safe_load((REPO / "config" / "config.yaml").read_text()), "-n", "--quiet", "rules")
    counts = job_counts(proc)
    assert counts["compile_solver"] == 2 and counts["simulate_slug"] == 4 and counts["simulate_charge"] == 3
    assert counts["total"] == 2 + 4 + 3 + 6 + 3
    assert counts["structures_fsi"] == counts["structures_plates"] == counts["plot_structures"] == 1


# ---------------------------------------------------------------------------
# real runs: outputs, no-op second run, adding a v0, changing the solver
# ---------------------------------------------------------------------------


@pytest.mark.slow
def test_structures_target_runs_then_is_a_no_op(tmp_path):
    import xarray as xr

    config = dict(small_config(), structures=TINY_STRUCTURES)
    snakemake(tmp_path, config, "structures")
    out = tmp_path / "results"
    for name in ("structures_fsi", "structures_plates"):
        assert (out / "figures" / f"{name}.png").is_file() and (out / "figures" / f"{name}.pdf").is_file()
    with xr.open_dataset(out / "structures" / "plates.nc") as ds:
        assert ds.deflection.dims == ("case", "R") and ds.deflection.attrs["units"] == "m"
        assert float(ds.deflection.squeeze()) > 0.0
    with xr.open_dataset(out / "structures" / "fsi.nc") as ds:
        assert ds.I_struct_ratio_plate.shape == (1, 1, 1) and ds.attrs["n_elements"] == 16
    assert "wrote" in (out / "logs" / "structures_plates.log").read_text()
    proc = snakemake(tmp_path, config, "structures")
    assert "Nothing to be done" in proc.stdout + proc.stderr
    # a changed input reruns its job only
    changed = dict(small_config(), structures=dict(TINY_STRUCTURES, fsi=dict(TINY_STRUCTURES["fsi"], v0=[200])))
    proc = snakemake(tmp_path, changed, "structures", "-n", "--quiet", "rules")
    counts = job_counts(proc)
    assert counts.get("structures_fsi") == 1 and "structures_plates" not in counts


@pytest.mark.slow
def test_small_study_runs_then_reruns_only_what_changed(tmp_path):
    import xarray as xr

    from sandsim import study

    config = small_config()
    out = tmp_path / "results"
    snakemake(tmp_path, config)
    cell = out / "slug" / "chunks" / "rho_init~0.1" / "e~0.9"
    first_chunk = cell / "v0~200_400.nc"
    assert first_chunk.is_file()
    assert (out / "report.html").stat().st_size > 10_000
    for name in ("fig06a_loose_pressure", "fig06b_impulse_ratio", "fig07_loose_velocity", "impulse_map"):
        assert (out / "figures" / f"{name}.png").is_file() and (out / "figures" / f"{name}.pdf").is_file()
    log = (out / "logs" / "slug" / "rho_init~0.1" / "e~0.9" / "v0~200_400.log").read_text()
    assert "point 1/2 e=0.9 v0=200" in log and "point 2/2 e=0.9 v0=400" in log

    with xr.open_dataset(out / "slug.nc") as ds:
        study.check_dataset(ds, dict(rho_init=1, e=1, v0=2, time=None, profile=None), finite=["I_ratio", "p_target"])
        # the schema default is the slug scene's own
        assert ds.attrs["n_elements"] == 16 and ds.attrs["solver_cfl"] == slug_scene.DEFAULT_CFL
        assert ds.attrs["solver_stiff_volume_fraction"] == slug_scene.STIFF_VOLUME_FRACTION
        assert len(ds.attrs["config_hash"]) == 64

    # a second invocation does nothing
    proc = snakemake(tmp_path, config)
    assert "Nothing to be done" in proc.stdout + proc.stderr

    # adding one v0 computes only the new point
    mtime = first_chunk.stat().st_mtime_ns
    bigger = small_config(v0=[200, 300, 400])
    proc = snakemake(tmp_path, bigger, "-n", "--quiet", "rules")
    assert job_counts(proc)["simulate_slug"] == 1
    snakemake(tmp_path, bigger, "results/slug.nc")  # the figures and report are checked above
    assert (cell / "v0~300.nc").is_file() and first_chunk.stat().st_mtime_ns == mtime
    with xr.open_dataset(out / "slug.nc") as ds:
        assert list(ds["v0"].values) == [200.0, 300.0, 400.0]
        assert bool((ds["I_ratio"] > 0.9).all())
    proc = snakemake(tmp_path, bigger, "results/slug.nc")
    assert "Nothing to be done" in proc.stdout + proc.stderr

    # a solver setting is a parameter of every chunk: both rerun, nothing new appears
    proc = snakemake(tmp_path, small_config(v0=[200, 300, 400], solver={"cfl": 0.4}), "-n", "--quiet", "rules")
    counts = job_counts(proc)
    assert counts["simulate_slug"] == 2 and counts["collect_slug"] == 1


@pytest.mark.slow
def test_chunks_of_several_e_then_one_more_e(tmp_path):
    """A chunk holds every (e, v0) pair of one rho_init that fits in chunk_size; adding an e computes only
    its own chunk.  On the library's default mesh, e = 0.01 takes more elements than e = 0.5 and 0.9
    (sandsim.scenes.slug.default_n_elements): the first chunk keeps n_elements as a variable, the second as
    an attribute, and slug.nc keeps it on the grid.  (The figures' profile points, nearest to e = 0.01 and
    0.9, stay where they are, so the first chunk stays current.)"""
    import xarray as xr

    from sandsim import SAND_SECTION4
    from sandsim.scenes.slug import default_n_elements

    config = small_config(e=[0.01, 0.9], v0=[200, 400], chunk_size=4, n_elements=None)
    out = tmp_path / "results"
    row = out / "slug" / "chunks" / "rho_init~0.1"
    proc = snakemake(tmp_path, config, SLUG_NC, "-n", "--quiet", "rules")
    assert job_counts(proc)["simulate_slug"] == 1
    snakemake(tmp_path, config, SLUG_NC)
    both = row / "e~0.01_0.9" / "v0~200_400.nc"
    inputs, chunk = recorded(both)
    assert inputs["e"] == [0.01, 0.9] and inputs["v0"] == [200.0, 400.0]
    assert chunk["I_t"].shape == (1, 2, 2) and bool(np.isfinite(chunk["I_t"]).all())
    assert chunk["n_elements"].dims == ("rho_init", "e", "v0")
    log = (out / "logs" / "slug" / "rho_init~0.1" / "e~0.01_0.9" / "v0~200_400.log").read_text()
    assert "point 1/4 e=0.01 v0=200" in log and "point 4/4 e=0.9 v0=400" in log

    mtime = both.stat().st_mtime_ns
    more = small_config(e=[0.01, 0.5, 0.9], v0=[200, 400], chunk_size=4, n_elements=None)
    proc = snakemake(tmp_path, more, SLUG_NC, "-n", "--quiet", "rules")
    assert job_counts(proc)["simulate_slug"] == 1
    snakemake(tmp_path, more, SLUG_NC)
    assert recorded(row / "e~0.5" / "v0~200_400.nc")[1].attrs["n_elements"] == 480
    assert (row / "e~0.5" / "v0~200_400.nc").is_file() and both.stat().st_mtime_ns == mtime
    with xr.open_dataset(out / "slug.nc") as ds:
        assert list(ds["e"].values) == [0.01, 0.5, 0.9] and bool(np.isfinite(ds["I_ratio"]).all())
        n = ds["n_elements"]
        assert n.dims == ("rho_init", "e", "v0") and n.attrs["units"] == "1" and "n_elements" not in ds.attrs
        for e in (0.01, 0.5, 0.9):
            expected = default_n_elements(SAND_SECTION4.replace(rho_init=0.1, e=e))
            assert n.sel(e=e).values.tolist() == [[expected, expected]]
        assert n.sel(e=0.01).values[0, 0] > n.sel(e=0.9).values[0, 0]
    proc = snakemake(tmp_path, more, SLUG_NC)
    assert "Nothing to be done" in proc.stdout + proc.stderr


# ---------------------------------------------------------------------------
# nothing stale, nothing silently wrong: without Snakemake's metadata and under
# --rerun-triggers mtime, an output that records other inputs than the config
# asks for, or cannot be read, is recomputed
# ---------------------------------------------------------------------------

CHUNK = Path("results/slug/chunks/rho_init~0.1/e~0.9/v0~200_400.nc")
SLUG_NC = "results/slug.nc"
"""The target of the staleness tests: the figures and the report are not what they check."""


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    """The small study, run once; tests work on copies."""
    work = tmp_path_factory.mktemp("small-study")
    snakemake(work, small_config(), SLUG_NC)
    return work


def copy_of(study_dir, tmp_path):
    work = tmp_path / "study"
    shutil.copytree(study_dir, work, symlinks=True)
    return work


def forget_metadata(work):
    shutil.rmtree(work / ".snakemake" / "metadata", ignore_errors=True)


def recorded(path):
    import json

    import xarray as xr

    with xr.open_dataset(path) as ds:
        return json.loads(ds.attrs["config"]), ds.load()


@pytest.mark.slow
@pytest.mark.parametrize("triggers", [["--rerun-triggers", "mtime"], []])
def test_changed_mesh_and_new_v0_reach_slug_nc_without_metadata(small_study, tmp_path, triggers):
    work = copy_of(small_study, tmp_path)
    out = work / "results"

    # a finer mesh: the chunk and slug.nc are marked for rerun, naming the key
    forget_metadata(work)
    finer = small_config(n_elements=20)
    proc = snakemake(work, finer, SLUG_NC, "-n", *triggers)
    text = proc.stdout + proc.stderr
    assert f"sandsim: {CHUNK} records other inputs than the config asks for: n_elements: file 16, config 20" in text
    assert "sandsim: results/slug.nc records other inputs" in text
    assert job_counts(proc)["simulate_slug"] == 1 and job_counts(proc)["collect_slug"] == 1
    snakemake(work, finer, SLUG_NC, *triggers)
    inputs, ds = recorded(out / "slug.nc")
    assert inputs["n_elements"] == 20 and ds.attrs["n_elements"] == 20 and ds.sizes["element"] == 20
    assert recorded(work / CHUNK)[0]["n_elements"] == 20

    # one more v0: only its chunk is computed, and the point is in slug.nc
    forget_metadata(work)
    bigger = small_config(n_elements=20, v0=[200, 300, 400])
    proc = snakemake(work, bigger, SLUG_NC, "-n", *triggers)
    assert job_counts(proc)["simulate_slug"] == 1
    snakemake(work, bigger, SLUG_NC, *triggers)
    inputs, ds = recorded(out / "slug.nc")
    assert list(ds["v0"].values) == [200.0, 300.0, 400.0] and inputs["grid"]["v0"] == [200.0, 300.0, 400.0]
    assert bool(np.isfinite(ds["I_ratio"]).all())
    assert recorded(out / "slug" / "chunks" / "rho_init~0.1" / "e~0.9" / "v0~300.nc")[0]["n_elements"] == 20

    # and then nothing is stale, with or without metadata
    for _ in range(2):
        proc = snakemake(work, bigger, SLUG_NC, *triggers)
        text = proc.stdout + proc.stderr
        assert "Nothing to be done" in text and "sandsim:" not in text
        forget_metadata(work)


@pytest.mark.slow
def test_truncated_chunk_and_slug_nc_are_regenerated(small_study, tmp_path):
    work = copy_of(small_study, tmp_path)
    for path in (work / CHUNK, work / "results" / "slug.nc"):
        path.write_bytes(path.read_bytes()[:2000])
    proc = snakemake(work, small_config(), SLUG_NC, "--rerun-triggers", "mtime")
    text = proc.stdout + proc.stderr
    assert f"sandsim: {CHUNK} cannot be read (OSError" in text
    assert "sandsim: results/slug.nc cannot be read" in text
    inputs, ds = recorded(work / "results" / "slug.nc")
    assert list(ds["v0"].values) == [200.0, 400.0] and inputs["n_elements"] == 16
    assert recorded(work / CHUNK)[0]["v0"] == [200.0, 400.0]
    proc = snakemake(work, small_config(), SLUG_NC)
    assert "Nothing to be done" in proc.stdout + proc.stderr


@pytest.mark.slow
def test_collect_refuses_a_stale_chunk_and_its_log_ends_with_the_traceback(small_study, tmp_path):
    """Kept from rerunning (--allowed-rules), a stale chunk fails the collection, naming it and the key."""
    work = copy_of(small_study, tmp_path)
    proc = snakemake(work, small_config(n_elements=20), SLUG_NC, "--allowed-rules", "collect_slug", check=False)
    assert proc.returncode != 0
    log = (work / "results" / "logs" / "collect_slug.log").read_text().rstrip().splitlines()
    assert "Traceback (most recent call last):" in log
    assert log[-1].startswith(f"ValueError: slug chunk {CHUNK} records other inputs than the config asks for: "
                              "n_elements: file 16, config 20"), log[-5:]
    assert not (work / "results" / "slug.nc").exists()  # Snakemake removes the output of the failed job


@pytest.mark.slow
def test_charge_run_with_other_inputs_is_recomputed_without_metadata(tmp_path):
    config = small_config()
    config["charge"] = {"shells": ["wet"], "standoffs": [0.1, 0.3], "n_elements_gas": 10, "n_elements_sand": 40}
    config["plots"]["trace_standoffs"] = [0.1, 0.3]
    snakemake(tmp_path, config, "results/charge.nc", timeout=400)
    forget_metadata(tmp_path)
    config["charge"]["n_elements_sand"] = 50
    proc = snakemake(tmp_path, config, "results/charge.nc", "--rerun-triggers", "mtime", timeout=400)
    text = proc.stdout + proc.stderr
    assert ("sandsim: results/charge/wet.nc records other inputs than the config asks for: "
            "n_elements_sand: file 40, config 50") in text
    assert "sandsim: results/charge.nc records other inputs" in text
    assert recorded(tmp_path / "results" / "charge.nc")[0]["n_elements_sand"] == 50
    assert recorded(tmp_path / "results" / "charge" / "wet.nc")[0]["n_elements_sand"] == 50
    proc = snakemake(tmp_path, config, "results/charge.nc", "--rerun-triggers", "mtime")
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_charge_sweep_and_loads_target(tmp_path):
    """A sweep of the shells' rho_init makes one run per value and a rho_init dim in charge.nc; the loads
    target writes every run's load curves (reference: the run's stored impulse; tolerance 0.1 %)."""
    config = small_config(e=[0.5, 0.9], chunk_size=4)  # one slug chunk of both e values
    config["charge"] = {"shells": ["bare", "dry"], "standoffs": [0.1, 0.3], "n_elements_gas": 10,
                        "n_elements_sand": 40, "rho_init": [0.55, 0.6]}
    config["plots"]["trace_standoffs"] = [0.1, 0.3]
    snakemake(tmp_path, config, "loads", "results/charge.nc", timeout=400)
    import xarray as xr
    out = tmp_path / "results"
    runs = sorted(p.name for p in (out / "charge").glob("*.nc"))
    assert runs == ["bare.nc", "dry__rho_init~0.55.nc", "dry__rho_init~0.6.nc"]  # bare has no sand: one run
    with xr.open_dataset(out / "charge.nc") as ds:
        assert ds["p_d"].dims == ("shell", "rho_init", "standoff", "time")
        assert list(ds["rho_init"].values) == [0.55, 0.6] and ds["rho_init"].attrs["units"] == "1"
        bare = ds["I_s"].sel(shell="bare").values
        np.testing.assert_array_equal(bare[0], bare[1])  # the one bare run along both values
        assert not np.array_equal(ds["I_s"].sel(shell="dry").values[0], ds["I_s"].sel(shell="dry").values[1])
    for name in ("bare", "dry__rho_init~0.55"):
        table = np.loadtxt(out / "loads" / "charge" / f"{name}.csv", delimiter=",", skiprows=2)
        with xr.open_dataset(out / "charge" / f"{name}.nc") as run:
            np.testing.assert_allclose(np.trapezoid(table[:, 1:], table[:, 0], axis=0), run["I_s"].values, rtol=1e-3)
    log = (out / "logs" / "charge" / "dry__rho_init~0.55.log").read_text()
    assert "[charge dry__rho_init~0.55]: 100 % (t=" in log  # a line per 10 % of the run, the last at 100 %
    folder = out / "loads" / "slug" / "rho_init~0.1" / "e~0.5_0.9" / "v0~200_400"
    names = [f"e~{e}__v0~{v}.csv" for e in (0.5, 0.9) for v in (200, 400)]
    assert sorted(p.name for p in folder.glob("*.csv")) == names
    with xr.open_dataset(out / "slug" / "chunks" / "rho_init~0.1" / "e~0.5_0.9" / "v0~200_400.nc") as chunk:
        for e in (0.5, 0.9):
            table = np.loadtxt(folder / f"e~{e}__v0~400.csv", delimiter=",", skiprows=2)
            stored = float(chunk["I_t"].sel(rho_init=0.1, e=e, v0=400.0))
            assert table[0, 0] == 0.0 and np.trapezoid(table[:, 1], table[:, 0]) == pytest.approx(stored, rel=1e-3)
