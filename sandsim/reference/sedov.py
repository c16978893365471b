"""Exact self-similar solution of the Sedov-Taylor point blast (spherical, uniform cold gas).

    L. I. Sedov, *Similarity and Dimensional Methods in Mechanics*, Academic
    Press (1959), ch. IV; J. R. Kamm and F. X. Timmes, "On efficient
    generation of numerically robust Sedov solutions", LA-UR-07-2849 (2007),
    which tabulates the standard case used in the tests.

An energy E0 released at the centre of an ideal gas (ratio of specific
heats γ) of uniform density ρ0 and zero pressure drives a strong shock of
radius

    R(t) = ξ0 (E0 t² / ρ0)^{1/5},   Ṙ = (2/5) R / t.

Behind it the flow is self-similar in ξ = r / R(t):

    u = Ṙ U(ξ),   ρ = ρ0 G(ξ),   p = ρ0 Ṙ² P(ξ).

Mass, momentum and entropy conservation in spherical symmetry,
∂ρ/∂t + ∂(ρu)/∂r + 2ρu/r = 0, ∂u/∂t + u ∂u/∂r + ∂p/∂r / ρ = 0 and
(∂/∂t + u ∂/∂r)(p ρ^{-γ}) = 0, become three ordinary differential
equations (λ = R R̈ / Ṙ² = -3/2):

    (U - ξ) G' + G U' = -2 G U / ξ,
    (U - ξ) U' + P' / G = -λ U,
    (U - ξ) (P'/P - γ G'/G) = -2 λ,

integrated here (fourth-order Runge-Kutta in ln ξ) from the strong-shock
Rankine-Hugoniot state at ξ = 1,

    G = (γ+1)/(γ-1),   U = 2/(γ+1),   P = 2/(γ+1),

towards the centre.  The energy integral fixes ξ0:

    E0 = 4π ρ0 Ṙ² R³ J,   J = ∫_0^1 ξ² (G U²/2 + P/(γ-1)) dξ,
    so  ξ0 = (4π (2/5)² J)^{-1/5}   (γ = 1.4: ξ0 = 1.1527).

At a fixed station r the pressure is largest when the shock passes, so the
peak overpressure and the arrival time there are

    t_a(r) = (r/ξ0)^{5/2} (ρ0/E0)^{1/2},   p_peak(r) = 2 ρ0 Ṙ(t_a)² / (γ+1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

__all__ = ["SedovProfile", "SedovSolution", "sedov_profile", "sedov_exact", "sedov_xi0", "sedov_station"]

ALPHA = 0.4
"""R ∝ t^α with α = 2/5 (spherical, uniform density)."""
LAMBDA = (ALPHA - 1.0) / ALPHA
"""R R̈ / Ṙ² = (α - 1)/α = -3/2."""


@dataclass(frozen=True)
class SedovProfile:
    """The dimensionless self-similar profile of one γ, from the shock (ξ = 1) inward.

    xi, G, U, P : numpy.ndarray (ξ decreasing from 1); energy_integral : J; xi0 : ξ0
    """

    gamma: float
    xi: np.ndarray
    G: np.ndarray
    U: np.ndarray
    P: np.ndarray
    energy_integral: float
    xi0: float


@dataclass(frozen=True)
class SedovSolution:
    """The exact Sedov-Taylor solution sampled at radii r at time t."""

    r: np.ndarray
    t: float
    shock_radius: float
    shock_speed: float
    density: np.ndarray
    velocity: np.ndarray
    pressure: np.ndarray


def _rates(xi, y, gamma):
    """dy/dξ for y = (G, U, P): the three ODEs above solved as a 3x3 linear system (Cramer's rule)."""
    G, U, P = y
    w = U - xi
    # rows: continuity, momentum, entropy; unknowns (G', U', P')
    a = np.array([[w, G, 0.0],
                  [0.0, w, 1.0 / G],
                  [-gamma * w / G, 0.0, w / P]])
    b = np.array([-2.0 * G * U / xi, -LAMBDA * U, -2.0 * LAMBDA])
    return np.linalg.solve(a, b)


@lru_cache(maxsize=8)
def _profile(gamma, xi_min, n_steps):
    s_grid = np.linspace(0.0, math.log(xi_min), n_steps + 1)  # s = ln ξ
    h = s_grid[1] - s_grid[0]
    y = np.array([(gamma + 1.0) / (gamma - 1.0), 2.0 / (gamma + 1.0), 2.0 / (gamma + 1.0)])
    out = np.empty((n_steps + 1, 3))
    out[0] = y

    def f(s, yy):
        xi = math.exp(s)
        return xi * _rates(xi, yy, gamma)

    for i in range(n_steps):
        s = s_grid[i]
        k1 = f(s, y)
        k2 = f(s + 0.5 * h, y + 0.5 * h * k1)
        k3 = f(s + 0.5 * h, y + 0.5 * h * k2)
        k4 = f(s + h, y + h * k3)
        y = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[i + 1] = y
    xi = np.exp(s_grid)
    G, U, P = out.T
    integrand = xi**2 * (0.5 * G * U**2 + P / (gamma - 1.0))
    # trapezoid in ξ (ξ decreasing); the part below xi_min is below xi_min³ of the total
    energy_integral = float(-np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(xi)))
    xi0 = (4.0 * math.pi * ALPHA**2 * energy_integral) ** -0.2
    return SedovProfile(gamma=gamma, xi=xi, G=G, U=U, P=P, energy_integral=energy_integral, xi0=xi0)


def sedov_profile(gamma=1.4, xi_min=1e-3, n_steps=10000):
    """The self-similar profile G, U, P(ξ) and ξ0 for ``gamma`` (cached)."""
    if not gamma > 1.0:
        raise ValueError(f"gamma={gamma!r} must be > 1")
    return _profile(float(gamma), float(xi_min), int(n_steps))


def sedov_xi0(gamma=1.4):
    """ξ0 of R = ξ0 (E0 t²/ρ0)^{1/5} (spherical; γ = 1.4: 1.1527)."""
    return sedov_profile(gamma).xi0


def sedov_exact(r, t, energy=1.0, rho0=1.0, gamma=1.4):
    """The exact solution at radii ``r`` and time ``t`` > 0: density, velocity, pressure (ambient p = 0)."""
    if not t > 0.0:
        raise ValueError(f"t={t!r} must be > 0")
    prof = sedov_profile(gamma)
    r = np.asarray(r, dtype=float)
    shock_radius = prof.xi0 * (energy * t * t / rho0) ** 0.2
    shock_speed = ALPHA * shock_radius / t
    xi = r / shock_radius
    inside = xi < 1.0
    # np.interp needs increasing abscissae: the profile runs from ξ = 1 inward
    xs = prof.xi[::-1]
    G = np.where(inside, np.interp(xi, xs, prof.G[::-1]), 1.0)
    U = np.where(inside, np.interp(xi, xs, prof.U[::-1]), 0.0)
    P = np.where(inside, np.interp(xi, xs, prof.P[::-1]), 0.0)
    return SedovSolution(r=r, t=float(t), shock_radius=shock_radius, shock_speed=shock_speed, density=rho0 * G,
                         velocity=shock_speed * U, pressure=rho0 * shock_speed**2 * P)


def sedov_station(r, energy=1.0, rho0=1.0, gamma=1.4):
    """At stations r: (arrival time of the shock, peak overpressure 2 ρ0 Ṙ²/(γ+1) there)."""
    xi0 = sedov_xi0(gamma)
    r = np.asarray(r, dtype=float)
    t_a = (r / xi0) ** 2.5 * math.sqrt(rho0 / energy)
    speed = ALPHA * r / t_a
    return t_a, 2.0 * rho0 * speed**2 / (gamma + 1.0)
