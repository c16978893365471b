"""CI check of the reduced quality targets: the files open, hold data, and no robustness cell failed.

Usage: python workflow/scripts/check_quality.py RESULTS_DIR
"""

import sys
from pathlib import Path

import xarray as xr


def main(outdir):
    outdir = Path(outdir)
    with xr.open_dataset(outdir / "work_precision.nc") as ds:
        if not ds.sizes:
            raise SystemExit("work_precision.nc is empty")
        print("work_precision.nc:", dict(ds.sizes))
    with xr.open_dataset(outdir / "robustness.nc") as ds:
        failed = [str(label) for label, status in zip(ds["label"].values, ds["status"].values) if str(status) == "fail"]
        print(f"robustness.nc: {ds.sizes['cell']} cells, pass fraction {ds.attrs.get('pass_fraction')}")
        if failed:
            raise SystemExit(f"robustness matrix: failed cells {failed}")
    for name in ("work_precision", "robustness"):
        if not any((outdir / "figures" / name).glob("*.png")):
            raise SystemExit(f"no {name} figures")
    print("quality targets: OK")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "results/ci")
