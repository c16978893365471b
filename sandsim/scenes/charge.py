"""§5 scenes: a TNT sphere, bare in air or inside a dry or wet sand shell.

Spherical symmetry.  The charge is a Brode (1955) pressurised sphere: the
detonation products fill the original TNT volume at uniform pressure
(γ-1) ρ E and rest (Eqs. 5.1-5.2).  Bodies, from the centre outward:

* ``dry`` / ``wet``: TNT gas (p_a = 0.1 MPa offset, Eq. 5.1) and a sand shell
  of thickness h; no air (the sand flies through it).  The outer sand surface
  is traction-free.  Gas and sand meet at a compression-only contact.
* ``bare``: TNT gas and ambient air, both with p_a = 0 (§5.3), joined by the
  same contact (gas never pulls, so it stays closed).  The air mesh reaches
  far enough that the reflected shock cannot return to a gauge before that
  gauge's negative phase is over.

Gauges are Eulerian stations at r_g = r_charge + h + s (the undeformed outer
shell radius plus the stand-off s; ``bare`` uses the same radii, and
``shell_thickness=0`` measures s from the charge surface).  At each step the
element containing r_g gives
    p_s = -σ_kk/3 (Eq. 5.3; material stress, without artificial viscosity),
    p_d = p_s + ρ_c v² (Eq. 5.4),
with ρ_c the current *mixture* density (element mass over volume, pore water
included: the paper's ≈200 MPa wet peak needs it), and v interpolated to r_g.
Traces are averaged over each output interval, each step spread over the
bins it covers (for impulses and figures).  Peaks are not read off the
traces: p_s_peak and p_d_peak (bare: p_so_peak) are the largest values of
the element state at the station, sampled every step, with their times.
For sand, I_s = ∫_{t_a}^{t_e} p_d dt (Eq. 5.5) is summed exactly per step
between the arrival of the leading edge and the departure of the trailing
edge, and p_avg = I_s/(t_e - t_a) (Eq. 5.6).  For air, p_s and p_d are
overpressures above ambient; arrival is the first overpressure above 1e-3
of ambient; I_s = ∫_{t_a}^{∞} p_d dt (Eq. 5.7) runs to the end of the
record, and the side-on impulses of the positive phase (i_so, for
Kingery-Bulmash) and of the negative phase are kept apart.

A run ends when the farthest gauge has seen the sand's trailing edge pass
(sand), or when the negative phase is over at every gauge (bare), so that
the record holds the blast's positive and negative phases at every gauge.
"""

import inspect
import math
from dataclasses import dataclass

import numpy as np
import xarray as xr

from .._version import __version__
from ..input_checks import (
    check_choice,
    check_instance,
    check_int,
    check_number,
    check_numbers,
    check_positive,
    check_range,
    check_viscosity,
)
from ..io import provenance_attrs
from ..materials.granular import grain_temperature_ratio, relative_density
from ..materials.ideal_gas import ambient_sound_speed
from ..materials.presets import (
    AIR_SECTION5,
    DRY_SAND_SECTION5,
    TNT_SECTION5,
    WET_SAND_SECTION5,
    GasParameters,
    SandParameters,
)
from ..reference.kingery_bulmash import scaled_distance
from ..solver import kernel as K
from ..solver.integrate import (
    Problem,
    Recorder,
    SolverError,
    SolverSettings,
    check_budget,
    check_memory,
    dissipated_energy,
    recorder_bytes,
    run,
    stored_energy,
)
from ..solver.mesh import ArtificialViscosity, Body, build_mesh, initial_stable_step, mesh_bytes

SHELLS = ("bare", "dry", "wet")
DEFAULT_STANDOFFS = (0.1, 0.2, 0.3, 0.5, 0.7, 0.9)
CHARGE_MASS = 0.454
SHELL_THICKNESS = 0.12
PAPER_MERGE_DT = 2e-8
"""Merge floor [s] at the paper's meshes (100 gas + 400 sand elements; bare: ~1 mm air)."""
PAPER_N_ELEMENTS_GAS = 100
PAPER_N_ELEMENTS_SAND = 400
PAPER_AIR_SPACING = 1.0e-3

# Documented artificial-viscosity coefficients for the charge scenes
# (q = ρ (C_Q Δv² + C_L c |Δv|)); the quadratic term spreads shocks over ~3
# elements, the linear term damps the ringing behind them.
CHARGE_GAS_VISCOSITY = ArtificialViscosity(linear=0.2, quadratic=2.0)
CHARGE_SAND_VISCOSITY = ArtificialViscosity(linear=0.2, quadratic=2.0)
LOW_CHARGE_VISCOSITY = ArtificialViscosity(linear=0.1, quadratic=1.0)
"""Half the documented coefficients: the dry shell's arrival times are set by how far q smears
its compaction front, and its coarse default mesh needs the thinner front."""


@dataclass(frozen=True)
class ChargeMesh:
    """Default mesh and merge floor of one shell type.

    n_elements_gas : elements in the TNT sphere
    n_elements_sand : elements in the sand shell (dry/wet)
    air_spacing : initial air element width [m] (bare)
    merge_dt : step floor [s] below which thinning elements are merged
        (SolverSettings.merge_dt) at this mesh; a finer mesh divides it by
        its refinement factor, so that refining refines the solution instead
        of merging it back
    cfl : safety factor on the stable step (SolverSettings.cfl)
    gas_viscosity, sand_viscosity : artificial viscosity of the gas and of the shell
    """

    n_elements_gas: int
    n_elements_sand: int = 0
    air_spacing: float = math.nan
    merge_dt: float = PAPER_MERGE_DT
    cfl: float = SolverSettings.cfl
    gas_viscosity: ArtificialViscosity = CHARGE_GAS_VISCOSITY
    sand_viscosity: ArtificialViscosity = CHARGE_SAND_VISCOSITY


WET_CFL = 0.9
"""The wet shell's CFL.  Its step is pinned at the merge floor (consolidated sand thins against the gas), and an
element merges once CFL × its stable step falls below the floor: at a higher CFL the same step leaves thinner
elements unmerged, so the same resolution costs fewer steps.  0.8-1.0 run stable and within 1 % at the default
mesh (the explicit update's limit is the stable step itself, viscous terms included)."""

DEFAULT_MESH = {
    "bare": ChargeMesh(n_elements_gas=400, air_spacing=0.55e-3, merge_dt=PAPER_MERGE_DT / 4.0),
    "dry": ChargeMesh(n_elements_gas=25, n_elements_sand=400, merge_dt=4e-8, gas_viscosity=LOW_CHARGE_VISCOSITY,
                      sand_viscosity=LOW_CHARGE_VISCOSITY),
    "wet": ChargeMesh(n_elements_gas=100, n_elements_sand=700, merge_dt=2.25e-8, cfl=WET_CFL),
}
"""Library defaults.  Dry: 25 gas + 400 sand elements, merge floor 4e-8 s and
the halved viscosity (0.1, 1.0), the cheapest setting found with t_a, I_s and
peak p_d within 1 % of the Richardson estimate from 100 + 400, 200 + 800 and
400 + 1600 elements (merge floors 2e-8, 1e-8, 5e-9 s; viscosity (0.2, 2.0);
``tests/data/dry_ladder_reference.json``) at all six stand-offs: largest error
0.53 % (t_a at 0.9 m), 0.23-0.71 % at its neighbours (20-35 gas, 300-500 sand,
3e-8-5e-8 s).  The one exception is the peak p_d at 0.1 m, which converges at no
affordable mesh (the ladder gives 170, 190, 202 MPa; 164 MPa here).  6.4 ×
cheaper than the former 100 + 800 elements at 1.75e-8 s.  The arrival times are
set by how far q smears the compaction front, hence the lower viscosity.  Wet: 100 gas + 700 sand elements,
merge floor 2.25e-8 s at CFL 0.9 (``WET_CFL``), the cheapest setting found with t_a, I_s and peak p_d within 1 % of
the Richardson estimate of the explicit ladder (``tests/data/wet_ladder_reference.json``) at all six stand-offs:
largest error 0.90 % (peak p_d at 0.1 m), 0.69-0.97 % at its neighbours (80-120 gas, 600-800 sand, 2e-8-2.5e-8 s,
CFL 0.8-1.0); 0.43 of the former 100 + 600 at 1e-8 s and CFL 0.5 (0.92 %), 99 645 steps against 228 823.  The
peak p_d at 0.1 m, inside the initial shell, converges at an observed order of 0.7 on the ladder; on 500-600 sand
elements it stays near 1 %.  Bare: the cheapest tried mesh with p_so_peak, i_so and t_a within
1 % of an independent converged finite-volume solution at every default
stand-off (``tests/data/bare_fv_reference.json``; at 400 gas elements and
0.55 mm air the largest errors are 0.70 %, 0.86 % and 0.94 %; 300 gas
elements leave i_so 1.1 % off at 0.1 m); the merge floor is the 300-element
one divided by the refinement."""


IMPLICIT_WET_MERGE_DT = 1e-7
"""The wet shell's merge floor [s] with ``SolverSettings.implicit_stiffness`` (its fast setting, at the paper and
the default mesh): the step no longer follows the elastic limit, so the floor that keeps elements from thinning
without bound is set against the Bagnold limit (at the default mesh 0.70 % from the converged ladder, 0.81 % on
the former 100 + 600, ``tests/test_implicit_stiffness.py``)."""


def charge_radius(mass, density):
    """Radius of a sphere of explosive [m]: (3 M / 4πρ)^{1/3}."""
    return (3.0 * mass / (4.0 * math.pi * density)) ** (1.0 / 3.0)


def air_outer_radius(r_far):
    """Outer radius [m] of the bare charge's air for a farthest gauge at ``r_far``: far enough that
    the shock reflected at the edge cannot come back to that gauge before its negative phase ends."""
    return r_far + max(0.6, 0.6 * r_far)


BARE_TAIL_TIME_SCALED = 9e-3 / 0.454 ** (1.0 / 3.0)
"""The bare record lasts at least this × W^{1/3} [s kg^-1/3] (9 ms for 0.454 kg): the products bubble's
over-expansion and re-collapse, which keep changing I_s near the charge, are over by then."""

BARE_TAIL_TRAVEL = 16.0
"""...and at least this many acoustic transit times r_far/c_0 to the farthest gauge (49 ms at 1.06 m).  After
the negative phase a static overpressure of tens of Pa remains at every gauge, decaying as ~1/t²; what it adds
after a record of length T falls as 1/T: after 12 ms it would still add ~1.7 % of I_s at 0.9 m, after 49 ms
~0.4 %.  Both bounds scale with W^{1/3} (Hopkinson-Cranz)."""


BARE_MERGE_TIME_FRACTION = 5e-5
"""Bare charge: elements whose stable step falls below this × t are merged (besides the fixed floor).  In
the late phase the hot air swept against the products thins to steps of ~70 ns, which would set the step of
the whole record; at 5e-5 t the floor stays far below the steps of the elements at the air shock."""

DEFAULT_T_END = 0.1
"""The charges' default time limit [s] (the bare charge's default is its record)."""

AIR_UNIFORM_EXTENT = 1.15
"""The bare charge's air is uniform out to this × the farthest gauge's radius (a proportion, so that a
Hopkinson-Cranz scaled scene has a scaled mesh)."""

AIR_GROWTH = 1.03
"""Beyond the farthest gauge the air elements grow by this factor each, out to where no reflection can come
back within the record: a few hundred elements instead of metres of fine ones."""


def bare_record_end(charge_mass, r_far, air=AIR_SECTION5):
    """End of the bare charge's record [s]: long enough that the rest of I_s (Eq. 5.7) is negligible."""
    c_air = ambient_sound_speed(air.density, air.specific_energy, air.gamma)
    return max(BARE_TAIL_TIME_SCALED * charge_mass ** (1.0 / 3.0), BARE_TAIL_TRAVEL * r_far / c_air)


def _growing_air(r_uniform, width, r_far, t_record, air):
    """Widths of the air elements beyond ``r_uniform``, each ``AIR_GROWTH`` × the last, out to r_far + 0.6 c_0
    t_record: a wave reflected at the outer surface cannot return to the farthest gauge within the record."""
    c_air = ambient_sound_speed(air.density, air.specific_energy, air.gamma)
    r_outer = r_far + 0.6 * c_air * t_record
    widths = []
    r = r_uniform
    while r < r_outer:
        width *= AIR_GROWTH
        widths.append(width)
        r += width
    return np.asarray(widths)


def bare_air_nodes(r_charge, r_far, n_uniform, t_record, air=AIR_SECTION5):
    """Air node radii of the bare charge: ``n_uniform`` equal elements to AIR_UNIFORM_EXTENT r_far, then growing by
    ``AIR_GROWTH`` per element (:func:`_growing_air`)."""
    r_uniform = AIR_UNIFORM_EXTENT * r_far
    widths = _growing_air(r_uniform, (r_uniform - r_charge) / n_uniform, r_far, t_record, air)
    return np.concatenate([np.linspace(r_charge, r_uniform, n_uniform + 1), r_uniform + np.cumsum(widths)])


def air_element_count(spacing, standoffs=DEFAULT_STANDOFFS, charge_mass=CHARGE_MASS, density=TNT_SECTION5.density,
                 shell_thickness=SHELL_THICKNESS):
    """Air elements of the bare charge at initial width ``spacing`` [m] out to just beyond the farthest gauge
    (the uniform part; :func:`bare_air_nodes` adds the growing elements beyond)."""
    r_charge = charge_radius(charge_mass, density)
    r_uniform = AIR_UNIFORM_EXTENT * (r_charge + shell_thickness + max(standoffs))
    return max(1, int(math.ceil((r_uniform - r_charge) / spacing - 1e-9)))


def _sand_for(shell, rho_init, e, overrides):
    base = DRY_SAND_SECTION5 if shell == "dry" else WET_SAND_SECTION5
    changes = dict(overrides)
    if rho_init is not None:
        changes["rho_init"] = rho_init
    if e is not None:
        changes["e"] = e
    return base.replace(**changes)


MAX_GAUGES = 10_000
T_BIN_MAX_FRACTION = 1.0 / 2.0
"""Largest output interval as a fraction of the earliest possible arrival at the nearest gauge
(:func:`front_speed_bound`): coarser bins average the pulse away (a 1 s bin gives a
wet p_peak of kPa instead of 139 MPa).  The bound on the front speed is loose (the products'
escape speed grows as (γ - 1)^(-1/2): about 20 times the real arrival speed at γ = 1.1), so
half of it still leaves the default 1 µs bins valid for every γ above about 1.02."""
MAX_CHARGE_MASS = 1000.0
"""Largest charge mass [kg] accepted."""


def front_speed_bound(tnt, air=None):
    """An upper bound on the speed of the fastest front [m s-1]: the products' escape speed 2 c0/(γ - 1)
    (c0² = γ(γ-1)E, the initial sound speed); in air, the strong shock ahead of that piston, (γ_a + 1)/2
    times it.  Used for the earliest possible arrival at a gauge."""
    c0 = math.sqrt(tnt.gamma * (tnt.gamma - 1.0) * tnt.specific_energy)
    u_escape = 2.0 * c0 / (tnt.gamma - 1.0)
    return u_escape * (0.5 * (air.gamma + 1.0) if air is not None else 1.0)


def _checked_standoffs(standoffs):
    """The stand-offs: a non-empty sequence (or one number) of positive, finite, distinct reals; sorted."""
    standoffs = np.asarray(check_numbers("standoffs", standoffs, 0.0, math.inf, low_open=True, high_open=True))
    if standoffs.size > MAX_GAUGES:
        raise ValueError(f"standoffs: {standoffs.size} gauges, more than the {MAX_GAUGES} accepted")
    if np.any(np.diff(np.sort(standoffs)) == 0.0):
        raise ValueError(f"standoffs={standoffs.tolist()!r} must be distinct")
    return np.sort(standoffs)


def _checked_mesh(shell, n_elements_gas, n_elements_sand, n_elements_air):
    """The element counts (``DEFAULT_MESH[shell]`` where not given), checked."""
    mesh = DEFAULT_MESH[shell]
    n_elements_gas = mesh.n_elements_gas if n_elements_gas is None else n_elements_gas
    n_elements_sand = mesh.n_elements_sand if n_elements_sand is None else n_elements_sand
    check_int("n_elements_gas", n_elements_gas, 2, 100_000)
    if shell != "bare" or n_elements_sand:
        # a sweep passes one sand mesh to every shell: bare checks it and has no sand
        check_int("n_elements_sand", n_elements_sand, 2, 100_000)
    if n_elements_air is not None:
        if shell != "bare":
            raise ValueError(f"n_elements_air={n_elements_air!r} applies only to shell='bare'")
        check_int("n_elements_air", n_elements_air, 2, 1_000_000)
    return n_elements_gas, n_elements_sand


def _checked_materials(shell, tnt, air, rho_init, e, sand_overrides):
    """The products (p_a = 0 for bare) and the shell's sand (None for bare), checked."""
    if shell == "bare":
        if sand_overrides or rho_init is not None or e is not None:
            raise ValueError("rho_init, e and sand parameters do not apply to shell='bare'")
        tnt = tnt.replace(ambient_pressure=0.0)
        air.validate(prefix="air.")
        sand = None
    else:
        unknown = set(sand_overrides) - set(SandParameters.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown charge parameter(s) {sorted(unknown)}")
        if rho_init is not None:
            rho_init = check_number("rho_init", rho_init)
        if e is not None:
            e = check_number("e", e)
        sand = _sand_for(shell, rho_init, e, sand_overrides).validate()
    tnt.validate(prefix="tnt.")
    return tnt, sand


def _charge_bodies(shell, tnt, sand, air, radii, counts, viscosities):
    """TNT products from the centre, then the sand shell or the air."""
    r_charge, r_shell, air_nodes = radii
    n_elements_gas, n_elements_sand, n_elements_air = counts
    gas_viscosity, sand_viscosity = viscosities
    tnt_nodes = np.linspace(0.0, r_charge, n_elements_gas + 1)
    bodies = [Body("tnt", tnt, tnt_nodes, 0.0, viscosity=gas_viscosity, density=tnt.density,
                   specific_energy=tnt.specific_energy, fixed_first_node=True)]
    if shell == "bare":
        bodies.append(Body("air", air, air_nodes, 0.0, viscosity=gas_viscosity, density=air.density,
                           specific_energy=air.specific_energy, fixed_last_node=True))
    else:
        sand_nodes = np.linspace(r_charge, r_shell, n_elements_sand + 1)
        bodies.append(Body("sand", sand, sand_nodes, 0.0, viscosity=sand_viscosity, density=sand.smeared_density))
    return bodies


MIN_CHARGE_DENSITY, MAX_CHARGE_DENSITY = 100.0, 5000.0
"""Range of charge densities accepted [kg m-3]: low-density blasting agents to the densest explosives."""


def _checked_scene_inputs(shell, standoffs, charge_mass, tnt, gamma, shell_thickness, counts, output,
                          charge_density=None):
    """Shell, sorted stand-offs, products (with ``gamma`` and ``charge_density``), mesh counts and output
    settings, checked in order."""
    t_bin, t_end, stop, n_snapshots = output
    check_choice("shell", shell, SHELLS)
    standoffs = _checked_standoffs(standoffs)
    check_range("charge_mass", charge_mass, 0.0, MAX_CHARGE_MASS)
    if not isinstance(tnt, GasParameters):
        raise ValueError(f"tnt={tnt!r} must be GasParameters")
    if gamma is not None:
        tnt = tnt.replace(gamma=check_range("gamma", gamma, 1.0, 5.0))
    if charge_density is not None:
        tnt = tnt.replace(density=check_range("charge_density", charge_density, MIN_CHARGE_DENSITY,
                                              MAX_CHARGE_DENSITY, low_open=False))
    check_range("shell_thickness", shell_thickness, 0.0, 10.0, low_open=(shell != "bare"))
    n_elements_gas, n_elements_sand = _checked_mesh(shell, *counts)
    check_positive("t_bin", t_bin)
    if t_end is not None:
        check_positive("t_end", t_end)
    check_choice("stop", stop, ("scene", "time"))
    check_int("n_snapshots", n_snapshots, 0, 10_000)
    return standoffs, tnt, n_elements_gas, n_elements_sand


def _checked_timing(shell, tnt, air, standoffs, shell_thickness, t_bin, t_end, stop):
    """``t_bin`` against the earliest arrival at the nearest gauge; with ``stop="scene"`` the farthest gauge
    must be reachable before ``t_end``.  Returns the earliest possible arrival at the farthest gauge [s]."""
    speed = front_speed_bound(tnt, air if shell == "bare" else None)
    t_first = (shell_thickness + standoffs[0]) / speed
    if t_bin > T_BIN_MAX_FRACTION * t_first:
        raise ValueError(f"t_bin={t_bin!r} s must be at most 1/{1 / T_BIN_MAX_FRACTION:g} of the earliest arrival "
                         f"at the nearest gauge (stand-off {standoffs[0]:g} m: {t_first:.3g} s at "
                         f"{speed:.4g} m s-1), i.e. in (0, {T_BIN_MAX_FRACTION * t_first:.3g}] s")
    t_last = (shell_thickness + standoffs[-1]) / speed
    if stop == "scene" and t_last >= t_end:
        raise ValueError(f"standoffs: the farthest gauge ({standoffs[-1]:g} m) cannot be reached before "
                         f"t_end={t_end:g} s (the fastest front, {speed:.4g} m s-1, needs {t_last:.3g} s); "
                         f"raise t_end or bring the gauges closer")
    return t_last


def _checked_viscosities_and_air(gas_viscosity, sand_viscosity, air):
    check_viscosity("gas_viscosity", gas_viscosity)
    check_viscosity("sand_viscosity", sand_viscosity)
    check_instance("air", air, GasParameters, "GasParameters")


def _checked_size(shell, standoffs, counts, output, radii):
    """The mesh, bins and snapshots must fit in memory (ValueError naming what sets the size)."""
    n_elements_gas, n_elements_sand, n_elements_air = counts
    t_bin, n_snapshots = output
    n_el = n_elements_gas + (n_elements_air if shell == "bare" else n_elements_sand)
    n_bins = int(math.ceil(5e-3 / t_bin))
    estimate = mesh_bytes(n_el, 2) + recorder_bytes(n_el, n_bins, standoffs.size, 4 * n_snapshots)
    if shell == "bare":
        what = (f"standoffs={_short(standoffs)} m (the farthest needs {n_elements_air} air elements to "
                f"r={AIR_UNIFORM_EXTENT * radii[1]:.4g} m and beyond), n_elements_gas={n_elements_gas}")
    else:
        what = f"n_elements_gas={n_elements_gas}, n_elements_sand={n_elements_sand}, {standoffs.size} standoffs"
    check_memory(estimate, f"{what}, n_snapshots={n_snapshots}, t_bin={t_bin:g} s ({n_bins} bins)")


def _short(values, most=6):
    """A list for a message, at most ``most`` entries."""
    shown = ", ".join(f"{v:g}" for v in values[:most])
    return f"[{shown}{', ...' if len(values) > most else ''}]"


def _air_count_and_settings(shell, standoffs, charge_mass, tnt_density, shell_thickness, counts, settings, cfl,
                            wall_time_limit=None):
    """The air element count (bare; 0 otherwise) and the solver settings, checked.

    Without ``settings`` the merge floor is ``DEFAULT_MESH[shell].merge_dt``
    divided by the refinement over the default mesh, so that refining
    refines the solution instead of merging it back, and the CFL is
    ``DEFAULT_MESH[shell].cfl``.
    """
    n_elements_gas, n_elements_sand, n_elements_air = counts
    default = DEFAULT_MESH[shell]
    if shell == "bare":
        n_air_default = air_element_count(default.air_spacing, standoffs, charge_mass, tnt_density, shell_thickness)
        n_elements_air = n_air_default if n_elements_air is None else n_elements_air
        refinement = max(n_elements_gas / default.n_elements_gas, n_elements_air / n_air_default)
    else:
        refinement = max(n_elements_gas / default.n_elements_gas, n_elements_sand / default.n_elements_sand)
        n_elements_air = 0
    if settings is None:
        settings = SolverSettings(merge_dt=default.merge_dt / refinement, cfl=default.cfl)
    check_instance("settings", settings, SolverSettings, "a SolverSettings (or None)")
    if cfl is not None:
        settings = settings.replace(cfl=cfl)
    if wall_time_limit is not None:
        settings = settings.replace(wall_time_limit=wall_time_limit)
    settings.validate()
    return n_elements_air, settings


def _charge_recorder(shell, gauge_r, air, t_bin, n_snapshots):
    """Gauges at ``gauge_r`` (sand: on the shell; bare: on whichever gas is there), fronts and snapshots."""
    return Recorder(t_bin=t_bin, n_bins=int(math.ceil(5e-3 / t_bin)), gauge_r=gauge_r.copy(),
                    gauge_body=np.full(gauge_r.size, -1 if shell == "bare" else 1, dtype=np.int64),
                    snap_every=max(1, int(round(4e-3 / t_bin / max(n_snapshots, 1)))) if n_snapshots else 0,
                    n_snap=4 * n_snapshots, p_gauge_ambient=air.pressure if shell == "bare" else 0.0)


def build_charge(
    shell="wet",
    standoffs=DEFAULT_STANDOFFS,
    *,
    charge_mass=CHARGE_MASS,
    tnt=TNT_SECTION5,
    gamma=None,
    charge_density=None,
    shell_thickness=SHELL_THICKNESS,
    rho_init=None,
    e=None,
    n_elements_gas=None,
    n_elements_sand=None,
    n_elements_air=None,
    air=AIR_SECTION5,
    gas_viscosity=None,
    sand_viscosity=None,
    settings=None,
    cfl=None,
    t_bin=1e-6,
    t_end=None,
    n_snapshots=40,
    stop="scene",
    wall_time_limit=None,
    **sand_overrides,
):
    """Set up a §5 charge scene: a configured :class:`~sandsim.solver.integrate.Problem`, nothing run yet.

    Parameters
    ----------
    shell : "bare", "dry" or "wet"
    standoffs : stand-offs s [m] of the gauges, measured from the undeformed
        outer shell surface, r_g = r_charge + shell_thickness + s
    charge_mass : charge mass W [kg TNT] (0.454), in (0, 1000]
    tnt : :class:`GasParameters` of the detonation products (ρ = 1600, E = 4.2 MJ/kg)
    gamma : ratio of specific heats of the products (default 1.4, which
        reproduces the paper's §5 numbers; the paper does not state it)
    charge_density : density of the charge [kg m-3] (default ``tnt.density``,
        1600), in [100, 5000]; with the mass it sets the charge radius
    shell_thickness : h [m] (0.12); for ``bare`` it only places the gauges
    rho_init, e : packing ρ̄_init and restitution e of the shell (sweepable)
    n_elements_gas, n_elements_sand : elements in the TNT and the shell
        (default ``DEFAULT_MESH[shell]``: dry 25 + 400, wet 100 + 700, bare 400 gas;
        the paper's mesh is 100 + 400)
    n_elements_air : air elements for ``bare`` (default: 0.55 mm spacing)
    gas_viscosity, sand_viscosity : :class:`ArtificialViscosity` coefficients (default
        ``DEFAULT_MESH[shell]``'s: (0.2, 2.0); dry (0.1, 1.0))
    settings / cfl : solver settings; t_bin : output interval [s]
    t_end : time limit [s] (default 0.1; bare with ``stop="scene"``: its
        record, :func:`bare_record_end`); reaching it before the stop criterion
        is an error unless ``stop="time"``
    stop : ``"scene"`` (default) ends the run when every gauge has seen the
        sand's trailing edge pass (shells) or at the end of the record past
        the negative phase and the bubble's re-collapse (bare,
        :func:`bare_record_end`); ``"time"`` runs to ``t_end`` regardless, for studies that
        compare runs at one instant.  A gauge the load has not reached by then
        reports NaN for its times, peaks and impulses; a load or phase that has
        not ended by then is integrated to the end of the record
    wall_time_limit : the run's wall-clock limit [s] (overrides
        ``settings.wall_time_limit``, default 3600 s)
    sand_overrides : any other :class:`SandParameters` field (kappa, diameter, ...)

    Every input is checked before anything is built (ValueError naming it,
    its value and the valid range): ``t_bin`` must be at most 1/20 of the
    earliest possible arrival at the nearest gauge (:func:`front_speed_bound`);
    so is the run's size: one that would need more memory, more than
    ``max_steps`` steps or longer than the wall-clock limit (estimated from
    the earliest arrival at the farthest gauge and the initial stable step,
    :func:`~sandsim.solver.integrate.check_budget`) is refused.
    """
    standoffs, tnt, n_elements_gas, n_elements_sand = _checked_scene_inputs(
        shell, standoffs, charge_mass, tnt, gamma, shell_thickness, (n_elements_gas, n_elements_sand, n_elements_air),
        (t_bin, t_end, stop, n_snapshots), charge_density)
    r_charge = charge_radius(charge_mass, tnt.density)
    gauge_r = r_charge + shell_thickness + standoffs
    n_elements_air, settings = _air_count_and_settings(shell, standoffs, charge_mass, tnt.density, shell_thickness,
                                                       (n_elements_gas, n_elements_sand, n_elements_air), settings, cfl,
                                                       wall_time_limit)
    gas_viscosity = DEFAULT_MESH[shell].gas_viscosity if gas_viscosity is None else gas_viscosity
    sand_viscosity = DEFAULT_MESH[shell].sand_viscosity if sand_viscosity is None else sand_viscosity
    _checked_viscosities_and_air(gas_viscosity, sand_viscosity, air)
    tnt, sand = _checked_materials(shell, tnt, air, rho_init, e, sand_overrides)
    t_record = bare_record_end(charge_mass, gauge_r[-1], air) if shell == "bare" else None
    if t_end is None:
        t_end = t_record if (shell == "bare" and stop == "scene") else DEFAULT_T_END
    n_uniform = n_elements_air
    if shell == "bare":
        # the air reaches as far as the record (or the fixed-time run) needs, no farther
        air_span = t_end if stop == "time" else t_record
        r_uniform = AIR_UNIFORM_EXTENT * gauge_r[-1]
        n_elements_air += _growing_air(r_uniform, (r_uniform - r_charge) / n_uniform, gauge_r[-1], air_span,
                                       air).size
    _checked_size(shell, standoffs, (n_elements_gas, n_elements_sand, n_elements_air), (t_bin, n_snapshots),
                  (r_charge, gauge_r[-1]))
    air_nodes = bare_air_nodes(r_charge, gauge_r[-1], n_uniform, air_span, air) if shell == "bare" else None
    radii = (r_charge, r_charge + shell_thickness, air_nodes)
    t_arrival_last = _checked_timing(shell, tnt, air, standoffs, shell_thickness, t_bin, t_end, stop)
    if shell == "bare" and stop == "scene" and t_record > t_end:
        raise ValueError(f"t_end={t_end!r} s is shorter than the bare charge's record ({t_record:.3g} s, "
                         f"bare_record_end); valid: t_end >= {t_record:.3g} s")
    mesh = build_mesh(_charge_bodies(shell, tnt, sand, air, radii, (n_elements_gas, n_elements_sand, n_elements_air),
                                     (gas_viscosity, sand_viscosity)), spherical=True)
    recorder = _charge_recorder(shell, gauge_r, air, t_bin, n_snapshots)
    if stop == "time":
        stop_mode = K.STOP_TIME
    elif shell == "bare":
        # a fixed record (bare_record_end): its end is checked against the negative phases after the run
        stop_mode = K.STOP_TIME
        t_end = t_record
    else:
        stop_mode = K.STOP_TRAILING_EDGE
    # the outer body (sand or air) in the original numbering: snapshots stay on it
    orig_nodes = mesh.nodes.x[mesh.body_nodes(1)]
    scene = dict(
        shell=shell, standoffs=standoffs, gauge_r=gauge_r, charge_mass=charge_mass, tnt=tnt, sand=sand, air=air,
        shell_thickness=shell_thickness, r_charge=r_charge, n_elements_gas=n_elements_gas,
        n_elements_sand=n_elements_sand, n_elements_air=n_elements_air, gas_viscosity=gas_viscosity,
        sand_viscosity=sand_viscosity, t_bin=t_bin, n_el=mesh.n_elements, orig_out=mesh.body_elements(1),
        r0_out=0.5 * (orig_nodes[:-1] + orig_nodes[1:]), energy0=_total_energy(mesh),
        vol_gas0=float(np.sum(mesh.elements.vol[mesh.body_elements(0)])), stop=stop, t_record=t_record,
    )
    problem = Problem(mesh, settings, recorder, stop_mode, t_end=t_end, dt_first=0.5 * initial_stable_step(mesh),
                      dt_max=t_bin, scene=scene,
                      merge_time_fraction=BARE_MERGE_TIME_FRACTION if shell == "bare" else 0.0,
                      t_estimate=None if stop == "time" else t_arrival_last)
    check_budget(problem, f"standoffs={_short(standoffs)} m (shell={shell}, {mesh.n_elements} elements, "
                          f"t_end={t_end:g} s)")
    return problem


def _final_fronts(problem, n_used):
    """The fronts per output interval; the run ends inside the last one, so that bin takes the final state."""
    mesh = problem.mesh
    fronts = problem.recorder.front_bins[:, :n_used].copy()
    x_end = mesh.nodes.x
    left = mesh.elements.left
    bodies = mesh.bodies
    fronts[K.FRONT_GAS, -1] = x_end[left[bodies.last_el[0]] + 1]
    fronts[K.FRONT_TRAILING, -1] = x_end[left[bodies.first_el[1]]]
    fronts[K.FRONT_LEADING, -1] = x_end[left[bodies.last_el[1]] + 1]
    if problem.scene["shell"] == "bare":
        k_peak = bodies.first_el[1] + int(np.argmax(mesh.elements.p_gas[mesh.body_elements(1)]))
        fronts[K.FRONT_SHOCK, -1] = 0.5 * (x_end[left[k_peak]] + x_end[left[k_peak] + 1])
    return fronts


def _per_standoff(values, units, long_name):
    return xr.DataArray(np.asarray(values, dtype=float), dims="standoff", attrs=dict(units=units, long_name=long_name))


def _trace(values, units, long_name):
    return xr.DataArray(values, dims=("standoff", "time"), attrs=dict(units=units, long_name=long_name))


def _series(values, units, long_name):
    return xr.DataArray(values, dims="time", attrs=dict(units=units, long_name=long_name))


def _scalar(value, units, long_name):
    return xr.DataArray(float(value), attrs=dict(units=units, long_name=long_name))


def _charge_energy_error(problem, stats):
    """(total energy + work against p_a - initial energy) / initial energy."""
    mesh, scene = problem.mesh, problem.scene
    energy1 = _total_energy(mesh, stats["energy"])
    vol_gas1 = float(np.sum(mesh.elements.vol[mesh.body_elements(0)]))
    work_ambient = scene["tnt"].ambient_pressure * (vol_gas1 - scene["vol_gas0"])
    return (energy1 + work_ambient - scene["energy0"]) / scene["energy0"]


TAIL_FRACTION = 0.1
"""The bare charge's I_s remainder is estimated from the last this fraction of the record."""


def _bare_variables(problem, time, p_s, p_d, fronts, t_arr, t_dep):
    scene, state = problem.scene, problem.recorder.gauge_state
    t_neg = _unset_to_nan(state[K.G_T_NEGATIVE_END], time=True)
    arrived = np.isfinite(t_arr)
    t_so, _, i_s_positive = _positive_phase(time, p_s, p_d, scene["t_bin"], arrived)
    # impulses from an arrival that has not happened within the record (stop="time" before it) are undefined
    i_s = np.where(arrived, state[K.G_IMPULSE], np.nan)
    i_so = np.where(arrived, state[K.G_I_SO], np.nan)
    i_so_negative = np.where(arrived, state[K.G_I_SO_NEGATIVE], np.nan)
    n_tail = max(1, int(round(TAIL_FRACTION * p_d.shape[1])))
    tail = p_d[:, -n_tail:].sum(axis=1) * scene["t_bin"]
    return dict(
        r_shock=_series(fronts[K.FRONT_SHOCK], "m", "radius of the air shock (peak air pressure)"),
        p_so_peak=_per_standoff(np.where(arrived, _unset_to_nan(state[K.G_PS_PEAK]), np.nan), "Pa",
                                "largest side-on overpressure above ambient, sampled every step at the station, "
                                "not an interval average"),
        t_p_so_peak=_per_standoff(np.where(arrived, _unset_to_nan(state[K.G_PS_PEAK_T], time=True), np.nan), "s",
                                  "time of p_so_peak"),
        i_so=_per_standoff(i_so, "Pa s",
                           "side-on positive-phase impulse: integral of the overpressure from t_arrival to its first "
                           "zero crossing (t_positive_end; the end of the record if none), summed every step"),
        i_so_negative=_per_standoff(i_so_negative, "Pa s",
                                    "side-on negative-phase impulse: integral of the overpressure from t_positive_end "
                                    "to t_negative_end (the end of the record if none), summed every step"),
        t_so_arrival=_per_standoff(t_so, "s", "shock arrival time (overpressure first reaches half its peak, from the "
                                              "interval averages)"),
        I_s=_per_standoff(i_s, "Pa s",
                          "stagnation impulse, Eq. 5.7: integral of the stagnation overpressure p_d from t_arrival to "
                          "the end of the record (bare_record_end: past the negative phase and the bubble's "
                          "re-collapse; summed every step from t = 0, before t_arrival the overpressure is below 1e-3 "
                          "of ambient)"),
        I_s_tail=_per_standoff(tail, "Pa s",
                               f"integral of p_d over the last {TAIL_FRACTION:g} of the record: the scale of the "
                               "remainder of I_s beyond the record"),
        I_s_positive=_per_standoff(i_s_positive, "Pa s",
                                   "stagnation impulse over the positive phase (interval averages from arrival to the "
                                   "first negative overpressure, or to the end of the record)"),
        t_arrival=_per_standoff(t_arr, "s", "arrival time of the air shock: overpressure first above 1e-3 of ambient"),
        t_departure=_per_standoff(t_dep, "s", "end of the positive phase (first negative overpressure)"),
        t_positive_end=_per_standoff(t_dep, "s", "end of the positive phase (first negative overpressure)"),
        t_negative_end=_per_standoff(t_neg, "s", "end of the negative phase (overpressure back to >= 0)"),
        p_avg=_per_standoff(i_s_positive / (t_dep - t_arr), "Pa",
                            "average stagnation overpressure over the positive phase, I_s_positive/(t_positive_end - "
                            "t_arrival)"),
    )


def _unset_to_nan(row, time=False):
    """A gauge state row with its unset marks as NaN: PEAK_UNSET in a peak row, -1 in a ``time`` row."""
    values = row.copy()
    values[(values < 0.0) if time else (values <= K.PEAK_UNSET)] = np.nan
    return values


def _sand_variables(problem, fronts, mass_bins, t_arr, t_dep, impulse):
    mesh, scene = problem.mesh, problem.scene
    sand, gauge_r = scene["sand"], scene["gauge_r"]
    sl_out = mesh.body_elements(1)
    nodes_out = mesh.body_nodes(1)
    el = mesh.elements
    sand_momentum = float(np.sum(mesh.nodes.mass[nodes_out] * mesh.nodes.v[nodes_out]))
    sand_mass = float(np.sum(el.mass[sl_out]))
    rho_bar = np.array([relative_density(v, v0, sand.rho_init, sand.rho_crit) for v, v0 in zip(el.vol[sl_out],
                                                                                                el.vol0[sl_out])])
    mean_speed = abs(sand_momentum / np.sum(el.mass[sl_out]))
    return dict(
        r_trailing=_series(fronts[K.FRONT_TRAILING], "m", "inner (trailing) radius of the sand"),
        r_leading=_series(fronts[K.FRONT_LEADING], "m", "outer (leading) radius of the sand"),
        I_s=_per_standoff(impulse, "Pa s", "sand impulse, integral of p_d from arrival to departure (Eq. 5.5; to the "
                                                      "end of the record if the sand has not departed)"),
        p_avg=_per_standoff(impulse / (t_dep - t_arr), "Pa", "average pressure I_s/(t_e - t_a) (Eq. 5.6)"),
        t_arrival=_per_standoff(t_arr, "s", "arrival time of the sand's leading edge at the gauge"),
        t_departure=_per_standoff(t_dep, "s", "departure time of the sand's trailing edge from the gauge"),
        sand_momentum=_scalar(sand_momentum, "kg m s-1 sr-1", "radial momentum of the sand per steradian at the end"),
        mass_flux_ratio=_per_standoff(mass_bins.sum(axis=1) * gauge_r**2 / sand_mass, "1",
                                      "mass that crossed the gauge (integral of rho v dt r_g^2) over the sand mass"),
        momentum_ratio=_per_standoff(impulse * gauge_r**2 / sand_momentum, "1",
                                     "I_s r_g^2 over the sand's radial momentum per steradian"),
        sand_mass=_scalar(sand_mass, "kg sr-1", "sand mass per steradian"),
        rel_density_final_min=_scalar(rho_bar.min(), "1", "smallest relative density in the shell at the end"),
        rel_density_final_max=_scalar(rho_bar.max(), "1", "largest relative density in the shell at the end"),
        eta_A5=_scalar(grain_temperature_ratio(sand.diameter, mean_speed / scene["shell_thickness"], sand.rho_init,
                                               sand.e, mean_speed),
                       "1", "grain-temperature validity ratio eta, Eq. A.5 (sqrt(T0) = mean sand speed, rate = "
                            "speed/h)"),
    )


def _profile_variables(problem):
    """Profiles of the outer body on its undeformed radius: ``rel_density`` (sand) or ``density`` (air)."""
    recorder, scene = problem.recorder, problem.scene
    bare = scene["shell"] == "bare"
    n_snap = int(recorder.snap_count[0])
    orig_out = scene["orig_out"]
    # one name per meaning across scenes: rel_density is the solid volume fraction (1); the air's
    # snapshots are a mass density (kg m-3)
    density = recorder.snap_rho[:n_snap, orig_out]
    if bare:
        shown = dict(density=xr.DataArray(density, dims=("snapshot", "R"), attrs=dict(
            units="kg m-3", long_name="mass density of the air")))
    else:
        shown = dict(rel_density=xr.DataArray(density, dims=("snapshot", "R"), attrs=dict(
            units="1", long_name="relative density of the sand (solid volume fraction, Eq. 3.24)")))
    return dict(
        **shown,
        radius=xr.DataArray(recorder.snap_x[:n_snap, orig_out], dims=("snapshot", "R"), attrs=dict(
            units="m", long_name="current radius of the element centre")),
        velocity=xr.DataArray(recorder.snap_v[:n_snap, orig_out], dims=("snapshot", "R"), attrs=dict(
            units="m s-1", long_name="radial velocity of the element centre")),
    )


def _charge_variables(problem, stats, time, n_used):
    scene, recorder = problem.scene, problem.recorder
    bare = scene["shell"] == "bare"
    gauge_bins = recorder.gauge_bins[:, :n_used]
    p_s = gauge_bins[0::3] / scene["t_bin"]
    p_d = gauge_bins[1::3] / scene["t_bin"]
    fronts = _final_fronts(problem, n_used)
    data = dict(
        p_s=_trace(p_s, "Pa", "static pressure -sigma_kk/3 at the gauge (Eq. 5.3), averaged over the output interval"
                   + ("; overpressure above ambient" if bare else "")),
        p_d=_trace(p_d, "Pa", "stagnation pressure p_s + rho_c v^2 at the gauge (Eq. 5.4, mixture density), averaged "
                              "over the output interval"),
        p_s_peak=_per_standoff(_unset_to_nan(recorder.gauge_state[K.G_PS_PEAK]), "Pa",
                               "largest static pressure p_s of the element at the station (Eq. 5.3), sampled every "
                               "step at the station, not an interval average" + ("; overpressure" if bare else "")),
        t_p_s_peak=_per_standoff(_unset_to_nan(recorder.gauge_state[K.G_PS_PEAK_T], time=True), "s",
                                 "time of p_s_peak"),
        p_d_peak=_per_standoff(_unset_to_nan(recorder.gauge_state[K.G_PD_PEAK]), "Pa",
                               "largest stagnation pressure p_s + rho_c v^2 of the element at the station (Eq. 5.4, "
                               "mixture density), sampled every step at the station, not an interval average"
                               + ("; overpressure" if bare else "")),
        t_p_d_peak=_per_standoff(_unset_to_nan(recorder.gauge_state[K.G_PD_PEAK_T], time=True), "s",
                                 "time of p_d_peak"),
        r_gas=_series(fronts[K.FRONT_GAS], "m", "outer radius of the detonation products"),
        energy_balance_error=_scalar(_charge_energy_error(problem, stats), "1",
                                     "(total energy + work against p_a - initial energy) / initial energy"),
        energy_initial=_scalar(scene["energy0"], "J sr-1", "initial total energy per steradian"),
    )
    gauge_state = recorder.gauge_state
    t_arr = _unset_to_nan(gauge_state[K.G_T_ARRIVAL], time=True)
    t_dep = _unset_to_nan(gauge_state[K.G_T_DEPARTURE], time=True)
    if bare:
        # before the shock arrives the station samples ambient air: its peaks are round-off, not a load
        for name in ("p_s_peak", "t_p_s_peak", "p_d_peak", "t_p_d_peak"):
            data[name].values[np.isnan(t_arr)] = np.nan
        data.update(_bare_variables(problem, time, p_s, p_d, fronts, t_arr, t_dep))
    else:
        # Eq. 5.5 from an arrival that has not happened within the record (stop="time" before it) is undefined
        impulse = np.where(np.isfinite(t_arr), gauge_state[K.G_IMPULSE], np.nan)
        data.update(_sand_variables(problem, fronts, gauge_bins[2::3], t_arr, t_dep, impulse))
        data.update(_split_peaks(time, p_d, gauge_bins[2::3], t_arr, t_dep))
    data.update(_quality_variables(problem, stats, time, p_d, t_arr, t_dep, data))
    data.update(_profile_variables(problem))
    return data


def _load_window(time, t_arr, t_dep):
    """Output intervals whose centres lie in [t_arrival, t_departure] (to the end of the record where the load
    has not ended); all False where it never arrived."""
    t_end = np.where(np.isfinite(t_dep), t_dep, np.inf)
    return (time[None, :] >= t_arr[:, None]) & (time[None, :] <= t_end[:, None])


def _quality_variables(problem, stats, time, p_d, t_arr, t_dep, data):
    """Per-gauge roughness of p_d over the load, steps over the CFL minimum, and the per-gauge quality flag."""
    from . import flags

    window = _load_window(time, t_arr, t_dep)
    roughness = np.array([flags.trace_roughness(p_d[g, window[g]]) for g in range(p_d.shape[0])])
    # build_charge starts at half the stable step of the initial mesh
    over_cfl = flags.steps_over_cfl_minimum(stats["n_steps"], stats["time"], problem.settings.cfl,
                                            2.0 * problem.dt_first)
    eta = float(data["eta_A5"]) if "eta_A5" in data else math.nan
    flag = np.array([flags.quality_flag(roughness=r, eta=eta, steps_over_cfl=over_cfl) for r in roughness],
                    dtype=np.int32)
    flag_attrs = flags.flag_attributes()
    flag_attrs["long_name"] = "quality flag of the gauge (bit field; 0: no condition met)"
    flag_attrs["comment"] += ("; per gauge: rough_trace from trace_roughness, eta_not_small from eta_A5 (sand), "
                              "far_over_cfl_minimum from steps_over_cfl_minimum (the run's)")
    return dict(
        trace_roughness=_per_standoff(roughness, "1", "rms change of p_d between output intervals over its mean, "
                                                      "over the load (t_arrival to t_departure; 0: smooth, ~1: "
                                                      "rattles); NaN where nothing arrived or the load passed within "
                                                      "one output interval"),
        steps_over_cfl_minimum=_scalar(over_cfl, "1", "steps taken / steps at CFL x the stable step of the initial "
                                                      "mesh over the run"),
        quality_flag=xr.DataArray(flag, dims="standoff", attrs=flag_attrs),
    )


def _split_peaks(time, p_d, mass_bins, t_arr, t_dep):
    """Peaks of the p_d trace before and after the middle of the sand's transit through the gauge, and the share of
    the mass flux after it."""
    t_split = 0.5 * (t_arr + t_dep)
    n_g = p_d.shape[0]
    leading = np.full(n_g, np.nan)
    trailing = np.full(n_g, np.nan)
    share = np.full(n_g, np.nan)
    for g in range(n_g):
        if not np.isfinite(t_split[g]):
            continue
        late = time >= t_split[g]
        early = ~late
        if np.any(early):
            leading[g] = float(np.max(p_d[g, early]))
        if np.any(late):
            trailing[g] = float(np.max(p_d[g, late]))
        total = float(np.sum(mass_bins[g]))
        share[g] = float(np.sum(mass_bins[g, late])) / total if total > 0.0 else np.nan
    split = "t_split, the middle of the sand's transit through the gauge (t_arrival + t_departure)/2"
    return dict(
        t_split=_per_standoff(t_split, "s", "(t_arrival + t_departure)/2: splits the load into the leading edge and "
                                            "the trailing sheet"),
        p_d_peak_leading=_per_standoff(leading, "Pa", f"largest p_d (output-interval average) before {split}: the "
                                                      "leading edge (NaN: no output interval before it)"),
        p_d_peak_trailing=_per_standoff(trailing, "Pa", f"largest p_d (output-interval average) from {split} on: "
                                                        "the trailing sheet (NaN: no output interval after it)"),
        mass_fraction_trailing=_per_standoff(share, "1", f"share of the mass flux through the gauge from {split} on"),
    )


def _charge_attrs(problem, stats):
    scene, settings = problem.scene, problem.settings
    shell, tnt, sand, air = scene["shell"], scene["tnt"], scene["sand"], scene["air"]
    gas_viscosity, sand_viscosity = scene["gas_viscosity"], scene["sand_viscosity"]
    attrs = dict(
        scene="charge", shell=shell, gamma=tnt.gamma, charge_mass=float(scene["charge_mass"]),
        charge_radius=scene["r_charge"], charge_density=tnt.density, charge_specific_energy=tnt.specific_energy,
        ambient_pressure=tnt.ambient_pressure, shell_thickness=float(scene["shell_thickness"]),
        n_elements_gas=int(scene["n_elements_gas"]),
        n_elements_sand=int(scene["n_elements_sand"] if shell != "bare" else 0),
        n_elements_air=int(scene["n_elements_air"]), n_elements=int(scene["n_el"]), cfl=settings.cfl,
        dt_growth=settings.dt_growth, volume_limit=settings.volume_limit,
        stiff_volume_fraction=settings.stiff_volume_fraction,
        viscosity_gas_linear=gas_viscosity.linear, viscosity_gas_quadratic=gas_viscosity.quadratic,
        viscosity_sand_linear=sand_viscosity.linear, viscosity_sand_quadratic=sand_viscosity.quadratic,
        t_bin=scene["t_bin"], t_end=stats["time"], n_steps=stats["n_steps"], wall_time_s=stats["wall_time_s"],
        compile_time_s=stats["compile_time_s"], n_merges=stats["n_merges"], merge_dt=settings.merge_dt,
        implicit_stiffness=int(settings.implicit_stiffness), stiffness_theta=settings.stiffness_theta,
        n_elements_final=stats["n_elements_final"], sandsim_version=__version__,
    )
    if sand is not None:
        attrs.update({f"sand_{k}": v for k, v in sand.as_dict().items()})
        attrs.update(rho_init=sand.rho_init, e=sand.e, kappa=sand.kappa)
    else:
        attrs.update(air_density=air.density, air_specific_energy=air.specific_energy, air_gamma=air.gamma)
    return attrs


def assemble_charge(problem, stats):
    """The ``xarray.Dataset`` of a charge run from its problem (after :func:`run`) and the run statistics.

    Gauge traces p_s, p_d (standoff, time) and their peaks; fronts; I_s,
    p_avg, arrival and departure per stand-off (bare: also the side-on
    positive phase; sand: also the p_d peaks of the leading edge and the
    trailing sheet, split at the middle of the transit); per-gauge ``trace_roughness`` of p_d and
    ``quality_flag`` (:mod:`sandsim.scenes.flags`), the run's
    ``steps_over_cfl_minimum``; conservation diagnostics; profiles of the
    outer body.
    """
    scene = problem.scene
    t_bin = scene["t_bin"]
    if scene["shell"] == "bare" and scene["stop"] == "scene":
        t_neg = problem.recorder.gauge_state[K.G_T_NEGATIVE_END]
        if np.any(t_neg < 0.0):
            raise SolverError(f"the bare charge's record ({scene['t_record']:.3g} s) ended before the negative phase "
                              f"at stand-offs {_short(scene['standoffs'][t_neg < 0.0])} m; no result was written")
    n_used = int(math.ceil(stats["time"] / t_bin))
    time = (np.arange(n_used) + 0.5) * t_bin
    n_snap = int(problem.recorder.snap_count[0])
    coords = dict(
        time=("time", time, "s", "time since detonation (output interval centre)"),
        standoff=("standoff", scene["standoffs"], "m", "stand-off from the undeformed outer shell surface"),
        gauge_radius=("standoff", scene["gauge_r"], "m", "gauge radius from the charge centre"),
        scaled_distance=("standoff", scaled_distance(scene["gauge_r"], scene["charge_mass"]), "m kg-1/3",
                         "scaled distance Z = R / W^(1/3): gauge radius R from the charge centre over the cube "
                         "root of the charge mass W in kg TNT (Hopkinson-Cranz)"),
        snapshot_time=("snapshot", problem.recorder.snap_t[:n_snap], "s", "snapshot time"),
        R=("R", scene["r0_out"], "m", "undeformed radius of the element centre"),
    )
    ds = xr.Dataset(
        data_vars=_charge_variables(problem, stats, time, n_used),
        coords={name: xr.DataArray(values, dims=dim, attrs=dict(units=units, long_name=long_name))
                for name, (dim, values, units, long_name) in coords.items()},
    )
    ds["time"].attrs.update(standard_name="time", axis="T")
    # CF discrete sampling geometry: one time series per gauge (orthogonal multidimensional array)
    ds["standoff"].attrs["cf_role"] = "timeseries_id"
    ds.attrs.update(provenance_attrs(f"sandsim {scene['shell']} charge: {float(scene['charge_mass']):g} kg TNT sphere "
                                     f"(Deshpande et al. 2009, section 5)"))
    ds.attrs.update(featureType="timeSeries")
    ds.attrs.update(_charge_attrs(problem, stats))
    return ds


def run_charge(*args, **kwargs):
    """Run a §5 charge scene and return an ``xarray.Dataset``: ``assemble_charge(problem, run(problem))``.

    Takes the arguments of :func:`build_charge` (``problem = build_charge(...)``);
    the dataset is described in :func:`assemble_charge`.
    """
    problem = build_charge(*args, **kwargs)
    return assemble_charge(problem, run(problem))


run_charge.__signature__ = inspect.signature(build_charge)


def _total_energy(mesh, ledger=None):
    """Kinetic + gas internal + stored elastic (+ dissipated, if a ledger is given) [J sr-1]."""
    total = 0.5 * float(np.sum(mesh.nodes.mass * mesh.nodes.v ** 2)) + stored_energy(mesh)
    for b, body in enumerate(mesh.descriptions):
        if isinstance(body.material, GasParameters):
            sl = mesh.body_elements(b)
            total += float(np.sum(mesh.elements.mass[sl] * mesh.elements.energy[sl]))
    if ledger is not None:
        total += dissipated_energy(ledger)
    return total


def _positive_phase(time, p_s, p_d, t_bin, arrived):
    """Arrival (half-peak crossing), positive-phase side-on and stagnation impulses per gauge; NaN at a gauge
    that the shock has not reached (``arrived`` False)."""
    n_g = p_s.shape[0]
    t_arrival = np.full(n_g, np.nan)
    i_so = np.full(n_g, np.nan)
    i_s = np.full(n_g, np.nan)
    for g in range(n_g):
        p = p_s[g]
        k_peak = int(np.argmax(p))
        if not arrived[g] or not p[k_peak] > 0.0:
            continue  # the shock has not reached the gauge within the record
        half = 0.5 * p[k_peak]
        k = int(np.nonzero(p[: k_peak + 1] >= half)[0][0])
        if k > 0:
            t_arrival[g] = np.interp(half, [p[k - 1], p[k]], [time[k - 1], time[k]])
        else:
            t_arrival[g] = time[0]
        start = int(np.nonzero(p > 0.0)[0][0])
        neg = np.nonzero(p[k_peak:] < 0.0)[0]
        stop = k_peak + int(neg[0]) if neg.size else p.size
        i_so[g] = float(np.sum(p[start:stop]) * t_bin)
        i_s[g] = float(np.sum(p_d[g, start:stop]) * t_bin)
    return t_arrival, i_so, i_s
