"""Appendix C1 of Deshpande et al. (2009): the analytic slug-impact model.

The sand carries no stress when loose and locks up rigidly at ρ̄_crit.  A
densification shock runs from the target into the slug at c_p = v0/ε_D,
ε_D = 1 - ρ̄_init/ρ̄_crit (Eq. C.2), so the target sees a rectangular pulse

    p_t = ρ ρ̄_init v0² / (1 - ρ̄_init/ρ̄_crit)                  (Eq. C.3)
    t_pulse = m (1 - ρ̄_init/ρ̄_crit) / (v0 ρ ρ̄_init)            (Eq. C.4)

and the impact is perfectly plastic, I_t = I_0 = m v0.  Accurate only for
ρ̄_init << ρ̄_crit (the paper's Fig. 9a shows it failing for dense sand).
"""

from ..input_checks import check_positive, check_range


def _checked(rho_s, rho_init, rho_crit, v0):
    check_positive("rho_solid", rho_s)
    check_range("rho_crit", rho_crit, 0.0, 0.74, high_open=True)
    check_range("rho_init", rho_init, 0.0, rho_crit, high_open=True)
    check_positive("v0", v0)


def densification_strain(rho_init, rho_crit):
    """Lock-up strain ε_D = 1 - ρ̄_init/ρ̄_crit (Fig. C1a)."""
    return 1.0 - rho_init / rho_crit


def shock_speed(v0, rho_init, rho_crit):
    """Densification-front speed c_p = v0/ε_D relative to the target (Eq. C.2)."""
    return v0 / densification_strain(rho_init, rho_crit)


def target_pressure(rho_s, rho_init, rho_crit, v0):
    """Plateau pressure on the target p_t [Pa] (Eq. C.3)."""
    _checked(rho_s, rho_init, rho_crit, v0)
    return rho_s * rho_init * v0**2 / densification_strain(rho_init, rho_crit)


def pulse_duration(mass_per_area, rho_s, rho_init, rho_crit, v0):
    """Duration of the rectangular pulse t_pulse [s] (Eq. C.4)."""
    _checked(rho_s, rho_init, rho_crit, v0)
    check_positive("mass_per_area", mass_per_area)
    return mass_per_area * densification_strain(rho_init, rho_crit) / (v0 * rho_s * rho_init)


def transmitted_impulse(mass_per_area, v0):
    """Transmitted impulse I_t = I_0 = m v0 [Pa s] (perfectly plastic impact)."""
    check_positive("mass_per_area", mass_per_area)
    check_positive("v0", v0)
    return mass_per_area * v0
