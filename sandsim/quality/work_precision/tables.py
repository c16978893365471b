"""Tables of the work-precision study (plain text): errors at the defaults, orders, the choice, the skips."""

from __future__ import annotations

import math

import numpy as np

from .defaults import SELECTION_MARGIN, TIME_TIE
from .families import VERIFICATION_FAMILIES
from .references import (
    DEFAULT_TOLERANCE,
    STATUS_EXTERNAL,
    TRUST_LARGE_CORRECTION,
    TRUST_NOISE,
    TRUST_UNRESOLVED,
)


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
        head = (f"{'family':11s} {'n_el':>6s} {'cfl':>5s} {'merge_dt':>8s} {'time [s]':>9s} {'steps':>8s}  "
                "errors per QoI")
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
            lines.append(f"{fam:11s} {float(ds.candidate_n_elements.values[i]):6.0f} "
                         f"{float(ds.candidate_cfl.values[i]):5.2f} "
                         f"{float(ds.candidate_merge_dt.values[i]):8.2g} "
                         f"{float(ds.candidate_wall_time.values[i]):9.3f} "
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
            extra = "; vs App. C: " + ", ".join(f"{ds.quantity.values[c]}={an[c]:.2e}"
                                                for c in np.nonzero(np.isfinite(an))[0])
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


def reference_table(ds):
    """Quantities with an independent reference: it, the ladder's Richardson estimate, and the library
    default's error against each (the second a reported column only)."""
    if "reference_richardson" not in ds:
        return ""
    external = ds.reference_status.values == STATUS_EXTERNAL
    if not np.any(external):
        return ""
    lines = ["Independent references (reference_status 4) and the ladder's own Richardson estimate; errors of the "
             "library defaults against each", ""]
    head = (f"{'family':8s} {'quantity':18s} {'reference':>12s} {'Richardson':>12s} {'R/ref-1':>9s} "
            f"{'err(ref)':>9s} {'err(R)':>9s}")
    lines += [head, "-" * len(head)]
    for i, fam in enumerate(ds.family.values):
        lib = None
        if "candidate" in ds.dims:
            rows = np.nonzero((ds.candidate_family.values == fam) & (ds.candidate_is_library_default.values == 1))[0]
            lib = int(rows[0]) if rows.size else None
        for c in np.nonzero(external[i])[0]:
            r, rr = float(ds.reference.values[i, c]), float(ds.reference_richardson.values[i, c])
            e = e_r = math.nan
            if lib is not None:
                e = float(ds.candidate_rel_error.values[lib, c])
                if "candidate_rel_error_richardson" in ds:
                    e_r = float(ds.candidate_rel_error_richardson.values[lib, c])
            lines.append(f"{str(fam):8s} {str(ds.quantity.values[c]):18s} {r:12.5g} {rr:12.5g} "
                         f"{_fmt(rr / r - 1.0, '+.2e'):>9s} {_fmt(e, '.2e'):>9s} {_fmt(e_r, '.2e'):>9s}")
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
             f"set; or a candidate mesh); cases within {TIME_TIE:g}x of the cheapest time are tied and the most "
             "accurate wins", ""]
    head = (f"{'family':11s} {'option':34s} {'n_el':>6s} {'cfl':>4s} {'merge_dt':>8s} {'time [s]':>9s} "
            f"{'max err':>9s} {'ok':>3s} | {'lib. default: time':>18s} {'max err':>9s} {'= lib.':>6s}  untrusted")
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
                     f"{'yes' if int(c.chosen_within_tolerance) else 'NO':>3s} | "
                     f"{float(c.library_default_wall_time):18.3f} "
                     f"{float(c.library_default_max_rel_error):9.2e} {is_lib:>6s}  "
                     + (", ".join(untr) if untr else "-"))
    if "slug_chosen_option" in ds:
        lines.append(f"slug scene, loose and dense jointly (run_slug has one default): "
                     f"{str(ds.slug_chosen_option.values)}, "
                     f"{float(ds.slug_chosen_n_elements):.0f} elements, CFL {float(ds.slug_chosen_cfl):g}, "
                     f"{float(ds.slug_chosen_wall_time):.3f} s for both, "
                     f"max error {float(ds.slug_chosen_max_rel_error):.2e}; "
                     f"the library default {'is' if int(ds.slug_library_default_is_chosen) else 'is NOT'} this choice")
    if "candidate" in ds.dims:
        lines += ["", "Candidates off the ladder (and the library defaults, '<-'), errors against the ladder's "
                      "reference:"]
        for i in range(ds.sizes["candidate"]):
            lines.append(f"  {str(ds.candidate.values[i]):36s} n={float(ds.candidate_n_elements.values[i]):6.0f} "
                         f"merge_dt={float(ds.candidate_merge_dt.values[i]):8.2g} "
                         f"t={float(ds.candidate_wall_time.values[i]):7.3f} s "
                         f"max err={float(ds.candidate_max_rel_error.values[i]):9.2e} "
                         f"({ds.candidate_worst_quantity.values[i]})"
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
        lines.append(f"{str(name):34s} {_fmt(float(s.skip_time_with), '9.3f'):>9s} "
                     f"{_fmt(float(s.skip_time_without), '11.3f'):>11s} "
                     f"{_fmt(float(s.skip_speedup), '8.2f'):>8s} {steps:>19s} "
                     f"{_fmt(float(s.skip_qoi_change_max), '9.2e'):>9s} "
                     f"{arg:18s} "
                     f"{str(s.skip_method.values)}{extra}" + (f"; {note}" if note else ""))
    return "\n".join(lines)


def full_report(ds):
    """All tables, as printed by the work-precision script and written next to the figures."""
    parts = [f"sandsim {ds.attrs.get('sandsim_version', '?')} work-precision study "
             f"({'quick' if int(ds.attrs.get('quick', 0)) else 'full'}, {int(ds.attrs.get('repeats', 1))} repeat(s), "
             f"{ds.attrs.get('cpu_count', '?')} CPU(s)); "
             f"total {float(ds.attrs.get('total_wall_time_s', math.nan)):.0f} s",
             work_precision_table(ds), reference_table(ds), orders_table(ds), defaults_table(ds), skip_table(ds)]
    return "\n\n".join(p for p in parts if p) + "\n"
