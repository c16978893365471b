"""Parameter studies without the physics: exact grid values, stable chunks, collection, checks.

Nothing here runs a simulation or needs Snakemake; the workflow
(``workflow/rules/*.smk``) and users with their own drivers call these:

* :mod:`.grids`: grid values in file names, chunk labels, the chunk plan
  (:func:`plan_chunks`, :func:`find_chunks`, :func:`plan_product_chunks`,
  :func:`find_product_chunks`) and :func:`nearest`;
* :mod:`.collect`: runs stacked into the slug and charge datasets
  (:func:`slug_runs_to_dataset`, :func:`collect_slug`, :func:`collect_charge`),
  the collected files on one common time axis per scene (:func:`common_time_step`,
  :func:`rebin`, :func:`on_time_axis`)
  and :func:`compress`;
* :mod:`.provenance`: the provenance attributes and the source hashes
  (:func:`source_hash`, :func:`physics_source_hash`);
* :mod:`.checks`: :func:`check_dataset`, the check of a written dataset;
* :mod:`.records`: the inputs a written file records and whether they are
  still the ones asked for (:func:`stale_reason`, :func:`check_record`);
* :mod:`.validation`: every planned run set up through the library's own
  checks before any job runs (:func:`check_slug_points`, :func:`check_charge_runs`), and config files
  checked for repeated keys (:func:`check_yaml_keys`).

The names below are re-exported here (``from sandsim import study;
study.collect_slug(...)``).
"""

from .checks import check_dataset
from .collect import (
    CHARGE_ATTRS,
    CHARGE_LONG_NAMES,
    CHARGE_TEXT_ATTRS,
    MAX_TIME_SAMPLES,
    RUN_ATTRS,
    collect_charge,
    collect_slug,
    common_time_count,
    common_time_step,
    compress,
    on_time_axis,
    rebin,
    slug_runs_to_dataset,
    time_axis,
)
from .grids import (
    CHARGE_SWEEP_ATTRS,
    CHARGE_SWEEP_KEYS,
    SAND_SWEEP_KEYS,
    charge_cases,
    chunk_label,
    find_chunks,
    find_product_chunks,
    format_value,
    nearest,
    parse_values,
    plan_chunks,
    plan_product_chunks,
    swept_keys,
)
from .provenance import PROVENANCE_ATTRS, physics_source_hash, source_hash
from .records import check_record, input_differences, non_finite_numbers, normalise, read_record, stale_reason
from .validation import ConfigValueError, check_charge_runs, check_slug_points, check_yaml_keys

__all__ = [
    "format_value",
    "parse_values",
    "chunk_label",
    "plan_chunks",
    "plan_product_chunks",
    "find_chunks",
    "find_product_chunks",
    "charge_cases",
    "swept_keys",
    "CHARGE_SWEEP_KEYS",
    "CHARGE_SWEEP_ATTRS",
    "SAND_SWEEP_KEYS",
    "physics_source_hash",
    "source_hash",
    "nearest",
    "slug_runs_to_dataset",
    "collect_slug",
    "collect_charge",
    "common_time_step",
    "common_time_count",
    "rebin",
    "time_axis",
    "on_time_axis",
    "MAX_TIME_SAMPLES",
    "check_dataset",
    "compress",
    "RUN_ATTRS",
    "CHARGE_ATTRS",
    "CHARGE_LONG_NAMES",
    "CHARGE_TEXT_ATTRS",
    "PROVENANCE_ATTRS",
    "normalise",
    "input_differences",
    "read_record",
    "stale_reason",
    "check_record",
    "non_finite_numbers",
    "ConfigValueError",
    "check_slug_points",
    "check_charge_runs",
    "check_yaml_keys",
]
