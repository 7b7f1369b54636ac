"""Exceptions that carry the partial information a user needs."""

from __future__ import annotations

__all__ = ["StickSlipError", "BitBounceError", "ConvergenceError"]


class StickSlipError(RuntimeError):
    """Base class of the package's numerical failures."""


class BitBounceError(StickSlipError):
    """The depth of cut became negative: the bit left the rock, outside the model's validity.

    ``time`` is when it happened and ``state`` what the state was.
    """

    def __init__(self, message: str, *, time: float, state: dict):
        super().__init__(message)
        self.time = time
        self.state = state


class ConvergenceError(StickSlipError):
    """An iteration (limit-cycle search, root finder, optimiser) did not converge; ``partial`` holds what it had."""

    def __init__(self, message: str, *, partial=None):
        super().__init__(message)
        self.partial = partial
