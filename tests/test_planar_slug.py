"""The planar slug's fast path (:mod:`sandsim.solver.planar_slug`) against the general time loop.

Reference: the general loop (``kernel.advance``, the slug's ``DEFAULT_SETTINGS`` with
``planar_fast_path=False``), which runs the same model through the general element functions; the fast
path's own formulas (closed-form uniaxial Bagnold stress, the refined cube root, the series log) against
the library functions they replace.
Tolerances: the two loops differ only in the rounding of those formulas, 1e-15 per operation; where a
run is not chaotic the outputs agree to 1e-6, and where a rattling under-resolved thin front amplifies
round-off (the loose e = 0.01 slug on 60 elements) each stays within 1 % of the converged I_t/I_0.
"""

import numpy as np
import pytest

from sandsim import run_slug
from sandsim.materials import granular as G
from sandsim.scenes import slug as slug_scene
from sandsim.solver import planar_slug as P
from sandsim.solver.mesh import ArtificialViscosity
from sandsim.structures.targets import FreePlate, Sandwich, Support, SupportedPlate

GENERAL = slug_scene.DEFAULT_SETTINGS.replace(planar_fast_path=False)


def _pair(*case, n_elements=60):
    fast = run_slug(*case, n_elements=n_elements, record_profiles=False)
    general = run_slug(*case, n_elements=n_elements, record_profiles=False,
                       settings=GENERAL)
    return fast, general


@pytest.mark.parametrize("case, n_elements", [((0.1, 0.9, 500.0), 60), ((0.6, 0.9, 500.0), 60),
                                               ((0.6, 0.01, 500.0), 60), ((0.1, 0.01, 500.0), 480)])
def test_fast_path_gives_the_general_loops_numbers(case, n_elements):
    """I_t, p_peak, the pulse and the traces: the same to 1e-6.  The loops differ by the
    rounding of the formulas, which the wall contact and the switch into consolidation amplify to 1e-7
    (measured 3e-7 at most), four orders inside these meshes' discretisation error; the thin e = 0.01 front
    of the loose slug on the default mesh, where it is resolved."""
    fast, general = _pair(*case, n_elements=n_elements)
    assert fast.attrs["time_loop"] == "planar_slug" and general.attrs["time_loop"] == "general"
    for name in ("I_t", "p_peak", "t_pulse", "p_plateau", "energy_dissipated"):
        assert float(fast[name]) == pytest.approx(float(general[name]), rel=1e-6), name
    # the stop test (at rest: energy below 1e-8 of the initial, tested every 64 steps) ends the runs a few
    # steps apart once the pulse is over
    assert abs(fast.attrs["n_steps"] - general.attrs["n_steps"]) <= 0.05 * general.attrs["n_steps"]
    n = min(fast.sizes["time"], general.sizes["time"])
    a, b = fast.p_target.values[:n], general.p_target.values[:n]
    # a bin holds the steps that end in it: the few steps that moved shift a bin's content by 1e-4..1e-3
    assert np.max(np.abs(a - b)) <= 1e-2 * np.max(np.abs(b))
    assert abs(float(fast.energy_balance_error) - float(general.energy_balance_error)) < 1e-6


@pytest.mark.parametrize(("v0", "converged"), [(100.0, 1.017011), (500.0, 1.088850)])
def test_fast_path_on_a_rattling_thin_front_stays_within_its_discretisation_error(v0, converged):
    """The loose e = 0.01 slug on 60 elements (a front thinner than an element, which rattles): round-off is
    amplified, so the loops differ by more than rounding, but each stays within 1 % of the converged I_t/I_0
    (the explicit loop of ``quality.naive_slug`` on 120-480 elements, Richardson), inside that mesh's error
    (measured: fast -0.22 %, general +0.53 % at 100 m/s; both -0.09 % at 500 m/s)."""
    fast, general = _pair(0.1, 0.01, v0)
    assert float(fast.I_ratio) == pytest.approx(converged, rel=1e-2)
    assert float(general.I_ratio) == pytest.approx(converged, rel=1e-2)
    assert abs(float(fast.energy_balance_error) - float(general.energy_balance_error)) < 5e-3


def test_fast_path_at_an_extreme_speed_redoes_unconverged_roots():
    """At 5 km/s an element jumps from free flight to deep compression in one step: the refined cube root
    from the last step's misses, is caught by its residual and redone; the run equals the general loop's."""
    fast, general = _pair(0.1, 0.9, 5000.0, n_elements=40)
    assert float(fast.I_ratio) == pytest.approx(float(general.I_ratio), rel=1e-6)
    assert float(fast.p_peak) == pytest.approx(float(general.p_peak), rel=1e-6)


def test_fast_path_applies_to_the_planar_slug_on_any_target():
    """A rigid wall or a movable target runs the fast path; artificial viscosity or switching it off send the
    run to the general loop."""
    assert P.applies(slug_scene.build_slug(0.1, 0.9, 500.0, n_elements=40))
    assert P.applies(slug_scene.build_slug(0.1, 0.9, 500.0, n_elements=40, target=FreePlate(10.0)))
    viscous = slug_scene.build_slug(0.1, 0.9, 500.0, n_elements=40,
                                    viscosity=ArtificialViscosity(linear=0.2, quadratic=2.0))
    assert not P.applies(viscous)
    assert not P.applies(slug_scene.build_slug(0.1, 0.9, 500.0, n_elements=40, settings=GENERAL))
    ds = run_slug(0.1, 0.9, 500.0, n_elements=40, record_profiles=False, target=FreePlate(10.0))
    assert ds.attrs["time_loop"] == "planar_slug"


@pytest.mark.parametrize("target, case", [
    (FreePlate(0.8), (0.1, 0.9, 500.0)),
    (SupportedPlate(8.0, 1e8, 1e4), (0.6, 0.9, 500.0)),
    (Sandwich(8.0, 0.05, 1e6, 0.8, 8.0), (0.6, 0.9, 500.0)),
    (Sandwich(8.0, 0.05, 1e7, 0.8, 8.0, support=Support(1e8, 0.0)), (0.1, 0.9, 500.0)),
])
def test_fast_path_on_a_movable_target_gives_the_general_loops_numbers(target, case):
    """Plates and sandwiches, free or supported: I_struct, the core's crush and the face traces at one instant
    (0.1 ms, stop="time", so that the stop test's every-64-steps check cannot end the runs apart) equal the
    general loop's to 1e-6 (measured 1e-8 at most: the loops share the target's contact and step, and differ
    by the rounding of the sand's formulas).  A rattling e = 0.01 front amplifies that rounding, as on the
    rigid wall: there the loops differ by 0.1-1 %, as much as one element more or less changes the result."""
    runs = [run_slug(*case, n_elements=60, record_profiles=False, target=target, settings=settings, stop="time",
                     t_end=1e-4) for settings in (slug_scene.DEFAULT_SETTINGS, GENERAL)]
    fast, general = runs
    assert fast.attrs["time_loop"] == "planar_slug" and general.attrs["time_loop"] == "general"
    assert float(fast.I_struct_ratio) == pytest.approx(float(general.I_struct_ratio), rel=1e-6)
    for name in ("v_front", "u_front") + (("core_crush", "v_back") if isinstance(target, Sandwich) else ()):
        a, b = fast[name].values, general[name].values
        assert np.max(np.abs(a - b)) <= 1e-6 * np.max(np.abs(b)), name
    assert abs(float(fast.energy_balance_error) - float(general.energy_balance_error)) < 1e-6


def test_refined_cube_root_is_exact_within_the_volume_limit():
    """Three Halley steps from the root of a value up to 20 % away: round-off (1e-15); the residual flags more."""
    for a in (0.3, 1.1, 1.138, 2.7, 40.0):
        exact = np.cbrt(a)
        for factor in (1 / 1.2, 0.9, 1.0, 1.1, 1.2):
            root, residual = P.refined_cube_root(a, np.cbrt(a * factor))
            assert root == pytest.approx(exact, rel=2e-15)
            assert abs(residual) <= P.ROOT_TOLERANCE * a
        root, residual = P.refined_cube_root(a, np.cbrt(a * 8.0))
        assert abs(residual) > P.ROOT_TOLERANCE * a


def test_uniaxial_bagnold_stress_equals_the_general_form():
    """Eq. 3.21 in closed form for ε̇_θ = 0 equals bagnold_stress, μ = σ_r/ε̇ and the tangent (1e-14)."""
    g = 0.37
    for alpha, beta in ((0.1, 0.3), (0.5, 0.1)):
        for rate in (-2.3e5, -1.0, 0.0, 1.0, 4.1e4):
            s_r, s_t, mu, tangent = G.uniaxial_bagnold_stress(rate, g, alpha, beta)
            ref_r, ref_t, _, ref_tangent = G.bagnold_stress(rate, 0.0, g, alpha, beta)
            assert s_r == pytest.approx(ref_r, rel=1e-14, abs=0.0)
            assert s_t == pytest.approx(ref_t, rel=1e-14, abs=0.0)
            assert tangent == pytest.approx(ref_tangent, rel=1e-14, abs=0.0)
            if rate < 0.0:
                assert mu == pytest.approx(s_r / rate, rel=1e-14)
                assert mu == pytest.approx(G.bagnold_secant_viscosity(g, alpha, beta, rate), rel=1e-14)
            else:
                assert mu == 0.0


def test_series_consolidation_stress_equals_the_library_log_in_its_range():
    """κ ln(V/V_crit) by the series equals Eq. 3.23 with the library log above LOG_SERIES_LOWEST_RATIO (1e-12)."""
    kappa = 1.7e9
    for ratio in np.linspace(G.LOG_SERIES_LOWEST_RATIO * 1.0001, 1.2, 41):
        exact = kappa * np.log(ratio) if ratio < 1.0 else 0.0
        assert G.consolidation_stress_near_critical(ratio, kappa) == pytest.approx(exact, rel=1e-12, abs=1e-3)
        assert G.consolidation_stress_at_ratio(ratio, kappa) == pytest.approx(exact, rel=1e-12, abs=1e-3)
    assert G.linear_concentration_from_root(np.cbrt(G.RHO_BAR_MAX / 0.3)) == pytest.approx(
        G.linear_concentration(0.3), rel=1e-14)
