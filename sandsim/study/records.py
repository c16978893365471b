"""Recorded inputs: what a written file says it was computed from, and whether that is still what is asked for.

Every file of a study records the inputs it was computed from as the global
attributes ``config`` (JSON) and ``config_hash`` (:func:`sandsim.io.config_hash`
of that JSON).  A file is *current* when it can be opened, its recorded
inputs equal the inputs a study asks for, and its coordinates hold the grid
values it should hold; otherwise :func:`stale_reason` says why in one line,
naming the keys that differ.  Only attributes and coordinate variables are
read (netCDF4, no data), so checking every file of a large study is cheap.
"""

from __future__ import annotations

import json
import math

import numpy as np

from ..io import config_hash


def normalise(inputs):
    """``inputs`` as they read back from their JSON record (tuples become lists, keys strings)."""
    return json.loads(json.dumps(inputs, sort_keys=True, default=str))


def _short(value, width=60):
    text = json.dumps(value, sort_keys=True, default=str)
    return text if len(text) <= width else text[: width - 3] + "..."


def input_differences(recorded, expected, prefix=""):
    """One ``"key: file X, config Y"`` string per key whose value differs (nested dicts by dotted key)."""
    if not isinstance(recorded, dict) or not isinstance(expected, dict):
        return [] if recorded == expected else [f"{prefix or 'inputs'}: file {_short(recorded)}, "
                                                f"config {_short(expected)}"]
    out = []
    for key in sorted(set(recorded) | set(expected), key=str):
        name = f"{prefix}.{key}" if prefix else str(key)
        if key not in recorded:
            out.append(f"{name}: not recorded in the file, config {_short(expected[key])}")
        elif key not in expected:
            out.append(f"{name}: file {_short(recorded[key])}, not in the config")
        elif isinstance(recorded[key], dict) and isinstance(expected[key], dict):
            out.extend(input_differences(recorded[key], expected[key], name))
        elif recorded[key] != expected[key]:
            out.append(f"{name}: file {_short(recorded[key])}, config {_short(expected[key])}")
    return out


def read_record(path, coords=()):
    """The global attributes and the named coordinate values of a netCDF file, without its data.

    Raises ``OSError`` (or ``ValueError``) when the file cannot be opened or a
    coordinate is missing.
    """
    import netCDF4

    with netCDF4.Dataset(str(path), "r") as nc:
        attrs = {name: nc.getncattr(name) for name in nc.ncattrs()}
        values = {}
        for name in coords:
            if name not in nc.variables:
                raise ValueError(f"no variable {name!r}")
            var = nc.variables[name]
            var.set_auto_mask(False)
            values[name] = np.asarray(var[:])
    return attrs, values


def _same_values(found, wanted):
    found = np.asarray(found).ravel()
    wanted = np.asarray(list(wanted)).ravel()
    if found.dtype.kind in "fiu" and wanted.dtype.kind in "fiu":
        return found.shape == wanted.shape and np.array_equal(found.astype(float), wanted.astype(float))
    return [str(v) for v in found] == [str(v) for v in wanted]


def stale_reason(path, expected, coords=None):
    """Why the file at ``path`` does not hold what ``expected`` asks for, or None when it does.

    Parameters
    ----------
    path : the file (netCDF)
    expected : dict, the inputs the file should record in its ``config`` attribute
    coords : mapping name -> values, coordinates the file must hold exactly
        (e.g. the grid values of a chunk)

    Returns
    -------
    None, or one phrase to follow the file's name: it "cannot be read" (with
    the error), "records no inputs", or "records other inputs than the config
    asks for" followed by the differing keys with both values.
    """
    coords = dict(coords or {})
    try:
        attrs, values = read_record(path, coords)
    except (OSError, ValueError, RuntimeError, KeyError, IndexError) as exc:
        return f"cannot be read ({type(exc).__name__}: {exc})"
    if "config" not in attrs:
        return "records no inputs (no 'config' attribute)"
    try:
        recorded = json.loads(attrs["config"])
    except (TypeError, ValueError) as exc:
        return f"its 'config' attribute is not JSON ({exc})"
    expected = normalise(expected)
    problems = input_differences(recorded, expected)
    if attrs.get("config_hash") != config_hash(recorded):
        problems.append("its config_hash does not match its recorded config")
    for name, wanted in coords.items():
        if not _same_values(values[name], wanted):
            problems.append(f"coordinate {name}: file {_short(values[name].tolist())}, "
                            f"config {_short(list(wanted))}")
    if not problems:
        return None
    return "records other inputs than the config asks for: " + "; ".join(problems)


def check_record(path, expected, coords=None, what="file"):
    """Raise ``ValueError`` naming ``path`` and the differing keys unless :func:`stale_reason` finds nothing."""
    reason = stale_reason(path, expected, coords)
    if reason is not None:
        raise ValueError(f"{what} {path} {reason}")
    return True


def non_finite_numbers(config, prefix=""):
    """Dotted keys (``slug.solver.cfl``, ``charge.standoffs[2]``) of every NaN or infinite number in ``config``."""
    found = []
    if isinstance(config, dict):
        for key, value in config.items():
            found.extend(non_finite_numbers(value, f"{prefix}.{key}" if prefix else str(key)))
    elif isinstance(config, (list, tuple)):
        for i, value in enumerate(config):
            found.extend(non_finite_numbers(value, f"{prefix}[{i}]"))
    elif isinstance(config, float) and not math.isfinite(config):
        found.append((prefix, config))
    return found
