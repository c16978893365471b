"""§4 slug impact against the paper's stated results, Appendix C and conservation.

References: Deshpande et al. (2009) §4, Figs. 6-9 and Appendix C1 (Eqs. C.3, C.4).
"""

import pytest

import sandsim
from sandsim.reference import appendix_c
from sandsim.scenes import flags
from sandsim.scenes.slug import DEFAULT_SETTINGS

V0S = (100.0, 500.0, 1000.0)


@pytest.fixture(scope="module")
def loose():
    return {(e, v0): sandsim.run_slug(rho_init=0.1, e=e, v0=v0) for e in (0.9, 0.01) for v0 in V0S}


@pytest.fixture(scope="module")
def dense():
    return {e: sandsim.run_slug(rho_init=0.6, e=e, v0=500.0) for e in (0.9, 0.01)}


@pytest.mark.parametrize("v0", V0S)
def test_appendix_c_plateau_and_pulse(loose, v0):
    """Eq. C.3 plateau within 5 %, Eq. C.4 pulse within 20 % (ρ̄_init = 0.1, e = 0.9)."""
    ds = loose[(0.9, v0)]
    p_c3 = appendix_c.target_pressure(2700.0, 0.1, 0.65, v0)
    t_c4 = appendix_c.pulse_duration(8.0, 2700.0, 0.1, 0.65, v0)
    assert float(ds.p_analytic) == pytest.approx(p_c3, rel=1e-12)
    assert float(ds.p_plateau) == pytest.approx(p_c3, rel=0.05)
    assert float(ds.t_pulse) == pytest.approx(t_c4, rel=0.20)


@pytest.mark.parametrize("v0", V0S)
def test_loose_sand_insensitive_to_restitution(loose, v0):
    """Fig. 6b: I_t/I_0 ≈ 1 for loose sand whatever e (|Δ| < 0.05, 0.95 < ratio < 1.25)."""
    hi, lo = float(loose[(0.9, v0)].I_ratio), float(loose[(0.01, v0)].I_ratio)
    assert abs(hi - lo) < 0.05
    assert 0.95 < hi < 1.25 and 0.95 < lo < 1.25


def test_dense_sand_transmits_more_and_rebounds(dense):
    """§4/Fig. 6b, 9b: dense sand 1.5 < I_t/I_0 < 1.9, larger for e = 0.01; rebound ≈ 80 % of v0."""
    for ds in dense.values():
        assert 1.5 < float(ds.I_ratio) < 1.9
    assert float(dense[0.01].I_ratio) > float(dense[0.9].I_ratio)
    assert float(dense[0.01].v_reflected) / 500.0 == pytest.approx(0.80, abs=0.15 * 0.80)


def test_shock_width_grows_with_restitution(loose):
    """§4: at v0 = 1000 the front is ≈0.2 L wide for e = 0.9 and ≈0.01 L for e = 0.01 (ratio > 5)."""
    wide = float(loose[(0.9, 1000.0)].shock_width)
    narrow = float(loose[(0.01, 1000.0)].shock_width)
    assert wide > 5.0 * narrow


@pytest.mark.parametrize("key", [(0.9, 100.0), (0.9, 1000.0), (0.01, 500.0)])
def test_mass_and_momentum_balance(loose, key):
    """Mass exact; I_t = I_0 + momentum carried away to 1e-6; ∫p_target dt = I_t."""
    ds = loose[key]
    assert float(ds.mass_total) == pytest.approx(8.0, rel=1e-12)
    assert abs(float(ds.momentum_balance_error)) < 1e-6
    integral = float(ds.p_target.sum() * ds.attrs["t_bin"])
    assert integral == pytest.approx(float(ds.I_t), rel=1e-9)
    assert float(ds.I_0) == pytest.approx(8.0 * key[1])


@pytest.mark.parametrize("rho_init,e", [(0.1, 0.9), (0.6, 0.9), (0.6, 0.01)])
def test_energy_balance(rho_init, e):
    """Kinetic + stored + dissipated equals the initial kinetic energy within 1 %."""
    ds = sandsim.run_slug(rho_init=rho_init, e=e, v0=500.0)
    assert abs(float(ds.energy_balance_error)) < 0.01
    assert float(ds.energy_dissipated) > 0.0


def test_energy_balance_sharp_front_converges_in_time():
    """Loose e = 0.01 (sharp front, lagged-rate error): the energy error shrinks with the CFL number."""
    coarse = abs(float(sandsim.run_slug(rho_init=0.1, e=0.01, v0=500.0).energy_balance_error))
    fine = abs(float(sandsim.run_slug(rho_init=0.1, e=0.01, v0=500.0, cfl=0.05).energy_balance_error))
    assert fine < 0.01
    assert fine < 0.3 * coarse


@pytest.mark.slow
def test_mesh_convergence():
    """I_ratio and p_plateau change < 2 % from 240 to 480 elements (ρ̄ = 0.1, e = 0.9, v0 = 500)."""
    runs = {n: sandsim.run_slug(rho_init=0.1, e=0.9, v0=500.0, n_elements=n, record_profiles=False)
            for n in (240, 480)}
    for name in ("I_ratio", "p_plateau", "p_peak"):
        a, b = float(runs[240][name]), float(runs[480][name])
        assert abs(b - a) / abs(b) < 0.02, name


@pytest.mark.slow
@pytest.mark.parametrize("rho_init,e,tol_240", [(0.1, 0.9, 0.002), (0.6, 0.01, 0.06)])
def test_p_peak_converges_and_p_impact_does_not(rho_init, e, tol_240):
    """p_peak (after the impact transient) converges under refinement, the impact spike grows.

    At the default CFL 0.5: loose (0.1, 0.9, 500 m/s), measured 81.24/80.25/80.31/80.31 MPa at
    120/240/480/960; dense (0.6, 0.01), 953.7/941.5/892.6/892.6 MPa: within ``tol_240`` of 960 at 240,
    0.5 % at 480 (the default mesh), and the changes shrink.  p_impact at least doubles from 120 to 960.
    """
    runs = {n: sandsim.run_slug(rho_init=rho_init, e=e, v0=500.0, n_elements=n, record_profiles=False)
            for n in (120, 240, 480, 960)}
    peak = {n: float(ds.p_peak) for n, ds in runs.items()}
    fine = peak[960]
    assert abs(peak[240] / fine - 1.0) < tol_240
    assert abs(peak[480] / fine - 1.0) < 0.005
    assert abs(peak[480] - fine) <= abs(peak[120] - fine)
    assert float(runs[960].p_impact) > 2.0 * float(runs[120].p_impact)
    for ds in runs.values():
        assert ds.p_impact.attrs["element_size"] > 0 and ds.p_impact.attrs["time_step"] > 0
        assert float(ds.p_target_true_max) >= float(ds.p_impact)


@pytest.mark.slow
def test_fine_dense_mesh_takes_its_first_step():
    """1920 elements of the dense e = 0.9 slug at 500 m/s run: the explicit viscous limit of the impact
    (8e-15 s) is below dt_min (1e-14 s), and the implicit run honours it only down to
    kernel.transient_step_floor (before, the run stopped before its first step).

    Reference: the independent explicit loop (quality.naive_slug, which honours the viscous limit every
    step) on 240 elements, I_t/I_0 1.66393 (its 120/240/480 levels move by 5e-5 per refinement); the
    kernel measured +0.05 %; tolerance 0.1 %.
    """
    from sandsim.quality.naive_slug import run_naive_slug
    from sandsim.solver import kernel

    ds = sandsim.run_slug(rho_init=0.6, e=0.9, v0=500.0, n_elements=1920, record_profiles=False)
    reference = run_naive_slug(0.6, 0.9, 500.0, n_elements=240)["I_ratio"]
    assert float(ds.I_ratio) == pytest.approx(reference, rel=1e-3)
    floor = kernel.transient_step_floor(DEFAULT_SETTINGS.dt_min, DEFAULT_SETTINGS.cfl)
    assert float(ds.p_impact.attrs["time_step"]) >= DEFAULT_SETTINGS.cfl * floor


@pytest.mark.parametrize("v0", (100.0, 200.0))
def test_thin_front_plateau_and_pulse_at_the_defaults(v0):
    """e = 0.01 (steady front ≈ 0.004 L): the default mesh resolves it (2 elements across), so the
    trace does not rattle and p_plateau is within 10 % of Eq. C.3, t_pulse within 25 % of Eq. C.4
    (measured 0.999/1.019 at 100 m/s, 0.999/1.037 at 200 m/s)."""
    ds = sandsim.run_slug(rho_init=0.1, e=0.01, v0=v0, record_profiles=False)
    assert ds.attrs["n_elements"] > 480
    assert float(ds.front_elements) >= 2.0
    assert float(ds.p_plateau) == pytest.approx(float(ds.p_analytic), rel=0.10)
    assert float(ds.t_pulse) == pytest.approx(float(ds.t_pulse_analytic), rel=0.25)
    assert float(ds.trace_roughness) < flags.ROUGHNESS_LIMIT
    assert int(ds.quality_flag) & 1 == 0  # not rough_trace


def test_low_density_plateau_and_pulse():
    """ρ̄_init = 0.01: p_plateau and t_pulse within 10 % of Eqs. C.3-C.4 at the defaults (measured 1.000,
    1.007, a smooth trace, no flag); at 240 elements and CFL 0.25 the nodes reach the wall one at a time, the
    trace rattles and is flagged, and the impulse-based values still hold (1.006, 1.006)."""
    ds = sandsim.run_slug(rho_init=0.01, e=0.9, v0=500.0, record_profiles=False)
    assert float(ds.p_plateau) == pytest.approx(float(ds.p_analytic), rel=0.10)
    assert float(ds.t_pulse) == pytest.approx(float(ds.t_pulse_analytic), rel=0.10)
    assert flags.flag_meanings_of(int(ds.quality_flag)) == []
    coarse = sandsim.run_slug(rho_init=0.01, e=0.9, v0=500.0, n_elements=240, cfl=0.25, record_profiles=False)
    assert float(coarse.p_plateau) == pytest.approx(float(coarse.p_analytic), rel=0.10)
    assert float(coarse.t_pulse) == pytest.approx(float(coarse.t_pulse_analytic), rel=0.10)
    assert flags.flag_meanings_of(int(coarse.quality_flag)) == ["rough_trace", "plateau_unresolved"]


def test_flags_of_the_default_loose_slug(loose):
    """ρ̄ = 0.1, e = 0.9: smooth, at the CFL minimum, but η (Eq. A.5) ≈ 0.18 is not ≪ 1; the steady front
    (0.05 L) spans 24 of the 480 elements."""
    ds = loose[(0.9, 500.0)]
    assert float(ds.eta_A5) == pytest.approx(0.179, rel=0.01)
    assert flags.flag_meanings_of(int(ds.quality_flag)) == ["eta_not_small"]
    assert float(ds.steps_over_cfl_minimum) < 2.0
    assert float(ds.front_elements) == pytest.approx(24.0, rel=0.01)
    assert list(ds.quality_flag.attrs["flag_masks"]) == [1, 2, 4, 8]


def test_steady_front_width():
    """The steady front of Eqs. 3.15-3.21: 0.050 L at e = 0.9 and 0.0038 L at e = 0.01 (ρ̄_init = 0.1)."""
    from sandsim.scenes.slug import steady_front_width

    length = 8.0 / 270.0
    sand = sandsim.SAND_SECTION4.replace(rho_init=0.1)
    assert steady_front_width(sand.replace(e=0.9)) / length == pytest.approx(0.0500, rel=0.01)
    assert steady_front_width(sand.replace(e=0.01)) / length == pytest.approx(0.00385, rel=0.02)


def test_output_contract(loose):
    """The interface contract: samples, units, long names, profiles and attributes."""
    ds = loose[(0.9, 500.0)]
    pulse = ds.p_target > 0.5 * float(ds.p_plateau)
    assert int(pulse.sum()) >= 500
    assert float(ds.p_target.min()) >= 0.0
    for name in list(ds.data_vars) + list(ds.coords):
        assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
    assert ds.velocity.dims == ("snapshot", "X") and ds.rel_density.dims == ("snapshot", "X")
    assert float(ds.X.min()) > 0 and float(ds.X.max()) < ds.attrs["slug_length"]
    assert ds.sizes["snapshot"] >= 5
    assert float(ds.rel_density.max()) == pytest.approx(0.65)
    for key in ("rho_init", "e", "v0", "n_elements", "cfl", "n_steps", "wall_time_s", "sandsim_version", "kappa"):
        assert key in ds.attrs
    assert ds.attrs["n_elements"] == 480 and ds.attrs["cfl"] == 0.5  # the defaults the work-precision study chose
    assert 0.0 < float(ds.eta_A5) < 1.0
    assert "comment" in ds.eta_A5.attrs and "comment" in ds.p_analytic.attrs and "comment" in ds.shock_width.attrs


@pytest.mark.parametrize(
    "kwargs,name",
    [
        (dict(rho_init=0.7), "rho_init"),
        (dict(rho_init=0.0), "rho_init"),
        (dict(e=0.0), "e"),
        (dict(e=1.5), "e"),
        (dict(v0=-1.0), "v0"),
        (dict(v0=float("nan")), "v0"),
        (dict(diameter=0.0), "diameter"),
        (dict(kappa=-1.0), "kappa"),
        (dict(n_elements=1), "n_elements"),
        (dict(cfl=1.5), "cfl"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, name):
    """Bad inputs raise ValueError naming the parameter before any work."""
    base = dict(rho_init=0.1, e=0.9, v0=500.0)
    base.update(kwargs)
    with pytest.raises(ValueError, match=name):
        sandsim.run_slug(**base)


def test_numerical_failure_stops_with_clear_error():
    """A step that cannot be stable (dt floor above the stable step) stops with SolverError, no dataset."""
    settings = sandsim.SolverSettings(dt_min=1e-6)
    with pytest.raises(sandsim.SolverError, match="time step collapsed"):
        sandsim.run_slug(rho_init=0.1, e=0.9, v0=500.0, settings=settings)


def test_an_element_left_at_rest_on_the_target_does_not_stall_the_stop():
    """Stress-matrix corner (ρ̄ 0.01, e = 1, v0 = 3000, D × 10, CFL 1): one element stays on the wall at exactly
    ρ̄_crit with its node creeping at ~1e-8 m/s; the run must still end by the stop criterion (it hit the time
    limit after 2.4 million steps before) with the impulse booked: momentum balance to 1e-12."""
    ds = sandsim.run_slug(rho_init=0.01, e=1.0, v0=3000.0, diameter=2e-3, cfl=1.0, n_elements=120,
                          record_profiles=False)
    assert ds.attrs["n_steps"] < 10_000
    assert abs(float(ds.momentum_balance_error)) < 1e-12
    assert 1.0 <= float(ds.I_ratio) <= 2.0


def test_skipping_free_flight_changes_nothing():
    """The free-flight skip is exact: loose, non-compressing, unstressed elements have no stress to compute
    (Eq. 3.15 gives none in uniaxial expansion), so I_ratio and p_peak agree to 1e-9 with every element updated."""
    skip = sandsim.run_slug(rho_init=0.1, e=0.9, v0=500.0, record_profiles=False)
    full = sandsim.run_slug(rho_init=0.1, e=0.9, v0=500.0, record_profiles=False,
                            settings=DEFAULT_SETTINGS.replace(skip_free_flight=False))
    for name in ("I_ratio", "p_peak", "p_plateau", "t_pulse"):
        assert float(skip[name]) == pytest.approx(float(full[name]), rel=1e-9), name


def test_coarse_loose_slug_with_a_drifting_node_stops():
    """ρ̄_init 0.05, e 0.01, 115 m/s on 23 elements at CFL 0.25 (found by hypothesis): after the slug has left,
    one node keeps drifting toward the target at 0.5 mm/s (2e-7 I_0 of momentum, a bounce at most 4e-7 I_0).
    The run stops there instead of at its time limit, and I_t/I_0 is the same as a fixed-time run's to 1e-9."""
    kwargs = dict(rho_init=0.05, e=0.01, v0=115.07566709508134, n_elements=23, cfl=0.25, record_profiles=False)
    ds = sandsim.run_slug(**kwargs)
    fixed = sandsim.run_slug(**kwargs, stop="time", t_end=0.095)
    assert ds.attrs["t_end"] < 0.095
    assert float(ds.I_ratio) == pytest.approx(float(fixed.I_ratio), rel=1e-9)
