"""The bench's bookkeeping (sandsim.quality.timing); the timings themselves are never asserted."""

import subprocess
import types
from pathlib import Path

import pytest

from sandsim.quality.timing import tree_label

REPO = Path(__file__).resolve().parents[1]


def test_a_baseline_checkout_is_named_by_its_commit(tmp_path):
    """An unbuilt checkout's package reports the installed sandsim's version (another commit's), so the
    bench names a checkout by git; a folder outside git keeps its package's version."""
    head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                          check=False)
    if head.returncode != 0:
        pytest.skip("not a git checkout")
    package = types.SimpleNamespace(__version__="9.9.9")
    label = tree_label(REPO, package)
    assert label.startswith("git ") and head.stdout.strip() in label
    assert tree_label(tmp_path, package) == "sandsim 9.9.9"
