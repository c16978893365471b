"""Figure of the dry trailing-sheet study (:mod:`sandsim.quality.dry_sheet`).

:func:`trailing_sheet_figure` draws the trailing sheet's peak p_d against
stand-off, one line per mesh (sand × gas elements, merge floor), with the
leading edge's peak dashed for the finest sand mesh, and the sheet's mass
share beside it.  Nothing is shown or written and pyplot's global state is
not touched.
"""

from __future__ import annotations

import itertools


def trailing_sheet_figure(ds, title=None):
    """A :class:`matplotlib.figure.Figure` of a :func:`~sandsim.quality.dry_sheet.run_dry_sheet` dataset."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 4.2), layout="constrained")
    ax, ax_m = fig.subplots(1, 2)
    s = ds.standoff.values
    markers = "osD^v<>"
    styles = ("-", "--", ":", "-.")
    for (i, j, k) in itertools.product(*(range(ds.sizes[d]) for d in ("n_sand", "n_gas", "merge_scale"))):
        cell = ds.isel(n_sand=i, n_gas=j, merge_scale=k)
        label = f"sand {int(cell.n_sand)}, gas {int(cell.n_gas)}, merge {float(cell.merge_dt):.2g} s"
        style = dict(marker=markers[i % len(markers)], linestyle=styles[(2 * j + k) % len(styles)], alpha=0.85)
        ax.plot(s, cell.p_d_peak_trailing.values / 1e6, label=label, **style)
        ax_m.plot(s, cell.mass_fraction_trailing.values, **style)
    fine = ds.isel(n_sand=-1, n_gas=-1, merge_scale=-1)
    ax.plot(s, fine.p_d_peak_leading.values / 1e6, color="k", linestyle="--", marker="x",
            label=f"leading edge (sand {int(fine.n_sand)}, gas {int(fine.n_gas)})")
    ax.set_yscale("log")
    ax.set_xlabel("stand-off, s [m]")
    ax.set_ylabel("peak p_d [MPa] (output-interval average)")
    ax.set_title(title or "Dry shell: trailing-sheet peak p_d under refinement")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6, ncol=2)
    ax_m.set_xlabel("stand-off, s [m]")
    ax_m.set_ylabel("share of the sand mass in the trailing half of the transit")
    ax_m.set_ylim(0.0, 1.0)
    ax_m.grid(alpha=0.3)
    ax_m.set_title("mass carried by the trailing sheet")
    return fig


def save_trailing_sheet_figure(ds, path, dpi=150):
    """Draw :func:`trailing_sheet_figure` and write it to ``path`` (PNG)."""
    fig = trailing_sheet_figure(ds)
    fig.savefig(path, dpi=dpi)
    return path
