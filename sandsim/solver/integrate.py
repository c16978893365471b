"""Driving the kernel: settings, output buffers, restarts, run control and failure handling.

Run control.  :func:`run` calls the kernel in slices of about
``SLICE_SECONDS`` of work (the kernel returns ``STATUS_SLICE``); between
slices Python regains control, so Ctrl-C (KeyboardInterrupt) stops a run
within a fraction of a second, the wall-clock limit
(``SolverSettings.wall_time_limit``) is checked, and a progress callback is
called.  Slicing changes no number: the kernel keeps its whole state in the
arrays it is given.  Before a run, :func:`check_budget` refuses one that
cannot finish within the limits (memory, ``max_steps``, the wall-clock
limit), estimated from its size and its initial stable step.
"""

import contextlib
import os
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numba
import numpy as np

from ..input_checks import check_bool, check_int, check_range
from . import kernel as K
from . import planar_slug


class SolverError(RuntimeError):
    """A numerical failure: the run stopped and no result was produced."""


MAX_STEPS_LIMIT = 2**53
"""Largest accepted ``max_steps`` (the kernel counts steps in a float)."""
WALL_TIME_LIMIT_MAX = 30 * 86400.0
"""Largest accepted ``wall_time_limit`` [s] (30 days)."""
SLICE_SECONDS = 0.1
"""Target wall time of one kernel call [s]: Python regains control this often."""
FIRST_SLICE_ELEMENT_STEPS = 200_000
"""Element-steps of the first slice, before the step rate of the run is measured."""
NS_PER_ELEMENT_STEP = 5.0
"""A lower bound on the cost of one element-step [ns] for the pre-run estimate.

Measured on one core of the development machine: 30-90 ns for the default
slug and charges (a test checks that it stays below the measured cost); the
estimate takes less so that it refuses only runs that cannot finish in time
even on a faster machine."""
MEMORY_LIMIT_BYTES = 4 * 2**30
"""Most memory a run may need (4 GiB; less on a machine with less than twice that)."""


def memory_limit_bytes():
    """The memory limit of one run: ``MEMORY_LIMIT_BYTES`` or half the machine's RAM, whichever is smaller."""
    try:
        ram = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return MEMORY_LIMIT_BYTES
    return min(MEMORY_LIMIT_BYTES, ram // 2) if ram > 0 else MEMORY_LIMIT_BYTES


@dataclass(frozen=True)
class SolverSettings:
    """Numerical settings of the explicit integrator.

    cfl : safety factor on the stable step, in (0, 1]
    dt_growth : largest ratio of one step to the previous one, > 1
    volume_limit : largest fractional volume change of an element in one step
    stiff_volume_fraction : the volume limit of granular elements that are
        consolidated or could reconsolidate within the step (elastic, Eq.
        3.23), as a fraction of ``volume_limit``, in (0, 1]: 0.1 resolves a
        compression of consolidated sand over several steps (the charges);
        the slug scene takes 1 (its own default, measured against converged
        meshes: the smaller limit only added steps)
    dt_min : floor below which the step counts as collapsed [s]
    max_steps : step limit (a runaway guard)
    implicit_stiffness : treat the elastic consolidation stress (Eq. 3.23) and
        the artificial viscosity of granular bodies implicitly in the velocity
        update (linearised, solved per body), which lifts the elastic step
        limit Δr/c of consolidated sand and q's viscous limit (the wet shell,
        with ``scenes.charge.IMPLICIT_WET_MERGE_DT``); the Bagnold stress stays
        explicit; spherical meshes only (a planar one is refused)
    stiffness_theta : the implicit elastic stress is taken at the volume
        x^n + θ Δt v^{n+1/2}, θ in [0.5, 1]: 0.5 (the default) is the least
        damping θ that is stable at any step, 1 damps the most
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
    planar_fast_path : run the planar slug (one granular body, elastic
        consolidation, no artificial viscosity, a rigid wall) on the fused
        loop of :mod:`sandsim.solver.planar_slug`, which gives the general
        loop's numbers to rounding (two sweeps and one vectorised element
        loop per step instead of a dozen passes); off only to measure the
        saving or to check that claim
    wall_time_limit : longest time loop [s] (wall clock, checked between
        slices of the run; :class:`SolverError` beyond it); a run estimated to
        need longer is refused before it starts
    """

    cfl: float = 0.5
    dt_growth: float = 1.02
    volume_limit: float = 0.2
    stiff_volume_fraction: float = 0.1
    dt_min: float = 1e-14
    max_steps: int = 50_000_000
    merge_dt: float = 0.0
    implicit_stiffness: bool = False
    stiffness_theta: float = 0.5
    implicit_bagnold: bool = True
    skip_free_flight: bool = True
    planar_fast_path: bool = True
    wall_time_limit: float = 3600.0

    def validate(self):
        """Check every field by type and range (ValueError naming it); returns self."""
        check_range("cfl", self.cfl, 0.0, 1.0)
        check_range("dt_growth", self.dt_growth, 1.0, 10.0)
        check_range("volume_limit", self.volume_limit, 0.0, 1.0)
        check_range("stiff_volume_fraction", self.stiff_volume_fraction, 0.0, 1.0)
        check_range("dt_min", self.dt_min, 0.0, 1.0)
        check_int("max_steps", self.max_steps, 1, MAX_STEPS_LIMIT)
        check_range("merge_dt", self.merge_dt, 0.0, 1.0, low_open=False)
        check_bool("implicit_stiffness", self.implicit_stiffness)
        check_range("stiffness_theta", self.stiffness_theta, 0.5, 1.0, low_open=False)
        check_bool("implicit_bagnold", self.implicit_bagnold)
        check_bool("skip_free_flight", self.skip_free_flight)
        check_bool("planar_fast_path", self.planar_fast_path)
        check_range("wall_time_limit", self.wall_time_limit, 0.0, WALL_TIME_LIMIT_MAX)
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
    wall_init: dict = field(default_factory=dict)
    """Wall-record slots set before the run (``kernel.W_*`` index -> value): a movable target."""
    wall_rows: int = 1
    """Rows of the wall bins: 1 (the impulse), ``kernel.N_TARGET_ROWS`` for a movable target."""

    def allocate(self, n_el):
        n_g = self.gauge_r.shape[0]
        self.wall_bins = np.zeros((self.wall_rows, self.n_bins))
        self.gauge_bins = np.zeros((3 * max(n_g, 0), self.n_bins))
        self.front_bins = np.full((K.N_FRONTS, self.n_bins), np.nan)
        self.gauge_state = np.full((K.N_GAUGE_STATE, n_g), -1.0)
        self.gauge_state[K.G_IMPULSE] = 0.0
        self.gauge_state[K.G_PHASE_DONE] = 0.0
        self.gauge_state[K.G_CURSOR] = 0.0
        self.gauge_state[K.G_MASS_INSIDE] = -1.0
        self.gauge_state[K.G_PS_PEAK] = K.PEAK_UNSET
        self.gauge_state[K.G_PD_PEAK] = K.PEAK_UNSET
        self.gauge_state[K.G_I_SO] = 0.0
        self.gauge_state[K.G_I_SO_NEGATIVE] = 0.0
        self.snap_t = np.zeros(self.n_snap)
        self.snap_rho = np.zeros((self.n_snap, n_el))
        self.snap_v = np.zeros((self.n_snap, n_el))
        self.snap_x = np.zeros((self.n_snap, n_el))
        self.snap_count = np.zeros(1, dtype=np.int64)
        self.wall_record = np.full(K.N_WALL_RECORD, -1.0)
        self.wall_record[K.W_IMPULSE] = 0.0
        for index, value in self.wall_init.items():
            self.wall_record[index] = value

    def grow(self):
        """Double the number of bins, keeping what is recorded."""
        extra = self.n_bins
        self.wall_bins = np.concatenate([self.wall_bins, np.zeros((self.wall_bins.shape[0], extra))], axis=1)
        self.gauge_bins = np.concatenate([self.gauge_bins, np.zeros((self.gauge_bins.shape[0], extra))], axis=1)
        self.front_bins = np.concatenate([self.front_bins, np.full((K.N_FRONTS, extra), np.nan)], axis=1)
        self.n_bins += extra

    def gauges(self):
        """The kernel's :class:`kernel.Gauges` view of these buffers."""
        return K.Gauges(self.gauge_r, self.gauge_body, self.gauge_state, self.gauge_bins)

    def records(self):
        """The kernel's :class:`kernel.Records` view of these buffers."""
        return K.Records(self.wall_record, self.wall_bins, self.front_bins, self.snap_t, self.snap_rho, self.snap_v,
                         self.snap_x, self.snap_count)


def no_gauges():
    """Gauge radii and bodies of a run without gauges."""
    return np.zeros(0), np.zeros(0, dtype=np.int64)


@dataclass
class Problem:
    """A configured run: the mesh, the recorder and every setting the time loop needs, nothing run yet.

    A scene's ``build_*`` returns one; :func:`run` integrates it; the scene's
    ``assemble_*`` turns it and the run statistics into a dataset.

    mesh : the :class:`mesh.Mesh` (mutated by the run)
    settings : :class:`SolverSettings`
    recorder : :class:`Recorder` (output buffers, allocated by :func:`run`)
    stop_mode : a kernel ``STOP_*`` code (``STOP_TIME``: run to ``t_end``)
    t_end : end time [s]; reaching it before the stop criterion is an error except for ``STOP_TIME``
    dt_first : the first step [s]; dt_max : a cap on the elements' stable steps [s], so that a step is
        at most CFL × dt_max (default: the output interval)
    wall_node, wall_x : the node that meets a rigid wall at x = wall_x (-1: none)
    t_resolve : until then the step keeps the explicit viscous limit even when the
        Bagnold stress is implicit, so that an impact transient is resolved in time
    rest_energy, rest_momentum : the slug's stop tolerances (kinetic + stored
        energy; momentum toward the wall)
    max_bins : output buffer limit
    t_estimate : the scene's estimate of the time the run ends [s] (default:
        ``t_end`` for ``STOP_TIME``, else none); a low one, so that the
        pre-run check (:func:`check_budget`) refuses only runs that cannot
        finish; also the progress fraction's denominator
    slice_steps : steps per kernel call (None: about ``SLICE_SECONDS`` of
        work, from the measured step rate; 0: one call, no slicing)
    merge_time_fraction : the merge floor also grows as this fraction of the
        time t (0: fixed at ``settings.merge_dt``), set by a scene whose
        late phase has a time scale that grows with t (a blast)
    scene : what the scene's assembly needs besides the mesh (inputs, initial state)
    """

    mesh: object
    settings: SolverSettings
    recorder: Recorder
    stop_mode: int
    t_end: float
    dt_first: float
    dt_max: float = None
    wall_node: int = -1
    wall_x: float = 0.0
    t_resolve: float = 0.0
    rest_energy: float = 0.0
    rest_momentum: float = 0.0
    max_bins: int = 2_000_000
    t_estimate: float = None
    slice_steps: int = None
    merge_time_fraction: float = 0.0
    scene: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.settings.implicit_stiffness and not self.mesh.spherical:
            # measured and verified on the spherical shells only; the planar slug has its own implicit Bagnold update
            raise ValueError("implicit_stiffness=True is for spherical meshes (the charges' sand shells); "
                             "this mesh is planar")

    def expected_end(self):
        """The time the run is expected to end [s] (``t_estimate``; ``t_end`` for ``STOP_TIME``), or None."""
        if self.t_estimate is not None:
            return min(self.t_estimate, self.t_end)
        return self.t_end if self.stop_mode == K.STOP_TIME else None

    def settings_vector(self):
        """The kernel's settings vector (``S_*``)."""
        settings, recorder = self.settings, self.recorder
        vec = np.zeros(K.N_SETTINGS)
        for index, value in (
            (K.S_CFL, settings.cfl), (K.S_DT_GROWTH, settings.dt_growth), (K.S_VOLUME_LIMIT, settings.volume_limit),
            (K.S_STIFF_VOLUME_FRACTION, settings.stiff_volume_fraction),
            (K.S_T_END, self.t_end), (K.S_DT_MIN, settings.dt_min),
            (K.S_DT_MAX, self.dt_max if self.dt_max is not None else recorder.t_bin), (K.S_DT_FIRST, self.dt_first),
            (K.S_SPHERICAL, 1.0 if self.mesh.spherical else 0.0), (K.S_STOP_MODE, self.stop_mode),
            (K.S_T_BIN, recorder.t_bin), (K.S_MAX_STEPS, settings.max_steps), (K.S_SNAP_EVERY, recorder.snap_every),
            (K.S_WALL_X, self.wall_x), (K.S_P_AMBIENT_GAUGE, recorder.p_gauge_ambient),
            (K.S_MERGE_DT, settings.merge_dt), (K.S_IMPLICIT_BAGNOLD, 1.0 if settings.implicit_bagnold else 0.0),
            (K.S_T_RESOLVE, self.t_resolve), (K.S_REST_ENERGY, self.rest_energy),
            (K.S_SKIP_FREE_FLIGHT, 1.0 if settings.skip_free_flight else 0.0),
            (K.S_REST_MOMENTUM, self.rest_momentum), (K.S_WALL_NODE, self.wall_node),
            (K.S_SLICE_STEPS, 0 if self.slice_steps is None else self.slice_steps),
            (K.S_MERGE_T_FRACTION, self.merge_time_fraction),
            (K.S_IMPLICIT_STIFFNESS, 1.0 if settings.implicit_stiffness else 0.0),
            (K.S_STIFFNESS_THETA, settings.stiffness_theta),
        ):
            vec[index] = value
        return vec


COMPILE_NOTICE_SECONDS = 20
"""About how long the first compilation of a time loop takes on a 2-core machine [s] (the general loop 15-16 s,
the planar slug's 10 s)."""

compile_notice = None
"""Called with a one-line message before the kernel is compiled (None: silent).

The CLI sets it so that a user knows why the first run is slow; the library
itself prints nothing.
"""


run_notice = None
"""Called as ``run_notice(t, steps, seconds)`` once per run, after its first slice that ends more than
``RUN_NOTICE_SECONDS`` into the time loop (None: silent).  The CLI sets it to say that a run is under
way and how to stop it; the library itself prints nothing."""
RUN_NOTICE_SECONDS = 1.0

default_progress = None
"""The ``progress`` callback of runs started without one (``run_slug``, ``run_charge``); None: none.

The CLI sets a terminal bar and the pipeline's scripts a line per 10 % in the
job's log (:mod:`sandsim.progress`); the library itself reports nothing."""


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
    start = time.perf_counter()
    with _compile_lock(kernel):
        # another process may have compiled it while this one waited: then this loads it
        if compile_notice is not None and not kernel_is_cached(kernel):
            compile_notice(f"compiling the solver (once, about {COMPILE_NOTICE_SECONDS} s)...")
        kernel.compile(tuple(numba.typeof(arg) for arg in arguments))
    return time.perf_counter() - start


@contextlib.contextmanager
def _compile_lock(kernel):
    """Hold an exclusive lock on a file beside ``kernel``'s cache while compiling it.

    Parallel jobs (Snakemake's, or Slurm's on a shared cache) that start with
    a cold cache would each compile the same kernel, a minute of CPU apiece;
    with the lock one compiles and the others wait, then load its result.
    Where no lock can be had (no cache folder, no flock) each compiles alone.
    """
    handle = None
    try:
        import fcntl

        folder = Path(kernel._cache._cache_path)
        folder.mkdir(parents=True, exist_ok=True)
        handle = open(folder / f"{kernel.__name__}.compile-lock", "a")
        fcntl.flock(handle, fcntl.LOCK_EX)
    except Exception:
        if handle is not None:
            handle.close()
        handle = None
    try:
        yield
    finally:
        if handle is not None:
            handle.close()  # closing releases the lock


def _work_arrays(mesh):
    n_nodes = mesh.nodes.x.shape[0]
    n_bodies = mesh.bodies.first_el.shape[0]
    return K.Work(v_star=np.zeros(n_nodes), v_old=np.zeros(n_nodes), acc=np.zeros(n_nodes), tri_c=np.zeros(n_nodes),
                  tri_d=np.zeros(n_nodes), contact_v_old=np.zeros(2 * max(n_bodies - 1, 1)), wall_v_old=np.zeros(1),
                  gas_work_volume=np.zeros(max(n_nodes - n_bodies, 1)), coupling=np.zeros(n_nodes),
                  inv_vol_crit=np.zeros(n_nodes), root_scale=np.zeros(n_nodes), root=np.zeros(n_nodes),
                  g=np.zeros(n_nodes), free=np.zeros(n_nodes), step_length=np.zeros(n_nodes),
                  step_visc=np.zeros(n_nodes), step_c2=np.zeros(n_nodes), step_rate=np.zeros(n_nodes),
                  step_limit=np.zeros(n_nodes), stiff_c=np.zeros(n_nodes), stiff_eta=np.zeros(n_nodes))


def _check_status(problem, status, clock):
    if status < 0:
        raise SolverError(
            f"solver stopped at t={clock[K.C_TIME]:.6g} s after {int(clock[K.C_STEPS])} steps: "
            f"{K.STATUS_MESSAGES[status]}; no result was written"
        )
    if status == K.STATUS_TIME_LIMIT and problem.stop_mode != K.STOP_TIME:
        raise SolverError(
            f"time limit t_end={problem.t_end:.6g} s reached before the scene's stop criterion "
            f"({int(clock[K.C_STEPS])} steps); raise t_end or check the inputs"
        )


def recorder_bytes(n_elements, n_bins, n_gauges=0, n_snapshots=0):
    """Memory of a :class:`Recorder`'s buffers [bytes]: bins per gauge, wall and fronts, and snapshots."""
    bins = 8 * n_bins * (1 + 3 * n_gauges + K.N_FRONTS)
    return int(bins + 8 * 3 * n_snapshots * n_elements + 8 * K.N_GAUGE_STATE * n_gauges)


def check_memory(estimate, inputs):
    """ValueError naming ``inputs`` when ``estimate`` [bytes] exceeds :func:`memory_limit_bytes`."""
    limit = memory_limit_bytes()
    if estimate > limit:
        raise ValueError(f"{inputs}: the run would need an estimated {estimate / 2**30:.3g} GiB of memory, more "
                         f"than the limit of {limit / 2**30:.3g} GiB; nothing was allocated")


def check_budget(problem, inputs="the run"):
    """Refuse, with a ValueError naming ``inputs``, a problem that cannot finish within the limits.

    Memory: the recorder's buffers (the mesh exists already; a scene checks
    it before building it with :func:`sandsim.solver.mesh.mesh_bytes`).
    Steps: the expected end time (:meth:`Problem.expected_end`, a low
    estimate) over CFL × the initial stable step
    (:func:`sandsim.solver.mesh.initial_stable_step`, capped by ``dt_max``)
    against ``max_steps``, and those steps × the elements ×
    ``NS_PER_ELEMENT_STEP`` against ``wall_time_limit``.  Returns
    (estimated steps, estimated seconds); both 0 without an expected end.
    """
    from .mesh import initial_stable_step

    settings, recorder, mesh = problem.settings, problem.recorder, problem.mesh
    n_el = mesh.n_elements
    check_memory(recorder_bytes(n_el, recorder.n_bins, recorder.gauge_r.shape[0], recorder.n_snap), inputs)
    t_end = problem.expected_end()
    if not t_end:
        return 0.0, 0.0
    dt_max = problem.dt_max if problem.dt_max is not None else recorder.t_bin
    dt = settings.cfl * min(initial_stable_step(mesh), dt_max)  # as the kernel's step_size
    steps = t_end / dt
    seconds = steps * n_el * NS_PER_ELEMENT_STEP * 1e-9
    how = (f"an estimated {steps:.3g} steps (to t={t_end:.3g} s at CFL {settings.cfl:g} × the initial stable "
           f"step, {dt:.3g} s)")
    if steps > settings.max_steps:
        raise ValueError(f"{inputs}: the run would need {how}, more than max_steps={settings.max_steps}; "
                         f"nothing was run")
    if seconds > settings.wall_time_limit:
        raise ValueError(f"{inputs}: the run would need {how} of {n_el} elements, at least {seconds:.3g} s at "
                         f"{NS_PER_ELEMENT_STEP:g} ns per element-step, more than wall_time_limit="
                         f"{settings.wall_time_limit:g} s; nothing was run")
    return steps, seconds


def _next_slice(problem, steps_done, seconds, n_el):
    """Steps of the next kernel call: about ``SLICE_SECONDS`` at the rate measured so far."""
    if problem.slice_steps is not None:
        return problem.slice_steps
    if steps_done <= 0 or seconds <= 0.0:
        return max(16, FIRST_SLICE_ELEMENT_STEPS // max(n_el, 1))
    return int(min(max(steps_done / seconds * SLICE_SECONDS, 16), 1e9))


_GAUGE_END_ROW = {K.STOP_TRAILING_EDGE: K.G_T_DEPARTURE, K.STOP_NEGATIVE_PHASE: K.G_T_NEGATIVE_END}


def _progress_fraction(problem, t, done):
    """Simulated time over the expected end.  Where the run stops once every gauge is done, the expected end
    also follows the gauges: an event (arrival, end of the load) at time t_k at radius r_k is put at
    t_k r_far / r_k at the farthest gauge (fronts move outward at a roughly steady speed, or slow down), and an
    event still to come at the nearest such gauge is later than now, so the estimate grows with the run."""
    if done:
        return 1.0
    t_expected = problem.expected_end() or 0.0
    end_row = _GAUGE_END_ROW.get(problem.stop_mode)
    recorder = problem.recorder
    if end_row is not None and getattr(recorder, "gauge_state", None) is not None and recorder.gauge_r.size:
        radius = recorder.gauge_r
        scale = float(np.max(radius)) / radius
        for row in (K.G_T_ARRIVAL, end_row):
            times = recorder.gauge_state[row]
            seen = times > 0.0
            if np.any(seen):
                t_expected = max(t_expected, float(np.max(times[seen] * scale[seen])))
            if not np.all(seen):  # the nearest gauge still to come: its event is later than t
                t_expected = max(t_expected, t * float(np.max(scale[~seen])))
    return min(t / t_expected, 0.99) if t_expected else 0.0


def run(problem, progress=None):
    """Integrate a configured :class:`Problem` until its stop criterion; return run statistics.

    Raises ValueError before anything runs when the problem cannot finish
    within the limits (:func:`check_budget`).  Raises SolverError on NaN, an
    inverted element, a collapsed step, negative gas energy, when the time
    limit passes before the stop criterion (except for ``STOP_TIME``) or when
    the time loop exceeds ``settings.wall_time_limit``.  The kernel runs in
    slices (module docstring): Ctrl-C raises KeyboardInterrupt within about
    ``SLICE_SECONDS``, and ``progress``, if given, is called after each slice
    as ``progress(fraction, t, steps)`` (fraction: an estimate in [0, 1], 1 at
    the end; without one, :data:`default_progress`).  ``problem.mesh`` and ``problem.recorder`` hold the final state
    and the records; the statistics are a dict (status, time, n_steps,
    wall_time_s: the time loop only, compile_time_s, energy: the ledger,
    n_elements_final, n_merges, time_loop: ``"planar_slug"`` where the fast
    path of :mod:`planar_slug` ran, else ``"general"``).
    """
    check_budget(problem)
    if progress is None:
        progress = default_progress
    mesh, recorder = problem.mesh, problem.recorder
    n_el = mesh.n_elements
    recorder.allocate(n_el)
    settings = problem.settings_vector()
    clock = np.zeros(K.N_CLOCK)
    clock[K.C_N_ELEMENTS] = n_el
    ledger = np.zeros(K.N_ENERGY)
    work = _work_arrays(mesh)

    def kernel_arguments():
        return (mesh.materials, mesh.nodes, mesh.elements, mesh.bodies, recorder.gauges(), recorder.records(), work,
                settings, clock, ledger)

    kernel = planar_slug.advance_planar_slug if planar_slug.applies(problem) else K.advance
    compile_time = compile_kernel(kernel_arguments(), kernel)
    wall_limit = problem.settings.wall_time_limit
    loop_start = time.perf_counter()
    notice = run_notice
    settings[K.S_SLICE_STEPS] = _next_slice(problem, 0, 0.0, n_el)
    while True:
        start = time.perf_counter()
        steps_before = clock[K.C_STEPS]
        status = kernel(*kernel_arguments())
        elapsed = time.perf_counter() - start
        if status == K.STATUS_SLICE:
            settings[K.S_SLICE_STEPS] = _next_slice(problem, clock[K.C_STEPS] - steps_before, elapsed, n_el)
        elif status == K.STATUS_BUFFER_FULL:
            if recorder.n_bins >= problem.max_bins:
                raise SolverError(f"output buffer limit of {problem.max_bins} bins reached at "
                                  f"t={clock[K.C_TIME]:.6g} s")
            recorder.grow()
        else:
            break
        wall_time = time.perf_counter() - loop_start
        if wall_time > wall_limit:
            raise SolverError(
                f"wall-clock limit wall_time_limit={wall_limit:g} s exceeded at t={clock[K.C_TIME]:.6g} s after "
                f"{int(clock[K.C_STEPS])} steps ({wall_time:.3g} s); no result was written"
            )
        if progress is not None:
            progress(_progress_fraction(problem, clock[K.C_TIME], False), float(clock[K.C_TIME]),
                     int(clock[K.C_STEPS]))
        if notice is not None and wall_time > RUN_NOTICE_SECONDS:
            notice(float(clock[K.C_TIME]), int(clock[K.C_STEPS]), wall_time)
            notice = None
    wall_time = time.perf_counter() - loop_start
    _check_status(problem, status, clock)
    if progress is not None:
        progress(1.0, float(clock[K.C_TIME]), int(clock[K.C_STEPS]))
    n_el_final = int(clock[K.C_N_ELEMENTS])
    if n_el_final < n_el:
        mesh.trim(n_el_final)  # merging removed elements and nodes
    if not (np.all(np.isfinite(mesh.nodes.x)) and np.all(np.isfinite(mesh.nodes.v))):
        raise SolverError("non-finite nodal state at the end of the run; no result was written")
    return dict(
        status=status,
        time=float(clock[K.C_TIME]),
        n_steps=int(clock[K.C_STEPS]),
        wall_time_s=wall_time,
        compile_time_s=compile_time,
        energy=ledger,
        n_elements_final=n_el_final,
        n_merges=int(clock[K.C_N_MERGES]),
        time_loop="planar_slug" if kernel is not K.advance else "general",
    )


def run_problem(mesh, settings, recorder, stop_mode, t_end, dt_first, **controls):
    """``run(Problem(mesh, settings, recorder, stop_mode, t_end, dt_first, **controls))``, in one call."""
    return run(Problem(mesh, settings, recorder, stop_mode, t_end, dt_first, **controls))


def kinetic_energy(mesh):
    return float(0.5 * np.sum(mesh.nodes.mass * mesh.nodes.v ** 2))


def momentum(mesh):
    return float(np.sum(mesh.nodes.mass * mesh.nodes.v))


def stored_energy(mesh):
    """Elastic energy stored in the granular bodies [J per unit area or steradian].

    Eq. 3.23 in closed form for elastic consolidation, ½ σ:C⁻¹:σ for
    Drucker-Prager (App. B1); gas bodies store none (their energy is internal).
    """
    from ..materials.drucker_prager import dp_stored_energy
    from ..materials.granular import consolidation_energy, critical_volume_ratio
    from ..materials.presets import SandParameters

    el = mesh.elements
    total = 0.0
    for b, body in enumerate(mesh.descriptions):
        sand = body.material
        if not isinstance(sand, SandParameters):
            continue
        sl = mesh.body_elements(b)
        if sand.consolidation == "elastic":
            crit = el.vol0[sl] * critical_volume_ratio(sand.rho_init, sand.rho_crit)
            total += sum(consolidation_energy(v, c, sand.kappa) for v, c in zip(el.vol[sl], crit))
        else:
            total += sum(dp_stored_energy(r, t, sand.youngs_modulus, sand.poisson_ratio) * v
                         for r, t, v in zip(el.sig_consolidation_r[sl], el.sig_consolidation_t[sl], el.vol[sl]))
    return float(total)


def dissipated_energy(ledger):
    """Energy the run dissipated: Bagnold, artificial viscosity in sand, plasticity, contacts, merging."""
    return float(ledger[K.E_BAGNOLD] + ledger[K.E_VISCOSITY_SAND] + ledger[K.E_PLASTIC]
                 + ledger[K.E_CONTACT] + ledger[K.E_MERGE] + ledger[K.E_STIFFNESS])
