"""§4 scene: a 1D sand slug hitting a rigid, stationary target (Figs. 4-9, App. C), or a movable one.

The slug (mass per area m, length L = m/ρ_s, smeared density ρ_s = ρ ρ̄_init
for dry sand) moves at a uniform v0 toward a rigid wall at x = 0.  Uniaxial
strain and no artificial viscosity, as in the paper.  The default mesh (480
elements, CFL 0.5) is from the work-precision study (``snakemake
work_precision``): every trusted quantity of interest within 5e-5; the paper's 120
elements (``PAPER_N_ELEMENTS``, CFL 0.5) resolve I_ratio, p_plateau and t_pulse
to 0.1 %.  Where the steady densification front is thinner than
``FRONT_ELEMENTS`` elements (e → 0), the default mesh is refined until it is
not (:func:`default_n_elements`).

Peaks.  ``p_impact`` is the impact spike, the wall's true (step-mean) peak
during the impact transient: it grows without bound under refinement and is
not a load.  ``p_peak`` is the largest output-interval average after the first
``IMPACT_SETTLE_FRACTION`` of the contact; it converges.  ``p_plateau`` and
``t_pulse`` are impulse-based (:func:`_plateau_and_pulse`), so gaps between
node arrivals do not bias them; ``quality_flag`` (:mod:`sandsim.scenes.flags`)
says when the trace rattles or η of Eq. A.5 is not small.
The run ends when the slug has left the target for good (no element is
consolidated and no momentum, beyond round-off, moves toward the target, so no
force can act again), or, for slow impacts, when it has come to rest on the
target (kinetic + stored energy below 1e-8 of the initial kinetic energy).

Target pressure.  The wall contact is kinematic: the impulse a node receives
when stopped is booked in the output bin of that step, so ``p_target`` is the
contact impulse per output interval (no one-step spikes).  The first node
carries the momentum of half an element; in the continuum that momentum is
delivered while the front crosses the first element, so its impulse is spread
over half the time until the second node is stopped.  ∫ p_target dt equals
the total wall impulse exactly.

Targets.  ``target=`` replaces the wall by a free plate, a plate on a spring
and dashpot or a sandwich plate (:mod:`sandsim.structures.targets`), moved by
the kernel with the contact impulse (``kernel._apply_target_contact``); the
struck face starts at rest at the slug's front.  The dataset then adds
``I_struct`` (the structure's momentum plus its support's impulse: equal to
``I_t`` to round-off), the face velocities, crush, reaction and displacement
per output interval and the final state.  The largest step is 1/100 of the
larger of the pulse estimate and the target's response time (a quarter period
of the support, a bound on the crushing time), and at most 1/100 of the
support's period without the sand (the spring is explicit), so the target's
own motion is resolved and stable after the sand has left.
"""

import inspect
import math

import numpy as np
import xarray as xr

from .._version import __version__
from ..input_checks import check_bool, check_choice, check_instance, check_int, check_number, check_positive
from ..input_checks import check_viscosity as _check_viscosity
from ..io import provenance_attrs
from ..materials.granular import (
    bagnold_g,
    bagnold_prefactor,
    bagnold_stress,
    grain_temperature_ratio,
    linear_concentration,
    uniaxial_bagnold_factor,
)
from ..materials.presets import SAND_SECTION4, SandParameters
from ..reference import appendix_c
from ..solver import kernel as K
from ..solver.integrate import (
    Problem,
    Recorder,
    SolverSettings,
    check_budget,
    check_memory,
    dissipated_energy,
    no_gauges,
    recorder_bytes,
    run,
    stored_energy,
)
from ..solver.mesh import NO_VISCOSITY, Body, build_mesh, mesh_bytes
from ..structures.targets import RigidTarget, check_target
from . import flags

DEFAULT_MASS_PER_AREA = 8.0
DEFAULT_TARGET = RigidTarget()
"""The paper's rigid, stationary wall."""
PAPER_N_ELEMENTS = 120
"""The paper's slug mesh (§4), with the solver's generic CFL 0.5."""
DEFAULT_N_ELEMENTS = 480
DEFAULT_CFL = 0.5
"""Library defaults from the work-precision study: 480 elements keep every trusted quantity of interest
of both slug families (loose: rho_init 0.1, e 0.9; dense: rho_init 0.6, e 0.01; v0 500 m/s) within 5e-5 of
the Richardson estimate at CFL 0.5 (loose 4.3e-5, dense 2.9e-5); the former 240 elements at CFL 0.25 left
the dense slug's post-spike p_peak 2.7 % off.  The study's cheapest choice, CFL 0.9, closes the energy
balance of coarse loose slugs (32 elements) only to 5 %, so the solver's generic CFL 0.5 is kept."""
STIFF_VOLUME_FRACTION = 1.0
"""Consolidated sand takes the general volume limit (``SolverSettings.stiff_volume_fraction``): the
solver's 0.1 made the section 4 cases take up to 4.1x the steps at 60 elements (1.4-2.8x at 120-240)
and left the peak pressure further from the converged one (dense slug, e 0.01, 500 m/s, 240 elements: 5.5 % off
against 0.003 %); at 960 elements and above the two agree to every digit."""
DEFAULT_SETTINGS = SolverSettings(cfl=DEFAULT_CFL, stiff_volume_fraction=STIFF_VOLUME_FRACTION)
"""The slug scene's solver settings."""
SAMPLES_PER_PULSE = 600
REST_ENERGY_FRACTION = 1e-8
"""A slug whose kinetic + stored energy falls below this fraction of the initial
kinetic energy is at rest: any further impulse is below 1e-4 I_0."""
REST_MOMENTUM_FRACTION = 1e-6
"""With no stored elastic energy left, momentum toward the target below this
fraction of I_0 counts as none: whatever still drifts toward it can add at most
twice that (an elastic bounce), 2e-6 I_0, below the 1e-4 I_0 the energy test
allows.  (At 1e-9 a coarse loose slug, rho_init 0.05, e 0.01, 115 m/s, 23
elements at CFL 0.25, kept one node creeping toward the target at 0.5 mm/s,
2e-7 I_0, and never stopped; a perfectly elastic loose slug can also leave one
element at rest on the target at exactly rho_crit.)"""
T_BIN_MAX_FRACTION = 1.0 / 20.0
"""Largest output interval as a fraction of the pulse estimate (``pulse_estimate``): coarser bins
average the pulse away (p_peak from a 1 s bin is a thousandth of the true one)."""
N_SNAPSHOTS = 400
"""Profile snapshots kept with ``record_profiles``."""
FRONT_ELEMENTS = 2.0
"""Elements across the steady densification front (``steady_front_width``) that the default mesh
provides, up to ``MAX_DEFAULT_N_ELEMENTS``.  With fewer than ~1 (e = 0.01 at 240 elements) each
node's arrest reaches the target as a separate elastic wave and the trace rattles between 0 and
4x its mean; at 2 the rattle is down to about ±20 %, and p_plateau and t_pulse are within 2 % of
Eqs. C.3-C.4."""
MAX_DEFAULT_N_ELEMENTS = 960
"""Cap of the front-resolving default mesh (cost ∝ n²): beyond it the trace is left rough and flagged."""
PLATEAU_IMPULSE_FRACTION = 0.1
"""p_plateau is the mean pressure while the middle 80 % of the impulse is delivered (``_plateau_and_pulse``)."""
IMPACT_SETTLE_FRACTION = 0.05
"""p_peak is the largest bin average after the first 5 % of the contact (the impact transient)."""
IMPACT_TRANSIENT_BINS = 4
"""Output intervals after impact over which the step also honours the explicit
Bagnold viscous limit: the impact transient (an integrable pressure singularity
at t = 0) sets p_peak and needs the fine steps; afterwards the implicit update
runs at the elastic limit."""


def _pulse_scales(sand, mass_per_area, v0):
    """Two time scales of the pulse: Eq. C.4 (loose sand) and an elastic round trip 2L/c."""
    length = mass_per_area / sand.smeared_density
    c_elastic = math.sqrt(sand.kappa / (sand.rho_crit * sand.rho_solid + (1 - sand.rho_crit) * sand.pore_fluid_density))
    t_c4 = mass_per_area * appendix_c.densification_strain(sand.rho_init, sand.rho_crit) / (v0 * sand.smeared_density)
    return t_c4, 2.0 * length / c_elastic


def pulse_estimate(sand, mass_per_area, v0):
    """The pulse estimate [s]: the larger of Eq. C.4 and 0.35 × the elastic round trip 2L/c.

    Loose sand: the pulse lasts ≈ Eq. C.4; dense sand: C.4 collapses and the
    pulse is set by the elastic round trip (measured ≈ 0.75 × 2L/c).  It is
    600 default output intervals, and a low estimate of the run's duration.
    """
    t_c4, t_elastic = _pulse_scales(sand, mass_per_area, v0)
    return max(t_c4, 0.35 * t_elastic)


def _impact_step(sand, density, dx, v0, settings):
    """A stable first step: the element next to the wall compresses at v0/Δx at once.

    Bounded by the Bagnold viscous limit at that rate (λ at ρ̄_init), the
    elastic wave limit and a tenth of the element closing time.  With the
    Bagnold stress implicit the viscous limit holds only down to
    :func:`~sandsim.solver.kernel.transient_step_floor`, as in the loop.
    """
    g = bagnold_g(linear_concentration(sand.rho_init), bagnold_prefactor(sand.e, sand.rho_solid, sand.diameter))
    tangent = bagnold_stress(-v0 / dx, 0.0, g, sand.alpha, sand.beta)[3]
    a = tangent / (density * dx)
    c = math.sqrt(sand.kappa / density)
    step = K.stable_step(dx, a, c * c)
    if settings.implicit_bagnold:
        step = max(step, K.transient_step_floor(settings.dt_min, settings.cfl))
    return min(0.1 * dx / v0, step)


def steady_front_width(sand, low=0.01, high=0.99):
    """Width in X [m] of the steady densification front (``low``-``high`` of the velocity jump).

    A front moving at a steady speed U (in X) into loose sand at rest in its
    frame, with uniaxial strain: mass and momentum balance across it give
    the strain ε = Δv/U and the stress |σ| = ρ_s U Δv = ρ_s U² ε (as in
    Appendix C), and inside it the Bagnold stress (Eqs. 3.15-3.21 with ε̇_f
    = (2α/3 + β)|ε̇|) carries that stress: (2/3) g k² ε̇² = ρ_s U² ε with
    ε̇ = U (dε/dX)/(1 - ε).  U cancels, so

        dX/dε = sqrt((2/3) g(ρ̄) k² / (ρ_s ε)) / (1 - ε),  ρ̄ = ρ̄_init / (1 - ε),

    integrated from ``low`` to ``high`` × ε_crit = 1 - ρ̄_init/ρ̄_crit (the
    velocity jump is linear in ε).  Independent of v0; ∝ sqrt(e (1 + e)) D.
    (8 kg m-2 slug, ρ̄_init = 0.1: 0.050 L at e = 0.9, 0.0038 L at e = 0.01.)
    """
    eps_crit = 1.0 - sand.rho_init / sand.rho_crit
    k = uniaxial_bagnold_factor(sand.alpha, sand.beta)
    prefactor = bagnold_prefactor(sand.e, sand.rho_solid, sand.diameter)
    # ε = q²: the 1/sqrt(ε) end becomes regular; trapezoids on 2001 points (error < 1e-5)
    q = np.linspace(math.sqrt(low * eps_crit), math.sqrt(high * eps_crit), 2001)
    eps = q * q
    rho_bar = sand.rho_init / (1.0 - eps)
    lam = 1.0 / (np.cbrt(0.74 / rho_bar) - 1.0)  # Eq. 3.8 (linear_concentration, vectorised)
    integrand = np.sqrt((2.0 / 3.0) * lam * lam * prefactor * k * k / (sand.smeared_density * eps)) / (1.0 - eps)
    f = integrand * 2.0 * q
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(q)))


def default_n_elements(sand, mass_per_area=DEFAULT_MASS_PER_AREA):
    """The default mesh: ``DEFAULT_N_ELEMENTS``, or enough elements for ``FRONT_ELEMENTS`` across the front.

    ``ceil(FRONT_ELEMENTS × L / w)`` with w = :func:`steady_front_width`,
    clipped to [``DEFAULT_N_ELEMENTS``, ``MAX_DEFAULT_N_ELEMENTS``].  Dense
    sand (ρ̄_init = ρ̄_crit) has no front: ``DEFAULT_N_ELEMENTS``.
    """
    if sand.rho_init >= sand.rho_crit:
        return DEFAULT_N_ELEMENTS
    length = mass_per_area / sand.smeared_density
    need = math.ceil(FRONT_ELEMENTS * length / steady_front_width(sand))
    return int(min(max(need, DEFAULT_N_ELEMENTS), MAX_DEFAULT_N_ELEMENTS))


def consolidated_stable_step(sand, mass_per_area, n_elements):
    """Δx/c of a consolidated initial element: Δx = (L/n) ρ̄_init/ρ̄_crit, c = sqrt(κ/ρ_consolidated) [s].

    The stiffest state the slug passes through; ``flags.cfl_step_estimate``
    with it is the slug's CFL minimum.
    """
    length = mass_per_area / sand.smeared_density
    rho_c = sand.rho_crit * sand.rho_solid + (1.0 - sand.rho_crit) * sand.pore_fluid_density
    dx = length / n_elements * min(sand.rho_init / sand.rho_crit, 1.0)
    return dx / math.sqrt(sand.kappa / rho_c)


def _plateau_and_pulse(pressure, t_bin, q=PLATEAU_IMPULSE_FRACTION):
    """Impulse-based plateau and pulse from the bin trace.

    With I(t) = ∫ p_target dt and I_t its total, t_a and t_b are the times
    I reaches q I_t and (1 - q) I_t.  The plateau is the mean pressure
    while the middle (1 - 2q) of the impulse is delivered, (1 - 2q) I_t /
    (t_b - t_a); t_pulse = I_t / plateau, the duration of a rectangular
    pulse of that height carrying I_t (exact for a rectangle).  Gaps
    between arrivals and the impact spike (a small impulse) do not bias
    either.  Returns (plateau, t_pulse, t_a, t_b).
    """
    cumulative = np.concatenate(([0.0], np.cumsum(pressure) * t_bin))
    edges = np.arange(cumulative.size) * t_bin
    total = cumulative[-1]
    if not total > 0.0:
        return 0.0, 0.0, 0.0, 0.0
    t_a = float(np.interp(q * total, cumulative, edges))
    t_b = float(np.interp((1.0 - q) * total, cumulative, edges))
    plateau = (1.0 - 2.0 * q) * total / max(t_b - t_a, t_bin)
    return float(plateau), float(total / plateau), t_a, t_b


def _peaks(time, pressure, t_first, t_leave, wall):
    """p_peak, the largest bin average after the impact transient, its time and the transient's end.

    The transient ends at t_first + ``IMPACT_SETTLE_FRACTION`` × the contact
    duration (a fixed fraction of a converged time, so the definition does not
    move under refinement).  Also the impact spike: the wall's true peak
    over the impact transient (largest step-mean pressure in the steps before
    t_resolve, kernel ``W_P_IMPACT``), its time and step; and the true peak
    over the whole run (``W_P_MAX``).
    """
    t_settle = t_first + IMPACT_SETTLE_FRACTION * (t_leave - t_first)
    late = time >= t_settle
    if np.any(late):
        k = int(np.argmax(np.where(late, pressure, -np.inf)))
        p_peak, t_peak = float(pressure[k]), float(time[k])
    else:
        p_peak, t_peak = math.nan, math.nan
    early = ~late
    impact_bin = float(np.max(pressure[early])) if np.any(early) else math.nan
    return dict(p_peak=p_peak, t_peak=t_peak, t_settle=t_settle, p_impact=float(max(wall[K.W_P_IMPACT], 0.0)),
                t_impact=float(wall[K.W_P_IMPACT_T] + 0.5 * wall[K.W_P_IMPACT_DT]),
                dt_impact=float(wall[K.W_P_IMPACT_DT]), p_impact_bin=impact_bin,
                p_true_max=float(max(wall[K.W_P_MAX], 0.0)),
                t_true_max=float(wall[K.W_P_MAX_T] + 0.5 * wall[K.W_P_MAX_DT]))


def _shock_width(snap_t, X, velocity, v0, length, low=0.01, high=0.99):
    """Full width (in X) of the velocity transition when the front is halfway (§4's w).

    The front is where v/v0 first exceeds 1/2 counted from the impacted end.
    From there the profile is walked toward the target until v/v0 <= ``low``
    and away from it until v/v0 >= ``high``; w is the distance between the
    two (linearly interpolated) points.  Ringing behind a sharp front stops
    the walk at once, so it does not widen the measure.
    """
    best, best_dist, best_time = np.nan, np.inf, np.nan
    for s in range(velocity.shape[0]):
        u = velocity[s] / v0
        above = np.nonzero(u > 0.5)[0]
        if above.size == 0 or above[0] == 0:
            continue
        j = above[0]
        x_half = np.interp(0.5, [u[j - 1], u[j]], [X[j - 1], X[j]])
        dist = abs(x_half - 0.5 * length)
        if dist >= best_dist:
            continue
        i = j - 1
        while i > 0 and u[i] > low:
            i -= 1
        x_low = np.interp(low, [u[i], u[i + 1]], [X[i], X[i + 1]]) if u[i] <= low < u[i + 1] else X[i]
        k = j
        while k < u.size - 1 and u[k] < high:
            k += 1
        x_high = np.interp(high, [u[k - 1], u[k]], [X[k - 1], X[k]]) if u[k - 1] < high <= u[k] else X[k]
        best, best_dist, best_time = x_high - x_low, dist, snap_t[s]
    return float(best), float(best_time)


def stop_mode_for(stop, t_end):
    """The kernel's stop mode for ``stop`` ("scene": None, the scene's own; "time": ``STOP_TIME``)."""
    check_choice("stop", stop, ("scene", "time"))
    if t_end is not None:
        check_positive("t_end", t_end)
    if stop == "time":
        if t_end is None:
            raise ValueError("stop='time' needs t_end [s], the time to run to")
        return K.STOP_TIME
    return None


def validate_slug_inputs(sand, v0, mass_per_area, n_elements, settings, t_bin, record_profiles=True):
    """Range checks of the slug's inputs; returns the output interval (the default when ``t_bin`` is None).

    ``t_bin`` must be positive and at most ``T_BIN_MAX_FRACTION`` of the pulse
    estimate; the mesh, bins and snapshots must fit in memory.
    """
    sand.validate()
    check_positive("v0", v0)
    check_positive("mass_per_area", mass_per_area)
    check_int("n_elements", n_elements, 2, 1_000_000)
    settings.validate()
    check_bool("record_profiles", record_profiles)
    t_pulse = pulse_estimate(sand, mass_per_area, v0)
    if t_bin is None:
        t_bin = t_pulse / SAMPLES_PER_PULSE
    else:
        check_positive("t_bin", t_bin)
        if t_bin > T_BIN_MAX_FRACTION * t_pulse:
            raise ValueError(f"t_bin={t_bin!r} s must be at most 1/{1 / T_BIN_MAX_FRACTION:g} of the slug's pulse "
                             f"estimate (Eq. C.4 or 0.35 × the elastic round trip: {t_pulse:.4g} s), i.e. in "
                             f"(0, {T_BIN_MAX_FRACTION * t_pulse:.4g}] s")
    n_bins, _ = _bins_and_snapshots(sand, mass_per_area, v0, t_bin, record_profiles)
    check_memory(mesh_bytes(n_elements, 1) + recorder_bytes(n_elements, n_bins, 0,
                                                           N_SNAPSHOTS if record_profiles else 0),
                 f"n_elements={n_elements}, t_bin={t_bin:.4g} s, record_profiles={record_profiles}")
    return t_bin


def _bins_and_snapshots(sand, mass_per_area, v0, t_bin, record_profiles):
    """The initial number of output bins and the snapshot interval (in bins; 0: none)."""
    t_est = max(_pulse_scales(sand, mass_per_area, v0))
    snap_every = max(1, int(round(2.5 * t_est / t_bin / 200))) if record_profiles else 0
    return int(3 * t_est / t_bin) + 16, snap_every


def _validated_slug_inputs(rho_init, e, v0, sand, settings, cfl, sand_overrides, wall_time_limit=None):
    """The checked sand, impact speed and solver settings (ValueError naming the first bad input)."""
    if not isinstance(sand, SandParameters):
        raise ValueError(f"sand={sand!r} must be a SandParameters preset")
    unknown = set(sand_overrides) - set(SandParameters.__dataclass_fields__)
    if unknown:
        raise ValueError(f"unknown slug parameter(s) {sorted(unknown)}; valid: "
                         f"{sorted(SandParameters.__dataclass_fields__)}")
    rho_init = check_number("rho_init", rho_init)
    e = check_number("e", e)
    v0 = check_number("v0", v0)
    sand = sand.replace(rho_init=rho_init, e=e, **sand_overrides)
    settings = checked_settings(settings, DEFAULT_SETTINGS, cfl, wall_time_limit)
    return sand, v0, settings


def checked_settings(settings, default, cfl=None, wall_time_limit=None):
    """``settings`` (None: ``default``) with ``cfl`` and ``wall_time_limit`` where given, checked."""
    if settings is None:
        settings = default
    check_instance("settings", settings, SolverSettings, "a SolverSettings (or None)")
    if cfl is not None:
        settings = settings.replace(cfl=cfl)
    if wall_time_limit is not None:
        settings = settings.replace(wall_time_limit=wall_time_limit)
    return settings.validate()


def check_viscosity(viscosity, name="viscosity"):
    """An ArtificialViscosity with 0 <= linear <= 10 and 0 <= quadratic <= 100 (ValueError naming ``name``)."""
    return _check_viscosity(name, viscosity)


def build_slug(
    rho_init=0.1,
    e=0.9,
    v0=500.0,
    *,
    mass_per_area=DEFAULT_MASS_PER_AREA,
    n_elements=None,
    sand=SAND_SECTION4,
    viscosity=NO_VISCOSITY,
    settings=None,
    cfl=None,
    t_bin=None,
    record_profiles=True,
    stop="scene",
    t_end=None,
    wall_time_limit=None,
    target=DEFAULT_TARGET,
    **sand_overrides,
):
    """Set up the §4 slug impact: a configured :class:`~sandsim.solver.integrate.Problem`, nothing run yet.

    Parameters
    ----------
    rho_init : initial relative density ρ̄_init, in (0, ρ̄_crit]
    e : coefficient of restitution, in (0, 1]
    v0 : impact speed [m s-1], > 0
    mass_per_area : slug mass per unit area m [kg m-2] (paper: 8)
    n_elements : number of elements (default :func:`default_n_elements`: 480, more where the steady
        densification front is thinner than ``FRONT_ELEMENTS`` elements, e.g. 521 at e = 0.01;
        the paper used ≈120, ``PAPER_N_ELEMENTS``)
    sand : a :class:`SandParameters` preset; ``sand_overrides`` (e.g. ``kappa=...``,
        ``diameter=...``, ``rho_crit=...``) replace single fields
    viscosity : :class:`ArtificialViscosity` (off in the paper's slug)
    settings : :class:`SolverSettings` (default: ``DEFAULT_SETTINGS``, the generic settings with CFL
        ``DEFAULT_CFL`` = 0.5 and ``STIFF_VOLUME_FRACTION`` = 1); ``cfl`` overrides its CFL number
    t_bin : output interval [s] (default: 1/1500 of the estimated pulse)
    record_profiles : record velocity/density snapshots (Figs. 7-9)
    stop : ``"scene"`` (default) ends the run when the slug has left the target
        or come to rest on it (a time limit of 200 pulse lengths is then an
        error); ``"time"`` runs to ``t_end`` regardless, for studies that
        compare runs at one instant
    t_end : end time [s] for ``stop="time"`` (required there); with
        ``stop="scene"`` an optional time limit
    wall_time_limit : the run's wall-clock limit [s] (overrides
        ``settings.wall_time_limit``, default 3600 s)
    target : what the slug hits (:mod:`sandsim.structures.targets`):
        ``RigidTarget()`` (default, the paper's rigid stationary wall),
        ``FreePlate(areal_mass)``, ``SupportedPlate(areal_mass, stiffness,
        damping)`` or ``Sandwich(...)``; the struck face starts at rest at
        the slug's front

    Every input is checked before anything is built (ValueError naming it,
    its value and the valid range); so is the run's size: one that would
    need more memory, more than ``max_steps`` steps or longer than the
    wall-clock limit (estimated from the pulse estimate and the initial
    stable step, :func:`~sandsim.solver.integrate.check_budget`) is refused.
    """
    check_target(target)
    sand, v0, settings = _validated_slug_inputs(rho_init, e, v0, sand, settings, cfl, sand_overrides,
                                                wall_time_limit)
    if n_elements is None:
        sand.validate()
        n_elements = default_n_elements(sand, check_positive("mass_per_area", mass_per_area))
    t_bin = validate_slug_inputs(sand, v0, mass_per_area, n_elements, settings, t_bin, record_profiles)
    stop_mode = stop_mode_for(stop, t_end)
    check_viscosity(viscosity)

    density = sand.smeared_density
    length = mass_per_area / density
    nodes = np.linspace(-length, 0.0, n_elements + 1)
    mesh = build_mesh([Body("slug", sand, nodes, np.full(n_elements + 1, v0), viscosity=viscosity, density=density)],
                      spherical=False)
    t_est = max(_pulse_scales(sand, mass_per_area, v0))
    # the default t_bin: 600 samples over the pulse estimate keeps >= 500 over the pulse
    n_bins, snap_every = _bins_and_snapshots(sand, mass_per_area, v0, t_bin, record_profiles)
    gauge_r, gauge_body = no_gauges()
    mass_total = float(np.sum(mesh.elements.mass))
    wall_init = target.wall_init()
    if wall_init:
        # time without contact after which sand that still rides along counts as gone
        wall_init[K.W_QUIET_TIME] = t_est
    recorder = Recorder(t_bin=t_bin, n_bins=n_bins, gauge_r=gauge_r, gauge_body=gauge_body,
                        snap_every=snap_every, n_snap=N_SNAPSHOTS if record_profiles else 0, wall_init=wall_init,
                        wall_rows=K.N_TARGET_ROWS if wall_init else 1)
    dt_max = t_est / 100.0
    if wall_init:
        # the structure may respond for longer than the pulse (a crushing core, a soft support)
        step_cap, t_response = target.time_scales(2.0 * mass_total * v0, mass_total)
        t_est = max(t_est, t_response)
        dt_max = min(t_est / 100.0, step_cap)
    problem = Problem(
        mesh, settings, recorder, K.STOP_SLUG if stop_mode is None else stop_mode,
        t_end=200.0 * t_est if t_end is None else t_end,
        dt_first=_impact_step(sand, density, length / n_elements, v0, settings),
        dt_max=dt_max, wall_node=n_elements, wall_x=0.0, t_resolve=IMPACT_TRANSIENT_BINS * t_bin,
        rest_energy=REST_ENERGY_FRACTION * 0.5 * mass_total * v0**2,
        rest_momentum=REST_MOMENTUM_FRACTION * mass_total * v0,
        scene=dict(sand=sand, v0=v0, mass_per_area=mass_per_area, n_elements=n_elements, viscosity=viscosity,
                   t_bin=t_bin, length=length, x0=mesh.nodes.x.copy(), mass_total=mass_total,
                   record_profiles=record_profiles, target=target),
        t_estimate=pulse_estimate(sand, mass_per_area, v0),
    )
    check_budget(problem, f"v0={v0:g} m s-1 (rho_init={sand.rho_init:g}, mass_per_area={mass_per_area:g} kg m-2, "
                          f"kappa={sand.kappa:g} Pa, n_elements={n_elements})")
    return problem


def _target_pressure(problem, stats):
    """p_target per output interval from the wall bins, the first arrest spread over time (module docstring).

    Returns (time, p_target, t_first, t_leave).
    """
    recorder = problem.recorder
    t_bin = recorder.t_bin
    wall = recorder.wall_record
    n_used = int(math.ceil(stats["time"] / t_bin))
    impulse_bins = recorder.wall_bins[0, :n_used].copy()
    t_first, j_first, t_second, t_leave = (wall[K.W_FIRST_ARREST_T], wall[K.W_FIRST_ARREST_IMPULSE],
                                           wall[K.W_SECOND_NODE_T], wall[K.W_LEAVE_T])
    if t_first >= 0.0:
        spread = max(0.5 * (t_second - t_first), t_bin) if t_second > t_first else t_bin
        edges = np.arange(n_used + 1) * t_bin
        overlap = np.clip(np.minimum(edges[1:], t_first + spread) - np.maximum(edges[:-1], t_first), 0.0, None)
        impulse_bins += j_first * overlap / spread
    if t_leave < 0.0:
        t_leave = stats["time"]
    time = (np.arange(n_used) + 0.5) * t_bin
    return time, impulse_bins / t_bin, t_first, t_leave


def _slug_balances(problem, stats):
    """Final state: rebound speed, energies and the energy and momentum balance errors."""
    scene = problem.scene
    mesh = problem.mesh
    mass_total, v0 = scene["mass_total"], scene["v0"]
    i_0 = scene["mass_per_area"] * v0
    wall_impulse = float(problem.recorder.wall_record[K.W_IMPULSE])
    node_mass = mesh.nodes.mass
    v_reflected = -float(np.sum(node_mass * mesh.nodes.v)) / mass_total
    ke0 = 0.5 * mass_total * v0**2
    ke_final = float(0.5 * np.sum(node_mass * mesh.nodes.v ** 2))
    stored = stored_energy(mesh)
    dissipated = dissipated_energy(stats["energy"])
    state = _target_state(problem)
    if state is not None:
        dissipated += state["contact_work"]  # the energy given to the target leaves the sand
    return dict(
        wall_impulse=wall_impulse, i_0=i_0, v_reflected=v_reflected, ke0=ke0, ke_final=ke_final, stored=stored,
        dissipated=dissipated, energy_error=(ke_final + stored + dissipated - ke0) / ke0,
        momentum_error=(wall_impulse - (i_0 + mass_total * v_reflected)) / i_0,
    )


def _target_state(problem):
    """The movable target's final state and works from the wall record (None for the rigid wall)."""
    target = problem.scene["target"]
    if isinstance(target, RigidTarget):
        return None
    wall = problem.recorder.wall_record
    m_f, m_b = wall[K.W_FRONT_MASS], wall[K.W_BACK_MASS]
    v_f, v_b = float(wall[K.W_FRONT_V]), float(wall[K.W_BACK_V])
    sandwich = m_b > 0.0
    supported = wall[K.W_STIFFNESS] > 0.0
    u_s = float(wall[K.W_BACK_U])
    kinetic = 0.5 * m_f * v_f**2 + (0.5 * m_b * v_b**2 if sandwich else 0.0)
    spring = 0.5 * wall[K.W_STIFFNESS] * u_s**2
    support_impulse = float(wall[K.W_SUPPORT_IMPULSE])
    return dict(
        target=target, sandwich=sandwich, supported=supported, v_front=v_f, v_back=v_b if sandwich else v_f,
        momentum=float(m_f * v_f + (m_b * v_b if sandwich else 0.0)), support_impulse=support_impulse,
        crush=float(wall[K.W_FRONT_U] - wall[K.W_BACK_U]), kinetic=float(kinetic), spring=float(spring),
        core_work=float(wall[K.W_CORE_WORK]), damping_work=float(wall[K.W_DAMPING_WORK]),
        contact_work=float(wall[K.W_CONTACT_WORK]), reaction_max=float(wall[K.W_REACTION_MAX]),
        u_max=float(wall[K.W_U_MAX]), u_front=float(wall[K.W_FRONT_U]),
    )


def _target_variables(problem, stats, balances, state):
    """Variables of a movable target: I_struct, face velocities, crush and reaction against time, final state."""
    recorder = problem.recorder
    t_bin = recorder.t_bin
    n_used = int(math.ceil(stats["time"] / t_bin))
    bins = recorder.wall_bins[:, :n_used] / t_bin
    i_0 = balances["i_0"]
    i_struct = state["momentum"] + state["support_impulse"]
    target = state["target"]
    no_core = "NaN: the target has no core" if not state["sandwich"] else None
    no_support = "NaN: the target has no support" if not state["supported"] else None

    def trace(row, units, long_name, missing=None):
        values = bins[1 + row] if missing is None else np.full(n_used, np.nan)
        attrs = dict(units=units, long_name=long_name)
        if missing:
            attrs["comment"] = missing
        return xr.DataArray(values, dims="time", attrs=attrs)

    def scalar(value, units, long_name, missing=None):
        attrs = dict(units=units, long_name=long_name)
        if missing:
            attrs["comment"] = missing
        return xr.DataArray(np.nan if missing else value, attrs=attrs)

    thickness = getattr(target, "core_thickness", math.nan)
    e_struct = state["kinetic"] + state["spring"] + state["core_work"] + state["damping_work"]
    ke0 = balances["ke0"]
    return dict(
        I_struct=_scalar(i_struct, "Pa s", "momentum per area transmitted to the structure: its momentum at the end "
                                           "plus the impulse its support passed to the ground"),
        I_struct_ratio=_scalar(i_struct / i_0, "1", "I_struct / I_0"),
        momentum_exchange_error=_scalar((i_struct - balances["wall_impulse"]) / i_0, "1",
                                        "(I_struct - I_t) / I_0: the structure's momentum against the sand's "
                                        "impulse on the struck face (0 to round-off: the contact is momentum-exact)"),
        v_front=trace(K.TR_FRONT_V, "m s-1", "velocity of the struck (front) face, averaged over the output interval"),
        v_back=trace(K.TR_BACK_V, "m s-1", "velocity of the back face (a plate: the plate), averaged over the output "
                                           "interval"),
        core_crush=trace(K.TR_CRUSH, "m", "core crush (thickness lost), averaged over the output interval", no_core),
        support_reaction=trace(K.TR_REACTION, "Pa", "support reaction per area (spring + dashpot, positive when it "
                                                    "pushes the structure back), averaged over the output interval",
                               no_support),
        u_front=trace(K.TR_FRONT_U, "m", "displacement of the struck face, averaged over the output interval"),
        v_front_final=_scalar(state["v_front"], "m s-1", "front face velocity at the end of the run"),
        v_back_final=_scalar(state["v_back"], "m s-1", "back face velocity at the end of the run"),
        core_crush_final=scalar(state["crush"], "m", "final core crush", no_core),
        core_compression=scalar(state["crush"] / thickness, "1", "final core compression: crush / core thickness",
                                no_core),
        core_densified=scalar(float(state["crush"] >= target.core_densification_strain * thickness * (1 - 1e-9))
                              if state["sandwich"] else 0.0, "1",
                              "1 if the core crushed up to its densification strain, else 0", no_core),
        I_support=scalar(state["support_impulse"], "Pa s", "impulse per area the support passed to the ground",
                         no_support),
        support_reaction_peak=scalar(state["reaction_max"], "Pa", "largest support reaction per area (per step)",
                                     no_support),
        support_displacement_max=scalar(state["u_max"], "m", "largest displacement of the supported face",
                                        no_support),
        energy_structure_kinetic=_scalar(state["kinetic"], "J m-2", "final kinetic energy of the structure per area"),
        energy_core_plastic=scalar(state["core_work"], "J m-2", "plastic work of the core crushing per area",
                                   no_core),
        energy_support=scalar(state["spring"] + state["damping_work"], "J m-2",
                              "final spring energy plus dashpot work per area", no_support),
        energy_transferred=_scalar(state["contact_work"], "J m-2", "work of the sand on the struck face per area"),
        structure_energy_balance_error=_scalar((e_struct - state["contact_work"]) / ke0, "1",
                                               "(structure kinetic + spring + core + dashpot - work of the sand) / "
                                               "initial kinetic energy of the slug"),
    )


def _slug_profiles(problem, t_leave):
    """Snapshots on the undeformed coordinate X (0 at the impacted end), up to 1.25 × the contact end."""
    scene = problem.scene
    recorder = problem.recorder
    x0 = scene["x0"]
    X = -0.5 * (x0[:-1] + x0[1:])[::-1]
    n_snap_used = int(recorder.snap_count[0])
    snap_t = recorder.snap_t[:n_snap_used]
    keep = snap_t <= 1.25 * t_leave
    snap_t = snap_t[keep]
    vel = recorder.snap_v[:n_snap_used][keep][:, ::-1]
    rho_bar = recorder.snap_rho[:n_snap_used][keep][:, ::-1]
    if scene["record_profiles"]:
        shock_width = _shock_width(snap_t, X, vel, scene["v0"], scene["length"])
    else:
        shock_width = (np.nan, np.nan)
    return X, snap_t, vel, rho_bar, shock_width


def _slug_references(sand, v0, mass_per_area, length):
    """Appendix C plateau pressure and pulse (Eqs. C.3, C.4) and η of Eq. A.5."""
    loose = sand.rho_init < sand.rho_crit
    p_an = appendix_c.target_pressure(sand.rho_solid, sand.rho_init, sand.rho_crit, v0) if loose else np.inf
    t_an = appendix_c.pulse_duration(mass_per_area, sand.rho_solid, sand.rho_init, sand.rho_crit, v0) if loose else 0.0
    eta = grain_temperature_ratio(sand.diameter, v0 / length, sand.rho_init, sand.e, v0)
    return p_an, t_an, eta


def _scalar(value, units, long_name):
    return xr.DataArray(value, attrs=dict(units=units, long_name=long_name))


def _coordinate(values, dim, units, long_name):
    return xr.DataArray(values, dims=dim, attrs=dict(units=units, long_name=long_name))


def _slug_variables(problem, stats, pressure, balances, profiles):
    """The dataset's variables: target pressure, scalars, conservation diagnostics and profiles."""
    scene = problem.scene
    sand, v0 = scene["sand"], scene["v0"]
    time, p_target, t_first, t_leave = pressure
    X, snap_t, vel, rho_bar, (shock_width, shock_width_time) = profiles
    b = balances
    t_bin = scene["t_bin"]
    p_plateau, t_pulse, t_a, t_b = _plateau_and_pulse(p_target, t_bin)
    p_an, t_an, eta = _slug_references(sand, v0, scene["mass_per_area"], scene["length"])
    peaks = _peaks(time, p_target, max(t_first, 0.0), t_leave, problem.recorder.wall_record)
    window = (time >= t_a) & (time <= t_b)
    n_el = scene["n_elements"]
    dx = scene["length"] / n_el
    front_width = steady_front_width(sand) if sand.rho_init < sand.rho_crit else math.nan
    roughness = flags.trace_roughness(p_target[window])
    spread = flags.plateau_spread(p_target[window])
    over_cfl = flags.steps_over_cfl_minimum(stats["n_steps"], stats["time"], problem.settings.cfl,
                                            consolidated_stable_step(sand, scene["mass_per_area"], n_el))
    flag = flags.quality_flag(roughness=roughness, eta=eta, steps_over_cfl=over_cfl, spread=spread)
    en = stats["energy"]
    return dict(
        p_target=xr.DataArray(p_target, dims="time", attrs=dict(
            units="Pa", long_name="pressure on the target, averaged over the output interval")),
        I_t=_scalar(b["wall_impulse"], "Pa s", "impulse transmitted to the target (integral of p_target)"),
        I_0=_scalar(b["i_0"], "Pa s", "incoming momentum per area m v0"),
        I_ratio=_scalar(b["wall_impulse"] / b["i_0"], "1", "transmitted over incoming impulse I_t/I_0"),
        p_peak=xr.DataArray(peaks["p_peak"], attrs=dict(
            units="Pa", long_name="usable peak target pressure: the largest p_target (output-interval average) "
                                  "after the impact transient, i.e. after the first 5 % of the contact",
            time_of_peak=peaks["t_peak"], transient_end_time=peaks["t_settle"])),
        p_impact=xr.DataArray(peaks["p_impact"], attrs=dict(
            units="Pa", long_name="impact spike: the wall's true peak pressure during the impact transient (the "
                                  "largest step-mean contact pressure in the first 4 output intervals; the first "
                                  "node is stopped in one step); resolution-dependent, not a load",
            comment="grows without bound under refinement (the continuum has an integrable pressure singularity "
                    "at impact); compare values only at the same element_size and time_step",
            time_of_peak=peaks["t_impact"], time_step=peaks["dt_impact"], element_size=dx, t_bin=t_bin,
            bin_average=peaks["p_impact_bin"])),
        p_target_true_max=xr.DataArray(peaks["p_true_max"], attrs=dict(
            units="Pa", long_name="the wall's true maximum pressure over the run: the largest step-mean contact "
                                  "pressure impulse/dt (not bin-averaged); resolution-dependent",
            time_of_peak=peaks["t_true_max"])),
        p_plateau=_scalar(p_plateau, "Pa", "plateau target pressure: mean p_target while the middle 80 % of I_t is "
                                           "delivered (between 10 % and 90 % of the cumulative impulse)"),
        t_pulse=_scalar(t_pulse, "s", "pulse duration I_t / p_plateau (a rectangular pulse of the plateau height "
                                      "carrying I_t)"),
        p_analytic=xr.DataArray(p_an, attrs=dict(
            units="Pa", long_name="Appendix C plateau pressure, Eq. C.3",
            comment="inf for dense sand (rho_init = rho_crit): Eq. C.3 divides by 1 - rho_init/rho_crit = 0; "
                    "no densification front forms and the pulse is elastic")),
        t_pulse_analytic=xr.DataArray(t_an, attrs=dict(
            units="s", long_name="Appendix C pulse duration, Eq. C.4",
            comment="0 for dense sand (rho_init = rho_crit), where Eq. C.4 collapses")),
        shock_width=xr.DataArray(shock_width, attrs=dict(
            units="m", long_name="width in X of the densification front (1-99 % of v0) halfway through its traverse",
            comment="NaN when no snapshot has a front to measure (record_profiles off, or a front that never "
                    "reaches halfway before contact ends, e.g. at v0 = 1e5 m/s the first snapshot comes after "
                    "the traverse)")),
        steady_front_width=xr.DataArray(front_width, attrs=dict(
            units="m", long_name="width in X of the steady densification front (1-99 % of v0) from Eqs. "
                                 "3.15-3.21 with the jump conditions of Appendix C",
            comment="NaN for dense sand (no front); front_elements = this / element size")),
        front_elements=_scalar(front_width / dx, "1", "elements across the steady front (steady_front_width / "
                                                      "element size); below ~1 the trace rattles"),
        trace_roughness=_scalar(roughness, "1", "rms change of p_target between output intervals over its mean, "
                                                "over the plateau window (0: smooth; ~1: rattles)"),
        plateau_spread=_scalar(spread, "1", "(90th - 10th percentile) / median of p_target over the plateau window"),
        steps_over_cfl_minimum=_scalar(over_cfl, "1", "steps taken / steps at CFL x the stable step of a "
                                                      "consolidated initial element over the run"),
        quality_flag=xr.DataArray(np.int32(flag), attrs=flags.flag_attributes()),
        shock_width_time=_scalar(shock_width_time, "s", "time of the snapshot used for shock_width"),
        v_reflected=_scalar(b["v_reflected"], "m s-1", "mean rebound speed of the slug after it left the target "
                                                       "(positive away from the target)"),
        eta_A5=xr.DataArray(eta, attrs=dict(
            units="1", long_name="grain-temperature validity ratio eta, Eq. A.5 (c=0.3, sqrt(T0)=v0, strain rate "
                                 "v0/L); the model neglects grain temperature, valid for eta << 1",
            comment="eta ~ 0.18 (loose slug, e = 0.9): the grain temperature is not negligible, so Bagnold's "
                    "no-temperature assumption is marginal and the results are indicative; inf at e = 1 "
                    "(no collisional decay of the temperature, 1 - e^2 = 0)")),
        t_contact_end=_scalar(t_leave, "s", "time the impacted end left the target"),
        energy_kinetic_initial=_scalar(b["ke0"], "J m-2", "initial kinetic energy per area"),
        energy_kinetic_final=_scalar(b["ke_final"], "J m-2", "final kinetic energy per area"),
        energy_stored_final=_scalar(b["stored"], "J m-2", "final stored elastic (consolidation) energy per area"),
        energy_dissipated=_scalar(b["dissipated"], "J m-2", "energy dissipated (Bagnold collisions, viscosity, "
                                                            "plasticity, contact)"),
        energy_dissipated_bagnold=_scalar(float(en[K.E_BAGNOLD]), "J m-2", "energy dissipated by the Bagnold stress, "
                                                                           "Eq. 3.21"),
        energy_dissipated_contact=_scalar(float(en[K.E_CONTACT]), "J m-2", "kinetic energy removed by the kinematic "
                                                                           "wall contact"),
        energy_balance_error=_scalar(b["energy_error"], "1", "(kinetic + stored + dissipated - initial kinetic) / "
                                                             "initial kinetic"),
        momentum_balance_error=_scalar(b["momentum_error"], "1", "(I_t - I_0 - momentum carried away) / I_0"),
        mass_total=_scalar(scene["mass_total"], "kg m-2", "slug mass per area (sum of element masses)"),
        velocity=xr.DataArray(vel, dims=("snapshot", "X"), attrs=dict(
            units="m s-1", long_name="particle velocity toward the target")),
        rel_density=xr.DataArray(rho_bar, dims=("snapshot", "X"), attrs=dict(
            units="1", long_name="relative density (solid volume fraction), Eq. 3.24")),
    )


def _slug_attrs(problem, stats):
    scene = problem.scene
    sand, settings, viscosity = scene["sand"], problem.settings, scene["viscosity"]
    attrs = dict(
        scene="slug",
        rho_init=sand.rho_init, e=sand.e, v0=float(scene["v0"]), mass_per_area=float(scene["mass_per_area"]),
        slug_length=scene["length"], rho_solid=sand.rho_solid, diameter=sand.diameter, rho_crit=sand.rho_crit,
        alpha=sand.alpha, beta=sand.beta, kappa=sand.kappa, pore_fluid_density=sand.pore_fluid_density,
        consolidation=sand.consolidation, n_elements=int(scene["n_elements"]), cfl=settings.cfl,
        dt_growth=settings.dt_growth, volume_limit=settings.volume_limit,
        stiff_volume_fraction=settings.stiff_volume_fraction, viscosity_linear=viscosity.linear,
        viscosity_quadratic=viscosity.quadratic, t_bin=scene["t_bin"], n_steps=stats["n_steps"],
        wall_time_s=stats["wall_time_s"], compile_time_s=stats["compile_time_s"], sandsim_version=__version__,
        t_end=stats["time"], time_loop=stats["time_loop"],
    )
    if sand.consolidation == "drucker_prager":
        attrs.update(youngs_modulus=sand.youngs_modulus, poisson_ratio=sand.poisson_ratio,
                     yield_strength=sand.yield_strength, friction=sand.friction,
                     ref_strain_rate=sand.ref_strain_rate, rate_exponent=sand.rate_exponent)
    return attrs


def assemble_slug(problem, stats):
    """The ``xarray.Dataset`` of a slug run from its problem (after :func:`run`) and the run statistics.

    ``p_target(time)``, the scalars I_t, I_0, I_ratio, p_peak, p_plateau,
    t_pulse, p_analytic, t_pulse_analytic, shock_width, v_reflected, eta_A5,
    conservation diagnostics, and the profiles ``velocity(snapshot, X)``,
    ``rel_density(snapshot, X)``.
    """
    pressure = _target_pressure(problem, stats)
    balances = _slug_balances(problem, stats)
    profiles = _slug_profiles(problem, pressure[3])
    X, snap_t = profiles[0], profiles[1]
    data_vars = _slug_variables(problem, stats, pressure, balances, profiles)
    state = _target_state(problem)
    if state is not None:
        data_vars.update(_target_variables(problem, stats, balances, state))
        data_vars["energy_dissipated"].attrs["long_name"] = (
            "energy the sand lost: dissipated (Bagnold collisions, viscosity, plasticity, contact) and given to "
            "the target (energy_transferred)")
    ds = xr.Dataset(
        data_vars=data_vars,
        coords=dict(
            time=_coordinate(pressure[0], "time", "s", "time since impact (output interval centre)"),
            X=_coordinate(X, "X", "m", "undeformed distance from the impacted end"),
            snapshot_time=_coordinate(snap_t, "snapshot", "s", "snapshot time since impact"),
        ),
    )
    ds["time"].attrs.update(standard_name="time", axis="T")
    target = problem.scene["target"]
    where = "a rigid target" if state is None else f"a movable target ({target.kind})"
    ds.attrs.update(provenance_attrs(f"sandsim slug impact on {where} (Deshpande et al. 2009, section 4)"))
    ds.attrs.update(_slug_attrs(problem, stats))
    ds.attrs.update(target.attrs())
    return ds


def run_slug(*args, **kwargs):
    """Run the §4 slug impact and return an ``xarray.Dataset``: ``assemble_slug(problem, run(problem))``.

    Takes the arguments of :func:`build_slug` (``problem = build_slug(...)``);
    the dataset is described in :func:`assemble_slug`.
    """
    problem = build_slug(*args, **kwargs)
    return assemble_slug(problem, run(problem))


run_slug.__signature__ = inspect.signature(build_slug)
