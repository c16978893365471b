"""The quality-flag measures of ``sandsim.scenes.flags`` on synthetic traces."""

import math

import numpy as np
import pytest

from sandsim.scenes import flags


def test_a_single_hump_has_total_variation_ratio_one_whatever_its_shape():
    t = np.linspace(0.0, 1.0, 201)
    assert flags.total_variation_ratio(np.sin(math.pi * t)) == pytest.approx(1.0, rel=1e-12)
    spike_on_plateau = np.r_[0.0, 27.0, np.ones(100), 0.0]
    assert flags.total_variation_ratio(spike_on_plateau) == pytest.approx(1.0, rel=1e-12)
    assert flags.total_variation_ratio(np.tile([0.0, 4.0], 50)) == pytest.approx(50.0, rel=1e-12)


def test_smooth_traces_are_not_rough_and_a_rattle_is():
    t = np.linspace(0.0, 1.0, 601)
    assert flags.trace_roughness(np.ones(50)) == 0.0
    assert flags.trace_roughness(np.sin(math.pi * t)) < 0.01
    ringing = 1.0 + 0.03 * np.sin(2 * math.pi * 100 * t)  # ±3 % ringing on a plateau
    assert flags.trace_roughness(ringing) < 0.1
    rattle = np.tile([0.0, 4.0], 50)  # swings 0 to 4x its mean
    assert flags.trace_roughness(rattle) == pytest.approx(2.0, rel=1e-12)
    assert flags.quality_flag(roughness=flags.trace_roughness(rattle)) == 1
    assert math.isnan(flags.trace_roughness(np.zeros(5)))


def test_cfl_estimate_and_ratio():
    assert flags.cfl_step_estimate(1.0, 0.5, 0.01) == pytest.approx(200.0)
    assert flags.steps_over_cfl_minimum(400, 1.0, 0.5, 0.01) == pytest.approx(2.0)


def test_plateau_spread():
    assert flags.plateau_spread(np.ones(10)) == 0.0
    assert flags.plateau_spread(np.linspace(0.5, 1.5, 101)) == pytest.approx(0.8, rel=1e-12)
    assert math.isnan(flags.plateau_spread([]))


def test_flag_bits_meanings_and_attributes():
    flag = flags.quality_flag(roughness=3.0, eta=0.18, steps_over_cfl=2.0, spread=0.8)
    assert flag == 1 + 2 + 8
    assert flags.flag_meanings_of(flag) == ["rough_trace", "eta_not_small", "plateau_unresolved"]
    assert flags.quality_flag() == 0  # NaN measures set nothing
    assert flags.quality_flag(eta=math.inf) == 2
    attrs = flags.flag_attributes()
    assert list(attrs["flag_masks"]) == [1, 2, 4, 8]
    assert attrs["flag_meanings"].split() == list(flags.FLAG_MEANINGS)
