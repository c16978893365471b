"""Quality flags of a scene dataset: small measures of how far a result can be trusted.

Every function takes plain numbers or arrays and returns numbers, so that any
scene (slug, charges) can use them:

* :func:`trace_roughness` — the rms change of a trace between samples over its
  mean: ≈ 0 for a smooth trace, ≈ 1 or more when it rattles;
* :func:`total_variation_ratio` — total variation over twice the peak: 1 for a
  single hump (monotone rise, monotone fall), > 1 for every extra swing;
* :func:`cfl_step_estimate` and :func:`steps_over_cfl_minimum` — the steps the
  CFL limit of a reference state alone would need over the run, and the steps
  taken over that number (what the step-growth limit, the viscous and volume
  limits and thinning elements cost);
* :func:`plateau_spread` — the spread of a trace over its plateau window,
  relative to its median (0 for a flat plateau);
* :func:`quality_flag` and :func:`flag_attributes` — a CF-style integer flag
  (``flag_masks``, ``flag_meanings``) built from those measures and η of
  Appendix A (Eq. A.5), with the thresholds below.
"""

from __future__ import annotations

import math

import numpy as np

ROUGHNESS_LIMIT = 0.5
"""``rough_trace`` above this trace roughness: sample-to-sample swings of half the mean
(e.g. an arrival-by-arrival rattle), so the trace's values are not a usable load history.
(The total variation ratio does not separate these: a plateau of 600 samples with ±3 %
ringing already has a ratio of ~9.)"""
ETA_LIMIT = 0.1
"""``eta_not_small`` above this η (Eq. A.5): the paper's condition η ≪ 1 for neglecting
the grain temperature (Bagnold's no-temperature assumption) is marginal or violated."""
CFL_OVER_LIMIT = 10.0
"""``far_over_cfl_minimum`` above this many times the steps the CFL limit alone would need."""
PLATEAU_SPREAD_LIMIT = 0.5
"""``plateau_unresolved`` above this plateau spread (10-90 % range over the median): the trace
does not hold a level within about ±25 %, so a plateau value is a mean, not a level it holds."""

FLAG_MEANINGS = ("rough_trace", "eta_not_small", "far_over_cfl_minimum", "plateau_unresolved")
FLAG_MASKS = tuple(1 << k for k in range(len(FLAG_MEANINGS)))


def trace_roughness(trace):
    """rms of the sample-to-sample change of ``trace`` over its mean magnitude (0: constant).

    Scale-free and independent of the trace length: a smooth pulse sampled
    N times gives O(1/N), noise of relative rms s about 1.4 s, a trace
    alternating between 0 and 2× its mean 2.  NaN for fewer than two
    samples or a zero mean.
    """
    p = np.asarray(trace, dtype=float)
    if p.size < 2:
        return math.nan
    mean = float(np.mean(np.abs(p)))
    if not mean > 0.0:
        return math.nan
    return float(np.sqrt(np.mean(np.diff(p) ** 2)) / mean)


def total_variation_ratio(trace):
    """Total variation of ``trace`` over twice its peak magnitude (1: a single hump).

    The trace is taken to start and end at zero (a pulse), so the rise from
    and the fall to zero count: TV = Σ|Δp| with zeros padded at both ends.
    A trace that rises monotonically to its peak and falls monotonically
    back gives exactly 1, whatever its shape (a spike on a plateau
    included); every extra swing of size s adds s / peak.  NaN for an empty
    or all-zero trace.
    """
    p = np.asarray(trace, dtype=float)
    if p.size == 0:
        return math.nan
    peak = float(np.max(np.abs(p)))
    if not peak > 0.0:
        return math.nan
    padded = np.concatenate(([0.0], p, [0.0]))
    return float(np.sum(np.abs(np.diff(padded))) / (2.0 * peak))


def cfl_step_estimate(t_end, cfl, dt_stable):
    """Steps a run to ``t_end`` would take at ``cfl`` × the stable step ``dt_stable`` of a reference state.

    ``t_end / (cfl · dt_stable)``; ``dt_stable`` is min Δx/c of the state the
    scene names (the slug: its consolidated initial elements; the charges:
    the initial mesh), so the estimate is the CFL minimum for that state.
    """
    return float(t_end) / (float(cfl) * float(dt_stable))


def steps_over_cfl_minimum(n_steps, t_end, cfl, dt_stable):
    """Steps taken over :func:`cfl_step_estimate` (1: the run took only what the CFL limit needs)."""
    return float(n_steps) / cfl_step_estimate(t_end, cfl, dt_stable)


def plateau_spread(window, low=10.0, high=90.0):
    """(p_high - p_low) / median of ``window`` (percentiles ``low``, ``high``): 0 for a flat plateau.

    NaN for an empty window or a non-positive median.
    """
    w = np.asarray(window, dtype=float)
    if w.size == 0:
        return math.nan
    median = float(np.median(w))
    if not median > 0.0:
        return math.nan
    lo, hi = np.percentile(w, [low, high])
    return float((hi - lo) / median)


def quality_flag(roughness=math.nan, eta=math.nan, steps_over_cfl=math.nan, spread=math.nan):
    """The CF-style integer flag: the sum of the masks of the conditions met (0: none).

    ``rough_trace`` (1): roughness > ``ROUGHNESS_LIMIT``; ``eta_not_small``
    (2): η > ``ETA_LIMIT`` (η = inf, e = 1, counts); ``far_over_cfl_minimum``
    (4): steps_over_cfl > ``CFL_OVER_LIMIT``; ``plateau_unresolved`` (8):
    spread > ``PLATEAU_SPREAD_LIMIT``.  A NaN measure (not applicable) sets
    no flag.
    """
    conditions = (roughness > ROUGHNESS_LIMIT, eta > ETA_LIMIT, steps_over_cfl > CFL_OVER_LIMIT,
                  spread > PLATEAU_SPREAD_LIMIT)
    return int(sum(mask for mask, met in zip(FLAG_MASKS, conditions) if met))


def flag_meanings_of(flag):
    """The meanings set in ``flag`` (a list of names)."""
    return [name for name, mask in zip(FLAG_MEANINGS, FLAG_MASKS) if int(flag) & mask]


def flag_attributes():
    """CF attributes of a ``quality_flag`` variable: ``flag_masks``, ``flag_meanings``, a comment with thresholds."""
    return dict(
        units="1",
        long_name="quality flag (bit field; 0: no condition met)",
        flag_masks=np.array(FLAG_MASKS, dtype=np.int32),
        flag_meanings=" ".join(FLAG_MEANINGS),
        valid_range=np.array([0, sum(FLAG_MASKS)], dtype=np.int32),
        comment=(f"rough_trace: trace roughness (rms change between samples / mean) > {ROUGHNESS_LIMIT:g}; "
                 f"eta_not_small: eta of Eq. A.5 > {ETA_LIMIT:g} (grain temperature not negligible); "
                 f"far_over_cfl_minimum: steps taken > {CFL_OVER_LIMIT:g} x the CFL minimum; "
                 f"plateau_unresolved: (p90 - p10)/median over the plateau window > {PLATEAU_SPREAD_LIMIT:g}"),
    )
