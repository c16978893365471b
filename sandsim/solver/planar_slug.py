r"""The planar slug's fast path: the time loop of :func:`kernel.advance`, fused, for one granular body on a target.

The section 4 slug is the simplest scene the kernel runs: one body of sand
(elastic consolidation, Eq. 3.23, no artificial viscosity), planar, the
Bagnold stress implicit, a rigid wall or a movable target (a free or
supported plate, a sandwich) at the last node, no gauges, no merging.  The
general loop makes a dozen passes over the mesh per step, one per stage,
through the general element functions; here a step is:

* **forward** over the nodes: the elastic forces, the explicit predictor v*,
  the onset viscosity of elements that start compressing, and the forward
  sweep of the Thomas algorithm of the implicit Bagnold solve;
* the wall's hold and release, decided on the last row alone: the rows
  before it are the same whether the wall node is held or free, so one
  forward sweep serves both (the general loop solves up to twice);
* **backward**: the back substitution, the Bagnold work, the node moves;
* **every element's update** as one loop with no branch and no library call,
  which the compiler vectorises: the Bagnold stress of uniaxial strain in
  closed form, λ from a cube root refined from the last step's (three Halley
  steps instead of the library's cube root, which cost a fifth of the
  general loop), the consolidation stress by the series of the log, the
  elastic step without a division; what that loop cannot do (a root that
  jumped, consolidation beyond the series' range) is redone after it, for
  the few elements concerned, from the exact values.

Every formula is the model's, from :mod:`sandsim.materials` (closed forms
tested equal to the general ones).  The two loops differ only in rounding:
1e-15 per operation, which the wall contact and the switch into
consolidation amplify to about 1e-7 in I_t and p_peak (more on a thin front
that rattles on too coarse a mesh, inside that mesh's error).  Where the
scene is not this one, :func:`applies` says so and the general loop runs;
``DEFAULT_SETTINGS.replace(planar_fast_path=False)`` runs it too, for comparison.
"""

import math

import numpy as np

from .._jit import inlined, inlined_callable, time_loop
from ..materials.granular import (
    LOG_SERIES_LOWEST_RATIO,
    RHO_BAR_MAX,
    bagnold_g,
    bagnold_secant_viscosity,
    consolidation_stress_at_ratio,
    consolidation_stress_near_critical,
    linear_concentration_from_root,
    relative_density,
    uniaxial_bagnold_stress,
)
from . import kernel as K


def applies(problem):
    """Whether ``problem`` is the planar slug this loop covers (else the general loop runs)."""
    mesh, settings = problem.mesh, problem.settings
    if mesh.spherical or mesh.bodies.first_el.shape[0] != 1 or not settings.planar_fast_path:
        return False
    if not settings.implicit_bagnold or settings.merge_dt > 0.0 or problem.merge_time_fraction > 0.0:
        return False
    materials = mesh.materials
    rows = np.unique(mesh.elements.mat)
    if rows.size != 1:
        return False
    row = materials[rows[0]]
    if (row[K.M_TYPE] != K.TYPE_GRANULAR or row[K.M_CONSOLIDATION] != 0.0 or row[K.M_Q_LINEAR] != 0.0
            or row[K.M_Q_QUADRATIC] != 0.0):
        return False
    n_el = mesh.n_elements
    if problem.wall_node != n_el:
        return False
    if problem.recorder.gauge_r.size or np.any(mesh.nodes.fixed[: n_el + 1]):
        return False
    return problem.stop_mode in (K.STOP_SLUG, K.STOP_TIME)


@inlined
def planar_elastic_step(thickness, mass, inv_modulus):
    """The elastic step Δx/c of a planar element, c² = modulus Δx/M: sqrt(Δx M / modulus), no division."""
    return math.sqrt(thickness * mass * inv_modulus)


ROOT_TOLERANCE = 1e-13
"""|s³ - a|/a above which a refined cube root counts as unconverged and is redone from the exact root."""


@inlined_callable
def refined_cube_root(a, guess):
    """a^{1/3} by three Halley steps s ← s (s³ + 2a)/(2s³ + a) from ``guess``; returns (s, s³/a - 1).

    Cubic convergence: from the last step's root of an element whose volume changed by up to the volume
    limit (a factor 1.2) the result is exact to round-off; no library call, so the loop around it
    vectorises.  A larger jump shows in the residual s³ - a and is redone from the exact root.
    """
    s = guess
    for _ in range(3):
        s3 = s * s * s
        s = s * (s3 + 2.0 * a) / (2.0 * s3 + a)
    return s, s * s * s - a


@inlined
def _smallest(values, n, start):
    """min(start, values[:n]) with four running minima, so that the comparisons do not wait on each other."""
    m0 = start
    m1 = start
    m2 = start
    m3 = start
    n4 = n - n % 4
    for k in range(0, n4, 4):
        m0 = values[k] if values[k] < m0 else m0
        m1 = values[k + 1] if values[k + 1] < m1 else m1
        m2 = values[k + 2] if values[k + 2] < m2 else m2
        m3 = values[k + 3] if values[k + 3] < m3 else m3
    for k in range(n4, n):
        m0 = values[k] if values[k] < m0 else m0
    return min(min(m0, m1), min(m2, m3))


@inlined
def _update_element(k, x, v, elements, work, constants, dt, implicit_now, free, guess):
    """One element's stresses, viscosity and stable step from the new positions and velocities.

    The planar granular case of :func:`kernel.update_elements` (Eqs. 3.8-3.24 through
    :mod:`sandsim.materials`): the mid-step rate; λ from the cube root (ρ̄_max/ρ̄)^{1/3}, refined from
    ``guess`` (:func:`refined_cube_root`); the Bagnold stress in closed form; the consolidation stress by
    the series of the log (exact above ``LOG_SERIES_LOWEST_RATIO`` of V/V_crit; the caller redoes the
    others); the step.  ``free``: in free flight (no stress, the volume limit only).  Selects only, no
    branch, so that a loop over it vectorises.  Returns (consolidated beyond round-off, beyond the series'
    range, not of positive volume, root unconverged) as 0/1.
    """
    (alpha, beta, kappa, inv_kappa, prefactor, g_crit, root_cube_crit, volume_limit, stiff_volume_limit,
     transient_floor) = constants
    thickness = x[k + 1] - x[k]
    dv = v[k + 1] - v[k]
    ratio = thickness * work.inv_vol_crit[k]  # V/V_crit
    consolidated = ratio < 1.0
    rate = dv / (thickness - 0.5 * dt * dv)  # at the mid-step configuration
    a = max(thickness * work.root_scale[k], root_cube_crit)
    root, residual = refined_cube_root(a, guess)
    work.root[k] = root
    g = g_crit if consolidated else bagnold_g(linear_concentration_from_root(root), prefactor)
    work.g[k] = g
    s_dyn, s_dyn_t, mu_k, tangent = uniaxial_bagnold_stress(rate, g, alpha, beta)
    s_con = consolidation_stress_near_critical(ratio, kappa)
    # stiff: consolidated, or could reconsolidate within the step (kernel._consolidation)
    stiff = consolidated or ratio - 1.0 < -2.0 * rate * ratio * dt
    limit = stiff_volume_limit if stiff else volume_limit
    if implicit_now:
        step = planar_elastic_step(thickness, elements.mass[k], inv_kappa) if stiff else 1e300
    else:
        c2 = kappa * thickness / elements.mass[k] if stiff else 0.0
        step = K._element_step(thickness, tangent / elements.mass[k], c2, 0.0, limit, transient_floor)
    magnitude = abs(rate)
    step = limit / magnitude if step * magnitude > limit else step  # at most ``limit`` volume change
    free_step = volume_limit * thickness / dv if dv > 0.0 else 1e300
    elements.dt[k] = free_step if free else step
    elements.vol[k] = thickness
    elements.sig_dynamic_r[k] = 0.0 if free else s_dyn
    elements.sig_dynamic_t[k] = 0.0 if free else s_dyn_t
    elements.mu[k] = 0.0 if free else mu_k
    elements.sig_consolidation_r[k] = s_con
    elements.sig_r[k] = 0.0 if free else s_dyn + s_con
    elements.sig_t[k] = 0.0 if free else s_dyn_t + s_con
    return (1 if ratio < 1.0 - 1e-6 else 0, 1 if ratio < LOG_SERIES_LOWEST_RATIO else 0,
            0 if thickness > 0.0 else 1, 0 if abs(residual) <= ROOT_TOLERANCE * a else 1)


@inlined
def _update_elements(x, v, elements, work, constants, dt, implicit_now, skip_free_flight, n_el):
    """:func:`_update_element` for every element, as one vectorisable loop; returns the summed counts.

    Free flight (:func:`kernel.update_elements`): loose, not compressing, no stress applied in the
    last step; the flag is kept for :func:`_repair`.
    """
    n_active = 0
    n_deep = 0
    n_bad = 0
    n_root = 0
    for k in range(n_el):
        free = (skip_free_flight and v[k + 1] >= v[k] and (x[k + 1] - x[k]) * work.inv_vol_crit[k] >= 1.0
                and work.coupling[k] == 0.0 and elements.sig_dynamic_r[k] == 0.0)
        work.free[k] = 1.0 if free else 0.0
        active, deep, bad, root_bad = _update_element(k, x, v, elements, work, constants, dt, implicit_now, free,
                                                      work.root[k])
        n_active += active
        n_deep += deep
        n_bad += bad
        n_root += root_bad
    return n_active, n_deep, n_bad, n_root


@inlined
def _repair(x, v, elements, work, constants, dt, implicit_now, n_el, n_deep, n_root):
    """What the vectorised update leaves: roots that did not converge (redone from the exact root) and
    consolidation beyond the series' range (the library log, Eq. 3.23)."""
    kappa = constants[2]
    root_cube_crit = constants[6]
    for k in range(n_el):
        ratio = elements.vol[k] * work.inv_vol_crit[k]
        if n_root > 0:
            a = max(elements.vol[k] * work.root_scale[k], root_cube_crit)
            if abs(work.root[k] ** 3 - a) > ROOT_TOLERANCE * a:
                _update_element(k, x, v, elements, work, constants, dt, implicit_now, work.free[k] != 0.0,
                                np.cbrt(a))
        if n_deep > 0 and ratio < LOG_SERIES_LOWEST_RATIO:
            s_con = consolidation_stress_at_ratio(ratio, kappa)
            elements.sig_consolidation_r[k] = s_con
            elements.sig_r[k] = elements.sig_dynamic_r[k] + s_con
            elements.sig_t[k] = elements.sig_dynamic_t[k] + s_con


@time_loop
def advance_planar_slug(materials, nodes, elements, bodies, gauges, records, work, settings, clock, ledger):
    """:func:`kernel.advance` for the planar slug (module docstring): same arguments, statuses and state."""
    x, v, mass, inv_mass, force = nodes.x, nodes.v, nodes.mass, nodes.inv_mass, nodes.force
    vol0, vol_now, mu = elements.vol0, elements.vol, elements.mu
    sig_r, sig_dynamic_r, sig_consolidation = elements.sig_r, elements.sig_dynamic_r, elements.sig_consolidation_r
    dt_stable = elements.dt
    v_old, v_star, tri_c, tri_d = work.v_old, work.v_star, work.tri_c, work.tri_d
    coupling, inv_vol_crit, root_scale, root, g_el = work.coupling, work.inv_vol_crit, work.root_scale, work.root, \
        work.g
    m = elements.mat[0]
    alpha = materials[m, K.M_ALPHA]
    beta = materials[m, K.M_BETA]
    crit_ratio = materials[m, K.M_CRIT_RATIO]
    rho_init = materials[m, K.M_RHO_INIT]
    rho_crit = materials[m, K.M_RHO_CRIT]
    prefactor = materials[m, K.M_G_PREFACTOR]
    g_crit = materials[m, K.M_G_CRIT]
    kappa = materials[m, K.M_KAPPA]
    inv_kappa = 1.0 / kappa
    root_cube_crit = RHO_BAR_MAX / rho_crit  # ρ̄_max/ρ̄ stops at ρ̄_crit (Eq. 3.24)
    cfl = settings[K.S_CFL]
    growth = settings[K.S_DT_GROWTH]
    volume_limit = settings[K.S_VOLUME_LIMIT]
    skip_free_flight = settings[K.S_SKIP_FREE_FLIGHT] != 0.0
    t_end = settings[K.S_T_END]
    t_bin = settings[K.S_T_BIN]
    t_resolve = settings[K.S_T_RESOLVE]
    dt_max = settings[K.S_DT_MAX]
    n_bins = records.front_bins.shape[1]
    constants = (alpha, beta, kappa, inv_kappa, prefactor, g_crit, root_cube_crit, volume_limit,
                 settings[K.S_STIFF_VOLUME_FRACTION] * volume_limit, K.transient_step_floor(settings[K.S_DT_MIN], cfl))
    t = clock[K.C_TIME]
    dt_prev = clock[K.C_DT_PREV]
    steps = clock[K.C_STEPS]
    n_el = int(clock[K.C_N_ELEMENTS])
    wn = n_el  # the wall node
    slice_end = steps + settings[K.S_SLICE_STEPS] if settings[K.S_SLICE_STEPS] > 0.0 else np.inf
    K._refresh_inverse_masses(nodes, n_el + 1)
    # the per-element state of this loop, exact at the start of the run; a later call (slices) goes on with
    # it, so that slicing changes no number
    step_min = dt_max
    for k in range(n_el):
        inv_vol_crit[k] = 1.0 / (vol0[k] * crit_ratio)
        root_scale[k] = RHO_BAR_MAX / (rho_init * vol0[k])
        if steps == 0.0:
            root[k] = np.cbrt(RHO_BAR_MAX / relative_density(vol_now[k], vol0[k], rho_init, rho_crit))
            g_el[k] = K._element_g(materials, m, vol_now[k], vol0[k])
            sig_consolidation[k] = sig_r[k] - sig_dynamic_r[k]
        if dt_stable[k] < step_min:
            step_min = dt_stable[k]
    status = K.STATUS_RUNNING
    while status == K.STATUS_RUNNING:
        status = K._limits_reached(settings, t, steps)
        if status != K.STATUS_RUNNING:
            break
        if steps >= slice_end:
            status = K.STATUS_SLICE
            break
        # --- the step size (kernel.step_size; implicit, so no predicted viscous limit)
        dt = step_min * cfl
        if dt_prev > 0.0:
            if dt > growth * dt_prev:
                dt = growth * dt_prev
        elif dt > settings[K.S_DT_FIRST]:
            dt = settings[K.S_DT_FIRST]
        if not (dt >= settings[K.S_DT_MIN]):
            status = K.STATUS_DT_COLLAPSE if dt == dt else K.STATUS_NAN
            break
        if t + dt > t_end:
            dt = t_end - t
        if int((t + dt) / t_bin) >= n_bins:
            status = K.STATUS_BUFFER_FULL
            break
        dt_avg = 0.5 * (dt_prev + dt)
        inv_dt = 1.0 / dt_avg
        work.wall_v_old[0] = v[wn]
        # --- forward: the elastic forces (the Bagnold part is implicit), the predictor v*, the onset
        # viscosity of elements that start compressing, and the forward sweep of the implicit solve
        # (kernel._implicit_bagnold_velocities), one node behind the predictor
        s_left = 0.0
        c_left = 0.0
        r_prev = 0.0  # c_{k-1} / w_{k-1}, w the pivot
        d_prev = 0.0
        v_star_left = 0.0
        for i in range(n_el + 1):
            s_right = sig_consolidation[i] if i < n_el else 0.0
            f = s_right - s_left
            force[i] = f
            vi = v[i]
            v_old[i] = vi
            vi += dt_avg * f * inv_mass[i]
            v[i] = vi
            v_star[i] = vi
            s_left = s_right
            if i > 0:
                k = i - 1  # element k is complete: its onset viscosity, then row k
                h = x[i] - x[k]
                mu_k = mu[k]
                dv = vi - v_star_left
                if mu_k == 0.0 and dv < 0.0:
                    mu_k = bagnold_secant_viscosity(g_el[k], alpha, beta, dv / h)
                    mu[k] = mu_k
                c_right = mu_k / h
                coupling[k] = c_right
                m_dt = mass[k] * inv_dt
                if c_left == 0.0:
                    # no coupling to the left (an element not compressing): the same numbers, but the pivot
                    # does not wait on the last row's, so such rows overlap instead of chaining their divisions
                    # (a branch, not a select: the divisions keep it one)
                    pivot = m_dt + c_right
                    inv = 1.0 / pivot
                    r_prev = c_right / pivot
                    d_prev = (m_dt * v_star_left) * inv
                else:
                    pivot = m_dt + c_left + c_right - c_left * r_prev
                    inv = 1.0 / pivot
                    r_prev = c_right / pivot
                    d_prev = (m_dt * v_star_left + c_left * d_prev) * inv
                tri_c[k] = -r_prev
                tri_d[k] = d_prev
                c_left = c_right
            v_star_left = vi
        # --- the wall node's row, free or held (kernel.implicit_bagnold's hold and release): the rows before
        # it are the same either way, so one forward sweep serves both; a movable target holds the node
        # where its front face will be at the end of the step
        wall_x = K._target_face_x(records, settings, dt)
        m_dt = mass[wn] * inv_dt
        v_free = (m_dt * v_star[wn] + c_left * d_prev) / (m_dt + c_left - c_left * r_prev)
        held = x[wn] >= wall_x and v_star[wn] > 0.0
        v_solved = v_free
        if not held:
            v[wn] = v_free
        if held or x[wn] + dt * v[wn] > wall_x:
            v_held = (wall_x - x[wn]) / dt
            v_before = tri_d[wn - 1] - tri_c[wn - 1] * v_held
            reaction = mass[wn] * (v_held - v_star[wn]) * inv_dt - c_left * (v_before - v_held)
            if reaction > 0.0:
                v[wn] = v_free  # the wall would pull: the node leaves, solved free
            else:
                v_solved = v_held
                v[wn] = v_held - reaction * dt_avg / mass[wn]
        K.apply_face_contact(nodes, records, work, ledger, settings, t, dt)
        # --- backward: the back substitution, the Bagnold work (kernel.book_implicit_bagnold_work), the moves
        bagnold_work = 0.0
        v_next = v_solved  # the back substitution runs on the solve's value of the wall node
        x[wn] += dt * v[wn]
        for k in range(n_el - 1, -1, -1):
            vk = tri_d[k] - tri_c[k] * v_next
            dv_new = v_next - vk if k < n_el - 1 else v[wn] - vk
            v_next = vk
            v[k] = vk
            dv_old = v_old[k + 1] - v_old[k]
            bagnold_work += coupling[k] * dv_new * 0.5 * (dv_old + dv_new) * dt_avg
            x[k] += dt * vk
        ledger[K.E_BAGNOLD] += bagnold_work
        # --- every element's update (kernel.update_elements: planar granular, elastic consolidation) as one
        # vectorised loop; the impact transient, which keeps the explicit viscous limit in the step, has a loop
        # of its own so that the other steps do not compute it
        implicit_now = t + dt >= t_resolve
        if implicit_now:
            n_active, n_deep, n_bad, n_root = _update_elements(x, v, elements, work, constants, dt, True,
                                                               skip_free_flight, n_el)
        else:
            n_active, n_deep, n_bad, n_root = _update_elements(x, v, elements, work, constants, dt, False,
                                                               skip_free_flight, n_el)
        if n_deep > 0 or n_root > 0:
            _repair(x, v, elements, work, constants, dt, implicit_now, n_el, n_deep, n_root)
        if n_bad > 0:
            for k in range(n_el):
                if not (vol_now[k] > 0.0):
                    status = K.STATUS_NAN if vol_now[k] != vol_now[k] else K.STATUS_INVERTED
            break
        step_min = _smallest(dt_stable, n_el, dt_max)
        any_active = n_active > 0
        t_old = t
        t += dt
        steps += 1.0
        dt_prev = dt
        K.record_step_without_gauges(materials, nodes, elements, bodies, records, settings, t_old, dt, n_el)
        status = K.slug_stop_test(materials, nodes, elements, records, settings, steps, any_active, n_el, n_el + 1)
        if status == K.STATUS_RUNNING:
            status = K.nan_guard(nodes, steps, n_el + 1)
    clock[K.C_TIME] = t
    clock[K.C_DT_PREV] = dt_prev
    clock[K.C_STEPS] = steps
    return status
