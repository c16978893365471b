"""The quality-flag measures of ``sandsim.scenes.flags`` on synthetic traces."""

import math

import numpy as np
import pytest

from sandsim.scenes import flags


def test_a_single_hump_has_roughness_one_whatever_its_shape():
    t = np.linspace(0.0, 1.0, 201)
    assert flags.trace_roughness(np.sin(math.pi * t)) == pytest.approx(1.0, rel=1e-12)
    spike_on_plateau = np.r_[0.0, 27.0, np.ones(100), 0.0]
    assert flags.trace_roughness(spike_on_plateau) == pytest.approx(1.0, rel=1e-12)
    assert flags.trace_roughness(np.ones(50)) == pytest.approx(1.0, rel=1e-12)


def test_a_rattling_trace_is_rough():
    rattle = np.tile([0.0, 4.0], 50)  # swings 0 to 4x its mean, 50 times
    assert flags.trace_roughness(rattle) == pytest.approx(50.0, rel=1e-12)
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
    flag = flags.quality_flag(roughness=3.0, eta=0.18, steps_over_cfl=2.0, spread=0.5)
    assert flag == 1 + 2 + 8
    assert flags.flag_meanings_of(flag) == ["rough_trace", "eta_not_small", "plateau_unresolved"]
    assert flags.quality_flag() == 0  # NaN measures set nothing
    assert flags.quality_flag(eta=math.inf) == 2
    attrs = flags.flag_attributes()
    assert list(attrs["flag_masks"]) == [1, 2, 4, 8]
    assert attrs["flag_meanings"].split() == list(flags.FLAG_MEANINGS)
