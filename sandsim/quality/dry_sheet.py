"""The dry shell's dense trailing sheet under refinement of the sand mesh, the gas mesh and the merge floor.

The dry charge forms a dense sheet at the sand's trailing edge that carries
much of I_s at large stand-offs.  :func:`run_dry_sheet` runs the dry charge on
a small grid of meshes (``n_elements_sand`` × ``n_elements_gas`` ×
``merge_scale``) and, per gauge, splits the p_d trace at the middle of the
sand's transit, t_split = (t_arrival + t_departure)/2, as ``assemble_charge``
does: the leading edge arrives at t_arrival, the sheet just before
t_departure.  It reports the peaks of the two parts, the shares of the mass
and of I_s after the split, and the sheet's peak relative density at the
gauge, estimated from the gauge's interval averages as ρ = (ρv)² / (ρv²), ρv
the mass flux and ρv² = p_d - p_s.
A sheet that is physics of the 1D model keeps its peak p_d and density as the
meshes are refined; an artefact of resolution or merging moves with them.
"""

from __future__ import annotations

import itertools
import time as _time

import numpy as np

STANDOFFS = (0.5, 0.7, 0.9)
"""Stand-offs [m] of the study: where the sheet carries most of I_s."""
SAND_MESHES = (400, 800, 1600)
GAS_MESHES = (100, 200)
MERGE_SCALES = (1.0, 0.25)
"""Merge floors as factors on the study's base floor (:data:`BASE_MERGE_DT` divided by the refinement)."""
BASE_MESH = (100, 800)
BASE_MERGE_DT = 1.75e-8
"""The study's base: (gas, sand) elements and merge floor [s], with the documented viscosity (0.2, 2.0)
throughout (the dry shell's former library default; the study is its own, whatever the defaults)."""
DENSITY_FLOOR = 1e-2
"""Bins whose ρv² is below this fraction of the gauge's largest are left out of the density estimate (0/0)."""


def _gauge_split(time, p_s, p_d, mass_flux, t_arr, t_dep, rho_solid):
    """Per gauge: leading/trailing peak p_d, trailing shares of mass and of ∫p_d dt, peak relative densities."""
    n_g = p_d.shape[0]
    out = {k: np.full(n_g, np.nan) for k in ("lead", "trail", "mass_share", "share", "rho_trail", "rho_lead")}
    for g in range(n_g):
        t_split = 0.5 * (t_arr[g] + t_dep[g])
        if not np.isfinite(t_split):
            continue
        late = time >= t_split
        out["lead"][g] = np.max(p_d[g, ~late])
        out["trail"][g] = np.max(p_d[g, late])
        out["mass_share"][g] = np.sum(mass_flux[g, late]) / np.sum(mass_flux[g])
        out["share"][g] = np.sum(p_d[g, late]) / np.sum(p_d[g])
        dyn = p_d[g] - p_s[g]
        ok = dyn > DENSITY_FLOOR * np.max(dyn)
        rho = np.where(ok, mass_flux[g] ** 2 / np.where(ok, dyn, 1.0), np.nan) / rho_solid
        out["rho_lead"][g] = np.nanmax(rho[~late]) if np.any(ok & ~late) else np.nan
        out["rho_trail"][g] = np.nanmax(rho[late]) if np.any(ok & late) else np.nan
    return out


def run_one(n_sand, n_gas, merge_scale, standoffs=STANDOFFS):
    """One dry run; a dict of per-gauge arrays and run numbers."""
    from ..scenes.charge import CHARGE_GAS_VISCOSITY, CHARGE_SAND_VISCOSITY, assemble_charge, build_charge
    from ..solver.integrate import SolverSettings, run

    refinement = max(n_gas / BASE_MESH[0], n_sand / BASE_MESH[1])
    merge_dt = merge_scale * BASE_MERGE_DT / refinement
    problem = build_charge("dry", standoffs=standoffs, n_elements_gas=n_gas, n_elements_sand=n_sand,
                           settings=SolverSettings(merge_dt=merge_dt), n_snapshots=0,
                           gas_viscosity=CHARGE_GAS_VISCOSITY, sand_viscosity=CHARGE_SAND_VISCOSITY)
    start = _time.perf_counter()
    stats = run(problem)
    wall = _time.perf_counter() - start
    ds = assemble_charge(problem, stats)
    t_bin = problem.scene["t_bin"]
    n_used = ds.sizes["time"]
    mass_flux = problem.recorder.gauge_bins[2::3, :n_used] / t_bin
    split = _gauge_split(ds["time"].values, ds["p_s"].values, ds["p_d"].values, mass_flux, ds["t_arrival"].values,
                         ds["t_departure"].values, problem.scene["sand"].rho_solid)
    return dict(split, peak=ds["p_d_peak"].values, I_s=ds["I_s"].values, merge_dt=merge_dt, wall=wall,
                n_merges=stats["n_merges"], n_steps=stats["n_steps"])


def run_dry_sheet(sand_meshes=SAND_MESHES, gas_meshes=GAS_MESHES, merge_scales=MERGE_SCALES, standoffs=STANDOFFS,
                  log=None):
    """Run the grid and return an ``xarray.Dataset`` on ``(n_sand, n_gas, merge_scale[, standoff])``."""
    import xarray as xr

    shape = (len(sand_meshes), len(gas_meshes), len(merge_scales))
    per_gauge = {k: np.full(shape + (len(standoffs),), np.nan)
                 for k in ("lead", "trail", "mass_share", "share", "rho_trail", "rho_lead", "peak", "I_s")}
    per_run = {k: np.full(shape, np.nan) for k in ("merge_dt", "wall", "n_merges", "n_steps")}
    for (i, ns), (j, ng), (k, ms) in itertools.product(enumerate(sand_meshes), enumerate(gas_meshes),
                                                       enumerate(merge_scales)):
        r = run_one(ns, ng, ms, standoffs)
        for key in per_gauge:
            per_gauge[key][i, j, k] = r[key]
        for key in per_run:
            per_run[key][i, j, k] = r[key]
        if log is not None:
            log(f"[dry sheet] sand {ns}, gas {ng}, merge x{ms:g}: {r['wall']:.1f} s, trailing peak p_d "
                + ", ".join(f"{v / 1e6:.1f}" for v in r["trail"]) + " MPa")
    D3 = ("n_sand", "n_gas", "merge_scale")
    D4 = D3 + ("standoff",)
    split = "t_split = (t_arrival + t_departure)/2, the middle of the sand's transit through the gauge"

    def var(data, dims, units, long_name):
        return xr.DataArray(data, dims=dims, attrs=dict(units=units, long_name=long_name))

    return xr.Dataset(
        dict(
            p_d_peak_leading=var(per_gauge["lead"], D4, "Pa", f"largest p_d (interval average) before {split}: "
                                                              "the leading edge"),
            p_d_peak_trailing=var(per_gauge["trail"], D4, "Pa", f"largest p_d (interval average) from {split} on: "
                                                                "the trailing sheet"),
            p_d_peak=var(per_gauge["peak"], D4, "Pa", "true peak p_d (sampled every step)"),
            mass_fraction_trailing=var(per_gauge["mass_share"], D4, "1", f"share of the mass flux from {split} on"),
            trailing_impulse_share=var(per_gauge["share"], D4, "1", f"share of I_s delivered from {split} on"),
            rel_density_trailing_peak=var(per_gauge["rho_trail"], D4, "1",
                                          f"largest relative density at the gauge from {split} on, estimated "
                                          "per output interval as (rho v)^2 / (p_d - p_s) / rho_solid"),
            rel_density_leading_peak=var(per_gauge["rho_lead"], D4, "1",
                                         f"largest relative density at the gauge before {split}, same estimate"),
            I_s=var(per_gauge["I_s"], D4, "Pa s", "sand impulse, Eq. 5.5"),
            merge_dt=var(per_run["merge_dt"], D3, "s", "merge floor of the run"),
            wall_time=var(per_run["wall"], D3, "s", "wall time of the solver call"),
            n_merges=var(per_run["n_merges"], D3, "1", "element merges"),
            n_steps=var(per_run["n_steps"], D3, "1", "time steps"),
        ),
        coords=dict(
            n_sand=var(np.asarray(sand_meshes), ("n_sand",), "1", "sand elements"),
            n_gas=var(np.asarray(gas_meshes), ("n_gas",), "1", "gas elements"),
            merge_scale=var(np.asarray(merge_scales, dtype=float), ("merge_scale",), "1",
                            "merge floor over the library's at that mesh"),
            standoff=var(np.asarray(standoffs, dtype=float), ("standoff",), "m", "gauge stand-off"),
        ),
        attrs=dict(title="dry charge: leading edge and trailing sheet under mesh and merge-floor refinement"),
    )


def summary(ds):
    """A text table: trailing and leading peak p_d [MPa], trailing share of I_s and sheet density per run."""
    lines = [f"{'sand':>5s} {'gas':>4s} {'merge':>9s} {'gauge':>5s} {'lead MPa':>9s} {'trail MPa':>9s} "
             f"{'m_tr':>6s} {'I_tr':>6s} {'rho_tr':>6s} {'time s':>7s}"]
    for i, j, k in itertools.product(*(range(ds.sizes[d]) for d in ("n_sand", "n_gas", "merge_scale"))):
        cell = ds.isel(n_sand=i, n_gas=j, merge_scale=k)
        for g, s in enumerate(ds.standoff.values):
            lines.append(f"{int(cell.n_sand):5d} {int(cell.n_gas):4d} {float(cell.merge_dt):9.2e} {s:5.2f} "
                         f"{float(cell.p_d_peak_leading[g]) / 1e6:9.2f} {float(cell.p_d_peak_trailing[g]) / 1e6:9.2f} "
                         f"{float(cell.mass_fraction_trailing[g]):6.3f} {float(cell.trailing_impulse_share[g]):6.3f} "
                         f"{float(cell.rel_density_trailing_peak[g]):6.3f} {float(cell.wall_time):7.1f}")
    return "\n".join(lines)
