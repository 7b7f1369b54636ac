"""Compiled (numba) history of several scalar signals on a shared time grid: one array, one row per sample.

A history is a float64 array ``H`` of shape ``(capacity, 1 + 3 n)`` for ``n`` signals, of which the
first ``count`` rows are filled; :func:`new_history` makes one. Row ``i`` holds the time
``H[i, TIME]`` and, for each signal ``c``, its value (column :func:`value_column`) and two
derivatives: the limit from the left (:func:`left_slope_column`, the right-end slope of interval
``i - 1``) and from the right (:func:`right_slope_column`, the left-end slope of interval ``i``).
Both agree where the signal is C1; a jump of the derivative (an impact) is stored exactly. One row
per sample keeps what an interpolation reads in two neighbouring rows.

Reading is piecewise-cubic Hermite interpolation (:func:`hermite_value`, with the first and second
derivatives :func:`hermite_jet`, and :func:`hermite_curvature_bound` of an interval) after
:func:`locate`,
which walks from a cursor: O(1) for the nearly monotone queries of a delay equation. A sample is
appended by writing its row (the right slopes once they are known); :func:`compact` drops the
samples no query reaches any more and :func:`grown` makes a copy with more room.
Generic: nothing here knows about drilling.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from .._numba_views import without_refcounts

#: the column of the sample times
TIME = 0
#: columns per signal: value, left slope, right slope
_PER_SIGNAL = 3
#: ``locate`` walks this many samples from its cursor before it bisects
_WALK = 8


@nb.njit(cache=True, inline="always")
def value_column(c):
    """The column of signal ``c``'s values."""
    return 1 + _PER_SIGNAL * c


@nb.njit(cache=True, inline="always")
def left_slope_column(c):
    """The column of signal ``c``'s derivative from the left (the end slope of the interval before)."""
    return 2 + _PER_SIGNAL * c


@nb.njit(cache=True, inline="always")
def right_slope_column(c):
    """The column of signal ``c``'s derivative from the right (the start slope of the interval after)."""
    return 3 + _PER_SIGNAL * c


@nb.njit(cache=True)
def new_history(capacity, signals):
    """An empty history with room for ``capacity`` samples of ``signals`` signals."""
    return np.empty((capacity, 1 + _PER_SIGNAL * signals))


@nb.njit(cache=True, inline="always")
def locate(H, count, s, cursor):
    """Index ``i`` with ``H[i, TIME] <= s < H[i + 1, TIME]`` (0 before the start, ``count - 2`` at
    the end) among the strictly increasing times of the first ``count`` samples: a short walk from
    ``cursor`` (the nearly monotone queries of a delay equation), else bisection (a delay that
    jumped, as a stuck bit's does)."""
    i = cursor
    if i > count - 2:
        i = count - 2
    if i < 0:
        i = 0
    for _ in range(_WALK):
        if i > 0 and H[i, TIME] > s:
            i -= 1
        elif i < count - 2 and H[i + 1, TIME] <= s:
            i += 1
        else:
            return i
    lo, hi = 0, count - 1  # the answer is the last index in [lo, hi - 1] with a time <= s (or lo)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if H[mid, TIME] <= s:
            lo = mid
        else:
            hi = mid
    return lo


@nb.njit(cache=True, inline="always")
def hermite_weights(r, h):
    """Cubic Hermite weights of (y0, y0', y1, y1') at the fraction ``r`` of an interval of length ``h``."""
    r2 = r * r
    r3 = r2 * r
    return 2.0 * r3 - 3.0 * r2 + 1.0, (r3 - 2.0 * r2 + r) * h, -2.0 * r3 + 3.0 * r2, (r3 - r2) * h


@nb.njit(cache=True, inline="always")
def hermite_value(H, i, c, s):
    """Cubic Hermite value of signal ``c`` on interval ``i`` (:func:`locate`) at ``s``."""
    t0 = H[i, TIME]
    h = H[i + 1, TIME] - t0
    w00, w10, w01, w11 = hermite_weights((s - t0) / h, h)
    return (
        w00 * H[i, value_column(c)]
        + w10 * H[i, right_slope_column(c)]
        + w01 * H[i + 1, value_column(c)]
        + w11 * H[i + 1, left_slope_column(c)]
    )


@nb.njit(cache=True, inline="always")
def hermite_jet(H, i, c, s):
    """Cubic Hermite value of signal ``c`` on interval ``i`` at ``s``, and its first and second
    derivatives there."""
    t0 = H[i, TIME]
    h = H[i + 1, TIME] - t0
    per_h = 1.0 / h  # one division for the three
    r = (s - t0) * per_h
    r2 = r * r
    x0, x1 = H[i, value_column(c)], H[i + 1, value_column(c)]
    d0, d1 = H[i, right_slope_column(c)], H[i + 1, left_slope_column(c)]
    w00, w10, w01, w11 = hermite_weights(r, h)
    value = w00 * x0 + w10 * d0 + w01 * x1 + w11 * d1
    fall = (x0 - x1) * per_h
    slope = (6.0 * r2 - 6.0 * r) * fall + (3.0 * r2 - 4.0 * r + 1.0) * d0 + (3.0 * r2 - 2.0 * r) * d1
    curvature = ((12.0 * r - 6.0) * fall + (6.0 * r - 4.0) * d0 + (6.0 * r - 2.0) * d1) * per_h
    return value, slope, curvature


@nb.njit(cache=True, inline="always")
def hermite_curvature_bound(H, i, c):
    """The largest ``|second derivative|`` of signal ``c``'s cubic on interval ``i``: the second
    derivative is linear on the interval, so the larger of its values at the two ends."""
    h = H[i + 1, TIME] - H[i, TIME]
    chord = 6.0 * (H[i + 1, value_column(c)] - H[i, value_column(c)]) / h
    d0, d1 = H[i, right_slope_column(c)], H[i + 1, left_slope_column(c)]
    return max(abs(chord - 4.0 * d0 - 2.0 * d1), abs(2.0 * d0 + 4.0 * d1 - chord)) / h


@without_refcounts
def compact(H, count, keep_from):
    """Drop the samples before index ``keep_from`` (the rows move up); returns the new count."""
    if keep_from <= 0:
        return count
    n = count - keep_from
    for i in range(n):
        for column in range(H.shape[1]):
            H[i, column] = H[i + keep_from, column]
    return n


@nb.njit(cache=True)
def grown(H, count, capacity):
    """A copy of the first ``count`` samples of ``H`` in a history with room for ``capacity``."""
    G = np.empty((capacity, H.shape[1]))
    G[:count] = H[:count]
    return G
