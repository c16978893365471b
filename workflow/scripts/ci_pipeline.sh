#!/usr/bin/env bash
# CI steps of the Snakemake study pipeline, cheapest first, so that a broken workflow fails fast:
#   1. snakemake --lint
#   2. a dry run of the full default study
#   3. the CI study (config/ci.yaml) for real, through a real single-node Slurm
#      (workflow/profiles/slurm) into results/ci_slurm; where Slurm cannot start
#      ("Slurm could not start: <reason>"), with the local profile into results/ci
#   4. a check of its outputs, and a second invocation that must have nothing to do
# The local profile runs the full default study in the README's Quickstart, which CI runs
# before this script; the CI grid is not run a second time locally where Slurm runs it.
# Every snakemake call runs under `timeout -k`; Slurm is stopped on exit.
#
# Usage: bash workflow/scripts/ci_pipeline.sh            (from anywhere)
# Environment: SANDSIM_CI_SKIP_SLURM=1 runs step 3 locally;
# SANDSIM_SLURM_SCRIPT names a script that starts ("start") and stops ("stop") a single-node
# Slurm on this host; unset, step 3 runs locally.
set -euo pipefail

REPO=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$REPO"
if ! command -v snakemake >/dev/null 2>&1 && [ -x "$REPO/.venv/bin/snakemake" ]; then
    export PATH="$REPO/.venv/bin:$PATH"   # Slurm jobs inherit PATH (sbatch --export=ALL)
fi
PYTHON=$(command -v python || command -v python3)
SLURM_SCRIPT=${SANDSIM_SLURM_SCRIPT:-}
CI_OUT=results/ci
SLURM_OUT=results/ci_slurm

step() { printf '\n=== pipeline: %s ===\n' "$*"; }
fail() { echo "FAIL: $*" >&2; exit 1; }

check_outputs() {   # $1: outdir of a CI run
    "$PYTHON" - "$1" <<'EOF'
import sys
from pathlib import Path

import xarray as xr

from sandsim import plots, study

out = Path(sys.argv[1])
with xr.open_dataset(out / "slug.nc") as ds:
    study.check_dataset(ds, dict(rho_init=2, e=2, v0=3, time=None, profile=None),
                        finite=["I_t", "I_0", "I_ratio", "p_peak", "p_plateau", "t_pulse", "v_reflected",
                                "energy_balance_error", "momentum_balance_error", "p_target"])
    assert float(ds["I_ratio"].min()) > 0.9, "I_t/I_0 below 0.9"
with xr.open_dataset(out / "charge.nc") as ds:
    study.check_dataset(ds, dict(shell=3, standoff=3, time=None),
                        finite=["I_s", "p_avg", "p_d_peak", "p_s_peak", "t_arrival", "gauge_radius", "p_d", "p_s"])
    assert list(ds["shell"].values) == ["bare", "dry", "wet"], ds["shell"].values
for path in sorted((out / "charge").glob("*.nc")) + sorted((out / "slug" / "chunks").rglob("*.nc")):
    with xr.open_dataset(path) as ds:
        study.check_dataset(ds, {}, finite=[])
names = plots.available_figures("slug") + plots.available_figures("charge", ["bare", "dry", "wet"])
missing = [f"{n}.{x}" for n in names for x in ("png", "pdf") if not (out / "figures" / f"{n}.{x}").is_file()]
assert not missing, f"missing figures: {missing}"
assert (out / "report.html").stat().st_size > 100_000, "report.html is too small"
print(f"outputs in {out}: slug.nc, charge.nc, {len(names)} figures (PNG+PDF), report.html - OK")
EOF
}

# --- 1. lint ----------------------------------------------------------------------------
step "snakemake --lint"
lint_rc=0
lint_out=$(timeout -k 10 120 snakemake --lint 2>&1) || lint_rc=$?
if [ "$lint_rc" -ne 0 ]; then
    if ! grep -q '^Lints for' <<<"$lint_out"; then
        echo "$lint_out"; fail "snakemake --lint could not run (exit $lint_rc)"
    fi
    # The rules run in the project's environment (pyproject extra [workflow]); until a
    # conda env file is added, 'Specify a conda environment' is the one accepted lint.
    others=$(grep '^    \* ' <<<"$lint_out" | grep -v 'Specify a conda environment or container for each rule' || true)
    if [ -n "$others" ]; then
        echo "$lint_out"; fail "snakemake --lint: $others"
    fi
    echo "lint: clean apart from 'Specify a conda environment or container' on $(grep -c '^Lints for' <<<"$lint_out") rules"
else
    echo "lint: clean"
fi

# --- 2. dry run of the default study ----------------------------------------------------
step "dry run of the default study (config/config.yaml)"
timeout -k 30 300 snakemake -n --workflow-profile workflow/profiles/default --quiet rules

# --- 3. the CI study, through Slurm where it starts --------------------------------------
slurm_reason=""
if [ "${SANDSIM_CI_SKIP_SLURM:-0}" = 1 ]; then
    slurm_reason="SANDSIM_CI_SKIP_SLURM=1"
elif [ -z "$SLURM_SCRIPT" ] || [ ! -f "$SLURM_SCRIPT" ]; then
    slurm_reason="SANDSIM_SLURM_SCRIPT=${SLURM_SCRIPT:-(unset)} not found"
else
    trap 'bash "$SLURM_SCRIPT" stop >/dev/null 2>&1 || true' EXIT
    slurm_rc=0
    slurm_log=$(timeout -k 10 300 bash "$SLURM_SCRIPT" start 2>&1) || slurm_rc=$?
    if [ "$slurm_rc" -ne 0 ]; then
        echo "$slurm_log" | tail -n 20
        slurm_reason="exit $slurm_rc: $(echo "$slurm_log" | grep -v '^\s*$' | tail -n 1)"
    else
        echo "$slurm_log" | tail -n 3
    fi
fi
if [ -z "$slurm_reason" ]; then
    profile=workflow/profiles/slurm
    out=$SLURM_OUT
    where="through Slurm ($profile)"
else
    echo "Slurm could not start: $slurm_reason; the CI study runs with the local profile"
    profile=workflow/profiles/default
    out=$CI_OUT
    where="locally ($profile)"
fi
step "CI study (config/ci.yaml) $where into $out"
rm -rf "$out"
start=$(date +%s)
timeout -k 30 900 snakemake --workflow-profile "$profile" --configfile config/ci.yaml --config outdir="$out"
echo "CI study $where: $(( $(date +%s) - start )) s"

# --- 4. its outputs, and a second invocation with nothing to do --------------------------
check_outputs "$out"
again=$(timeout -k 30 300 snakemake --workflow-profile "$profile" --configfile config/ci.yaml --config outdir="$out" 2>&1)
grep -q "Nothing to be done" <<<"$again" || { echo "$again"; fail "second invocation of the CI study was not a no-op"; }
echo "second invocation: nothing to be done - OK"
echo "pipeline CI: OK${slurm_reason:+ (Slurm could not start: $slurm_reason)}"
