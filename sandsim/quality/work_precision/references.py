"""References of the work-precision study: Richardson estimates, observed orders and relative errors.

The reference value of each QoI is the Richardson estimate from the three
finest levels of the family's default option set (:func:`richardson`), the
finest value where the estimate is not trustworthy; Sod and Noh use the exact
solution (reference error 0, :func:`gas_density_error`).  Where an
independent converged solution exists (:data:`EXTERNAL_REFERENCES`: the bare
charge's ``p_so_peak``, ``t_arrival`` and ``i_so`` from a finite-volume
solution, its peaks sampled as peaks, :func:`external_reference`), it is the
reference, and the ladder's own Richardson estimate is kept beside it.  The loose slug is
also compared with Appendix C (``p_analytic``, ``t_pulse_analytic``), a
model-level reference the numerical solution need not converge to.  A QoI is
*trusted* (used by :func:`~sandsim.quality.work_precision.defaults.choose_defaults`)
when its Richardson estimate is valid or its two finest levels agree within
the tolerance; the others (a divergent impact peak, near-zero static
pressures that are gauge noise) are reported, never hidden.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

DEFAULT_TOLERANCE = 0.01
"""Relative error every trusted QoI must meet for :func:`choose_defaults` (1 %)."""

STATUS_EXTRAPOLATED = 0
STATUS_NON_MONOTONE = 1
STATUS_LOW_ORDER = 2
STATUS_EXACT = 3
STATUS_EXTERNAL = 4
STATUS_NAMES = {
    STATUS_EXTRAPOLATED: "extrapolated",
    STATUS_NON_MONOTONE: "non-monotone or zero differences (finest level used)",
    STATUS_LOW_ORDER: "order below min_order (finest level used)",
    STATUS_EXACT: "exact reference",
    STATUS_EXTERNAL: "independent converged solution (EXTERNAL_REFERENCES)",
}

EXTERNAL_REFERENCES = {
    "bare": Path(__file__).resolve().parents[3] / "tests" / "data" / "bare_fv_reference.json",
}
"""Independent references per charge shell: a JSON file with ``standoffs`` and, per QoI,
``estimate`` (the converged value per stand-off) and ``finest_minus_estimate_rel`` (its own
extrapolation correction).  The bare charge's is a finite-volume solution (PyClaw, HLLE,
0.5-0.0625 mm cells, Richardson-extrapolated) of the same γ = 1.4 products and air, with
the scene's definitions: arrival at 1e-3 of ambient, ``p_so_peak`` the largest
overpressure sampled every step, ``i_so`` to the first zero crossing."""

TRUST_OK = 0
TRUST_UNRESOLVED = 1
TRUST_LARGE_CORRECTION = 2
TRUST_NOISE = 3
TRUST_REPORTED = 4
TRUST_NAMES = {
    TRUST_OK: "trusted",
    TRUST_UNRESOLVED: "not extrapolated and the two finest levels differ by more than the tolerance",
    TRUST_LARGE_CORRECTION: "the Richardson correction to the finest level exceeds the tolerance",
    TRUST_NOISE: "noise level: below NOISE_FRACTION of the same QoI's largest value over the stand-offs",
    TRUST_REPORTED: "reported only: resolution-dependent by definition (REPORTED_QOIS), never chosen on",
}

NOISE_FRACTION = 1e-2
"""A per-gauge QoI whose reference is below this fraction of the largest
reference of the same QoI over the stand-offs is gauge noise (e.g. the wet
shell's static pressure beyond 0.1 m: a few hundred Pa against 12 MPa); its
relative error means nothing and it is not trusted."""

MIN_ORDER = 0.5
"""Observed orders below this are reported, but not used to extrapolate: a
correction (q_h - q_2h)/(2^p - 1) with p << 1 amplifies the last difference
many times and is not an asymptotic estimate."""


def external_reference(shell, path=None):
    """{(qoi, standoff): (estimate, |its extrapolation correction|)} of the independent reference of ``shell``.

    Empty where the shell has none or its file is missing (an installed
    package without the test data): the ladder's Richardson estimate is then
    the reference.
    """
    path = Path(path) if path is not None else EXTERNAL_REFERENCES.get(shell)
    if path is None or not path.is_file():
        return {}
    data = json.loads(path.read_text())
    out = {}
    for qoi, entry in data.items():
        if not isinstance(entry, dict) or "estimate" not in entry:
            continue
        corrections = entry.get("finest_minus_estimate_rel", [math.nan] * len(entry["estimate"]))
        for s, value, corr in zip(data["standoffs"], entry["estimate"], corrections):
            out[(qoi, float(s))] = (float(value), abs(float(corr)))
    return out


def observed_order(q_coarse, q_mid, q_fine, ratio=2.0):
    """Observed order p = log_r((q_4h - q_2h)/(q_2h - q_h)) from three levels refined by ``ratio``.

    Returns NaN when a value is not finite, a difference is zero, the two
    differences change sign (non-monotone) or the finer difference is not
    smaller (not converging).
    """
    q = np.asarray([q_coarse, q_mid, q_fine], dtype=float)
    if not np.all(np.isfinite(q)):
        return math.nan
    d_coarse, d_fine = q[1] - q[0], q[2] - q[1]
    if d_coarse == 0.0 or d_fine == 0.0 or np.sign(d_coarse) != np.sign(d_fine) or abs(d_fine) >= abs(d_coarse):
        return math.nan
    return math.log(d_coarse / d_fine) / math.log(ratio)


def richardson(q_coarse, q_mid, q_fine, ratio=2.0, min_order=MIN_ORDER):
    """Richardson estimate of the converged value from three levels.

    q* = q_h + (q_h - q_2h)/(r^p - 1) with the observed order p of
    :func:`observed_order`.  Returns ``(q_star, p, status)``: where p is NaN
    (non-monotone or zero differences) or below ``min_order`` the finest value
    is returned instead, with status :data:`STATUS_NON_MONOTONE` or
    :data:`STATUS_LOW_ORDER` (p is still returned in the latter case).
    """
    p = observed_order(q_coarse, q_mid, q_fine, ratio)
    if not np.isfinite(p):
        return float(q_fine), math.nan, STATUS_NON_MONOTONE
    if p < min_order:
        return float(q_fine), p, STATUS_LOW_ORDER
    return float(q_fine + (q_fine - q_mid) / (ratio**p - 1.0)), p, STATUS_EXTRAPOLATED


def fitted_order(n_elements, errors):
    """Least-squares order p of ``error ∝ n^-p`` (the negative log-log slope); NaN with < 2 usable points."""
    return -fitted_exponent(n_elements, errors)


def fitted_exponent(x, y):
    """Least-squares exponent b of ``y ∝ x^b``; NaN with < 2 usable points."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if np.count_nonzero(ok) < 2:
        return math.nan
    return float(np.polyfit(np.log(x[ok]), np.log(y[ok]), 1)[0])


def relative_change(value, reference):
    """|value - reference| / |reference|; NaN where the reference is zero or not finite."""
    value = np.asarray(value, dtype=float)
    reference = np.asarray(reference, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.abs(value - reference) / np.abs(reference)
    return np.where(np.isfinite(reference) & (reference != 0.0), out, np.nan)


def gas_density_error(problem, x, rho, t_end):
    """Relative L1 density error of a Sod or Noh result against the exact solution.

    Sod: ∫|ρ - ρ_exact| dx / ∫ρ_exact dx.  Noh (spherical): the same with
    weight r² (mass per steradian), over the whole mesh, wall-heating zone at
    the origin included (as in ``tests/test_gas_dynamics.py``).  Element
    widths are estimated from the centres (``np.gradient``).
    """
    from ...reference import noh_exact, sod_exact

    width = np.gradient(x)
    if problem == "sod":
        exact = sod_exact(x, t_end).density
        weight = width
    else:
        exact = noh_exact(x, t_end).density
        weight = width * x**2
    return float(np.sum(np.abs(rho - exact) * weight) / np.sum(exact * weight))
