"""Load-curve export: every format, read back and integrated, equals the stored impulse.

Reference: the run's own impulse variable (I_t, Eq. 4.1; I_s, Eq. 5.5), which
the solver books as the exact sum of its bins; tolerance 0.1 % (the curves are
exact to round-off by construction, so any loss here is a writer's bug).
"""

import re

import numpy as np
import pytest

import sandsim
from sandsim import loads


@pytest.fixture(scope="module")
def slug_run():
    return sandsim.run_slug(0.1, 0.9, 500.0, n_elements=60)


@pytest.fixture(scope="module")
def dry_run():
    return sandsim.run_charge("dry", standoffs=[0.1, 0.3], n_elements_gas=20, n_elements_sand=40)


def _numbers(line):
    return [float(x) for x in re.findall(r"[-+]?\d+\.\d*(?:[eE][-+]?\d+)?", line)]


def _fixed_width_blocks(text, opener, skip, stop):
    """{name: (t, p)} of blocks that start with ``opener``, name on the next line, pairs of 20-column fields
    from ``skip`` lines after the opener until a line starting with one of ``stop``."""
    curves, i = {}, 0
    while i < len(text):
        if text[i].startswith(opener):
            name, rows, i = text[i + 1], [], i + skip
            while i < len(text) and not text[i].startswith(stop):
                rows.append([float(text[i][:20]), float(text[i][20:40])])
                i += 1
            curves[name] = tuple(np.array(rows).T)
        else:
            i += 1
    return curves


def read_back(path):
    """{curve name: (t, p)} parsed from a written file, independently of the writer."""
    text = path.read_text().splitlines()
    curves = {}
    if path.suffix == ".csv":
        assert text[0].startswith("# ")
        names = text[1].split(",")[1:]
        data = np.array([[float(x) for x in line.split(",")] for line in text[2:]])
        return {name: (data[:, 0], data[:, i + 1]) for i, name in enumerate(names)}
    if path.suffix == ".k":
        assert text[0] == "*KEYWORD" and text[-1] == "*END"
        return _fixed_width_blocks(text, "*DEFINE_CURVE_TITLE", 5, ("*", "$"))
    if path.suffix == ".inp":
        name = None
        for line in text:
            if line.startswith("*Amplitude"):
                name = re.search(r"name=([^,]+)", line).group(1)
                curves[name] = []
            elif name and not line.startswith("**"):
                curves[name].extend(_numbers(line))
        return {k: (np.array(v[0::2]), np.array(v[1::2])) for k, v in curves.items()}
    if path.suffix == ".rad":
        return _fixed_width_blocks(text, "/FUNCT/", 3, ("/", "#"))
    raise AssertionError(path)


@pytest.mark.parametrize("suffix", [".csv", ".k", ".inp", ".rad"])
@pytest.mark.parametrize("units", ["SI", "mm-ms-kg", "mm-s-tonne"])
def test_exported_slug_curve_integrates_to_the_stored_impulse(tmp_path, slug_run, suffix, units):
    path = tmp_path / f"slug{suffix}"
    loads.write_load_curves(slug_run, path, units=units)
    (t, p), = read_back(path).values()
    time_factor, pressure_factor = loads.UNIT_SYSTEMS[units][:2]
    assert t[0] == 0.0 and p[-1] == 0.0 and np.all(np.diff(t) > 0)
    integral = np.trapezoid(p, t) / (time_factor * pressure_factor)
    assert integral == pytest.approx(float(slug_run["I_t"]), rel=1e-3)
    # exact by construction, up to the ten significant digits written and the final ramp to zero
    assert integral == pytest.approx(float(slug_run["I_t"]), rel=1e-8)
    # the curve carries the impact: its largest value is the largest bin average
    assert p.max() / pressure_factor == pytest.approx(float(slug_run["p_target"].max()), rel=1e-9)


@pytest.mark.parametrize("suffix", [".csv", ".k", ".inp", ".rad"])
def test_exported_charge_has_one_curve_per_standoff_with_its_impulse(tmp_path, dry_run, suffix):
    path = tmp_path / f"dry{suffix}"
    loads.write_load_curves(dry_run, path)
    curves = read_back(path)
    assert len(curves) == dry_run.sizes["standoff"]
    for (t, p), impulse in zip(curves.values(), dry_run["I_s"].values):
        assert t[0] == 0.0
        assert np.trapezoid(p, t) == pytest.approx(float(impulse), rel=1e-3)


def test_unknown_extension_and_units_are_errors(tmp_path, slug_run):
    with pytest.raises(ValueError, match=r"\.csv"):
        loads.write_load_curves(slug_run, tmp_path / "x.txt")
    with pytest.raises(ValueError, match="units"):
        loads.write_load_curves(slug_run, tmp_path / "x.csv", units="imperial")
    assert list(tmp_path.iterdir()) == []


def test_cli_export_writes_each_format_and_reports_the_integral(tmp_path, capsys):
    """`sandsim export RUN.nc --out FILE` writes the curve and prints its integral beside the stored impulse."""
    from sandsim import cli

    run = tmp_path / "slug.nc"
    assert cli.main(["slug", "--rho-init", "0.6", "--e", "0.01", "--n-elements", "40", "--out", str(run)]) == 0
    capsys.readouterr()
    for suffix in (".csv", ".k", ".inp", ".rad"):
        out = tmp_path / f"load{suffix}"
        assert cli.main(["export", str(run), "--out", str(out), "--units", "mm-s-tonne"]) == 0
        assert out.is_file() and "integral" in capsys.readouterr().out
    assert cli.main(["export", str(run), "--out", str(tmp_path / "load.txt")]) == 2
    assert cli.main(["export", str(tmp_path / "missing.nc"), "--out", str(tmp_path / "x.csv")]) == 2
