"""Compiled (numba) helpers for a shared-time-grid history of several scalar signals.

Samples ``T[i]`` carry values ``V[i, c]`` and two derivatives: ``DL[i, c]`` (the limit from
the left, used as the right-end slope of interval ``i - 1``) and ``DR[i, c]`` (from the right,
the left-end slope of interval ``i``). Both agree where the signal is C1; a jump of the
derivative (an impact) is stored exactly. Reading is piecewise-cubic Hermite interpolation
with a cursor, which is O(1) for the nearly monotone queries of a delay equation.
Generic: nothing here knows about drilling.
"""

from __future__ import annotations

import numba as nb

#: ``locate`` walks this many samples from its cursor before it bisects
_WALK = 8


@nb.njit(cache=True, inline="always")
def locate(T, count, s, cursor):
    """Index ``i`` with ``T[i] <= s < T[i + 1]`` (0 before the start, ``count - 2`` at the end) in
    the strictly increasing ``T[:count]``: a short walk from ``cursor`` (the nearly monotone queries
    of a delay equation), else bisection (a delay that jumped, as a stuck bit's does)."""
    i = cursor
    if i > count - 2:
        i = count - 2
    if i < 0:
        i = 0
    for _ in range(_WALK):
        if i > 0 and T[i] > s:
            i -= 1
        elif i < count - 2 and T[i + 1] <= s:
            i += 1
        else:
            return i
    lo, hi = 0, count - 1  # the answer is the last index in [lo, hi - 1] with T <= s (or lo)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if T[mid] <= s:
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
def hermite_value(T, V, DL, DR, i, c, s):
    """Cubic Hermite value of column ``c`` on interval ``i`` at ``s``."""
    t0 = T[i]
    h = T[i + 1] - t0
    w00, w10, w01, w11 = hermite_weights((s - t0) / h, h)
    return w00 * V[i, c] + w10 * DR[i, c] + w01 * V[i + 1, c] + w11 * DL[i + 1, c]


@nb.njit(cache=True)
def compact(T, V, DL, DR, count, keep_from):
    """Drop samples before index ``keep_from``; returns the new count."""
    if keep_from <= 0:
        return count
    n = count - keep_from
    for i in range(n):
        T[i] = T[i + keep_from]
        for c in range(V.shape[1]):
            V[i, c] = V[i + keep_from, c]
            DL[i, c] = DL[i + keep_from, c]
            DR[i, c] = DR[i + keep_from, c]
    return n
