"""Quality studies of the solver, outside the default study: how fast and how accurate, and how robust.

* :mod:`.work_precision` (a package): the cost of each digit of accuracy on
  ladders of meshes and solver options, the library defaults chosen from it,
  and the time each shortcut of a scene saves (``snakemake work_precision``);
* :mod:`.robustness`: the robustness (stability) matrix over extreme but
  valid inputs: every run completes or stops with a clear error
  (``snakemake robustness``);
* :mod:`.timing`: the timing benchmark on the paper's reference cases
  (``python -m sandsim.bench``).

Nothing is imported here, so that ``python -m sandsim.bench`` loads only what it times.
"""
