"""Write (or check) the stored regression outputs ``tests/regression/data/<case>.nc``.

Usage::

    python tests/regression/generate.py [--case NAME ...]            # write from the imported sandsim
    python tests/regression/generate.py --pristine [--case NAME ...] # write from a clean export of HEAD
    python tests/regression/generate.py --check [--case NAME ...]    # compare, write nothing

Each file holds the guarded numbers of one case (``cases.run_case``) and, in
its attributes, the git commit it was generated from (``git rev-parse HEAD``),
the case's inputs as JSON and the comparison tolerance.

The stored data must come from committed code.  Writing refuses when the
imported ``sandsim`` is this checkout's and ``sandsim/`` has uncommitted
changes (``--allow-dirty`` overrides, and records it); ``--pristine`` instead
exports ``git archive HEAD sandsim`` to a temporary folder and runs from it,
so other people's work in progress in the working tree cannot leak in.

``--check`` runs the cases with the imported ``sandsim`` and prints, per case,
a table of the max relative difference of every variable; the exit status is
1 when any case differs beyond the tolerance.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
DATA = HERE / "data"
COMPRESS_MIN_SIZE = 1000
sys.path.insert(0, str(HERE))


def git(*args):
    return subprocess.run(["git", *args], cwd=REPO, check=True, capture_output=True, text=True).stdout.strip()


def data_path(name):
    return DATA / f"{name}.nc"


def write_case(name, commit, note):
    import cases

    ds = cases.run_case(name)
    ds.attrs = dict(
        title=f"sandsim regression baseline: case {name}",
        generated_from_commit=commit,
        source_tree=note,
        case=name,
        case_inputs=cases.case_inputs(name),
        rtol=cases.RTOL,
        comparison="max |new - stored| / max |stored| per variable (finite entries); integers exact",
    )
    DATA.mkdir(parents=True, exist_ok=True)
    packed = cases.pack(ds)
    # lossless compression where it pays (HDF5 chunking costs more than it saves on small arrays)
    encoding = {v: (dict(zlib=True, complevel=6, shuffle=True) if packed[v].size >= COMPRESS_MIN_SIZE else {})
                for v in packed.variables if packed[v].dtype.kind in "fi"}
    for v in encoding:
        encoding[v]["_FillValue"] = None  # NaN is data here, not a missing-value marker
    path = data_path(name)
    tmp = path.with_suffix(".nc.tmp")
    packed.to_netcdf(tmp, engine="netcdf4", format="NETCDF4", encoding=encoding)
    os.replace(tmp, path)
    return path


def load_case(name):
    """The stored guarded dataset of case ``name`` (unpacked; attributes kept)."""
    import cases
    import xarray as xr

    with xr.open_dataset(data_path(name), engine="netcdf4", mask_and_scale=False, decode_times=False,
                         decode_timedelta=False) as ds:
        ds = ds.load()
    out = cases.unpack(ds)
    out.attrs = dict(ds.attrs)
    return out


def check_case(name):
    import cases

    stored = load_case(name)
    new = cases.run_case(name)
    rtol, _, atol = cases.tolerance(name)
    rows, failures = cases.compare(stored, new, rtol, atol)
    return rows, failures, stored.attrs.get("generated_from_commit", "?")


def sandsim_source_is_checkout():
    import sandsim

    return Path(sandsim.__file__).resolve().is_relative_to(REPO / "sandsim")


def main(argv=None):
    import cases

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", action="append", choices=sorted(cases.CASES), help="case(s) to run (default: all)")
    parser.add_argument("--check", action="store_true", help="compare with the stored data; write nothing")
    parser.add_argument("--pristine", action="store_true", help="write from a clean export of HEAD's sandsim/")
    parser.add_argument("--allow-dirty", action="store_true", help="write even if sandsim/ has uncommitted changes")
    parser.add_argument("--source-note", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    names = args.case or list(cases.CASES)

    if args.check:
        status = 0
        for name in names:
            rows, failures, commit = check_case(name)
            verdict = "OK" if not failures else f"DIFFERS ({len(failures)} variable(s))"
            print(f"== {name} (stored from {commit[:12]}): {verdict}")
            print(cases.format_rows(rows))
            status |= bool(failures)
        return status

    commit = git("rev-parse", "HEAD")
    if args.pristine:
        with tempfile.TemporaryDirectory(prefix="sandsim-regression-") as tmp:
            archive = subprocess.run(["git", "archive", commit, "sandsim"], cwd=REPO, check=True,
                                     capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
            env = dict(os.environ, PYTHONPATH=tmp + os.pathsep + os.environ.get("PYTHONPATH", ""))
            cmd = [sys.executable, __file__, "--allow-dirty", "--source-note", f"git archive {commit} sandsim"]
            for name in names:
                cmd += ["--case", name]
            return subprocess.run(cmd, env=env).returncode

    import sandsim

    if args.source_note:
        note = args.source_note
        export_root = Path(os.environ["PYTHONPATH"].split(os.pathsep)[0]).resolve()
        if not Path(sandsim.__file__).resolve().is_relative_to(export_root):
            raise SystemExit(f"expected sandsim from the export, imported {sandsim.__file__}")
    elif sandsim_source_is_checkout():
        dirty = git("status", "--porcelain", "--", "sandsim")
        if dirty and not args.allow_dirty:
            raise SystemExit("sandsim/ has uncommitted changes: the stored data would not match commit "
                             f"{commit[:12]}.\n{dirty}\nUse --pristine (or --allow-dirty).")
        note = "working tree, sandsim/ with uncommitted changes" if dirty else "working tree, sandsim/ clean"
    else:
        note = f"sandsim imported from {Path(sandsim.__file__).parent}"
    print(f"sandsim from {Path(sandsim.__file__).parent} ({note}); commit {commit}")
    for name in names:
        path = write_case(name, commit, note)
        print(f"wrote {path.relative_to(REPO)} ({path.stat().st_size / 1e3:.1f} kB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
