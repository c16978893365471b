r"""Granular constitutive law of Deshpande, McMeeking, Wadley & Evans (2009), §3.

All kernels work on *principal* quantities with fixed principal axes, which is
what both 1D geometries need: a radial (axial) component ``r`` and two equal
hoop (lateral) components ``t``.  Uniaxial strain (the planar slug) is the
special case ``d_t = 0``.

Sign convention: stress positive in tension, pressure positive in compression.

Regime I, the Bagnold dynamic stress (Eqs. 3.13-3.21)
    λ = 1 / ((ρ̄_max/ρ̄)^{1/3} - 1)                  (Eq. 3.8, ρ̄_max = 0.74)
    ζ = π(1 + e)/6,  f = eλ                          (Eqs. 3.11, 3.20)
    g = f λ ζ ρ D² = e λ² ζ ρ D²                     (Eq. 3.18)
    ε̇_e = sqrt(2/3 ε̇'_ij ε̇'_ij),  ε̇_m = ε̇_kk        (Eqs. 3.13, 3.14)
    ε̇_f = α ε̇_e - β ε̇_m                             (Eq. 3.15)
    σ^D_ij = g ε̇_f (2/3 α ε̇'_ij - β ε̇_e δ_ij)   if ε̇_f > 0, else 0   (Eq. 3.21)

Regime II, elastic consolidation (Eqs. 3.22-3.24)
    σ^c_ij = δ_ij κ ln(V/V_crit)   if V < V_crit,  V_crit = V0 ρ̄_init/ρ̄_crit
which is Eq. 3.23 with ε_m = ln(V/V0); ρ̄ = ρ̄_init V0/V above V_crit and
ρ̄_crit below it (Eq. 3.24); the total stress is σ^D + σ^c (Eq. 3.22).
"""

import math

import numpy as np

from .._jit import formula, inlined_callable

RHO_BAR_MAX = 0.74
"""Maximum (FCC) packing fraction of mono-sized spheres, Eq. 3.8."""


@formula
def linear_concentration(rho_bar):
    """Bagnold's linear concentration λ = D/d, Eq. 3.8 (ρ̄_max = 0.74)."""
    return 1.0 / (np.cbrt(RHO_BAR_MAX / rho_bar) - 1.0)


@inlined_callable
def linear_concentration_from_root(root):
    """λ of Eq. 3.8 from root = (ρ̄_max/ρ̄)^{1/3}, for a caller that holds that cube root: 1/(root - 1)."""
    return 1.0 / (root - 1.0)


@inlined_callable
def bagnold_g(lam, prefactor):
    """g of Eq. 3.18 with f = eλ (Eq. 3.20): g = λ² · e ζ ρ D², ``prefactor`` from :func:`bagnold_prefactor`."""
    return lam * lam * prefactor


@formula
def bagnold_prefactor(e, rho_s, diameter):
    """The part of g (Eq. 3.18) that does not depend on density: e ζ ρ D².

    With f = eλ (Eq. 3.20), g = λ² · e ζ ρ D² and ζ = π(1+e)/6 (Eq. 3.11).
    """
    zeta = math.pi * (1.0 + e) / 6.0
    return e * zeta * rho_s * diameter * diameter


@formula
def equivalent_strain_rate(d_r, d_t):
    """ε̇_e = sqrt(2/3 ε̇'_ij ε̇'_ij) (Eq. 3.13) for axisymmetric rates (d_r, d_t, d_t): 2/3 |d_r - d_t|."""
    return (2.0 / 3.0) * abs(d_r - d_t)


@formula
def bagnold_flow_rate(d_r, d_t, d_kk, alpha, beta):
    """ε̇_f = α ε̇_e - β ε̇_m (Eq. 3.15); the Bagnold stress acts only while it is positive (Eq. 3.21)."""
    return alpha * equivalent_strain_rate(d_r, d_t) - beta * d_kk


@inlined_callable
def uniaxial_bagnold_factor(alpha, beta):
    """2α/3 + β: in uniaxial compression ε̇_f = (2α/3 + β)|ε̇| (Eqs. 3.13-3.15)."""
    return 2.0 * alpha / 3.0 + beta


@inlined_callable
def bagnold_tangent(g, alpha, beta, rate):
    """Upper bound on dσ_r/dε̇_r of Eq. 3.21 at strain-rate magnitude ``rate`` [Pa s].

    Uniaxial compression gives σ_r = -(2/3) g (2α/3+β)² ε̇², whose slope is
    (4/3) g (2α/3+β)² |ε̇|; the hoop rates enter with the same bound.
    """
    k = uniaxial_bagnold_factor(alpha, beta)
    return (4.0 / 3.0) * g * k * k * rate


@formula
def bagnold_secant_viscosity(g, alpha, beta, rate):
    """Secant viscosity μ = σ_r/ε̇_r of Eq. 3.21 in uniaxial compression at ``rate`` < 0 [Pa s].

    σ_r = -(2/3) g (2α/3+β)² ε̇², so μ = (2/3) g (2α/3+β)² (-ε̇).
    """
    k = uniaxial_bagnold_factor(alpha, beta)
    return (2.0 / 3.0) * g * k * k * (-rate)


@formula
def bagnold_stress(d_r, d_t, g, alpha, beta):
    """Bagnold micro-inertial stress for axisymmetric principal strain rates.

    Eqs. 3.13-3.21.  For rates (d_r, d_t, d_t) the deviatoric rates are
    d'_r = 2/3 (d_r - d_t), d'_t = -1/3 (d_r - d_t), so ε̇_e = 2/3 |d_r - d_t|
    exactly (no square root).

    Parameters
    ----------
    d_r, d_t : float
        Radial and hoop principal strain rates [s-1].
    g : float
        Eq. 3.18, g = e λ² ζ ρ D² [kg m-1].
    alpha, beta : float
        Bagnold parameters (shear and volumetric), Eq. 3.15.

    Returns
    -------
    sig_r, sig_t : float
        Principal stresses [Pa] (tension positive; zero when ε̇_f <= 0).
    power : float
        Dissipated power per unit volume σ^D:ε̇ = g ε̇_f² ε̇_e >= 0 [W m-3].
    tangent : float
        An upper bound on dσ_r/dε̇_r [Pa s], for the viscous time-step limit.
    """
    diff = d_r - d_t
    d_e = equivalent_strain_rate(d_r, d_t)
    d_kk = d_r + 2.0 * d_t
    d_f = bagnold_flow_rate(d_r, d_t, d_kk, alpha, beta)
    if d_f <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    coef = g * d_f
    sig_m = -beta * coef * d_e
    shear = (2.0 / 3.0) * alpha * coef
    sig_r = shear * (2.0 / 3.0) * diff + sig_m
    sig_t = -shear * (1.0 / 3.0) * diff + sig_m
    power = coef * d_f * d_e
    tangent = bagnold_tangent(g, alpha, beta, abs(d_r) + 2.0 * abs(d_t))
    return sig_r, sig_t, power, tangent


@inlined_callable
def uniaxial_bagnold_stress(rate, g, alpha, beta):
    """Eq. 3.21 in uniaxial strain (ε̇_r = ``rate``, ε̇_θ = 0) in closed form, with no division.

    With ε̇_θ = 0, ε̇_e = 2/3 |ε̇|, ε̇_m = ε̇ and ε̇_f = α ε̇_e - β ε̇ (Eq. 3.15);
    while ε̇_f > 0 the stresses are those of :func:`bagnold_stress`.  Returns
    (σ_r, σ_t, μ, tangent): μ = σ_r/ε̇ the secant viscosity in compression
    (ε̇ < 0), where it is (2/3)(2α/3 + β) g ε̇_f, equal to
    :func:`bagnold_secant_viscosity`, else 0; the tangent is
    :func:`bagnold_tangent` at |ε̇|.
    """
    magnitude = abs(rate)
    d_f = alpha * (2.0 / 3.0) * magnitude - beta * rate
    if d_f <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    coef = g * d_f
    sig_m = -beta * coef * (2.0 / 3.0) * magnitude
    shear = (2.0 / 3.0) * alpha * coef
    sig_r = shear * (2.0 / 3.0) * rate + sig_m
    sig_t = -shear * (1.0 / 3.0) * rate + sig_m
    mu = (2.0 / 3.0) * uniaxial_bagnold_factor(alpha, beta) * coef if rate < 0.0 else 0.0
    return sig_r, sig_t, mu, bagnold_tangent(g, alpha, beta, magnitude)


@formula
def log_ratio(y):
    """ln(y) for a positive ratio y, cheap near y = 1.

    Uses ln y = 2 atanh(u), u = (y-1)/(y+1), with a series through u^9
    (relative error < 1e-12 for |u| < 0.08, i.e. 0.85 < y < 1.17, which covers
    ordinary consolidation strains); falls back to the library log otherwise.
    """
    u = (y - 1.0) / (y + 1.0)
    if abs(u) < LOG_SERIES_RADIUS:
        return log_ratio_series(y)
    return math.log(y)


LOG_SERIES_RADIUS = 0.08
"""|u| below which :func:`log_ratio_series` is exact to 1e-12 (relative)."""
LOG_SERIES_LOWEST_RATIO = (1.0 - LOG_SERIES_RADIUS) / (1.0 + LOG_SERIES_RADIUS)
"""The smallest y = V/V_crit for which :func:`consolidation_stress_near_critical` holds (about 0.852)."""


@inlined_callable
def log_ratio_series(y):
    """The series of :func:`log_ratio`, 2 atanh(u) through u^9, with no branch: exact to 1e-12 only where
    |u| = |y - 1|/(y + 1) < ``LOG_SERIES_RADIUS``."""
    u = (y - 1.0) / (y + 1.0)
    u2 = u * u
    return 2.0 * u * (1.0 + u2 * (1.0 / 3.0 + u2 * (0.2 + u2 * (1.0 / 7.0 + u2 * (1.0 / 9.0)))))


@formula
def consolidation_stress(volume, volume_crit, kappa):
    """Elastic consolidation stress, Eq. 3.23 (isotropic, zero shear modulus).

    σ^c = κ [ε_m - ln(ρ̄_init/ρ̄_crit)] = κ ln(V/V_crit) for V < V_crit, else 0.
    """
    return consolidation_stress_at_ratio(volume / volume_crit, kappa)


@formula
def consolidation_stress_at_ratio(volume_ratio, kappa):
    """Eq. 3.23 as a function of y = V/V_crit: κ ln y below 1, else 0 (for a caller that holds 1/V_crit)."""
    if volume_ratio >= 1.0:
        return 0.0
    return kappa * log_ratio(volume_ratio)


@inlined_callable
def consolidation_stress_near_critical(volume_ratio, kappa):
    """:func:`consolidation_stress_at_ratio` with no branch to the library log, for a vectorised loop: equal to it
    (to 1e-12) for y = V/V_crit above ``LOG_SERIES_LOWEST_RATIO``; below that, use it instead."""
    return kappa * log_ratio_series(volume_ratio) if volume_ratio < 1.0 else 0.0


@formula
def consolidation_energy(volume, volume_crit, kappa):
    """Elastic energy stored by Eq. 3.23 [J per unit mesh measure].

    W = ∫_{V_crit}^{V} κ ln(V'/V_crit) dV' = κ [V ln(V/V_crit) - V + V_crit].
    """
    if volume >= volume_crit:
        return 0.0
    return kappa * (volume * math.log(volume / volume_crit) - volume + volume_crit)


def critical_volume_ratio(rho_bar_init, rho_bar_crit):
    """V_crit/V0 = ρ̄_init/ρ̄_crit: the volume ratio at which Eq. 3.23 starts to act."""
    return rho_bar_init / rho_bar_crit


@formula
def relative_density(volume, volume0, rho_bar_init, rho_bar_crit):
    """Relative density from the volumetric strain, Eq. 3.24."""
    rho_bar = rho_bar_init * volume0 / volume
    return rho_bar if rho_bar < rho_bar_crit else rho_bar_crit


def restitution_from_damping(damping, particle_mass, normal_stiffness):
    """Coefficient of restitution e from the dashpot constant C, Eq. 3.3.

    e = exp[-π C / (2 m_p K_n - C²)^{1/2}], valid for C² < 2 m_p K_n.
    """
    damping = np.asarray(damping, dtype=float)
    disc = 2.0 * particle_mass * normal_stiffness - damping**2
    if np.any(disc <= 0.0):
        raise ValueError(
            f"damping={damping!r}: Eq. 3.3 needs C**2 < 2 m_p K_n = {2.0 * particle_mass * normal_stiffness!r}"
        )
    return np.exp(-math.pi * damping / np.sqrt(disc))


def damping_from_restitution(e, particle_mass, normal_stiffness):
    """Dashpot constant C that gives a coefficient of restitution e (Eq. 3.3 inverted).

    With L = -ln e: C = L (2 m_p K_n)^{1/2} / (π² + L²)^{1/2}.
    """
    e = np.asarray(e, dtype=float)
    if np.any((e <= 0.0) | (e > 1.0)):
        raise ValueError(f"e={e!r} must lie in (0, 1]")
    big_l = -np.log(e)
    return big_l * np.sqrt(2.0 * particle_mass * normal_stiffness) / np.sqrt(math.pi**2 + big_l**2)


def collision_time(e, particle_mass, normal_stiffness):
    """Binary collision time t_c of the spring-dashpot contact, Eq. 3.4.

    t_c = π m_p / (2 m_p K_n - C²)^{1/2} = -m_p ln(e) / C, which tends to
    infinity as e -> 0 (plastic collisions) and to π (m_p/2K_n)^{1/2} as e -> 1.
    """
    damping = damping_from_restitution(e, particle_mass, normal_stiffness)
    return math.pi * particle_mass / np.sqrt(2.0 * particle_mass * normal_stiffness - damping**2)


def grain_temperature_ratio(diameter, strain_rate_ref, rho_bar, e, fluctuation_speed, decay_fraction=0.3):
    """Validity ratio η of the Bagnold (no grain temperature) model, Eq. A.5.

    η = D (1 - c) ε̇_ref / (ρ̄^{1/3} c (1 - e²) √T0).  The model is valid for η << 1.
    The paper's slug estimate uses c = 0.3, √T0 = v0 and ε̇_ref = v0/L.
    For e = 1 collisions never cool the grains and η is infinite.
    """
    if e >= 1.0:
        return math.inf
    c = decay_fraction
    return diameter * (1.0 - c) * strain_rate_ref / (rho_bar ** (1.0 / 3.0) * c * (1.0 - e * e) * fluctuation_speed)
