"""Parameter studies without the physics: exact grid values, stable chunks, collection, checks.

Nothing here runs a simulation or needs Snakemake; the workflow
(``workflow/rules/*.smk``) and users with their own drivers call these:

* :mod:`.grids`: grid values in file names, chunk labels, the chunk plan
  (:func:`plan_chunks`, :func:`find_chunks`) and :func:`nearest`;
* :mod:`.collect`: runs stacked into the slug and charge datasets
  (:func:`slug_runs_to_dataset`, :func:`collect_slug`, :func:`collect_charge`)
  and :func:`compress`;
* :mod:`.provenance`: the provenance attributes and the source hashes
  (:func:`source_hash`, :func:`physics_source_hash`);
* :mod:`.checks`: :func:`check_dataset`, the check of a written dataset.

The names below are re-exported here (``from sandsim import study;
study.collect_slug(...)``).
"""

from .checks import check_dataset
from .collect import RUN_ATTRS, collect_charge, collect_slug, compress, slug_runs_to_dataset
from .grids import chunk_label, find_chunks, format_value, nearest, parse_values, plan_chunks
from .provenance import PROVENANCE_ATTRS, physics_source_hash, source_hash

__all__ = [
    "format_value",
    "parse_values",
    "chunk_label",
    "plan_chunks",
    "find_chunks",
    "physics_source_hash",
    "source_hash",
    "nearest",
    "slug_runs_to_dataset",
    "collect_slug",
    "collect_charge",
    "check_dataset",
    "compress",
    "RUN_ATTRS",
    "PROVENANCE_ATTRS",
]
