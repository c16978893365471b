"""Figures of sandsim's studies; every function returns a :class:`matplotlib.figure.Figure` and writes nothing.

* :mod:`.paper`: analogues of the figures of Deshpande et al. (2009), drawn
  from the collected slug and charge datasets; the workflow's figure targets
  come from its registry (:data:`FIGURES`, :func:`available_figures`);
* :mod:`.work_precision`: the work-precision study
  (:mod:`sandsim.quality.work_precision`);
* :mod:`.robustness`: the robustness matrix (:mod:`sandsim.quality.robustness`).

The names of :mod:`.paper` are re-exported here; the other two modules are
imported by name (``from sandsim.plots import work_precision``).
"""

from .paper import (
    FIGURES,
    FigureSpec,
    available_figures,
    bare_kingery_bulmash,
    charge_fronts,
    charge_impulse_comparison,
    charge_pavg_impulse,
    charge_traces,
    figure_profile_points,
    make_figure,
    save_figure,
    slug_impulse_map,
    slug_impulse_ratio,
    slug_pressure_traces,
    slug_profiles,
)

__all__ = [
    "FigureSpec",
    "FIGURES",
    "available_figures",
    "make_figure",
    "save_figure",
    "figure_profile_points",
    "slug_pressure_traces",
    "slug_impulse_ratio",
    "slug_profiles",
    "slug_impulse_map",
    "charge_fronts",
    "charge_traces",
    "charge_pavg_impulse",
    "charge_impulse_comparison",
    "bare_kingery_bulmash",
]
