"""What a scene skips: the time each shortcut saves and the change in the quantities of interest it causes.

:func:`run_skip_study` measures each shortcut a scene takes: all stand-offs
from one run, the stop criteria, element merging, recording only what was
asked, the implicit Bagnold update, free flight, and the bodies a scene does
not model.  Where the "without" run is impractically slow (charges without
merging) a time-limited comparison is made and labelled so.  Runs without a
scene's stop criterion call the scene with ``stop="time"`` and a fixed
``t_end``; its set-up and post-processing are the same.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ... import SolverSettings
from .cases import BaseSizes, case_kwargs, log_line, median_call, scaled_count
from .families import STANDOFFS, family_quantities, qoi_values, quantity_label
from .references import fitted_exponent, relative_change

CHARGE_FIXED_END = 5.0e-3
"""Fixed end time [s] of the charge runs *without* a stop criterion: the
output window ``run_charge`` pre-allocates (5 ms), i.e. what one would run to
if the scene could not tell when its gauges are done."""

SLUG_FIXED_END_FACTOR = 3.0
"""Slug runs without the stop criterion end at this multiple of the larger
pulse time scale (Eq. C.4 or an elastic round trip): the window ``run_slug``
pre-allocates for its output."""

CHARGE_SNAPSHOTS = 40
"""Snapshots a charge run records when not told otherwise (``run_charge``'s ``n_snapshots``): the
"without" run of the snapshot skip entry."""

MERGE_OFF_WINDOW = 0.6e-3
"""Charges with and without element merging are compared up to this time [s]
(the wet shell reaches the 0.1 m gauge at ≈ 0.5 ms): without merging the full
run costs millions of steps."""


def slug_pulse_time_scale(sand, mass_per_area, v0):
    """The larger of the slug's two pulse time scales [s], Eq. C.4 (loose sand) and an elastic round trip 2L/c.

    The same scales as ``run_slug`` sizes its output window with (three times the larger).
    """
    length = mass_per_area / sand.smeared_density
    c_elastic = math.sqrt(sand.kappa / (sand.rho_crit * sand.rho_solid + (1 - sand.rho_crit) * sand.pore_fluid_density))
    t_c4 = mass_per_area * (1.0 - sand.rho_init / sand.rho_crit) / (v0 * sand.smeared_density)
    return max(t_c4, 2.0 * length / c_elastic)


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
    * ``implicit_stiffness_wet``: the wet shell with the sand's elastic stress
      and q implicit (merge_dt 1e-7 s / scale) vs the explicit update at the
      level's default floor.
    * ``free_flight_<slug>``: loose, non-compressing, unstressed elements skip
      the constitutive update vs every element updated every step.
    * ``structural_*``: bodies a scene does not model (no gas for the slug, no
      air around a sand shell, no sand for the bare charge): element counts
      avoided and a lower-bound time estimate (time × (n + avoided)/n, same steps).

    Full study: charges at the paper mesh (scale 1), slugs at 120 elements (library CFL); quick
    mode: charges at scale 1/4, slugs at 60.
    """
    from ... import SAND_SECTION4, run_charge, run_slug
    from ...scenes.charge import IMPLICIT_WET_MERGE_DT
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
            kw["n_elements_air"] = scaled_count(sizes.air(over["standoffs"]), scale)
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
            base_cache[name] = median_call(charge_call(fams[name]), repeats)
        return base_cache[name]

    # (a) all stand-offs from one run
    for name in charges:
        fam = fams[name]
        t_with, ds_all = base_charge(name)
        per = []
        for s in STANDOFFS:
            per.append(median_call(charge_call(fam, standoffs=[s]), repeats))
        t_without = sum(t for t, _ in per)
        single = {}
        for (_, d) in per:
            single.update(qoi_values(fam, d))
        entries.append(SkipResult(
            f"standoffs_one_run_{name}", name, f"{len(STANDOFFS)} stand-offs from one run vs one run per stand-off",
            "measured", t_with, t_without, ds_all.attrs["n_steps"], sum(d.attrs["n_steps"] for _, d in per),
            changes=_changes(single, qoi_values(fam, ds_all))))
        log_line(log, f"[skip] {entries[-1].name}: {t_with:.2f} s vs {t_without:.2f} s")

    # (b) stop criteria
    for name in slugs:
        fam = fams[name]
        t_with, ds_with = median_call(slug_call(fam), repeats)
        sand = SAND_SECTION4.replace(rho_init=fam.params["rho_init"], e=fam.params["e"])
        t_fixed = SLUG_FIXED_END_FACTOR * slug_pulse_time_scale(sand, DEFAULT_MASS_PER_AREA, fam.params["v0"])
        t_without, ds_without = median_call(slug_call(fam, stop="time", t_end=t_fixed), repeats)
        entries.append(SkipResult(
            f"stop_criterion_{name}", name,
            f"stop when the slug has left the target for good (t = {ds_with.attrs['t_end']:.3g} s) "
            f"vs a fixed end at {t_fixed:.3g} s", "measured", t_with, t_without, ds_with.attrs["n_steps"],
            ds_without.attrs["n_steps"], changes=_changes(qoi_values(fam, ds_without), qoi_values(fam, ds_with))))
        log_line(log, f"[skip] {entries[-1].name}: {t_with:.3f} s vs {t_without:.3f} s")
    for name in charges:
        fam = fams[name]
        t_with, ds_with = base_charge(name)
        t_without, ds_without = median_call(charge_call(fam, stop="time", t_end=CHARGE_FIXED_END), repeats)
        if name == "bare":
            what = "positive phase over at every gauge"
        else:
            what = "sand's trailing edge past the farthest gauge"
        entries.append(SkipResult(
            f"stop_criterion_{name}", name,
            f"stop when the {what} (t = {ds_with.attrs['t_end'] * 1e3:.2f} ms) vs a fixed end at "
            f"{CHARGE_FIXED_END * 1e3:g} ms", "measured", t_with, t_without, ds_with.attrs["n_steps"],
            ds_without.attrs["n_steps"], changes=_changes(qoi_values(fam, ds_without), qoi_values(fam, ds_with))))
        log_line(log, f"[skip] {entries[-1].name}: {t_with:.2f} s vs {t_without:.2f} s")

    # (c) element merging (time-limited), and extrapolated from the merge_dt ladder
    for name in [n for n in charges if n != "bare"]:
        fam = fams[name]
        window = dict(stop="time", t_end=MERGE_OFF_WINDOW)
        t_with, ds_with = median_call(charge_call(fam, **window), repeats)
        off = fam.default_option.settings(SolverSettings(merge_dt=0.0))
        t_without, ds_without = median_call(charge_call(fam, settings=off, **window), repeats)
        a, b = qoi_values(fam, ds_with), qoi_values(fam, ds_without)
        ch = _changes(a, b)
        ch = {k: v for k, v in ch.items() if np.isfinite(a[k]) and np.isfinite(b[k]) and b[k] != 0.0}
        mom = float(relative_change(float(ds_with["sand_momentum"]), float(ds_without["sand_momentum"])))
        entries.append(SkipResult(
            f"merging_{name}", name,
            f"merge thinning elements (merge_dt {ds_with.attrs['merge_dt']:g} s) vs never; both run to "
            f"{MERGE_OFF_WINDOW * 1e3:g} ms only", f"time-limited ({MERGE_OFF_WINDOW * 1e3:g} ms)", t_with, t_without,
            ds_with.attrs["n_steps"], ds_without.attrs["n_steps"], changes=ch,
            note=f"{int(ds_with.attrs['n_merges'])} merges; sand momentum changes by {mom:.2e}; QoIs defined by "
                 f"{MERGE_OFF_WINDOW * 1e3:g} ms only (the nearest gauge, partial impulse)"))
        log_line(log, f"[skip] {entries[-1].name}: {t_with:.2f} s vs {t_without:.2f} s")
        if ladder_raw is not None:
            merge_opts = [o for o in fam.options if o.merge_dt is not None and o.merge_rule == "fixed"]
            merge_opts.append(fam.default_option)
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
                    f"merging_extrapolated_{name}", name,
                    f"QoI change of merge_dt {DEFAULT_MERGE_DT:g} s from merge_dt -> 0, "
                    f"linear fit over merge_dt {', '.join(f'{d:g}' for d in dts[:3])} s at the default level",
                    "extrapolated (QoIs only)", base["wall_time"], math.nan, base["n_steps"], math.nan,
                    changes={lab: float(relative_change(base["values"][c], q0[c])) for c, lab in enumerate(labels)},
                    note=f"steps ~ merge_dt^{steps_fit:.2f} over merge_dt {', '.join(f'{d:g}' for d in dts)} s"))

    # (d) record only what was asked
    for name in [n for n in ("loose_slug",) if n in fams]:
        fam = fams[name]
        t_with, ds_with = median_call(slug_call(fam), repeats)
        t_without, ds_without = median_call(slug_call(fam, record_profiles=True), repeats)
        entries.append(SkipResult(
            f"record_profiles_{name}", name, "record_profiles=False vs True (velocity/density snapshots)", "measured",
            t_with, t_without, ds_with.attrs["n_steps"], ds_without.attrs["n_steps"],
            changes=_changes(qoi_values(fam, ds_without), qoi_values(fam, ds_with))))
    snapshots_default = CHARGE_SNAPSHOTS
    for name in [n for n in ("wet", "bare") if n in fams]:
        fam = fams[name]
        t_with, ds_with = base_charge(name)
        t_without, ds_without = median_call(charge_call(fam, n_snapshots=snapshots_default), repeats)
        entries.append(SkipResult(
            f"snapshots_{name}", name, f"n_snapshots=0 vs {snapshots_default} (the scene default)", "measured",
            t_with, t_without, ds_with.attrs["n_steps"], ds_without.attrs["n_steps"],
            changes=_changes(qoi_values(fam, ds_without), qoi_values(fam, ds_with))))

    # (e) implicit Bagnold: the slug's cure for elements that collapse the time step;
    # free flight: no constitutive update for loose elements that neither compress nor carry stress
    for name in slugs:
        fam = fams[name]
        t_with, ds_with = median_call(slug_call(fam), repeats)
        base = case_kwargs(fam, fam.default_option, slug_scale, sizes)["settings"]
        t_without, ds_without = median_call(slug_call(fam, settings=base.replace(implicit_bagnold=False)), repeats)
        entries.append(SkipResult(
            f"implicit_bagnold_{name}", name, "implicit Bagnold velocity update vs explicit (viscous step limit)",
            "measured", t_with, t_without, ds_with.attrs["n_steps"], ds_without.attrs["n_steps"],
            changes=_changes(qoi_values(fam, ds_without), qoi_values(fam, ds_with))))
        t_without, ds_without = median_call(slug_call(fam, settings=base.replace(skip_free_flight=False)), repeats)
        entries.append(SkipResult(
            f"free_flight_{name}", name, "no constitutive update for loose elements that neither compress nor carry "
            "stress (far from rho_crit) vs updating every element every step", "measured", t_with, t_without,
            ds_with.attrs["n_steps"], ds_without.attrs["n_steps"],
            changes=_changes(qoi_values(fam, ds_without), qoi_values(fam, ds_with))))

    # the wet shell's implicit stiffness: lifts the elastic limit of its consolidated sand
    if "wet" in fams:
        fam = fams["wet"]
        t_without, ds_without = base_charge("wet")
        settings = case_kwargs(fam, default_opt(fam), scale, sizes)["settings"].replace(
            implicit_stiffness=True, merge_dt=IMPLICIT_WET_MERGE_DT / scale)
        t_with, ds_with = median_call(charge_call(fam, settings=settings), repeats)
        entries.append(SkipResult(
            "implicit_stiffness_wet", "wet", f"the sand's elastic stress and q implicit, merge_dt "
            f"{IMPLICIT_WET_MERGE_DT / scale:g} s vs explicit at the level's default floor", "measured",
            t_with, t_without, ds_with.attrs["n_steps"], ds_without.attrs["n_steps"],
            changes=_changes(qoi_values(fam, ds_without), qoi_values(fam, ds_with))))

    # (f) structural: bodies a scene does not model
    geo = sizes.air_geometry()
    spacing = (geo["r_outer"] - geo["r_charge"]) / sizes.air()
    for name in slugs:
        fam = fams[name]
        t_with, ds_with = median_call(slug_call(fam), 1)
        avoided = int(math.ceil(float(ds_with.attrs["slug_length"]) / spacing))
        n = int(ds_with.attrs["n_elements"])
        entries.append(SkipResult(
            f"structural_no_gas_{name}", name, "no gas body: the slug flies in vacuum (section 4)",
            "estimated (lower bound)",
            t_with, t_with * (n + avoided) / n, ds_with.attrs["n_steps"], ds_with.attrs["n_steps"], avoided,
            note=f"an air column of the slug's length at the bare charge's air spacing ({spacing * 1e3:.2f} mm) "
                 "would add these elements; the section 4 model has none"))
    for name in charges:
        fam = fams[name]
        t_with, ds_with = base_charge(name)
        n = int(ds_with.attrs["n_elements"])
        if name == "bare":
            avoided = scaled_count(sizes.sand, scale)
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

    def arr(data, units, long_name):
        return xr.DataArray(np.asarray(data), dims=D, attrs=dict(units=units, long_name=long_name))

    t_with = np.array([e.time_with for e in entries], dtype=float)
    t_without = np.array([e.time_without for e in entries], dtype=float)
    return xr.Dataset(dict(
        skip_time_with=arr(t_with, "s", "median wall time with the shortcut (the scene as it runs)"),
        skip_time_without=arr(t_without, "s", "median wall time without it (see skip_method)"),
        skip_speedup=arr(t_without / t_with, "1", "time without over time with"),
        skip_steps_with=arr([e.steps_with for e in entries], "1", "steps with the shortcut"),
        skip_steps_without=arr([e.steps_without for e in entries], "1", "steps without it"),
        skip_elements_avoided=arr([e.elements_avoided for e in entries], "1",
                                  "elements not modelled (structural entries)"),
        skip_qoi_change=xr.DataArray(change, dims=("skip", "quantity"), attrs=dict(
            units="1",
            long_name="relative change of each QoI caused by the shortcut, |q_without - q_with| / |q_with|")),
        skip_qoi_change_max=arr(change_max, "1", "largest skip_qoi_change over the family's trusted quantities"),
    ), coords=dict(
        skip=xr.DataArray([e.name for e in entries], dims=D, attrs=dict(long_name="shortcut")),
        skip_family=xr.DataArray([e.family for e in entries], dims=D, attrs=dict(long_name="family")),
        skip_description=xr.DataArray([e.description for e in entries], dims=D,
                                      attrs=dict(long_name="with vs without")),
        skip_method=xr.DataArray([e.method for e in entries], dims=D,
                                 attrs=dict(long_name="how 'without' was obtained")),
        skip_note=xr.DataArray([e.note for e in entries], dims=D, attrs=dict(long_name="remarks")),
        skip_qoi_change_argmax=xr.DataArray(change_argmax, dims=D,
                                            attrs=dict(long_name="the quantity of skip_qoi_change_max")),
    ))
