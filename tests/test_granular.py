"""Constitutive kernels of §3 against closed forms derived by hand from the paper's equations."""

import math

import numpy as np
import pytest

from sandsim.materials import granular as G


def test_linear_concentration_eq_3_8():
    """Eq. 3.8: λ = 1/((0.74/ρ̄)^{1/3} - 1); λ(0.1) = 1.0535, λ → ∞ as ρ̄ → 0.74."""
    assert G.linear_concentration(0.1) == pytest.approx(1.0 / (7.4 ** (1 / 3) - 1.0), rel=1e-14)
    assert G.linear_concentration(0.1) == pytest.approx(1.0535, rel=1e-3)
    assert G.linear_concentration(0.7399) > 1e3


def test_bagnold_uniaxial_closed_form():
    """Uniaxial compression (Eq. 3.21): σ_11 = -(2/3) g (2α/3+β)² ε̇², σ_22 = -g ε̇² (2α/3+β)(β - 2α/9)...

    derived from ε̇_e = 2|ε̇|/3, ε̇_f = (2α/3 + β)|ε̇|; zero stress in extension (ε̇_f < 0).
    """
    g, a, b, rate = 0.37, 0.1, 0.3, -1.7e4
    s_r, s_t, power, _ = G.bagnold_stress(rate, 0.0, g, a, b)
    k = 2 * a / 3 + b
    assert s_r == pytest.approx(-(2.0 / 3.0) * g * k * k * rate**2, rel=1e-12)
    d_f = k * abs(rate)
    d_e = 2 * abs(rate) / 3
    assert s_t == pytest.approx(g * d_f * ((2 / 3) * a * (-rate / 3) - b * d_e), rel=1e-12)
    # dissipation σ:ε̇ = g ε̇_f² ε̇_e
    assert power == pytest.approx(s_r * rate, rel=1e-12)
    assert G.bagnold_stress(-rate, 0.0, g, a, b)[:3] == (0.0, 0.0, 0.0)


def test_bagnold_general_state_matches_tensor_form():
    """Axisymmetric shortcut equals the full tensor Eq. 3.19 for a random rate."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        d_r, d_t = rng.normal(size=2) * 1e3
        g, a, b = 0.2, 0.1, 0.3
        d = np.diag([d_r, d_t, d_t])
        dev = d - np.trace(d) / 3 * np.eye(3)
        d_e = math.sqrt(2 / 3 * np.sum(dev * dev))
        d_f = a * d_e - b * np.trace(d)
        ref = (2 / 3 * a * g * d_f * dev - b * g * d_e * d_f * np.eye(3)) if d_f > 0 else np.zeros((3, 3))
        s_r, s_t, power, _ = G.bagnold_stress(d_r, d_t, g, a, b)
        assert s_r == pytest.approx(ref[0, 0], rel=1e-10, abs=1e-9)
        assert s_t == pytest.approx(ref[1, 1], rel=1e-10, abs=1e-9)
        assert power >= 0.0


def test_consolidation_eq_3_23_and_energy():
    """Eq. 3.23 with ε_m = ln(V/V0); the stored energy is its integral (checked by quadrature)."""
    vc = 0.8
    assert G.consolidation_stress(0.9, vc, 1.7e9) == 0.0
    assert G.consolidation_stress(0.75, vc, 1.7e9) == pytest.approx(1.7e9 * math.log(0.75 / 0.8), rel=1e-12)
    vs = np.linspace(0.7, vc, 20001)
    sig = np.array([G.consolidation_stress(v, vc, 1.0) for v in vs])
    quad = -np.trapezoid(sig, vs)  # work done compressing from V_crit to 0.7
    assert G.consolidation_energy(0.7, vc, 1.0) == pytest.approx(quad, rel=1e-6)
    assert G.log_ratio(1.05) == pytest.approx(math.log(1.05), rel=1e-13)
    assert G.log_ratio(0.5) == pytest.approx(math.log(0.5), rel=1e-14)


def test_relative_density_eq_3_24():
    """Eq. 3.24: ρ̄ = ρ̄_init V0/V above V_crit, ρ̄_crit below."""
    assert G.relative_density(0.5, 1.0, 0.1, 0.65) == pytest.approx(0.2)
    assert G.relative_density(0.1, 1.0, 0.1, 0.65) == 0.65


def test_restitution_and_collision_time_eqs_3_3_3_4():
    """Eq. 3.3 inverted and re-applied returns e; Eq. 3.4's two forms agree; t_c → ∞ as e → 0."""
    mp, kn = 1.1e-8, 2.0e5
    for e in (0.01, 0.5, 0.9, 0.999):
        c = G.damping_from_restitution(e, mp, kn)
        assert G.restitution_from_damping(c, mp, kn) == pytest.approx(e, rel=1e-12)
        assert G.collision_time(e, mp, kn) == pytest.approx(-mp * math.log(e) / c, rel=1e-10)
    assert G.collision_time(1e-6, mp, kn) > 3 * G.collision_time(0.9, mp, kn)
    with pytest.raises(ValueError, match="e="):
        G.damping_from_restitution(0.0, mp, kn)


def test_grain_temperature_ratio_against_ode_eq_a3():
    """Eq. A.5 against the exact solution of the cooling law Eq. A.3.

    A.3 gives d√T/dt = -(1-e²) T/(4ℓ), so √T falls to c√T0 after
    t = 4ℓ(1-c)/(c(1-e²)√T0) with ℓ = D/ρ̄^{1/3}.  The paper's Eq. A.4 keeps
    this form without the factor 4 (an order-of-magnitude estimate), so
    η = ε̇_ref t_exact / 4.  The paper's slug value is η = 0.02 for L = 0.1 m.
    """
    d, rho_bar, e, c, y0 = 200e-6, 0.1, 0.9, 0.3, 500.0
    ell = d / rho_bar ** (1 / 3)
    # integrate d(√T)/dt numerically (RK4) until √T = c √T0
    y, t, h = y0, 0.0, 1e-9

    def rate(yy):
        return -(1 - e * e) * yy * yy / (4 * ell)

    while y > c * y0:
        k1 = rate(y)
        k2 = rate(y + 0.5 * h * k1)
        k3 = rate(y + 0.5 * h * k2)
        k4 = rate(y + h * k3)
        y_new = y + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        if y_new <= c * y0:
            t += h * (y - c * y0) / (y - y_new)
            break
        y, t = y_new, t + h
    strain_rate = 1e4
    eta = G.grain_temperature_ratio(d, strain_rate, rho_bar, e, y0, decay_fraction=c)
    assert eta == pytest.approx(t * strain_rate / 4.0, rel=1e-5)
