r"""The explicit Lagrangian kernel: central differences on a staggered 1D mesh.

Nodes carry position ``x`` and velocity ``v`` (at half steps); elements carry
volume, stress and material state.  Two geometries share one code path:

* planar (uniaxial strain), V = x_b - x_a per unit area;
* spherical symmetry, V = (r_b³ - r_a³)/3 per steradian.

Spherical strain rates are chosen so that the nodal forces are exactly the
derivative of the internal power (a compatible discretisation, so that the
work of the stresses equals the kinetic energy they remove):

    ε̇_kk = (r_b² v_b - r_a² v_a) / V,   ε̇_θ = (v_a + v_b)/(r_a + r_b),
    ε̇_r  = ε̇_kk - 2 ε̇_θ,
    F_b = -σ_r r_b² - H,  F_a = σ_r r_a² - H,   H = 2 (σ_θ - σ_r) V/(r_a + r_b).

Time step (per element, every step):
    Δt_j = Δr / (a + sqrt(a² + c²)),  a = μ_t/(ρ Δr) + C_L c + 2 C_Q |Δv|
with c the elastic or acoustic wave speed (kept for sand that is consolidated
or could reconsolidate within a step), μ_t the tangent of the Bagnold
viscosity, and the artificial-viscosity terms (the sand's c and q terms are
left out where :func:`implicit_stiffness` carries its elastic stress and q); also Δt_j <= f_V / |ε̇_kk| so
that no element changes volume by more than a fraction f_V in a step.  The
global step is CFL × min_j Δt_j, limited in growth per step.

Artificial viscosity (von Neumann-Richtmyer, quadratic + Landshoff linear):
    q = ρ (C_Q Δv² + C_L c |Δv|)  when Δv < 0,
added as an isotropic pressure.

Contacts are kinematic and momentum-conserving: a node pair (or a node and the
rigid wall) that would interpenetrate within the step gets the velocities that
close the gap exactly; pairs that would separate are left alone, so
interfaces carry compression only, may open, and may re-contact.  The kinetic
energy removed by a contact is booked as contact dissipation.

The physics of the materials is not written here: every constitutive
formula (the ideal gas, Eqs. 5.1-5.2; λ, g and the Bagnold stress, Eqs.
3.8-3.21; consolidation, Eqs. 3.23-3.24; Drucker-Prager, App. B1) is a
function of :mod:`sandsim.materials`, called by the stages below.

The state, grouped by owner
---------------------------
``materials`` : the material table, one row per body (``M_*`` columns).
``nodes`` : :class:`Nodes` (x, v, mass, fixed, force, inv_mass).
``elements`` : :class:`Elements` (connectivity, volumes, energy, stresses,
    viscosity, stable step, original numbering and cumulative mass).
``bodies`` : :class:`Bodies` (first and last element of each body).
``gauges`` : :class:`Gauges` (radii, body, state rows ``G_*``, trace bins).
``records`` : :class:`Records` (wall record ``W_*``, wall and front bins, snapshots).
``work`` : :class:`Work`, scratch arrays of one step.
``settings`` (``S_*``), ``clock`` (``C_*``), ``ledger`` (``E_*``, energy only).

The time loop, one step (:func:`advance`)
-----------------------------------------
1. :func:`compute_forces` and :func:`step_size` (the step formula above);
2. :func:`update_momentum` (v^{n+1/2} = v^{n-1/2} + Δt F/m);
3. :func:`implicit_bagnold` (planar single body: the Bagnold stress implicit,
   with the wall's hold and release); :func:`implicit_stiffness` (with
   ``S_IMPLICIT_STIFFNESS``, spherical shells: the sand's elastic stress and q
   implicit, so that neither limits the step);
4. :func:`apply_contacts` (body interfaces, then the rigid wall or a movable target);
5. :func:`book_implicit_bagnold_work`, :func:`book_implicit_stiffness_work`, :func:`gas_work_volumes` (the volume
   change through which the gas's stress did the work of steps 2-4, for an
   exactly energy-conserving gas update), :func:`move_nodes`;
6. :func:`update_elements` (strain rates, the constitutive update per
   material type, each element's stable step);
7. :func:`merge_thin_elements`;
8. :func:`record_step` (wall arrest, gauges, fronts, snapshots);
9. :func:`stop_test` and :func:`nan_guard`.

How to add X
------------
* **A movable target** (done: :func:`_apply_target_contact`): a boundary
  condition, so only :func:`apply_contacts` changes (a momentum-conserving
  node-face contact instead of the kinematic stop, the target's parameters
  and state as ``W_*`` slots from ``W_TARGET`` of the wall record, set up
  by the scene, its traces as extra rows of the wall bins),
  :func:`implicit_bagnold`'s hold test reads the face position from that
  record (:func:`_target_face_x`), and the slug's stop test works in the
  face's frame (:func:`_target_slug_done`).  The loop does not change.
* **An equation of state (JWL products)**: a new ``TYPE_JWL`` with its
  parameters as new ``M_*`` columns of the material table (filled by
  ``mesh.material_row`` from a new preset), its p(ρ, E), c² and energy
  update as functions in ``sandsim/materials/``, and one new branch in
  :func:`update_elements` calling a ``_update_jwl`` beside
  :func:`_update_gas`.  Nothing else reads the equation of state.
* **A geometry (cylindrical symmetry)**: V = (r_b² - r_a²)/2 per radian and
  one hoop direction.  The geometry lives in :func:`_element_volume`,
  :func:`_mid_step_rates` and :func:`compute_forces` (H with one hoop
  stress); ``S_SPHERICAL`` becomes a geometry code read there and in the
  gauge area (r_g for cylinders).  The loop does not change.

Status codes returned by :func:`advance` are module constants; negative codes
are failures and carry a message in ``STATUS_MESSAGES``.
"""

import math
from collections import namedtuple

from .._jit import called, inlined, inlined_callable, time_loop
from ..materials.drucker_prager import dp_update
from ..materials.granular import (
    bagnold_flow_rate,
    bagnold_g,
    bagnold_secant_viscosity,
    bagnold_stress,
    bagnold_tangent,
    consolidation_energy,
    consolidation_stress,
    linear_concentration,
    relative_density,
)
from ..materials.ideal_gas import gas_energy_from_work, gas_energy_update, gas_pressure, gas_sound_speed_squared

# --- status codes -----------------------------------------------------------
STATUS_DONE = 0  # the scene's stop criterion was met (success)
STATUS_TIME_LIMIT = 1  # t reached t_end
STATUS_BUFFER_FULL = 2  # output bins exhausted: extend and call again
STATUS_RUNNING = 3  # within the kernel only: no reason to stop yet
STATUS_SLICE = 4  # S_SLICE_STEPS steps done in this call: call again to go on (the caller's chance to react)
STATUS_NAN = -1
STATUS_INVERTED = -2
STATUS_DT_COLLAPSE = -3
STATUS_NEGATIVE_ENERGY = -4
STATUS_STEP_LIMIT = -5

STATUS_MESSAGES = {
    STATUS_NAN: "non-finite value (NaN or Inf) in the solution",
    STATUS_INVERTED: "an element inverted (non-positive volume)",
    STATUS_DT_COLLAPSE: "the stable time step collapsed below the floor dt_min",
    STATUS_NEGATIVE_ENERGY: "a gas element reached negative specific internal energy",
    STATUS_STEP_LIMIT: "the step limit max_steps was reached",
}

# --- material table columns -------------------------------------------------
M_TYPE = 0  # 0 granular, 1 ideal gas
M_RHO_SOLID = 1
M_RHO_INIT = 2
M_RHO_CRIT = 3
M_G_PREFACTOR = 4  # e ζ ρ D²  (g = λ² × this, Eq. 3.18/3.20)
M_ALPHA = 5
M_BETA = 6
M_KAPPA = 7
M_CONSOLIDATION = 8  # 0 elastic Eq. 3.23, 1 Drucker-Prager App. B1
M_DP_E = 9
M_DP_NU = 10
M_DP_SIGMA0 = 11
M_DP_FRICTION = 12
M_DP_EPS0 = 13
M_DP_M = 14
M_GAMMA = 15
M_P_AMBIENT = 16
M_Q_LINEAR = 17
M_Q_QUADRATIC = 18
M_DP_MODULUS = 19  # constrained modulus K + 4G/3 for the DP wave speed
M_CRIT_RATIO = 20  # ρ̄_init/ρ̄_crit: V_crit = this × V0
M_G_CRIT = 21  # g at ρ̄_crit (consolidated elements need no cube root)
N_MAT_COLUMNS = 22

TYPE_GRANULAR = 0
TYPE_GAS = 1

# --- settings vector ----------------------------------------------------------
S_CFL = 0
S_DT_GROWTH = 1
S_VOLUME_LIMIT = 2
S_T_END = 3
S_DT_MIN = 4
S_DT_MAX = 5
S_DT_FIRST = 6
S_SPHERICAL = 7
S_STOP_MODE = 8
S_T_BIN = 9
S_MAX_STEPS = 10
S_SNAP_EVERY = 11  # snapshot every this many bins (0: none)
S_WALL_X = 12
S_P_AMBIENT_GAUGE = 13  # ambient pressure subtracted at air gauges (bare)
S_MERGE_DT = 14  # merge an element whose stable step is below this (0: never)
S_IMPLICIT_BAGNOLD = 15  # 1: Bagnold stress implicit in the velocity update (planar, one body)
S_T_RESOLVE = 16  # until this time the step also honours the explicit viscous limit (impact transient)
S_REST_ENERGY = 17  # slug: stop once kinetic + stored energy falls below this [J per unit area] (0: never)
S_SKIP_FREE_FLIGHT = 18  # 1: loose, non-compressing, unstressed planar elements skip the constitutive update
S_REST_MOMENTUM = 19  # slug: momentum toward the wall [kg m-1 s-1 per unit area] below which it counts as none
S_WALL_NODE = 20  # the node that meets the rigid wall at S_WALL_X (-1: no wall)
S_SLICE_STEPS = 21  # return STATUS_SLICE after this many steps in one call (0: no slicing)
S_MERGE_T_FRACTION = 22  # the merge floor also grows as this fraction of the time t (0: a fixed floor)
S_STIFF_VOLUME_FRACTION = 23  # the volume limit of consolidated sand (or about to be), as a fraction of S_VOLUME_LIMIT
S_IMPLICIT_STIFFNESS = 24  # 1: the elastic consolidation stress and q of granular bodies implicit (spherical shells)
S_STIFFNESS_THETA = 25  # where in the step the implicit elastic stress is taken, θ in x^n + θ Δt v (>= 1/2: stable)
N_SETTINGS = 26

STOP_SLUG = 0
STOP_TRAILING_EDGE = 1
STOP_POSITIVE_PHASE = 2
STOP_TIME = 3
STOP_NEGATIVE_PHASE = 4  # air gauges: stop once the negative phase is over at every gauge (bare charge)

# --- clock vector -------------------------------------------------------------
C_TIME = 0
C_DT_PREV = 1
C_STEPS = 2
C_N_ELEMENTS = 3  # active elements (merging removes some)
C_N_MERGES = 4
N_CLOCK = 5

# --- energy ledger ------------------------------------------------------------
E_BAGNOLD = 0  # Bagnold (regime I) dissipation, Eq. 3.21
E_VISCOSITY_SAND = 1  # artificial-viscosity work in the sand
E_PLASTIC = 2  # Drucker-Prager plastic work
E_CONTACT = 3  # kinetic energy removed by kinematic contacts
E_MERGE = 4  # energy lost when elements are merged
E_STIFFNESS = 5  # numerical damping of the implicit elastic stress
N_ENERGY = 6

# --- wall record (the rigid target) ---------------------------------------------
W_FIRST_ARREST_T = 0  # time the first node was stopped by the wall (-1: not yet)
W_FIRST_ARREST_IMPULSE = 1  # the impulse of that first arrest [Pa s]
W_SECOND_NODE_T = 2  # time the second node slowed to half the free speed (-1: not yet)
W_LEAVE_T = 3  # last time the wall was pushed (-1: never)
W_IMPULSE = 4  # total impulse delivered to the wall [Pa s]
W_P_MAX = 5  # the wall's true peak pressure: the largest step-mean contact pressure impulse/Δt [Pa] (-1: none yet)
W_P_MAX_T = 6  # start of the step that set W_P_MAX [s]
W_P_MAX_DT = 7  # length of that step [s]
W_P_IMPACT = 8  # the same over the steps that start before S_T_RESOLVE, the impact transient [Pa] (-1: none yet)
W_P_IMPACT_T = 9  # start of the step that set W_P_IMPACT [s]
W_P_IMPACT_DT = 10  # length of that step [s]
# a movable target (W_TARGET > 0), set up by the scene; -1 (the fill) is the rigid wall
W_TARGET = 11  # 1: movable target (front face, optional core and back face, optional support)
W_FRONT_MASS = 12  # front face mass per area [kg m-2]
W_BACK_MASS = 13  # back face + core mass per area [kg m-2] (0: a single plate, no core)
W_CORE_STRENGTH = 14  # crushing stress of the rigid, ideally plastic core [Pa]
W_CRUSH_MAX = 15  # crush at densification, core thickness × densification strain [m]
W_STIFFNESS = 16  # support spring per area [Pa m-1] (on the back face, or on the plate)
W_DAMPING = 17  # support dashpot per area [Pa s m-1]
W_FRONT_U = 18  # front face displacement [m]
W_FRONT_V = 19  # front face velocity [m s-1] (half steps, like the nodes)
W_BACK_U = 20  # back face displacement [m]
W_BACK_V = 21  # back face velocity [m s-1]
W_SUPPORT_IMPULSE = 22  # ∫ support reaction dt [Pa s]
W_REACTION_MAX = 23  # largest support reaction [Pa]
W_U_MAX = 24  # largest displacement of the supported face [m]
W_CORE_LOCKED = 25  # 1 when the core did not crush in the last step (or there is none)
W_CORE_WORK = 26  # plastic work of the core [J m-2]
W_DAMPING_WORK = 27  # work of the dashpot [J m-2]
W_CONTACT_WORK = 28  # work of the sand on the front face [J m-2]
W_NOW = 29  # end of the last step [s]
W_QUIET_TIME = 30  # the sand has drifted off once it has not touched the face for this long [s]
N_WALL_RECORD = 31
N_TARGET_ROWS = 6
"""Rows of ``wall_bins`` for a movable target: 0 impulse, then ∫ dt of front velocity, back velocity,
core crush, support reaction and front displacement (row ``1 + TR_*``)."""
TR_FRONT_V = 0
TR_BACK_V = 1
TR_CRUSH = 2
TR_REACTION = 3
TR_FRONT_U = 4

# --- gauge state rows -----------------------------------------------------------
G_T_ARRIVAL = 0
G_T_DEPARTURE = 1
G_IMPULSE = 2  # exact ∫ p_d dt between arrival and departure (sand)
G_PHASE_DONE = 3  # 1 once the positive phase has ended (air)
G_CURSOR = 4
G_MASS_INSIDE = 5  # mass of the gauge's body inside r_g at the last step (-1: not yet known)
G_PS_PEAK = 6  # largest p_s seen at the station, sampled every step (air: overpressure) [Pa]
G_PS_PEAK_T = 7  # its time (-1: none yet)
G_PD_PEAK = 8  # largest p_d = p_s + rho_c v^2 of the element at the station, sampled every step [Pa]
G_PD_PEAK_T = 9  # its time (-1: none yet)
G_I_SO = 10  # air: exact ∫ p_s dt over the positive phase (arrival to the first zero crossing)
G_I_SO_NEGATIVE = 11  # air: exact ∫ p_s dt over the negative phase (first to second zero crossing)
G_T_NEGATIVE_END = 12  # air: end of the negative phase, overpressure back to >= 0 (-1: not yet)
N_GAUGE_STATE = 13
PEAK_UNSET = -1e300  # the peak rows' value before any sample

FRONT_GAS = 0
FRONT_TRAILING = 1
FRONT_LEADING = 2
FRONT_SHOCK = 3
N_FRONTS = 4

# --- the state structures ---------------------------------------------------------
Nodes = namedtuple("Nodes", ["x", "v", "mass", "fixed", "force", "inv_mass"])
"""Node arrays: position, velocity (half steps), lumped mass, 1 where fixed, force, 1/mass."""

Elements = namedtuple("Elements", [
    "left",  # index of the element's left (inner) node
    "mat",  # row of the material table
    "mass", "vol0", "vol",  # mass, initial and current volume (per unit area or steradian)
    "energy", "p_gas",  # gas: specific internal energy, pressure without the p_a offset
    "sig_r", "sig_t",  # material stress, radial (axial) and hoop (lateral), tension positive
    "q",  # artificial viscosity (a pressure)
    "sig_consolidation_r", "sig_consolidation_t",  # Drucker-Prager consolidation stress (App. B1); the elastic
    # one (Eq. 3.23) in the planar slug's fast path
    "sig_dynamic_r", "sig_dynamic_t",  # Bagnold dynamic stress (Eq. 3.21)
    "mu",  # secant Bagnold viscosity σ_r/ε̇_r for the implicit update
    "dt",  # stable step
    "origin",  # (n+1) first original element of each element (merging joins runs)
    "cumulative_mass",  # (n+1) mass of all elements before each element
])
"""Element arrays (structure of arrays)."""

Bodies = namedtuple("Bodies", ["first_el", "last_el"])
"""First and last element of each body, ordered outward."""

Gauges = namedtuple("Gauges", ["r", "body", "state", "bins"])
"""Eulerian stations: radius, body searched (-1: any), state rows ``G_*``, bins 3g+0/1/2 = ∫p_s, ∫p_d, ∫ρv."""

Records = namedtuple("Records", ["wall", "wall_bins", "front_bins", "snap_t", "snap_rho", "snap_v", "snap_x",
                                 "snap_count"])
"""Wall record (``W_*``), wall impulse per bin, fronts per bin, and profile snapshots."""

Work = namedtuple("Work", ["v_star", "v_old", "acc", "tri_c", "tri_d", "contact_v_old", "wall_v_old",
                           "gas_work_volume", "coupling", "inv_vol_crit", "root_scale", "root", "g", "free",
                           "step_length", "step_visc", "step_c2", "step_rate", "step_limit",
                           "stiff_c", "stiff_eta"])
"""Scratch arrays of one step (explicit predictor, old velocities, accelerations, Thomas sweep, gas work volumes),
the planar slug's fast path's per-element state (viscous couplings μ/h, 1/V_crit, ρ̄_max/(ρ̄_init V0), the
cube root (ρ̄_max/ρ̄)^{1/3} of the last step, g (Eq. 3.18) at the current volume and the free-flight flags),
the inputs of each element's stable step (:func:`_element_step`: thickness, a, c², |ε̇_kk|, volume limit;
thickness 0: the step is already set), and the implicit stiffness's coefficients C_k and η_k, then the stress
increments its solve applied (:func:`implicit_stiffness`)."""


# =============================================================================
# small pieces
# =============================================================================

@inlined
def _element_volume(xa, xb, spherical):
    if spherical:
        return (xb * xb * xb - xa * xa * xa) / 3.0
    return xb - xa


@inlined
def _mid_step_rates(xa, xb, va, vb, dt, spherical):
    """Volume and strain rates at the mid-step configuration (the compatible discretisation).

    Returns (V_mid, ε̇_kk, ε̇_θ, ε̇_r); planar: ε̇_θ = 0.
    """
    xam = xa - 0.5 * dt * va
    xbm = xb - 0.5 * dt * vb
    if spherical:
        vol_mid = (xbm * xbm * xbm - xam * xam * xam) / 3.0
        d_kk = (xbm * xbm * vb - xam * xam * va) / vol_mid
        d_t = (va + vb) / (xam + xbm)
    else:
        vol_mid = xbm - xam
        d_kk = (vb - va) / vol_mid
        d_t = 0.0
    return vol_mid, d_kk, d_t, d_kk - 2.0 * d_t


@inlined
def _artificial_viscosity(rho, c, dv, q_lin, q_quad):
    """von Neumann-Richtmyer + Landshoff q = ρ (C_Q Δv² - C_L c Δv) for Δv < 0 (a pressure)."""
    return rho * (q_quad * dv * dv - q_lin * c * dv)


@inlined
def _viscous_speed(c, dv, q_lin, q_quad):
    """The artificial-viscosity part of a in the step formula: C_L c + 2 C_Q |Δv| (Δv < 0)."""
    return q_lin * c - 2.0 * q_quad * dv


@inlined_callable
def stable_step(length, visc_a, c2):
    """The step formula Δt = Δr / (a + sqrt(a² + c²)) (``length`` may carry the CFL factor)."""
    return length / (visc_a + math.sqrt(visc_a * visc_a + c2))


@inlined
def _element_g(materials, m, vol, vol0):
    """g of Eq. 3.18 at the element's relative density (Eq. 3.24); consolidated: the tabled g at ρ̄_crit."""
    if vol < vol0 * materials[m, M_CRIT_RATIO]:
        return materials[m, M_G_CRIT]
    rho_bar = relative_density(vol, vol0, materials[m, M_RHO_INIT], materials[m, M_RHO_CRIT])
    return bagnold_g(linear_concentration(rho_bar), materials[m, M_G_PREFACTOR])


@inlined
def _interface_nodes(bdy, elements, bodies):
    """The outer node of body ``bdy`` and the inner node of body ``bdy + 1`` (a contact pair)."""
    return elements.left[bodies.last_el[bdy]] + 1, elements.left[bodies.first_el[bdy + 1]]


@inlined
def _implicit_on(settings, bodies):
    """Whether the Bagnold stress is implicit: asked for, planar and one body."""
    return settings[S_IMPLICIT_BAGNOLD] != 0.0 and settings[S_SPHERICAL] == 0.0 and bodies.first_el.shape[0] == 1


@inlined
def _refresh_inverse_masses(nodes, n_nodes):
    """1/m of the first ``n_nodes`` nodes (after the masses changed)."""
    for i in range(n_nodes):
        nodes.inv_mass[i] = 1.0 / nodes.mass[i]


@inlined
def _deposit(bins, row, t0, t1, t_bin, rate):
    """Add ∫ rate dt over [t0, t1] to the bins it overlaps (no aliasing)."""
    k0 = int(t0 / t_bin)
    k1 = int(t1 / t_bin)
    n = bins.shape[1]
    if k0 == k1:
        if k0 < n:
            bins[row, k0] += rate * (t1 - t0)
        return
    for k in range(k0, min(k1, n - 1) + 1):
        lo = max(t0, k * t_bin)
        hi = min(t1, (k + 1) * t_bin)
        if hi > lo:
            bins[row, k] += rate * (hi - lo)


# =============================================================================
# 1. forces and the step size
# =============================================================================


@inlined
def compute_forces(nodes, elements, n_el, spherical, implicit):
    """Nodal forces from element stresses, compatible with the strain rates (module docstring).

    F_b = -σ_r r_b² - H, F_a = σ_r r_a² - H (planar: ∓σ_r), with σ = material
    stress minus q.  With ``implicit`` the Bagnold part is left out: it enters
    the velocity update implicitly (:func:`implicit_bagnold`).
    """
    x = nodes.x
    force = nodes.force
    for i in range(force.shape[0]):
        force[i] = 0.0
    for k in range(n_el):
        a = elements.left[k]
        b = a + 1
        s_r = elements.sig_r[k] - elements.q[k]
        if implicit:
            s_r -= elements.sig_dynamic_r[k]
        if spherical:
            s_t = elements.sig_t[k] - elements.q[k]
            xa = x[a]
            xb = x[b]
            hoop = 2.0 * (s_t - s_r) * elements.vol[k] / (xa + xb)
            force[b] += -s_r * xb * xb - hoop
            force[a] += s_r * xa * xa - hoop
        else:
            force[b] -= s_r
            force[a] += s_r


@inlined
def _predicted_viscous_step(dt, cfl, nodes, elements, materials, acc, n_el, stiffness_implicit):
    """Shorten ``dt`` where the coming step will itself create a fast compression.

    The stable step of each element is computed from its current rates, but a
    large nodal acceleration (2.7 GPa of gas on a light node, an impact) can
    raise the compression rate by orders of magnitude within one step, and
    the Bagnold viscous limit (∝ 1/rate) then fails.  For granular elements
    whose compression grows over the step, the rate predicted at the end of
    the step, |Δv + Δt Δa|/Δr, enters the step formula instead.
    """
    x = nodes.x
    v = nodes.v
    for k in range(n_el):
        m = elements.mat[k]
        if materials[m, M_TYPE] != TYPE_GRANULAR:
            continue
        a = elements.left[k]
        b = a + 1
        dv = v[b] - v[a]
        dv_pred = dv + dt * (acc[b] - acc[a])
        # only where compression grows by more than a quarter within the step:
        # smaller growth is covered by the CFL margin of the current-rate limit
        if dv_pred >= 0.0 or dv_pred >= 1.25 * min(dv, 0.0):
            continue
        thickness = x[b] - x[a]
        vol = elements.vol[k]
        rate = -dv_pred / thickness
        g = _element_g(materials, m, vol, elements.vol0[k])
        rho_mix = elements.mass[k] / vol
        visc_a = bagnold_tangent(g, materials[m, M_ALPHA], materials[m, M_BETA], rate) / (rho_mix * thickness)
        c2 = 0.0 if stiffness_implicit else materials[m, M_KAPPA] / rho_mix
        step = stable_step(cfl * thickness, visc_a, c2)
        if step < dt:
            dt = step
    return dt


@inlined
def _coming_accelerations(nodes, elements, bodies, acc, n_nodes):
    """Accelerations the coming step will see; touching contact pairs move together."""
    force = nodes.force
    for i in range(n_nodes):
        acc[i] = 0.0 if nodes.fixed[i] else force[i] * nodes.inv_mass[i]
    for bdy in range(bodies.first_el.shape[0] - 1):
        ia, ib = _interface_nodes(bdy, elements, bodies)
        if nodes.x[ib] <= nodes.x[ia] and acc[ia] > acc[ib]:
            acc[ia] = (force[ia] + force[ib]) / (nodes.mass[ia] + nodes.mass[ib])
            acc[ib] = acc[ia]


@inlined
def step_size(materials, nodes, elements, bodies, work, settings, t, dt_prev, n_el, n_bins):
    """The global step: CFL × min_j Δt_j (the step formula, module docstring), growth-limited.

    Explicit Bagnold runs also honour the predicted viscous limit
    (:func:`_predicted_viscous_step`).  Returns (status, dt): ``STATUS_RUNNING``
    or the reason to stop (collapsed step, NaN, full output buffer).
    """
    cfl = settings[S_CFL]
    dt = settings[S_DT_MAX]
    for k in range(n_el):
        if elements.dt[k] < dt:
            dt = elements.dt[k]
    dt *= cfl
    if not _implicit_on(settings, bodies):
        _coming_accelerations(nodes, elements, bodies, work.acc, n_el + bodies.first_el.shape[0])
        dt = _predicted_viscous_step(dt, cfl, nodes, elements, materials, work.acc, n_el,
                                     settings[S_IMPLICIT_STIFFNESS] != 0.0)
    if dt_prev > 0.0:
        if dt > settings[S_DT_GROWTH] * dt_prev:
            dt = settings[S_DT_GROWTH] * dt_prev
    elif dt > settings[S_DT_FIRST]:
        dt = settings[S_DT_FIRST]
    if not (dt >= settings[S_DT_MIN]):
        return (STATUS_DT_COLLAPSE if dt == dt else STATUS_NAN), dt
    t_end = settings[S_T_END]
    if t + dt > t_end:
        dt = t_end - t
    if int((t + dt) / settings[S_T_BIN]) >= n_bins:
        return STATUS_BUFFER_FULL, dt
    return STATUS_RUNNING, dt


@inlined
def _limits_reached(settings, t, steps):
    """``STATUS_TIME_LIMIT`` at t_end, ``STATUS_STEP_LIMIT`` at max_steps, else ``STATUS_RUNNING``."""
    if t >= settings[S_T_END]:
        return STATUS_TIME_LIMIT
    if steps >= settings[S_MAX_STEPS]:
        return STATUS_STEP_LIMIT
    return STATUS_RUNNING


# =============================================================================
# 2. momentum
# =============================================================================


@inlined
def update_momentum(nodes, elements, bodies, work, settings, dt_avg, n_nodes, keep_v_old):
    """Central-difference momentum update v^{n+1/2} = v^{n-1/2} + Δt_avg F/m (fixed nodes stay at rest).

    First keeps the velocities the later stages need from before the update:
    all of them (``keep_v_old``) for the implicit Bagnold work and the gas
    work volumes, the contact pairs' for their dissipation, and the wall
    node's for the wall contact's.
    """
    v = nodes.v
    if keep_v_old:
        for i in range(n_nodes):
            work.v_old[i] = v[i]
    wall_node = int(settings[S_WALL_NODE])
    work.wall_v_old[0] = v[wall_node] if wall_node >= 0 else 0.0
    for bdy in range(bodies.first_el.shape[0] - 1):
        ia, ib = _interface_nodes(bdy, elements, bodies)
        work.contact_v_old[2 * bdy] = v[ia]
        work.contact_v_old[2 * bdy + 1] = v[ib]
    for i in range(n_nodes):
        if nodes.fixed[i]:
            v[i] = 0.0
        else:
            v[i] += dt_avg * nodes.force[i] * nodes.inv_mass[i]


@inlined
def gas_work_volumes(materials, nodes, elements, bodies, work, spherical, dt_avg):
    """The volume change ΔV_w through which each gas element's stress moved its nodes in this momentum update.

    ΔV_w = Δt_avg (∂V/∂x_b v̄_b - ∂V/∂x_a v̄_a) at the force configuration
    x^n, v̄ = (v^{n-1/2} + v^{n+1/2})/2.  The update gave the nodes the
    kinetic energy Σ ½ m (v^{n+1/2}² - v^{n-1/2}²) = Σ F v̄ Δt_avg, which is
    exactly Σ (p - p_a + q) ΔV_w over the gas elements, so the energy update
    E -= (p + q) ΔV_w / M conserves total energy to round-off.  (A
    time-centred p ΔV over the step, the exact volume change, is staggered
    half a step against the kinetic energy and lost 1-1.5 % of the energy in
    a Sedov blast, at every shock crossing.)  After the contacts, whose
    dissipation is booked as their impulse times the same v̄, so that the
    two add up to the kinetic energy change.
    """
    x, v, v_old = nodes.x, nodes.v, work.v_old
    for bdy in range(bodies.first_el.shape[0]):
        if materials[elements.mat[bodies.first_el[bdy]], M_TYPE] != TYPE_GAS:
            continue
        for k in range(bodies.first_el[bdy], bodies.last_el[bdy] + 1):
            a = elements.left[k]
            b = a + 1
            va = 0.5 * (v[a] + v_old[a])
            vb = 0.5 * (v[b] + v_old[b])
            if spherical:
                work.gas_work_volume[k] = dt_avg * (x[b] * x[b] * vb - x[a] * x[a] * va)
            else:
                work.gas_work_volume[k] = dt_avg * (vb - va)


@inlined
def move_nodes(nodes, dt, n_nodes):
    """Positions x^{n+1} = x^n + Δt v^{n+1/2}."""
    for i in range(n_nodes):
        nodes.x[i] += dt * nodes.v[i]


# =============================================================================
# 3. the implicit Bagnold stress (planar, one body) with the wall's hold and release
# =============================================================================


@inlined
def _onset_viscosity(v_star, nodes, elements, materials, n_el, all_elements):
    """Give elements that start compressing in this step their Bagnold viscosity now.

    The implicit update uses each element's secant viscosity from the last
    rates; an element that was not compressing has μ = 0 and would be
    squeezed freely for one step.  Its μ is taken instead at the rate of the
    explicit predictor v*, which (without the viscous resistance) bounds the
    real rate from above, so the onset is, if anything, over-damped.
    With ``all_elements`` every element's μ is re-evaluated at the rates of
    ``v_star`` (a Picard iteration after a first solve).
    """
    x = nodes.x
    mu = elements.mu
    for k in range(n_el):
        if mu[k] > 0.0 and not all_elements:
            continue
        m = elements.mat[k]
        if materials[m, M_TYPE] != TYPE_GRANULAR:
            continue
        a = elements.left[k]
        dv = v_star[a + 1] - v_star[a]
        if dv >= 0.0:
            if all_elements:
                mu[k] = 0.0
            continue
        rate = dv / (x[a + 1] - x[a])
        g = _element_g(materials, m, elements.vol[k], elements.vol0[k])
        mu[k] = bagnold_secant_viscosity(g, materials[m, M_ALPHA], materials[m, M_BETA], rate)


@inlined
def _thomas_row(tri_c, tri_d, i, first, diag, lower, upper, rhs):
    """Row i of the Thomas algorithm's forward sweep for lower v_{i-1} + diag v_i + upper v_{i+1} = rhs (row
    ``first`` starts the sweep)."""
    if i > first:
        inv = 1.0 / (diag - lower * tri_c[i - 1])
        tri_c[i] = upper * inv
        tri_d[i] = (rhs - lower * tri_d[i - 1]) * inv
    else:
        inv = 1.0 / diag
        tri_c[i] = upper * inv
        tri_d[i] = rhs * inv


@inlined
def _thomas_back(v, tri_c, tri_d, first, last):
    """The Thomas algorithm's back substitution over rows ``first``..``last``."""
    v[last] = tri_d[last]
    for i in range(last - 1, first - 1, -1):
        v[i] = tri_d[i] - tri_c[i] * v[i + 1]


@inlined
def _implicit_bagnold_velocities(nodes, mu, work, n_el, dt_avg, held_node, held_v):
    """Velocities with the Bagnold stress implicit: m (v - v*)/Δt = Σ ±μ (v_b - v_a)/h (planar, one body).

    μ is each element's secant viscosity σ_r/ε̇_r from the last rates, so the
    stress applied over the step is μ ε̇_r with the step's own rate: a
    linearly-implicit (Picard) treatment that is unconditionally stable and
    always dissipative (μ ε̇² >= 0), which removes the explicit viscous limit
    Δt <= ρ h²/(2 μ_t).  Fixed nodes and ``held_node`` are Dirichlet nodes.
    Solved with the Thomas algorithm.
    """
    x = nodes.x
    v = nodes.v
    v_star = work.v_star
    tri_c = work.tri_c
    tri_d = work.tri_d
    n = n_el + 1
    inv_dt = 1.0 / dt_avg
    # forward sweep over rows i = 0..n-1; row i: -c_{i-1} v_{i-1} + (m/Δt + c_{i-1} + c_i) v_i - c_i v_{i+1} = m v*/Δt
    c_right = 0.0
    for i in range(n):
        c_left = c_right
        c_right = 0.0
        if i < n - 1 and mu[i] != 0.0:
            c_right = mu[i] / (x[i + 1] - x[i])
        if nodes.fixed[i] or i == held_node:
            diag = 1.0
            lower = 0.0
            upper = 0.0
            rhs = 0.0 if nodes.fixed[i] else held_v
        else:
            diag = nodes.mass[i] * inv_dt + c_left + c_right
            lower = -c_left
            upper = -c_right
            rhs = nodes.mass[i] * v_star[i] * inv_dt
        _thomas_row(tri_c, tri_d, i, 0, diag, lower, upper, rhs)
    _thomas_back(v, tri_c, tri_d, 0, n - 1)


@called
def implicit_bagnold(materials, nodes, elements, records, work, settings, dt, dt_avg, n_el):
    """The Bagnold stress (Eqs. 3.15-3.21) implicit in the velocity update, with the wall's hold and release.

    The explicit update of :func:`update_momentum` is the predictor v*; the
    solve of :func:`_implicit_bagnold_velocities` adds the viscous forces.  A
    node that rests on the wall is solved as held straight away (one solve
    instead of two); a node that would pass the wall is solved again with
    the velocity that stops it there, and released (solved free) if the wall
    would have to pull.  A held node's velocity is expressed as the
    unconstrained velocity it would have had, so that :func:`apply_contacts`
    books the wall impulse from it.  A movable target holds the node where
    its front face would be at the end of the step (:func:`_target_face_x`).
    """
    v = nodes.v
    x = nodes.x
    mu = elements.mu
    for i in range(n_el + 1):
        work.v_star[i] = v[i]
    _onset_viscosity(work.v_star, nodes, elements, materials, n_el, False)
    wall_node = int(settings[S_WALL_NODE])
    wall_x = _target_face_x(records, settings, dt)
    held = wall_node >= 0 and x[wall_node] >= wall_x and work.v_star[wall_node] > 0.0
    if not held:
        _implicit_bagnold_velocities(nodes, mu, work, n_el, dt_avg, -1, 0.0)
    if wall_node >= 0 and (held or x[wall_node] + dt * v[wall_node] > wall_x):
        # the wall holds the node: solve again with its velocity prescribed,
        # the wall impulse is the residual of that node's momentum balance
        v_held = (wall_x - x[wall_node]) / dt
        _implicit_bagnold_velocities(nodes, mu, work, n_el, dt_avg, wall_node, v_held)
        c_w = mu[wall_node - 1] / (x[wall_node] - x[wall_node - 1])
        reaction = (nodes.mass[wall_node] * (v_held - work.v_star[wall_node]) / dt_avg
                    - c_w * (v[wall_node - 1] - v_held))
        if reaction > 0.0:
            # the wall would pull: the node leaves, solve it free
            _implicit_bagnold_velocities(nodes, mu, work, n_el, dt_avg, -1, 0.0)
        else:
            v[wall_node] = v_held - reaction * dt_avg / nodes.mass[wall_node]


@called
def book_implicit_bagnold_work(nodes, elements, work, ledger, dt_avg, n_el):
    """Energy the implicit viscous forces removed in this step (Eq. 3.21's dissipation).

    Their work with the step-mean velocities, so that it matches the kinetic
    energy change of the velocity update exactly.
    """
    x = nodes.x
    v = nodes.v
    v_old = work.v_old
    for k in range(n_el):
        if elements.mu[k] != 0.0:
            a = elements.left[k]
            dv_new = v[a + 1] - v[a]
            dv_old = v_old[a + 1] - v_old[a]
            ledger[E_BAGNOLD] += elements.mu[k] / (x[a + 1] - x[a]) * dv_new * 0.5 * (dv_old + dv_new) * dt_avg


@inlined
def _stiffness_weight(x, spherical):
    """∂V/∂x of a node: r² (spherical, per steradian) or 1 (planar)."""
    return x * x if spherical else 1.0


@inlined
def _volume_rate(x, v, a, spherical):
    """dV/dt of the element on nodes a, a+1 at velocities ``v``: r_b² v_b - r_a² v_a (planar: v_b - v_a)."""
    return _stiffness_weight(x[a + 1], spherical) * v[a + 1] - _stiffness_weight(x[a], spherical) * v[a]


@inlined
def _stiffness_sweep(nodes, elements, work, k0, k1, inv_dt, spherical):
    """Solve m (v - v*)/Δt_avg = -Σ ∂V/∂x s for the nodes of elements k0..k1 (Thomas algorithm), with the
    increments s_k = C_k (r_b² v_b - r_a² v_a) + η_k (v_b - v_a) (``work.stiff_c``, ``work.stiff_eta``)."""
    x = nodes.x
    v = nodes.v
    tri_c = work.tri_c
    tri_d = work.tri_d
    first = elements.left[k0]
    last = elements.left[k1] + 1
    for i in range(first, last + 1):
        w = _stiffness_weight(x[i], spherical)
        diag = nodes.mass[i] * inv_dt
        lower = 0.0
        upper = 0.0
        if i > first:
            kl = k0 + i - first - 1
            diag += w * (work.stiff_c[kl] * w + work.stiff_eta[kl])
            lower = -w * (work.stiff_c[kl] * _stiffness_weight(x[i - 1], spherical) + work.stiff_eta[kl])
        if i < last:
            kr = k0 + i - first
            diag += w * (work.stiff_c[kr] * w + work.stiff_eta[kr])
            upper = -w * (work.stiff_c[kr] * _stiffness_weight(x[i + 1], spherical) + work.stiff_eta[kr])
        rhs = nodes.mass[i] * work.v_star[i] * inv_dt
        if nodes.fixed[i]:
            diag = 1.0
            lower = 0.0
            upper = 0.0
            rhs = 0.0
        _thomas_row(tri_c, tri_d, i, first, diag, lower, upper, rhs)
    _thomas_back(v, tri_c, tri_d, first, last)


STIFFNESS_ACTIVE_SET_PASSES = 4
"""Most solves of one step while elements leave the implicit elastic set (each solve but the last drops those it
put in tension; an element still tensile after the last solve keeps its linearised stress for that step, and its
work is booked like the others')."""


@called
def implicit_stiffness(materials, nodes, elements, bodies, work, settings, dt, dt_avg, spherical):
    """The elastic consolidation stress (Eq. 3.23) and q of granular bodies implicit in the velocity update.

    Both are isotropic, so their nodal forces are -s ∂V/∂x.  The stress of the
    update is taken at the volume x^n + θ Δt v^{n+1/2}, linearised:
    s = σ^n + θ Δt (κ/V) (r_b² v_b - r_a² v_a), and q at the step's own rate
    with the secant coefficient of the last rates, -q = η (v_b - v_a),
    η = ρ (C_Q |Δv| + C_L c).  With θ >= 1/2 the update is stable at any
    step (it damps modes with ω Δt >> 1), which lifts the elastic limit Δr/c
    of consolidated sand and q's own viscous limit.  Sand carries no tension
    (Eq. 3.23 is zero above V_crit): an element whose linearised stress the
    solve makes tensile leaves the implicit set and the body is solved again
    (an active set, :data:`STIFFNESS_ACTIVE_SET_PASSES` at most).  Solved per
    body with the Thomas algorithm; the stress increments of the solve are
    kept for :func:`book_implicit_stiffness_work`.
    """
    x = nodes.x
    v = nodes.v
    theta = settings[S_STIFFNESS_THETA]
    inv_dt = 1.0 / dt_avg
    for bdy in range(bodies.first_el.shape[0]):
        k0 = bodies.first_el[bdy]
        k1 = bodies.last_el[bdy]
        m = elements.mat[k0]
        if materials[m, M_TYPE] != TYPE_GRANULAR or materials[m, M_CONSOLIDATION] != 0.0:
            continue
        kappa = materials[m, M_KAPPA]
        ratio = materials[m, M_CRIT_RATIO]
        q_lin = materials[m, M_Q_LINEAR]
        q_quad = materials[m, M_Q_QUADRATIC]
        for i in range(elements.left[k0], elements.left[k1] + 2):
            work.v_star[i] = v[i]
        for k in range(k0, k1 + 1):
            a = elements.left[k]
            vol = elements.vol[k]
            vol_crit = elements.vol0[k] * ratio
            dv = v[a + 1] - v[a]
            d_kk = _volume_rate(x, v, a, spherical) / vol
            # consolidated, or could reconsolidate within the step (as in :func:`_consolidation`)
            stiff = vol < vol_crit or vol - vol_crit < -2.0 * d_kk * vol * dt
            work.stiff_c[k] = theta * dt * kappa / vol if stiff else 0.0
            eta = 0.0
            if dv < 0.0 and (q_lin > 0.0 or q_quad > 0.0):
                rho = elements.mass[k] / vol
                sound = math.sqrt(kappa / rho) if stiff else 0.0
                eta = rho * (-q_quad * dv + q_lin * sound)
            work.stiff_eta[k] = eta
        for solve in range(STIFFNESS_ACTIVE_SET_PASSES):
            _stiffness_sweep(nodes, elements, work, k0, k1, inv_dt, spherical)
            if solve == STIFFNESS_ACTIVE_SET_PASSES - 1:
                break
            dropped = False
            for k in range(k0, k1 + 1):
                if work.stiff_c[k] == 0.0:
                    continue
                a = elements.left[k]
                rate = _volume_rate(x, v, a, spherical)
                # the consolidation stress of Eq. 3.23 at V^n, as the element update left it
                stress = elements.sig_r[k] - elements.sig_dynamic_r[k]
                if stress + work.stiff_c[k] * rate > 0.0:
                    work.stiff_c[k] = 0.0
                    dropped = True
            if not dropped:
                break
        # the increments the solve applied (kept for the energy ledger)
        for k in range(k0, k1 + 1):
            a = elements.left[k]
            work.stiff_c[k] *= _volume_rate(x, v, a, spherical)
            work.stiff_eta[k] *= v[a + 1] - v[a]


@called
def book_implicit_stiffness_work(materials, nodes, elements, bodies, work, ledger, dt_avg, spherical):
    """Work of the implicit stress increments: the elastic one's is numerical damping (``E_STIFFNESS``), q's
    the sand's artificial-viscosity work; with the step-mean velocities (after the contacts), so that it
    matches the kinetic energy change of the update exactly."""
    x = nodes.x
    v = nodes.v
    v_old = work.v_old
    for bdy in range(bodies.first_el.shape[0]):
        k0 = bodies.first_el[bdy]
        m = elements.mat[k0]
        if materials[m, M_TYPE] != TYPE_GRANULAR or materials[m, M_CONSOLIDATION] != 0.0:
            continue
        for k in range(k0, bodies.last_el[bdy] + 1):
            a = elements.left[k]
            b = a + 1
            rate = (_stiffness_weight(x[b], spherical) * 0.5 * (v[b] + v_old[b])
                    - _stiffness_weight(x[a], spherical) * 0.5 * (v[a] + v_old[a]))
            ledger[E_STIFFNESS] += work.stiff_c[k] * rate * dt_avg
            ledger[E_VISCOSITY_SAND] += work.stiff_eta[k] * rate * dt_avg


# =============================================================================
# 4. contacts
# =============================================================================


@inlined
def _apply_pair_contact(ia, ib, nodes, dt, va_old, vb_old, ledger):
    """Kinematic, momentum-conserving, compression-only contact of node ia (inside) and ib (outside).

    The energy a contact removes is its impulse times the step-averaged
    velocity, J (v_old + v_new)/2 per node: zero for nodes resting in contact,
    ½ m v² for a node arrested from speed v.
    """
    x = nodes.x
    v = nodes.v
    gap = x[ib] - x[ia]
    if x[ia] + dt * v[ia] <= x[ib] + dt * v[ib]:
        return False
    ma = nodes.mass[ia]
    mb = nodes.mass[ib]
    momentum = ma * v[ia] + mb * v[ib]
    vb_new = (momentum - ma * gap / dt) / (ma + mb)
    va_new = vb_new + gap / dt
    ledger[E_CONTACT] += 0.5 * ma * (v[ia] - va_new) * (va_old + va_new)
    ledger[E_CONTACT] += 0.5 * mb * (v[ib] - vb_new) * (vb_old + vb_new)
    v[ia] = va_new
    v[ib] = vb_new
    return True


@inlined
def _book_wall_impulse(records, settings, t, dt, impulse):
    """The wall record of one step's contact impulse: first arrest, bins, total, true peaks, last push."""
    wall = records.wall
    if wall[W_FIRST_ARREST_T] < 0.0:
        wall[W_FIRST_ARREST_T] = t
        wall[W_FIRST_ARREST_IMPULSE] = impulse
    else:
        _deposit(records.wall_bins, 0, t, t + dt, settings[S_T_BIN], impulse / dt)
    wall[W_IMPULSE] += impulse
    if impulse > wall[W_P_MAX] * dt:
        wall[W_P_MAX] = impulse / dt
        wall[W_P_MAX_T] = t
        wall[W_P_MAX_DT] = dt
    if t < settings[S_T_RESOLVE] and impulse > wall[W_P_IMPACT] * dt:
        wall[W_P_IMPACT] = impulse / dt
        wall[W_P_IMPACT_T] = t
        wall[W_P_IMPACT_DT] = dt
    if impulse > 0.0:
        wall[W_LEAVE_T] = t + dt  # the last time the wall was pushed


@inlined
def _apply_wall_contact(nodes, records, work, ledger, settings, t, dt):
    """Kinematic contact of the wall node with the rigid wall at ``S_WALL_X``.

    A node that would pass the wall within the step gets the velocity that
    stops it there; its impulse goes to the wall record and the wall bins,
    the kinetic energy removed to the ledger.  The first arrest is kept
    apart: the scene spreads it over time afterwards (the first node
    carries the momentum of half an element).  Every step also updates the
    true peak, the largest step-mean pressure impulse/Δt with its step
    (``W_P_MAX``, ``W_P_MAX_T``, ``W_P_MAX_DT``; the first arrest included,
    unspread: a kinematic stop in one step, so it depends on Δx and Δt), and
    the same over the impact transient, steps starting before ``S_T_RESOLVE``
    (``W_P_IMPACT``, ``W_P_IMPACT_T``, ``W_P_IMPACT_DT``).
    """
    wall_node = int(settings[S_WALL_NODE])
    x = nodes.x
    v = nodes.v
    wall_x = settings[S_WALL_X]
    if x[wall_node] + dt * v[wall_node] <= wall_x:
        return
    v_new = (wall_x - x[wall_node]) / dt
    impulse = nodes.mass[wall_node] * (v[wall_node] - v_new)
    ledger[E_CONTACT] += 0.5 * impulse * (work.wall_v_old[0] + v_new)
    v[wall_node] = v_new
    _book_wall_impulse(records, settings, t, dt, impulse)


@inlined
def _target_face_x(records, settings, dt):
    """Where the wall node is stopped this step: the rigid wall, or the front face moved on at its velocity."""
    wall = records.wall
    if wall[W_TARGET] > 0.0:
        return settings[S_WALL_X] + wall[W_FRONT_U] + dt * wall[W_FRONT_V]
    return settings[S_WALL_X]


@inlined
def _contact_impulse(x_n, v_n, m_n, x_face, v_face, m_face, dt):
    """Impulse of a kinematic, compression-only contact of a node with a face of mass ``m_face`` (>= 0).

    The impulse J that closes the gap exactly within the step,
    (v_n - J/m_n) - (v_face + J/m_face) = (x_face - x_n)/Δt; 0 when they would not meet.
    """
    if x_n + dt * v_n <= x_face + dt * v_face:
        return 0.0
    return (v_n - v_face - (x_face - x_n) / dt) / (1.0 / m_n + 1.0 / m_face)


@called
def _apply_target_contact(nodes, records, work, ledger, settings, t, dt):
    """Contact of the wall node with a movable target, and the target's own step (momentum-exact).

    The target (record slots ``W_*`` from ``W_TARGET``): a front face of mass
    m_f; optionally a rigid, ideally plastic core crushing at σ_c up to the
    crush ε_D h and a back face (with the core's mass) of mass m_b; optionally
    a linear spring k and dashpot c under the back face (or the plate).  In
    one step:

    1. the support reaction R = k u + c V acts on the supported face, the
       dashpot implicit (V' = (M V - Δt k u)/(M + Δt c): stable at any step);
    2. the core and the sand contact together: first with the faces locked
       (one body m_f + m_b, the contact of :func:`_contact_impulse` with it);
       if the core would then carry more than σ_c Δt, the core crushes
       instead, σ_c Δt on each face and the contact with m_f alone; a crush
       that would pass ε_D h in the step locks the faces at the velocity
       difference that ends it there (densified: rigid from then on).  The
       core never pulls apart or springs back (a crushed core is bonded).

    Every impulse acts on both of its bodies, so momentum is exact: the
    sand's impulse on the front face (``W_IMPULSE``, as for the rigid wall)
    plus nothing else enters the target, which passes on ``W_SUPPORT_IMPULSE``.
    Works (sand on the face, core, dashpot) are booked for the energy
    balance, the contact dissipation in the ledger; the face velocities,
    crush, reaction and front displacement go to the wall bins.
    """
    wall = records.wall
    wall_node = int(settings[S_WALL_NODE])
    x = nodes.x
    v = nodes.v
    m_n = nodes.mass[wall_node]
    m_f = wall[W_FRONT_MASS]
    m_b = wall[W_BACK_MASS]
    sandwich = m_b > 0.0
    v_f = wall[W_FRONT_V]
    v_b = wall[W_BACK_V] if sandwich else v_f
    v_f_old = v_f
    v_b_old = v_b
    # 1. the support
    k = wall[W_STIFFNESS]
    c = wall[W_DAMPING]
    reaction = 0.0
    v_s_new = 0.0
    if k > 0.0 or c > 0.0:
        m_s = m_b if sandwich else m_f
        u_s = wall[W_BACK_U] if sandwich else wall[W_FRONT_U]
        v_s = v_b if sandwich else v_f
        v_s_new = (m_s * v_s - dt * k * u_s) / (m_s + dt * c)
        reaction = k * u_s + c * v_s_new
        wall[W_SUPPORT_IMPULSE] += reaction * dt
        if reaction > wall[W_REACTION_MAX]:
            wall[W_REACTION_MAX] = reaction
        if sandwich:
            v_b = v_s_new
        else:
            v_f = v_s_new
    # 2. the core and the sand contact
    x_face = settings[S_WALL_X] + wall[W_FRONT_U]
    x_n = x[wall_node]
    v_n = v[wall_node]
    locked = True
    if not sandwich:
        impulse = _contact_impulse(x_n, v_n, m_n, x_face, v_f, m_f, dt)
        v_f += impulse / m_f
        v_b = v_f
        core_impulse = 0.0
    else:
        m_t = m_f + m_b
        v_cm = (m_f * v_f + m_b * v_b) / m_t
        impulse = _contact_impulse(x_n, v_n, m_n, x_face, v_cm, m_t, dt)
        v_lock = v_cm + impulse / m_t
        core_impulse = m_b * (v_lock - v_b)
        crush = wall[W_FRONT_U] - wall[W_BACK_U]
        room = wall[W_CRUSH_MAX] - crush
        if room > 0.0 and core_impulse > wall[W_CORE_STRENGTH] * dt:
            # the core crushes at its strength
            p_core = wall[W_CORE_STRENGTH] * dt
            v_f1 = v_f - p_core / m_f
            v_b1 = v_b + p_core / m_b
            impulse_a = _contact_impulse(x_n, v_n, m_n, x_face, v_f1, m_f, dt)
            v_f2 = v_f1 + impulse_a / m_f
            if v_f2 >= v_b1:
                locked = False
                if (v_f2 - v_b1) * dt > room:
                    # densifies within the step: the faces end it there and move on together
                    w = room / dt
                    impulse = _contact_impulse(x_n, v_n, m_n, x_face, v_cm + w * m_b / m_t, m_t, dt)
                    v_common = v_cm + impulse / m_t
                    v_f_new = v_common + w * m_b / m_t
                    v_b_new = v_common - w * m_f / m_t
                    core_impulse = m_b * (v_b_new - v_b)
                else:
                    impulse = impulse_a
                    v_f_new = v_f2
                    v_b_new = v_b1
                    core_impulse = p_core
                v_f = v_f_new
                v_b = v_b_new
        if locked:
            v_f = v_lock
            v_b = v_lock
    wall[W_CORE_LOCKED] = 1.0 if locked else 0.0
    # works with the step-mean velocity of the body each impulse acts on, so that they add up to the
    # kinetic energy change of the faces exactly (the spring's potential is ½ k u², the only lag)
    v_f_mean = 0.5 * (v_f_old + v_f)
    v_b_mean = 0.5 * (v_b_old + v_b)
    wall[W_CORE_WORK] += core_impulse * (v_f_mean - v_b_mean)
    if c > 0.0:
        wall[W_DAMPING_WORK] += c * v_s_new * dt * (v_b_mean if sandwich else v_f_mean)
    if impulse != 0.0:
        v_n_new = v_n - impulse / m_n
        face_work = impulse * v_f_mean
        wall[W_CONTACT_WORK] += face_work
        ledger[E_CONTACT] += 0.5 * impulse * (work.wall_v_old[0] + v_n_new) - face_work
        v[wall_node] = v_n_new
        _book_wall_impulse(records, settings, t, dt, impulse)
    # the target moves (positions at whole steps, like the nodes)
    wall[W_NOW] = t + dt
    wall[W_FRONT_V] = v_f
    wall[W_BACK_V] = v_b
    wall[W_FRONT_U] += dt * v_f
    if sandwich:
        wall[W_BACK_U] += dt * v_b
    else:
        wall[W_BACK_U] = wall[W_FRONT_U]
    u_s = wall[W_BACK_U]
    if u_s > wall[W_U_MAX]:
        wall[W_U_MAX] = u_s
    bins = records.wall_bins
    t_bin = settings[S_T_BIN]
    _deposit(bins, 1 + TR_FRONT_V, t, t + dt, t_bin, v_f)
    _deposit(bins, 1 + TR_BACK_V, t, t + dt, t_bin, v_b)
    _deposit(bins, 1 + TR_CRUSH, t, t + dt, t_bin, wall[W_FRONT_U] - wall[W_BACK_U])
    _deposit(bins, 1 + TR_REACTION, t, t + dt, t_bin, reaction)
    _deposit(bins, 1 + TR_FRONT_U, t, t + dt, t_bin, wall[W_FRONT_U])


@inlined
def apply_contacts(nodes, elements, bodies, records, work, ledger, settings, t, dt):
    """Kinematic momentum-conserving contacts: body interfaces, then the rigid wall or the movable target."""
    for bdy in range(bodies.first_el.shape[0] - 1):
        ia, ib = _interface_nodes(bdy, elements, bodies)
        _apply_pair_contact(ia, ib, nodes, dt, work.contact_v_old[2 * bdy], work.contact_v_old[2 * bdy + 1], ledger)
    if settings[S_WALL_NODE] >= 0.0:
        apply_face_contact(nodes, records, work, ledger, settings, t, dt)


@inlined
def apply_face_contact(nodes, records, work, ledger, settings, t, dt):
    """The wall node's contact: with the movable target where there is one, else with the rigid wall."""
    if records.wall[W_TARGET] > 0.0:
        _apply_target_contact(nodes, records, work, ledger, settings, t, dt)
    else:
        _apply_wall_contact(nodes, records, work, ledger, settings, t, dt)


# =============================================================================
# 5. the element update (constitutive), one function per material type
# =============================================================================


@inlined
def _update_gas(materials, m, vol, kin, old, work_volume):
    """Ideal gas, Eqs. 5.1-5.2: the energy-conserving energy update and the pressure; scalars in, scalars out.

    ``old`` = (E, p_gas, q, M): E at the last half step, p_gas and q as they
    acted in this step's momentum update.  The stored energy is advanced by
    exactly the work those stresses did on the nodes, (p + q) ΔV_w
    (:func:`gas_work_volumes`), to the half step t + Δt/2, where the nodes'
    velocities are: the total energy is conserved to round-off.  The
    pressure for the next force is that energy carried adiabatically from
    the mid-step volume to the new one (time-centred, with the new q).
    Returns (status, E_half, p_new, c², a_visc, q).
    """
    vol_mid, dv = kin[0], kin[4]
    e_old, p_old, q_old, mass = old
    gamma = materials[m, M_GAMMA]
    q_lin = materials[m, M_Q_LINEAR]
    q_quad = materials[m, M_Q_QUADRATIC]
    e_half = gas_energy_from_work(e_old, p_old, q_old, work_volume, mass)
    if not (e_half >= 0.0):
        return (STATUS_NAN if e_half != e_half else STATUS_NEGATIVE_ENERGY), e_half, 0.0, 0.0, 0.0, 0.0
    q = 0.0
    if dv < 0.0 and vol < vol_mid:
        # only where the gas is compressed: in a diverging spherical flow an element can have Δv < 0 and
        # still grow, and a q there would do its work against the gas's own energy
        q = _artificial_viscosity(mass / vol_mid, math.sqrt(gas_sound_speed_squared(e_half, gamma)), dv, q_lin,
                                  q_quad)
    e_now = gas_energy_update(e_half, gas_pressure(mass / vol_mid, e_half, gamma), q, vol_mid, vol, mass, gamma)
    if not (e_now >= 0.0):
        return (STATUS_NAN if e_now != e_now else STATUS_NEGATIVE_ENERGY), e_now, 0.0, 0.0, 0.0, q
    p_new = gas_pressure(mass / vol, e_now, gamma)
    c2 = gas_sound_speed_squared(e_now, gamma)
    visc_a = _viscous_speed(math.sqrt(c2), dv, q_lin, q_quad) if q > 0.0 else 0.0
    return STATUS_RUNNING, e_half, p_new, c2, visc_a, q


@inlined
def _dynamic_stress(materials, m, vol, vol0, kin):
    """Bagnold dynamic stress, Eqs. 3.13-3.21, at the mid-step rates: (σ_r, σ_t, tangent), zero unless ε̇_f > 0."""
    d_kk, d_t, d_r = kin[1], kin[2], kin[3]
    alpha = materials[m, M_ALPHA]
    beta = materials[m, M_BETA]
    if bagnold_flow_rate(d_r, d_t, d_kk, alpha, beta) > 0.0:
        g = _element_g(materials, m, vol, vol0)
        sig_r, sig_t, power, tangent = bagnold_stress(d_r, d_t, g, alpha, beta)
        return sig_r, sig_t, tangent
    return 0.0, 0.0, 0.0


@inlined
def _consolidation(materials, m, vol, vol0, kin, dt, sig_consolidation):
    """Consolidation stress (elastic Eq. 3.23, or Drucker-Prager App. B1) and the wave modulus for the step.

    The elastic limit is kept for an element that could reconsolidate within
    the step: an element just expanded past ρ̄_crit has no stiffness, and if
    the step then jumped, the next recompression would overshoot deep into
    the κ branch.  ``sig_consolidation`` is the Drucker-Prager stress of the
    last step.  Returns (consolidated, active, σ_r, σ_t, modulus or 0,
    plastic work), ``active`` when consolidated beyond round-off-level strain.
    """
    vol_mid, d_kk, d_t, d_r = kin[0], kin[1], kin[2], kin[3]
    vol_crit = vol0 * materials[m, M_CRIT_RATIO]
    consolidated = vol < vol_crit
    near = (not consolidated) and (vol - vol_crit < -2.0 * d_kk * vol * dt)
    sig_r = 0.0
    sig_t = 0.0
    active = False
    modulus = 0.0
    plastic_work = 0.0
    if materials[m, M_CONSOLIDATION] == 0.0:
        if consolidated:
            sig_r = consolidation_stress(vol, vol_crit, materials[m, M_KAPPA])
            sig_t = sig_r
            active = vol < (1.0 - 1e-6) * vol_crit
        if consolidated or near:
            modulus = materials[m, M_KAPPA]
    else:
        if consolidated:
            sig_r, sig_t, work = dp_update(
                d_r, d_t, dt, sig_consolidation[0], sig_consolidation[1], materials[m, M_DP_E], materials[m, M_DP_NU],
                materials[m, M_DP_SIGMA0], materials[m, M_DP_FRICTION], materials[m, M_DP_EPS0], materials[m, M_DP_M],
            )
            plastic_work = work * vol_mid
            active = True
        if consolidated or near:
            modulus = materials[m, M_DP_MODULUS]
    return consolidated, active, sig_r, sig_t, modulus, plastic_work


@inlined
def _sand_viscosity_and_speed(materials, m, rho_mix, c2, dv):
    """Artificial viscosity q and its step term in the sand (VNR + Landshoff, only where asked for)."""
    q_lin = materials[m, M_Q_LINEAR]
    q_quad = materials[m, M_Q_QUADRATIC]
    if dv < 0.0 and (q_lin > 0.0 or q_quad > 0.0):
        return (_artificial_viscosity(rho_mix, math.sqrt(c2), dv, q_lin, q_quad),
                _viscous_speed(math.sqrt(c2), dv, q_lin, q_quad))
    return 0.0, 0.0


@inlined
def _element_step(thickness, visc_a, c2, rate, limit, floor=0.0):
    """One element's stable step: the step formula (at least ``floor``), then at most ``limit`` volume change.

    Without a (viscous) a or c² the formula divides by zero: inf, held at 1e300.  Branch-free, so
    that a loop over the elements vectorises (a NaN stays NaN).
    """
    step = stable_step(thickness, visc_a, c2)
    step = 1e300 if step > 1e300 else step
    step = floor if step < floor else step
    limited = limit / rate
    return limited if rate * step > limit else step


TRANSIENT_FLOOR_FACTOR = 4.0
"""The impact transient's explicit viscous limit holds down to this × dt_min / CFL (:func:`transient_step_floor`)."""


@inlined_callable
def transient_step_floor(dt_min, cfl):
    """The smallest element step the impact transient of an implicit run asks for: 4 dt_min / CFL.

    With the Bagnold stress implicit, the explicit viscous limit that the step
    keeps over the impact transient (``S_T_RESOLVE``; ∝ Δx³ at the impact
    rate v0/Δx) is there for accuracy, not stability.  On a fine dense mesh it
    falls below the solver's floor dt_min (1920 elements of the dense e = 0.9
    slug at 1000 m/s: 4e-15 s, and the run stopped before its first step), so
    it is honoured only down to a step the loop can take: CFL × this = 4 dt_min.
    """
    return TRANSIENT_FLOOR_FACTOR * dt_min / cfl


@inlined
def _update_granular(materials, m, vol, kin, old, dt, implicit_now, stiffness_implicit):
    """Granular sand, Eq. 3.22: Bagnold dynamic stress plus consolidation stress, q and the step terms.

    Scalars in, scalars out: ``old`` = (V0, M, σ^c_r, σ^c_t) of the last
    step.  With ``implicit_now`` the Bagnold tangent leaves the step formula
    (the implicit update is stable without it); with ``stiffness_implicit``
    q is left to :func:`implicit_stiffness` (0 here).  Returns ((σ_r, σ_t),
    (σ^D_r, σ^D_t, μ), (σ^c_r, σ^c_t, plastic work), (consolidated, active,
    c², a_visc, q)).
    """
    vol0, mass, sc_r_old, sc_t_old = old
    d_r, dv, thickness = kin[3], kin[4], kin[5]
    rho_mix = mass / vol
    sig_r, sig_t, tangent = _dynamic_stress(materials, m, vol, vol0, kin)
    # secant viscosity of the uniaxial Bagnold stress, σ_r = μ ε̇_r (implicit update)
    mu = sig_r / d_r if (d_r < 0.0 and sig_r < 0.0) else 0.0
    dynamic = (sig_r, sig_t, mu)
    consolidated, active, sc_r, sc_t, modulus, plastic_work = _consolidation(materials, m, vol, vol0, kin, dt,
                                                                             (sc_r_old, sc_t_old))
    if consolidated:
        sig_r += sc_r
        sig_t += sc_t
    c2 = modulus / rho_mix if modulus != 0.0 else 0.0
    q, visc_a = (0.0, 0.0) if stiffness_implicit else _sand_viscosity_and_speed(materials, m, rho_mix, c2, dv)
    if not implicit_now:
        visc_a += tangent / (rho_mix * thickness)
    return (sig_r, sig_t), dynamic, (sc_r, sc_t, plastic_work), (consolidated, active, c2, visc_a, q)


@inlined
def _book_granular_work(ledger, kin, dt, implicit, dynamic_old, q_old):
    """Dissipation in the sand: the work of the Bagnold stress and q actually applied during this step.

    Computed from the previous step's stresses, so the ledger measures the
    discrete system, not an idealisation of it; the implicit update books
    the Bagnold work itself (:func:`book_implicit_bagnold_work`).
    """
    vol_mid, d_kk, d_t, d_r = kin[0], kin[1], kin[2], kin[3]
    if not implicit:
        ledger[E_BAGNOLD] += (dynamic_old[0] * d_r + 2.0 * dynamic_old[1] * d_t) * vol_mid * dt
    ledger[E_VISCOSITY_SAND] += -q_old * d_kk * vol_mid * dt


@inlined
def update_elements(materials, nodes, elements, work, ledger, settings, dt, implicit, implicit_now, n_el):
    """Strain rates (compatible spherical discretisation), constitutive update and stable step of every element.

    Each material type has its own update (:func:`_update_gas`,
    :func:`_update_granular`).  Returns (status, any_active):
    whether some granular element is consolidated and so still stores
    elastic energy (the slug's stop test).
    """
    spherical = settings[S_SPHERICAL] != 0.0
    volume_limit = settings[S_VOLUME_LIMIT]
    stiff_volume_limit = settings[S_STIFF_VOLUME_FRACTION] * volume_limit
    skip_free_flight = settings[S_SKIP_FREE_FLIGHT] != 0.0
    stiffness_implicit = settings[S_IMPLICIT_STIFFNESS] != 0.0
    # an implicit run's impact transient keeps the explicit viscous limit, down to a step the loop can take
    floor = transient_step_floor(settings[S_DT_MIN], settings[S_CFL]) if implicit and not implicit_now else 0.0
    x, v, el = nodes.x, nodes.v, elements
    left, mat, mass, vol0, vol_now, energy, p_gas = el.left, el.mat, el.mass, el.vol0, el.vol, el.energy, el.p_gas
    sig_r, sig_t, q_now, mu, dt_stable = el.sig_r, el.sig_t, el.q, el.mu, el.dt
    sig_dynamic_r, sig_dynamic_t = el.sig_dynamic_r, el.sig_dynamic_t
    sig_consolidation_r, sig_consolidation_t = el.sig_consolidation_r, el.sig_consolidation_t
    step_length, step_visc, step_c2, step_rate, step_limit = (work.step_length, work.step_visc, work.step_c2,
                                                              work.step_rate, work.step_limit)
    any_active = False
    for k in range(n_el):
        a = left[k]
        xa, xb, va, vb = x[a], x[a + 1], v[a], v[a + 1]
        thickness = xb - xa
        if not (thickness > 0.0):
            return (STATUS_NAN if thickness != thickness else STATUS_INVERTED), any_active
        vol = _element_volume(xa, xb, spherical)
        m = mat[k]
        if (skip_free_flight and not spherical and va <= vb and materials[m, M_TYPE] == TYPE_GRANULAR
                and materials[m, M_CONSOLIDATION] == 0.0 and vol >= vol0[k] * materials[m, M_CRIT_RATIO]
                and mu[k] == 0.0 and sig_dynamic_r[k] == 0.0 and q_now[k] == 0.0):
            # free flight: loose, not compressing, and no stress applied in the
            # last step, so no stress, no dissipation and no stiffness to check
            sig_r[k] = 0.0
            sig_t[k] = 0.0
            sig_dynamic_t[k] = 0.0
            vol_now[k] = vol
            dt_stable[k] = volume_limit * thickness / (vb - va) if vb > va else 1e300
            step_length[k] = 0.0
            continue
        vol_mid, d_kk, d_t, d_r = _mid_step_rates(xa, xb, va, vb, dt, spherical)
        kin = (vol_mid, d_kk, d_t, d_r, vb - va, thickness)
        limit = volume_limit
        if materials[m, M_TYPE] == TYPE_GAS:
            status, e_new, p_new, c2, visc_a, q = _update_gas(materials, m, vol, kin,
                                                              (energy[k], p_gas[k], q_now[k], mass[k]),
                                                              work.gas_work_volume[k])
            if status != STATUS_RUNNING:
                return status, any_active
            energy[k] = e_new
            p_gas[k] = p_new
            sig_r[k] = -(p_new - materials[m, M_P_AMBIENT])
            sig_t[k] = sig_r[k]
        else:
            _book_granular_work(ledger, kin, dt, implicit, (sig_dynamic_r[k], sig_dynamic_t[k]), q_now[k])
            elastic_implicit = stiffness_implicit and materials[m, M_CONSOLIDATION] == 0.0
            stress, dynamic, consolidation, step_terms = _update_granular(
                materials, m, vol, kin, (vol0[k], mass[k], sig_consolidation_r[k], sig_consolidation_t[k]), dt,
                implicit_now, elastic_implicit)
            sig_r[k], sig_t[k] = stress
            sig_dynamic_r[k], sig_dynamic_t[k], mu[k] = dynamic
            consolidated, active, c2, visc_a, q = step_terms
            if materials[m, M_CONSOLIDATION] != 0.0:
                sig_consolidation_r[k], sig_consolidation_t[k] = consolidation[0], consolidation[1]
                if consolidated:
                    ledger[E_PLASTIC] += consolidation[2]
            any_active = any_active or active
            if c2 > 0.0:
                # consolidated (or about to be): the elastic branch is stiff, so
                # a compression may be resolved over several steps
                limit = stiff_volume_limit
            if elastic_implicit:
                # the elastic stress acts in :func:`implicit_stiffness`, stable at any step (q too: not in visc_a)
                c2 = 0.0
        q_now[k] = q
        vol_now[k] = vol
        step_length[k] = thickness
        step_visc[k] = visc_a
        step_c2[k] = c2
        step_rate[k] = abs(d_kk)
        step_limit[k] = limit
    # the stable steps in a loop of their own, which vectorises: one square root and two divisions per element,
    # computed one element at a time in the update's loop, took a quarter of the bare charge's time
    for k in range(n_el):
        step = _element_step(step_length[k], step_visc[k], step_c2[k], step_rate[k], step_limit[k], floor)
        dt_stable[k] = step if step_length[k] > 0.0 else dt_stable[k]
    return STATUS_RUNNING, any_active


# =============================================================================
# 6. merging
# =============================================================================


@called
def _merge_elements(materials, nodes, elements, bodies, gauges, ledger, k, n_el):
    """Merge element k with element k+1 (same body), removing their shared node.

    Conserves mass, momentum and gas internal energy exactly; the kinetic
    energy of the removed node's relative motion and any stored elastic energy
    lost by averaging the two strains are booked in the ledger (E_MERGE).
    """
    el = elements
    j = k + 1
    n = el.left[j]  # the shared node
    m = el.mat[k]
    stored_lost = 0.0
    if materials[m, M_TYPE] == TYPE_GRANULAR and materials[m, M_CONSOLIDATION] == 0.0:
        # stored elastic energy before and after (elastic consolidation only; DP stresses are averaged)
        ratio = materials[m, M_CRIT_RATIO]
        kappa = materials[m, M_KAPPA]
        stored_before = (consolidation_energy(el.vol[k], el.vol0[k] * ratio, kappa)
                         + consolidation_energy(el.vol[j], el.vol0[j] * ratio, kappa))
        stored_after = consolidation_energy(el.vol[k] + el.vol[j], (el.vol0[k] + el.vol0[j]) * ratio, kappa)
        stored_lost = stored_before - stored_after
    mass_k = el.mass[k]
    mass_j = el.mass[j]
    wk = el.vol[k] / (el.vol[k] + el.vol[j])
    wj = 1.0 - wk
    mass = el.mass[k] + el.mass[j]
    el.energy[k] = (el.mass[k] * el.energy[k] + el.mass[j] * el.energy[j]) / mass
    el.mass[k] = mass
    el.vol0[k] += el.vol0[j]
    el.vol[k] += el.vol[j]
    if materials[m, M_TYPE] == TYPE_GAS:
        el.p_gas[k] = gas_pressure(mass / el.vol[k], el.energy[k], materials[m, M_GAMMA])
    for arr in (el.sig_r, el.sig_t, el.q, el.sig_consolidation_r, el.sig_consolidation_t, el.sig_dynamic_r,
                el.sig_dynamic_t):
        arr[k] = wk * arr[k] + wj * arr[j]
    el.dt[k] = el.dt[k] + el.dt[j]
    kinetic_lost = _merge_node(nodes, n, mass_j / (mass_k + mass_j))
    ledger[E_MERGE] += kinetic_lost + stored_lost
    _close_gaps(nodes, elements, bodies, gauges, k, n_el)


@inlined
def _merge_node(nodes, n, share_a):
    """Give node n's mass and momentum to its neighbours (``share_a`` to the inner one); return the KE lost.

    With half-element lumping each node keeps half of each adjacent element:
    the inner node gains half of the outer element, the outer node half of
    the inner one.
    """
    v = nodes.v
    node_mass = nodes.mass
    ia = n - 1
    ib = n + 1
    ma_new = node_mass[ia] + share_a * node_mass[n]
    mb_new = node_mass[ib] + (1.0 - share_a) * node_mass[n]
    ke_before = 0.5 * (node_mass[ia] * v[ia] ** 2 + node_mass[n] * v[n] ** 2 + node_mass[ib] * v[ib] ** 2)
    va_new = (node_mass[ia] * v[ia] + share_a * node_mass[n] * v[n]) / ma_new
    vb_new = (node_mass[ib] * v[ib] + (1.0 - share_a) * node_mass[n] * v[n]) / mb_new
    node_mass[ia] = ma_new
    node_mass[ib] = mb_new
    v[ia] = va_new
    v[ib] = vb_new
    ke_after = 0.5 * (ma_new * va_new * va_new + mb_new * vb_new * vb_new)
    return ke_before - ke_after


@inlined
def _close_gaps(nodes, elements, bodies, gauges, k, n_el):
    """After merging k and k+1: elements after k+1 shift down by one, nodes after the shared one by one."""
    el = elements
    j = k + 1
    n = el.left[j]
    n_nodes = n_el + bodies.first_el.shape[0]
    for i in range(j, n_el - 1):
        el.left[i] = el.left[i + 1] - 1
        el.mat[i] = el.mat[i + 1]
        el.origin[i] = el.origin[i + 1]
        el.cumulative_mass[i] = el.cumulative_mass[i + 1]
        for arr in (el.mass, el.vol0, el.vol, el.energy, el.p_gas, el.sig_r, el.sig_t, el.q, el.sig_consolidation_r,
                    el.sig_consolidation_t, el.sig_dynamic_r, el.sig_dynamic_t, el.dt):
            arr[i] = arr[i + 1]
    el.origin[n_el - 1] = el.origin[n_el]
    el.cumulative_mass[n_el - 1] = el.cumulative_mass[n_el]
    for i in range(n, n_nodes - 1):
        nodes.x[i] = nodes.x[i + 1]
        nodes.v[i] = nodes.v[i + 1]
        nodes.mass[i] = nodes.mass[i + 1]
        nodes.fixed[i] = nodes.fixed[i + 1]
    for b in range(bodies.first_el.shape[0]):
        if bodies.first_el[b] > k:
            bodies.first_el[b] -= 1
        if bodies.last_el[b] >= j:
            bodies.last_el[b] -= 1
    for g in range(gauges.state.shape[1]):
        if gauges.state[G_CURSOR, g] > k:
            gauges.state[G_CURSOR, g] -= 1


@inlined
def merge_thin_elements(materials, nodes, elements, bodies, gauges, ledger, settings, t, n_el):
    """Merge each element whose CFL × stable step fell below the merge floor into a neighbour of its body.

    The floor is max(``S_MERGE_DT``, ``S_MERGE_T_FRACTION`` × t).  The cure
    for elements that thin without bound (consolidated sand pressed against
    expanding gas, hot air swept against the products: Δr ∝ 1/r²); the
    growing floor lets a blast's late phase, whose time scale grows with t,
    run at steps that grow with it.  The element joins its
    thinner-stepped neighbour in the same body, never leaving fewer than two
    elements in a body; mass and momentum are conserved
    (:func:`_merge_elements`).  Returns (n_el, merges).
    """
    cfl = settings[S_CFL]
    merge_dt = max(settings[S_MERGE_DT], settings[S_MERGE_T_FRACTION] * t)
    n_bodies = bodies.first_el.shape[0]
    merges = 0.0
    k = 0
    while k < n_el:
        if cfl * elements.dt[k] < merge_dt:
            bdy = 0
            while bodies.last_el[bdy] < k:
                bdy += 1
            first = bodies.first_el[bdy]
            last = bodies.last_el[bdy]
            if last - first >= 2:
                if k == last:
                    inner = k - 1
                elif k == first:
                    inner = k
                else:
                    inner = k - 1 if elements.dt[k - 1] < elements.dt[k + 1] else k
                _merge_elements(materials, nodes, elements, bodies, gauges, ledger, inner, n_el)
                n_el -= 1
                merges += 1.0
                _refresh_inverse_masses(nodes, n_el + n_bodies)
        k += 1
    return n_el, merges


# =============================================================================
# 7. records: wall arrest, gauges, fronts, snapshots
# =============================================================================


@inlined
def _gauge_element(r_g, x, left, k_first, k_last, cursor):
    """Element of a body containing radius r_g (searching from a cursor), or -1."""
    if r_g < x[left[k_first]] or r_g > x[left[k_last] + 1]:
        return -1
    k = min(max(cursor, k_first), k_last)
    while k > k_first and x[left[k]] > r_g:
        k -= 1
    while k < k_last and x[left[k] + 1] < r_g:
        k += 1
    return k


@inlined
def _gauge_sample(materials, nodes, elements, bodies, gauges, settings, gi, n_el):
    """What gauge ``gi`` sees: (element or -1, first element of its body, mass inside r_g, velocity, p_s).

    p_s = -σ_kk/3 of the material stress (Eq. 5.3; gas: p_gas), less the
    gauge's ambient pressure; the velocity is interpolated to r_g; the mass
    inside r_g is Lagrangian (cumulative element mass), so that the mass
    through a gauge is exact.
    """
    x = nodes.x
    v = nodes.v
    left = elements.left
    r_g = gauges.r[gi]
    bdy = gauges.body[gi]
    cursor = int(gauges.state[G_CURSOR, gi])
    if bdy >= 0:
        k_first = bodies.first_el[bdy]
        k_last = bodies.last_el[bdy]
        k = _gauge_element(r_g, x, left, k_first, k_last, cursor)
    else:
        # any body (bare charge: detonation products or air, whichever is there)
        k_first = 0
        k_last = n_el - 1
        k = -1
        for b2 in range(bodies.first_el.shape[0]):
            k = _gauge_element(r_g, x, left, bodies.first_el[b2], bodies.last_el[b2], cursor)
            if k >= 0:
                break
    if k >= 0:
        gauges.state[G_CURSOR, gi] = k
        a = left[k]
        w = (r_g - x[a]) / (x[a + 1] - x[a])
        vel = (1.0 - w) * v[a] + w * v[a + 1]
        rho = elements.mass[k] / elements.vol[k]
        cum = elements.cumulative_mass
        m_in = cum[k] - cum[k_first] + rho * (_element_volume(x[a], r_g, settings[S_SPHERICAL] != 0.0))
        if materials[elements.mat[k], M_TYPE] == TYPE_GAS:
            p_s = elements.p_gas[k] - settings[S_P_AMBIENT_GAUGE]
        else:
            p_s = -(elements.sig_r[k] + 2.0 * elements.sig_t[k]) / 3.0 - settings[S_P_AMBIENT_GAUGE]
        return k, k_first, m_in, vel, p_s
    if bdy >= 0 and r_g >= x[left[k_last] + 1]:
        return k, k_first, elements.cumulative_mass[k_last + 1] - elements.cumulative_mass[k_first], \
            v[left[k_last] + 1], 0.0
    if bdy >= 0:
        return k, k_first, 0.0, v[left[k_first]], 0.0
    return k, k_first, gauges.state[G_MASS_INSIDE, gi], 0.0, 0.0


@inlined
def _gauge_peaks(state, gi, t, p_s, p_d):
    """Keep the largest p_s and p_d seen at gauge ``gi`` with their times (every step, not bin averages)."""
    if p_s > state[G_PS_PEAK, gi]:
        state[G_PS_PEAK, gi] = p_s
        state[G_PS_PEAK_T, gi] = t
    if p_d > state[G_PD_PEAK, gi]:
        state[G_PD_PEAK, gi] = p_d
        state[G_PD_PEAK_T, gi] = t


@inlined
def _air_phases(state, gi, t, dt, p_s, flux, p_ambient):
    """An air gauge's phases: arrival (overpressure first above 1e-3 p_a), positive phase to the first zero
    crossing (exact side-on impulse), negative phase to the second; the stagnation impulse of Eq. 5.7
    runs over the whole record (before arrival the overpressure is below 1e-3 p_a)."""
    state[G_IMPULSE, gi] += p_s * dt + flux
    if state[G_T_ARRIVAL, gi] < 0.0:
        if p_s > 1e-3 * p_ambient:
            state[G_T_ARRIVAL, gi] = t
        else:
            return
    if state[G_PHASE_DONE, gi] == 0.0:
        if p_s < 0.0:
            state[G_PHASE_DONE, gi] = 1.0
            state[G_T_DEPARTURE, gi] = t
            state[G_I_SO_NEGATIVE, gi] += p_s * dt
        else:
            state[G_I_SO, gi] += p_s * dt
    elif state[G_T_NEGATIVE_END, gi] < 0.0:
        if p_s >= 0.0:
            state[G_T_NEGATIVE_END, gi] = t
        else:
            state[G_I_SO_NEGATIVE, gi] += p_s * dt


@inlined
def record_gauges(materials, nodes, elements, bodies, gauges, settings, t_old, dt, n_el):
    """Eulerian stations: the momentum that crosses r_g in the step is Δm v_g plus p_s Δt (Eqs. 5.3-5.7).

    Δm comes from the Lagrangian mass inside r_g.  The step's p_s, p_d and
    mass flux are spread over the output bins it covers.  The peaks of p_s
    and of p_d = p_s + ρ_c v² are the element state at the station, sampled
    every step (:func:`_gauge_peaks`).  Air gauges: :func:`_air_phases`;
    sand gauges: arrival of the leading edge, departure of the trailing edge,
    and I_s summed exactly between them (Eq. 5.5).
    """
    spherical = settings[S_SPHERICAL] != 0.0
    t_bin = settings[S_T_BIN]
    p_ambient = settings[S_P_AMBIENT_GAUGE]
    state = gauges.state
    t = t_old + dt
    for gi in range(gauges.r.shape[0]):
        r_g = gauges.r[gi]
        area = r_g * r_g if spherical else 1.0
        bdy = gauges.body[gi]
        k, k_first, m_in, vel, p_s = _gauge_sample(materials, nodes, elements, bodies, gauges, settings, gi, n_el)
        m_prev = state[G_MASS_INSIDE, gi]
        crossed = (m_prev - m_in) if m_prev >= 0.0 else 0.0
        state[G_MASS_INSIDE, gi] = m_in
        flux = crossed * vel / area  # momentum per area that crossed in this step
        trailing_passed = bdy >= 0 and r_g < nodes.x[elements.left[k_first]]
        if k < 0 and crossed == 0.0:
            if state[G_T_ARRIVAL, gi] >= 0.0 and state[G_T_DEPARTURE, gi] < 0.0 and trailing_passed:
                state[G_T_DEPARTURE, gi] = t_old
            continue
        _deposit(gauges.bins, 3 * gi, t_old, t, t_bin, p_s)
        _deposit(gauges.bins, 3 * gi + 1, t_old, t, t_bin, p_s + flux / dt)
        _deposit(gauges.bins, 3 * gi + 2, t_old, t, t_bin, crossed / (area * dt))
        if k >= 0:
            _gauge_peaks(state, gi, t, p_s, p_s + elements.mass[k] / elements.vol[k] * vel * vel)
        else:
            # the material crossed the station within the step (no element holds r_g at its end):
            # the value at the crossing is the step's momentum flux rate
            _gauge_peaks(state, gi, t, p_s, p_s + flux / dt)
        if k >= 0 and materials[elements.mat[k], M_TYPE] == TYPE_GAS:
            _air_phases(state, gi, t, dt, p_s, flux, p_ambient)
        elif state[G_T_DEPARTURE, gi] < 0.0:
            if state[G_T_ARRIVAL, gi] < 0.0:
                state[G_T_ARRIVAL, gi] = t_old
            state[G_IMPULSE, gi] += p_s * dt + flux
            if k < 0 and trailing_passed:
                state[G_T_DEPARTURE, gi] = t


@called
def _snapshot(materials, nodes, elements, records, t, n_el):
    """Profiles at time t on the original elements: relative density (sand, Eq. 3.24) or density (gas)."""
    s = records.snap_count[0]
    records.snap_t[s] = t
    x = nodes.x
    v = nodes.v
    for k in range(n_el):
        m = elements.mat[k]
        a = elements.left[k]
        if materials[m, M_TYPE] == TYPE_GRANULAR:
            shown_density = relative_density(elements.vol[k], elements.vol0[k], materials[m, M_RHO_INIT],
                                             materials[m, M_RHO_CRIT])
        else:
            shown_density = elements.mass[k] / elements.vol[k]
        # a merged element fills every original element it contains
        for k0 in range(elements.origin[k], elements.origin[k + 1]):
            records.snap_rho[s, k0] = shown_density
            records.snap_v[s, k0] = 0.5 * (v[a] + v[a + 1])
            records.snap_x[s, k0] = 0.5 * (x[a] + x[a + 1])
    records.snap_count[0] = s + 1


@inlined
def _air_shock_radius(nodes, elements, k_first, k_last):
    """The air shock: centre of the element of peak gas pressure."""
    p_best = -1.0
    r_best = nodes.x[elements.left[k_first]]
    for k in range(k_first, k_last + 1):
        if elements.p_gas[k] > p_best:
            p_best = elements.p_gas[k]
            r_best = 0.5 * (nodes.x[elements.left[k]] + nodes.x[elements.left[k] + 1])
    return r_best


@inlined
def record_fronts(materials, nodes, elements, bodies, records, settings, t_old, t, n_el):
    """Fronts (gas edge, trailing and leading edge of the outer body, air shock) at the end of each completed bin,
    and a snapshot every ``S_SNAP_EVERY`` bins."""
    t_bin = settings[S_T_BIN]
    k_old = int(t_old / t_bin)
    k_new = int(t / t_bin)
    if k_new <= k_old:
        return
    x = nodes.x
    left = elements.left
    fronts = records.front_bins
    snap_every = int(settings[S_SNAP_EVERY])
    for kb in range(k_old, min(k_new, fronts.shape[1])):
        fronts[FRONT_GAS, kb] = x[left[bodies.last_el[0]] + 1]
        if bodies.first_el.shape[0] > 1:
            first = bodies.first_el[1]
            last = bodies.last_el[1]
            fronts[FRONT_TRAILING, kb] = x[left[first]]
            fronts[FRONT_LEADING, kb] = x[left[last] + 1]
            if materials[elements.mat[first], M_TYPE] == TYPE_GAS:
                fronts[FRONT_SHOCK, kb] = _air_shock_radius(nodes, elements, first, last)
        if snap_every > 0 and (kb + 1) % snap_every == 0 and records.snap_count[0] < records.snap_t.shape[0]:
            _snapshot(materials, nodes, elements, records, t, n_el)


@inlined
def _record_second_node(nodes, records, settings, t):
    """The time the wall's second node arrives (slows to half the slug's rear speed) after the first arrest."""
    wall_node = int(settings[S_WALL_NODE])
    wall = records.wall
    if wall_node >= 0 and wall[W_SECOND_NODE_T] < 0.0 and wall[W_FIRST_ARREST_T] >= 0.0:
        v = nodes.v
        if v[wall_node - 1] <= 0.5 * v[0] or v[wall_node - 1] <= 0.0:
            wall[W_SECOND_NODE_T] = t


@inlined
def record_step(materials, nodes, elements, bodies, gauges, records, settings, t_old, dt, n_el):
    """All records of the step from ``t_old`` to ``t_old + dt``: the wall's second-node time, gauges, fronts
    and snapshots."""
    t = t_old + dt
    _record_second_node(nodes, records, settings, t)
    record_gauges(materials, nodes, elements, bodies, gauges, settings, t_old, dt, n_el)
    record_fronts(materials, nodes, elements, bodies, records, settings, t_old, t, n_el)


@inlined
def record_step_without_gauges(materials, nodes, elements, bodies, records, settings, t_old, dt, n_el):
    """:func:`record_step` for a scene without gauges (the planar slug's loop, which compiles no gauge code)."""
    t = t_old + dt
    _record_second_node(nodes, records, settings, t)
    record_fronts(materials, nodes, elements, bodies, records, settings, t_old, t, n_el)


# =============================================================================
# 8. the stop test and the NaN guard
# =============================================================================


@inlined
def _gone_or_at_rest(materials, nodes, elements, settings, steps, any_active, n_el, n_nodes, v_face):
    """The slug has left a face moving at ``v_face`` (nothing consolidated, momentum toward it below
    ``S_REST_MOMENTUM``) or rests on it (kinetic energy relative to it + stored energy below ``S_REST_ENERGY``,
    checked every 64 steps)."""
    v = nodes.v
    if not any_active:
        p_toward = 0.0
        for i in range(n_nodes):
            if v[i] > v_face:
                p_toward += nodes.mass[i] * (v[i] - v_face)
        if p_toward <= settings[S_REST_MOMENTUM]:
            return True
    if settings[S_REST_ENERGY] > 0.0 and steps % 64.0 == 0.0:
        remaining = 0.0
        for i in range(n_nodes):
            remaining += 0.5 * nodes.mass[i] * (v[i] - v_face) * (v[i] - v_face)
        for k in range(n_el):
            m = elements.mat[k]
            if materials[m, M_TYPE] == TYPE_GRANULAR:
                remaining += consolidation_energy(elements.vol[k], elements.vol0[k] * materials[m, M_CRIT_RATIO],
                                                  materials[m, M_KAPPA])
        if remaining < settings[S_REST_ENERGY]:
            return True
    return False


@called
def _target_slug_done(materials, nodes, elements, records, settings, steps, any_active, n_el, n_nodes):
    """:func:`_slug_done` for a movable target: the same tests in the front face's frame, once the target is quiet.

    Quiet: the core is not crushing and, for a supported target, the face
    has stopped moving away (its first turning point: a later swing back
    into slower sand is not followed).  Then the slug has left the face
    (no stored energy, no momentum toward it relative to it), rests on it
    (kinetic energy relative to the face + stored below ``S_REST_ENERGY``),
    or drifts off it: consolidated sand that rides on a face until the core
    stops, then rings elastically as a free body, has not touched the face
    for ``W_QUIET_TIME`` and its mean velocity does not approach it.
    """
    wall = records.wall
    if wall[W_CORE_LOCKED] == 0.0:
        return False
    v_f = wall[W_FRONT_V]
    if (wall[W_STIFFNESS] > 0.0 or wall[W_DAMPING] > 0.0) and v_f > 0.0:
        return False
    v = nodes.v
    if wall[W_LEAVE_T] >= 0.0 and wall[W_NOW] - wall[W_LEAVE_T] > wall[W_QUIET_TIME]:
        p_relative = 0.0
        for i in range(n_nodes):
            p_relative += nodes.mass[i] * (v[i] - v_f)
        if p_relative <= settings[S_REST_MOMENTUM]:
            return True
    return _gone_or_at_rest(materials, nodes, elements, settings, steps, any_active, n_el, n_nodes, v_f)


@inlined
def _slug_done(materials, nodes, elements, records, settings, steps, any_active, n_el, n_nodes):
    """The slug has left the target for good, or has come to rest on it.

    Left: no stored elastic energy and no momentum toward the wall.  The
    Bagnold stress only dissipates (it drives neighbours to a common
    velocity), so the momentum toward the wall cannot grow again and the wall
    is never pushed again.  "No momentum" allows round-off: an element left
    at rest on the wall exactly at ρ̄_crit keeps its node creeping at ~1e-8
    m/s forever.  At rest: a slow slug may come to rest on the target instead
    of leaving it; once its kinetic + stored energy is below ``S_REST_ENERGY``,
    any further impulse is below sqrt(2 M E) and the pulse is over.
    """
    if records.wall[W_FIRST_ARREST_T] < 0.0:
        return False
    if records.wall[W_TARGET] > 0.0:
        return _target_slug_done(materials, nodes, elements, records, settings, steps, any_active, n_el, n_nodes)
    return _gone_or_at_rest(materials, nodes, elements, settings, steps, any_active, n_el, n_nodes, 0.0)


@inlined
def _every_gauge(gauges, row, undone):
    """Whether no gauge still holds ``undone`` in state row ``row`` (a negative time, or 0 for a flag)."""
    for gi in range(gauges.r.shape[0]):
        value = gauges.state[row, gi]
        if (value < 0.0) if undone < 0.0 else (value == undone):
            return False
    return True


@inlined
def stop_test(materials, nodes, elements, gauges, records, settings, steps, any_active, n_el, n_nodes):
    """The scene's stop criterion (``S_STOP_MODE``): ``STATUS_DONE`` once met, else ``STATUS_RUNNING``.

    Slug: :func:`_slug_done`.  Sand shell: every gauge has seen the trailing
    edge depart.  Air gauges: the positive phase (``STOP_POSITIVE_PHASE``) or
    the negative phase (``STOP_NEGATIVE_PHASE``) is over at every gauge.
    ``STOP_TIME``: never (the run ends at t_end).
    """
    stop_mode = int(settings[S_STOP_MODE])
    if stop_mode == STOP_SLUG:
        return slug_stop_test(materials, nodes, elements, records, settings, steps, any_active, n_el, n_nodes)
    done = False
    if stop_mode == STOP_TRAILING_EDGE:
        done = _every_gauge(gauges, G_T_DEPARTURE, -1.0)
    elif stop_mode == STOP_POSITIVE_PHASE:
        done = _every_gauge(gauges, G_PHASE_DONE, 0.0)
    elif stop_mode == STOP_NEGATIVE_PHASE:
        done = _every_gauge(gauges, G_T_NEGATIVE_END, -1.0)
    return STATUS_DONE if done else STATUS_RUNNING


@inlined
def slug_stop_test(materials, nodes, elements, records, settings, steps, any_active, n_el, n_nodes):
    """:func:`stop_test` for a scene that stops as the slug does (``STOP_SLUG``) or at t_end (``STOP_TIME``):
    the planar slug's loop, which compiles no gauge code."""
    if int(settings[S_STOP_MODE]) == STOP_SLUG and _slug_done(materials, nodes, elements, records, settings, steps,
                                                              any_active, n_el, n_nodes):
        return STATUS_DONE
    return STATUS_RUNNING


@inlined
def nan_guard(nodes, steps, n_nodes):
    """Every 256 steps, a cheap finiteness check of the nodal state: ``STATUS_NAN`` or ``STATUS_RUNNING``."""
    if steps % 256.0 == 0.0:
        for i in range(n_nodes):
            if not (abs(nodes.v[i]) < 1e300) or not (abs(nodes.x[i]) < 1e300):
                return STATUS_NAN
    return STATUS_RUNNING


# =============================================================================
# the time loop
# =============================================================================


@time_loop
def advance(materials, nodes, elements, bodies, gauges, records, work, settings, clock, ledger):
    """Advance the solution until a stop criterion, the time limit, a full buffer or the end of a slice.

    A call returns ``STATUS_SLICE`` after ``S_SLICE_STEPS`` steps (when that
    setting is > 0) with the whole state in the arguments (the loop's
    scalars in ``clock``), so the next call goes on exactly where it
    stopped: slicing changes no number, it only gives the caller control
    back (for an interrupt, a wall-clock limit, progress).

    One step is the sequence of stages in the module docstring; every stage
    is inlined here (:data:`sandsim._jit.inlined`) but the seldom-run ones
    (:data:`sandsim._jit.called`), which it calls.  The loop is compiled without
    numba's reference-counting runtime (``_nrt=False``): it allocates nothing
    (all buffers come from the caller, who holds them for the call), and
    with reference counting every array taken out of a state structure in an
    inlined stage costs an atomic increment and decrement per use, which
    made an element-step about 17 times dearer than with the arrays passed
    one by one.  Division follows IEEE arithmetic (``error_model="numpy"``),
    as in the planar slug's loop, where Python's zero-divisor check on every
    division cost a quarter of an element-step (here it made no measurable
    difference); a zero divisor can only come from a state the status checks
    and the NaN guard already stop on.  Bins: bin k
    covers [k t_bin, (k+1) t_bin).  ``records.wall_bins[0, k]`` holds the wall
    impulse; ``gauges.bins[3 g + 0/1/2, k]`` hold ∫p_s dt, ∫p_d dt and the
    mass flux ∫ρ v dt through the gauge; ``records.front_bins[f, k]`` the
    fronts at the end of bin k.  Returns a status code (module constants).
    """
    spherical = settings[S_SPHERICAL] != 0.0
    n_bodies = bodies.first_el.shape[0]
    n_bins = records.front_bins.shape[1]
    implicit = _implicit_on(settings, bodies)
    stiffness_implicit = settings[S_IMPLICIT_STIFFNESS] != 0.0
    has_gas = False
    for k in range(int(clock[C_N_ELEMENTS])):
        has_gas = has_gas or materials[elements.mat[k], M_TYPE] == TYPE_GAS
    t = clock[C_TIME]
    dt_prev = clock[C_DT_PREV]
    steps = clock[C_STEPS]
    n_el = int(clock[C_N_ELEMENTS])
    n_merges = clock[C_N_MERGES]
    slice_end = steps + settings[S_SLICE_STEPS] if settings[S_SLICE_STEPS] > 0.0 else math.inf
    _refresh_inverse_masses(nodes, n_el + n_bodies)
    status = STATUS_RUNNING
    while status == STATUS_RUNNING:
        n_nodes = n_el + n_bodies
        status = _limits_reached(settings, t, steps)
        if status != STATUS_RUNNING:
            break
        if steps >= slice_end:
            status = STATUS_SLICE
            break
        compute_forces(nodes, elements, n_el, spherical, implicit)
        status, dt = step_size(materials, nodes, elements, bodies, work, settings, t, dt_prev, n_el, n_bins)
        if status != STATUS_RUNNING:
            break
        dt_avg = 0.5 * (dt_prev + dt)
        update_momentum(nodes, elements, bodies, work, settings, dt_avg, n_nodes,
                        implicit or has_gas or stiffness_implicit)
        if implicit:
            implicit_bagnold(materials, nodes, elements, records, work, settings, dt, dt_avg, n_el)
        if stiffness_implicit:
            implicit_stiffness(materials, nodes, elements, bodies, work, settings, dt, dt_avg, spherical)
        apply_contacts(nodes, elements, bodies, records, work, ledger, settings, t, dt)
        if implicit:
            book_implicit_bagnold_work(nodes, elements, work, ledger, dt_avg, n_el)
        if stiffness_implicit:
            book_implicit_stiffness_work(materials, nodes, elements, bodies, work, ledger, dt_avg, spherical)
        if has_gas:
            gas_work_volumes(materials, nodes, elements, bodies, work, spherical, dt_avg)
        move_nodes(nodes, dt, n_nodes)
        implicit_now = implicit and t + dt >= settings[S_T_RESOLVE]
        status, any_active = update_elements(materials, nodes, elements, work, ledger, settings, dt, implicit,
                                             implicit_now, n_el)
        if status != STATUS_RUNNING:
            break
        if settings[S_MERGE_DT] > 0.0 or settings[S_MERGE_T_FRACTION] > 0.0:
            n_el, merges = merge_thin_elements(materials, nodes, elements, bodies, gauges, ledger, settings, t + dt,
                                               n_el)
            n_merges += merges
        t_old = t
        t += dt
        steps += 1.0
        dt_prev = dt
        record_step(materials, nodes, elements, bodies, gauges, records, settings, t_old, dt, n_el)
        status = stop_test(materials, nodes, elements, gauges, records, settings, steps, any_active, n_el,
                           n_el + n_bodies)
        if status == STATUS_RUNNING:
            status = nan_guard(nodes, steps, n_el + n_bodies)
    clock[C_TIME] = t
    clock[C_DT_PREV] = dt_prev
    clock[C_STEPS] = steps
    clock[C_N_ELEMENTS] = n_el
    clock[C_N_MERGES] = n_merges
    return status
