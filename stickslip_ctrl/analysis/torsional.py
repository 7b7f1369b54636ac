"""The averaged torsional dynamics (30)-(31) as a linear design model (32)-(34), (38)."""

from __future__ import annotations

import math

import numpy as np

from ..dde import LinearDDE

__all__ = ["design_model_from_coefficients", "SURFACE_OUTPUTS"]

#: ``C`` of (38): the surface angle ``theta`` and speed ``theta'`` are measured.
SURFACE_OUTPUTS = np.array([[0.0, 0.0, 1.0, 0.0],
                            [0.0, 0.0, 0.0, 1.0]])


def _finite(name: str, value: float, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not np.isscalar(value) or not math.isfinite(float(value)):
        raise ValueError(f"{name} must be a finite real number, got {value!r}")
    if positive and not float(value) > 0.0:
        raise ValueError(f"{name} must be > 0 (accepted range (0, inf)), got {value!r}")
    return float(value)


def design_model_from_coefficients(c: float, rho: float, tau_n0: float) -> LinearDDE:
    """The torsional design model (32)-(34) with the constant delay ``tau_n0`` (41).

    State ``x = [phi - n v0 beta A (tau_n0 - tau_n^crit), phi', theta, theta']``;
    ``A0``, ``A1 = c e2 e1^T`` and ``B = e4/rho`` as in (34), outputs ``C`` of (38).
    ``c = n v0 (beta A - 1)/omega0`` is the averaged velocity-weakening coefficient.
    """
    c = _finite("c", c)
    rho = _finite("rho", rho, positive=True)
    tau_n0 = _finite("tau_n0", tau_n0, positive=True)
    A0 = np.array([[0.0, 1.0, 0.0, 0.0],
                   [-(1.0 + c), 0.0, 1.0, 0.0],
                   [0.0, 0.0, 0.0, 1.0],
                   [1.0 / rho, 0.0, -1.0 / rho, 0.0]])
    A1 = np.zeros((4, 4))
    A1[1, 0] = c
    B = np.array([[0.0], [0.0], [0.0], [1.0 / rho]])
    return LinearDDE(A0, [(A1, tau_n0)], B=B, C=SURFACE_OUTPUTS)
