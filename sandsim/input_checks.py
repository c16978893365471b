"""Input checks shared by every public entry point.

Each check raises ``ValueError`` naming the parameter, its value and the valid
range, before any work is done.
"""

import math
import numbers


def check_number(name, value):
    """A finite real number (bools are rejected)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}={value!r} must be a finite real number")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name}={value!r} must be a finite real number")
    return value


def check_range(name, value, low=-math.inf, high=math.inf, low_open=True, high_open=False):
    """A finite number inside an interval; the message states the interval."""
    value = check_number(name, value)
    too_low = value <= low if low_open else value < low
    too_high = value >= high if high_open else value > high
    if too_low or too_high:
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        raise ValueError(f"{name}={value!r} is outside the valid range {left}{low}, {high}{right}")
    return value


def check_positive(name, value):
    """A finite number > 0."""
    return check_range(name, value, 0.0, math.inf, low_open=True, high_open=True)


def check_int(name, value, low, high=None):
    """An integer in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name}={value!r} must be an integer >= {low}")
    value = int(value)
    if value < low or (high is not None and value > high):
        bound = f"[{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name}={value!r} is outside the valid range {bound}")
    return value


def check_choice(name, value, choices):
    """One of a fixed set of strings."""
    if value not in choices:
        raise ValueError(f"{name}={value!r} must be one of {sorted(choices)}")
    return value
