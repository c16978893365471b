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


def test_the_explicit_comparison_times_the_level_each_solver_needs(capsys):
    """``bench explicit`` on one dense case and a three-level ladder: each solver's cost is the median of its
    repeats at the cheapest level within 0.2 % of the explicit loop's extrapolated value (the dense e = 0.9
    slug at 500 m/s: both solvers within it on 30 elements, measured +0.039 % and +0.027 %), so the row is
    flagged as on the coarsest mesh; steps and ns per step are those of the timed runs."""
    from sandsim.quality import naive_slug, timing

    case = (0.6, 0.9, 500.0)
    assert timing.explicit_comparison(3, cases=[case], levels=(30, 60, 120)) == 0
    out = capsys.readouterr().out
    assert "| 0.6 / 0.9 / 500 | 30," in out and "(coarsest mesh)" in out and "median ratio" in out
    (row,) = naive_slug.compare([case], levels=(30, 60, 120), repeats=3, log=None)
    assert row["naive_n"] == 30 and row["kernel_n"] == 30 and row["coarsest"] and not row["bound"]
    assert row["naive_steps"] == row["naive"][0]["n_steps"] and row["kernel_steps"] == row["kernel"][0]["n_steps"]
    assert row["speedup"] == pytest.approx(row["naive_cost_s"] / row["kernel_cost_s"])
    assert row["kernel_ns_per_step"] == pytest.approx(row["kernel_cost_s"] / row["kernel_steps"] * 1e9)


def test_the_explicit_comparison_marks_a_case_the_kernel_does_not_resolve(capsys):
    """The loose e = 0.01 slug at 100 m/s on 30-120 elements: neither solver within 0.2 % of the explicit
    loop's extrapolated value (measured: both off by more than 1 % at 120 elements), so the row shows no cost
    and no ratio, and the median skips it."""
    from sandsim.quality import timing

    timing.explicit_comparison(3, cases=[(0.1, 0.01, 100.0), (0.6, 0.9, 500.0)], levels=(30, 60, 120))
    out = capsys.readouterr().out
    assert "| 0.1 / 0.01 / 100 | >120, —, —, — | >120, —, —, — | — (the kernel does not get there) |" in out
    assert "over 2 cases (1 on the coarsest mesh" in out
    median = float(out.split("median ratio ")[1].split()[0])
    row = out.split("| 0.6 / 0.9 / 500 |")[1].splitlines()[0]
    assert median == pytest.approx(float(row.split("|")[-2].split()[0]), rel=1e-2)


def test_the_explicit_comparison_refuses_options_it_does_not_take():
    from sandsim.quality import naive_slug, timing

    for argv in (["explicit", "--mesh", "paper"], ["explicit", "--baseline", "."]):
        with pytest.raises(SystemExit):
            timing.main(argv)
    with pytest.raises(ValueError, match="repeats=0"):
        naive_slug.compare([(0.6, 0.01, 500.0)], repeats=0, log=None)
