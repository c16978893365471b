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
viscosity, and the artificial-viscosity terms; also Δt_j <= f_V / |ε̇_kk| so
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

Status codes returned by :func:`advance` are module constants; negative codes
are failures and carry a message in ``STATUS_MESSAGES``.
"""

import math

import numpy as np
from numba import njit

from ..materials.granular import RHO_BAR_MAX, bagnold_stress, consolidation_energy, log_ratio
from ..materials.drucker_prager import dp_update

# --- status codes -----------------------------------------------------------
STATUS_STOPPED = 0  # the scene's stop criterion was met
STATUS_TIME_LIMIT = 1  # t reached t_end
STATUS_BUFFER_FULL = 2  # output bins exhausted: extend and call again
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
N_SETTINGS = 20

STOP_SLUG = 0
STOP_TRAILING_EDGE = 1
STOP_POSITIVE_PHASE = 2
STOP_TIME = 3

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
E_WALL_IMPULSE = 5  # total impulse delivered to the rigid wall [Pa s]
N_ENERGY = 6

# --- slug record ----------------------------------------------------------------
R_FIRST_ARREST_T = 0
R_FIRST_ARREST_J = 1
R_SECOND_NODE_T = 2
R_LEAVE_T = 3
N_SLUG_RECORD = 4

# --- gauge state rows -----------------------------------------------------------
G_T_ARRIVAL = 0
G_T_DEPARTURE = 1
G_IMPULSE = 2  # exact ∫ p_d dt between arrival and departure (sand)
G_PHASE_DONE = 3  # 1 once the positive phase has ended (air)
G_CURSOR = 4
G_MASS_INSIDE = 5  # mass of the gauge's body inside r_g at the last step (-1: not yet known)
N_GAUGE_STATE = 6

FRONT_GAS = 0
FRONT_TRAILING = 1
FRONT_LEADING = 2
FRONT_SHOCK = 3
N_FRONTS = 4


@njit(cache=True, inline="always")
def _element_volume(xa, xb, spherical):
    if spherical:
        return (xb * xb * xb - xa * xa * xa) / 3.0
    return xb - xa


@njit(cache=True, inline="always")
def _bagnold_g(mat, m, vol, vol0):
    """g of Eq. 3.18 (f = eλ, Eq. 3.20) at the element's relative density (Eq. 3.24)."""
    if vol < vol0 * mat[m, M_CRIT_RATIO]:
        return mat[m, M_G_CRIT]  # consolidated: ρ̄ = ρ̄_crit, no cube root
    rho_bar = mat[m, M_RHO_INIT] * vol0 / vol
    lam = 1.0 / (np.cbrt(RHO_BAR_MAX / rho_bar) - 1.0)
    return lam * lam * mat[m, M_G_PREFACTOR]


@njit(cache=True, inline="always")
def _interface_nodes(bdy, el_left, body_first_el, body_last_el):
    """The outer node of body ``bdy`` and the inner node of body ``bdy + 1`` (a contact pair)."""
    return el_left[body_last_el[bdy]] + 1, el_left[body_first_el[bdy + 1]]


@njit(cache=True)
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


@njit(cache=True)
def compute_forces(x, force, el_left, el_vol, el_sig_r, el_sig_t, el_q, el_sd_r, n_el, spherical, implicit):
    """Nodal forces from element stresses (compatible with the strain rates).

    With ``implicit`` the Bagnold part ``el_sd_r`` is left out: it enters the
    velocity update implicitly (:func:`_implicit_bagnold_velocities`).
    """
    for i in range(force.shape[0]):
        force[i] = 0.0
    for k in range(n_el):
        a = el_left[k]
        b = a + 1
        s_r = el_sig_r[k] - el_q[k]
        if implicit:
            s_r -= el_sd_r[k]
        if spherical:
            s_t = el_sig_t[k] - el_q[k]
            xa = x[a]
            xb = x[b]
            hoop = 2.0 * (s_t - s_r) * el_vol[k] / (xa + xb)
            force[b] += -s_r * xb * xb - hoop
            force[a] += s_r * xa * xa - hoop
        else:
            force[b] -= s_r
            force[a] += s_r


@njit(cache=True)
def update_elements(
    x, v, dt, dt_prev, el_left, el_mat, el_mass, el_vol0, el_vol, el_energy, el_pgas,
    el_sig_r, el_sig_t, el_q, el_sc_r, el_sc_t, el_sd_r, el_sd_t, el_mu, el_dt, mat, n_el, spherical, volume_limit,
    energy, implicit, implicit_now, skip_free_flight=True,
):
    """Strain rates, constitutive update and stable step for every element.

    Returns (status, any_consolidated): whether some granular element is
    consolidated and so still stores elastic energy (the slug's stop test).
    """
    any_active = False
    for k in range(n_el):
        a = el_left[k]
        b = a + 1
        xa = x[a]
        xb = x[b]
        va = v[a]
        vb = v[b]
        thickness = xb - xa
        if not (thickness > 0.0):
            if thickness != thickness:
                return STATUS_NAN, any_active
            return STATUS_INVERTED, any_active
        vol = _element_volume(xa, xb, spherical)
        m = el_mat[k]
        if (skip_free_flight and not spherical and va <= vb and mat[m, M_TYPE] == TYPE_GRANULAR and mat[m, M_CONSOLIDATION] == 0.0
                and vol >= el_vol0[k] * mat[m, M_CRIT_RATIO] and el_mu[k] == 0.0 and el_sd_r[k] == 0.0
                and el_q[k] == 0.0):
            # free flight: loose, not compressing, and no stress applied in the
            # last step, so no stress, no dissipation and no stiffness to check
            el_sig_r[k] = 0.0
            el_sig_t[k] = 0.0
            el_sd_t[k] = 0.0
            el_vol[k] = vol
            el_dt[k] = volume_limit * thickness / (vb - va) if vb > va else 1e300
            continue
        # rates at the mid-step configuration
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
        d_r = d_kk - 2.0 * d_t
        dv = vb - va
        mass = el_mass[k]
        rho_mix = mass / vol
        q_lin = mat[m, M_Q_LINEAR]
        q_quad = mat[m, M_Q_QUADRATIC]
        c2 = 0.0
        visc_a = 0.0
        q = 0.0
        if mat[m, M_TYPE] == TYPE_GAS:
            gamma = mat[m, M_GAMMA]
            e_old = el_energy[k]
            c_old = math.sqrt(gamma * (gamma - 1.0) * e_old)
            if dv < 0.0:
                q = (mass / vol_mid) * (q_quad * dv * dv - q_lin * c_old * dv)
            dvol = vol - el_vol[k]
            # the viscous heating uses the q that acted in this step's momentum
            # update (compatible with the kinetic energy it removed); a q from a
            # different time level leaves the Noh plateau 6 % low.  An element
            # that has turned to expand gets no q work: a lagged q pushing it
            # open would otherwise drain a rarefied gas below zero energy
            q_work = el_q[k] if dvol < 0.0 else 0.0
            e_new = (e_old - (0.5 * el_pgas[k] + q_work) * dvol / mass) / (1.0 + 0.5 * (gamma - 1.0) * dvol / vol)
            if not (e_new >= 0.0):
                if e_new != e_new:
                    return STATUS_NAN, any_active
                return STATUS_NEGATIVE_ENERGY, any_active
            p_new = (gamma - 1.0) * rho_mix * e_new
            el_energy[k] = e_new
            el_pgas[k] = p_new
            sig = -(p_new - mat[m, M_P_AMBIENT])
            el_sig_r[k] = sig
            el_sig_t[k] = sig
            c2 = gamma * (gamma - 1.0) * e_new
            if dv < 0.0:
                visc_a = q_lin * math.sqrt(c2) - 2.0 * q_quad * dv
        else:
            vol_crit = el_vol0[k] * mat[m, M_CRIT_RATIO]
            consolidated = vol < vol_crit
            # could it reconsolidate within the next step?  keep the elastic limit
            near = (not consolidated) and (vol - vol_crit < -2.0 * d_kk * vol * dt)
            # dissipation = work of the dynamic stresses actually applied during
            # this step (computed from the previous rates), so the energy ledger
            # measures the discrete system, not an idealisation of it
            if not implicit:  # (the implicit update books its own work in advance)
                energy[E_BAGNOLD] += (el_sd_r[k] * d_r + 2.0 * el_sd_t[k] * d_t) * vol_mid * dt
            energy[E_VISCOSITY_SAND] += -el_q[k] * d_kk * vol_mid * dt
            sig_r = 0.0
            sig_t = 0.0
            tangent = 0.0
            alpha = mat[m, M_ALPHA]
            beta = mat[m, M_BETA]
            d_e = (2.0 / 3.0) * abs(d_r - d_t)
            if alpha * d_e - beta * d_kk > 0.0:
                g = _bagnold_g(mat, m, vol, el_vol0[k])
                sig_r, sig_t, power, tangent = bagnold_stress(d_r, d_t, g, alpha, beta)
            el_sd_r[k] = sig_r
            el_sd_t[k] = sig_t
            # secant viscosity of the uniaxial Bagnold stress, σ_r = μ ε̇_r (implicit update)
            el_mu[k] = sig_r / d_r if (d_r < 0.0 and sig_r < 0.0) else 0.0
            if mat[m, M_CONSOLIDATION] == 0.0:
                if consolidated:
                    s = mat[m, M_KAPPA] * log_ratio(vol / vol_crit)
                    sig_r += s
                    sig_t += s
                    if vol < (1.0 - 1e-6) * vol_crit:
                        any_active = True  # consolidated beyond round-off-level strain
                if consolidated or near:
                    c2 = mat[m, M_KAPPA] / rho_mix
            else:
                if consolidated:
                    sc_r, sc_t, work = dp_update(
                        d_r, d_t, dt, el_sc_r[k], el_sc_t[k], mat[m, M_DP_E], mat[m, M_DP_NU],
                        mat[m, M_DP_SIGMA0], mat[m, M_DP_FRICTION], mat[m, M_DP_EPS0], mat[m, M_DP_M],
                    )
                    el_sc_r[k] = sc_r
                    el_sc_t[k] = sc_t
                    energy[E_PLASTIC] += work * vol_mid
                    sig_r += sc_r
                    sig_t += sc_t
                    any_active = True  # consolidated
                else:
                    el_sc_r[k] = 0.0
                    el_sc_t[k] = 0.0
                if consolidated or near:
                    c2 = mat[m, M_DP_MODULUS] / rho_mix
            if dv < 0.0 and (q_lin > 0.0 or q_quad > 0.0):
                q = rho_mix * (q_quad * dv * dv - q_lin * math.sqrt(c2) * dv)
                visc_a = q_lin * math.sqrt(c2) - 2.0 * q_quad * dv
            el_sig_r[k] = sig_r
            el_sig_t[k] = sig_t
            if not implicit_now:
                visc_a += tangent / (rho_mix * thickness)
        el_q[k] = q
        el_vol[k] = vol
        step = thickness / (visc_a + math.sqrt(visc_a * visc_a + c2)) if (visc_a > 0.0 or c2 > 0.0) else 1e300
        rate = abs(d_kk)
        limit = volume_limit
        if c2 > 0.0 and mat[m, M_TYPE] == TYPE_GRANULAR:
            # consolidated (or about to be): the elastic branch is stiff, so a
            # compression is resolved over several steps (lesson 2 of NOTES)
            limit = 0.1 * volume_limit
        if rate * step > limit:
            step = limit / rate
        el_dt[k] = step
    return STATUS_STOPPED, any_active


@njit(cache=True)
def _apply_pair_contact(ia, ib, x, v, node_mass, dt, va_old, vb_old, energy):
    """Kinematic, momentum-conserving, compression-only contact of node ia (inside) and ib (outside).

    The energy a contact removes is its impulse times the step-averaged
    velocity, J (v_old + v_new)/2 per node: zero for nodes resting in contact,
    ½ m v² for a node arrested from speed v (see :func:`advance`).
    """
    gap = x[ib] - x[ia]
    if x[ia] + dt * v[ia] <= x[ib] + dt * v[ib]:
        return False
    ma = node_mass[ia]
    mb = node_mass[ib]
    momentum = ma * v[ia] + mb * v[ib]
    vb_new = (momentum - ma * gap / dt) / (ma + mb)
    va_new = vb_new + gap / dt
    energy[E_CONTACT] += 0.5 * ma * (v[ia] - va_new) * (va_old + va_new)
    energy[E_CONTACT] += 0.5 * mb * (v[ib] - vb_new) * (vb_old + vb_new)
    v[ia] = va_new
    v[ib] = vb_new
    return True


@njit(cache=True)
def _merge_elements(k, el_left, el_mat, el_mass, el_vol0, el_vol, el_energy, el_pgas, el_sig_r, el_sig_t, el_q,
                    el_sc_r, el_sc_t, el_sd_r, el_sd_t, el_dt, el_origin, el_cum, x, v, node_mass, node_fixed, mat,
                    body_first_el, body_last_el, gauge_state, n_el, n_nodes, energy):
    """Merge element k with element k+1 (same body), removing their shared node.

    Conserves mass, momentum and gas internal energy exactly; the kinetic
    energy of the removed node's relative motion and any stored elastic energy
    lost by averaging the two strains are booked in the ledger (E_MERGE).
    """
    j = k + 1
    n = el_left[j]  # the shared node
    m = el_mat[k]
    # stored elastic energy before (elastic consolidation only; DP stresses are averaged)
    stored_before = 0.0
    stored_after = 0.0
    if mat[m, M_TYPE] == TYPE_GRANULAR and mat[m, M_CONSOLIDATION] == 0.0:
        ratio = mat[m, M_CRIT_RATIO]
        kappa = mat[m, M_KAPPA]
        stored_before = (consolidation_energy(el_vol[k], el_vol0[k] * ratio, kappa)
                         + consolidation_energy(el_vol[j], el_vol0[j] * ratio, kappa))
        stored_after = consolidation_energy(el_vol[k] + el_vol[j], (el_vol0[k] + el_vol0[j]) * ratio, kappa)
    mass_k = el_mass[k]
    mass_j = el_mass[j]
    wk = el_vol[k] / (el_vol[k] + el_vol[j])
    wj = 1.0 - wk
    mass = el_mass[k] + el_mass[j]
    el_energy[k] = (el_mass[k] * el_energy[k] + el_mass[j] * el_energy[j]) / mass
    el_mass[k] = mass
    el_vol0[k] += el_vol0[j]
    el_vol[k] += el_vol[j]
    if mat[m, M_TYPE] == TYPE_GAS:
        el_pgas[k] = (mat[m, M_GAMMA] - 1.0) * mass / el_vol[k] * el_energy[k]
    for arr in (el_sig_r, el_sig_t, el_q, el_sc_r, el_sc_t, el_sd_r, el_sd_t):
        arr[k] = wk * arr[k] + wj * arr[j]
    el_dt[k] = el_dt[k] + el_dt[j]
    # the shared node's mass and momentum go to its neighbours so that, with
    # half-element lumping, each node keeps half of each adjacent element:
    # node a gains half of element j, node b half of element k
    ia = n - 1
    ib = n + 1
    share_a = mass_j / (mass_k + mass_j)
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
    energy[E_MERGE] += (ke_before - ke_after) + (stored_before - stored_after)
    # close the gaps: elements after j shift down by one, nodes after n by one
    for kk in range(j, n_el - 1):
        el_left[kk] = el_left[kk + 1] - 1
        el_mat[kk] = el_mat[kk + 1]
        el_origin[kk] = el_origin[kk + 1]
        el_cum[kk] = el_cum[kk + 1]
        for arr in (el_mass, el_vol0, el_vol, el_energy, el_pgas, el_sig_r, el_sig_t, el_q, el_sc_r, el_sc_t,
                    el_sd_r, el_sd_t, el_dt):
            arr[kk] = arr[kk + 1]
    el_origin[n_el - 1] = el_origin[n_el]
    el_cum[n_el - 1] = el_cum[n_el]
    for i in range(n, n_nodes - 1):
        x[i] = x[i + 1]
        v[i] = v[i + 1]
        node_mass[i] = node_mass[i + 1]
        node_fixed[i] = node_fixed[i + 1]
    for b in range(body_first_el.shape[0]):
        if body_first_el[b] > k:
            body_first_el[b] -= 1
        if body_last_el[b] >= j:
            body_last_el[b] -= 1
    for g in range(gauge_state.shape[1]):
        if gauge_state[G_CURSOR, g] > k:
            gauge_state[G_CURSOR, g] -= 1


@njit(cache=True)
def _sand_gauge_lookup(r_g, x, el_left, k_first, k_last, cursor):
    """Element of a body containing radius r_g (searching from a cursor), or -1."""
    if r_g < x[el_left[k_first]] or r_g > x[el_left[k_last] + 1]:
        return -1
    k = min(max(cursor, k_first), k_last)
    while k > k_first and x[el_left[k]] > r_g:
        k -= 1
    while k < k_last and x[el_left[k] + 1] < r_g:
        k += 1
    return k


@njit(cache=True)
def _predicted_viscous_step(dt, cfl, x, v, acc, el_left, el_mat, el_mass, el_vol0, el_vol, mat, n_el):
    """Shorten ``dt`` where the coming step will itself create a fast compression.

    The stable step of each element is computed from its current rates, but a
    large nodal acceleration (2.7 GPa of gas on a light node, an impact) can
    raise the compression rate by orders of magnitude within one step, and
    the Bagnold viscous limit (∝ 1/rate) then fails.  For granular elements
    whose compression grows over the step, the rate predicted at the end of
    the step, |Δv + Δt Δa|/Δr, enters the viscous limit instead.
    """
    for k in range(n_el):
        m = el_mat[k]
        if mat[m, M_TYPE] != TYPE_GRANULAR:
            continue
        a = el_left[k]
        b = a + 1
        dv = v[b] - v[a]
        dv_pred = dv + dt * (acc[b] - acc[a])
        # only where compression grows by more than a quarter within the step:
        # smaller growth is covered by the CFL margin of the current-rate limit
        if dv_pred >= 0.0 or dv_pred >= 1.25 * min(dv, 0.0):
            continue
        thickness = x[b] - x[a]
        vol = el_vol[k]
        rate = -dv_pred / thickness
        g = _bagnold_g(mat, m, vol, el_vol0[k])
        kk = 2.0 * mat[m, M_ALPHA] / 3.0 + mat[m, M_BETA]
        rho_mix = el_mass[k] / vol
        visc_a = (4.0 / 3.0) * g * kk * kk * rate / (rho_mix * thickness)
        c2 = mat[m, M_KAPPA] / rho_mix
        step = cfl * thickness / (visc_a + math.sqrt(visc_a * visc_a + c2))
        if step < dt:
            dt = step
    return dt


@njit(cache=True)
def _onset_viscosity(v_star, x, el_left, el_mat, el_vol0, el_vol, el_mu, mat, n_el, all_elements):
    """Give elements that start compressing in this step their Bagnold viscosity now.

    The implicit update uses each element's secant viscosity from the last
    rates; an element that was not compressing has μ = 0 and would be
    squeezed freely for one step.  Its μ is taken instead at the rate of the
    explicit predictor v*, which (without the viscous resistance) bounds the
    real rate from above, so the onset is, if anything, over-damped.
    With ``all_elements`` every element's μ is re-evaluated at the rates of
    ``v_star`` (a Picard iteration after a first solve).
    """
    for k in range(n_el):
        if el_mu[k] > 0.0 and not all_elements:
            continue
        m = el_mat[k]
        if mat[m, M_TYPE] != TYPE_GRANULAR:
            continue
        a = el_left[k]
        dv = v_star[a + 1] - v_star[a]
        if dv >= 0.0:
            if all_elements:
                el_mu[k] = 0.0
            continue
        rate = dv / (x[a + 1] - x[a])
        kk = 2.0 * mat[m, M_ALPHA] / 3.0 + mat[m, M_BETA]
        el_mu[k] = (2.0 / 3.0) * _bagnold_g(mat, m, el_vol[k], el_vol0[k]) * kk * kk * (-rate)


@njit(cache=True)
def _implicit_bagnold_velocities(v, v_star, node_mass, node_fixed, el_mu, x, n_el, dt_avg, held_node, held_v,
                                 tri_c, tri_d):
    """Velocities with the Bagnold stress implicit: m (v - v*)/Δt = Σ ±μ (v_b - v_a)/h (planar, one body).

    μ is each element's secant viscosity σ_r/ε̇_r from the last rates, so the
    stress applied over the step is μ ε̇_r with the step's own rate: a
    linearly-implicit (Picard) treatment that is unconditionally stable and
    always dissipative (μ ε̇² >= 0), which removes the explicit viscous limit
    Δt <= ρ h²/(2 μ_t).  Fixed nodes and ``held_node`` are Dirichlet nodes.
    Solved with the Thomas algorithm.
    """
    n = n_el + 1
    inv_dt = 1.0 / dt_avg
    # forward sweep over rows i = 0..n-1; row i: -c_{i-1} v_{i-1} + (m/Δt + c_{i-1} + c_i) v_i - c_i v_{i+1} = m v*/Δt
    c_right = 0.0
    for i in range(n):
        c_left = c_right
        c_right = 0.0
        if i < n - 1 and el_mu[i] != 0.0:
            c_right = el_mu[i] / (x[i + 1] - x[i])
        if node_fixed[i] or i == held_node:
            diag = 1.0
            lower = 0.0
            upper = 0.0
            rhs = 0.0 if node_fixed[i] else held_v
        else:
            diag = node_mass[i] * inv_dt + c_left + c_right
            lower = -c_left
            upper = -c_right
            rhs = node_mass[i] * v_star[i] * inv_dt
        if i > 0:
            inv = 1.0 / (diag - lower * tri_c[i - 1])
            tri_c[i] = upper * inv
            tri_d[i] = (rhs - lower * tri_d[i - 1]) * inv
        else:
            inv = 1.0 / diag
            tri_c[i] = upper * inv
            tri_d[i] = rhs * inv
    v[n - 1] = tri_d[n - 1]
    for i in range(n - 2, -1, -1):
        v[i] = tri_d[i] - tri_c[i] * v[i + 1]


@njit(cache=True)
def advance(
    x, v, node_mass, node_fixed, force,
    el_left, el_mat, el_mass, el_vol0, el_vol, el_energy, el_pgas,
    el_sig_r, el_sig_t, el_q, el_sc_r, el_sc_t, el_sd_r, el_sd_t, el_mu, el_dt, el_origin, el_cum,
    mat, body_first_el, body_last_el, wall_node,
    settings, clock, energy,
    slug_record, wall_bins,
    gauge_r, gauge_body, gauge_state, gauge_bins,
    front_bins, snap_t, snap_rho, snap_v, snap_x, snap_count,
):
    """Advance the solution until a stop criterion, the time limit or a full buffer.

    Bins: bin k covers [k t_bin, (k+1) t_bin).  ``wall_bins[0, k]`` holds the
    wall impulse; ``gauge_bins[3 g + 0/1/2, k]`` hold ∫p_s dt, ∫p_d dt and the
    mass flux ∫ρ v dt through the gauge; ``front_bins[f, k]`` the fronts at
    the end of bin k.  Returns a status code (module constants).
    """
    spherical = settings[S_SPHERICAL] != 0.0
    cfl = settings[S_CFL]
    growth = settings[S_DT_GROWTH]
    volume_limit = settings[S_VOLUME_LIMIT]
    t_end = settings[S_T_END]
    dt_min = settings[S_DT_MIN]
    dt_max = settings[S_DT_MAX]
    stop_mode = int(settings[S_STOP_MODE])
    t_bin = settings[S_T_BIN]
    max_steps = settings[S_MAX_STEPS]
    snap_every = int(settings[S_SNAP_EVERY])
    wall_x = settings[S_WALL_X]
    p_gauge_ambient = settings[S_P_AMBIENT_GAUGE]
    n_bins = front_bins.shape[1]
    n_bodies = body_first_el.shape[0]
    n_gauges = gauge_r.shape[0]
    n_el = int(clock[C_N_ELEMENTS])
    n_nodes = n_el + n_bodies
    implicit = settings[S_IMPLICIT_BAGNOLD] != 0.0 and not spherical and n_bodies == 1
    skip_free_flight = settings[S_SKIP_FREE_FLIGHT] != 0.0
    v_star = np.zeros(n_nodes)
    v_old = np.zeros(n_nodes)
    inv_mass = 1.0 / node_mass  # refreshed after merges
    acc = np.zeros(n_nodes)
    tri_c = np.zeros(n_nodes)
    tri_d = np.zeros(n_nodes)
    merge_dt = settings[S_MERGE_DT]
    n_merges = clock[C_N_MERGES]
    contact_v_old = np.zeros(2 * max(n_bodies - 1, 1))

    t = clock[C_TIME]
    dt_prev = clock[C_DT_PREV]
    steps = clock[C_STEPS]
    status = STATUS_STOPPED
    any_active = True

    while True:
        if t >= t_end:
            status = STATUS_TIME_LIMIT
            break
        if steps >= max_steps:
            status = STATUS_STEP_LIMIT
            break
        # -- the step size -------------------------------------------------
        compute_forces(x, force, el_left, el_vol, el_sig_r, el_sig_t, el_q, el_sd_r, n_el, spherical, implicit)
        dt = dt_max
        for k in range(n_el):
            if el_dt[k] < dt:
                dt = el_dt[k]
        dt *= cfl
        if not implicit:
            # accelerations the coming step will see; touching contact pairs move together
            for i in range(n_nodes):
                acc[i] = 0.0 if node_fixed[i] else force[i] * inv_mass[i]
            for bdy in range(n_bodies - 1):
                ia, ib = _interface_nodes(bdy, el_left, body_first_el, body_last_el)
                if x[ib] <= x[ia] and acc[ia] > acc[ib]:
                    acc[ia] = (force[ia] + force[ib]) / (node_mass[ia] + node_mass[ib])
                    acc[ib] = acc[ia]
            dt = _predicted_viscous_step(dt, cfl, x, v, acc, el_left, el_mat, el_mass, el_vol0, el_vol, mat, n_el)
        if dt_prev > 0.0:
            if dt > growth * dt_prev:
                dt = growth * dt_prev
        elif dt > settings[S_DT_FIRST]:
            dt = settings[S_DT_FIRST]
        if not (dt >= dt_min):
            status = STATUS_DT_COLLAPSE if dt == dt else STATUS_NAN
            break
        if t + dt > t_end:
            dt = t_end - t
        if int((t + dt) / t_bin) >= n_bins:
            status = STATUS_BUFFER_FULL
            break

        # -- momentum: v^{n+1/2} = v^{n-1/2} + (Δt_avg) F/m ----------------
        dt_avg = 0.5 * (dt_prev + dt)
        v_wall_old = v[wall_node] if wall_node >= 0 else 0.0
        if implicit:
            for i in range(n_nodes):
                v_old[i] = v[i]
        for bdy in range(n_bodies - 1):
            ia, ib = _interface_nodes(bdy, el_left, body_first_el, body_last_el)
            contact_v_old[2 * bdy] = v[ia]
            contact_v_old[2 * bdy + 1] = v[ib]
        for i in range(n_nodes):
            if node_fixed[i]:
                v[i] = 0.0
            else:
                v[i] += dt_avg * force[i] * inv_mass[i]

        if implicit:
            for i in range(n_nodes):
                v_star[i] = v[i]
            _onset_viscosity(v_star, x, el_left, el_mat, el_vol0, el_vol, el_mu, mat, n_el, False)
            # a node that rests on the wall is solved as held straight away (one
            # solve instead of two); it is released if the wall would have to pull
            held = wall_node >= 0 and x[wall_node] >= wall_x and v_star[wall_node] > 0.0
            if not held:
                _implicit_bagnold_velocities(v, v_star, node_mass, node_fixed, el_mu, x, n_el, dt_avg, -1, 0.0,
                                             tri_c, tri_d)
            if wall_node >= 0 and (held or x[wall_node] + dt * v[wall_node] > wall_x):
                # the wall holds the node: solve again with its velocity prescribed,
                # the wall impulse is the residual of that node's momentum balance
                v_held = (wall_x - x[wall_node]) / dt
                _implicit_bagnold_velocities(v, v_star, node_mass, node_fixed, el_mu, x, n_el, dt_avg, wall_node,
                                             v_held, tri_c, tri_d)
                k_w = wall_node - 1
                c_w = el_mu[k_w] / (x[wall_node] - x[wall_node - 1])
                reaction = node_mass[wall_node] * (v_held - v_star[wall_node]) / dt_avg - c_w * (v[wall_node - 1] - v_held)
                if reaction > 0.0:
                    # the wall would pull: the node leaves, solve it free
                    _implicit_bagnold_velocities(v, v_star, node_mass, node_fixed, el_mu, x, n_el, dt_avg, -1, 0.0,
                                                 tri_c, tri_d)
                else:
                    # express it as the unconstrained velocity the node would have had
                    v[wall_node] = v_held - reaction * dt_avg / node_mass[wall_node]

        # -- contacts: interfaces between bodies, then the rigid wall -------
        for bdy in range(n_bodies - 1):
            ia, ib = _interface_nodes(bdy, el_left, body_first_el, body_last_el)
            _apply_pair_contact(ia, ib, x, v, node_mass, dt, contact_v_old[2 * bdy], contact_v_old[2 * bdy + 1], energy)
        if wall_node >= 0:
            if x[wall_node] + dt * v[wall_node] > wall_x:
                v_new = (wall_x - x[wall_node]) / dt
                impulse = node_mass[wall_node] * (v[wall_node] - v_new)
                energy[E_CONTACT] += 0.5 * impulse * (v_wall_old + v_new)
                energy[E_WALL_IMPULSE] += impulse
                v[wall_node] = v_new
                if slug_record[R_FIRST_ARREST_T] < 0.0:
                    # the first node's arrest is spread over time afterwards (see scenes.slug)
                    slug_record[R_FIRST_ARREST_T] = t
                    slug_record[R_FIRST_ARREST_J] = impulse
                else:
                    _deposit(wall_bins, 0, t, t + dt, t_bin, impulse / dt)
                if impulse > 0.0:
                    slug_record[R_LEAVE_T] = t + dt  # the last time the wall was pushed

        if implicit:
            # energy the implicit viscous forces removed in this step: their work
            # with the step-mean velocities, so that it matches the kinetic energy
            # change of the velocity update exactly
            for k in range(n_el):
                if el_mu[k] != 0.0:
                    a = el_left[k]
                    dv_new = v[a + 1] - v[a]
                    dv_old = v_old[a + 1] - v_old[a]
                    energy[E_BAGNOLD] += el_mu[k] / (x[a + 1] - x[a]) * dv_new * 0.5 * (dv_old + dv_new) * dt_avg

        # -- positions -------------------------------------------------------
        for i in range(n_nodes):
            x[i] += dt * v[i]

        status, any_active = update_elements(
            x, v, dt, dt_prev, el_left, el_mat, el_mass, el_vol0, el_vol, el_energy, el_pgas,
            el_sig_r, el_sig_t, el_q, el_sc_r, el_sc_t, el_sd_r, el_sd_t, el_mu, el_dt, mat, n_el, spherical,
            volume_limit, energy, implicit, implicit and t + dt >= settings[S_T_RESOLVE], skip_free_flight,
        )
        if status != STATUS_STOPPED:
            break
        if merge_dt > 0.0:
            # an element whose stable step fell below the floor joins its
            # thinner-stepped neighbour in the same body (never below 2 per body)
            k = 0
            while k < n_el:
                if cfl * el_dt[k] < merge_dt:
                    bdy = 0
                    while body_last_el[bdy] < k:
                        bdy += 1
                    if body_last_el[bdy] - body_first_el[bdy] >= 2:
                        if k == body_last_el[bdy]:
                            kk = k - 1
                        elif k == body_first_el[bdy]:
                            kk = k
                        else:
                            kk = k - 1 if el_dt[k - 1] < el_dt[k + 1] else k
                        _merge_elements(kk, el_left, el_mat, el_mass, el_vol0, el_vol, el_energy, el_pgas,
                                        el_sig_r, el_sig_t, el_q, el_sc_r, el_sc_t, el_sd_r, el_sd_t, el_dt,
                                        el_origin, el_cum, x, v, node_mass, node_fixed, mat, body_first_el, body_last_el,
                                        gauge_state, n_el, n_nodes, energy)
                        n_el -= 1
                        n_nodes -= 1
                        n_merges += 1.0
                        inv_mass[:n_nodes] = 1.0 / node_mass[:n_nodes]
                k += 1
        t_old = t
        t += dt
        steps += 1.0
        dt_prev = dt

        # -- records ---------------------------------------------------------
        if wall_node >= 0 and slug_record[R_SECOND_NODE_T] < 0.0 and slug_record[R_FIRST_ARREST_T] >= 0.0:
            if v[wall_node - 1] <= 0.5 * v[0] or v[wall_node - 1] <= 0.0:
                slug_record[R_SECOND_NODE_T] = t
        for gi in range(n_gauges):
            # Eulerian station: the momentum that crosses r_g in the step is
            # Δm v_g (Δm from the Lagrangian mass inside r_g, so that the mass
            # through a gauge is exact) plus the static pressure impulse p_s Δt.
            r_g = gauge_r[gi]
            area = r_g * r_g if spherical else 1.0
            bdy = gauge_body[gi]
            cursor = int(gauge_state[G_CURSOR, gi])
            k = -1
            if bdy >= 0:
                k_first = body_first_el[bdy]
                k_last = body_last_el[bdy]
                k = _sand_gauge_lookup(r_g, x, el_left, k_first, k_last, cursor)
            else:
                # any body (bare charge: detonation products or air, whichever is there)
                k_first = 0
                k_last = n_el - 1
                for b2 in range(n_bodies):
                    k = _sand_gauge_lookup(r_g, x, el_left, body_first_el[b2], body_last_el[b2], cursor)
                    if k >= 0:
                        break
            if k >= 0:
                gauge_state[G_CURSOR, gi] = k
                a = el_left[k]
                w = (r_g - x[a]) / (x[a + 1] - x[a])
                vel = (1.0 - w) * v[a] + w * v[a + 1]
                rho = el_mass[k] / el_vol[k]
                m_in = el_cum[k] - el_cum[k_first] + rho * (_element_volume(x[a], r_g, spherical))
                if mat[el_mat[k], M_TYPE] == TYPE_GAS:
                    p_s = el_pgas[k] - p_gauge_ambient
                else:
                    p_s = -(el_sig_r[k] + 2.0 * el_sig_t[k]) / 3.0 - p_gauge_ambient
            elif bdy >= 0 and r_g >= x[el_left[k_last] + 1]:
                m_in = el_cum[k_last + 1] - el_cum[k_first]
                vel = v[el_left[k_last] + 1]
                p_s = 0.0
            elif bdy >= 0:
                m_in = 0.0
                vel = v[el_left[k_first]]
                p_s = 0.0
            else:
                m_in = gauge_state[G_MASS_INSIDE, gi]
                vel = 0.0
                p_s = 0.0
            m_prev = gauge_state[G_MASS_INSIDE, gi]
            crossed = (m_prev - m_in) if m_prev >= 0.0 else 0.0
            gauge_state[G_MASS_INSIDE, gi] = m_in
            flux = crossed * vel / area  # momentum per area that crossed in this step
            if k < 0 and crossed == 0.0:
                if gauge_state[G_T_ARRIVAL, gi] >= 0.0 and gauge_state[G_T_DEPARTURE, gi] < 0.0 and bdy >= 0:
                    if r_g < x[el_left[k_first]]:
                        gauge_state[G_T_DEPARTURE, gi] = t_old
                continue
            _deposit(gauge_bins, 3 * gi, t_old, t, t_bin, p_s)
            _deposit(gauge_bins, 3 * gi + 1, t_old, t, t_bin, p_s + flux / dt)
            _deposit(gauge_bins, 3 * gi + 2, t_old, t, t_bin, crossed / (area * dt))
            if k >= 0 and mat[el_mat[k], M_TYPE] == TYPE_GAS:
                # air gauge: arrival when the overpressure first shows, phase end when it turns negative
                if gauge_state[G_T_ARRIVAL, gi] < 0.0:
                    if p_s > 1e-3 * p_gauge_ambient:
                        gauge_state[G_T_ARRIVAL, gi] = t
                elif gauge_state[G_PHASE_DONE, gi] == 0.0 and p_s < 0.0:
                    gauge_state[G_PHASE_DONE, gi] = 1.0
                    gauge_state[G_T_DEPARTURE, gi] = t
                if gauge_state[G_T_ARRIVAL, gi] >= 0.0 and gauge_state[G_PHASE_DONE, gi] == 0.0:
                    gauge_state[G_IMPULSE, gi] += p_s * dt + flux
            elif gauge_state[G_T_DEPARTURE, gi] < 0.0:
                if gauge_state[G_T_ARRIVAL, gi] < 0.0:
                    gauge_state[G_T_ARRIVAL, gi] = t_old
                gauge_state[G_IMPULSE, gi] += p_s * dt + flux
                if k < 0 and r_g < x[el_left[k_first]]:
                    gauge_state[G_T_DEPARTURE, gi] = t
        k_old = int(t_old / t_bin)
        k_new = int(t / t_bin)
        if k_new > k_old:
            # fronts at the end of each completed bin
            for kb in range(k_old, min(k_new, n_bins)):
                front_bins[FRONT_GAS, kb] = x[el_left[body_last_el[0]] + 1]
                if n_bodies > 1:
                    front_bins[FRONT_TRAILING, kb] = x[el_left[body_first_el[1]]]
                    front_bins[FRONT_LEADING, kb] = x[el_left[body_last_el[1]] + 1]
                    if mat[el_mat[body_first_el[1]], M_TYPE] == TYPE_GAS:
                        p_best = -1.0
                        r_best = x[el_left[body_first_el[1]]]
                        for k in range(body_first_el[1], body_last_el[1] + 1):
                            if el_pgas[k] > p_best:
                                p_best = el_pgas[k]
                                r_best = 0.5 * (x[el_left[k]] + x[el_left[k] + 1])
                        front_bins[FRONT_SHOCK, kb] = r_best
                if snap_every > 0 and (kb + 1) % snap_every == 0 and snap_count[0] < snap_t.shape[0]:
                    s = snap_count[0]
                    snap_t[s] = t
                    for k in range(n_el):
                        mm = el_mat[k]
                        a = el_left[k]
                        if mat[mm, M_TYPE] == TYPE_GRANULAR:
                            rb = mat[mm, M_RHO_INIT] * el_vol0[k] / el_vol[k]
                            rb = rb if rb < mat[mm, M_RHO_CRIT] else mat[mm, M_RHO_CRIT]
                        else:
                            rb = el_mass[k] / el_vol[k]
                        # a merged element fills every original element it contains
                        for k0 in range(el_origin[k], el_origin[k + 1]):
                            snap_rho[s, k0] = rb
                            snap_v[s, k0] = 0.5 * (v[a] + v[a + 1])
                            snap_x[s, k0] = 0.5 * (x[a] + x[a + 1])
                    snap_count[0] = s + 1

        # -- stop criteria ---------------------------------------------------
        if stop_mode == STOP_SLUG:
            # no stored elastic energy and no momentum toward the wall: the
            # Bagnold stress only dissipates (it drives neighbours to a common
            # velocity), so the momentum toward the wall cannot grow again and
            # the wall is never pushed again.  "No momentum" allows round-off:
            # an element left at rest on the wall exactly at rho_crit keeps its
            # node creeping at ~1e-8 m/s forever
            if slug_record[R_FIRST_ARREST_T] >= 0.0 and not any_active:
                p_toward = 0.0
                for i in range(n_nodes):
                    if v[i] > 0.0:
                        p_toward += node_mass[i] * v[i]
                if p_toward <= settings[S_REST_MOMENTUM]:
                    status = STATUS_STOPPED
                    break
            if settings[S_REST_ENERGY] > 0.0 and steps % 64.0 == 0.0 and slug_record[R_FIRST_ARREST_T] >= 0.0:
                # a slow slug may come to rest on the target instead of leaving it:
                # once its kinetic + stored energy is this small, any further
                # impulse is below sqrt(2 M E) and the pulse is over
                remaining = 0.0
                for i in range(n_nodes):
                    remaining += 0.5 * node_mass[i] * v[i] * v[i]
                for k in range(n_el):
                    mm = el_mat[k]
                    if mat[mm, M_TYPE] == TYPE_GRANULAR:
                        remaining += consolidation_energy(el_vol[k], el_vol0[k] * mat[mm, M_CRIT_RATIO],
                                                          mat[mm, M_KAPPA])
                if remaining < settings[S_REST_ENERGY]:
                    status = STATUS_STOPPED
                    break
        elif stop_mode == STOP_TRAILING_EDGE:
            done = True
            for gi in range(n_gauges):
                if gauge_state[G_T_DEPARTURE, gi] < 0.0:
                    done = False
            if done:
                status = STATUS_STOPPED
                break
        elif stop_mode == STOP_POSITIVE_PHASE:
            done = True
            for gi in range(n_gauges):
                if gauge_state[G_PHASE_DONE, gi] == 0.0:
                    done = False
            if done:
                status = STATUS_STOPPED
                break
        if steps % 256.0 == 0.0:
            # cheap periodic finiteness check of the nodal state
            for i in range(n_nodes):
                if not (abs(v[i]) < 1e300) or not (abs(x[i]) < 1e300):
                    status = STATUS_NAN
                    break
            if status == STATUS_NAN:
                break

    clock[C_TIME] = t
    clock[C_DT_PREV] = dt_prev
    clock[C_STEPS] = steps
    clock[C_N_ELEMENTS] = n_el
    clock[C_N_MERGES] = n_merges
    return status
