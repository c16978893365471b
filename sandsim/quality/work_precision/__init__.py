"""Work-precision study of the solver: what each digit of accuracy costs, and what can be skipped.

Nothing here needs Snakemake; ``workflow/scripts/benchmark.py`` is a thin
driver and :func:`run_study` does everything::

    from sandsim import workprecision as wp
    ds = wp.run_study(quick=True)          # ~1 min; quick=False: the full study
    print(wp.work_precision_table(ds))

Families and ladders
--------------------
Seven *families* (:func:`study_families`): the loose slug (ρ̄_init = 0.1,
e = 0.9, v0 = 500 m s-1), the dense slug (0.6, 0.01, 500), the dry, wet and
bare charges (all stand-offs of :data:`STANDOFFS` from one run) and the Sod and
Noh problems for the gas solver.  Each family is run on a *ladder* of levels
that double the element count, ``scale = 2**k`` times the paper's mesh
(slug: 120 ``n_elements``; charges: 100 ``n_elements_gas`` with 400
``n_elements_sand``, or with ~1 mm air elements for the bare charge; Sod/Noh:
the library's 200 ``n_elements``),
for several *option sets* (:class:`OptionSet`) that trade speed for accuracy:
the CFL number, the artificial-viscosity coefficients, the merge floor
``merge_dt`` and the implicit Bagnold update.  Options that cost much more
than the default stop at a coarser top level (``OptionSet.max_scale``); the
docstring of :func:`study_families` says which and why.

Timing.  Every case is run once more than it is timed: a first call of each
scene kind in the process (numba compilation or cache load) is timed on its
own and reported as ``jit_time``; then each case is called ``repeats`` times
(3 in the full study, 1 in quick mode) and the median wall time of the whole
call (set-up, kernel, post-processing: what a user waits for) is reported,
with the kernel-only time (``wall_time_s`` of the scene) and the step count.
The repeats also check that the solver is deterministic (identical QoIs).

Errors and references
---------------------
Quantities of interest (QoIs, :func:`family_quantities`): slug ``I_ratio``,
``p_plateau``, ``p_peak``, ``t_pulse``; charges ``t_arrival``, ``I_s``,
``p_d_peak``, ``p_s_peak`` per stand-off and, for the bare charge,
``p_so_peak``, ``i_so``, ``t_so_arrival``; Sod and Noh the relative L1 error
of the density against the exact solution (:func:`gas_density_error`).

The reference value of each QoI is the Richardson estimate from the three
finest levels of the family's default option set (:func:`richardson`), the
finest value where the estimate is not trustworthy; Sod and Noh use the exact
solution (reference error 0).  The loose slug is also compared with
Appendix C (``p_analytic``, ``t_pulse_analytic``), a model-level reference the
numerical solution need not converge to.  A QoI is *trusted* (used by
:func:`choose_defaults`) when its Richardson estimate is valid or its two
finest levels agree within the tolerance; the others (a divergent impact
peak, near-zero static pressures that are gauge noise) are reported, never
hidden.

Defaults
--------
:func:`run_default_candidates` runs the library defaults of each family and,
in the full study, a few meshes off the ladder (charges: the gas and the
sand/air refined separately, with their merge floors), and measures their
errors against the ladder's references.  :func:`choose_defaults` picks the
cheapest case, ladder or candidate, with every trusted QoI within the
tolerance; the library defaults (``DEFAULT_N_ELEMENTS``/``DEFAULT_CFL`` of
the slug, ``DEFAULT_MESH`` of the charges) are that choice, and the study
reports their measured error and time.

Skips
-----
:func:`run_skip_study` measures the time saved and the QoI change of each
shortcut a scene takes: all stand-offs from one run, the stop criteria, element
merging, recording only what was asked, the implicit Bagnold update, and the
bodies a scene does not model.  Where the "without" run is impractically slow
(charges without merging) a time-limited comparison is made and labelled so.

Runs without a scene's stop criterion call the scene with ``stop="time"`` and
a fixed ``t_end``; its set-up and post-processing are the same.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import xarray as xr

from ..._version import __version__
from ...io import provenance_attrs
from ... import ArtificialViscosity, SolverSettings

__all__ = [
    "STANDOFFS",
    "DEFAULT_TOLERANCE",
    "OptionSet",
    "Family",
    "study_families",
    "family_quantities",
    "observed_order",
    "richardson",
    "fitted_order",
    "gas_density_error",
    "run_case",
    "run_ladders",
    "choose_defaults",
    "choose_slug_defaults",
    "run_skip_study",
    "run_default_candidates",
    "run_study",
    "work_precision_table",
    "orders_table",
    "defaults_table",
    "skip_table",
    "full_report",
]

STANDOFFS = (0.1, 0.2, 0.3, 0.5, 0.7, 0.9)
"""Stand-offs [m] of the charge families (the paper's, all from one run)."""

DEFAULT_TOLERANCE = 0.01
"""Relative error every trusted QoI must meet for :func:`choose_defaults` (1 %)."""
SELECTION_MARGIN = 0.95
"""A case qualifies for the defaults with every trusted error within this fraction of the
tolerance (0.95 %): the reference is itself an estimate, and a case at 0.99 % is not a
setting that keeps 1 % when the reference moves by a few hundredths of a percent."""
TIME_TIE = 1.10
"""Qualifying cases within this factor of the cheapest one's wall time are tied (the
machine's timing noise); among tied cases the most accurate is chosen."""
VERIFICATION_FAMILIES = ("sod", "noh")
"""Gas-solver verification problems: their L1 error is reported, no scene default is chosen."""

SLUG_QOIS = ("I_ratio", "p_plateau", "p_peak", "t_pulse")
CHARGE_QOIS = ("t_arrival", "I_s", "p_d_peak", "p_s_peak")
BARE_QOIS = CHARGE_QOIS + ("p_so_peak", "i_so", "t_so_arrival")
GAS_QOIS = ("L1_density",)

QOI_UNITS = dict(I_ratio="1", p_plateau="Pa", p_peak="Pa", t_pulse="s", t_arrival="s", I_s="Pa s", p_d_peak="Pa",
                 p_s_peak="Pa", p_so_peak="Pa", i_so="Pa s", t_so_arrival="s", L1_density="1")

STATUS_EXTRAPOLATED = 0
STATUS_NON_MONOTONE = 1
STATUS_LOW_ORDER = 2
STATUS_EXACT = 3
STATUS_NAMES = {
    STATUS_EXTRAPOLATED: "extrapolated",
    STATUS_NON_MONOTONE: "non-monotone or zero differences (finest level used)",
    STATUS_LOW_ORDER: "order below min_order (finest level used)",
    STATUS_EXACT: "exact reference",
}

TRUST_OK = 0
TRUST_UNRESOLVED = 1
TRUST_LARGE_CORRECTION = 2
TRUST_NOISE = 3
TRUST_NAMES = {
    TRUST_OK: "trusted",
    TRUST_UNRESOLVED: "not extrapolated and the two finest levels differ by more than the tolerance",
    TRUST_LARGE_CORRECTION: "the Richardson correction to the finest level exceeds the tolerance",
    TRUST_NOISE: "noise level: below NOISE_FRACTION of the same QoI's largest value over the stand-offs",
}

NOISE_FRACTION = 1e-2
"""A per-gauge QoI whose reference is below this fraction of the largest
reference of the same QoI over the stand-offs is gauge noise (e.g. the wet
shell's static pressure beyond 0.1 m: a few hundred Pa against 12 MPa); its
relative error means nothing and it is not trusted."""

MIN_ORDER = 0.5
"""Observed orders below this are reported, but not used to extrapolate: a
correction (q_h - q_2h)/(2^p - 1) with p << 1 amplifies the last difference
many times and is not an asymptotic estimate."""

CHARGE_FIXED_END = 5.0e-3
"""Fixed end time [s] of the charge runs *without* a stop criterion: the
output window ``run_charge`` pre-allocates (5 ms), i.e. what one would run to
if the scene could not tell when its gauges are done."""

SLUG_FIXED_END_FACTOR = 3.0
"""Slug runs without the stop criterion end at this multiple of the larger
pulse time scale (Eq. C.4 or an elastic round trip): the window ``run_slug``
pre-allocates for its output."""

GAS_N_ELEMENTS = 200
"""Elements of the Sod and Noh problems at ladder scale 1."""
GAS_T_END = dict(sod=0.2, noh=0.6)
"""End times [s] of the Sod and Noh problems (the classical ones; their exact solutions are compared there)."""

CHARGE_SNAPSHOTS = 40
"""Snapshots a charge run records when not told otherwise (``run_charge``'s ``n_snapshots``): the
"without" run of the snapshot skip entry."""

MERGE_OFF_WINDOW = 0.6e-3
"""Charges with and without element merging are compared up to this time [s]
(the wet shell reaches the 0.1 m gauge at ≈ 0.5 ms): without merging the full
run costs millions of steps."""


# ---------------------------------------------------------------------------
# configuration
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class OptionSet:
    """One set of solver options; ``None`` keeps the scene's default.

    name : short label (the ``option`` coordinate)
    description : what it changes
    cfl : CFL number; implicit_bagnold : slug velocity update
    merge_dt : merge floor [s] of the charges (None: ``PAPER_MERGE_DT``, the floor at the paper mesh)
    merge_rule : "scaled" divides merge_dt by the level scale, so that the floor
        keeps its ratio to the elements' stable step as the mesh is refined (a
        consistent refinement); "fixed" keeps it at every level (what raising
        only the element counts gives)
    viscosity : (linear, quadratic) artificial-viscosity coefficients (charges: gas and
        sand; Sod/Noh: the gas)
    max_scale : the finest level scale run with this option (None: all levels)
    """

    name: str
    description: str
    cfl: float | None = None
    implicit_bagnold: bool | None = None
    merge_dt: float | None = None
    merge_rule: str = "scaled"
    viscosity: tuple | None = None
    max_scale: float | None = None

    def settings(self, base):
        """``base`` (the scene's default :class:`SolverSettings`) with this option's CFL and Bagnold changes."""
        changes = {}
        if self.cfl is not None:
            changes["cfl"] = self.cfl
        if self.implicit_bagnold is not None:
            changes["implicit_bagnold"] = self.implicit_bagnold
        return base.replace(**changes)

    def charge_merge_dt(self, scale, default_merge_dt):
        """The merge floor [s] of a charge run at level ``scale``."""
        value = default_merge_dt if self.merge_dt is None else self.merge_dt
        return value / scale if self.merge_rule == "scaled" else value


@dataclass(frozen=True)
class Family:
    """A scene and its parameters, run on a ladder of ``scales`` × the paper's elements.

    kind : "slug", "charge" or "gas"; params : scene keyword arguments (slug:
    rho_init, e, v0; charge: shell; gas: problem = "sod" | "noh");
    scales : element-count factors of the levels (doubling); default_scale : the
    paper-mesh level (scale 1); options : the option sets (the first is the
    library's solver settings);
    analytic : compare with Appendix C (the loose slug, where its shock model holds).
    """

    name: str
    kind: str
    params: dict
    scales: tuple
    options: tuple
    default_scale: float = 1.0
    description: str = ""
    analytic: bool = False

    @property
    def default_option(self):
        return self.options[0]

    def levels(self, option):
        """Level indices run with ``option`` (coarsest first)."""
        return [k for k, s in enumerate(self.scales) if option.max_scale is None or s <= option.max_scale * (1 + 1e-9)]


def study_families(quick=False):
    """The families of the study and their option sets.

    Full study (``quick=False``), chosen to fit ≈ 15 min on a 2-core machine:

    * slugs: 30 → 960 elements (scales 1/4 … 8 of the paper's 120), options
      default (the library's CFL 0.25, implicit Bagnold), CFL 0.5, CFL 0.9 and
      the explicit Bagnold update.  The explicit update costs O(n²) steps in the loose slug
      (480 elements: ≈ 1.4 million steps, ≈ 30 s a run), so there it stops at
      240 elements.
    * charges: scales 1/4 … 4 of the paper's mesh (gas 25 → 400; sand 100 → 1600;
      bare air ≈ 414 → 6628, i.e. 4 mm → 0.25 mm spacing).  The default option
      is the library's settings (CFL 0.5, viscosity (0.2, 2.0)) with the merge
      floor 2e-8 s at scale 1 scaled as 1/scale (8e-8 … 5e-9 s): a fixed
      floor stops being a refinement once CFL × the elements' stable step falls
      below it (wet sand at scale 4: 1.6e-8 s < 2e-8 s, so every sand element is
      merged at once), and the ladder would converge to a merge-limited answer.
      ``merge_fixed`` is that fixed floor at every level (what raising only the
      element counts gives).  Further options: CFL 0.25, CFL 0.9, viscosity
      (0.1, 1.0) (to scale 2), and fixed floors merge_dt 5e-9, 1e-8 (to scale 1;
      steps grow as 1/merge_dt: ≈ 0.45 million at 5e-9 s, ≈ 15 s a run) and 5e-8 s
      (to scale 2), wet/dry only.
    * Sod and Noh: 50 → 1600 elements (scales 1/4 … 8 of the default 200),
      options default, CFL 0.25, CFL 0.9, viscosity (0.1, 1.0).

    Quick mode (CI): three levels per family (the minimum for a Richardson
    estimate), the finest being the paper's mesh, and two or three option
    sets per family.
    """
    from ...scenes.charge import CHARGE_GAS_VISCOSITY
    from ...scenes.slug import PAPER_N_ELEMENTS

    gas_visc = CHARGE_GAS_VISCOSITY
    low_visc = (0.5 * gas_visc.linear, 0.5 * gas_visc.quadratic)
    default_desc = "library defaults"
    if quick:
        slug_scales = (0.25, 0.5, 1.0)
        charge_scales = (0.25, 0.5, 1.0)
        gas_scales = (0.25, 0.5, 1.0)
        slug_opts = (OptionSet("default", "library defaults (CFL 0.25)"), OptionSet("cfl_0.9", "CFL 0.9", cfl=0.9),
                     OptionSet("explicit_bagnold", "explicit Bagnold update", implicit_bagnold=False))
        sand_opts = (OptionSet("default", "charges: merge_dt scaled 1/scale (the library value at scale 1)"),
                     OptionSet("merge_5e-8", "fixed merge_dt 5e-8 s", merge_dt=5e-8, merge_rule="fixed"))
        bare_opts = (OptionSet("default", default_desc), OptionSet("cfl_0.9", "CFL 0.9", cfl=0.9))
        gas_opts = (OptionSet("default", default_desc), OptionSet("cfl_0.9", "CFL 0.9", cfl=0.9))
        loose_opts = slug_opts
    else:
        slug_scales = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
        charge_scales = (0.25, 0.5, 1.0, 2.0, 4.0)
        gas_scales = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
        common = lambda top: (OptionSet("cfl_0.25", "CFL 0.25", cfl=0.25, max_scale=top),
                              OptionSet("cfl_0.9", "CFL 0.9", cfl=0.9, max_scale=top))
        explicit = "explicit Bagnold update (loose slug: O(n^2) steps, to 240 elements)"
        slug_opts = (OptionSet("default", "library defaults (CFL 0.25)"),
                     OptionSet("cfl_0.5", "CFL 0.5 (the paper-mesh setting)", cfl=0.5),
                     OptionSet("cfl_0.9", "CFL 0.9", cfl=0.9),
                     OptionSet("explicit_bagnold", explicit, implicit_bagnold=False))
        loose_opts = slug_opts[:-1] + (OptionSet("explicit_bagnold", explicit, implicit_bagnold=False, max_scale=2.0),)
        visc = OptionSet("viscosity_low", f"artificial viscosity ({low_visc[0]:g}, {low_visc[1]:g})",
                         viscosity=low_visc, max_scale=2.0)
        charge_default = OptionSet("default", "charges: merge_dt scaled 1/scale (the library value at scale 1)")
        fixed = OptionSet("merge_fixed", "library merge_dt 2e-8 s at every level", merge_rule="fixed")
        bare_opts = (charge_default, fixed) + common(2.0) + (visc,)
        sand_opts = bare_opts + (
            OptionSet("merge_5e-9", "fixed merge_dt 5e-9 s", merge_dt=5e-9, merge_rule="fixed", max_scale=1.0),
            OptionSet("merge_1e-8", "fixed merge_dt 1e-8 s", merge_dt=1e-8, merge_rule="fixed", max_scale=1.0),
            OptionSet("merge_5e-8", "fixed merge_dt 5e-8 s", merge_dt=5e-8, merge_rule="fixed", max_scale=2.0),
        )
        gas_opts = (OptionSet("default", default_desc),) + common(None) + (
            OptionSet("viscosity_low", f"artificial viscosity ({low_visc[0]:g}, {low_visc[1]:g})", viscosity=low_visc),)
    n_slug = PAPER_N_ELEMENTS
    return (
        Family("loose_slug", "slug", dict(rho_init=0.1, e=0.9, v0=500.0), slug_scales, loose_opts,
               description=f"slug rho_init=0.1, e=0.9, v0=500 m/s (scale 1: {n_slug} elements)", analytic=True),
        Family("dense_slug", "slug", dict(rho_init=0.6, e=0.01, v0=500.0), slug_scales, slug_opts,
               description=f"slug rho_init=0.6, e=0.01, v0=500 m/s (scale 1: {n_slug} elements)"),
        Family("dry", "charge", dict(shell="dry"), charge_scales, sand_opts, description="dry sand shell"),
        Family("wet", "charge", dict(shell="wet"), charge_scales, sand_opts, description="wet sand shell"),
        Family("bare", "charge", dict(shell="bare"), charge_scales, bare_opts, description="bare charge in air"),
        Family("sod", "gas", dict(problem="sod"), gas_scales, gas_opts, description="Sod shock tube, t = 0.2"),
        Family("noh", "gas", dict(problem="noh"), gas_scales, gas_opts, description="spherical Noh, t = 0.6"),
    )


def family_quantities(family):
    """The (qoi, standoff) pairs of a family; standoff is NaN for scalar QoIs."""
    if family.kind == "slug":
        return [(q, math.nan) for q in SLUG_QOIS]
    if family.kind == "gas":
        return [(q, math.nan) for q in GAS_QOIS]
    qois = BARE_QOIS if family.params["shell"] == "bare" else CHARGE_QOIS
    return [(q, s) for q in qois for s in STANDOFFS]


def quantity_label(qoi, standoff):
    """``"I_s@0.1m"`` for a per-gauge QoI, the QoI name for a scalar."""
    return qoi if not np.isfinite(standoff) else f"{qoi}@{standoff:g}m"


# ---------------------------------------------------------------------------
# Richardson extrapolation and orders
# ---------------------------------------------------------------------------


def observed_order(q_coarse, q_mid, q_fine, ratio=2.0):
    """Observed order p = log_r((q_4h - q_2h)/(q_2h - q_h)) from three levels refined by ``ratio``.

    Returns NaN when a value is not finite, a difference is zero, the two
    differences change sign (non-monotone) or the finer difference is not
    smaller (not converging).
    """
    q = np.asarray([q_coarse, q_mid, q_fine], dtype=float)
    if not np.all(np.isfinite(q)):
        return math.nan
    d_coarse, d_fine = q[1] - q[0], q[2] - q[1]
    if d_coarse == 0.0 or d_fine == 0.0 or np.sign(d_coarse) != np.sign(d_fine) or abs(d_fine) >= abs(d_coarse):
        return math.nan
    return math.log(d_coarse / d_fine) / math.log(ratio)


def richardson(q_coarse, q_mid, q_fine, ratio=2.0, min_order=MIN_ORDER):
    """Richardson estimate of the converged value from three levels.

    q* = q_h + (q_h - q_2h)/(r^p - 1) with the observed order p of
    :func:`observed_order`.  Returns ``(q_star, p, status)``: where p is NaN
    (non-monotone or zero differences) or below ``min_order`` the finest value
    is returned instead, with status :data:`STATUS_NON_MONOTONE` or
    :data:`STATUS_LOW_ORDER` (p is still returned in the latter case).
    """
    p = observed_order(q_coarse, q_mid, q_fine, ratio)
    if not np.isfinite(p):
        return float(q_fine), math.nan, STATUS_NON_MONOTONE
    if p < min_order:
        return float(q_fine), p, STATUS_LOW_ORDER
    return float(q_fine + (q_fine - q_mid) / (ratio**p - 1.0)), p, STATUS_EXTRAPOLATED


def fitted_order(n_elements, errors):
    """Least-squares order p of ``error ∝ n^-p`` (the negative log-log slope); NaN with < 2 usable points."""
    return -fitted_exponent(n_elements, errors)


def fitted_exponent(x, y):
    """Least-squares exponent b of ``y ∝ x^b``; NaN with < 2 usable points."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if np.count_nonzero(ok) < 2:
        return math.nan
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def relative_change(value, reference):
    """|value - reference| / |reference|; NaN where the reference is zero or not finite."""
    value = np.asarray(value, dtype=float)
    reference = np.asarray(reference, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.abs(value - reference) / np.abs(reference)
    return np.where(np.isfinite(reference) & (reference != 0.0), out, np.nan)


# ---------------------------------------------------------------------------
# running one case
# ---------------------------------------------------------------------------


def slug_pulse_time_scale(sand, mass_per_area, v0):
    """The larger of the slug's two pulse time scales [s], Eq. C.4 (loose sand) and an elastic round trip 2L/c.

    The same scales as ``run_slug`` sizes its output window with (three times the larger).
    """
    length = mass_per_area / sand.smeared_density
    c_elastic = math.sqrt(sand.kappa / (sand.rho_crit * sand.rho_solid + (1 - sand.rho_crit) * sand.pore_fluid_density))
    t_c4 = mass_per_area * (1.0 - sand.rho_init / sand.rho_crit) / (v0 * sand.smeared_density)
    return max(t_c4, 2.0 * length / c_elastic)


def gas_density_error(problem, x, rho, t_end):
    """Relative L1 density error of a Sod or Noh result against the exact solution.

    Sod: ∫|ρ - ρ_exact| dx / ∫ρ_exact dx.  Noh (spherical): the same with
    weight r² (mass per steradian), over the whole mesh, wall-heating zone at
    the origin included (as in ``tests/test_gas_dynamics.py``).  Element
    widths are estimated from the centres (``np.gradient``).
    """
    from ...reference import noh_exact, sod_exact

    width = np.gradient(x)
    if problem == "sod":
        exact = sod_exact(x, t_end).density
        weight = width
    else:
        exact = noh_exact(x, t_end).density
        weight = width * x**2
    return float(np.sum(np.abs(rho - exact) * weight) / np.sum(exact * weight))


class BaseSizes:
    """Element counts of each family at ladder scale 1: the paper's meshes (scene constants).

    The ladder is anchored there, not at the library defaults, so that the
    defaults can be chosen from it without moving it.
    """

    def __init__(self):
        from ...scenes import charge, slug

        self.slug = slug.PAPER_N_ELEMENTS
        self.gas = charge.PAPER_N_ELEMENTS_GAS
        self.sand = charge.PAPER_N_ELEMENTS_SAND
        self.sod = GAS_N_ELEMENTS
        self.noh = GAS_N_ELEMENTS

    def air(self, standoffs=STANDOFFS):
        """Air elements of the bare charge at the paper spacing (``PAPER_AIR_SPACING``, 1 mm) for ``standoffs``."""
        from ...scenes import charge

        return charge.air_element_count(charge.PAPER_AIR_SPACING, standoffs)

    def air_geometry(self, standoffs=STANDOFFS):
        """r_charge, r_outer of the bare air mesh and the shell thickness [m], as ``run_charge`` builds them."""
        from ... import TNT_SECTION5
        from ...scenes import charge

        r_charge = charge.charge_radius(charge.CHARGE_MASS, TNT_SECTION5.density)
        thickness = charge.SHELL_THICKNESS
        return dict(r_charge=r_charge, r_outer=charge.air_outer_radius(r_charge + thickness + max(standoffs)),
                    shell_thickness=thickness)


def _scaled(n, scale):
    return max(2, int(round(n * scale)))


def case_kwargs(family, option, scale, sizes):
    """Keyword arguments of the scene call for ``family`` at level ``scale`` with ``option``."""
    from ...scenes.charge import CHARGE_GAS_VISCOSITY, CHARGE_SAND_VISCOSITY, PAPER_MERGE_DT
    from ...scenes.slug import DEFAULT_CFL

    if family.kind == "slug":
        kw = dict(family.params, n_elements=_scaled(sizes.slug, scale), record_profiles=False,
                  settings=option.settings(SolverSettings(cfl=DEFAULT_CFL)))
        return kw
    if family.kind == "charge":
        kw = dict(family.params, standoffs=STANDOFFS, n_elements_gas=_scaled(sizes.gas, scale), n_snapshots=0,
                  settings=option.settings(SolverSettings(merge_dt=option.charge_merge_dt(scale / family.default_scale,
                                                                                           PAPER_MERGE_DT))))
        if family.params["shell"] == "bare":
            kw["n_elements_air"] = _scaled(sizes.air(), scale)
        else:
            kw["n_elements_sand"] = _scaled(sizes.sand, scale)
        if option.viscosity is not None:
            kw["gas_viscosity"] = ArtificialViscosity(*option.viscosity)
            kw["sand_viscosity"] = ArtificialViscosity(*option.viscosity)
        else:
            kw["gas_viscosity"] = CHARGE_GAS_VISCOSITY
            kw["sand_viscosity"] = CHARGE_SAND_VISCOSITY
        return kw
    base = sizes.sod if family.params["problem"] == "sod" else sizes.noh
    kw = dict(n_elements=_scaled(base, scale), settings=option.settings(SolverSettings()))
    if option.viscosity is not None:
        kw["viscosity"] = ArtificialViscosity(*option.viscosity)
    return kw


def cfl_step_estimate(family, kwargs, t_end, sizes):
    """Steps a run would take at CFL × the stable step of the stiffest state it must pass through.

    ``t_end / (cfl · min Δx/c)`` with (Δx, c):

    * slug: consolidated sand, Δx = (L/n) ρ̄_init/ρ̄_crit, c = √(κ/ρ_consolidated);
    * charges: the initial mesh, TNT at c = √(γ(γ-1)E), sand consolidated at
      c = √(κ/ρ_smeared) (ρ̄_init = ρ̄_crit), ambient air;
    * Sod: the exact solution at t_end (thinnest-and-fastest Lagrangian element);
    * Noh: the post-shock state, whose elements are 1/4 of their initial width
      (r0 = 4 r behind the shock) with c = √(γ(γ-1)u0²/2).

    The ratio of the actual step count to this estimate shows what the step
    growth limit, the viscous and volume limits, and thinning elements cost.
    """
    from ... import AIR_SECTION5, DRY_SAND_SECTION5, SAND_SECTION4, TNT_SECTION5, WET_SAND_SECTION5
    from ...scenes.charge import charge_radius, CHARGE_MASS, SHELL_THICKNESS
    from ...scenes.slug import DEFAULT_MASS_PER_AREA

    cfl = kwargs["settings"].cfl
    if family.kind == "slug":
        sand = SAND_SECTION4.replace(rho_init=family.params["rho_init"], e=family.params["e"])
        length = DEFAULT_MASS_PER_AREA / sand.smeared_density
        rho_c = sand.rho_crit * sand.rho_solid + (1 - sand.rho_crit) * sand.pore_fluid_density
        dx = length / kwargs["n_elements"] * sand.rho_init / sand.rho_crit
        dt = dx / math.sqrt(sand.kappa / rho_c)
    elif family.kind == "charge":
        tnt = TNT_SECTION5
        r_c = charge_radius(CHARGE_MASS, tnt.density)
        dts = [r_c / kwargs["n_elements_gas"] / math.sqrt(tnt.gamma * (tnt.gamma - 1) * tnt.specific_energy)]
        if family.params["shell"] == "bare":
            geo = sizes.air_geometry()
            air = AIR_SECTION5
            dts.append((geo["r_outer"] - r_c) / kwargs["n_elements_air"]
                       / math.sqrt(air.gamma * (air.gamma - 1) * air.specific_energy))
        else:
            sand = DRY_SAND_SECTION5 if family.params["shell"] == "dry" else WET_SAND_SECTION5
            dts.append(SHELL_THICKNESS / kwargs["n_elements_sand"] / math.sqrt(sand.kappa / sand.smeared_density))
        dt = min(dts)
    elif family.params["problem"] == "sod":
        from ...reference import sod_exact

        n = kwargs["n_elements"]
        x = np.linspace(0.0, 1.0, 20001)
        sol = sod_exact(x, t_end)
        gamma = 1.4
        contact = 0.5 + sol.star_velocity * t_end
        rho0 = np.where(x < contact, 1.0, 0.125)
        c = np.sqrt(gamma * sol.pressure / sol.density)
        dt = float(np.min((rho0 / sol.density) * (0.5 / (n // 2)) / c))
    else:
        gamma = 5.0 / 3.0
        dt = 0.25 * (1.0 / kwargs["n_elements"]) / math.sqrt(gamma * (gamma - 1) * 0.5)
    return t_end / (cfl * dt)


def run_case(family, option, scale, sizes):
    """Run one case once; returns QoI values, steps, times and element count."""
    from ... import run_charge, run_slug
    from ...scenes.gas_verification import run_noh, run_sod

    kwargs = case_kwargs(family, option, scale, sizes)
    quantities = family_quantities(family)
    start = time.perf_counter()
    if family.kind == "slug":
        ds = run_slug(**kwargs)
        wall = time.perf_counter() - start
        values = [float(ds[q]) for q, _ in quantities]
        attrs = ds.attrs
        out = dict(n_steps=int(attrs["n_steps"]), solver_time=float(attrs["wall_time_s"]), t_end=float(attrs["t_end"]),
                   n_elements=int(kwargs["n_elements"]), n_merges=0,
                   analytic=dict(p_plateau=float(ds["p_analytic"]), t_pulse=float(ds["t_pulse_analytic"]))
                   if family.analytic else {})
    elif family.kind == "charge":
        ds = run_charge(**kwargs)
        wall = time.perf_counter() - start
        values = [float(ds[q].sel(standoff=s)) for q, s in quantities]
        attrs = ds.attrs
        out = dict(n_steps=int(attrs["n_steps"]), solver_time=float(attrs["wall_time_s"]), t_end=float(attrs["t_end"]),
                   n_elements=int(attrs["n_elements"]), n_merges=int(attrs["n_merges"]), analytic={})
    else:
        problem = family.params["problem"]
        runner = run_sod if problem == "sod" else run_noh
        t_end = GAS_T_END[problem]
        x, rho, _, stats = runner(**kwargs, t_end=t_end)
        wall = time.perf_counter() - start
        values = [gas_density_error(problem, x, rho, t_end)]
        out = dict(n_steps=int(stats["n_steps"]), solver_time=float(stats["wall_time_s"]), t_end=float(stats["time"]),
                   n_elements=int(kwargs["n_elements"]), n_merges=int(stats["n_merges"]), analytic={})
    out.update(values=np.asarray(values, dtype=float), wall_time=wall, merge_dt=float(kwargs["settings"].merge_dt),
               cfl=float(kwargs["settings"].cfl),
               n_steps_estimate=cfl_step_estimate(family, kwargs, out["t_end"], sizes))
    return out


def timed_case(family, option, scale, sizes, repeats):
    """Run a case ``repeats`` times: QoIs of the first run, median and all wall times, determinism flag."""
    runs = [run_case(family, option, scale, sizes) for _ in range(max(1, repeats))]
    first = runs[0]
    same = all(np.array_equal(r["values"], first["values"], equal_nan=True) and r["n_steps"] == first["n_steps"]
               for r in runs[1:])
    first = dict(first)
    first["wall_times"] = [r["wall_time"] for r in runs]
    first["wall_time"] = statistics.median(first["wall_times"])
    first["solver_time"] = statistics.median(r["solver_time"] for r in runs)
    first["deterministic"] = bool(same)
    return first


def warm_up(kind, sizes):
    """First call of a scene kind in this process: numba compilation or cache load, timed.

    A tiny case (the solve itself takes milliseconds), so the time is the JIT.
    """
    from ... import run_charge, run_slug
    from ...scenes.gas_verification import run_sod

    start = time.perf_counter()
    if kind == "slug":
        run_slug(0.1, 0.9, 500.0, n_elements=8, record_profiles=False)
    elif kind == "charge":
        sizes.air()  # reads the bare mesh (no solve)
        run_charge("wet", n_elements_gas=4, n_elements_sand=8, n_snapshots=0, stop="time", t_end=1e-6)
    else:
        run_sod(8)
    return time.perf_counter() - start


# ---------------------------------------------------------------------------
# ladders
# ---------------------------------------------------------------------------


def run_ladders(families, repeats=3, log=None, sizes=None):
    """Run every (family, option, level); returns the raw results and JIT times.

    ``{"results": {(family, option, level): case}, "jit": {family: seconds}}``.
    """
    sizes = sizes or BaseSizes()
    results, jit, warmed = {}, {}, set()
    for fam in families:
        if fam.kind not in warmed:
            jit[fam.name] = warm_up(fam.kind, sizes)
            warmed.add(fam.kind)
            _log(log, f"[{fam.name}] first {fam.kind} call (JIT/cache load): {jit[fam.name]:.2f} s")
        else:
            jit[fam.name] = 0.0
        for opt in fam.options:
            for k in fam.levels(opt):
                case = timed_case(fam, opt, fam.scales[k], sizes, repeats)
                results[(fam.name, opt.name, k)] = case
                _log(log, f"[{fam.name}] {opt.name:16s} level {k} n={case['n_elements']:5d}: "
                          f"{case['wall_time']:8.3f} s, {case['n_steps']:8d} steps"
                          + ("" if case["deterministic"] else "  (QoIs differ between repeats!)"))
    return dict(results=results, jit=jit, sizes=sizes)


def _log(log, text):
    if log is not None:
        log(text)


def _union(seq_of_seqs):
    out = []
    for seq in seq_of_seqs:
        for item in seq:
            if item not in out:
                out.append(item)
    return out


def ladder_dataset(families, raw, tolerance=DEFAULT_TOLERANCE, repeats=3):
    """Assemble the ladder results into an ``xarray.Dataset`` with references, errors and orders."""
    results = raw["results"]
    fam_names = [f.name for f in families]
    options = _union([[o.name for o in f.options] for f in families])
    opt_desc = {}
    for f in families:
        for o in f.options:
            known = opt_desc.setdefault(o.name, o.description)
            if o.description not in known.split(" / "):
                opt_desc[o.name] = known + " / " + o.description
    n_levels = max(len(f.scales) for f in families)
    quantities = _union([family_quantities(f) for f in families])
    labels = [quantity_label(q, s) for q, s in quantities]
    qidx = {lab: i for i, lab in enumerate(labels)}
    n_rep = max(1, repeats)
    F, O, L, Q = len(fam_names), len(options), n_levels, len(labels)

    def nan(*shape):
        return np.full(shape, np.nan)

    value, rel_err, rel_err_an = nan(F, O, L, Q), nan(F, O, L, Q), nan(F, O, L, Q)
    wall, solver, steps, steps_est, n_el, merges = nan(F, O, L), nan(F, O, L), nan(F, O, L), nan(F, O, L), nan(F, O, L), nan(F, O, L)
    wall_rep = nan(F, O, L, n_rep)
    determ = np.full((F, O, L), -1, dtype=np.int64)
    scale = nan(F, L)
    ref, ref_fin, ref_an = nan(F, Q), nan(F, Q), nan(F, Q)
    ref_status = np.full((F, Q), -1, dtype=np.int64)
    trusted = np.zeros((F, Q), dtype=np.int64)
    trust_code = np.full((F, Q), -1, dtype=np.int64)
    merge_dt, cfl = nan(F, O, L), nan(F, O, L)
    fin_change = nan(F, Q)
    order, order_fit, rich = nan(F, O, Q), nan(F, O, Q), nan(F, O, Q)
    cost_exp, steps_exp = nan(F, O), nan(F, O)
    max_err = nan(F, O, L)
    default_level = np.zeros(F, dtype=np.int64)
    jit = np.array([raw["jit"].get(f, np.nan) for f in fam_names])

    for i, fam in enumerate(families):
        scale[i, : len(fam.scales)] = fam.scales
        default_level[i] = int(np.argmin(np.abs(np.log(np.asarray(fam.scales) / fam.default_scale))))
        cols = [qidx[quantity_label(q, s)] for q, s in family_quantities(fam)]
        for j, opt_name in enumerate(options):
            for k in range(n_levels):
                case = results.get((fam.name, opt_name, k))
                if case is None:
                    continue
                value[i, j, k, cols] = case["values"]
                wall[i, j, k] = case["wall_time"]
                wall_rep[i, j, k, : len(case["wall_times"])] = case["wall_times"][:n_rep]
                solver[i, j, k] = case["solver_time"]
                steps[i, j, k] = case["n_steps"]
                steps_est[i, j, k] = case["n_steps_estimate"]
                n_el[i, j, k] = case["n_elements"]
                merges[i, j, k] = case["n_merges"]
                merge_dt[i, j, k] = case.get("merge_dt", np.nan)
                cfl[i, j, k] = case.get("cfl", np.nan)
                determ[i, j, k] = int(case["deterministic"])
                for name, a in case["analytic"].items():
                    ref_an[i, qidx[name]] = a
        # reference from the default option's three finest levels
        j0 = options.index(fam.default_option.name)
        ks = [k for k in fam.levels(fam.default_option)]
        exact = fam.kind == "gas"
        for c in cols:
            series = value[i, j0, ks, c]
            if exact:
                ref[i, c], ref_status[i, c], ref_fin[i, c], ref_an[i, c] = 0.0, STATUS_EXACT, 0.0, 0.0
                trust_code[i, c] = TRUST_OK
                continue
            q_star, _, status = richardson(*series[-3:])
            ref[i, c], ref_status[i, c], ref_fin[i, c] = q_star, status, series[-1]
            fin_change[i, c] = 0.0 if series[-1] == series[-2] else float(relative_change(series[-1], series[-2]))
            if status == STATUS_EXTRAPOLATED:
                resolved = float(relative_change(series[-1], q_star)) <= tolerance
                trust_code[i, c] = TRUST_OK if resolved else TRUST_LARGE_CORRECTION
            else:
                resolved = np.isfinite(fin_change[i, c]) and fin_change[i, c] <= tolerance
                trust_code[i, c] = TRUST_OK if resolved else TRUST_UNRESOLVED
        # gauge noise: per-gauge QoIs far below the same QoI elsewhere
        if not exact:
            quantities_f = family_quantities(fam)
            for qname in {q for q, s in quantities_f if np.isfinite(s)}:
                qc = [qidx[quantity_label(q, s)] for q, s in quantities_f if q == qname]
                scale_q = np.nanmax(np.abs(ref[i, qc]))
                for c in qc:
                    if np.abs(ref[i, c]) < NOISE_FRACTION * scale_q:
                        trust_code[i, c] = TRUST_NOISE
        trusted[i, cols] = (trust_code[i, cols] == TRUST_OK).astype(np.int64)
        # errors, orders and cost exponents per option
        for j, opt_name in enumerate(options):
            opt = next((o for o in fam.options if o.name == opt_name), None)
            if opt is None:
                continue
            ks = fam.levels(opt)
            for c in cols:
                if exact:
                    rel_err[i, j, ks, c] = value[i, j, ks, c]
                    rel_err_an[i, j, ks, c] = value[i, j, ks, c]
                    e = value[i, j, ks, c]
                    order[i, j, c] = math.log2(e[-2] / e[-1]) if len(ks) >= 2 and e[-1] > 0 and e[-2] > 0 else math.nan
                    order_fit[i, j, c] = fitted_order(n_el[i, j, ks], e)
                    rich[i, j, c] = 0.0
                    continue
                rel_err[i, j, ks, c] = relative_change(value[i, j, ks, c], ref[i, c])
                if np.isfinite(ref_an[i, c]):
                    rel_err_an[i, j, ks, c] = relative_change(value[i, j, ks, c], ref_an[i, c])
                if len(ks) >= 3:
                    q_star, p, _ = richardson(*value[i, j, ks[-3:], c])
                    order[i, j, c], rich[i, j, c] = p, q_star
                # fitted order of the error against the family reference; the finest default level
                # is (part of) the reference, so it is left out of the fit
                fit_ks = ks[:-1] if opt_name == fam.default_option.name else ks
                order_fit[i, j, c] = fitted_order(n_el[i, j, fit_ks], rel_err[i, j, fit_ks, c])
            top = ks[-3:]
            cost_exp[i, j] = fitted_exponent(n_el[i, j, top], wall[i, j, top])
            steps_exp[i, j] = fitted_exponent(n_el[i, j, top], steps[i, j, top])
            tcols = [c for c in cols if trusted[i, c]]
            if tcols:
                with np.errstate(all="ignore"):
                    max_err[i, j, ks] = np.nanmax(rel_err[i, j][np.ix_(ks, tcols)], axis=1)

    qoi = [q for q, _ in quantities]
    stand = [s for _, s in quantities]
    units = [QOI_UNITS[q] for q in qoi]
    D4, D3, DFQ, DFOQ = ("family", "option", "level", "quantity"), ("family", "option", "level"), ("family", "quantity"), ("family", "option", "quantity")

    def var(data, dims, units, long_name, **extra):
        return xr.DataArray(data, dims=dims, attrs=dict(units=units, long_name=long_name, **extra))

    ds = xr.Dataset(
        data_vars=dict(
            value=var(value, D4, "see quantity_units", "value of the quantity of interest (units per quantity: quantity_units)"),
            rel_error=var(rel_err, D4, "1", "relative error |q - q_ref| / |q_ref| against the family reference "
                          "(Richardson estimate of the default ladder; exact solution for sod/noh)"),
            rel_error_analytic=var(rel_err_an, D4, "1", "relative error against the analytic reference (Appendix C for "
                                   "the loose slug's p_plateau, t_pulse; exact solution for sod/noh)"),
            max_rel_error=var(max_err, D3, "1", "largest rel_error over the family's trusted quantities"),
            wall_time=var(wall, D3, "s", "median warm wall time of the whole scene call (set-up, solver, post-processing)"),
            wall_time_repeats=var(wall_rep, D3 + ("repeat",), "s", "warm wall time of each repeat"),
            solver_time=var(solver, D3, "s", "median time in the numba kernel (scene attribute wall_time_s)"),
            n_steps=var(steps, D3, "1", "time steps taken"),
            n_steps_cfl_estimate=var(steps_est, D3, "1", "steps at CFL x the stable step of the stiffest state "
                                     "(see workprecision.cfl_step_estimate)"),
            n_elements=var(n_el, D3, "1", "elements in the mesh at the start (all bodies)"),
            n_merges=var(merges, D3, "1", "element merges during the run"),
            deterministic=var(determ, D3, "1", "1: all repeats gave identical QoIs and step counts; -1: not run"),
            level_scale=var(scale, ("family", "level"), "1", "element-count factor of the level relative to the library default"),
            reference=var(ref, DFQ, "see quantity_units", "reference value: Richardson estimate from the 3 finest default "
                          "levels (finest where not extrapolated; 0 error for sod/noh)"),
            reference_finest=var(ref_fin, DFQ, "see quantity_units", "value at the finest level of the default option"),
            reference_analytic=var(ref_an, DFQ, "see quantity_units", "analytic reference where one exists"),
            reference_status=var(ref_status, DFQ, "1", "how the reference was obtained: "
                                 + "; ".join(f"{k} {v}" for k, v in STATUS_NAMES.items())),
            finest_change=var(fin_change, DFQ, "1", "relative change between the two finest default levels"),
            trusted=var(trusted, DFQ, "1", f"1: the reference is good to the tolerance {tolerance:g} (see trust_code); "
                        "0: excluded from choose_defaults"),
            trust_code=var(trust_code, DFQ, "1", "why a quantity is (not) trusted: "
                           + "; ".join(f"{k} {v}" for k, v in TRUST_NAMES.items())),
            merge_dt=var(merge_dt, D3, "s", "merge floor of the run (0: never merge)"),
            cfl=var(cfl, D3, "1", "CFL number of the run"),
            observed_order=var(order, DFOQ, "1", "observed order from the 3 finest levels of the option, "
                               "log2((q_4h-q_2h)/(q_2h-q_h)) (sod/noh: log2(e_2h/e_h)); NaN: non-monotone or zero differences"),
            fitted_order=var(order_fit, DFOQ, "1", "least-squares order of rel_error vs n_elements (error ~ n^-p)"),
            richardson_estimate=var(rich, DFOQ, "see quantity_units", "Richardson estimate from the option's own 3 finest levels"),
            cost_exponent=var(cost_exp, ("family", "option"), "1", "fitted b of wall_time ~ n_elements^b over the 3 finest levels"),
            steps_exponent=var(steps_exp, ("family", "option"), "1", "fitted b of n_steps ~ n_elements^b over the 3 finest levels"),
            jit_time=var(jit, ("family",), "s", "time of the first call of this scene kind in the process (numba "
                         "compilation or cache load; 0: already compiled by an earlier family)"),
            default_level=var(default_level, ("family",), "1", "level index of the library-default element count"),
        ),
        coords=dict(
            family=xr.DataArray(fam_names, dims="family", attrs=dict(long_name="scene family")),
            family_description=xr.DataArray([f.description for f in families], dims="family", attrs=dict(long_name="family parameters")),
            option=xr.DataArray(options, dims="option", attrs=dict(long_name="option set (solver settings)")),
            option_description=xr.DataArray([opt_desc[o] for o in options], dims="option", attrs=dict(long_name="what the option set changes")),
            level=xr.DataArray(np.arange(n_levels), dims="level", attrs=dict(long_name="refinement level (elements double per level)")),
            quantity=xr.DataArray(labels, dims="quantity", attrs=dict(long_name="quantity of interest (and stand-off)")),
            qoi=xr.DataArray(qoi, dims="quantity", attrs=dict(long_name="quantity of interest")),
            standoff=xr.DataArray(np.asarray(stand, dtype=float), dims="quantity", attrs=dict(units="m", long_name="gauge stand-off (NaN: scalar QoI)")),
            quantity_units=xr.DataArray(units, dims="quantity", attrs=dict(long_name="units of the quantity")),
            repeat=xr.DataArray(np.arange(n_rep), dims="repeat", attrs=dict(long_name="timing repeat")),
        ),
    )
    ds.attrs.update(tolerance=float(tolerance), repeats=int(repeats), min_order=MIN_ORDER, noise_fraction=NOISE_FRACTION)
    return ds


# ---------------------------------------------------------------------------
# defaults from the study
# ---------------------------------------------------------------------------


def _within_here_and_finer(err, wall, limit):
    """(option, level) mask: error within ``limit`` there and at every finer level run with that option."""
    ran = np.isfinite(err) & np.isfinite(wall)
    within = ran & (err <= limit)
    return within & np.flip(np.cumprod(np.flip(within | ~ran, axis=1), axis=1), axis=1).astype(bool)


class _Case(NamedTuple):
    """One case the defaults are chosen among: a ladder (option, level) or a candidate (level -1)."""

    name: str
    level: int
    n_elements: float
    cfl: float
    merge_dt: float
    wall_time: float
    error: float
    qualifies: bool


def _cheapest(cases):
    """The choice among ``cases`` (:class:`_Case`) and whether one qualified.

    The cheapest qualifying case, except that qualifying cases within
    :data:`TIME_TIE` of its time are tied and the most accurate of them wins;
    with none qualifying, the most accurate case.
    """
    good = [c for c in cases if c.qualifies]
    if not good:
        return min(cases, key=lambda c: c.error), 0
    t_min = min(c.wall_time for c in good)
    return min((c for c in good if c.wall_time <= TIME_TIE * t_min), key=lambda c: c.error), 1


def choose_slug_defaults(ds, tolerance=None, families=("loose_slug", "dense_slug")):
    """One setting for the slug scene: the cheapest ladder case that meets the tolerance for every slug family.

    ``run_slug`` has one default mesh and CFL for every (ρ̄_init, e, v0), so
    the loose and the dense slug are chosen jointly: a ladder (option, level)
    qualifies when every family's trusted errors are within the selection
    limit there and at every finer level; its cost is the sum of the
    families' wall times.  Returns a dataset of scalars ``slug_chosen_*`` and
    ``slug_library_default_is_chosen`` (whether the choice is the library's
    ``DEFAULT_N_ELEMENTS`` at ``DEFAULT_CFL``).
    """
    from ...scenes.slug import DEFAULT_CFL, DEFAULT_N_ELEMENTS

    tolerance = ds.attrs.get("tolerance", DEFAULT_TOLERANCE) if tolerance is None else tolerance
    limit = SELECTION_MARGIN * tolerance
    fams = [f for f in families if f in ds.family.values]
    if not fams:
        return xr.Dataset()
    err = np.stack([ds.max_rel_error.sel(family=f).values for f in fams])
    wall = np.stack([ds.wall_time.sel(family=f).values for f in fams])
    ok = np.all([_within_here_and_finer(err[i], wall[i], limit) for i in range(len(fams))], axis=0)
    ran = np.all(np.isfinite(err) & np.isfinite(wall), axis=0)
    cases = [_Case(str(ds.option.values[j]), int(k), float(ds.n_elements.sel(family=fams[0]).values[j, k]),
                   float(ds.cfl.sel(family=fams[0]).values[j, k]), 0.0, float(wall[:, j, k].sum()),
                   float(err[:, j, k].max()), bool(ok[j, k])) for j, k in zip(*np.nonzero(ran))]
    best, within = _cheapest(cases)
    n_el, cfl = best.n_elements, best.cfl
    scalar = lambda value, units, long_name: xr.DataArray(value, attrs=dict(units=units, long_name=long_name))
    return xr.Dataset(dict(
        slug_chosen_option=xr.DataArray(best.name, attrs=dict(
            units="", long_name=f"slug scene: cheapest ladder option with every slug family within "
                                f"{SELECTION_MARGIN * tolerance:g} (joint choice of {', '.join(fams)})")),
        slug_chosen_level=scalar(best.level, "1", "its level"),
        slug_chosen_n_elements=scalar(n_el, "1", "its element count"),
        slug_chosen_cfl=scalar(cfl, "1", "its CFL number"),
        slug_chosen_wall_time=scalar(best.wall_time, "s", "its wall time summed over the slug families"),
        slug_chosen_max_rel_error=scalar(best.error, "1", "its largest trusted relative error over the slug families"),
        slug_chosen_within_tolerance=scalar(int(within), "1", "1: meets the selection limit"),
        slug_library_default_is_chosen=scalar(int(n_el == DEFAULT_N_ELEMENTS and math.isclose(cfl, DEFAULT_CFL)), "1",
                                              "1: the choice is run_slug's DEFAULT_N_ELEMENTS at DEFAULT_CFL"),
    ))


def choose_defaults(ds, tolerance=None):
    """For each scene family, the cheapest case whose every trusted QoI is within ``tolerance``.

    The cases are the ladder's (option, level) pairs and, where the dataset
    has them, the candidates of :func:`run_default_candidates`.  A ladder case
    qualifies when its largest relative error over the trusted QoIs is within
    the tolerance *and stays so at every finer level of the same option
    set*: an option whose error grows under refinement (a coarse mesh that
    is accurate by a cancellation of errors) is not a setting to rely on.
    A candidate qualifies by its own error.  "Within" means within
    :data:`SELECTION_MARGIN` × ``tolerance``; cost is the median warm wall
    time, with near-ties (:data:`TIME_TIE`) going to the more accurate case.
    The verification families (Sod, Noh) are left out.  Returns a dataset on ``family`` with the choice, its error, time,
    CFL and merge floor, and the library defaults' error and time (the
    ``library_defaults`` candidate; without candidates, the ladder's default
    option at the paper-mesh level).  Where no case qualifies,
    ``chosen_within_tolerance`` is 0 and the most accurate case is reported.
    """
    tolerance = ds.attrs.get("tolerance", DEFAULT_TOLERANCE) if tolerance is None else tolerance
    limit = SELECTION_MARGIN * tolerance
    fams = ds.family.values
    out = {k: [] for k in ("option", "level", "n_elements", "wall_time", "max_rel_error", "within", "default_wall_time",
                           "default_max_rel_error", "default_within", "n_untrusted", "speedup", "cfl", "merge_dt",
                           "is_library")}
    has_candidates = "candidate" in ds.dims
    for f in fams:
        if f in VERIFICATION_FAMILIES:  # no scene default to choose
            for key, value in dict(option="(verification problem)", level=-1, within=0, default_within=0, is_library=0,
                                   n_untrusted=0).items():
                out[key].append(value)
            for key in ("n_elements", "wall_time", "max_rel_error", "default_wall_time", "default_max_rel_error",
                        "speedup", "cfl", "merge_dt"):
                out[key].append(math.nan)
            continue
        err = ds.max_rel_error.sel(family=f).values  # option, level
        wall = ds.wall_time.sel(family=f).values
        ran = np.isfinite(err) & np.isfinite(wall)
        ok = _within_here_and_finer(err, wall, limit)
        cases = []
        for j, k in zip(*np.nonzero(ran)):
            cases.append(_Case(str(ds.option.values[j]), int(k), float(ds.n_elements.sel(family=f).values[j, k]),
                          float(ds.cfl.sel(family=f).values[j, k]) if "cfl" in ds else math.nan,
                          float(ds.merge_dt.sel(family=f).values[j, k]) if "merge_dt" in ds else math.nan,
                          float(wall[j, k]), float(err[j, k]), bool(ok[j, k])))
        library = None
        if has_candidates:
            for i in np.nonzero(ds.candidate_family.values == f)[0]:
                e, t = float(ds.candidate_max_rel_error.values[i]), float(ds.candidate_wall_time.values[i])
                if not (np.isfinite(e) and np.isfinite(t)):
                    continue
                case = _Case(str(ds.candidate.values[i]).split(":", 1)[1], -1, float(ds.candidate_n_elements.values[i]),
                             float(ds.candidate_cfl.values[i]), float(ds.candidate_merge_dt.values[i]), t, e, e <= limit)
                cases.append(case)
                if int(ds.candidate_is_library_default.values[i]):
                    library = case
        if library is None:
            kd = int(ds.default_level.sel(family=f))
            jd = list(ds.option.values).index("default")
            library = _Case("default", kd, math.nan, math.nan, math.nan, float(wall[jd, kd]), float(err[jd, kd]),
                            bool(err[jd, kd] <= limit))
        best, within_flag = _cheapest(cases)
        out["option"].append(best.name)
        out["level"].append(best.level)
        out["n_elements"].append(best.n_elements)
        out["cfl"].append(best.cfl)
        out["merge_dt"].append(best.merge_dt)
        out["wall_time"].append(best.wall_time)
        out["max_rel_error"].append(best.error)
        out["within"].append(within_flag)
        out["default_wall_time"].append(library.wall_time)
        out["default_max_rel_error"].append(library.error)
        out["default_within"].append(int(library.error <= tolerance))
        out["n_untrusted"].append(int(np.count_nonzero(np.isfinite(ds.reference.sel(family=f).values)
                                                       & (ds.trusted.sel(family=f).values == 0))))
        out["speedup"].append(float(library.wall_time / best.wall_time))
        # the ladder's default option at the library's mesh and CFL is the library defaults too
        same_setup = (best.name == "default" and library.name == LIBRARY_DEFAULTS and best.n_elements == library.n_elements
                      and math.isclose(best.cfl, library.cfl))
        out["is_library"].append(int(best is library or best.name == LIBRARY_DEFAULTS or same_setup))
    D = ("family",)
    var = lambda data, units, long_name: xr.DataArray(np.asarray(data), dims=D, attrs=dict(units=units, long_name=long_name))
    return xr.Dataset(dict(
        chosen_option=var(out["option"], "", f"cheapest case (ladder option set, or candidate) with every trusted QoI "
                          f"within {tolerance:g} of the reference (ladder: at this and every finer level of the option)"),
        chosen_level=var(out["level"], "1", "its ladder level (-1: a candidate off the ladder)"),
        chosen_n_elements=var(out["n_elements"], "1", "its element count"),
        chosen_cfl=var(out["cfl"], "1", "its CFL number"),
        chosen_merge_dt=var(out["merge_dt"], "s", "its merge floor (0: never merge)"),
        chosen_wall_time=var(out["wall_time"], "s", "its median warm wall time"),
        chosen_max_rel_error=var(out["max_rel_error"], "1", "its largest relative error over the trusted QoIs"),
        chosen_within_tolerance=var(out["within"], "1", "1: meets the tolerance; 0: nothing did, the most accurate case is given"),
        library_default_wall_time=var(out["default_wall_time"], "s", "wall time of the library defaults"),
        library_default_max_rel_error=var(out["default_max_rel_error"], "1", "largest relative error of the library defaults"),
        library_default_within_tolerance=var(out["default_within"], "1", "1: the library defaults meet the tolerance"),
        n_untrusted=var(out["n_untrusted"], "1", "quantities excluded from the criterion (unresolved by the ladder)"),
        chosen_speedup=var(out["speedup"], "1", "library-default wall time over the chosen case's (1: the defaults are the choice)"),
        chosen_is_library_default=var(out["is_library"], "1", "1: the chosen case is the library defaults"),
    ), coords=dict(family=ds.family))


# ---------------------------------------------------------------------------
# what a scene can skip
# ---------------------------------------------------------------------------


@dataclass
class SkipResult:
    name: str
    family: str
    description: str
    method: str
    time_with: float = math.nan
    time_without: float = math.nan
    steps_with: float = math.nan
    steps_without: float = math.nan
    elements_avoided: float = math.nan
    changes: dict = field(default_factory=dict)  # quantity label -> relative change
    note: str = ""


def _median_call(func, repeats):
    """Median wall time of ``repeats`` calls of ``func``; the first call's result."""
    times, result = [], None
    for r in range(max(1, repeats)):
        start = time.perf_counter()
        out = func()
        times.append(time.perf_counter() - start)
        if r == 0:
            result = out
    return statistics.median(times), result


def _qoi_values(family, ds, standoffs=STANDOFFS):
    """{quantity label: value} of a scene dataset for ``family``'s quantities (missing: NaN)."""
    out = {}
    for q, s in family_quantities(family):
        if np.isfinite(s):
            if s not in list(np.round(ds.standoff.values, 12)):
                continue
            out[quantity_label(q, s)] = float(ds[q].sel(standoff=s))
        else:
            out[q] = float(ds[q])
    return out


def _changes(a, b):
    """Relative change of every quantity in both dicts: |a - b| / |b|."""
    return {k: float(relative_change(a[k], b[k])) for k in a if k in b}


def run_skip_study(families, repeats=3, quick=False, log=None, sizes=None, ladder_raw=None):
    """Measure each shortcut: wall time with and without it, and the QoI change it causes.

    "with" is the scene as it runs by default (the shortcut taken), "without"
    the run that does not take it.  The entries (the ``skip`` coordinate):

    * ``standoffs_one_run_<shell>``: all stand-offs from one run vs one run per
      stand-off (summed).
    * ``stop_criterion_<family>``: the scene's stop test vs running to a fixed
      time (slug: :data:`SLUG_FIXED_END_FACTOR` × the pulse scale; charges:
      :data:`CHARGE_FIXED_END`).
    * ``merging_<shell>``: merge_dt = default vs 0, both run to
      :data:`MERGE_OFF_WINDOW` only (a full run without merging costs millions
      of steps); QoIs compared are those defined by then (the 0.1 m gauge).
      ``merging_extrapolated_<shell>``: the QoI change from merge_dt → 0,
      extrapolated linearly from the merge_dt ladder at the default level
      (full study only; time not extrapolated).
    * ``record_profiles_loose_slug`` / ``snapshots_<shell>``: profiles or
      snapshots off (the study's setting) vs on (the scene default).
    * ``implicit_bagnold_<slug>``: implicit vs explicit Bagnold update.
    * ``free_flight_<slug>``: loose, non-compressing, unstressed elements skip
      the constitutive update vs every element updated every step.
    * ``structural_*``: bodies a scene does not model (no gas for the slug, no
      air around a sand shell, no sand for the bare charge): element counts
      avoided and a lower-bound time estimate (time × (n + avoided)/n, same steps).

    Full study: charges at the paper mesh (scale 1), slugs at 120 elements (library CFL); quick
    mode: charges at scale 1/4, slugs at 60.
    """
    from ... import SAND_SECTION4, run_charge, run_slug
    from ...scenes.charge import PAPER_MERGE_DT as DEFAULT_MERGE_DT
    from ...scenes.slug import DEFAULT_MASS_PER_AREA

    sizes = sizes or BaseSizes()
    fams = {f.name: f for f in families}
    scale = 0.25 if quick else 1.0
    slug_scale = 0.5 if quick else 1.0
    entries = []

    def default_opt(fam):
        return fam.default_option

    def charge_call(fam, **over):
        kw = case_kwargs(fam, default_opt(fam), scale, sizes)
        kw.update(over)
        if fam.params["shell"] == "bare" and "standoffs" in over:
            # the air mesh ends further in for fewer gauges: keep the level's spacing, not its count
            kw["n_elements_air"] = _scaled(sizes.air(over["standoffs"]), scale)
        return lambda: run_charge(**kw)

    def slug_call(fam, **over):
        kw = case_kwargs(fam, default_opt(fam), slug_scale, sizes)
        kw.update(over)
        return lambda: run_slug(**kw)

    def from_ladder(fam_name, opt_name, level_scale):
        if ladder_raw is None:
            return None
        fam = fams[fam_name]
        for k, s in enumerate(fam.scales):
            if abs(s - level_scale) < 1e-9:
                return ladder_raw["results"].get((fam_name, opt_name, k))
        return None

    charges = [n for n in ("dry", "wet", "bare") if n in fams]
    slugs = [n for n in ("loose_slug", "dense_slug") if n in fams]
    base_cache = {}

    def base_charge(name):
        """The default run (with every shortcut): time, dataset."""
        if name not in base_cache:
            base_cache[name] = _median_call(charge_call(fams[name]), repeats)
        return base_cache[name]

    # (a) all stand-offs from one run
    for name in charges:
        fam = fams[name]
        t_with, ds_all = base_charge(name)
        per = []
        for s in STANDOFFS:
            per.append(_median_call(charge_call(fam, standoffs=[s]), repeats))
        t_without = sum(t for t, _ in per)
        single = {}
        for (_, d) in per:
            single.update(_qoi_values(fam, d))
        entries.append(SkipResult(
            f"standoffs_one_run_{name}", name, f"{len(STANDOFFS)} stand-offs from one run vs one run per stand-off",
            "measured", t_with, t_without, ds_all.attrs["n_steps"], sum(d.attrs["n_steps"] for _, d in per),
            changes=_changes(single, _qoi_values(fam, ds_all))))
        _log(log, f"[skip] {entries[-1].name}: {t_with:.2f} s vs {t_without:.2f} s")

    # (b) stop criteria
    for name in slugs:
        fam = fams[name]
        t_with, ds_with = _median_call(slug_call(fam), repeats)
        sand = SAND_SECTION4.replace(rho_init=fam.params["rho_init"], e=fam.params["e"])
        t_fixed = SLUG_FIXED_END_FACTOR * slug_pulse_time_scale(sand, DEFAULT_MASS_PER_AREA, fam.params["v0"])
        t_without, ds_without = _median_call(slug_call(fam, stop="time", t_end=t_fixed), repeats)
        entries.append(SkipResult(
            f"stop_criterion_{name}", name, f"stop when the slug has left the target for good (t = {ds_with.attrs['t_end']:.3g} s) "
            f"vs a fixed end at {t_fixed:.3g} s", "measured", t_with, t_without, ds_with.attrs["n_steps"],
            ds_without.attrs["n_steps"], changes=_changes(_qoi_values(fam, ds_without), _qoi_values(fam, ds_with))))
        _log(log, f"[skip] {entries[-1].name}: {t_with:.3f} s vs {t_without:.3f} s")
    for name in charges:
        fam = fams[name]
        t_with, ds_with = base_charge(name)
        t_without, ds_without = _median_call(charge_call(fam, stop="time", t_end=CHARGE_FIXED_END), repeats)
        what = "positive phase over at every gauge" if name == "bare" else "sand's trailing edge past the farthest gauge"
        entries.append(SkipResult(
            f"stop_criterion_{name}", name, f"stop when the {what} (t = {ds_with.attrs['t_end'] * 1e3:.2f} ms) vs a fixed "
            f"end at {CHARGE_FIXED_END * 1e3:g} ms", "measured", t_with, t_without, ds_with.attrs["n_steps"],
            ds_without.attrs["n_steps"], changes=_changes(_qoi_values(fam, ds_without), _qoi_values(fam, ds_with))))
        _log(log, f"[skip] {entries[-1].name}: {t_with:.2f} s vs {t_without:.2f} s")

    # (c) element merging (time-limited), and extrapolated from the merge_dt ladder
    for name in [n for n in charges if n != "bare"]:
        fam = fams[name]
        window = dict(stop="time", t_end=MERGE_OFF_WINDOW)
        t_with, ds_with = _median_call(charge_call(fam, **window), repeats)
        off = fam.default_option.settings(SolverSettings(merge_dt=0.0))
        t_without, ds_without = _median_call(charge_call(fam, settings=off, **window), repeats)
        a, b = _qoi_values(fam, ds_with), _qoi_values(fam, ds_without)
        ch = _changes(a, b)
        ch = {k: v for k, v in ch.items() if np.isfinite(a[k]) and np.isfinite(b[k]) and b[k] != 0.0}
        mom = float(relative_change(float(ds_with["sand_momentum"]), float(ds_without["sand_momentum"])))
        entries.append(SkipResult(
            f"merging_{name}", name, f"merge thinning elements (merge_dt {ds_with.attrs['merge_dt']:g} s) vs never; both run to "
            f"{MERGE_OFF_WINDOW * 1e3:g} ms only", f"time-limited ({MERGE_OFF_WINDOW * 1e3:g} ms)", t_with, t_without,
            ds_with.attrs["n_steps"], ds_without.attrs["n_steps"], changes=ch,
            note=f"{int(ds_with.attrs['n_merges'])} merges; sand momentum changes by {mom:.2e}; QoIs defined by "
                 f"{MERGE_OFF_WINDOW * 1e3:g} ms only (the nearest gauge, partial impulse)"))
        _log(log, f"[skip] {entries[-1].name}: {t_with:.2f} s vs {t_without:.2f} s")
        if ladder_raw is not None:
            merge_opts = [o for o in fam.options if o.merge_dt is not None and o.merge_rule == "fixed"] + [fam.default_option]
            pts = []
            for o in merge_opts:
                case = from_ladder(name, o.name, fam.default_scale)
                if case is not None:
                    pts.append((case["merge_dt"], case))
            if len(pts) >= 3:
                pts.sort(key=lambda p: p[0])
                dts = np.array([p[0] for p in pts])
                vals = np.array([p[1]["values"] for p in pts])
                # QoI(merge_dt) ≈ a + b merge_dt, fitted to the smallest three merge floors
                fit = np.polyfit(dts[:3], vals[:3], 1)
                q0 = fit[1]
                base = next(p[1] for p in pts if p[0] == DEFAULT_MERGE_DT)
                labels = [quantity_label(q, s) for q, s in family_quantities(fam)]
                steps_fit = fitted_exponent(dts, [p[1]["n_steps"] for p in pts])
                entries.append(SkipResult(
                    f"merging_extrapolated_{name}", name, f"QoI change of merge_dt {DEFAULT_MERGE_DT:g} s from merge_dt -> 0, "
                    f"linear fit over merge_dt {', '.join(f'{d:g}' for d in dts[:3])} s at the default level",
                    "extrapolated (QoIs only)", base["wall_time"], math.nan, base["n_steps"], math.nan,
                    changes={lab: float(relative_change(base["values"][c], q0[c])) for c, lab in enumerate(labels)},
                    note=f"steps ~ merge_dt^{steps_fit:.2f} over merge_dt {', '.join(f'{d:g}' for d in dts)} s"))

    # (d) record only what was asked
    for name in [n for n in ("loose_slug",) if n in fams]:
        fam = fams[name]
        t_with, ds_with = _median_call(slug_call(fam), repeats)
        t_without, ds_without = _median_call(slug_call(fam, record_profiles=True), repeats)
        entries.append(SkipResult(
            f"record_profiles_{name}", name, "record_profiles=False vs True (velocity/density snapshots)", "measured",
            t_with, t_without, ds_with.attrs["n_steps"], ds_without.attrs["n_steps"],
            changes=_changes(_qoi_values(fam, ds_without), _qoi_values(fam, ds_with))))
    snapshots_default = CHARGE_SNAPSHOTS
    for name in [n for n in ("wet", "bare") if n in fams]:
        fam = fams[name]
        t_with, ds_with = base_charge(name)
        t_without, ds_without = _median_call(charge_call(fam, n_snapshots=snapshots_default), repeats)
        entries.append(SkipResult(
            f"snapshots_{name}", name, f"n_snapshots=0 vs {snapshots_default} (the scene default)", "measured",
            t_with, t_without, ds_with.attrs["n_steps"], ds_without.attrs["n_steps"],
            changes=_changes(_qoi_values(fam, ds_without), _qoi_values(fam, ds_with))))

    # (e) implicit Bagnold: the slug's cure for elements that collapse the time step;
    # free flight: no constitutive update for loose elements that neither compress nor carry stress
    for name in slugs:
        fam = fams[name]
        t_with, ds_with = _median_call(slug_call(fam), repeats)
        base = case_kwargs(fam, fam.default_option, slug_scale, sizes)["settings"]
        t_without, ds_without = _median_call(slug_call(fam, settings=base.replace(implicit_bagnold=False)), repeats)
        entries.append(SkipResult(
            f"implicit_bagnold_{name}", name, "implicit Bagnold velocity update vs explicit (viscous step limit)",
            "measured", t_with, t_without, ds_with.attrs["n_steps"], ds_without.attrs["n_steps"],
            changes=_changes(_qoi_values(fam, ds_without), _qoi_values(fam, ds_with))))
        t_without, ds_without = _median_call(slug_call(fam, settings=base.replace(skip_free_flight=False)), repeats)
        entries.append(SkipResult(
            f"free_flight_{name}", name, "no constitutive update for loose elements that neither compress nor carry "
            "stress (far from rho_crit) vs updating every element every step", "measured", t_with, t_without,
            ds_with.attrs["n_steps"], ds_without.attrs["n_steps"],
            changes=_changes(_qoi_values(fam, ds_without), _qoi_values(fam, ds_with))))

    # (f) structural: bodies a scene does not model
    geo = sizes.air_geometry()
    spacing = (geo["r_outer"] - geo["r_charge"]) / sizes.air()
    for name in slugs:
        fam = fams[name]
        t_with, ds_with = _median_call(slug_call(fam), 1)
        avoided = int(math.ceil(float(ds_with.attrs["slug_length"]) / spacing))
        n = int(ds_with.attrs["n_elements"])
        entries.append(SkipResult(
            f"structural_no_gas_{name}", name, "no gas body: the slug flies in vacuum (section 4)", "estimated (lower bound)",
            t_with, t_with * (n + avoided) / n, ds_with.attrs["n_steps"], ds_with.attrs["n_steps"], avoided,
            note=f"an air column of the slug's length at the bare charge's air spacing ({spacing * 1e3:.2f} mm) "
                 "would add these elements; the section 4 model has none"))
    for name in charges:
        fam = fams[name]
        t_with, ds_with = base_charge(name)
        n = int(ds_with.attrs["n_elements"])
        if name == "bare":
            avoided = _scaled(sizes.sand, scale)
            what, note = "no sand body (bare charge)", "the sand shell's elements at this level"
        else:
            r_shell = geo["r_charge"] + geo["shell_thickness"]
            avoided = int(math.ceil((geo["r_outer"] - r_shell) / (spacing / scale)))
            what = "no air body around the sand shell (the sand flies through it)"
            note = "air out to the bare charge's outer radius at its spacing at this level"
        entries.append(SkipResult(
            f"structural_{'no_sand' if name == 'bare' else 'no_air'}_{name}", name, what, "estimated (lower bound)",
            t_with, t_with * (n + avoided) / n, ds_with.attrs["n_steps"], ds_with.attrs["n_steps"], avoided, note=note))
    return entries


def skip_dataset(entries, quantity_labels, trusted_by_family=None):
    """The skip entries as a dataset on ``skip`` (and ``skip × quantity`` for the QoI changes)."""
    S, Q = len(entries), len(quantity_labels)
    qidx = {q: i for i, q in enumerate(quantity_labels)}
    change = np.full((S, Q), np.nan)
    change_max = np.full(S, np.nan)
    change_argmax = [""] * S
    for i, e in enumerate(entries):
        for lab, v in e.changes.items():
            if lab in qidx:
                change[i, qidx[lab]] = v
        vals = [(v, lab) for lab, v in e.changes.items()
                if np.isfinite(v) and (trusted_by_family is None or trusted_by_family.get(e.family, {}).get(lab, True))]
        if vals:
            change_max[i], change_argmax[i] = max(vals)
            if change_max[i] == 0.0:
                change_argmax[i] = "(all 0)"
    D = ("skip",)
    arr = lambda data, units, long_name: xr.DataArray(np.asarray(data), dims=D, attrs=dict(units=units, long_name=long_name))
    t_with = np.array([e.time_with for e in entries], dtype=float)
    t_without = np.array([e.time_without for e in entries], dtype=float)
    return xr.Dataset(dict(
        skip_time_with=arr(t_with, "s", "median wall time with the shortcut (the scene as it runs)"),
        skip_time_without=arr(t_without, "s", "median wall time without it (see skip_method)"),
        skip_speedup=arr(t_without / t_with, "1", "time without over time with"),
        skip_steps_with=arr([e.steps_with for e in entries], "1", "steps with the shortcut"),
        skip_steps_without=arr([e.steps_without for e in entries], "1", "steps without it"),
        skip_elements_avoided=arr([e.elements_avoided for e in entries], "1", "elements not modelled (structural entries)"),
        skip_qoi_change=xr.DataArray(change, dims=("skip", "quantity"), attrs=dict(
            units="1", long_name="relative change of each QoI caused by the shortcut, |q_without - q_with| / |q_with|")),
        skip_qoi_change_max=arr(change_max, "1", "largest skip_qoi_change over the family's trusted quantities"),
    ), coords=dict(
        skip=xr.DataArray([e.name for e in entries], dims=D, attrs=dict(long_name="shortcut")),
        skip_family=xr.DataArray([e.family for e in entries], dims=D, attrs=dict(long_name="family")),
        skip_description=xr.DataArray([e.description for e in entries], dims=D, attrs=dict(long_name="with vs without")),
        skip_method=xr.DataArray([e.method for e in entries], dims=D, attrs=dict(long_name="how 'without' was obtained")),
        skip_note=xr.DataArray([e.note for e in entries], dims=D, attrs=dict(long_name="remarks")),
        skip_qoi_change_argmax=xr.DataArray(change_argmax, dims=D, attrs=dict(long_name="the quantity of skip_qoi_change_max")),
    ))


# ---------------------------------------------------------------------------
# the library defaults and the meshes off the ladder
# ---------------------------------------------------------------------------

LIBRARY_DEFAULTS = "library_defaults"
SAND_CANDIDATES = tuple((n, m) for n in (600, 800) for m in (2e-8, 1.5e-8, 1e-8))
"""(n_elements_sand, merge_dt [s]) tried for the dry and wet shells with the paper's
100 gas elements: the study shows the shells' errors come from the sand mesh
(t_a, peak p_d) and the merge floor, not from the gas."""
BARE_CANDIDATES = ((200, 1.0e-3), (300, 1.0e-3), (400, 1.0e-3), (300, 0.7e-3), (400, 0.7e-3))
"""(n_elements_gas, air spacing [m]) tried for the bare charge: its i_so error
comes from the TNT mesh (100 gas elements: 2.4 % at any air spacing)."""


def default_candidates(family, quick=False):
    """(name, description, scene keyword arguments) of the runs measured against the ladder's references.

    Always the library defaults (the scene called with the family's parameters
    only); in the full study also the charge meshes of :data:`SAND_CANDIDATES`
    and :data:`BARE_CANDIDATES`.
    """
    lib = [(LIBRARY_DEFAULTS, "library defaults", {})]
    if quick or family.kind != "charge":
        return lib
    from ...scenes.charge import DEFAULT_MESH, PAPER_N_ELEMENTS_GAS

    shell = family.params["shell"]
    out = list(lib)
    if shell == "bare":
        from ...scenes.charge import air_element_count

        for n_gas, spacing in BARE_CANDIDATES:
            n_air = air_element_count(spacing, STANDOFFS)
            out.append((f"bare_gas{n_gas}_air{spacing * 1e3:g}mm", f"{n_gas} gas, {spacing * 1e3:g} mm air "
                        f"({n_air} elements), the library's merge rule", dict(n_elements_gas=n_gas, n_elements_air=n_air)))
    else:
        lib_mesh = DEFAULT_MESH[shell]
        for n_sand, merge in SAND_CANDIDATES:
            if (n_sand, PAPER_N_ELEMENTS_GAS) == (lib_mesh.n_elements_sand, lib_mesh.n_elements_gas) and math.isclose(
                    merge, lib_mesh.merge_dt):
                continue  # the library defaults themselves
            out.append((f"{shell}_gas{PAPER_N_ELEMENTS_GAS}_sand{n_sand}_merge{merge:g}",
                        f"{PAPER_N_ELEMENTS_GAS} gas + {n_sand} sand, merge_dt {merge:g} s",
                        dict(n_elements_gas=PAPER_N_ELEMENTS_GAS, n_elements_sand=n_sand,
                             settings=SolverSettings(merge_dt=merge))))
    return out


def run_default_candidates(families, ds, repeats=3, quick=False, log=None):
    """Run :func:`default_candidates` of the slug and charge families; errors vs ``ds.reference``.

    Returns a dataset on ``candidate`` (and ``candidate × quantity``): the
    family, the mesh and settings, the median warm wall time of ``repeats``
    calls, the steps, and the relative error of each QoI against the ladder's
    reference, with its maximum over the family's trusted QoIs.
    """
    from ...scenes.charge import run_charge
    from ...scenes.slug import run_slug

    labels = list(ds.quantity.values)
    rows = []
    for fam in families:
        if fam.kind not in ("slug", "charge") or fam.name not in ds.family.values:
            continue
        ref = ds.reference.sel(family=fam.name)
        trusted = ds.trusted.sel(family=fam.name)
        for name, description, over in default_candidates(fam, quick):
            if fam.kind == "slug":
                call = lambda over=over: run_slug(**fam.params, record_profiles=False, **over)
            else:
                call = lambda over=over: run_charge(**fam.params, standoffs=STANDOFFS, n_snapshots=0, **over)
            wall, out = _median_call(call, repeats)
            values = _qoi_values(fam, out)
            err = np.full(len(labels), np.nan)
            for lab, v in values.items():
                err[labels.index(lab)] = float(relative_change(v, float(ref.sel(quantity=lab))))
            use = err[(trusted.values == 1) & np.isfinite(err)]
            a = out.attrs
            n_outer = int(a.get("n_elements_sand", 0)) + int(a.get("n_elements_air", 0))
            rows.append(dict(name=f"{fam.name}:{name}", family=fam.name, description=description,
                             library=name == LIBRARY_DEFAULTS, wall=wall, steps=int(a["n_steps"]),
                             n_elements=int(a["n_elements"]), n_gas=int(a.get("n_elements_gas", 0)), n_outer=n_outer,
                             cfl=float(a["cfl"]), merge_dt=float(a.get("merge_dt", 0.0)), err=err,
                             max_err=float(use.max()) if use.size else math.nan,
                             worst=str(labels[int(np.nanargmax(np.where((trusted.values == 1), err, np.nan)))])
                             if use.size else ""))
            _log(log, f"[defaults] {rows[-1]['name']}: {wall:.3f} s, max error {rows[-1]['max_err']:.2e} "
                      f"({rows[-1]['worst']})")
    D = ("candidate",)
    arr = lambda key, units, long_name, dtype=float: xr.DataArray(np.array([r[key] for r in rows], dtype=dtype), dims=D,
                                                                    attrs=dict(units=units, long_name=long_name))
    return xr.Dataset(dict(
        candidate_wall_time=arr("wall", "s", "median warm wall time of the candidate"),
        candidate_n_steps=arr("steps", "1", "time steps"),
        candidate_n_elements=arr("n_elements", "1", "elements in all bodies"),
        candidate_n_elements_gas=arr("n_gas", "1", "TNT elements (charges; slug: 0)"),
        candidate_n_elements_outer=arr("n_outer", "1", "sand or air elements (charges; slug: 0)"),
        candidate_cfl=arr("cfl", "1", "CFL number"),
        candidate_merge_dt=arr("merge_dt", "s", "merge floor (0: never merge)"),
        candidate_max_rel_error=arr("max_err", "1", "largest relative error over the family's trusted QoIs"),
        candidate_rel_error=xr.DataArray(np.array([r["err"] for r in rows]).reshape(len(rows), len(labels)),
                                         dims=("candidate", "quantity"), attrs=dict(
            units="1", long_name="relative error of each QoI against the ladder's reference")),
    ), coords=dict(
        candidate=xr.DataArray([r["name"] for r in rows], dims=D, attrs=dict(long_name="family:candidate")),
        candidate_family=xr.DataArray([r["family"] for r in rows], dims=D, attrs=dict(long_name="family")),
        candidate_description=xr.DataArray([r["description"] for r in rows], dims=D, attrs=dict(long_name="mesh and settings")),
        candidate_is_library_default=xr.DataArray(np.array([int(r["library"]) for r in rows]), dims=D,
                                                  attrs=dict(units="1", long_name="1: the library's default settings")),
        candidate_worst_quantity=xr.DataArray([r["worst"] for r in rows], dims=D,
                                              attrs=dict(long_name="the quantity of candidate_max_rel_error")),
    ))


# ---------------------------------------------------------------------------
# the whole study
# ---------------------------------------------------------------------------


def run_study(quick=False, repeats=None, families=None, tolerance=DEFAULT_TOLERANCE, skip=True, log=print):
    """Run ladders, references, defaults and skips; return one ``xarray.Dataset``.

    quick : coarse ladders, 1 repeat (CI; ≈ 1 min); repeats : timing repeats (default 3, quick 1);
    families : names to run (default all of :func:`study_families`); skip : run :func:`run_skip_study`;
    log : a callable for progress lines (None: silent).
    """
    start = time.perf_counter()
    repeats = (1 if quick else 3) if repeats is None else int(repeats)
    fams = study_families(quick)
    if families is not None:
        unknown = set(families) - {f.name for f in fams}
        if unknown:
            raise ValueError(f"unknown families {sorted(unknown)}; known: {[f.name for f in fams]}")
        fams = tuple(f for f in fams if f.name in families)
    sizes = BaseSizes()
    raw = run_ladders(fams, repeats=repeats, log=log, sizes=sizes)
    ds = ladder_dataset(fams, raw, tolerance=tolerance, repeats=repeats)
    ds = ds.merge(run_default_candidates(fams, ds, repeats=repeats, quick=quick, log=log))
    ds = ds.merge(choose_defaults(ds, tolerance)).merge(choose_slug_defaults(ds, tolerance))
    t_ladders = time.perf_counter() - start
    if skip:
        entries = run_skip_study(fams, repeats=repeats, quick=quick, log=log, sizes=sizes, ladder_raw=raw)
        trusted = {f: {q: bool(ds.trusted.sel(family=f, quantity=q)) for q in ds.quantity.values} for f in ds.family.values}
        ds = ds.merge(skip_dataset(entries, list(ds.quantity.values), trusted))
    elapsed = time.perf_counter() - start
    ds.attrs.update(provenance_attrs("sandsim work-precision study: cost and accuracy of the solver's options (issue #5)"))
    ds.attrs.update(
        quick=int(bool(quick)), repeats=int(repeats), tolerance=float(tolerance), min_order=MIN_ORDER,
        total_wall_time_s=elapsed, ladder_wall_time_s=t_ladders, sandsim_version=__version__,
        numba_cache_dir=_numba_cache_dir(), cpu_count=_cpu_count(),
        standoffs=list(STANDOFFS),
    )
    return ds


def _numba_cache_dir():
    import os

    return os.environ.get("NUMBA_CACHE_DIR", "(unset: next to the sources)")


def _cpu_count():
    import os

    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 0


# ---------------------------------------------------------------------------
# tables
# ---------------------------------------------------------------------------


def _fmt(x, spec=".3g"):
    return "nan" if x is None or not np.isfinite(x) else format(x, spec)


def _qoi_error_at(ds, fam, opt, level, qoi):
    """Largest rel_error of ``qoi`` over its stand-offs (trusted ones; all if none is trusted)."""
    sel = ds.qoi.values == qoi
    err = ds.rel_error.sel(family=fam, option=opt).values[level][sel]
    tr = ds.trusted.sel(family=fam).values[sel].astype(bool)
    use = err[tr] if np.any(tr & np.isfinite(err)) else err
    use = use[np.isfinite(use)]
    return (float(use.max()) if use.size else math.nan), int(np.count_nonzero(~tr & np.isfinite(err)))


def family_qois(ds, fam):
    """The QoI names measured in family ``fam`` (in dataset order)."""
    vals = ds.value.sel(family=fam, option="default").values
    out = []
    for c, q in enumerate(ds.qoi.values):
        if np.any(np.isfinite(vals[:, c])) and q not in out:
            out.append(str(q))
    return out


def work_precision_table(ds):
    """Each family's library-default error (vs the Richardson/exact reference) per QoI, and its time."""
    lines = []
    if "candidate" in ds.dims:
        lines += ["Work-precision at the library defaults (run_slug / run_charge as called without mesh or solver "
                  "arguments); error = max over stand-offs of |q - q_ref|/|q_ref| against the ladder's reference "
                  "(trusted stand-offs; '*' = some stand-offs untrusted/excluded)", ""]
        head = f"{'family':11s} {'n_el':>6s} {'cfl':>5s} {'merge_dt':>8s} {'time [s]':>9s} {'steps':>8s}  errors per QoI"
        lines += [head, "-" * len(head)]
        for i in np.nonzero(ds.candidate_is_library_default.values == 1)[0]:
            fam = str(ds.candidate_family.values[i])
            parts = []
            err = ds.candidate_rel_error.values[i]
            tr = ds.trusted.sel(family=fam).values.astype(bool)
            for q in family_qois(ds, fam):
                sel = (ds.qoi.values == q) & np.isfinite(err)
                if not np.any(sel):
                    continue
                use = err[sel & tr] if np.any(sel & tr) else err[sel]
                parts.append(f"{q}={_fmt(float(use.max()), '.2e')}{'*' if np.any(sel & ~tr) else ''}")
            lines.append(f"{fam:11s} {float(ds.candidate_n_elements.values[i]):6.0f} {float(ds.candidate_cfl.values[i]):5.2f} "
                         f"{float(ds.candidate_merge_dt.values[i]):8.2g} {float(ds.candidate_wall_time.values[i]):9.3f} "
                         f"{float(ds.candidate_n_steps.values[i]):8.0f}  " + ", ".join(parts))
        lines.append("")
    lines += ["Work-precision at the paper's meshes (option 'default', scale 1: slug 120 elements, charges 100 + 400 "
              "or 1 mm air); error = max over stand-offs of |q - q_ref|/|q_ref| (trusted stand-offs; '*' = some "
              "stand-offs untrusted/excluded)", ""]
    head = f"{'family':11s} {'n_el':>6s} {'time [s]':>9s} {'steps':>8s} {'JIT [s]':>8s}  errors per QoI"
    lines.append(head)
    lines.append("-" * len(head))
    for fam in ds.family.values:
        k = int(ds.default_level.sel(family=fam))
        n = float(ds.n_elements.sel(family=fam, option="default").values[k])
        t = float(ds.wall_time.sel(family=fam, option="default").values[k])
        st = float(ds.n_steps.sel(family=fam, option="default").values[k])
        parts = []
        for q in family_qois(ds, fam):
            e, n_untr = _qoi_error_at(ds, fam, "default", k, q)
            parts.append(f"{q}={_fmt(e, '.2e')}{'*' if n_untr else ''}")
        an = ds.rel_error_analytic.sel(family=fam, option="default").values[k]
        extra = ""
        if fam != "sod" and fam != "noh" and np.any(np.isfinite(an)):
            extra = "; vs App. C: " + ", ".join(f"{ds.quantity.values[c]}={an[c]:.2e}" for c in np.nonzero(np.isfinite(an))[0])
        lines.append(f"{fam:11s} {n:6.0f} {t:9.3f} {st:8.0f} {float(ds.jit_time.sel(family=fam)):8.2f}  "
                     + ", ".join(parts) + extra)
    lines.append("")
    lines.append("Finest default level (its error vs the Richardson estimate is the extrapolation correction):")
    for fam in ds.family.values:
        ks = np.nonzero(np.isfinite(ds.wall_time.sel(family=fam, option="default").values))[0]
        k = int(ks[-1])
        parts = [f"{q}={_fmt(_qoi_error_at(ds, fam, 'default', k, q)[0], '.2e')}" for q in family_qois(ds, fam)]
        lines.append(f"  {fam:11s} n={float(ds.n_elements.sel(family=fam, option='default').values[k]):6.0f} "
                     f"t={float(ds.wall_time.sel(family=fam, option='default').values[k]):7.3f} s  " + ", ".join(parts))
    return "\n".join(lines)


def orders_table(ds):
    """Observed orders of the default option per family and QoI (median over stand-offs, [min, max], NaN count)."""
    lines = ["Observed convergence orders (default options; Richardson from the 3 finest levels; median [min, max] "
             "over stand-offs, #NaN = non-monotone/zero differences), and fitted order of the error vs n:", ""]
    for fam in ds.family.values:
        parts = []
        for q in family_qois(ds, fam):
            sel = ds.qoi.values == q
            p = ds.observed_order.sel(family=fam, option="default").values[sel]
            pf = ds.fitted_order.sel(family=fam, option="default").values[sel]
            ok = p[np.isfinite(p)]
            n_nan = int(np.count_nonzero(~np.isfinite(p)))
            if ok.size == 0:
                txt = "NaN"
            elif ok.size == 1:
                txt = f"{ok[0]:.2f}"
            else:
                txt = f"{np.median(ok):.2f} [{ok.min():.2f}, {ok.max():.2f}]"
            if sel.sum() > 1:
                txt += f" #NaN={n_nan}"
            fit = pf[np.isfinite(pf)]
            txt += f"; fit {np.median(fit):.2f}" if fit.size else "; fit NaN"
            parts.append(f"{q}: {txt}")
        lines.append(f"{fam:11s} " + " | ".join(parts))
    return "\n".join(lines)


def defaults_table(ds):
    """The cheapest case per family within the tolerance, against the library defaults."""
    tol = float(ds.attrs.get("tolerance", DEFAULT_TOLERANCE))
    lines = [f"Defaults chosen from the study: cheapest case with every trusted QoI within {SELECTION_MARGIN:g} x "
             f"{tol:.0%} of the reference (ladder option set/level: there and at every finer level of the same option "
             f"set; or a candidate mesh); cases within {TIME_TIE:g}x of the cheapest time are tied and the most accurate "
             "wins", ""]
    head = (f"{'family':11s} {'option':34s} {'n_el':>6s} {'cfl':>4s} {'merge_dt':>8s} {'time [s]':>9s} {'max err':>9s} {'ok':>3s} | "
            f"{'lib. default: time':>18s} {'max err':>9s} {'= lib.':>6s}  untrusted")
    lines += [head, "-" * len(head)]
    for fam in ds.family.values:
        if fam in VERIFICATION_FAMILIES:
            continue
        c = ds.sel(family=fam)
        short = {TRUST_UNRESOLVED: "unresolved", TRUST_LARGE_CORRECTION: "correction>tol", TRUST_NOISE: "noise"}
        codes = c.trust_code.values if "trust_code" in c else np.full(c.trusted.shape, -1)
        untr = [f"{q}({short.get(int(code), '?')})" for q, t, r, code in
                zip(ds.quantity.values, c.trusted.values, c.reference.values, codes) if np.isfinite(r) and not t]
        is_lib = "yes" if "chosen_is_library_default" in c and int(c.chosen_is_library_default) else "no"
        lines.append(f"{fam:11s} {str(c.chosen_option.values):34s} {float(c.chosen_n_elements):6.0f} "
                     f"{float(c.chosen_cfl):4.2g} {float(c.chosen_merge_dt):8.2g} "
                     f"{float(c.chosen_wall_time):9.3f} {float(c.chosen_max_rel_error):9.2e} "
                     f"{'yes' if int(c.chosen_within_tolerance) else 'NO':>3s} | {float(c.library_default_wall_time):18.3f} "
                     f"{float(c.library_default_max_rel_error):9.2e} {is_lib:>6s}  "
                     + (", ".join(untr) if untr else "-"))
    if "slug_chosen_option" in ds:
        lines.append(f"slug scene, loose and dense jointly (run_slug has one default): {str(ds.slug_chosen_option.values)}, "
                     f"{float(ds.slug_chosen_n_elements):.0f} elements, CFL {float(ds.slug_chosen_cfl):g}, "
                     f"{float(ds.slug_chosen_wall_time):.3f} s for both, max error {float(ds.slug_chosen_max_rel_error):.2e}; "
                     f"the library default {'is' if int(ds.slug_library_default_is_chosen) else 'is NOT'} this choice")
    if "candidate" in ds.dims:
        lines += ["", "Candidates off the ladder (and the library defaults, '<-'), errors against the ladder's reference:"]
        for i in range(ds.sizes["candidate"]):
            lines.append(f"  {str(ds.candidate.values[i]):36s} n={float(ds.candidate_n_elements.values[i]):6.0f} "
                         f"merge_dt={float(ds.candidate_merge_dt.values[i]):8.2g} t={float(ds.candidate_wall_time.values[i]):7.3f} s "
                         f"max err={float(ds.candidate_max_rel_error.values[i]):9.2e} ({ds.candidate_worst_quantity.values[i]})"
                         + ("  <- library defaults" if int(ds.candidate_is_library_default.values[i]) else ""))
    return "\n".join(lines)


def skip_table(ds):
    """The skip entries: time with and without the shortcut, speed-up, largest QoI change."""
    if "skip" not in ds.dims:
        return "(no skip study)"
    head = (f"{'shortcut':34s} {'with [s]':>9s} {'without [s]':>11s} {'speed-up':>8s} {'steps w/wo':>19s} "
            f"{'max dQoI':>9s} {'(quantity)':18s} method")
    lines = ["What a scene skips: time with and without the shortcut and the largest relative QoI change "
             "(trusted quantities)", "", head, "-" * len(head)]
    for i, name in enumerate(ds.skip.values):
        s = ds.isel(skip=i)
        steps = f"{_fmt(float(s.skip_steps_with), '.0f')}/{_fmt(float(s.skip_steps_without), '.0f')}"
        extra = ""
        if np.isfinite(float(s.skip_elements_avoided)):
            extra = f"; {int(s.skip_elements_avoided)} elements avoided"
        note = str(s.skip_note.values)
        arg = str(s.skip_qoi_change_argmax.values) if "skip_qoi_change_argmax" in s else ""
        arg = "" if float(s.skip_qoi_change_max) == 0.0 else arg
        lines.append(f"{str(name):34s} {_fmt(float(s.skip_time_with), '9.3f'):>9s} {_fmt(float(s.skip_time_without), '11.3f'):>11s} "
                     f"{_fmt(float(s.skip_speedup), '8.2f'):>8s} {steps:>19s} {_fmt(float(s.skip_qoi_change_max), '9.2e'):>9s} "
                     f"{arg:18s} "
                     f"{str(s.skip_method.values)}{extra}" + (f"; {note}" if note else ""))
    return "\n".join(lines)


def full_report(ds):
    """All tables, as printed by the benchmark script and written next to the figures."""
    parts = [f"sandsim {ds.attrs.get('sandsim_version', '?')} work-precision study "
             f"({'quick' if int(ds.attrs.get('quick', 0)) else 'full'}, {int(ds.attrs.get('repeats', 1))} repeat(s), "
             f"{ds.attrs.get('cpu_count', '?')} CPU(s)); total {float(ds.attrs.get('total_wall_time_s', math.nan)):.0f} s",
             work_precision_table(ds), orders_table(ds), defaults_table(ds), skip_table(ds)]
    return "\n\n".join(parts) + "\n"
