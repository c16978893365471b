r"""Ideal-gas equation of state for detonation products and air, Eqs. 5.1-5.2.

    p = ρ (γ - 1) E - p_a                 (Eq. 5.1, the stress the gas exerts)
    Ė = (1 - γ) E ε̇_kk                     (Eq. 5.2, adiabatic)

The energy update uses the gas pressure *without* the -p_a offset,
dE = -(p_gas + q) dV / M, so that p_a acts as a constant external pressure
whose work p_a ΔV appears as its own term in the energy balance.
"""

import math

from .._jit import formula


@formula
def gas_pressure(density, specific_energy, gamma):
    """Gas pressure p_gas = (γ - 1) ρ E [Pa] (Eq. 5.1 before the p_a offset)."""
    return (gamma - 1.0) * density * specific_energy


@formula
def gas_sound_speed_squared(specific_energy, gamma):
    """Adiabatic sound speed squared c² = γ p/ρ = γ (γ - 1) E [m2 s-2]."""
    return gamma * (gamma - 1.0) * specific_energy


@formula
def gas_energy_update(energy, pressure_old, q, volume_old, volume_new, mass, gamma):
    """Time-centred adiabatic energy update (Eq. 5.2 in the form dE = -(p + q) dV/M).

    p is taken at mid-step, (p_old + p_new)/2, and p_new = (γ-1) M/V_new E_new is
    linear in E_new, so the update is explicit:
        E_new = [E - (p_old/2 + q) ΔV/M] / [1 + (γ - 1) ΔV / (2 V_new)].
    This is exact for ideal-gas energy bookkeeping and needs no iteration.
    Returns the new specific energy (possibly negative: callers must check).
    """
    dv = volume_new - volume_old
    numerator = energy - (0.5 * pressure_old + q) * dv / mass
    return numerator / (1.0 + 0.5 * (gamma - 1.0) * dv / volume_new)


@formula
def gas_energy_from_work(energy, pressure, q, work_volume, mass):
    """Eq. 5.2 as the work the gas's stress did on its nodes: E_new = E - (p + q) ΔV_w / M.

    ``work_volume`` ΔV_w is the volume change through which the pressure p and
    the artificial viscosity q of the force evaluation moved the nodes in one
    momentum update, so the kinetic energy the nodes gained is exactly what the
    gas lost (total energy conserved to round-off).  Returns the new specific
    energy (possibly negative: callers must check).
    """
    return energy - (pressure + q) * work_volume / mass


def gas_specific_energy(pressure, density, gamma):
    """Specific energy of a gas at ``pressure`` and ``density``, E = p / ((γ - 1) ρ) (Eq. 5.1 inverted)."""
    return pressure / ((gamma - 1.0) * density)


def brode_pressure(density, specific_energy, gamma):
    """Initial pressure of a Brode (1955) pressurised sphere, (γ - 1) ρ E [Pa]."""
    return gas_pressure(density, specific_energy, gamma)


def ambient_sound_speed(density, specific_energy, gamma):
    """Sound speed of a gas at rest, sqrt(γ (γ-1) E) [m s-1]."""
    return math.sqrt(gas_sound_speed_squared(specific_energy, gamma))
