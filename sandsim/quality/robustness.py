"""Robustness (stability) matrix: every run completes or stops with a clear error.

The matrix sweeps extreme but valid inputs of both scenes one at a time around
their defaults (each axis >= 5 values, log-spaced where natural), plus a few
corner combinations, and classifies every cell:

``pass`` (code 0)
    the run completed; no NaN/Inf in its outputs; mass exact to 1e-12
    (relative); no negative volume (relative densities > 0, element radii
    non-decreasing); |energy_balance_error| <= 10 %; plus scene checks that
    catch silent garbage (slug: momentum balance to 1e-6, p_target >= 0,
    0.9 <= I_t/I_0 <= 2.1; charges: the mass that crossed each gauge equals
    the sand mass to 1e-9, t_arrival < t_departure, I_s >= 0).
``clear-error`` (code 1)
    the run raised :class:`sandsim.SolverError` or ``ValueError`` with a
    non-empty message (recorded).
``fail`` (code 2)
    anything else: another exception type, an empty message, NaN/Inf in an
    output, mass not exact, a negative volume, |energy error| > 10 % (a
    suspicious pass), a failed scene check, a worker process that died
    (a crash without a Python exception) or a run past the wall-clock guard
    (``fail: timeout``).

Every cell runs in a worker process (``spawn``) under a wall-clock guard: a
cell past ``timeout`` seconds has its worker killed (by its own process
handle) and replaced.  Identical cells (the defaults recur on several axes)
run once.  Nothing here needs Snakemake::

    from sandsim.quality import robustness
    cells = robustness.build_cells(quick=True)
    results = robustness.run_matrix(cells, max_workers=2, timeout=300)
    ds = robustness.to_dataset(cells, results)

Outputs allowed to be non-finite, by definition and not by accident:

* slug ``shock_width`` / ``shock_width_time``: NaN when no profile snapshot has
  a velocity front at mid-slug (e.g. a slug that never densifies);
* ``eta_A5``: +Inf at e = 1 (Eq. A.5 has 1 - e² in the denominator; documented in
  :func:`sandsim.materials.granular.grain_temperature_ratio`);
* slug ``p_analytic``: +Inf and ``t_pulse_analytic`` = 0 at ρ̄_init = ρ̄_crit
  (Eq. C.3 diverges there);
* charge front traces (``r_gas``, ``r_leading``, ``r_trailing``, ``r_shock``):
  NaN in the *last* output bin only (the final partial interval is never
  sampled).  NaN anywhere else in them is a failure.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import time
import traceback
import warnings
from dataclasses import dataclass, field
from multiprocessing.connection import wait as _wait

import numpy as np

PASS, CLEAR_ERROR, FAIL = 0, 1, 2
STATUS_NAMES = {PASS: "pass", CLEAR_ERROR: "clear-error", FAIL: "fail"}

MASS_RTOL = 1e-12
"""Largest relative deviation of the total (sand) mass from its initial value."""
ENERGY_FAIL = 0.10
"""|energy_balance_error| above this is a suspicious pass, classified fail."""
MOMENTUM_TOL = 1e-6
"""Slug: |momentum_balance_error| above this is a fail (the contact books the impulse exactly)."""
MASS_FLUX_TOL = 1e-9
"""Charges: |mass that crossed a gauge / sand mass - 1| above this is a fail."""
I_RATIO_RANGE = (0.9, 2.1)
"""Slug: I_t/I_0 = 1 + (rebound momentum)/(m v0) lies in [1, 2]; outside this band is garbage."""
DEFAULT_TIMEOUT = 300.0  # s; the slowest valid cell (loose, e = 1, v0 = 1 m/s: a 0.3 s pulse) takes ~150 s
DEFAULT_WORKERS = 2

SCENES = ("slug", "dry", "wet", "bare")

# baselines: the paper's meshes (slug 120 elements at CFL 0.5; charges 100 gas +
# 400 sand elements or ~1 mm air, merge floor 2e-8 s), which are cheaper than the library
# defaults but for the dry shell's (480 / CFL 0.5; dry 25 + 400, wet 100 + 700, bare 400 + 0.55 mm)
# and lie inside the n_elements / n_factor axes that sweep the mesh anyway
SLUG_BASE = dict(rho_init=0.1, e=0.9, v0=500.0)
SLUG_KAPPA = 1.7e9
SLUG_DIAMETER = 200e-6
SLUG_N_ELEMENTS = 120
SLUG_CFL = 0.5
CHARGE_KAPPA = dict(dry=1.7e9, wet=10.7e9)
CHARGE_DIAMETER = 200e-6
CHARGE_N_GAS = 100
CHARGE_N_SAND = 400

FULL_AXES = {
    "slug": {
        "e": [1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 0.9, 1.0],
        "rho_init": [0.01, 0.02, 0.05, 0.1, 0.2, 0.4, 0.6, 0.65],
        "v0": [1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0],
        "kappa_factor": [0.1, 0.3, 1.0, 3.0, 10.0],
        "diameter_factor": [0.1, 0.3, 1.0, 3.0, 10.0],
        "cfl": [0.05, 0.1, 0.25, 0.5, 0.75, 1.0],
        "n_elements": [8, 20, 50, 120, 400, 1200, 4000],
    },
    "dry": {
        "e": [1e-3, 1e-2, 0.1, 0.5, 0.9, 1.0],
        "rho_init": [0.01, 0.03, 0.1, 0.3, 0.6],
        "kappa_factor": [0.1, 0.3, 1.0, 3.0, 10.0],
        "diameter_factor": [0.1, 0.3, 1.0, 3.0, 10.0],
        "cfl": [0.05, 0.1, 0.25, 0.5, 1.0],
        "n_factor": [0.1, 0.25, 0.5, 1.0, 2.0, 4.0],
        "gamma": [1.1, 1.2, 1.4, 2.0, 3.0],
    },
    "bare": {
        "cfl": [0.05, 0.1, 0.25, 0.5, 1.0],
        "n_factor": [0.1, 0.25, 0.5, 1.0, 2.0, 4.0],
        "gamma": [1.1, 1.2, 1.4, 2.0, 3.0],
    },
}
FULL_AXES["wet"] = dict(FULL_AXES["dry"])

QUICK_AXES = {
    "slug": {
        "e": [1e-3, 1.0],
        "rho_init": [0.01, 0.65],
        "v0": [1.0, 3000.0],
        "kappa_factor": [0.1, 10.0],
        "diameter_factor": [0.1, 10.0],
        "cfl": [0.05, 1.0],
        "n_elements": [8, 400],
    },
    "dry": {
        "e": [1e-3, 1.0],
        "rho_init": [0.01, 0.6],
        "kappa_factor": [0.1, 10.0],
        "diameter_factor": [0.1, 10.0],
        "cfl": [0.25, 1.0],
        "n_factor": [0.1, 0.5],
        "gamma": [1.1, 3.0],
    },
    "bare": {
        "cfl": [0.25, 1.0],
        "n_factor": [0.1, 0.5],
        "gamma": [1.1, 3.0],
    },
}
QUICK_AXES["wet"] = dict(QUICK_AXES["dry"])

# corner combinations: (scene, label, settings on top of the baseline)
CORNERS = [
    ("slug", "dense fast inelastic", dict(rho_init=0.65, e=1e-3, v0=3000.0)),
    ("slug", "loose slow elastic", dict(rho_init=0.01, e=1.0, v0=1.0)),
    ("slug", "loose fast inelastic", dict(rho_init=0.01, e=1e-3, v0=3000.0)),
    ("slug", "dense slow elastic", dict(rho_init=0.65, e=1.0, v0=1.0)),
    ("slug", "dense fast soft fine", dict(rho_init=0.6, e=0.01, v0=3000.0, kappa_factor=0.1, diameter_factor=0.1)),
    ("slug", "dense fast stiff coarse cfl1", dict(rho_init=0.6, e=0.01, v0=3000.0, kappa_factor=10.0,
                                                  diameter_factor=10.0, cfl=1.0)),
    ("slug", "8 elements cfl1", dict(n_elements=8, cfl=1.0)),
    ("slug", "8 elements cfl1 dense fast", dict(rho_init=0.6, e=0.01, v0=3000.0, n_elements=8, cfl=1.0)),
    ("slug", "loose coarse elastic fast cfl1", dict(rho_init=0.01, e=1.0, v0=3000.0, diameter_factor=10.0, cfl=1.0)),
    ("dry", "gamma3 soft cfl1", dict(gamma=3.0, kappa_factor=0.1, cfl=1.0)),
    ("dry", "gamma3 stiff fine", dict(gamma=3.0, kappa_factor=10.0, diameter_factor=0.1)),
    ("dry", "gamma1.1 loose inelastic", dict(gamma=1.1, rho_init=0.01, e=1e-3)),
    ("dry", "coarse grains fine mesh", dict(diameter_factor=5.0, n_factor=2.0)),
    ("wet", "gamma3 stiff cfl1", dict(gamma=3.0, kappa_factor=10.0, cfl=1.0)),
    ("wet", "coarse grains inelastic coarse mesh cfl1", dict(diameter_factor=10.0, e=1e-3, n_factor=0.25, cfl=1.0)),
    ("bare", "gamma3 coarse mesh cfl1", dict(gamma=3.0, n_factor=0.25, cfl=1.0)),
]
QUICK_CORNERS = [0, 5, 6, 9, 15]

CORNER_ROW = "defaults & corners"

AXIS_UNITS = {
    "e": "1", "rho_init": "1", "v0": "m s-1", "kappa_factor": "1 (times the default kappa)",
    "diameter_factor": "1 (times the default D)", "cfl": "1", "n_elements": "1",
    "n_factor": "1 (times the default element counts)", "gamma": "1", CORNER_ROW: "",
}


@dataclass
class Cell:
    """One cell of the matrix: a scene and the settings that differ from its defaults."""

    scene: str
    axis: str
    value: float
    settings: dict = field(default_factory=dict)
    label: str = ""

    @property
    def row(self):
        """Row of the matrix figure: 'scene: axis'; the baseline and the corners share a row."""
        if self.axis in ("baseline", "corner"):
            return f"{self.scene}: {CORNER_ROW}"
        return f"{self.scene}: {self.axis}"

    def key(self):
        return json.dumps([self.scene, self.settings], sort_keys=True)


def build_cells(quick=False):
    """The cells of the full (or ``quick``) matrix, in a fixed order."""
    axes = QUICK_AXES if quick else FULL_AXES
    cells = []
    for scene in SCENES:
        cells.append(Cell(scene, "baseline", float("nan"), {}, "defaults"))
        for axis, values in axes[scene].items():
            for value in values:
                cells.append(Cell(scene, axis, float(value), {axis: value}, _fmt(value)))
    corners = [CORNERS[i] for i in QUICK_CORNERS] if quick else CORNERS
    for scene, label, settings in corners:
        cells.append(Cell(scene, "corner", float("nan"), dict(settings), label))
    return cells


def _fmt(value):
    return f"{value:g}"


def _default_air_elements():
    """The bare scene's air element count at the paper-mesh baseline (1 mm spacing)."""
    from ..scenes.charge import PAPER_AIR_SPACING, air_element_count

    return air_element_count(PAPER_AIR_SPACING)


def cell_kwargs(scene, settings):
    """Translate a cell's settings into keyword arguments of run_slug / run_charge.

    Settings a cell does not name take the paper-mesh baseline (module constants).
    """
    from ..scenes.charge import PAPER_MERGE_DT

    kw = {}
    n_factor = 1.0
    for name, value in settings.items():
        if name == "kappa_factor":
            kw["kappa"] = value * (SLUG_KAPPA if scene == "slug" else CHARGE_KAPPA[scene])
        elif name == "diameter_factor":
            kw["diameter"] = value * (SLUG_DIAMETER if scene == "slug" else CHARGE_DIAMETER)
        elif name == "n_factor":
            n_factor = float(value)
        elif name == "n_elements":
            kw["n_elements"] = int(value)
        else:
            kw[name] = float(value)
    if scene == "slug":
        return {**SLUG_BASE, "n_elements": SLUG_N_ELEMENTS, "cfl": SLUG_CFL, **kw}
    kw["n_elements_gas"] = max(2, int(round(n_factor * CHARGE_N_GAS)))
    if scene == "bare":
        kw["n_elements_air"] = max(2, int(round(n_factor * _default_air_elements())))
    else:
        kw["n_elements_sand"] = max(2, int(round(n_factor * CHARGE_N_SAND)))
    # the floor scales with the mesh as in run_charge: finer mesh, lower floor
    kw["merge_dt"] = PAPER_MERGE_DT / n_factor
    return kw


def scene_kwargs(kw):
    """``cell_kwargs`` (JSON-serialisable) as the scene call takes them (merge_dt into SolverSettings)."""
    from .. import SolverSettings

    kw = dict(kw)
    if "merge_dt" in kw:
        kw["settings"] = SolverSettings(merge_dt=kw.pop("merge_dt"))
    return kw


# --------------------------------------------------------------------------- classification

def _nonfinite(ds, allowed):
    """Names of numeric variables holding NaN/Inf that the rules do not allow."""
    bad = []
    for name, var in ds.variables.items():
        if not np.issubdtype(var.dtype, np.number):
            continue
        values = np.asarray(var.values, dtype=float)
        mask = ~np.isfinite(values)
        if not mask.any():
            continue
        rule = allowed.get(name)
        if rule == "any":
            continue
        if rule == "last" and values.ndim == 1 and not mask[:-1].any():
            continue
        if rule == "inf" and np.all(np.isposinf(values[mask])):
            continue
        bad.append(f"{name} ({int(mask.sum())}/{values.size} non-finite)")
    return bad


def classify_slug(ds):
    """(status, reason, metrics) of a completed slug run."""
    from ..scenes.slug import DEFAULT_MASS_PER_AREA

    reasons = []
    allowed = dict(shock_width="any", shock_width_time="any")
    if ds.attrs["rho_init"] >= ds.attrs["rho_crit"]:
        # no densification front: Eq. C.3 is infinite and the steady front has no width
        allowed.update(p_analytic="inf", steady_front_width="any", front_elements="any")
    if ds.attrs["e"] >= 1.0:
        allowed["eta_A5"] = "inf"
    reasons += [f"non-finite output {b}" for b in _nonfinite(ds, allowed)]
    mass_target = float(ds.attrs.get("mass_per_area", DEFAULT_MASS_PER_AREA))
    mass_error = float(ds.mass_total) / mass_target - 1.0
    if not abs(mass_error) <= MASS_RTOL:
        reasons.append(f"mass not exact: mass_total/m - 1 = {mass_error:.3e}")
    rho = ds.rel_density.values
    if rho.size and not np.all(rho > 0.0):
        reasons.append(f"non-positive relative density (min {np.nanmin(rho):.3e}): negative volume")
    energy = float(ds.energy_balance_error)
    momentum = float(ds.momentum_balance_error)
    if not abs(energy) <= ENERGY_FAIL:
        reasons.append(f"energy balance error {energy:.3e} > {ENERGY_FAIL:.0%}")
    if not abs(momentum) <= MOMENTUM_TOL:
        reasons.append(f"momentum balance error {momentum:.3e} > {MOMENTUM_TOL:g}")
    p = ds.p_target.values
    if p.size and np.nanmin(p) < 0.0:
        reasons.append(f"negative target pressure {np.nanmin(p):.3e} Pa")
    i_ratio = float(ds.I_ratio)
    if not I_RATIO_RANGE[0] <= i_ratio <= I_RATIO_RANGE[1]:
        reasons.append(f"I_t/I_0 = {i_ratio:.4g} outside {I_RATIO_RANGE}")
    metrics = dict(energy_error=energy, momentum_error=momentum, mass_error=mass_error, i_ratio=i_ratio,
                   n_steps=int(ds.attrs["n_steps"]))
    return (FAIL if reasons else PASS), "; ".join(reasons), metrics


def classify_charge(ds):
    """(status, reason, metrics) of a completed charge run."""
    from ..scenes.charge import charge_radius

    shell = ds.attrs["shell"]
    fronts = ("r_gas", "r_leading", "r_trailing", "r_shock")
    allowed = {f: "last" for f in fronts}
    # a load that passes within one output interval has no roughness and no split peaks (documented NaN)
    allowed.update(trace_roughness="any", p_d_peak_leading="any", p_d_peak_trailing="any")
    if shell != "bare" and ds.attrs["sand_e"] >= 1.0:
        allowed["eta_A5"] = "inf"
    reasons = [f"non-finite output {b}" for b in _nonfinite(ds, allowed)]
    mass_error = float("nan")
    if shell != "bare":
        r_c = charge_radius(ds.attrs["charge_mass"], ds.attrs["charge_density"])
        r_s = r_c + ds.attrs["shell_thickness"]
        rho_s = ds.attrs["sand_rho_init"] * ds.attrs["sand_rho_solid"] + (1.0 - ds.attrs["sand_rho_init"]) * ds.attrs[
            "sand_pore_fluid_density"]
        mass0 = rho_s * (r_s**3 - r_c**3) / 3.0
        mass_error = float(ds.sand_mass) / mass0 - 1.0
        if not abs(mass_error) <= MASS_RTOL:
            reasons.append(f"sand mass not exact: sand_mass/initial - 1 = {mass_error:.3e}")
        flux = ds.mass_flux_ratio.values
        if not np.all(np.abs(flux - 1.0) <= MASS_FLUX_TOL):
            reasons.append(f"mass crossing a gauge differs from the sand mass: max |ratio - 1| = "
                           f"{np.nanmax(np.abs(flux - 1.0)):.3e}")
        if not float(ds.rel_density_final_min) > 0.0:
            reasons.append(f"non-positive final relative density {float(ds.rel_density_final_min):.3e}")
        t_a, t_d = ds.t_arrival.values, ds.t_departure.values
        if not np.all(t_a < t_d):
            reasons.append("t_arrival >= t_departure at a gauge")
        if not np.all(ds.I_s.values >= 0.0):
            reasons.append(f"negative impulse I_s (min {np.nanmin(ds.I_s.values):.3e} Pa s)")
    rho = (ds.density if shell == "bare" else ds.rel_density).values
    if rho.size and not np.all(rho > 0.0):
        reasons.append(f"non-positive density in a snapshot (min {np.nanmin(rho):.3e}): negative volume")
    radius = ds.radius.values
    if radius.size and not np.all(np.diff(radius, axis=1) >= 0.0):
        reasons.append("element radii not increasing in a snapshot: inverted elements")
    energy = float(ds.energy_balance_error)
    if not abs(energy) <= ENERGY_FAIL:
        reasons.append(f"energy balance error {energy:.3e} > {ENERGY_FAIL:.0%}")
    metrics = dict(energy_error=energy, momentum_error=float("nan"), mass_error=mass_error, i_ratio=float("nan"),
                   n_steps=int(ds.attrs["n_steps"]))
    return (FAIL if reasons else PASS), "; ".join(reasons), metrics


def classify_exception(exc):
    """(status, message) of a run that raised."""
    from .. import SolverError

    text = f"{type(exc).__name__}: {exc}"
    if isinstance(exc, (SolverError, ValueError)) and str(exc).strip():
        return CLEAR_ERROR, text
    return FAIL, "unexpected " + text


def run_cell(scene, settings):
    """Run one cell in this process and classify it; returns a plain dict (picklable)."""
    import sandsim

    kw = scene_kwargs(cell_kwargs(scene, settings))
    out = dict(status=FAIL, reason="", message="", energy_error=float("nan"), momentum_error=float("nan"),
               mass_error=float("nan"), i_ratio=float("nan"), n_steps=-1, wall_time=float("nan"), n_warnings=0)
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            if scene == "slug":
                ds = sandsim.run_slug(**kw)
            else:
                ds = sandsim.run_charge(scene, **kw)
        except Exception as exc:  # noqa: BLE001 - classifying is the point
            out["wall_time"] = time.perf_counter() - start
            out["status"], out["message"] = classify_exception(exc)
            if out["status"] == FAIL:
                out["reason"] = out["message"]
                out["message"] += " | " + traceback.format_exc(limit=-3).replace("\n", " / ")
            return out
        out["wall_time"] = time.perf_counter() - start
        try:
            status, reason, metrics = classify_slug(ds) if scene == "slug" else classify_charge(ds)
        except Exception as exc:  # noqa: BLE001 - a malformed result is a failure
            status, reason, metrics = FAIL, f"classification failed: {type(exc).__name__}: {exc}", {}
    out.update(metrics)
    out["status"], out["reason"] = status, reason
    out["n_warnings"] = len(caught)
    notes = [reason] if reason else []
    if caught:
        notes.append(f"{len(caught)} warning(s), first: {caught[0].category.__name__}: {caught[0].message}")
    out["message"] = "; ".join(notes)
    return out


# --------------------------------------------------------------------------- process pool with a guard

def _worker_main(conn):
    """Worker loop: receive (scene, settings), send back run_cell's dict; None ends it."""
    while True:
        try:
            job = conn.recv()
        except EOFError:
            return
        if job is None:
            return
        try:
            result = run_cell(*job)
        except BaseException as exc:  # noqa: BLE001 - report, never hang the parent
            result = dict(status=FAIL, reason=f"worker error {type(exc).__name__}: {exc}",
                          message=traceback.format_exc(limit=-3))
        conn.send(result)


class _Slot:
    def __init__(self, ctx):
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child,), daemon=True)
        self.proc.start()
        child.close()
        self.job = None
        self.started = 0.0

    def stop(self, kill=False):
        if kill:
            self.proc.kill()
        else:
            try:
                self.conn.send(None)
            except (OSError, BrokenPipeError):
                pass
        self.proc.join(5.0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(5.0)
        self.conn.close()


def run_matrix(cells, max_workers=DEFAULT_WORKERS, timeout=DEFAULT_TIMEOUT, progress=None):
    """Run every cell in worker processes under a per-cell wall-clock guard.

    Returns one result dict per cell (same order).  ``progress(i, cell, result)``
    is called as each distinct cell finishes.  A cell past ``timeout`` seconds is
    classified ``fail: timeout``; a worker that dies is ``fail`` with its exit
    code; both workers are replaced.
    """
    unique = {}
    for i, cell in enumerate(cells):
        unique.setdefault(cell.key(), []).append(i)
    queue = list(unique.items())
    results = [None] * len(cells)
    ctx = mp.get_context("spawn")
    slots = [_Slot(ctx) for _ in range(max(1, min(max_workers, len(queue))))]
    done = 0
    try:
        while queue or any(s.job for s in slots):
            for slot in slots:
                if slot.job is None and queue:
                    key, idx = queue.pop(0)
                    cell = cells[idx[0]]
                    slot.job = (key, idx)
                    slot.started = time.perf_counter()
                    slot.conn.send((cell.scene, cell.settings))
            busy = [s for s in slots if s.job]
            now = time.perf_counter()
            remaining = min(s.started + timeout - now for s in busy)
            ready = _wait([s.conn for s in busy], timeout=max(0.0, remaining))
            now = time.perf_counter()
            for k, slot in enumerate(slots):
                job = slot.job
                if job is None:
                    continue
                result = None
                if slot.conn in ready:
                    try:
                        result = slot.conn.recv()
                    except (EOFError, OSError):
                        slot.proc.join(5.0)
                        result = dict(status=FAIL, reason=f"worker process died (exit code {slot.proc.exitcode}) "
                                                          "without a Python exception",
                                      wall_time=now - slot.started)
                        result["message"] = result["reason"]
                        slot.job = None
                        slot.stop(kill=True)
                        slots[k] = _Slot(ctx)
                elif now - slot.started >= timeout:
                    result = dict(status=FAIL, reason=f"timeout: still running after {timeout:g} s",
                                  wall_time=now - slot.started)
                    result["message"] = result["reason"]
                    slot.job = None
                    slot.stop(kill=True)
                    slots[k] = _Slot(ctx)
                if result is None:
                    continue
                slots[k].job = None
                key, idx = job
                result = _complete(result)
                for i in idx:
                    results[i] = result
                done += 1
                if progress is not None:
                    progress(done, len(unique), cells[idx[0]], result)
    finally:
        for slot in slots:
            slot.stop(kill=slot.job is not None)
    return results


def _complete(result):
    base = dict(status=FAIL, reason="", message="", energy_error=float("nan"), momentum_error=float("nan"),
                mass_error=float("nan"), i_ratio=float("nan"), n_steps=-1, wall_time=float("nan"), n_warnings=0)
    base.update(result)
    return base


# --------------------------------------------------------------------------- dataset

def to_dataset(cells, results, config=None):
    """The matrix as an ``xarray.Dataset`` on dims ``cell`` and ``axis`` (one row of the figure each)."""
    import xarray as xr

    from .._version import __version__
    from ..io import provenance_attrs

    def var(values, dims, units, long_name, dtype=None, **extra):
        arr = np.asarray(values, dtype=dtype) if dtype is not None else np.asarray(values)
        # strings carry units "1", as elsewhere in sandsim (study.check_dataset wants units on every variable)
        attrs = dict(units="1" if units is None else units, long_name=long_name, **extra)
        return xr.DataArray(arr, dims=dims, attrs=attrs)

    codes = np.array([r["status"] for r in results], dtype=np.int8)
    rows = []
    for c in cells:
        if c.row not in rows:
            rows.append(c.row)
    row_index = np.array([rows.index(c.row) for c in cells], dtype=np.int32)
    kwargs = [json.dumps(cell_kwargs(c.scene, c.settings), sort_keys=True) for c in cells]
    energy = np.array([r["energy_error"] for r in results], dtype=float)
    data = dict(
        status_code=var(codes, "cell", "1", "cell status code", flag_values=np.array([0, 1, 2], dtype=np.int8),
                        flag_meanings="pass clear_error fail"),
        status=var(np.array([STATUS_NAMES[int(s)] for s in codes], dtype=object), "cell", None,
                   "cell status: pass, clear-error or fail"),
        scene=var(np.array([c.scene for c in cells], dtype=object), "cell", None, "scene: slug or charge shell"),
        axis_name=var(np.array([c.axis for c in cells], dtype=object), "cell", None,
                      "swept input (baseline: the defaults; corner: a combination)"),
        value=var(np.array([c.value for c in cells], dtype=float), "cell", "1",
                  "value of the swept input (NaN for baseline and corner cells; units per axis in axis_units)"),
        label=var(np.array([c.label for c in cells], dtype=object), "cell", None, "short label of the cell"),
        run_kwargs=var(np.array(kwargs, dtype=object), "cell", None,
                       "keyword arguments passed to run_slug / run_charge (JSON)"),
        row=var(row_index, "cell", "1", "index of the cell's row on the axis dimension"),
        energy_balance_error=var(energy, "cell", "1",
                                 "energy_balance_error of the run (NaN unless it completed)"),
        momentum_balance_error=var([r["momentum_error"] for r in results], "cell", "1",
                                   "slug momentum_balance_error (NaN for charges and failed runs)", dtype=float),
        mass_error=var([r["mass_error"] for r in results], "cell", "1",
                       "relative deviation of the total (sand) mass from its initial value", dtype=float),
        I_ratio=var([r["i_ratio"] for r in results], "cell", "1", "slug I_t/I_0 (NaN for charges)", dtype=float),
        wall_time=var([r["wall_time"] for r in results], "cell", "s",
                      "wall-clock time of the cell (the run call in its worker; the guard time if it timed out)",
                      dtype=float),
        n_steps=var([r["n_steps"] for r in results], "cell", "1", "solver steps (-1 if it did not complete)",
                    dtype=np.int64),
        n_warnings=var([r["n_warnings"] for r in results], "cell", "1", "Python warnings emitted by the run",
                       dtype=np.int64),
        reason=var(np.array([r["reason"] for r in results], dtype=object), "cell", None,
                   "why a cell failed (empty for pass and clear-error)"),
        message=var(np.array([r["message"] for r in results], dtype=object), "cell", None,
                    "error message (clear-error), failure detail (fail) or notes such as warnings (pass)"),
    )
    axis_units = []
    for row in rows:
        axis = row.split(": ", 1)[1]
        axis_units.append(AXIS_UNITS.get(axis, ""))
    data.update(
        axis_label=var(np.array(rows, dtype=object), "axis", None, "row of the matrix: scene and swept input"),
        axis_units=var(np.array(axis_units, dtype=object), "axis", None, "units of the swept value on this row"),
        axis_n_cells=var([int(np.sum(row_index == j)) for j in range(len(rows))], "axis", "1", "cells on the row",
                         dtype=np.int64),
        axis_n_pass=var([int(np.sum((row_index == j) & (codes == PASS))) for j in range(len(rows))], "axis", "1",
                        "passing cells on the row", dtype=np.int64),
        axis_n_clear_error=var([int(np.sum((row_index == j) & (codes == CLEAR_ERROR))) for j in range(len(rows))],
                               "axis", "1", "clear-error cells on the row", dtype=np.int64),
        axis_n_fail=var([int(np.sum((row_index == j) & (codes == FAIL))) for j in range(len(rows))], "axis", "1",
                        "failing cells on the row", dtype=np.int64),
        axis_max_abs_energy_error=var([_nanmax_abs(energy[row_index == j]) for j in range(len(rows))], "axis", "1",
                                      "largest |energy_balance_error| on the row (completed runs)", dtype=float),
    )
    ds = xr.Dataset(data, coords=dict(cell=var(np.arange(len(cells)), "cell", "1", "cell index"),
                                      axis=var(np.arange(len(rows)), "axis", "1", "row index")))
    summ = summary_from_arrays(codes, energy, cells)
    ds.attrs.update(provenance_attrs("sandsim robustness matrix: every run completes or stops with a clear error"))
    ds.attrs.update(
        sandsim_version=__version__,
        n_cells=len(cells), n_pass=summ["n_pass"], n_clear_error=summ["n_clear_error"], n_fail=summ["n_fail"],
        pass_fraction=summ["pass_fraction"], max_abs_energy_error=summ["max_abs_energy_error"],
        max_abs_energy_error_cell=summ["max_abs_energy_error_cell"],
        criteria=(f"pass: completed, outputs finite (documented exceptions), mass exact to {MASS_RTOL:g}, densities "
                  f"> 0, radii non-decreasing, |energy error| <= {ENERGY_FAIL:g}, slug |momentum error| <= "
                  f"{MOMENTUM_TOL:g}, p_target >= 0, I_t/I_0 in {list(I_RATIO_RANGE)}, charge mass flux to "
                  f"{MASS_FLUX_TOL:g}; clear-error: SolverError/ValueError with a message; fail: anything else, "
                  "including timeouts and dead workers"),
    )
    from ..io import config_hash

    config = dict(config or {})
    ds.attrs["config"] = json.dumps(config, sort_keys=True)
    ds.attrs["config_hash"] = config_hash(config)
    return ds


def _nanmax_abs(x):
    x = np.abs(np.asarray(x, dtype=float))
    return float(np.nanmax(x)) if np.any(np.isfinite(x)) else float("nan")


def summary_from_arrays(codes, energy, cells):
    codes = np.asarray(codes)
    energy = np.asarray(energy, dtype=float)
    n = codes.size
    out = dict(n_cells=int(n), n_pass=int(np.sum(codes == PASS)), n_clear_error=int(np.sum(codes == CLEAR_ERROR)),
               n_fail=int(np.sum(codes == FAIL)))
    out["pass_fraction"] = out["n_pass"] / n if n else float("nan")
    finite = np.isfinite(energy)
    if finite.any():
        k = int(np.nanargmax(np.where(finite, np.abs(energy), -1.0)))
        out["max_abs_energy_error"] = float(energy[k])
        c = cells[k]
        out["max_abs_energy_error_cell"] = f"{c.row} = {c.label} ({json.dumps(c.settings, sort_keys=True)})"
    else:
        out["max_abs_energy_error"] = float("nan")
        out["max_abs_energy_error_cell"] = "none"
    return out


def summary(ds):
    """Counts, pass fraction and the largest energy error of a matrix dataset."""
    return {k: ds.attrs[k] for k in ("n_cells", "n_pass", "n_clear_error", "n_fail", "pass_fraction",
                                     "max_abs_energy_error", "max_abs_energy_error_cell")}


def failures(ds):
    """(row, label, run_kwargs, reason) of every non-passing cell, as a list of strings."""
    lines = []
    for i in range(ds.sizes["cell"]):
        code = int(ds.status_code[i])
        if code == PASS:
            continue
        text = str(ds.reason.values[i]) if code == FAIL else str(ds.message.values[i])
        lines.append(f"[{STATUS_NAMES[code]}] {ds.scene.values[i]}: {ds.axis_name.values[i]} = {ds.label.values[i]} "
                     f"{ds.run_kwargs.values[i]} -> {text}")
    return lines
