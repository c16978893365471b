"""Quality flags and split peaks of the charge datasets, and their passage through collect_charge."""

import numpy as np
import pytest

import sandsim
from sandsim import study
from sandsim.scenes import flags
from sandsim.scenes.charge import build_charge
from sandsim.solver.mesh import initial_stable_step

STANDOFFS = (0.1, 0.3)


@pytest.fixture(scope="module")
def runs():
    return {"bare": sandsim.run_charge("bare", standoffs=STANDOFFS, n_elements_gas=20),
            "dry": sandsim.run_charge("dry", standoffs=STANDOFFS, n_elements_gas=20, n_elements_sand=40)}


def test_cfl_reference_is_the_initial_stable_step():
    problem = build_charge("dry", standoffs=STANDOFFS, n_elements_gas=20, n_elements_sand=40)
    assert 2.0 * problem.dt_first == pytest.approx(initial_stable_step(problem.mesh), rel=1e-14)


@pytest.mark.parametrize("shell", ["bare", "dry"])
def test_flags_follow_from_the_stored_traces(runs, shell):
    ds = runs[shell]
    for name in ("trace_roughness", "quality_flag"):
        assert ds[name].dims == ("standoff",)
    assert ds["quality_flag"].dtype == np.int32
    assert ds["quality_flag"].attrs["flag_meanings"] == " ".join(flags.FLAG_MEANINGS)
    np.testing.assert_array_equal(ds["quality_flag"].attrs["flag_masks"], flags.FLAG_MASKS)
    time = ds["time"].values
    eta = float(ds["eta_A5"]) if "eta_A5" in ds else np.nan
    over = float(ds["steps_over_cfl_minimum"])
    assert over > 0.0
    for g in range(len(STANDOFFS)):
        t_a, t_e = float(ds["t_arrival"][g]), float(ds["t_departure"][g])
        window = (time >= t_a) & (time <= (t_e if np.isfinite(t_e) else np.inf))
        rough = flags.trace_roughness(ds["p_d"].values[g, window])
        assert float(ds["trace_roughness"][g]) == pytest.approx(rough, rel=1e-12)
        assert int(ds["quality_flag"][g]) == flags.quality_flag(roughness=rough, eta=eta, steps_over_cfl=over)


def test_split_peaks_cover_the_trace(runs):
    ds = runs["dry"]
    assert "p_d_peak_leading" not in runs["bare"]
    p_d, time = ds["p_d"].values, ds["time"].values
    for g in range(len(STANDOFFS)):
        t_a, t_e = float(ds["t_arrival"][g]), float(ds["t_departure"][g])
        assert float(ds["t_split"][g]) == pytest.approx(0.5 * (t_a + t_e), rel=1e-14)
        late = time >= float(ds["t_split"][g])
        assert float(ds["p_d_peak_leading"][g]) == np.max(p_d[g, ~late])
        assert float(ds["p_d_peak_trailing"][g]) == np.max(p_d[g, late])
        assert max(float(ds["p_d_peak_leading"][g]), float(ds["p_d_peak_trailing"][g])) == np.max(p_d[g])
        assert np.max(p_d[g]) <= float(ds["p_d_peak"][g]) * (1 + 1e-12)  # bin averages never exceed the true peak
        assert 0.0 < float(ds["mass_fraction_trailing"][g]) < 1.0


def test_collect_charge_carries_the_flags(runs):
    ds = study.collect_charge(runs)
    assert ds["quality_flag"].dims == ("shell", "standoff") and ds["quality_flag"].dtype == np.int32
    assert ds["quality_flag"].attrs["flag_meanings"] == " ".join(flags.FLAG_MEANINGS)
    np.testing.assert_array_equal(ds["quality_flag"].sel(shell="dry").values, runs["dry"]["quality_flag"].values)
    assert ds["trace_roughness"].dims == ("shell", "standoff")
    assert ds["steps_over_cfl_minimum"].dims == ("shell",)
    assert np.all(np.isnan(ds["p_d_peak_trailing"].sel(shell="bare").values))
    assert "dry only" in ds["p_d_peak_trailing"].attrs["long_name"]
