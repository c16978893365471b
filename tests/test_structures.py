"""Compliant targets of the slug scene and the plate experiments of §5.1, against closed forms.

References and tolerances are stated per test:

* a free plate hit by loose, nearly plastic sand (ρ̄_init 0.1, e 0.01, 100 m/s)
  takes I_0 m_p/(m + m_p) (momentum conservation of a perfectly plastic
  collision), within 5 %; the elastic release of the consolidated column
  (≈ 2 % on the rigid wall at this speed) is the model's own departure;
* a sandwich whose core does not crush is a plate of its total mass
  (1e-9 relative: the same arithmetic up to round-off);
* a crushing core with the stages apart (sand pulse ≪ crushing time)
  follows the stage-by-stage analysis of Fleck & Deshpande (2004), within 5 %;
* an SDOF plate loaded in a time much shorter than its period reaches the
  peak displacement of the impulse response of a damped oscillator, within 1 %;
* the contact is momentum-exact: I_struct = I_t to round-off (1e-12 of I_0).
"""

import math

import numpy as np
import pytest

import sandsim
from sandsim.structures import plates
from sandsim.structures.study import check_study_inputs, fleck_deshpande_compression, run_fsi_study

LOOSE = dict(rho_init=0.1, e=0.01, v0=100.0, n_elements=60, cfl=0.25)  # the mesh and step these were measured on
M_SLUG = 8.0


def _loose(target, **kwargs):
    args = dict(LOOSE, **kwargs)
    return sandsim.run_slug(target=target, record_profiles=False, **args)


@pytest.mark.parametrize("m_plate", [2.0, 8.0, 32.0])
def test_free_plate_takes_the_plastic_share(m_plate):
    ds = _loose(sandsim.FreePlate(m_plate))
    reference = m_plate / (M_SLUG + m_plate)
    assert float(ds.I_struct_ratio) == pytest.approx(reference, rel=0.05)
    assert abs(float(ds.momentum_exchange_error)) < 1e-12


def test_free_plate_tends_to_the_rigid_wall():
    """I_struct of ever heavier free plates approaches the rigid wall's I_t as m/(m + m_p) (1e-3 at 8000 kg m-2).

    On the wide e = 0.9 front: the e = 0.01 front on 60 elements rattles, and round-off alone (a 1e-13 change
    of the CFL number) moves its I_t by up to 1 %, more than the gap measured here.
    """
    wide = dict(e=0.9)
    rigid = float(_loose(sandsim.RigidTarget(), **wide).I_ratio)
    gaps = [abs(float(_loose(sandsim.FreePlate(m), **wide).I_struct_ratio) / rigid - 1.0)
            for m in (8.0, 80.0, 800.0, 8000.0)]
    assert all(a > b for a, b in zip(gaps[:-1], gaps[1:])), gaps
    assert gaps[-1] < 0.002  # measured 1.04e-3


@pytest.mark.parametrize("sand", [dict(rho_init=0.1, e=0.9), dict(rho_init=0.6, e=0.01)])
def test_sandwich_that_does_not_crush_is_a_plate_of_its_total_mass(sand):
    # e = 0.9 and dense sand: at e = 0.01 the coarse slug's contact sequence amplifies round-off
    # (a 1e-12 change of m_p moves I_struct by 0.6 %), so the comparison would test that instead
    kwargs = dict(v0=300.0, n_elements=60, record_profiles=False, **sand)
    ds_s = sandsim.run_slug(target=sandsim.Sandwich(3.0, 0.05, 1e10, 0.8, 8.0, core_areal_mass=5.0), **kwargs)
    ds_p = sandsim.run_slug(target=sandsim.FreePlate(16.0), **kwargs)
    assert float(ds_s.core_compression) == 0.0
    assert float(ds_s.I_struct_ratio) == pytest.approx(float(ds_p.I_struct_ratio), rel=1e-9)
    assert float(ds_s.v_front_final) == pytest.approx(float(ds_s.v_back_final), rel=1e-12)


def test_sandwich_that_does_not_crush_takes_the_plastic_share_of_loose_sand():
    ds = _loose(sandsim.Sandwich(3.0, 0.05, 1e10, 0.8, 8.0, core_areal_mass=5.0))
    assert float(ds.I_struct_ratio) == pytest.approx(16.0 / (M_SLUG + 16.0), rel=0.05)


def _staged(strength, thickness, densification):
    """A light, fast slug (pulse ≈ 21 µs) on a sandwich that crushes for ≈ 1 ms: the stages are apart."""
    m, v0, m_f, m_b = 2.0, 300.0, 2.0, 6.0
    ds = sandsim.run_slug(0.1, 0.01, v0, mass_per_area=m, n_elements=60, record_profiles=False,
                          target=sandsim.Sandwich(m_f, thickness, strength, densification, m_b))
    return ds, fleck_deshpande_compression(m, v0, m_f, m_b, strength, thickness, densification)


def test_crushing_core_follows_the_stage_by_stage_analysis():
    ds, (eps, ratio) = _staged(0.5e6, 0.5, 0.8)
    assert eps < 0.8  # the reference does not densify
    assert float(ds.core_compression) == pytest.approx(eps, rel=0.05)
    assert float(ds.I_struct_ratio) == pytest.approx(ratio, rel=0.05)
    assert float(ds.core_densified) == 0.0
    assert float(ds.energy_core_plastic) == pytest.approx(0.5e6 * float(ds.core_crush_final), rel=1e-6)


def test_core_stops_at_densification():
    ds, (eps, ratio) = _staged(0.5e6, 0.05, 0.5)
    assert eps == 0.5  # the stage analysis asks for more crush than the core has
    assert float(ds.core_compression) == pytest.approx(0.5, rel=1e-9)
    assert float(ds.core_densified) == 1.0
    # the faces lock abruptly at densification: the consolidated sand on the front face is stopped a
    # second time and releases elastically, so I_struct is above the plastic share (not a closed form)
    assert abs(float(ds.momentum_exchange_error)) < 1e-12


@pytest.mark.parametrize("damping", [0.0, 2e4])
def test_supported_plate_peak_is_the_impulse_response(damping):
    mass, stiffness = 200.0, 1e8  # period 8.9 ms against a dense-slug pulse of ≈ 10 µs
    ds = sandsim.run_slug(0.6, 0.9, 200.0, n_elements=60, record_profiles=False,
                          target=sandsim.SupportedPlate(mass, stiffness, damping))
    omega = math.sqrt(stiffness / mass)
    zeta = damping / (2.0 * math.sqrt(stiffness * mass))
    omega_d = omega * math.sqrt(1.0 - zeta**2)
    t_peak = math.atan2(omega_d, zeta * omega) / omega_d
    u_peak = float(ds.I_struct) / (mass * omega_d) * math.exp(-zeta * omega * t_peak) * math.sin(omega_d * t_peak)
    assert float(ds.support_displacement_max) == pytest.approx(u_peak, rel=0.01)
    assert float(ds.I_struct) == pytest.approx(float(ds.I_t), rel=1e-12)


@pytest.mark.parametrize("target", [
    sandsim.FreePlate(4.0),
    sandsim.SupportedPlate(20.0, 1e9, 1e4),
    sandsim.SupportedPlate(0.01, 1e10, 0.0),  # lighter than a sand node, period ≪ pulse
    sandsim.Sandwich(4.0, 0.03, 2e6, 0.7, 4.0, core_areal_mass=1.0),
    sandsim.Sandwich(4.0, 0.03, 2e6, 0.7, 4.0, support=sandsim.Support(1e9, 1e4)),
])
def test_momentum_and_energy_are_accounted_for(target):
    ds = sandsim.run_slug(0.1, 0.9, 500.0, n_elements=60, record_profiles=False, target=target)
    assert abs(float(ds.momentum_exchange_error)) < 1e-12
    assert abs(float(ds.momentum_balance_error)) < 1e-9
    assert abs(float(ds.energy_balance_error)) < 0.02
    # works are booked with each body's step-mean velocity: exact for the faces and the core, and the
    # spring's potential ½ k u² lags its work by a term of order dt
    assert abs(float(ds.structure_energy_balance_error)) < 1e-4
    for name in ("v_front", "v_back", "u_front", "I_struct", "core_compression", "support_reaction"):
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    assert ds.attrs["target"] == target.kind


def test_rigid_target_is_the_default_and_adds_nothing():
    default = sandsim.run_slug(**LOOSE)
    rigid = sandsim.run_slug(target=sandsim.RigidTarget(), **LOOSE)
    assert float(default.I_t) == float(rigid.I_t)
    assert default.attrs["n_steps"] == rigid.attrs["n_steps"]
    assert "I_struct" not in default and default.attrs["target"] == "rigid"


@pytest.mark.parametrize("make, name", [
    (lambda: sandsim.FreePlate(0.0), "areal_mass"),
    (lambda: sandsim.FreePlate(float("nan")), "areal_mass"),
    (lambda: sandsim.SupportedPlate(1.0, 0.0), "stiffness"),
    (lambda: sandsim.SupportedPlate(1.0, 1e6, -1.0), "damping"),
    (lambda: sandsim.Sandwich(1.0, 0.0, 1e6, 0.8, 1.0), "core_thickness"),
    (lambda: sandsim.Sandwich(1.0, 0.05, -1e6, 0.8, 1.0), "core_strength"),
    (lambda: sandsim.Sandwich(1.0, 0.05, 1e6, 1.0, 1.0), "core_densification_strain"),
    (lambda: sandsim.Sandwich(1.0, 0.05, 1e6, 0.8, 0.0), "back_areal_mass"),
    (lambda: sandsim.Sandwich(1.0, 0.05, 1e6, 0.8, 1.0, core_areal_mass=-1.0), "core_areal_mass"),
    (lambda: sandsim.Sandwich(1.0, 0.05, 1e6, 0.8, 1.0, support=(1e6, 0.0)), "support"),
    (lambda: sandsim.build_slug(target="plate"), "target"),
])
def test_bad_target_inputs_are_refused(make, name):
    with pytest.raises(ValueError, match=name):
        make()


# --- the plate experiments -------------------------------------------------------------------


def test_nurick_martin_deflection_by_hand():
    plate = plates.ClampedPlate(thickness=0.002, side=0.3, density=7800.0, flow_stress=250e6)
    impulse = 50.0
    phi = impulse / (2 * 0.002**2 * math.sqrt(0.3 * 0.3 * 7800.0 * 250e6))
    assert plates.damage_number(impulse, plate) == pytest.approx(phi, rel=1e-14)
    assert plates.mid_span_deflection(impulse, plate) == pytest.approx(0.002 * (0.480 * phi + 0.277), rel=1e-14)


def test_plate_load_of_a_uniform_static_impulse_is_exact():
    r = np.linspace(0.1, 0.5, 41)
    total, centre, mean = plates.plate_load(r, np.full(r.size, 300.0), np.zeros(r.size), 0.2, plates.PLATE_AL6XN, 8)
    assert total == pytest.approx(300.0 * 0.406**2, rel=1e-12)
    assert centre == pytest.approx(300.0, rel=1e-14) and mean == pytest.approx(300.0, rel=1e-12)


def test_dynamic_impulse_is_projected_by_cos_squared():
    r = np.linspace(0.1, 0.5, 41)
    rho = np.array([0.0, 0.1, 0.2])
    i_n = plates.normal_impulse(r, np.zeros(r.size), np.full(r.size, 1000.0), 0.2, rho)
    np.testing.assert_allclose(i_n, 1000.0 * 0.04 / (0.04 + rho**2), rtol=1e-14)


def test_experiment_inputs_are_checked():
    with pytest.raises(ValueError, match="distances"):
        plates.run_experiments([0.05])  # inside the shell
    with pytest.raises(ValueError, match="cases"):
        plates.run_experiments(cases=("sandy",))
    with pytest.raises(ValueError, match="thickness"):
        plates.ClampedPlate(thickness=0.05)


def test_fig10b_analogue_is_ordered_wet_dry_bare():
    """Not a closed form: the model's claim of Fig. 10b (and of Fig. 17's I_s) at the ends of R = 100-250 mm."""
    ds = plates.run_experiments([0.1, 0.25], spacing=0.02, n_points=16, n_elements_gas=40, n_elements_sand=150)
    delta = ds.deflection
    assert np.all(delta.sel(case="wet") > delta.sel(case="dry"))
    assert np.all(delta.sel(case="dry") > delta.sel(case="bare"))
    assert ds.attrs["ordering_wet_dry_bare"] == 1
    # the gauge split adds up to the scene's own I_s (Eq. 5.5 and 5.7)
    np.testing.assert_allclose(ds.impulse_static + ds.impulse_dynamic, ds.I_s, rtol=1e-6)


# --- the study -------------------------------------------------------------------------------


def test_fsi_study_cells_are_the_single_runs():
    ds = run_fsi_study(mass_ratios=(1.0,), core_strengths=(1e10,), v0s=(100.0,), sands=("loose",), n_elements=40)
    single = sandsim.run_slug(0.1, 0.9, 100.0, n_elements=40, record_profiles=False,
                              target=sandsim.FreePlate(8.0))
    assert float(ds.I_struct_ratio_plate.squeeze()) == float(single.I_struct_ratio)
    # a core that never crushes: the sandwich is the plate of 16 kg m-2
    assert float(ds.core_compression.squeeze()) == 0.0
    for name in ds.data_vars:
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]


def test_fsi_study_inputs_are_checked():
    with pytest.raises(ValueError, match="mass_ratios"):
        check_study_inputs((0.0,), (1e6,), (100.0,), ("loose",), 8.0, 60, 1.0, 1.0, 0.05, 0.8)
    with pytest.raises(ValueError, match="sands"):
        check_study_inputs((1.0,), (1e6,), (100.0,), ("medium",), 8.0, 60, 1.0, 1.0, 0.05, 0.8)
