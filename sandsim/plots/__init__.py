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

from . import paper
from .paper import *  # noqa: F403 (the registry and the figure functions, listed once in paper.__all__)

__all__ = list(paper.__all__)
