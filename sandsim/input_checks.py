"""Input checks shared by every public entry point.

Each check raises ``ValueError`` naming the parameter, its value and the valid
range, before any work is done.
"""

import math
import numbers

import numpy as np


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


def check_bool(name, value):
    """True or False (numpy bools too); 0, 1 and strings such as "no" are rejected."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name}={value!r} must be True or False")


def check_instance(name, value, cls, what=None):
    """An instance of ``cls`` (the message names ``what``, default the class name)."""
    if not isinstance(value, cls):
        raise ValueError(f"{name}={value!r} must be {what or 'a ' + cls.__name__}")
    return value


def check_numbers(name, value, low=-math.inf, high=math.inf, low_open=True, high_open=False):
    """A non-empty sequence of finite real numbers inside an interval (or a single such number).

    Strings, bools (also as elements), nested sequences and mappings are
    rejected; returns a list of floats in the given order.
    """
    if isinstance(value, (str, bytes, dict)) or value is None:
        raise ValueError(f"{name}={value!r} must be a non-empty sequence of real numbers")
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        items = [value]
    else:
        try:
            items = list(value)
        except TypeError:
            raise ValueError(f"{name}={value!r} must be a non-empty sequence of real numbers") from None
    if not items:
        raise ValueError(f"{name}={value!r} must be a non-empty sequence of real numbers")
    return [check_range(f"{name}[{i}]", item, low, high, low_open, high_open) for i, item in enumerate(items)]


def check_viscosity(name, value):
    """An :class:`~sandsim.solver.mesh.ArtificialViscosity` with 0 <= linear <= 10 and 0 <= quadratic <= 100."""
    from .solver.mesh import ArtificialViscosity

    check_instance(name, value, ArtificialViscosity, "an ArtificialViscosity(linear, quadratic)")
    check_range(f"{name}.linear", value.linear, 0.0, 10.0, low_open=False)
    check_range(f"{name}.quadratic", value.quadratic, 0.0, 100.0, low_open=False)
    return value
