"""Run control: slices, Ctrl-C, the wall-clock limit, progress and the pre-run estimates."""

import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import no_time_loop

import sandsim
from sandsim.scenes import charge, slug
from sandsim.solver import integrate
from sandsim.solver import kernel as K


def _slug_problem(**kw):
    return slug.build_slug(0.1, 0.9, 500.0, n_elements=40, **kw)


def _outputs(problem):
    """Every number a run leaves behind: the final mesh state and every recorder buffer."""
    rec = problem.recorder
    arrays = dict(x=problem.mesh.nodes.x, v=problem.mesh.nodes.v, vol=problem.mesh.elements.vol,
                  sig_r=problem.mesh.elements.sig_r, energy=problem.mesh.elements.energy,
                  wall_bins=rec.wall_bins, gauge_bins=rec.gauge_bins, front_bins=rec.front_bins,
                  gauge_state=rec.gauge_state, wall_record=rec.wall_record, snap_t=rec.snap_t, snap_v=rec.snap_v,
                  snap_rho=rec.snap_rho, snap_x=rec.snap_x, snap_count=rec.snap_count)
    return {name: np.array(a, copy=True) for name, a in arrays.items()}


def _assert_identical(a, b):
    assert a.keys() == b.keys()
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name, strict=True)


@pytest.mark.parametrize("build", [
    lambda slice_steps: _slug_problem(),
    lambda slice_steps: charge.build_charge("bare", standoffs=[0.1], n_elements_gas=20, n_elements_air=80,
                                            t_end=1.5e-4, stop="time", n_snapshots=20),
    lambda slice_steps: charge.build_charge("wet", standoffs=[0.05], n_elements_gas=20, n_elements_sand=40),
], ids=["slug", "bare", "wet"])
def test_slicing_is_bit_identical(build):
    """A run in 7-step slices gives exactly the numbers of the run in one call (and of the default slices)."""
    results = {}
    for slice_steps in (0, 7, None):
        problem = build(slice_steps)
        problem.slice_steps = slice_steps
        stats = integrate.run(problem)
        results[slice_steps] = (_outputs(problem), stats)
    whole, stats0 = results[0]
    for slice_steps in (7, None):
        sliced, stats = results[slice_steps]
        _assert_identical(whole, sliced)
        assert stats["n_steps"] == stats0["n_steps"] and stats["time"] == stats0["time"]
        np.testing.assert_array_equal(stats["energy"], stats0["energy"])
    assert stats0["n_steps"] > 7 * 3  # the sliced run really took several slices


def test_slicing_is_bit_identical_through_the_dataset():
    """The assembled slug dataset is the same, variable for variable, with 5-step slices and without."""
    datasets = []
    for slice_steps in (0, 5):
        problem = _slug_problem()
        problem.slice_steps = slice_steps
        datasets.append(slug.assemble_slug(problem, integrate.run(problem)))
    whole, sliced = datasets
    assert set(whole.variables) == set(sliced.variables)
    for name in whole.variables:
        np.testing.assert_array_equal(whole[name].values, sliced[name].values, err_msg=name)
    for key in ("n_steps", "t_end"):
        assert whole.attrs[key] == sliced.attrs[key]


def test_kernel_returns_slice_status_after_the_slice():
    """The kernel stops after S_SLICE_STEPS steps with STATUS_SLICE and its clock where it stopped."""
    problem = _slug_problem()
    problem.slice_steps = 10
    seen = []
    integrate.run(problem, progress=lambda f, t, steps: seen.append(steps))
    assert seen[:3] == [10, 20, 30]
    assert K.STATUS_SLICE not in K.STATUS_MESSAGES and K.STATUS_SLICE > 0


def test_progress_is_called_after_every_slice():
    """progress(fraction, t, steps) after each slice: increasing t and steps, fraction in [0, 1], 1 at the end."""
    problem = _slug_problem()
    problem.slice_steps = 50
    calls = []
    stats = integrate.run(problem, progress=lambda *args: calls.append(args))
    assert len(calls) >= stats["n_steps"] // 50
    fractions, times, steps = (np.array(c) for c in zip(*calls))
    assert np.all(np.diff(times) > 0) and np.all(np.diff(steps) > 0)
    assert np.all((fractions >= 0) & (fractions <= 1)) and np.all(np.diff(fractions) >= 0)
    assert calls[-1] == (1.0, stats["time"], stats["n_steps"])


def test_wall_time_limit_stops_a_run_with_a_solver_error():
    """A run that passes wall_time_limit raises SolverError naming the limit, t and the steps done (a soft
    slug, kappa = 1 MPa, which runs for minutes)."""
    start = time.perf_counter()
    with pytest.raises(sandsim.SolverError, match=r"wall_time_limit=0.5 s exceeded at t=\S+ s after \d+ steps"):
        sandsim.run_slug(rho_init=0.6, e=0.01, kappa=1e6, wall_time_limit=0.5)
    assert time.perf_counter() - start < 5.0


def test_wall_time_limit_through_settings():
    """SolverSettings.wall_time_limit is the same limit (default 3600 s)."""
    assert sandsim.SolverSettings().wall_time_limit == 3600.0
    with pytest.raises(sandsim.SolverError, match="wall_time_limit"):
        sandsim.run_slug(rho_init=0.6, e=0.01, kappa=1e6, settings=sandsim.SolverSettings(cfl=0.25,
                                                                                          wall_time_limit=0.3))


def test_slow_slug_is_refused_before_it_runs():
    """v0 = 1 mm/s needs ~2e9 steps: refused before its time loop, naming v0 and the estimate."""
    with no_time_loop(), pytest.raises(ValueError, match=r"v0=0.001 .*estimated 2.\d+e\+09 steps.*max_steps=50000000"):
        sandsim.run_slug(v0=1e-3)


def test_run_longer_than_the_wall_limit_is_refused():
    """A run whose estimated time (steps × elements × NS_PER_ELEMENT_STEP) exceeds the limit is refused."""
    with pytest.raises(ValueError, match=r"v0=1 .*ns per element-step, more than wall_time_limit=1 s"):
        slug.build_slug(v0=1.0, wall_time_limit=1.0)


def test_huge_bare_standoff_is_refused_before_it_runs():
    """A 10 km stand-off would need ~29 million air elements (118 GiB): refused before allocating or running."""
    with no_time_loop(), pytest.raises(ValueError,
                                       match=r"standoffs=\[10000\].*209098[0-9]{2} air elements.*GiB of memory"):
        sandsim.run_charge("bare", standoffs=[1e4])


def test_unreachable_gauge_is_refused():
    """A gauge that not even the fastest front reaches before t_end is refused, naming standoffs and t_end."""
    with pytest.raises(ValueError, match=r"standoffs: the farthest gauge \(200 m\).*t_end=0.02"):
        charge.build_charge("wet", standoffs=[200.0], t_end=0.02)


def test_large_slug_mesh_is_refused_for_memory():
    """A million-element slug with 400 snapshots would need ~9 GiB: refused naming n_elements."""
    with pytest.raises(ValueError, match=r"n_elements=1000000.*GiB of memory"):
        slug.build_slug(n_elements=1_000_000)


def test_memory_limit_is_at_most_4_gib():
    assert integrate.memory_limit_bytes() <= 4 * 2**30


def test_estimates_do_not_refuse_the_default_runs():
    """The default scenes pass the pre-run check with a wide margin (estimated steps below the real ones)."""
    for problem, real_steps in ((slug.build_slug(), 13946), (slug.build_slug(0.6, 0.01, 500.0), 1000)):
        steps, seconds = integrate.check_budget(problem)
        assert 0 < steps < real_steps and seconds < 1.0
    for shell in ("bare", "dry", "wet"):
        steps, seconds = integrate.check_budget(charge.build_charge(shell))
        assert 0 < steps < 1e5 and seconds < 1.0


def test_ns_per_element_step_is_a_lower_bound():
    """The estimate's cost per element-step is below what the kernel takes (measured on a default slug)."""
    problem = slug.build_slug(n_elements=240)
    stats = integrate.run(problem)
    measured_ns = stats["wall_time_s"] / (stats["n_steps"] * problem.mesh.n_elements) * 1e9
    assert measured_ns > integrate.NS_PER_ELEMENT_STEP


def test_slice_overhead_is_below_one_percent():
    """The cost of one kernel call (slices of one step against one call, best of two) is below 1 % of a
    default slice (``SLICE_SECONDS``); measured about 13 us, i.e. ~0.01 %."""
    def best(slice_steps):
        times = []
        for _ in range(2):
            problem = charge.build_charge("bare", standoffs=[0.1], n_elements_gas=30, n_elements_air=400,
                                          t_end=2e-4, stop="time", n_snapshots=0)
            problem.slice_steps = slice_steps
            stats = integrate.run(problem)
            times.append(stats["wall_time_s"])
        return min(times), stats["n_steps"]

    (whole, n_steps), (per_step, _) = best(0), best(1)
    per_call = (per_step - whole) / n_steps
    assert per_call < 0.01 * integrate.SLICE_SECONDS, per_call


# --- Ctrl-C ------------------------------------------------------------------------------


def _wait_for(proc, needle, timeout):
    """Read the child's stderr until a line contains ``needle``; returns the lines read."""
    lines = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        lines.append(line)
        if needle in line:
            return lines
    raise AssertionError(f"no {needle!r} on stderr within {timeout} s: {lines}")


def test_ctrl_c_stops_a_running_cli_within_two_seconds(tmp_path):
    """SIGINT to `sandsim slug` while the kernel runs (a fine mesh: minutes of work): exit 130 within ~2 s,
    "interrupted" on stderr, no output file and no temporary file."""
    sandsim.run_slug(n_elements=8)  # the compiled kernel in numba's cache, shared with the child
    out = tmp_path / "slow.nc"
    env = dict(os.environ)
    # Ctrl-C in a terminal: a suite started in the background (nohup, `&`) would hand the child an ignored SIGINT,
    # and Python installs no KeyboardInterrupt handler for an ignored signal
    proc = subprocess.Popen([sys.executable, "-m", "sandsim", "slug", "--n-elements", "20000", "--out", str(out)],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=tmp_path,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        _wait_for(proc, "solver running", timeout=120)
        start = time.monotonic()
        proc.send_signal(signal.SIGINT)
        # keep reading both pipes while waiting: a child blocked on a full pipe could not exit
        _, err = proc.communicate(timeout=10)
        elapsed = time.monotonic() - start
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert "interrupted" in err
    assert elapsed < 2.0
    assert list(tmp_path.iterdir()) == []


def test_slice_seconds_keeps_ctrl_c_prompt():
    """The slice target is well under a second, so an interrupt waits at most that long."""
    assert 0 < integrate.SLICE_SECONDS <= 0.25
    assert math.isfinite(integrate.NS_PER_ELEMENT_STEP)
