"""Tests of the recorded inputs (sandsim.study.records), the library checks of a study's inputs
(sandsim.study.validation) and the job-log helper of the workflow scripts (workflow/scripts/_joblog.py)."""

import json
import math
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from sandsim import study
from sandsim.io import config_hash, write_netcdf

REPO = Path(__file__).resolve().parents[1]

INPUTS = dict(scene="slug", rho_init=0.1, e=0.9, v0=[200.0, 400.0], profile_v0=[], mass_per_area=8.0, n_elements=16,
              solver=dict(cfl=0.25, dt_growth=1.02, volume_limit=0.2), sandsim_version="0.1.0", physics_hash="abc")
COORDS = dict(rho_init=[0.1], e=[0.9], v0=[200.0, 400.0])


def write_chunk(path, inputs=INPUTS, v0=(200.0, 400.0)):
    ds = xr.Dataset(dict(I_ratio=(("rho_init", "e", "v0"), np.ones((1, 1, len(v0))))),
                    coords=dict(rho_init=[0.1], e=[0.9], v0=list(v0)))
    ds.attrs.update(config=json.dumps(inputs, sort_keys=True), config_hash=config_hash(inputs))
    write_netcdf(ds, path)
    return path


# ---------------------------------------------------------------------------
# recorded inputs
# ---------------------------------------------------------------------------


def test_a_file_that_records_the_asked_inputs_is_current(tmp_path):
    path = write_chunk(tmp_path / "v0~200_400.nc")
    assert study.stale_reason(path, INPUTS, COORDS) is None
    assert study.check_record(path, INPUTS, COORDS)
    # tuples and ints read back as their JSON record
    assert study.stale_reason(path, dict(INPUTS, v0=(200, 400.0)), COORDS) is None


def test_differing_inputs_are_named_with_both_values(tmp_path):
    path = write_chunk(tmp_path / "v0~200_400.nc")
    asked = dict(INPUTS, n_elements=24, solver=dict(INPUTS["solver"], cfl=0.4), physics_hash="def")
    reason = study.stale_reason(path, asked, COORDS)
    assert reason.startswith("records other inputs than the config asks for")
    assert "n_elements: file 16, config 24" in reason
    assert "solver.cfl: file 0.25, config 0.4" in reason
    assert 'physics_hash: file "abc", config "def"' in reason
    assert "mass_per_area" not in reason
    with pytest.raises(ValueError, match=r"slug chunk .*v0~200_400\.nc records other inputs.*n_elements"):
        study.check_record(path, asked, COORDS, what="slug chunk")


def test_missing_and_extra_keys_and_coordinates_are_named(tmp_path):
    path = write_chunk(tmp_path / "c.nc")
    reason = study.stale_reason(path, dict(INPUTS, new_key=1), dict(COORDS, v0=[200.0, 300.0]))
    assert "new_key: not recorded in the file" in reason
    assert "coordinate v0: file [200.0, 400.0], config [200.0, 300.0]" in reason
    reduced = {k: v for k, v in INPUTS.items() if k != "sandsim_version"}
    assert "sandsim_version: file" in study.stale_reason(path, reduced)


def test_a_truncated_or_foreign_file_cannot_be_read(tmp_path):
    path = write_chunk(tmp_path / "c.nc")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    reason = study.stale_reason(path, INPUTS, COORDS)
    assert reason.startswith("cannot be read (OSError")
    text = tmp_path / "t.nc"
    text.write_text("not netCDF")
    assert study.stale_reason(text, INPUTS).startswith("cannot be read")
    with pytest.raises(ValueError, match=r"t\.nc cannot be read"):
        study.check_record(text, INPUTS)


def test_a_file_without_a_record_or_with_a_wrong_hash_is_stale(tmp_path):
    ds = xr.Dataset(coords=dict(v0=[1.0]))
    write_netcdf(ds, tmp_path / "bare.nc")
    assert study.stale_reason(tmp_path / "bare.nc", INPUTS) == "records no inputs (no 'config' attribute)"
    ds.attrs.update(config=json.dumps(INPUTS), config_hash="0" * 64)
    write_netcdf(ds, tmp_path / "hash.nc")
    assert "its config_hash does not match its recorded config" in study.stale_reason(tmp_path / "hash.nc", INPUTS)


def test_collect_names_a_file_it_cannot_read(tmp_path):
    bad = tmp_path / "v0~200.nc"
    bad.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    with pytest.raises(OSError, match=r"cannot read .*v0~200\.nc"):
        study.collect_slug([bad], [0.1], [0.9], [200.0])


def test_non_finite_numbers_are_found_with_their_keys():
    config = dict(slug=dict(mass_per_area=math.nan, solver=dict(cfl=0.25)), charge=dict(standoffs=[0.1, math.inf]),
                  plots=dict(dpi=150, trace_e=[0.9]))
    found = study.non_finite_numbers(config)
    assert [key for key, _ in found] == ["slug.mass_per_area", "charge.standoffs[1]"]


# ---------------------------------------------------------------------------
# the library's own checks, before any job
# ---------------------------------------------------------------------------

RUN = dict(mass_per_area=8.0, n_elements=16, solver=dict(cfl=0.25, dt_growth=1.02, volume_limit=0.2))
GRID = dict(rho_init=[0.1, 0.6], e=[0.9], v0=[200.0, 400.0])


def test_check_slug_points_sets_up_every_point():
    calls = []

    def build(rho_init, e, v0, **kwargs):
        calls.append((rho_init, e, v0, kwargs["n_elements"]))

    study.check_slug_points(GRID, RUN, build=build)
    assert calls == [(0.1, 0.9, 200.0, 16), (0.1, 0.9, 400.0, 16), (0.6, 0.9, 200.0, 16), (0.6, 0.9, 400.0, 16)]
    study.check_slug_points(GRID, RUN)  # the real sandsim.build_slug accepts them


@pytest.mark.parametrize(
    "grid, run, key, text",
    [
        (dict(GRID, rho_init=[0.1, 0.7]), RUN, "slug.rho_init", "rho_init=0.7"),
        (GRID, dict(RUN, n_elements=2_000_000), "slug.n_elements", "n_elements=2000000"),
        (GRID, dict(RUN, solver=dict(RUN["solver"], cfl=math.nan)), "slug.solver.cfl", "cfl=nan"),
        (GRID, dict(RUN, mass_per_area=math.inf), "slug.mass_per_area", "mass_per_area=inf"),
    ],
)
def test_check_slug_points_names_the_config_key_the_library_rejects(grid, run, key, text):
    with pytest.raises(study.ConfigValueError, match=rf"config key {key}: sandsim.build_slug\(.*rejects it: {text}"):
        study.check_slug_points(grid, run)


@pytest.mark.parametrize(
    "options, key",
    [
        (dict(n_elements_gas=10_000_000), "charge.n_elements_gas"),
        (dict(n_elements_sand=10_000_000), "charge.n_elements_sand"),
        (dict(gamma=math.nan), "charge.gamma"),
        (dict(cfl=math.nan), "charge.cfl"),
    ],
)
def test_check_charge_runs_names_the_config_key_the_library_rejects(options, key):
    study.check_charge_runs(["bare", "dry", "wet"], [0.1, 0.9], dict(gamma=1.4, cfl=None))
    with pytest.raises(study.ConfigValueError, match=rf"config key {key}: sandsim.build_charge\("):
        study.check_charge_runs(["wet"], [0.1, 0.9], options)
    with pytest.raises(study.ConfigValueError, match=r"config key charge.standoffs"):
        study.check_charge_runs(["wet"], [0.1, -1.0], {})


def test_repeated_yaml_keys_are_an_error_naming_the_key(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("base: &b {a: 1}\nslug:\n  <<: *b\n  a: 2\n  n_elements: 40\n")
    assert study.check_yaml_keys(good)
    bad = tmp_path / "bad.yaml"
    bad.write_text("slug:\n  n_elements: 40\n  chunk_size: 3\n  n_elements: 80\n")
    with pytest.raises(study.ConfigValueError, match=r"bad\.yaml: key 'n_elements' appears twice \(lines 2 and 4\)"):
        study.check_yaml_keys(bad)
    for shipped in (REPO / "config").glob("*.yaml"):
        assert study.check_yaml_keys(shipped)


# ---------------------------------------------------------------------------
# job logs
# ---------------------------------------------------------------------------


@pytest.fixture()
def joblog(monkeypatch):
    monkeypatch.syspath_prepend(str(REPO / "workflow" / "scripts"))
    import _joblog

    return _joblog


def test_run_logged_ends_the_log_with_the_traceback(tmp_path, joblog):
    log = tmp_path / "job.log"
    smk = SimpleNamespace(log=[str(log)], rule="collect_slug")

    def main(smk, out):
        print("started", file=out, flush=True)
        print("a warning", file=sys.stderr)
        raise OSError("cannot read results/slug/chunks/v0~200.nc: NetCDF: HDF error")

    stderr = sys.stderr
    with pytest.raises(OSError):
        joblog.run_logged(main, smk)
    assert sys.stderr is stderr
    lines = log.read_text().splitlines()
    assert lines[0] == "started" and lines[1] == "a warning"
    assert "Traceback (most recent call last):" in lines
    assert lines[-1] == "OSError: cannot read results/slug/chunks/v0~200.nc: NetCDF: HDF error"


def test_run_logged_passes_the_result_through(tmp_path, joblog):
    smk = SimpleNamespace(log=[str(tmp_path / "ok.log")])
    assert joblog.run_logged(lambda smk, out: print("done", file=out) or 7, smk) == 7
    assert (tmp_path / "ok.log").read_text() == "done\n"


def _job_process(tmp_path, body):
    """Run ``run_job`` on a ``main`` with ``body`` in a fresh interpreter; (finished process, log text)."""
    import subprocess
    import textwrap

    script = tmp_path / "job.py"
    lines = ["import sys", "from types import SimpleNamespace",
             f"sys.path.insert(0, {str(REPO / 'workflow' / 'scripts')!r})", "from _joblog import run_job",
             "def main(smk, out):", textwrap.indent(textwrap.dedent(body).strip(), "    "),
             f"run_job(main, SimpleNamespace(log=[{str(tmp_path / 'job.log')!r}], rule='simulate_slug'))",
             "print('not reached', flush=True)"]
    script.write_text("\n".join(lines) + "\n")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=60)
    return done, (tmp_path / "job.log").read_text()


def test_run_job_ends_a_successful_job_at_once_with_its_log_and_outputs_complete(tmp_path):
    out = tmp_path / "out.txt"
    done, log = _job_process(tmp_path, f"""
        print("half the log", file=out)
        print("the other half", file=sys.stderr)
        with open({str(out)!r}, "w") as f:
            f.write("written")
    """)
    assert done.returncode == 0, done.stderr
    assert "not reached" not in done.stdout
    assert log == "half the log\nthe other half\n"
    assert out.read_text() == "written"


def test_run_job_lets_a_failing_job_fail_with_its_traceback(tmp_path):
    done, log = _job_process(tmp_path, """
        raise FloatingPointError("step collapsed at t=1e-5 s")
    """)
    assert done.returncode == 1
    assert "not reached" not in done.stdout
    assert log.splitlines()[-1] == "FloatingPointError: step collapsed at t=1e-5 s"
