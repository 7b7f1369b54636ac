"""The package's exceptions: one base, each also the built-in a caller would catch.

* :class:`StickSlipError` (an ``Exception``) is the base of every error the package raises on
  purpose, so ``except StickSlipError`` catches them all;
* :class:`ArgumentError` (also a ``ValueError``): an argument with a bad value, named with its
  accepted range; :class:`ArgumentTypeError` (also a ``TypeError``): an argument of the wrong type;
* :class:`NumericalError` (also a ``RuntimeError``): a computation that failed or could not be
  trusted (an unconverged spectrum, an infeasible LMI, no stabilising gain, bit bounce); each
  carries the partial information a user needs.
"""

from __future__ import annotations

__all__ = [
    "StickSlipError",
    "ArgumentError",
    "ArgumentTypeError",
    "NumericalError",
    "BitBounceError",
    "ConvergenceError",
    "NoAxialLimitCycleError",
]


class StickSlipError(Exception):
    """Base class of every error the package raises."""


class ArgumentError(StickSlipError, ValueError):
    """An argument has a value outside its accepted range (the message names it and the range)."""


class ArgumentTypeError(StickSlipError, TypeError):
    """An argument has the wrong type (the message names it and the type expected)."""


class NumericalError(StickSlipError, RuntimeError):
    """A numerical computation failed or could not be trusted; subclasses carry what it had."""


class BitBounceError(NumericalError):
    """The depth of cut became negative: the bit left the rock, outside the model's validity.

    ``time`` is when it happened and ``state`` what the state was.
    """

    def __init__(self, message: str, *, time: float, state: dict):
        super().__init__(message)
        self.time = time
        self.state = state


class ConvergenceError(NumericalError):
    """An iteration (limit-cycle search, root finder, optimiser) did not converge; ``partial`` holds what it had."""

    def __init__(self, message: str, *, partial=None):
        super().__init__(message)
        self.partial = partial


class NoAxialLimitCycleError(StickSlipError, ValueError):
    """The axial dynamics (22) have no stick-slip limit cycle, so the averaging of Section III has nothing to average.

    Raised for parameters whose axial equilibrium is stable at every delay (strong axial damping
    ``gamma_bar`` for its ``eta_bar``): the bit does not vibrate axially at any rotation speed, the
    averaged contact (23)-(24) and with it the design model (32)-(35) are undefined. ``gamma_bar``
    and ``eta_bar`` are the values concerned. (A ``ValueError`` too: it is the parameters that
    fall outside the analysis.)
    """

    def __init__(self, message: str, *, gamma_bar: float, eta_bar: float):
        super().__init__(message)
        self.gamma_bar = gamma_bar
        self.eta_bar = eta_bar
