"""Driving the kernel: settings, output buffers, restarts and failure handling."""

import time
from dataclasses import asdict, dataclass, replace

import numba
import numpy as np

from ..input_checks import check_int, check_positive, check_range
from . import kernel as K


class SolverError(RuntimeError):
    """A numerical failure: the run stopped and no result was produced."""


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of the explicit integrator.

    cfl : safety factor on the stable step, in (0, 1]
    dt_growth : largest ratio of one step to the previous one, > 1
    volume_limit : largest fractional volume change of an element in one step
    dt_min : floor below which the step counts as collapsed [s]
    max_steps : step limit (a runaway guard)
    implicit_bagnold : treat the Bagnold stress implicitly in the velocity
        update (planar single-body problems, i.e. the slug), which lifts the
        explicit viscous step limit
    merge_dt : merge an element into a neighbour when CFL × its stable step
        falls below this [s] (0: never); the cure for elements that thin
        without bound (consolidated sand pressed against expanding gas)
    skip_free_flight : loose granular elements that are not compressing and
        carried no stress in the last step skip the constitutive update
        (planar scenes): they have no stress to compute (the Bagnold stress of
        an expanding element in uniaxial strain is zero, Eq. 3.15, and it is
        below ρ̄_crit); off only to measure the saving
    """

    cfl: float = 0.5
    dt_growth: float = 1.02
    volume_limit: float = 0.2
    dt_min: float = 1e-14
    max_steps: int = 50_000_000
    merge_dt: float = 0.0
    implicit_bagnold: bool = True
    skip_free_flight: bool = True

    def validate(self):
        check_range("cfl", self.cfl, 0.0, 1.0)
        check_range("dt_growth", self.dt_growth, 1.0, 10.0)
        check_range("volume_limit", self.volume_limit, 0.0, 1.0)
        check_positive("dt_min", self.dt_min)
        check_int("max_steps", self.max_steps, 1)
        check_range("merge_dt", self.merge_dt, 0.0, 1.0, low_open=False)
        return self

    def as_dict(self):
        return asdict(self)

    def replace(self, **changes):
        return replace(self, **changes)


@dataclass
class Recorder:
    """Output buffers filled by the kernel (see :func:`kernel.advance`)."""

    t_bin: float
    n_bins: int
    gauge_r: np.ndarray
    gauge_body: np.ndarray
    snap_every: int = 0
    n_snap: int = 0
    p_gauge_ambient: float = 0.0

    def allocate(self, n_el):
        n_g = self.gauge_r.shape[0]
        self.wall_bins = np.zeros((1, self.n_bins))
        self.gauge_bins = np.zeros((3 * max(n_g, 0), self.n_bins))
        self.front_bins = np.full((K.N_FRONTS, self.n_bins), np.nan)
        self.gauge_state = np.full((K.N_GAUGE_STATE, n_g), -1.0)
        self.gauge_state[K.G_IMPULSE] = 0.0
        self.gauge_state[K.G_PHASE_DONE] = 0.0
        self.gauge_state[K.G_CURSOR] = 0.0
        self.gauge_state[K.G_MASS_INSIDE] = -1.0
        self.snap_t = np.zeros(self.n_snap)
        self.snap_rho = np.zeros((self.n_snap, n_el))
        self.snap_v = np.zeros((self.n_snap, n_el))
        self.snap_x = np.zeros((self.n_snap, n_el))
        self.snap_count = np.zeros(1, dtype=np.int64)
        self.slug_record = np.full(K.N_SLUG_RECORD, -1.0)

    def grow(self):
        """Double the number of bins, keeping what is recorded."""
        extra = self.n_bins
        self.wall_bins = np.concatenate([self.wall_bins, np.zeros((1, extra))], axis=1)
        self.gauge_bins = np.concatenate([self.gauge_bins, np.zeros((self.gauge_bins.shape[0], extra))], axis=1)
        self.front_bins = np.concatenate([self.front_bins, np.full((K.N_FRONTS, extra), np.nan)], axis=1)
        self.n_bins += extra


COMPILE_NOTICE_SECONDS = 12
"""About how long the first compilation of the kernel takes on a 2-core machine [s]."""

compile_notice = None
"""Called with a one-line message before the kernel is compiled (None: silent).

The CLI sets it so that a user knows why the first run is slow; the library
itself prints nothing.
"""


def kernel_is_cached(kernel):
    """Whether numba's on-disk cache holds a kernel compiled from these sources.

    Reads numba's cache index (the index is discarded by numba when the
    sources change, so a stale cache counts as none); any surprise in numba's
    internals counts as no cache, which at worst prints the notice needlessly.
    """
    try:
        return bool(kernel._cache._cache_file._load_index())
    except Exception:
        return False


def compile_kernel(arguments, kernel=K.advance):
    """Compile (or load from numba's cache) the kernel for ``arguments``; return the seconds spent.

    Done before the time loop so that a dataset's ``wall_time_s`` measures the
    solver only and the one-off compilation is recorded on its own
    (``compile_time_s``, 0 once the kernel is compiled in this process).
    """
    if kernel.signatures:
        return 0.0
    if compile_notice is not None and not kernel_is_cached(kernel):
        compile_notice(f"compiling the solver (once, about {COMPILE_NOTICE_SECONDS} s)...")
    start = time.perf_counter()
    kernel.compile(tuple(numba.typeof(arg) for arg in arguments))
    return time.perf_counter() - start


def run_problem(problem, settings, recorder, stop_mode, t_end, dt_first, wall_node=-1, wall_x=0.0, dt_max=None,
                max_bins=2_000_000, t_resolve=0.0, rest_energy=0.0, rest_momentum=0.0):
    """Integrate ``problem`` until its stop criterion; return run statistics.

    ``t_resolve``: until then the step keeps the explicit viscous limit even
    when the Bagnold stress is implicit, so that an impact transient is
    resolved in time.  ``rest_energy``, ``rest_momentum``: the slug's stop
    tolerances (kinetic + stored energy; momentum toward the wall).  Raises SolverError on NaN, an inverted element, a collapsed step, negative
    gas energy or when the time limit passes before the stop criterion (except
    for ``STOP_TIME``).  Arrays in ``problem.arrays`` and ``recorder`` hold the
    final state and the records.
    """
    a = problem.arrays
    n_el = problem.n_elements
    recorder.allocate(n_el)
    vec = np.zeros(K.N_SETTINGS)
    vec[K.S_CFL] = settings.cfl
    vec[K.S_DT_GROWTH] = settings.dt_growth
    vec[K.S_VOLUME_LIMIT] = settings.volume_limit
    vec[K.S_T_END] = t_end
    vec[K.S_DT_MIN] = settings.dt_min
    vec[K.S_DT_MAX] = dt_max if dt_max is not None else recorder.t_bin
    vec[K.S_DT_FIRST] = dt_first
    vec[K.S_SPHERICAL] = 1.0 if problem.spherical else 0.0
    vec[K.S_STOP_MODE] = stop_mode
    vec[K.S_T_BIN] = recorder.t_bin
    vec[K.S_MAX_STEPS] = settings.max_steps
    vec[K.S_SNAP_EVERY] = recorder.snap_every
    vec[K.S_WALL_X] = wall_x
    vec[K.S_P_AMBIENT_GAUGE] = recorder.p_gauge_ambient
    vec[K.S_MERGE_DT] = settings.merge_dt
    vec[K.S_IMPLICIT_BAGNOLD] = 1.0 if settings.implicit_bagnold else 0.0
    vec[K.S_T_RESOLVE] = t_resolve
    vec[K.S_REST_ENERGY] = rest_energy
    vec[K.S_SKIP_FREE_FLIGHT] = 1.0 if settings.skip_free_flight else 0.0
    vec[K.S_REST_MOMENTUM] = rest_momentum
    clock = np.zeros(K.N_CLOCK)
    clock[K.C_N_ELEMENTS] = n_el
    energy = np.zeros(K.N_ENERGY)

    def kernel_arguments():
        return (
            a["x"], a["v"], a["node_mass"], a["node_fixed"], a["force"],
            a["el_left"], a["el_mat"], a["el_mass"], a["el_vol0"], a["el_vol"], a["el_energy"], a["el_pgas"],
            a["el_sig_r"], a["el_sig_t"], a["el_q"], a["el_sc_r"], a["el_sc_t"], a["el_sd_r"], a["el_sd_t"], a["el_mu"], a["el_dt"], a["el_origin"], a["el_cum"],
            a["mat"], a["body_first_el"], a["body_last_el"], wall_node,
            vec, clock, energy,
            recorder.slug_record, recorder.wall_bins,
            recorder.gauge_r, recorder.gauge_body, recorder.gauge_state, recorder.gauge_bins,
            recorder.front_bins, recorder.snap_t, recorder.snap_rho, recorder.snap_v, recorder.snap_x, recorder.snap_count,
        )

    compile_time = compile_kernel(kernel_arguments())
    wall_time = 0.0
    while True:
        start = time.perf_counter()
        status = K.advance(*kernel_arguments())
        wall_time += time.perf_counter() - start
        if status == K.STATUS_BUFFER_FULL:
            if recorder.n_bins >= max_bins:
                raise SolverError(f"output buffer limit of {max_bins} bins reached at t={clock[K.C_TIME]:.6g} s")
            recorder.grow()
            continue
        break
    if status < 0:
        raise SolverError(
            f"solver stopped at t={clock[K.C_TIME]:.6g} s after {int(clock[K.C_STEPS])} steps: "
            f"{K.STATUS_MESSAGES[status]}; no result was written"
        )
    if status == K.STATUS_TIME_LIMIT and stop_mode != K.STOP_TIME:
        raise SolverError(
            f"time limit t_end={t_end:.6g} s reached before the scene's stop criterion "
            f"({int(clock[K.C_STEPS])} steps); raise t_end or check the inputs"
        )
    n_el_final = int(clock[K.C_N_ELEMENTS])
    if n_el_final < n_el:
        # merging removed elements and nodes: trim the arrays to what is live
        n_nodes = n_el_final + a["body_first_el"].shape[0]
        for key in ("x", "v", "node_mass", "node_fixed", "force"):
            a[key] = a[key][:n_nodes]
        for key in ("el_left", "el_mat", "el_mass", "el_vol0", "el_vol", "el_energy", "el_pgas", "el_sig_r",
                    "el_sig_t", "el_q", "el_sc_r", "el_sc_t", "el_sd_r", "el_sd_t", "el_mu", "el_dt"):
            a[key] = a[key][:n_el_final]
        a["el_origin"] = a["el_origin"][: n_el_final + 1]
        a["el_cum"] = a["el_cum"][: n_el_final + 1]
    if not (np.all(np.isfinite(a["x"])) and np.all(np.isfinite(a["v"]))):
        raise SolverError("non-finite nodal state at the end of the run; no result was written")
    return dict(
        status=status,
        time=float(clock[K.C_TIME]),
        n_steps=int(clock[K.C_STEPS]),
        wall_time_s=wall_time,
        compile_time_s=compile_time,
        energy=energy,
        n_elements_final=int(clock[K.C_N_ELEMENTS]),
        n_merges=int(clock[K.C_N_MERGES]),
    )


def kinetic_energy(problem):
    a = problem.arrays
    return float(0.5 * np.sum(a["node_mass"] * a["v"] ** 2))


def momentum(problem):
    a = problem.arrays
    return float(np.sum(a["node_mass"] * a["v"]))


def stored_energy(problem):
    """Elastic energy stored in the granular bodies [J per unit area or steradian].

    Eq. 3.23 in closed form for elastic consolidation, ½ σ:C⁻¹:σ for
    Drucker-Prager (App. B1); gas bodies store none (their energy is internal).
    """
    from ..materials.granular import consolidation_energy
    from ..materials.presets import SandParameters

    a = problem.arrays
    total = 0.0
    for b, body in enumerate(problem.bodies):
        sand = body.material
        if not isinstance(sand, SandParameters):
            continue
        sl = slice(a["body_first_el"][b], a["body_last_el"][b] + 1)
        if sand.consolidation == "elastic":
            crit = a["el_vol0"][sl] * sand.rho_init / sand.rho_crit
            total += sum(consolidation_energy(v, c, sand.kappa) for v, c in zip(a["el_vol"][sl], crit))
        else:
            from ..materials.drucker_prager import dp_stored_energy

            total += sum(dp_stored_energy(r, t, sand.youngs_modulus, sand.poisson_ratio) * v
                         for r, t, v in zip(a["el_sc_r"][sl], a["el_sc_t"][sl], a["el_vol"][sl]))
    return float(total)


def dissipated_energy(ledger):
    """Energy the run dissipated: Bagnold, artificial viscosity in sand, plasticity, contacts, merging."""
    return float(ledger[K.E_BAGNOLD] + ledger[K.E_VISCOSITY_SAND] + ledger[K.E_PLASTIC]
                 + ledger[K.E_CONTACT] + ledger[K.E_MERGE])
