"""Argument checks shared by the package: each error names the argument and the accepted range."""

from __future__ import annotations

import inspect
import math
import numbers

from .errors import ArgumentError, ArgumentTypeError

__all__ = ["check_real", "check_count", "check_seed", "keyword_parameters", "check_options", "MAX_SEED"]


def check_real(
    name: str, value, *, positive: bool = False, nonnegative: bool = False, allow_inf: bool = False
) -> float:
    """Return ``value`` as a float; raise :class:`ArgumentTypeError` (a ``TypeError``) for a non-number
    and :class:`ArgumentError` (a ``ValueError``) outside the range, naming ``name`` and the range."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentTypeError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise ArgumentError(f"{name} must be finite, got {value!r}")
    if positive and not value > 0.0:
        raise ArgumentError(f"{name} must be > 0 (accepted range (0, inf)), got {value!r}")
    if nonnegative and not value >= 0.0:
        raise ArgumentError(f"{name} must be >= 0 (accepted range [0, inf)), got {value!r}")
    return value


def check_count(name: str, value, *, minimum: int = 1, maximum: int | None = None) -> int:
    """Return ``value`` as an int if it is a whole number in ``[minimum, maximum]``.

    A non-number raises :class:`ArgumentTypeError`; a number that is not whole or is out of range,
    :class:`ArgumentError`.
    """
    accepted = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum:,}]"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentTypeError(f"{name} must be an integer {accepted}, got {value!r}")
    if not math.isfinite(float(value)) or float(value) != int(value) or int(value) < minimum:
        raise ArgumentError(f"{name} must be an integer {accepted}, got {value!r}")
    if maximum is not None and int(value) > maximum:
        raise ArgumentError(f"{name} must be an integer {accepted}, got {value!r}")
    return int(value)


#: the largest seed accepted (numpy's generators take any non-negative integer; this keeps seeds
#: that a JSON file or a command line can carry exactly)
MAX_SEED = 2**63 - 1


def check_seed(name: str, value) -> int:
    """Return a random seed ``value``: a whole number in ``[0, MAX_SEED]`` (named errors otherwise)."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool) and not float(value).is_integer():
        raise ArgumentError(f"{name} must be a whole number in [0, {MAX_SEED}], got {value!r}")
    return check_count(name, value, minimum=0, maximum=MAX_SEED)


def keyword_parameters(*functions) -> frozenset[str]:
    """The names of the keyword-only parameters of ``functions``: what an options dictionary
    forwarded to them may hold."""
    return frozenset(
        name
        for function in functions
        for name, parameter in inspect.signature(function).parameters.items()
        if parameter.kind is parameter.KEYWORD_ONLY
    )


def check_options(options: dict, accepted, where: str) -> None:
    """Raise :class:`ArgumentTypeError` (a ``TypeError``, like Python's own for an unexpected
    keyword) naming every key of ``options`` that is not ``accepted``, and what is accepted."""
    unknown = sorted(set(options) - set(accepted))
    if unknown:
        raise ArgumentTypeError(f"{where} got unexpected keyword argument(s) {unknown}; accepted: {sorted(accepted)}")
