"""Visco-plastic Drucker--Prager consolidation law (Deshpande et al. 2009, Appendix B1).

This module implements the consolidation stress sigma^c of Section 3.2,
Eq. (3.22), by the rate-dependent, associated-flow Drucker--Prager model of
Appendix B1, Eqs. (B.1)--(B.5):

* (B.1)  additive split of the strain rate, eps_dot = eps_dot^e + eps_dot^p;
* (B.2)  isotropic linear (hypo-)elasticity with Young's modulus ``E`` and
  Poisson's ratio ``nu``, i.e. bulk modulus K = E/(3(1-2 nu)) and shear
  modulus G = E/(2(1+nu));
* (B.3)  flow potential Phi = eps_dot0 sigma0/(m+1) (sigma_hat/sigma0)^(m+1);
* (B.4)  effective stress sigma_hat = (sigma_e + I sigma_m)/(1 - I/3) when
  sigma_e > -I sigma_m, and 0 otherwise (``friction`` is the constant I);
* (B.5)  associated flow, eps_dot^p = dPhi/dsigma
  = eps_dot0 (sigma_hat/sigma0)^m  n,   n = d sigma_hat / d sigma
  = [(3/2) S/sigma_e + (I/3) delta] / (1 - I/3).

Geometry and conventions
------------------------
The 1D solver only needs states with fixed principal axes (planar uniaxial
strain and spherical symmetry), so the stress is axisymmetric,
``(sig_r, sig_t, sig_t)``, and the strain rate is ``(d_r, d_t, d_t)`` (planar:
``d_t = 0``).  Stress is positive in TENSION (sigma_m < 0 in compression).
Contractions are the full 3-D ones: sigma:eps = sig_r eps_r + 2 sig_t eps_t.
For this stress state sigma_e = |sig_r - sig_t| and
sigma_m = (sig_r + 2 sig_t)/3.  With tension positive, sigma0 is the uniaxial
compressive yield strength: sigma = diag(-sigma0, 0, 0) gives sigma_hat = sigma0.

Time integration
----------------
``dp_update`` performs one step with a fixed strain increment
(d_r dt, d_t dt): an elastic predictor (B.2) followed by a fully implicit
(backward-Euler, closest-point) visco-plastic corrector.  Because the flow
direction n is evaluated at the end-of-step stress and the deviatoric part of
n is co-linear with the trial deviator ("radial return"), sigma_e and sigma_m
move linearly in the plastic multiplier increment dlam:

    sigma_e   = sigma_e^tr - 3 G dlam / (1 - I/3)
    sigma_m   = sigma_m^tr - K I dlam / (1 - I/3)
    sigma_hat = sigma_hat^tr - H dlam,    H = (3 G + K I^2) / (1 - I/3)^2

and the scalar consistency equation of (B.5),

    dlam = eps_dot0 dt (sigma_hat(dlam) / sigma0)^m ,

is solved with s = sigma_hat/sigma0 in the dimensionless form
a s^m + s = s^tr (a = eps_dot0 dt H / sigma0) by a monotone Newton iteration in
log space (the residual ln(a s^m + s) - ln s^tr is convex and increasing in
ln s, so Newton started from s = s^tr converges monotonically, for any m >= 1
and any dt).  For m -> infinity this reduces to the rate-independent
Drucker--Prager return sigma_hat = sigma0; for dt -> infinity it relaxes to
sigma_hat -> 0.

Apex: in tension (I > 0) the cone return can overshoot the apex
(sigma_e < 0).  The subdifferential of sigma_hat at the apex then admits a
deviatoric plastic strain that absorbs the whole trial deviator, so the
deviator is set to zero and the same scalar equation is solved on the
hydrostatic axis with sigma_hat = I sigma_m/(1 - I/3) and
H_apex = K I^2/(1 - I/3)^2.  When sigma_hat^tr <= 0 (B.4 "otherwise" branch)
there is no flow.

Plastic work per unit volume is sigma_{n+1} : d eps^p = dlam sigma_hat_{n+1}
(sigma_hat is homogeneous of degree one), which is >= 0.

All kernels are compiled as the solver's time loops compile what they call
(:data:`sandsim._jit.formula`), with scalar float arguments and no fastmath;
``check_dp_parameters`` is the Python-level validator.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import formula

__all__ = [
    "dp_update",
    "dp_effective_stress",
    "dp_stored_energy",
    "dp_wave_speed_modulus",
    "check_dp_parameters",
]


# ---------------------------------------------------------------------------
# scalar helpers
# ---------------------------------------------------------------------------
@formula
def _dp_solve_ratio(s_tr, log_a, m):
    """Solve ``a s**m + s = s_tr`` for ``s`` in ``(0, s_tr]`` (``s_tr > 0``, ``m >= 1``).

    This is the backward-Euler consistency equation of Eq. (B.5) written with
    s = sigma_hat/sigma0 and a = eps_dot0 dt H/sigma0 (``log_a = ln a``).

    The residual h(x) = ln(a e^{m x} + e^x) - ln s_tr, x = ln s, is a
    log-sum-exp of affine functions (convex) with slope in [1, m]
    (increasing); Newton from x0 = ln s_tr (where h >= 0) therefore decreases
    monotonically onto the root without overshoot.  No quantity overflows:
    a s^m <= s_tr at every iterate.

    Returns ``(s, q)`` with ``q = s_tr - s = a s**m`` evaluated from whichever
    side is free of cancellation.
    """
    ln_str = np.log(s_tr)
    x = ln_str
    for _ in range(200):
        u = log_a + m * x
        if u >= x:
            t = np.exp(x - u)
            h = u + np.log1p(t) - ln_str
            w = 1.0 / (1.0 + t)
        else:
            t = np.exp(u - x)
            h = x + np.log1p(t) - ln_str
            w = t / (1.0 + t)
        if not (h > 0.0):
            break
        dx = h / (m * w + (1.0 - w))
        x -= dx
        if dx <= 1.0e-15 * (1.0 + abs(x)):
            break
    s = np.exp(x)
    u = log_a + m * x
    if u < x:
        q = np.exp(u)
    else:
        q = s_tr - s
    if q < 0.0:
        q = 0.0
    return s, q


@formula
def dp_effective_stress(sig_r, sig_t, friction):
    """Drucker--Prager effective stress sigma_hat, Eq. (B.4).

    sigma_hat = (sigma_e + I sigma_m)/(1 - I/3) if sigma_e > -I sigma_m, else 0,
    with sigma_e = |sig_r - sig_t|, sigma_m = (sig_r + 2 sig_t)/3 for the
    axisymmetric stress (sig_r, sig_t, sig_t), tension positive, I = ``friction``.
    """
    se = abs(sig_r - sig_t)
    sm = (sig_r + 2.0 * sig_t) / 3.0
    num = se + friction * sm
    if num > 0.0:
        return num / (1.0 - friction / 3.0)
    return 0.0


@formula
def dp_stored_energy(sig_r, sig_t, E, nu):
    """Elastic strain energy per unit volume of the isotropic law, Eq. (B.2).

    U = sigma : C^{-1} : sigma / 2 = sigma_m^2/(2K) + sigma_e^2/(6G) for the
    axisymmetric stress (sig_r, sig_t, sig_t).
    """
    K = E / (3.0 * (1.0 - 2.0 * nu))
    G = E / (2.0 * (1.0 + nu))
    sm = (sig_r + 2.0 * sig_t) / 3.0
    se = sig_r - sig_t
    return 0.5 * sm * sm / K + se * se / (6.0 * G)


@formula
def dp_wave_speed_modulus(E, nu):
    """Constrained (P-wave) modulus K + 4G/3 = E(1-nu)/((1+nu)(1-2nu)) of Eq. (B.2).

    The elastic-plastic tangent never exceeds it, so c = sqrt((K + 4G/3)/rho)
    bounds the wave speed for the stable explicit time step.
    """
    return E * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu))


# ---------------------------------------------------------------------------
# stress update
# ---------------------------------------------------------------------------
@formula
def dp_update(d_r, d_t, dt, sig_r, sig_t, E, nu, sigma0, friction, eps_dot0, m_exp):
    """One time step of the visco-plastic Drucker--Prager law, Eqs. (B.1)--(B.5).

    Parameters
    ----------
    d_r, d_t : float
        Radial and hoop strain rates (1/s) for the step (planar: ``d_t = 0``).
    dt : float
        Time step (s); the strain increment is (d_r dt, d_t dt, d_t dt).
    sig_r, sig_t : float
        Consolidation stress at the start of the step (Pa, tension positive).
    E, nu : float
        Young's modulus and Poisson's ratio, Eq. (B.2).
    sigma0 : float
        Uniaxial compressive yield strength sigma_o, Eqs. (B.3)-(B.4).
    friction : float
        Friction constant I of Eq. (B.4), 0 <= I < 3.
    eps_dot0 : float
        Reference strain rate eps_dot_o of Eq. (B.3).
    m_exp : float
        Rate-sensitivity exponent m of Eq. (B.3), m >= 1 (large m:
        rate-independent limit).

    Returns
    -------
    (sig_r_new, sig_t_new, plastic_work_per_volume)
        End-of-step stress and the plastic work sigma_{n+1}:d eps^p >= 0 done in
        the step (J/m^3).

    Elastic predictor (B.1)-(B.2), then a backward-Euler corrector in the
    plastic multiplier for (B.3)-(B.5) (see module docstring): unconditionally
    stable for any dt and any m, including the apex return in tension and the
    sigma_hat = 0 (no-flow) branch of (B.4).
    """
    K = E / (3.0 * (1.0 - 2.0 * nu))
    G = E / (2.0 * (1.0 + nu))
    lam = K - 2.0 * G / 3.0
    I = friction
    c = 1.0 - I / 3.0

    # --- elastic predictor, Eq. (B.2) ---
    de_r = d_r * dt
    de_t = d_t * dt
    tr = de_r + 2.0 * de_t
    sr = sig_r + lam * tr + 2.0 * G * de_r
    st = sig_t + lam * tr + 2.0 * G * de_t

    sm = (sr + 2.0 * st) / 3.0
    D = sr - st
    se = abs(D)
    shat = (se + I * sm) / c  # Eq. (B.4); <= 0 means the "otherwise" branch
    if not (shat > 0.0) or not (dt > 0.0):
        return sr, st, 0.0

    # --- cone return: sigma_hat = sigma_hat_tr - H dlam ---
    H = (3.0 * G + K * I * I) / (c * c)
    log_a = np.log(eps_dot0) + np.log(dt) + np.log(H) - np.log(sigma0)
    s, q = _dp_solve_ratio(shat / sigma0, log_a, m_exp)
    dlam = sigma0 * q / H
    se_new = se - 3.0 * G * dlam / c

    if se_new >= 0.0 or not (I > 0.0):
        # regular cone return (for I = 0 sigma_e stays > 0 up to round-off)
        if se_new < 0.0:
            se_new = 0.0
        sm_new = sm - K * I * dlam / c
        if se > 0.0:
            D_new = D * (se_new / se)
        else:
            D_new = 0.0
    else:
        # apex return: deviator fully relaxed, flow along the hydrostatic axis
        D_new = 0.0
        shat_a = I * sm / c
        Ha = K * I * I / (c * c)
        # (Ha underflows only for I < ~1e-150: the volumetric correction
        #  K I dlam / c is then below round-off and is skipped)
        if shat_a > 0.0 and Ha > 0.0:
            log_aa = np.log(eps_dot0) + np.log(dt) + np.log(Ha) - np.log(sigma0)
            s, q = _dp_solve_ratio(shat_a / sigma0, log_aa, m_exp)
            dlam = sigma0 * q / Ha
        else:
            dlam = 0.0
        sm_new = sm - K * I * dlam / c

    shat_new = (abs(D_new) + I * sm_new) / c
    work = dlam * shat_new
    if not (work > 0.0):
        work = 0.0
    sig_r_new = sm_new + 2.0 * D_new / 3.0
    sig_t_new = sm_new - D_new / 3.0
    return sig_r_new, sig_t_new, work


# ---------------------------------------------------------------------------
# parameter validation (Python level)
# ---------------------------------------------------------------------------
def _as_finite(name, value):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"Drucker-Prager parameter {name}={value!r} is not a real number"
        ) from None
    if not math.isfinite(v):
        raise ValueError(f"Drucker-Prager parameter {name}={value!r} must be finite")
    return v


def check_dp_parameters(E, nu, sigma0, friction, eps_dot0, m_exp):
    """Validate the Appendix B1 parameters; raise ``ValueError`` naming the offender.

    Valid ranges (all finite): E > 0; -1 < nu < 0.5 (K, G > 0 in Eq. B.2);
    sigma0 > 0; 0 <= friction < 3 (so that 1 - I/3 > 0 in Eq. B.4);
    eps_dot0 > 0; m_exp >= 1 (Eq. B.3).
    """
    E = _as_finite("E", E)
    nu = _as_finite("nu", nu)
    sigma0 = _as_finite("sigma0", sigma0)
    friction = _as_finite("friction", friction)
    eps_dot0 = _as_finite("eps_dot0", eps_dot0)
    m_exp = _as_finite("m_exp", m_exp)
    if not E > 0.0:
        raise ValueError(f"Drucker-Prager parameter E={E!r} invalid: need E > 0")
    if not (-1.0 < nu < 0.5):
        raise ValueError(
            f"Drucker-Prager parameter nu={nu!r} invalid: need -1 < nu < 0.5"
        )
    if not sigma0 > 0.0:
        raise ValueError(
            f"Drucker-Prager parameter sigma0={sigma0!r} invalid: need sigma0 > 0"
        )
    if not (0.0 <= friction < 3.0):
        raise ValueError(
            f"Drucker-Prager parameter friction={friction!r} invalid: need "
            "0 <= friction < 3 (so that 1 - friction/3 > 0 in Eq. B.4)"
        )
    if not eps_dot0 > 0.0:
        raise ValueError(
            f"Drucker-Prager parameter eps_dot0={eps_dot0!r} invalid: need eps_dot0 > 0"
        )
    if not m_exp >= 1.0:
        raise ValueError(
            f"Drucker-Prager parameter m_exp={m_exp!r} invalid: need m_exp >= 1"
        )
