"""Converged references of the sand shells: Richardson estimates from a refinement ladder.

The dry and wet shells (§5.2) have no exact solution and no independent peer
solver; their reference is the scene itself, refined far past any default:
the paper's mesh (100 gas + 400 sand elements, merge floor 2e-8 s) doubled
twice, with the merge floor halved at each doubling and the documented
artificial viscosity (0.2, 2.0) throughout, so that the reference does not
share the defaults' mesh, floor or viscosity.  Each quantity of interest
(``t_arrival``, ``I_s``, ``p_d_peak`` at every stand-off) gets the estimate
q_h + (q_h - q_2h)/(2^p - 1) from its observed order p
(:func:`~sandsim.quality.work_precision.references.richardson`), or the
finest value where the ladder is not monotone.  Peaks are sampled at the
gauges every step, exactly as the scene reports them.

``python -m sandsim.quality.shell_reference --out tests/data`` writes
``dry_ladder_reference.json`` and ``wet_ladder_reference.json`` (about a
minute each on 2 cores), in the layout of the bare charge's finite-volume
reference (``standoffs``, and per quantity ``estimate`` and
``finest_minus_estimate_rel``).
"""

from __future__ import annotations

import math

import numpy as np

QUANTITIES = ("t_arrival", "I_s", "p_d_peak")
STANDOFFS = (0.1, 0.2, 0.3, 0.5, 0.7, 0.9)
SCALES = (1, 2, 4)
"""Refinements of the paper's mesh on the ladder (100 + 400 → 400 + 1600 elements)."""


def ladder_run(shell, scale, standoffs=STANDOFFS):
    """One ladder level: ``scale`` × the paper's mesh, merge floor 2e-8 s / scale, viscosity (0.2, 2.0)."""
    from .. import SolverSettings, run_charge
    from ..scenes import charge

    return run_charge(shell=shell, standoffs=standoffs, n_snapshots=0,
                      n_elements_gas=charge.PAPER_N_ELEMENTS_GAS * scale,
                      n_elements_sand=charge.PAPER_N_ELEMENTS_SAND * scale,
                      settings=SolverSettings(merge_dt=charge.PAPER_MERGE_DT / scale),
                      gas_viscosity=charge.CHARGE_GAS_VISCOSITY, sand_viscosity=charge.CHARGE_SAND_VISCOSITY)


def converged_reference(shell, scales=SCALES, standoffs=STANDOFFS):
    """The ladder's levels and Richardson estimates for ``shell`` ("dry" or "wet"), JSON-ready."""
    from .. import __version__
    from .work_precision.references import STATUS_NAMES, richardson

    if shell not in ("dry", "wet"):
        raise ValueError(f"shell={shell!r}: valid: 'dry' or 'wet'")
    if len(scales) != 3 or not all(math.isclose(b / a, 2.0) for a, b in zip(scales, scales[1:])):
        raise ValueError(f"scales={scales!r}: three levels, each twice the last, are needed")
    runs = [ladder_run(shell, s, standoffs) for s in scales]
    out = {"solver": f"sandsim {__version__}, {shell} shell, scales {list(scales)} of 100 gas + 400 sand elements, "
                     f"merge_dt 2e-8 s / scale, viscosity (0.2, 2.0)",
           "standoffs": [float(s) for s in standoffs],
           "levels": [dict(n_elements_gas=int(r.attrs["n_elements_gas"]),
                           n_elements_sand=int(r.attrs["n_elements_sand"]), merge_dt=float(r.attrs["merge_dt"]),
                           n_steps=int(r.attrs["n_steps"]),
                           wall_time_s=float(r.attrs["wall_time_s"]),
                           **{q: r[q].values.tolist() for q in QUANTITIES}) for r in runs]}
    for q in QUANTITIES:
        values = np.array([r[q].values for r in runs])  # level, standoff
        fits = [richardson(*values[:, k]) for k in range(values.shape[1])]
        estimate = np.array([f[0] for f in fits])
        out[q] = dict(estimate=estimate.tolist(), observed_order=[f[1] for f in fits],
                      status=[STATUS_NAMES[f[2]] for f in fits],
                      finest_minus_estimate_rel=((values[-1] - estimate) / estimate).tolist(),
                      two_finest_rel=((values[-1] - values[-2]) / values[-2]).tolist())
    return out


def main(argv=None):
    import argparse
    import json
    from pathlib import Path

    parser = argparse.ArgumentParser(description="Converged ladder references of the dry and wet sand shells")
    parser.add_argument("--shells", nargs="+", default=["dry", "wet"], choices=["dry", "wet"])
    parser.add_argument("--out", default=None, help="folder for <shell>_ladder_reference.json (default: print)")
    args = parser.parse_args(argv)
    for shell in args.shells:
        text = json.dumps(converged_reference(shell), indent=1)
        if args.out:
            path = Path(args.out) / f"{shell}_ladder_reference.json"
            path.write_text(text + "\n")
            print(f"wrote {path}")
        else:
            print(text)


if __name__ == "__main__":
    main()
