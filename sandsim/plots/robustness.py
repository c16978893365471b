"""Figure of the robustness (stability) matrix (:mod:`sandsim.quality.robustness`).

:func:`robustness_matrix` draws one row per scene and swept input, one box per
value: green = pass, orange = clear-error, red = fail.  Each box names the
value and gives the run's energy balance error (pass), the error type
(clear-error) or the first words of the failure.  Corner combinations are
numbered (C1, C2, ...) and listed under the matrix.  The title gives the
pass fraction and the largest |energy error|.  Nothing is shown or written
and pyplot's global state is not touched.
"""

from __future__ import annotations

import textwrap

import numpy as np

from ..quality.robustness import CLEAR_ERROR, FAIL, PASS

STATUS_COLORS = {PASS: "#4daf4a", CLEAR_ERROR: "#ff9f1c", FAIL: "#d62728"}
STATUS_TEXT = {PASS: "pass", CLEAR_ERROR: "clear-error", FAIL: "fail"}


def _short_error(message):
    """'SolverError', 'ValueError' etc. from 'SolverError: ...', plus its key words."""
    head, _, rest = str(message).partition(":")
    rest = rest.strip()
    for key, short in (("collapsed", "dt collapse"), ("inverted", "inverted"), ("negative specific", "neg. energy"),
                       ("non-finite", "NaN/Inf"), ("time limit", "t_end"), ("step limit", "max_steps"),
                       ("outside the valid range", "out of range"), ("buffer", "buffer")):
        if key in rest:
            return f"{head}\n{short}"
    return f"{head}\n{textwrap.shorten(rest, 18, placeholder='…')}"


def _short_reason(reason):
    reason = str(reason)
    if reason.startswith("timeout"):
        return "timeout"
    if "energy balance error" in reason:
        return "energy error"
    if "non-finite" in reason:
        return "NaN/Inf"
    if "mass" in reason:
        return "mass"
    if "died" in reason:
        return "crash"
    if reason.startswith("unexpected"):
        return reason.split(":")[0].replace("unexpected ", "")
    return textwrap.shorten(reason, 14, placeholder="…")


def robustness_matrix(ds, width=None):
    """The matrix figure of a robustness dataset (``sandsim.quality.robustness.to_dataset``)."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch, Rectangle

    rows = [str(r) for r in ds.axis_label.values]
    n_rows = len(rows)
    row_of = ds.row.values.astype(int)
    n_cols = max(int(np.sum(row_of == j)) for j in range(n_rows))
    fig_w = width or max(9.5, 2.4 + 1.05 * n_cols)
    corners = []
    corner_cells = [i for i in range(ds.sizes["cell"]) if str(ds.axis_name.values[i]) == "corner"]
    n_foot = len(corner_cells)
    matrix_h = 0.42 * n_rows
    foot_h = 0.14 * (n_foot + 2) + 0.35
    fig_h = matrix_h + foot_h + 0.7
    fig = Figure(figsize=(fig_w, fig_h), layout="constrained")
    ax, foot_ax = fig.subplots(2, 1, height_ratios=[matrix_h, foot_h])
    energy = ds.energy_balance_error.values
    for j in range(n_rows):
        cells = np.nonzero(row_of == j)[0]
        for col, i in enumerate(cells):
            code = int(ds.status_code.values[i])
            ax.add_patch(Rectangle((col, n_rows - 1 - j), 0.94, 0.88, facecolor=STATUS_COLORS[code],
                                   edgecolor="white", alpha=0.85))
            axis = str(ds.axis_name.values[i])
            if axis == "corner":
                corners.append(i)
                name = f"C{len(corners)}"
            elif axis == "baseline":
                name = "defaults"
            else:
                name = str(ds.label.values[i])
            if code == PASS:
                detail = f"ΔE {energy[i]:+.1e}"
            elif code == CLEAR_ERROR:
                detail = _short_error(ds.message.values[i])
            else:
                detail = _short_reason(ds.reason.values[i])
                if np.isfinite(energy[i]):
                    detail += f"\nΔE {energy[i]:+.1e}"
            ax.text(col + 0.47, n_rows - 1 - j + 0.62, name, ha="center", va="center", fontsize=7.2,
                    fontweight="bold")
            ax.text(col + 0.47, n_rows - 1 - j + 0.3, detail, ha="center", va="center", fontsize=5.6,
                    linespacing=0.95)
    ax.set_xlim(-0.05, n_cols)
    ax.set_ylim(-0.05, n_rows)
    ax.set_yticks(np.arange(n_rows) + 0.44)
    ax.set_yticklabels(rows[::-1], fontsize=7.5)
    ax.set_xticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)
    ax.tick_params(length=0)
    n = ds.sizes["cell"]
    title = (f"Robustness matrix: {ds.attrs['n_pass']}/{n} pass ({100 * ds.attrs['pass_fraction']:.1f} %), "
             f"{ds.attrs['n_clear_error']} clear-error, {ds.attrs['n_fail']} fail\n"
             f"largest |energy error| {abs(ds.attrs['max_abs_energy_error']):.3g} at "
             f"{textwrap.shorten(str(ds.attrs['max_abs_energy_error_cell']), 90, placeholder='…')}")
    ax.set_title(title, fontsize=9)
    handles = [Patch(color=STATUS_COLORS[c], label=STATUS_TEXT[c]) for c in (PASS, CLEAR_ERROR, FAIL)]
    foot_ax.axis("off")
    foot_ax.legend(handles=handles, loc="upper right", ncol=3, fontsize=7.5, frameon=False)
    foot = ["ΔE: energy_balance_error (fraction of the initial energy). One-at-a-time sweeps around each "
            "paper-mesh baseline (slug ρ̄_init=0.1, e=0.9, v0=500 m/s, 120 elements, CFL 0.5; charges 100 gas + "
            "400 sand or 1 mm air, merge floor 2e-8 s);",
            "factors multiply the baseline κ, D or element counts. Wall-clock guard per cell: "
            f"{_guard(ds)}."]
    for k, i in enumerate(corners, 1):
        foot.append(f"C{k} ({ds.scene.values[i]}): {ds.label.values[i]} — {ds.run_kwargs.values[i]}")
    foot_ax.text(0.0, 1.0, "\n".join(textwrap.shorten(t, 200, placeholder="…") for t in foot), fontsize=6,
                 va="top", ha="left", transform=foot_ax.transAxes)
    return fig


def _guard(ds):
    import json

    try:
        return f"{json.loads(ds.attrs.get('config', '{}'))['timeout']:g} s"
    except (KeyError, ValueError, TypeError):
        return "see the dataset"


def save_robustness_figure(fig, stem, dpi=150):
    """Write ``stem``.png and ``stem``.pdf; returns the paths."""
    from pathlib import Path

    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    from .paper import save_figure

    return save_figure(fig, stem.with_suffix(".png"), stem.with_suffix(".pdf"), dpi=dpi)
