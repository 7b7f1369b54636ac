"""Compiled (numba) integration of the fast axial model (19)-(21) to its limit cycle.

The algorithm of :func:`~stickslip_ctrl.analysis.axial.axial_limit_cycle`: RK4 with a fixed step
in the slip phases, the exact stick phase (``u~' = -1``, ``u~`` falling at unit rate), switching
instants located inside the step (Brent's method on the cubic Hermite interpolant of ``u~' + 1``
and on the stick's contact value), the delay's kinks (a switch at ``t`` gives one at ``t + taub_n``)
made step ends, and a cubic Hermite history of ``u~``. It runs from the equilibrium history with
a kick until the stick-to-stick time has settled (or, for the averaging, until the Aitken
extrapolations of the periods and mean contacts have), then integrates the mean contact (23)
over the last period by composite 4-point Gauss quadrature.

Array layout of the history (capacity ``n``): ``T`` times, ``U`` values of ``u~``, ``W`` its
derivative, ``ACC`` the second derivative (for reading ``u~'`` back by Hermite interpolation).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .._numba_views import without_refcounts
from ..integrate.hermite_numba import hermite_weights

SLIP, STICK, SLIP_UP = 0, 1, 2  # u~' > -1 (g = 0), u~' = -1 (g in [0, 1]), u~' < -1 (g = 1)

#: statuses of :func:`integrate_to_limit_cycle` (``EXTRAPOLATED``: settled by the Aitken limits of
#: :func:`_period_limit_settled` and :func:`_mean_limit_settled`)
SETTLED, NOT_SETTLED, BOUNCE, HISTORY_FULL, LOG_FULL, EXTRAPOLATED = 0, 1, 2, 3, 4, 5

#: the constants of one run (``par``): k = etab^2 + 1, c = gammab, taub_n, lambda/v0b, u0
P_K, P_C, P_TAU, P_L, P_U0 = 0, 1, 2, 3, 4
#: the scalars of one run's result (``info``)
I_STATUS, I_COUNT, I_SWITCHES, I_ONSETS, I_TIME, I_U, I_W = 0, 1, 2, 3, 4, 5, 6
N_INFO = 7
#: the extrapolation's record (``ex``): the last three cycles' periods (oldest first), their Aitken
#: limit and ratio of successive differences; the same for the mean contacts, and the cycle (numbered
#: by its closing stick onset) whose mean was recorded last
X_PERIODS, X_PERIOD_LIMIT, X_PERIOD_RATIO, X_MEANS, X_MEAN_LIMIT, X_MEAN_CYCLE = 0, 3, 4, 5, 8, 9
N_EX = 10
#: extrapolate only from this many cycles on (the first cycles grow from the equilibrium, not yet
#: geometrically), and only while successive ratio estimates agree this well
MIN_EXTRAPOLATION_CYCLES, RATIO_AGREEMENT = 10, 1e-2

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)


@without_refcounts
def _locate(T, count, s):
    """The last index ``i`` with ``T[i] <= s`` (as ``bisect_right - 1``), by binary search (a cursor
    kept between reads is slower: the shared mutable state defeats numba's inlining)."""
    lo, hi = 0, count  # bisect_right: the first index with T[i] > s
    while lo < hi:
        mid = (lo + hi) // 2
        if T[mid] > s:
            hi = mid
        else:
            lo = mid + 1
    return lo - 1


@without_refcounts
def _read(T, U, W, count, s, u0):
    """``u~(s)`` from the history (cubic Hermite), ``u0`` before its first sample."""
    if count == 0 or s < T[0]:
        return u0
    i = _locate(T, count, s)
    if i >= count - 1:
        return U[count - 1]
    h = T[i + 1] - T[i]
    w00, w10, w01, w11 = hermite_weights((s - T[i]) / h, h)
    return w00 * U[i] + w10 * W[i] + w01 * U[i + 1] + w11 * W[i + 1]


@without_refcounts
def _contact(par, T, U, W, count, t, u):
    """(lambda/v0b) g that keeps the stick: ``(etab^2 + 1) u - u(t - tau) - gammab``."""
    return par[P_K] * u - _read(T, U, W, count, t - par[P_TAU], par[P_U0]) - par[P_C]


@without_refcounts
def _slip_accel(par, lagged, u, w, mode):
    """``u~''`` in slip (``mode`` SLIP or SLIP_UP) from the delayed value ``lagged = u~(t - tau)``."""
    a = -par[P_C] * w - par[P_K] * u + lagged
    return a + par[P_L] if mode == SLIP_UP else a


@without_refcounts
def _accel(par, T, U, W, count, t, u, w, mode):
    """``u~''`` at ``t`` in ``mode`` (0 in stick), reading the delayed value from the history."""
    if mode == STICK:
        return 0.0
    return _slip_accel(par, _read(T, U, W, count, t - par[P_TAU], par[P_U0]), u, w, mode)


@without_refcounts
def _rk4(par, T, U, W, count, t, u, w, a, h, mode):
    """One RK4 step in slip; the delayed value is read once per stage time (the two middle stages
    share theirs). Returns the new ``(u, u')`` and ``u~(t + h - tau)``."""
    lag_half = _read(T, U, W, count, t + 0.5 * h - par[P_TAU], par[P_U0])
    lag_end = _read(T, U, W, count, t + h - par[P_TAU], par[P_U0])
    k2u, k2w = w + 0.5 * h * a, _slip_accel(par, lag_half, u + 0.5 * h * w, w + 0.5 * h * a, mode)
    k3u, k3w = w + 0.5 * h * k2w, _slip_accel(par, lag_half, u + 0.5 * h * k2u, w + 0.5 * h * k2w, mode)
    k4u, k4w = w + h * k3w, _slip_accel(par, lag_end, u + h * k3u, w + h * k3w, mode)
    return u + h / 6 * (w + 2 * k2u + 2 * k3u + k4u), w + h / 6 * (a + 2 * k2w + 2 * k3w + k4w), lag_end


@without_refcounts
def _mode_at_stick_velocity(par, T, U, W, count, t, u):
    """Filippov: which mode follows when u~' reaches -1."""
    value = _contact(par, T, U, W, count, t, u)
    if 0.0 <= value <= par[P_L]:
        return STICK
    return SLIP if value < 0.0 else SLIP_UP


@without_refcounts
def _stick_exit(par, T, U, W, count, t, u, s, bound):
    return _contact(par, T, U, W, count, s, u - (s - t)) - bound


@without_refcounts
def _cubic(r, h, f0, f1, d0, d1):
    w00, w10, w01, w11 = hermite_weights(r, h)
    return w00 * f0 + w10 * d0 + w01 * f1 + w11 * d1


@without_refcounts
def _brent(kind, xa, xb, xtol, rtol, par, T, U, W, count, q0, q1, q2, q3, q4):
    """A root in [xa, xb] by Brent's method (the algorithm of scipy's ``brentq``): ``kind`` 0 is the
    stick's exit (``_stick_exit`` with t, u, bound = q0, q1, q2), 1 the cubic ``_cubic`` (h, f0, f1,
    d0, d1 = q0 .. q4)."""
    def f(x):
        if kind == 0:
            return _stick_exit(par, T, U, W, count, q0, q1, x, q2)
        return _cubic(x, q0, q1, q2, q3, q4)

    xpre, xcur = xa, xb
    fpre, fcur = f(xpre), f(xcur)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    xblk, fblk, spre, scur = 0.0, 0.0, 0.0, 0.0
    for _ in range(100):
        if fpre != 0.0 and fcur != 0.0 and (fpre < 0.0) != (fcur < 0.0):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
                spre, scur = scur, stry
            else:
                spre, scur = sbis, sbis
        else:
            spre, scur = sbis, sbis
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur = f(xcur)
    return xcur


@without_refcounts
def _append(T, U, W, ACC, count, t, u, w, a):
    """Append a sample (a restart at the same instant replaces it); returns the new count."""
    if count > 0 and t == T[count - 1]:
        U[count - 1], W[count - 1], ACC[count - 1] = u, w, a
        return count
    T[count], U[count], W[count], ACC[count] = t, u, w, a
    return count + 1


@nb.njit(cache=True, _nrt=True)  # its slice copies need the runtime (explicit: not inherited)
def _compact(T, U, W, ACC, count, oldest):
    """Drop the samples before the last one at or before ``oldest``; returns the new count."""
    first = _locate(T, count, oldest) if T[0] <= oldest else 0
    if first <= 0:
        return count
    n = count - first
    T[:n], U[:n], W[:n], ACC[:n] = T[first:count], U[first:count], W[first:count], ACC[first:count]
    return n


@without_refcounts
def _settled(onsets, n_onsets, period_tol):
    """The last five stick onsets give four periods within ``period_tol`` (relative) of each other."""
    if n_onsets < 5:
        return False
    lo, hi = math.inf, -math.inf
    for j in range(n_onsets - 4, n_onsets):
        p = onsets[j] - onsets[j - 1]
        lo, hi = min(lo, p), max(hi, p)
    return hi - lo <= period_tol * (onsets[n_onsets - 1] - onsets[n_onsets - 2])


@without_refcounts
def _aitken(x0, x1, x2):
    """Aitken's delta-squared limit of three terms of a geometrically converging sequence and the
    ratio ``(x2 - x1)/(x1 - x0)``; ``(nan, nan)`` unless that ratio lies in (0, 1) (a monotone
    geometric approach), ``(x2, 0)`` once the sequence stands still."""
    d1, d2 = x1 - x0, x2 - x1
    if d2 == 0.0:
        return x2, 0.0
    if d1 == 0.0 or not 0.0 < d2 / d1 < 1.0:
        return math.nan, math.nan
    r = d2 / d1
    return x2 + d2 * r / (1.0 - r), r


@without_refcounts
def _push(ex, at, value):
    """Shift ``value`` into the three-term record starting at ``ex[at]``."""
    ex[at], ex[at + 1], ex[at + 2] = ex[at + 1], ex[at + 2], value


@without_refcounts
def _period_limit_settled(ex, cycles, period, tol):
    """Record the latest ``period``; True when its Aitken limit moved by at most ``tol`` (relative)
    since the previous cycle and the two latest ratio estimates agree to ``RATIO_AGREEMENT``.

    Past the growth from the equilibrium the approach to the limit cycle is geometric with one real
    dominant Floquet multiplier (about 0.89 per cycle near the default parameters), which this
    detects; any other approach (oscillating, complex) never passes and the run goes on."""
    _push(ex, X_PERIODS, period)
    if cycles < MIN_EXTRAPOLATION_CYCLES:
        ex[X_PERIOD_LIMIT] = ex[X_PERIOD_RATIO] = math.nan
        return False
    limit, ratio = _aitken(ex[X_PERIODS], ex[X_PERIODS + 1], ex[X_PERIODS + 2])
    settled = (abs(limit - ex[X_PERIOD_LIMIT]) <= tol * limit
               and abs(ratio - ex[X_PERIOD_RATIO]) <= RATIO_AGREEMENT * ratio)  # False on any nan
    ex[X_PERIOD_LIMIT], ex[X_PERIOD_RATIO] = limit, ratio
    return settled


@without_refcounts
def _mean_limit_settled(ex, par, step, T, U, W, count, SW_T, SW_M, n_sw, ONSETS, n_on, tol):
    """Record the mean contact (23) of the latest cycle (and of the three before it, when the record
    does not hold the previous one: means are computed only once the periods have settled, they
    cost more than the integration); True when its Aitken limit moved by at most ``tol`` (relative)."""
    last = n_on - 1
    first = last if ex[X_MEAN_CYCLE] == last - 1 else last - 3
    settled = False
    for j in range(first, last + 1):
        _push(ex, X_MEANS, mean_contact(par, step, T, U, W, count, SW_T, SW_M, n_sw, ONSETS[j - 1], ONSETS[j]))
        limit, _ = _aitken(ex[X_MEANS], ex[X_MEANS + 1], ex[X_MEANS + 2])
        settled = abs(limit - ex[X_MEAN_LIMIT]) <= tol * abs(limit)  # False on any nan
        ex[X_MEAN_LIMIT] = limit
    ex[X_MEAN_CYCLE] = last
    return settled


@without_refcounts
def integrate_to_limit_cycle(par, step, t_end, w0, period_tol, keep, T, U, W, ACC, SW_T, SW_M, ONSETS, info,
                             extrapolation_tol, ex):
    """Integrate (19) from the constant history ``u0`` with ``u~'(0) = w0`` until the stick-to-stick
    time settles (``SETTLED``) or ``t_end`` (``NOT_SETTLED``); ``BOUNCE`` if the depth of cut turns
    negative, ``HISTORY_FULL`` / ``LOG_FULL`` if an array ran out. Fills the arrays and ``info``.

    With ``extrapolation_tol > 0`` (0 turns it off; ``ex`` is then unused, else it starts as NaN)
    the run also stops (``EXTRAPOLATED``) when the Aitken limits of the periods and then of the
    mean contacts settle (:func:`_period_limit_settled`, :func:`_mean_limit_settled`); the limits
    are then in ``ex``, and ``keep`` must also cover the last four cycles.

    When the history arrays are full, the samples older than ``keep`` before the current time are
    dropped (every read lies within the delay, so this changes no number; ``keep`` must also cover
    what the caller reads afterwards: the last period and one delay before it)."""
    tau, L = par[P_TAU], par[P_L]
    t, u, w = 0.0, par[P_U0], w0
    count, n_sw, n_on, bp_head = 0, 0, 0, 0
    mode = SLIP if w > -1.0 else (STICK if w == -1.0 else SLIP_UP)
    if mode == STICK:
        mode = _mode_at_stick_velocity(par, T, U, W, 0, t, u)
        if mode != STICK:
            w += 1e-12 if mode == SLIP else -1e-12
    a = _accel(par, T, U, W, count, t, u, w, mode)
    count = _append(T, U, W, ACC, count, t, u, w, a)
    status = NOT_SETTLED
    while t < t_end:
        if count + 2 > T.size:
            count = _compact(T, U, W, ACC, count, t - keep)
            if count + 2 > T.size:
                status = HISTORY_FULL
                break
        h = min(step, t_end - t)
        while bp_head < n_sw and SW_T[bp_head] + tau <= t + 1e-12:
            bp_head += 1
        if bp_head < n_sw and SW_T[bp_head] + tau < t + h:
            h = SW_T[bp_head] + tau - t
        new_mode = mode
        lagged = math.nan  # u~(t - tau) at the step's end, where the step computed it
        if mode == STICK:
            t1, u1 = t + h, u - h
            c1 = _contact(par, T, U, W, count, t1, u1)
            if 0.0 <= c1 <= L:
                t, u = t1, u1
            else:
                bound = 0.0 if c1 < 0.0 else L
                te = _brent(0, t, t1, 1e-14, 1e-15, par, T, U, W, count, t, u, bound, 0.0, 0.0)
                u, t = u - (te - t), te
                new_mode = SLIP if bound == 0.0 else SLIP_UP
            w = -1.0
            a = _accel(par, T, U, W, count, t, u, w, new_mode)
        else:
            u1, w1, lagged = _rk4(par, T, U, W, count, t, u, w, a, h, mode)  # lagged: also the depth below
            a1 = _slip_accel(par, lagged, u1, w1, mode)
            crossed = (w1 <= -1.0) if mode == SLIP else (w1 >= -1.0)
            if crossed and w != -1.0:
                te = t + h * _brent(1, 0.0, 1.0, 1e-15, 1e-15, par, T, U, W, count, h, w + 1.0, w1 + 1.0, a, a1)
                he = te - t
                if he > 0:
                    u1, _, _ = _rk4(par, T, U, W, count, t, u, w, a, he, mode)
                t, u, w = te, u1, -1.0
                new_mode = _mode_at_stick_velocity(par, T, U, W, count, t, u)
                if new_mode == mode:  # grazing: keep the mode, step off the switching surface
                    w = -1.0 + (1e-14 if mode == SLIP else -1e-14)
                a = _accel(par, T, U, W, count, t, u, w, new_mode)
                lagged = math.nan
            else:
                t, u, w, a = t + h, u1, w1, a1
        if new_mode != mode:
            if n_sw == SW_T.size or n_on == ONSETS.size:
                status = LOG_FULL
                break
            SW_T[n_sw], SW_M[n_sw] = t, new_mode
            n_sw += 1
            if new_mode == STICK:
                ONSETS[n_on] = t
                n_on += 1
                count = _append(T, U, W, ACC, count, t, u, w, a)  # the onset closes the last cycle
                if _settled(ONSETS, n_on, period_tol):
                    status = SETTLED
                    break
                if (extrapolation_tol > 0.0 and n_on >= 2
                        and _period_limit_settled(ex, n_on - 1, t - ONSETS[n_on - 2], extrapolation_tol)
                        and _mean_limit_settled(ex, par, step, T, U, W, count, SW_T, SW_M, n_sw, ONSETS, n_on,
                                                extrapolation_tol)):
                    status = EXTRAPOLATED
                    break
            mode = new_mode
        count = _append(T, U, W, ACC, count, t, u, w, a)
        if math.isnan(lagged):
            lagged = _read(T, U, W, count, t - tau, par[P_U0])
        if tau + u - lagged < 0.0:
            status = BOUNCE
            break
    info[I_STATUS], info[I_COUNT], info[I_SWITCHES], info[I_ONSETS], info[I_TIME] = status, count, n_sw, n_on, t
    info[I_U], info[I_W] = u, w


@without_refcounts
def mean_contact(par, step, T, U, W, count, SW_T, SW_M, n_sw, t0, t1):
    """(1/(t1 - t0)) * integral of (lambda/v0b) g over [t0, t1] (23), by composite Gauss quadrature
    on the stick pieces (edges every ``step`` from each piece's start); the pieces from the switch log."""
    mode = SLIP
    for j in range(n_sw):
        if SW_T[j] <= t0:
            mode = SW_M[j]
    total, start = 0.0, t0
    for j in range(n_sw + 1):
        if j < n_sw and not (t0 < SW_T[j] < t1):
            continue
        end = SW_T[j] if j < n_sw else t1
        total += _piece(par, step, T, U, W, count, start, end, mode)
        if j < n_sw:
            start, mode = SW_T[j], SW_M[j]
    return total / (t1 - t0)


@without_refcounts
def _piece(par, step, T, U, W, count, a, b, mode):
    L = par[P_L]
    if mode == SLIP_UP:
        return L * (b - a)
    if mode != STICK or not b > a:
        return 0.0
    total, lo = 0.0, a
    k = 1
    while lo < b:
        hi = a + k * step
        if hi >= b:
            hi = b
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        for q in range(4):
            s = mid + half * _GAUSS_X[q]
            value = _contact(par, T, U, W, count, s, _read(T, U, W, count, s, par[P_U0]))
            total += _GAUSS_W[q] * half * min(max(value, 0.0), L)
        lo = hi
        k += 1
    return total


@nb.njit(cache=True, parallel=True)
def batch_mean_contact(k, c, taus, L, step, t_ends, w0, period_tol, keep, capacity, log_capacity,
                       extrapolation_tol=0.0):
    """Limit-cycle period and mean contact at each delay of ``taus`` in parallel; statuses per delay
    (``SETTLED``: those of the last cycle; ``EXTRAPOLATED``: the Aitken limits, see
    :func:`integrate_to_limit_cycle`)."""
    n = taus.size
    period, mean, status, cycles = np.full(n, np.nan), np.full(n, np.nan), np.zeros(n, np.int64), np.zeros(n, np.int64)
    # the cost grows with the delay and prange hands each thread one contiguous block: order the
    # delays shortest, longest, second shortest, ... so that both blocks cost about the same
    ranked = np.argsort(taus)
    order = np.empty(n, np.int64)
    order[0::2] = ranked[: (n + 1) // 2]
    order[1::2] = ranked[::-1][: n // 2]
    for m in nb.prange(n):
        j = order[m]
        par = np.array([k, c, taus[j], L, 0.0])
        size = int(capacity[j])
        T, U, W, ACC = np.empty(size), np.empty(size), np.empty(size), np.empty(size)
        SW_T, SW_M, ONSETS = np.empty(log_capacity), np.empty(log_capacity, np.int64), np.empty(log_capacity)
        info, ex = np.zeros(N_INFO), np.full(N_EX, np.nan)
        integrate_to_limit_cycle(par, step, t_ends[j], w0, period_tol, keep[j], T, U, W, ACC, SW_T, SW_M, ONSETS,
                                 info, extrapolation_tol, ex)
        status[j] = int(info[I_STATUS])
        n_on = int(info[I_ONSETS])
        cycles[j] = n_on - 1
        if status[j] == EXTRAPOLATED:
            period[j], mean[j] = ex[X_PERIOD_LIMIT], ex[X_MEAN_LIMIT]
        elif status[j] == SETTLED:
            t0, t1 = ONSETS[n_on - 2], ONSETS[n_on - 1]
            period[j] = t1 - t0
            mean[j] = mean_contact(par, step, T, U, W, int(info[I_COUNT]), SW_T, SW_M,
                                   int(info[I_SWITCHES]), t0, t1)
    return period, mean, status, cycles
