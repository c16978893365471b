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


@pytest.mark.parametrize("mesh", ["paper", "default"])
def test_the_charge_bench_times_the_wet_shell_with_the_implicit_stiffness_too(mesh):
    """The fourth charge case: the wet shell with the implicit stiffness at merge floor 1e-7 s, on the same mesh
    as the explicit wet case (a baseline's three cases are paired with the first three)."""
    from sandsim.quality.timing import charge_cases

    cases = charge_cases(mesh)
    assert [label for label, _ in cases] == ["shell=bare", "shell=dry", "shell=wet", "shell=wet implicit_stiffness"]
    explicit, implicit = cases[2][1], cases[3][1]
    assert implicit["settings"].implicit_stiffness and implicit["settings"].merge_dt == 1e-7
    assert {k: v for k, v in implicit.items() if k != "settings"} == {k: v for k, v in explicit.items()
                                                                       if k != "settings"}
