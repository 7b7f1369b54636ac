"""Argument checks shared by the package: each error names the argument and the accepted range."""

from __future__ import annotations

import math
import numbers

__all__ = ["check_real", "check_count"]


def check_real(name: str, value, *, positive: bool = False, nonnegative: bool = False,
               allow_inf: bool = False) -> float:
    """Return ``value`` as a float, or raise ``ValueError`` naming ``name`` and its range."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if positive and not value > 0.0:
        raise ValueError(f"{name} must be > 0 (accepted range (0, inf)), got {value!r}")
    if nonnegative and not value >= 0.0:
        raise ValueError(f"{name} must be >= 0 (accepted range [0, inf)), got {value!r}")
    return value


def check_count(name: str, value, *, minimum: int = 1) -> int:
    """Return ``value`` as an int if it is a whole number ``>= minimum``."""
    if (isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(float(value))
            or float(value) != int(value) or int(value) < minimum):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)
