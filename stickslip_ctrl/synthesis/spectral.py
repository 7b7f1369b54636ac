"""Spectral-abscissa design (46)-(49): minimise the rightmost root of the closed loop.

``alpha(F)`` is the spectral abscissa of ``x' = (A0 + B F) x + A1 x(t - tau)`` (44) and ``beta(G)``
that of the observer error ``e' = (A0 - G C) e + A1 e(t - tau)`` (45). Both are nonsmooth at
their minimisers (several roots share the largest real part), so they are minimised by BFGS
followed by gradient sampling (:mod:`stickslip_ctrl.optimize`), with the exact gradients of
:func:`~stickslip_ctrl.dde.state_feedback_abscissa` / :func:`~stickslip_ctrl.dde.observer_abscissa`
where the rightmost root is simple, from several starting points.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..dde import LinearDDE, SpectrumConvergenceError, observer_abscissa, state_feedback_abscissa
from ..optimize import NonsmoothResult, minimize_nonsmooth

__all__ = ["SpectralDesign", "minimize_feedback_abscissa", "minimize_observer_abscissa"]


@dataclass(frozen=True)
class SpectralDesign:
    """The best gain found, its abscissa and every start's optimiser record."""

    gain: np.ndarray
    abscissa: float
    runs: tuple[NonsmoothResult, ...] = field(repr=False)
    starts: np.ndarray = field(repr=False)
    seconds: float


def _objective(evaluate, shape, tol, gain_limit):
    def f(z):
        if float(np.linalg.norm(z)) > gain_limit:
            return math.inf, np.zeros(z.size)  # outside the admissible gains: the line searches back off
        try:
            result = evaluate(z.reshape(shape), tol)
        except SpectrumConvergenceError:
            return math.inf, np.zeros(z.size)
        return result.abscissa, result.gradient.ravel()
    return f


def _minimize(evaluate, shape, starts, *, seed, tol, time_limit, max_evaluations, gain_limit,
              **options) -> SpectralDesign:
    started = time.perf_counter()
    if not (isinstance(gain_limit, (int, float)) and gain_limit > 0):
        raise ValueError(f"gain_limit must be a positive number, got {gain_limit!r}")
    f = _objective(evaluate, shape, tol, float(gain_limit))
    for k, start in enumerate(starts):
        if np.linalg.norm(np.asarray(start, float)) > gain_limit:
            raise ValueError(f"start {k} has norm {np.linalg.norm(start):.4g}, above gain_limit = {gain_limit:g}")
    runs = []
    for k, start in enumerate(starts):
        remaining = None if time_limit is None else max(1.0, time_limit - (time.perf_counter() - started))
        runs.append(minimize_nonsmooth(f, np.asarray(start, float).ravel(), seed=seed + k, time_limit=remaining,
                                       max_evaluations=max_evaluations, **options))
    best = min(runs, key=lambda r: r.value)
    return SpectralDesign(gain=best.x.reshape(shape), abscissa=best.value, runs=tuple(runs),
                          starts=np.array([np.asarray(s, float).reshape(shape) for s in starts]),
                          seconds=time.perf_counter() - started)


def _starts(shape, given, count, scale, seed):
    if given is not None:
        return [np.asarray(s, float).reshape(shape) for s in given]
    rng = np.random.default_rng(seed)
    return [np.zeros(shape)] + [scale * rng.normal(size=shape) for _ in range(count - 1)]


def minimize_feedback_abscissa(sys: LinearDDE, *, starts=None, n_starts: int = 3, start_scale: float = 10.0,
                               seed: int = 0, tol: float = 1e-10, max_evaluations: int | None = 2500,
                               time_limit: float | None = None, gain_limit: float = 1e4,
                               **options) -> SpectralDesign:
    """Minimise ``alpha(F)`` of (46) over ``F`` (shape ``(m, d)``) with ``||F||_F <= gain_limit``; (48).

    Without a bound the search can drift along flat directions to gains of 1e8 and more, where the
    closed loop is far too fast for the averaged model (Remark 2) and its spectrum is costly to certify.
    """
    if sys.B is None:
        raise ValueError("the design model needs an input matrix B")
    shape = (sys.B.shape[1], sys.dimension)
    return _minimize(lambda F, t: state_feedback_abscissa(sys, F, tol=t, complete=False), shape,
                     _starts(shape, starts, n_starts, start_scale, seed), seed=seed, tol=tol,
                     time_limit=time_limit, max_evaluations=max_evaluations, gain_limit=gain_limit, **options)


def minimize_observer_abscissa(sys: LinearDDE, *, starts=None, n_starts: int = 3, start_scale: float = 10.0,
                               seed: int = 0, tol: float = 1e-10, max_evaluations: int | None = 2500,
                               time_limit: float | None = None, gain_limit: float = 1e4,
                               **options) -> SpectralDesign:
    """Minimise ``beta(G)`` of (47) over ``G`` (shape ``(d, p)``) with ``||G||_F <= gain_limit``; (49)."""
    if sys.C is None:
        raise ValueError("the design model needs an output matrix C")
    shape = (sys.dimension, sys.C.shape[0])
    return _minimize(lambda G, t: observer_abscissa(sys, G, tol=t, complete=False), shape,
                     _starts(shape, starts, n_starts, start_scale, seed), seed=seed, tol=tol,
                     time_limit=time_limit, max_evaluations=max_evaluations, gain_limit=gain_limit, **options)
