"""Families of the work-precision study, their option sets and quantities of interest.

Seven *families* (:func:`study_families`): the loose slug (ρ̄_init = 0.1,
e = 0.9, v0 = 500 m s-1), the dense slug (0.6, 0.01, 500), the dry, wet and
bare charges (all stand-offs of :data:`STANDOFFS` from one run) and the Sod and
Noh problems for the gas solver.  Each family is run on a *ladder* of levels
that double the element count, ``scale = 2**k`` times the paper's mesh
(slug: 120 ``n_elements``; charges: 100 ``n_elements_gas`` with 400
``n_elements_sand``, or with ~1 mm air elements for the bare charge; Sod/Noh:
:data:`GAS_N_ELEMENTS`), for several *option sets* (:class:`OptionSet`) that
trade speed for accuracy: the CFL number, the artificial-viscosity
coefficients, the merge floor ``merge_dt`` and the implicit Bagnold update.
Options that cost much more than the default stop at a coarser top level
(``OptionSet.max_scale``); the docstring of :func:`study_families` says which
and why.

Quantities of interest (QoIs, :func:`family_quantities`): slug ``I_ratio``,
``p_plateau``, ``p_peak`` (after the impact transient), ``t_pulse``, and
``p_impact`` (the impact spike: reported, never chosen on, ``REPORTED_QOIS``); charges ``t_arrival``, ``I_s``,
``p_d_peak``, ``p_s_peak`` per stand-off and, for the bare charge,
``p_so_peak``, ``i_so``, ``t_so_arrival``.  The charge peaks are the scene's
true peaks (the gauge element's state sampled every step, not an
output-interval average), so they can be compared with references sampled as
peaks: the bare family's ``p_so_peak``, ``t_arrival`` and ``i_so`` are
verified against an independent finite-volume solution
(:data:`~sandsim.quality.work_precision.references.EXTERNAL_REFERENCES`), its
ladder's Richardson estimate reported beside it.  Sod and Noh the relative L1 error
of the density against the exact solution
(:func:`~sandsim.quality.work_precision.references.gas_density_error`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

STANDOFFS = (0.1, 0.2, 0.3, 0.5, 0.7, 0.9)
"""Stand-offs [m] of the charge families (the paper's, all from one run)."""

VERIFICATION_FAMILIES = ("sod", "noh")
"""Gas-solver verification problems: their L1 error is reported, no scene default is chosen."""

SLUG_QOIS = ("I_ratio", "p_plateau", "p_peak", "t_pulse", "p_impact")
REPORTED_QOIS = ("p_impact",)
"""QoIs that are reported but never trusted for a choice: the slug's impact spike grows
without bound under refinement (the continuum's integrable singularity at impact)."""
SHELL_REPORTED_QOIS = ("p_s_peak",)
"""The sand shells' QoIs reported but never chosen on: the static-pressure peak rings with the
consolidated shell and is gauge noise in dilute sand (it moves 3-135 % between meshes and, at a
few stations, its finest levels agree by chance, 0.2 % of p_d there)."""


def reported_only(family, quantity):
    """Whether ``quantity`` (a QoI name, no stand-off) of ``family`` is reported but never chosen on."""
    if quantity in REPORTED_QOIS:
        return True
    return family.kind == "charge" and family.params.get("shell") != "bare" and quantity in SHELL_REPORTED_QOIS
CHARGE_QOIS = ("t_arrival", "I_s", "p_d_peak", "p_s_peak")
BARE_QOIS = CHARGE_QOIS + ("p_so_peak", "i_so", "t_so_arrival")
GAS_QOIS = ("L1_density",)

QOI_UNITS = dict(I_ratio="1", p_plateau="Pa", p_peak="Pa", t_pulse="s", p_impact="Pa", t_arrival="s", I_s="Pa s",
                 p_d_peak="Pa", p_s_peak="Pa", p_so_peak="Pa", i_so="Pa s", t_so_arrival="s", L1_density="1")

GAS_N_ELEMENTS = 200
"""Elements of the Sod and Noh problems at ladder scale 1."""
GAS_T_END = dict(sod=0.2, noh=0.6)
"""End times [s] of the Sod and Noh problems (the classical ones; their exact solutions are compared there)."""


@dataclass(frozen=True)
class OptionSet:
    """One set of solver options; ``None`` keeps the scene's default.

    name : short label (the ``option`` coordinate)
    description : what it changes
    cfl : CFL number; implicit_bagnold : slug velocity update
    implicit_stiffness : the sand shells' elastic stress and q implicit (``SolverSettings.implicit_stiffness``)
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
    implicit_stiffness: bool | None = None
    merge_dt: float | None = None
    merge_rule: str = "scaled"
    viscosity: tuple | None = None
    max_scale: float | None = None

    def settings(self, base):
        """``base`` (the scene's default :class:`SolverSettings`) with this option's CFL and implicit updates."""
        changes = {}
        if self.cfl is not None:
            changes["cfl"] = self.cfl
        if self.implicit_bagnold is not None:
            changes["implicit_bagnold"] = self.implicit_bagnold
        if self.implicit_stiffness is not None:
            changes["implicit_stiffness"] = self.implicit_stiffness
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
      default (the library's CFL 0.5, implicit Bagnold), CFL 0.25, CFL 0.9 and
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
      (to scale 2), wet/dry only.  The wet shell adds ``implicit_stiffness``: the
      sand's elastic stress and q implicit, with the merge floor 1e-7 s at scale 1
      scaled as 1/scale (the new solver beside today's on the same axes).
    * Sod and Noh: 50 → 1600 elements (scales 1/4 … 8 of the default 200),
      options default, CFL 0.25, CFL 0.9, viscosity (0.1, 1.0).

    Quick mode (CI): three levels per family (the minimum for a Richardson
    estimate), the finest being the paper's mesh, and two or three option
    sets per family.
    """
    from ...scenes.charge import CHARGE_GAS_VISCOSITY, DEFAULT_MESH, IMPLICIT_WET_MERGE_DT, PAPER_N_ELEMENTS_GAS
    from ...scenes.slug import PAPER_N_ELEMENTS

    gas_visc = CHARGE_GAS_VISCOSITY
    low_visc = (0.5 * gas_visc.linear, 0.5 * gas_visc.quadratic)
    default_desc = "library defaults"
    if quick:
        slug_scales = (0.25, 0.5, 1.0)
        charge_scales = (0.25, 0.5, 1.0)
        gas_scales = (0.25, 0.5, 1.0)
        slug_opts = (OptionSet("default", "library defaults (CFL 0.5)"), OptionSet("cfl_0.9", "CFL 0.9", cfl=0.9),
                     OptionSet("explicit_bagnold", "explicit Bagnold update", implicit_bagnold=False))
        sand_opts = (OptionSet("default", "charges: merge_dt scaled 1/scale (the library value at scale 1)"),
                     OptionSet("merge_5e-8", "fixed merge_dt 5e-8 s", merge_dt=5e-8, merge_rule="fixed"))
        wet_opts = sand_opts
        bare_opts = (OptionSet("default", default_desc), OptionSet("cfl_0.9", "CFL 0.9", cfl=0.9))
        gas_opts = (OptionSet("default", default_desc), OptionSet("cfl_0.9", "CFL 0.9", cfl=0.9))
        loose_opts = slug_opts
    else:
        slug_scales = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
        charge_scales = (0.25, 0.5, 1.0, 2.0, 4.0)
        gas_scales = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)

        def common(top):
            return (OptionSet("cfl_0.25", "CFL 0.25", cfl=0.25, max_scale=top),
                    OptionSet("cfl_0.9", "CFL 0.9", cfl=0.9, max_scale=top))

        explicit = "explicit Bagnold update (loose slug: O(n^2) steps, to 240 elements)"
        slug_opts = (OptionSet("default", "library defaults (CFL 0.5)"),
                     OptionSet("cfl_0.25", "CFL 0.25 (the former library setting)", cfl=0.25),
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
        wet_opts = sand_opts + (
            OptionSet("implicit_stiffness", f"elastic stress and q of the sand implicit, merge_dt "
                      f"{IMPLICIT_WET_MERGE_DT:g} s / scale", implicit_stiffness=True,
                      merge_dt=IMPLICIT_WET_MERGE_DT),)
        gas_opts = (OptionSet("default", default_desc),) + common(None) + (
            OptionSet("viscosity_low", f"artificial viscosity ({low_visc[0]:g}, {low_visc[1]:g})", viscosity=low_visc),)
    n_slug = PAPER_N_ELEMENTS
    bare_mesh = DEFAULT_MESH["bare"]
    return (
        Family("loose_slug", "slug", dict(rho_init=0.1, e=0.9, v0=500.0), slug_scales, loose_opts,
               description=f"slug rho_init=0.1, e=0.9, v0=500 m/s (scale 1: {n_slug} elements)", analytic=True),
        Family("dense_slug", "slug", dict(rho_init=0.6, e=0.01, v0=500.0), slug_scales, slug_opts,
               description=f"slug rho_init=0.6, e=0.01, v0=500 m/s (scale 1: {n_slug} elements)"),
        Family("dry", "charge", dict(shell="dry"), charge_scales, sand_opts, description="dry sand shell"),
        Family("wet", "charge", dict(shell="wet"), charge_scales, wet_opts, description="wet sand shell"),
        Family("bare", "charge", dict(shell="bare"), charge_scales, bare_opts,
               description=f"bare charge in air (scale 1: the paper's {PAPER_N_ELEMENTS_GAS} gas, 1 mm air; library "
                           f"default {bare_mesh.n_elements_gas} gas, {bare_mesh.air_spacing * 1e3:g} mm air, "
                           f"merge_dt {bare_mesh.merge_dt:g} s)"),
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


def qoi_values(family, ds, standoffs=STANDOFFS):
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
