"""Grid values, chunk labels and chunk plans of a parameter study.

Grid values and file names
--------------------------
Grid values are written in file names by :func:`format_value`, the shortest
decimal that reads back to the same float (``100`` for 100.0, ``0.45`` for
0.45), so ``float(format_value(x)) == x`` exactly.

Stable chunks
-------------
Slug grid points are simulated in *chunks*: one job runs every pair of a
list of ``e`` values and a list of ``v0`` values for one ``rho_init`` and
writes one netCDF file whose folder and name list those values
(``e~0.01_0.5/v0~100_200_300.nc``), so every chunk file says what it holds.
:func:`plan_chunks` cuts one list of values; :func:`plan_product_chunks` cuts
the (e, v0) pairs of one ``rho_init``.  Both re-use every chunk already on
disk that holds a requested value (or pair), and group only what no chunk
holds into new chunks.  Adding one ``v0`` therefore creates one new chunk per
``rho_init`` (all its ``e`` values at that ``v0``, while they fit in a chunk)
and recomputes nothing else; a fresh grid is cut into sorted, balanced chunks
of at most ``chunk_size`` points: whole rows of ``v0`` values for several
``e`` where ``chunk_size`` holds a row, else balanced parts of a row for
one ``e``.
"""

from __future__ import annotations

import itertools
import math
import numbers
import re
from decimal import Decimal
from pathlib import Path

import numpy as np

_CHUNK_SEP = "_"
_NUMBER = re.compile(r"^[0-9]+(\.[0-9]+)?$")


def format_value(x) -> str:
    """The shortest plain decimal that reads back to ``float(x)`` exactly.

    >>> format_value(100.0), format_value(0.45), format_value(1e-5)
    ('100', '0.45', '0.00001')
    """
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        raise ValueError(f"grid value {x!r} must be a real number")
    x = float(x)
    if not math.isfinite(x) or x < 0:
        raise ValueError(f"grid value {x!r} must be finite and >= 0 to be used in a file name")
    text = format(Decimal(repr(x)).normalize(), "f")
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return text or "0"


def parse_values(label: str, sep: str = _CHUNK_SEP) -> list[float]:
    """The values of a chunk label ``"100_200_300"`` (inverse of :func:`chunk_label`)."""
    parts = label.split(sep)
    if not parts or not all(_NUMBER.match(p) for p in parts):
        raise ValueError(f"chunk label {label!r} is not a {sep!r}-separated list of plain decimals")
    return [float(p) for p in parts]


def chunk_label(values, sep: str = _CHUNK_SEP) -> str:
    """The file-name label of a chunk: its sorted values joined by ``sep``."""
    values = sorted(float(v) for v in values)
    if len(set(values)) != len(values):
        raise ValueError(f"chunk values {values} are not unique")
    return sep.join(format_value(v) for v in values)


def _balanced_groups(values, chunk_size, max_label_length):
    """Split sorted ``values`` into ceil(n/chunk_size) near-equal runs, each label short enough."""
    n = len(values)
    if n == 0:
        return []
    n_groups = math.ceil(n / chunk_size)
    while True:
        bounds = np.linspace(0, n, n_groups + 1).round().astype(int)
        groups = [tuple(values[a:b]) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
        if all(len(chunk_label(g)) <= max_label_length for g in groups) or n_groups >= n:
            return groups
        n_groups += 1


def plan_chunks(requested, existing=(), chunk_size=10, max_label_length=200):
    """Chunks (tuples of values) that together hold every requested value.

    Parameters
    ----------
    requested : iterable of float
        The values the study needs (order does not matter).
    existing : iterable of iterables of float
        Chunks already computed (e.g. from :func:`find_chunks`).
    chunk_size : int
        The most values a *new* chunk holds.
    max_label_length : int
        The longest :func:`chunk_label` of a new chunk (file names stay short).

    Returns
    -------
    list of tuple of float
        Existing chunks that hold a requested value not held by a chunk with a
        larger overlap (chosen greedily, then sorted), followed by new chunks of the
        remaining values, sorted and split into balanced groups.  Existing
        chunks are never split or merged, so their files stay valid: adding a
        value yields one new chunk and leaves every other chunk as it was.
    """
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, numbers.Integral) or chunk_size < 1:
        raise ValueError(f"chunk_size={chunk_size!r} must be an integer >= 1")
    wanted = sorted({float(v) for v in requested})
    pending = set(wanted)
    chosen = []
    candidates = sorted({tuple(sorted(float(v) for v in c)) for c in existing},
                        key=lambda c: (-len(pending.intersection(c)), chunk_label(c)))
    for chunk in candidates:
        hit = pending.intersection(chunk)
        if hit:
            chosen.append(chunk)
            pending -= hit
    chosen.sort()
    remaining = [v for v in wanted if v in pending]
    return chosen + _balanced_groups(remaining, int(chunk_size), max_label_length)


def plan_product_chunks(pairs, existing=(), chunk_size=10, max_label_length=200):
    """Chunks ``(row values, column values)`` whose products together hold every requested pair.

    Parameters
    ----------
    pairs : iterable of (float, float)
        The (row, column) pairs the study needs (``(e, v0)`` of one
        ``rho_init``; a full grid is every pair of two lists).
    existing : iterable of (iterable of float, iterable of float)
        Chunks already computed (e.g. from :func:`find_product_chunks`).
    chunk_size : int
        The most pairs a *new* chunk holds.
    max_label_length : int
        The longest :func:`chunk_label` of either list of a new chunk.

    Returns
    -------
    list of (tuple of float, tuple of float)
        Existing chunks that hold a requested pair not held by a chunk with a
        larger overlap (chosen greedily, then sorted), followed by new chunks
        of the remaining pairs.  The remaining pairs are grouped by row; rows
        that need the same columns share chunks of whole rows, as many rows
        as ``chunk_size`` holds (balanced), and a row longer than
        ``chunk_size`` is cut alone, as :func:`plan_chunks` cuts a list.
        Existing chunks are never split or merged, so their files stay valid.
    """
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, numbers.Integral) or chunk_size < 1:
        raise ValueError(f"chunk_size={chunk_size!r} must be an integer >= 1")
    pending = {(float(r), float(c)) for r, c in pairs}
    rows = sorted({r for r, _ in pending})
    columns = sorted({c for _, c in pending})

    def held(chunk):
        return {(r, c) for r in chunk[0] for c in chunk[1]}

    candidates = sorted({(tuple(sorted(float(r) for r in a)), tuple(sorted(float(c) for c in b))) for a, b in existing},
                        key=lambda ch: (-len(pending & held(ch)), chunk_label(ch[0]), chunk_label(ch[1])))
    chosen = []
    for chunk in candidates:
        hit = pending & held(chunk)
        if hit:
            chosen.append(chunk)
            pending -= hit
    chosen.sort()

    by_columns = {}
    for r in rows:
        needed = tuple(c for c in columns if (r, c) in pending)
        if needed:
            by_columns.setdefault(needed, []).append(r)
    new = []
    for needed, group in by_columns.items():
        column_parts = _balanced_groups(list(needed), int(chunk_size), max_label_length)
        if len(column_parts) == 1:
            per_chunk = max(1, int(chunk_size) // len(needed))
            new += [(part, needed) for part in _balanced_groups(group, per_chunk, max_label_length)]
        else:
            new += [((r,), part) for r in group for part in column_parts]
    return chosen + sorted(new)


def find_chunks(directory, prefix="v0~", suffix=".nc"):
    """Chunks already on disk in ``directory``: files named ``{prefix}{label}{suffix}``.

    Temporary files of interrupted writes (``*.tmp``) and names that do not
    parse are ignored.
    """
    directory = Path(directory)
    if not directory.is_dir():
        return []
    found = []
    for path in sorted(directory.iterdir()):
        name = path.name
        if not (name.startswith(prefix) and name.endswith(suffix)) or not path.is_file():
            continue
        try:
            found.append(tuple(parse_values(name[len(prefix):len(name) - len(suffix)])))
        except ValueError:
            continue
    return found


def find_product_chunks(directory, row_prefix="e~", prefix="v0~", suffix=".nc"):
    """Chunks already on disk under ``directory``: ``{row_prefix}{rows}/{prefix}{columns}{suffix}`` files,
    as ``(rows, columns)`` tuples (what :func:`plan_product_chunks` takes as ``existing``).

    Folders and files whose names do not parse, and temporary files, are ignored.
    """
    directory = Path(directory)
    if not directory.is_dir():
        return []
    found = []
    for folder in sorted(directory.iterdir()):
        if not (folder.is_dir() and folder.name.startswith(row_prefix)):
            continue
        try:
            rows = tuple(parse_values(folder.name[len(row_prefix):]))
        except ValueError:
            continue
        found += [(rows, columns) for columns in find_chunks(folder, prefix, suffix)]
    return found


def nearest(values, target):
    """The element of ``values`` closest to ``target`` (ties: the first)."""
    values = [float(v) for v in values]
    if not values:
        raise ValueError("nearest() of an empty list")
    return min(values, key=lambda v: abs(v - float(target)))


# ---------------------------------------------------------------------------
# charge sweeps
# ---------------------------------------------------------------------------

#: The charge inputs a study can sweep (keywords of sandsim.build_charge), in the order of the collected dims.
CHARGE_SWEEP_KEYS = ("charge_mass", "charge_density", "shell_thickness", "rho_init", "e", "kappa", "diameter")
#: Those that belong to the sand: they do not apply to the bare charge.
SAND_SWEEP_KEYS = ("rho_init", "e", "kappa", "diameter")
#: The run attribute that records each swept input.
CHARGE_SWEEP_ATTRS = {"charge_mass": "charge_mass", "charge_density": "charge_density",
                      "shell_thickness": "shell_thickness", "rho_init": "rho_init", "e": "e", "kappa": "kappa",
                      "diameter": "sand_diameter"}
_CASE_SEP = "__"


def swept_keys(sweep):
    """The keys of ``sweep`` (key -> list of values, or None) with more than one value: the study's dims."""
    return [key for key in CHARGE_SWEEP_KEYS if sweep.get(key) is not None and len(sweep[key]) > 1]


def charge_cases(sweep, shells):
    """The charge runs of a study: ``[(label, shell, inputs)]``, one per shell and combination of values.

    ``sweep`` maps each key of :data:`CHARGE_SWEEP_KEYS` to a list of values
    (passed to every run it applies to) or None (the scene's default).  The
    bare charge takes only the charge's own keys.  ``label`` is the shell, then
    ``__key~value`` for each swept key (:func:`swept_keys`) that applies, so
    a study that sweeps nothing labels its runs ``bare``, ``dry``, ``wet``.
    """
    unknown = sorted(set(sweep) - set(CHARGE_SWEEP_KEYS))
    if unknown:
        raise ValueError(f"unknown charge sweep key(s) {unknown}; known: {list(CHARGE_SWEEP_KEYS)}")
    swept = swept_keys(sweep)
    cases = []
    for shell in shells:
        keys = [k for k in CHARGE_SWEEP_KEYS if sweep.get(k) is not None
                and (shell != "bare" or k not in SAND_SWEEP_KEYS)]
        grids = [sorted(float(v) for v in sweep[k]) for k in keys]
        for combo in itertools.product(*grids):
            inputs = dict(zip(keys, combo))
            label = shell + "".join(f"{_CASE_SEP}{k}~{format_value(inputs[k])}" for k in swept if k in inputs)
            cases.append((label, shell, inputs))
    return cases
