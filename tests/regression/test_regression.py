"""Regression test: the solver reproduces its stored outputs.

Reference: stored outputs of the solver before the refactor, generated at
commit 8dc30946a284f7e07df157cbe292bb7aefd46649 (``tests/regression/data/<case>.nc``; each file records
its commit in ``generated_from_commit`` and its inputs in ``case_inputs``);
1e-10 relative where the arithmetic is unchanged.

Tolerance: for every stored variable, max |new - stored| over the finite
entries must be at most ``rtol = 1e-10`` times the variable's max |stored|
(absolute 1e-10 where the stored values are all zero).  The balances that are
round-off by construction (``cases.ROUND_OFF_VARIABLES``) are compared
absolutely, to 1e-9.  Beyond that the variable set must be the same, the
shapes and dimensions the same, NaN and ±inf in the same places, and every
integer variable equal: the step count ``attr_n_steps`` (``stats_n_steps``
for Sod and Noh) exactly.  A case whose numbers follow last-bit differences
of the math library between CPUs has its own tolerance
(``cases.CASE_RTOL``: the wet shell, 1 %, step count 1 %, balance 1e-6).

The cases and the comparison are in ``cases.py``; ``generate.py`` writes the
data (``--check`` prints the per-variable table without writing).
"""

import cases
import generate
import numpy as np
import pytest

CASE_NAMES = list(cases.CASES)


def _report(name, rows, failures):
    return (f"case {name}: {len(failures)} variable(s) differ from the stored outputs "
            f"(rtol {cases.tolerance(name)[0]:g} of each variable's max |value|):\n" + cases.format_rows(failures))


@pytest.fixture(scope="module")
def stored():
    return {name: generate.load_case(name) for name in CASE_NAMES}


@pytest.mark.parametrize("name", CASE_NAMES)
def test_matches_stored_outputs(name, stored):
    reference = stored[name]
    assert reference.attrs["case_inputs"] == cases.case_inputs(name), \
        f"case {name}: the inputs in cases.py changed since the data were generated"
    new = cases.run_case(name)
    steps = "stats_n_steps" if cases.CASES[name]["scene"] in ("sod", "noh") else "attr_n_steps"
    assert steps in reference and steps in new
    rtol, step_rtol, atol = cases.tolerance(name)
    assert abs(int(new[steps]) - int(reference[steps])) <= step_rtol * int(reference[steps]), \
        f"case {name}: {int(new[steps])} steps, stored {int(reference[steps])}"
    rows, failures = cases.compare(reference, new, rtol, atol)
    assert not failures, _report(name, rows, failures)


def test_every_case_is_stored():
    stored_files = sorted(p.stem for p in generate.DATA.glob("*.nc"))
    assert stored_files == sorted(CASE_NAMES)


def test_comparison_detects_a_small_change(stored):
    """The comparison can fail: a 1e-8 relative change of one stored value is reported."""
    reference = stored["slug_loose"]
    new = reference.copy(deep=True)
    rows, failures = cases.compare(reference, new)
    assert not failures and len(rows) == len(reference.variables)

    values = new["p_target"].values
    k = int(np.argmax(np.abs(values)))
    values[k] *= 1.0 + 1e-8
    rows, failures = cases.compare(reference, new)
    assert [f[0] for f in failures] == ["p_target"]
    assert failures[0][1] == pytest.approx(1e-8, rel=1e-3)
    assert "p_target" in _report("slug_loose", rows, failures)

    # the step count must match exactly, a NaN where there was none is a failure, and so is a missing variable
    bumped = reference.copy(deep=True)
    bumped["attr_n_steps"] = bumped["attr_n_steps"] + 1
    assert [f[0] for f in cases.compare(reference, bumped)[1]] == ["attr_n_steps"]
    holed = reference.copy(deep=True)
    holed["velocity"].values[0, 0] = np.nan
    assert [f[0] for f in cases.compare(reference, holed)[1]] == ["velocity"]
    assert [f[0] for f in cases.compare(reference, reference.drop_vars("I_t"))[1]] == ["I_t"]
