"""Small validators shared by the dataclasses that hold parameters and gains."""

from __future__ import annotations

import math
import numbers

from quadtrack.errors import ParameterError

# The compiled loop counts steps, samples and delays in int64: a larger count would overflow.
INT64_MAX = 2**63 - 1


def positive(owner: str, name: str, value: object) -> float:
    """Return ``value`` as a float, refusing anything not finite and strictly positive."""
    number = finite(owner, name, value)
    if number <= 0.0:
        raise ParameterError(f"{owner}.{name} must be > 0, got {number!r}")
    return number


def non_negative(owner: str, name: str, value: object) -> float:
    """Return ``value`` as a float, refusing anything not finite or negative."""
    number = finite(owner, name, value)
    if number < 0.0:
        raise ParameterError(f"{owner}.{name} must be >= 0, got {number!r}")
    return number


def finite(owner: str, name: str, value: object) -> float:
    """Return ``value`` as a float, refusing booleans, non-numbers, NaN and infinities."""
    if isinstance(value, float):  # float and numpy.float64: the common case, no ABC check
        if not math.isfinite(value):
            raise ParameterError(f"{owner}.{name} must be finite, got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(
            f"{owner}.{name} must be a real number, got {type(value).__name__} {value!r}"
        )
    number = float(value)
    if not math.isfinite(number):
        raise ParameterError(f"{owner}.{name} must be finite, got {number!r}")
    return number


def whole_multiple(value: float, dt: float) -> int | None:
    """How many steps ``dt`` make ``value`` (>= 1), or None if it is not a whole multiple.

    One tolerance for every period checked against the step (duration, control period, noise
    sample period), so a scenario file, ``simulate`` and the noise agree on what they accept.
    """
    count = round(value / dt)
    if count < 1 or not math.isclose(count * dt, value, rel_tol=1e-9, abs_tol=1e-12):
        return None
    return int(count)
