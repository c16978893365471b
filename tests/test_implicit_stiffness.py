"""The implicit elastic stress and artificial viscosity of the sand shells (``SolverSettings.implicit_stiffness``).

References: the linear system the solve stands for, assembled densely here from its definition and solved
by numpy; the explicit solver's converged ladder of the wet shell (``tests/data/wet_ladder_reference.json``);
the paper's peak static pressure at 0.1 m (§5.2); the energy balance.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from conftest import stiffness_stage

import sandsim
from sandsim import SolverSettings
from sandsim.scenes import charge
from sandsim.solver import integrate
from sandsim.solver import kernel as K

LADDER_STANDOFFS = (0.1, 0.2, 0.3, 0.5, 0.7, 0.9)
IMPLICIT = SolverSettings(merge_dt=charge.IMPLICIT_WET_MERGE_DT, implicit_stiffness=True)


def _dense_solution(mesh, v_star, dt, dt_avg, theta, passes=4):
    """m (v - v*)/Δt_avg = Σ_k F_k(v): the sand's isotropic stress increments s_k = C_k (r_b² v_b - r_a² v_a)
    + η_k (v_b - v_a), C_k = θ Δt κ/V_k where consolidated or about to be, η_k = ρ (C_Q |Δv*| + C_L c) where
    compressing; forces F_b = -s_k r_b², F_a = s_k r_a².  Elements whose stress σ^c(V) + C_k (r_b² v_b -
    r_a² v_a) the solution makes tensile get C_k = 0 and the system is solved again.  Returns the velocities
    and the elements that kept C_k > 0."""
    el, nodes, mat = mesh.elements, mesh.nodes, mesh.materials
    x = nodes.x
    n = x.shape[0]
    sand = [k for k in range(mesh.n_elements) if mat[el.mat[k], K.M_TYPE] == K.TYPE_GRANULAR]
    coefficients = {}
    for k in sand:
        row = mat[el.mat[k]]
        a, b = el.left[k], el.left[k] + 1
        vol = el.vol[k]
        vol_crit = el.vol0[k] * row[K.M_CRIT_RATIO]
        d_kk = (x[b] ** 2 * v_star[b] - x[a] ** 2 * v_star[a]) / vol
        stiff = vol < vol_crit or vol - vol_crit < -2.0 * d_kk * vol * dt
        dv = v_star[b] - v_star[a]
        rho = el.mass[k] / vol
        sound = np.sqrt(row[K.M_KAPPA] / rho) if stiff else 0.0
        eta = rho * (-row[K.M_Q_QUADRATIC] * dv + row[K.M_Q_LINEAR] * sound) if dv < 0 else 0.0
        elastic = -row[K.M_KAPPA] * np.log(vol / vol_crit) if vol < vol_crit else 0.0  # pressure of Eq. 3.23
        coefficients[k] = [theta * dt * row[K.M_KAPPA] / vol if stiff else 0.0, eta, elastic]
    for _ in range(passes):
        matrix = np.diag(nodes.mass / dt_avg)
        for k, (c_k, eta, _) in coefficients.items():
            a, b = el.left[k], el.left[k] + 1
            increment = np.zeros(n)  # s_k = increment · v
            increment[b] += c_k * x[b] ** 2 + eta
            increment[a] -= c_k * x[a] ** 2 + eta
            matrix[b] += x[b] ** 2 * increment
            matrix[a] -= x[a] ** 2 * increment
        v = np.linalg.solve(matrix, nodes.mass * v_star / dt_avg)
        tensile = []
        for k, (c_k, _, pressure) in coefficients.items():
            a, b = el.left[k], el.left[k] + 1
            if c_k > 0 and -pressure + c_k * (x[b] ** 2 * v[b] - x[a] ** 2 * v[a]) > 0:
                tensile.append(k)
        if not tensile:
            break
        for k in tensile:
            coefficients[k][0] = 0.0
    return v, sand, [k for k, c in coefficients.items() if c[0] > 0]


def _consistent_stress(mesh, sand):
    """Element stresses as the element update leaves them: Eq. 3.23 at the (edited) volumes, no Bagnold part."""
    el, mat = mesh.elements, mesh.materials
    row = mat[el.mat[sand.start]]
    ratio = el.vol[sand] / (el.vol0[sand] * row[K.M_CRIT_RATIO])
    el.sig_dynamic_r[sand] = 0.0
    el.sig_r[sand] = np.where(ratio < 1.0, row[K.M_KAPPA] * np.log(np.minimum(ratio, 1.0)), 0.0)
    el.sig_t[sand] = el.sig_r[sand]


@pytest.mark.parametrize("theta", [0.5, 1.0])
def test_the_solve_is_the_linearised_implicit_update(theta):
    """The kernel's Thomas solve against a dense numpy solve of the same system (1e-10), on a small wet
    shell whose sand is partly consolidated, partly about to be, partly loose, under a mix of compression
    and expansion at a step 50 × the sand's elastic limit; the gas nodes keep their predictor."""
    problem = charge.build_charge(shell="wet", n_elements_gas=4, n_elements_sand=12, n_snapshots=0,
                                  settings=IMPLICIT)
    mesh = problem.mesh
    el, nodes = mesh.elements, mesh.nodes
    rng = np.random.default_rng(7)
    sand = slice(4, 16)
    el.vol[sand] *= rng.uniform(0.97, 1.03, 12)
    _consistent_stress(mesh, sand)
    nodes.v[:] = rng.normal(0.0, 50.0, nodes.v.shape)
    v_star = nodes.v.copy()
    settings = np.zeros(K.N_SETTINGS)
    settings[K.S_STIFFNESS_THETA] = theta
    h = np.diff(nodes.x[5:18]).min()
    dt = 50.0 * h / np.sqrt(mesh.materials[el.mat[5], K.M_KAPPA] * el.vol[5] / el.mass[5])
    work = integrate._work_arrays(mesh)
    stiffness_stage(mesh.materials, nodes, el, mesh.bodies, work, settings, dt, 0.8 * dt, True)
    expected, sand_elements, _ = _dense_solution(mesh, v_star, dt, 0.8 * dt, theta)
    assert len(sand_elements) == 12
    ratio = el.vol[sand] / (el.vol0[sand] * mesh.materials[el.mat[5], K.M_CRIT_RATIO])
    assert np.any(ratio < 1.0) and np.any(ratio > 1.0)
    assert np.allclose(nodes.v, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    assert np.array_equal(nodes.v[:5], v_star[:5])
    assert not np.allclose(nodes.v[5:], v_star[5:], rtol=1e-3)


def test_sand_leaving_the_implicit_set():
    """An expanding consolidated shell whose solve would put elements in tension: those leave the implicit
    set, and the kernel matches the dense reference with the same rule (1e-10); without the rule the dense
    solution differs."""
    problem = charge.build_charge(shell="wet", n_elements_gas=4, n_elements_sand=12, n_snapshots=0,
                                  settings=IMPLICIT)
    mesh = problem.mesh
    el, nodes = mesh.elements, mesh.nodes
    sand = slice(4, 16)
    el.vol[sand] *= 0.99999  # barely consolidated: 0.1 MPa of Eq. 3.23
    _consistent_stress(mesh, sand)
    nodes.v[5:] = np.linspace(0.0, 40.0, 13) ** 2 / 40.0  # expansion that grows outward
    v_star = nodes.v.copy()
    settings = np.zeros(K.N_SETTINGS)
    settings[K.S_STIFFNESS_THETA] = 0.5
    dt = 2e-7
    work = integrate._work_arrays(mesh)
    stiffness_stage(mesh.materials, nodes, el, mesh.bodies, work, settings, dt, dt, True)
    expected, _, kept = _dense_solution(mesh, v_star, dt, dt, 0.5)
    without_rule, _, _ = _dense_solution(mesh, v_star, dt, dt, 0.5, passes=1)
    assert 0 < len(kept) < 12
    assert np.allclose(nodes.v, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    assert not np.allclose(nodes.v, without_rule, rtol=1e-6)


def test_wet_shell_against_the_converged_ladder():
    """At the default mesh with merge floor 1e-7 s, t_a, I_s and peak p_d within 1 % of the Richardson estimate
    of the explicit solver's ladder at all six stand-offs (measured: largest 0.70 % at 100 + 700; 0.81 % on the
    former 100 + 600), in under a quarter of the steps of the explicit ladder's middle level, 200 + 800 elements
    (38 520 against 242 817; the explicit default at 100 + 700, CFL 0.9, takes 99 645); the energy balance
    closes to 1e-3 (3.5e-4), the implicit update's numerical damping booked."""
    ref = json.loads((Path(__file__).parent / "data" / "wet_ladder_reference.json").read_text())
    assert ref["standoffs"] == list(LADDER_STANDOFFS)
    ds = sandsim.run_charge(shell="wet", standoffs=LADDER_STANDOFFS, n_snapshots=0, settings=IMPLICIT)
    for name in ("t_arrival", "I_s", "p_d_peak"):
        error = ds[name].values / np.asarray(ref[name]["estimate"]) - 1.0
        assert np.all(np.abs(error) < 0.01), (name, error)
    assert ds.attrs["implicit_stiffness"] == 1 and ds.attrs["stiffness_theta"] == 0.5
    assert ds.attrs["n_steps"] < 0.25 * ref["levels"][1]["n_steps"]
    assert abs(float(ds.energy_balance_error)) < 1e-3


@pytest.mark.xfail(strict=True, reason="known: on 1200 sand elements the compression pulse inside the shell lifts "
                                      "the peak p_d at 0.1 m 8 % above the ladder (800 and 2400 elements: < 0.5 %)")
def test_peak_dynamic_pressure_near_the_charge_on_a_finer_sand_mesh():
    """200 + 1200 elements at merge floor 5e-8 s: peak p_d at 0.1 m within 1 % of the ladder's estimate (measured
    +7.8 %; the other 17 quantities within 0.36 %)."""
    ref = json.loads((Path(__file__).parent / "data" / "wet_ladder_reference.json").read_text())
    ds = sandsim.run_charge(shell="wet", standoffs=LADDER_STANDOFFS, n_snapshots=0, n_elements_gas=200,
                            n_elements_sand=1200, settings=SolverSettings(merge_dt=5e-8, implicit_stiffness=True))
    for name in ("t_arrival", "I_s"):
        assert np.all(np.abs(ds[name].values / np.asarray(ref[name]["estimate"]) - 1.0) < 0.01), name
    error = ds.p_d_peak.values / np.asarray(ref["p_d_peak"]["estimate"]) - 1.0
    assert np.all(np.abs(error[1:]) < 0.01), error
    assert abs(error[0]) < 0.01, error


def test_static_pressure_converges_to_the_paper():
    """Peak p_s at 0.1 m, which the implicit update leaves far off at the default mesh (24 MPa, the explicit
    solver 15.8 MPa), converges with the mesh: at 400 + 1600 elements (merge floor 2.5e-8 s) within 10 % of
    the paper's 12 MPa (§5.2; 11.4 MPa when written, the explicit ladder's finest level 11.6 MPa)."""
    ds = sandsim.run_charge(shell="wet", standoffs=[0.1], n_snapshots=0, n_elements_gas=400, n_elements_sand=1600,
                            settings=SolverSettings(merge_dt=2.5e-8, implicit_stiffness=True),
                            gas_viscosity=charge.CHARGE_GAS_VISCOSITY, sand_viscosity=charge.CHARGE_SAND_VISCOSITY)
    assert float(ds.p_s_peak.sel(standoff=0.1)) == pytest.approx(12e6, rel=0.10)


def test_bad_settings():
    """θ outside [0.5, 1] and a planar mesh are refused before any work, naming the setting."""
    with pytest.raises(ValueError, match=r"stiffness_theta=0.4 is outside the valid range \[0.5, 1.0\]"):
        SolverSettings(implicit_stiffness=True, stiffness_theta=0.4).validate()
    with pytest.raises(ValueError, match="implicit_stiffness=True is for spherical meshes"):
        sandsim.run_slug(rho_init=0.6, e=0.01, v0=500.0, n_elements=20,
                         settings=SolverSettings(implicit_stiffness=True))
