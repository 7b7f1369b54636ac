"""A growing history of a scalar signal with its derivative, read by cubic Hermite interpolation.

Delay equations need ``x(t - tau)`` between stored steps. Storing the derivative with each
sample gives the third-order accurate (fourth-order local) piecewise-cubic Hermite interpolant
that is C1 across samples; a switching instant stored as a sample keeps a kink of ``x'`` out of
the interior of every interval.
"""

from __future__ import annotations

from bisect import bisect_right

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from ..errors import ArgumentError

__all__ = ["HermiteHistory", "hermite_interpolate", "hermite_cubic", "hermite_weights"]


def hermite_weights(r, h):
    """The cubic Hermite weights of ``(x0, x0', x1, x1')`` at the fraction ``r`` (a float or an array) of
    an interval of length ``h``: the package's one Python copy of the formula (the compiled one is
    :func:`stickslip_ctrl.integrate.hermite_numba.hermite_weights`).

    Parameters
    ----------
    r : float or ndarray
        The fraction of the interval, in [0, 1].
    h : float
        The interval's length.

    Returns
    -------
    tuple of four floats or ndarrays
        The weights of ``x0``, ``x0'``, ``x1``, ``x1'``.
    """
    r2 = r * r
    r3 = r2 * r
    return 2 * r3 - 3 * r2 + 1, (r3 - 2 * r2 + r) * h, -2 * r3 + 3 * r2, (r3 - r2) * h


def hermite_cubic(r: float, h: float, x0: float, d0: float, x1: float, d1: float) -> tuple[float, float]:
    """Value and slope of the cubic Hermite interpolant on an interval of length ``h`` at the fraction
    ``r`` of it, from the end values ``x0, x1`` and end slopes ``d0, d1``.

    Parameters
    ----------
    r : float
        The fraction of the interval.
    h : float
        The interval's length.
    x0, d0, x1, d1 : float
        The end values and slopes.

    Returns
    -------
    value, slope : float
    """
    w00, w10, w01, w11 = hermite_weights(r, h)
    value = w00 * x0 + w10 * d0 + w01 * x1 + w11 * d1
    r2 = r * r
    slope = (6 * r2 - 6 * r) * (x0 - x1) / h + (3 * r2 - 4 * r + 1) * d0 + (3 * r2 - 2 * r) * d1
    return value, slope


def hermite_interpolate(t, x, dx, at) -> tuple[np.ndarray, np.ndarray]:
    """Piecewise-cubic Hermite value and slope at the points ``at`` from samples ``(t, x, x')``
    (``scipy.interpolate.CubicHermiteSpline``; a point outside ``t`` uses the nearest end interval).

    Parameters
    ----------
    t : array_like
        Increasing sample times.
    x, dx : array_like
        The samples and their slopes.
    at : array_like
        Where to interpolate.

    Returns
    -------
    value, slope : ndarray
    """
    spline = CubicHermiteSpline(np.asarray(t, float), np.asarray(x, float), np.asarray(dx, float))
    at = np.asarray(at, dtype=float)
    return spline(at), spline(at, 1)


class HermiteHistory:
    """Samples ``(t, x, x')`` at increasing times; :meth:`__call__` interpolates ``x``.

    Before the first sample, ``initial(t)`` (a callable returning ``(x, x')``) is used when it
    was given; otherwise reading there is an error.

    Parameters
    ----------
    initial : callable, optional
        ``initial(t) -> (x, x')`` before the first sample.
    """

    __slots__ = ("t", "x", "dx", "initial")

    def __init__(self, initial=None):
        self.t: list[float] = []
        self.x: list[float] = []
        self.dx: list[float] = []
        self.initial = initial

    def append(self, t: float, x: float, dx: float) -> None:
        if self.t and t < self.t[-1]:
            raise ArgumentError(f"history times must not decrease: {t!r} after {self.t[-1]!r}")
        if self.t and t == self.t[-1]:  # a restart at the same instant replaces the sample
            self.x[-1], self.dx[-1] = x, dx
            return
        self.t.append(t)
        self.x.append(x)
        self.dx.append(dx)

    def __call__(self, t: float) -> float:
        return self.value_and_slope(t)[0]

    def value_and_slope(self, t: float) -> tuple[float, float]:
        ts = self.t
        if not ts or t < ts[0]:
            if self.initial is None:
                raise ArgumentError(f"no history at t = {t!r} (it starts at {ts[0] if ts else 'nothing'!r})")
            return self.initial(t)
        i = bisect_right(ts, t) - 1
        if i >= len(ts) - 1:
            if t > ts[-1] + 1e-12 * max(1.0, abs(ts[-1])):
                raise ArgumentError(f"history read at t = {t!r}, after its last sample {ts[-1]!r}")
            return self.x[-1], self.dx[-1]
        h = ts[i + 1] - ts[i]
        return hermite_cubic((t - ts[i]) / h, h, self.x[i], self.dx[i], self.x[i + 1], self.dx[i + 1])
