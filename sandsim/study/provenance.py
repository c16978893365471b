"""Provenance: the attributes every written dataset carries, and the source hashes that decide when a step reruns."""

from __future__ import annotations

import hashlib
from pathlib import Path

#: Provenance attributes rewritten for every stacked file (not compared across runs).
PROVENANCE_ATTRS = ("Conventions", "title", "source", "history", "references")


def source_hash(paths) -> str:
    """SHA-256 over the contents of the given files (sorted by path)."""
    digest = hashlib.sha256()
    for path in sorted(Path(p) for p in paths):
        digest.update(str(path.name).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def physics_source_hash() -> str:
    """SHA-256 of the sandsim sources that decide a simulation's result.

    Covers ``solver/``, ``scenes/``, ``materials/``, ``reference/``,
    ``input_checks.py`` and ``_version.py`` — not plotting, I/O or the study modules —
    so that editing the physics reruns simulations and editing a plot does not.
    """
    root = Path(__file__).resolve().parents[1]  # sandsim/
    files = [root / "input_checks.py", root / "_version.py"]
    for sub in ("solver", "scenes", "materials", "reference"):
        files.extend((root / sub).rglob("*.py"))
    return source_hash([f for f in files if f.is_file()])
