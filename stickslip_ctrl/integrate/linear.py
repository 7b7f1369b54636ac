"""Time stepping of a linear delay equation ``x' = A0 x + sum_k A_k x(t - tau_k) + B u(t)``.

Classical RK4 on a uniform grid of step ``h <= min tau_k``. The delayed values come from the
cubic Hermite interpolant of the stored solution and its derivative (fourth order, like the
step); on a uniform grid the delayed point of every stage lies at the same fraction of a step,
so the interpolation weights are computed once. Before ``t = 0`` the history is read exactly.
The steps are compiled (numba), the histories of a batch in parallel.

Accuracy: fourth order where the solution is smooth. The derivative jumps at ``t = 0`` (the
history's slope against the equation's), so the delayed term has a kink at ``t = tau_k``, and
milder ones at the sums of delays. Where those instants are grid points (one delay, or delays
that are whole multiples of the step) the order stays four; a step that straddles a kink of the
right-hand side integrates it to second order only, so with incommensurate delays the global error
is second order in the worst case (``tests/test_integrate.py`` measures both).

Generic mathematics: nothing here knows about drilling.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numba as nb
import numpy as np
from scipy.interpolate import PPoly

from .._checks import check_real
from ..dde.system import LinearDDE
from ..errors import ArgumentError, ArgumentTypeError
from .history import hermite_weights

__all__ = ["LinearDDESolution", "solve_linear_dde", "default_step"]

#: the RK4 stage times, as offsets within a step (the two middle stages share 1/2)
_STAGES = (0.0, 0.5, 1.0)
#: the default step resolves the fastest time scale this many times
_STEPS_PER_SCALE = 10


@dataclass(frozen=True, repr=False)
class LinearDDESolution:
    """The solution of :func:`solve_linear_dde` on its grid, with a dense output.

    Attributes
    ----------
    t : ndarray, shape (m,)
        The grid ``0, h, 2h, ..., N h``, ``N h`` the first grid point at or after ``t_end``.
    x : ndarray, shape (m, n) or (batch, m, n)
        The state on the grid (a batch axis for a list of histories).
    x_dot : ndarray, same shape as ``x``
        Its derivative from the equation.
    step : float
        The RK4 step ``h``.
    """

    t: np.ndarray
    x: np.ndarray
    x_dot: np.ndarray
    step: float

    def __call__(self, t) -> np.ndarray:
        """The state at ``t`` (scalar or array, within ``[0, t_end]``) by cubic Hermite interpolation of
        the grid values and derivatives: shape ``t.shape + (n,)``, with the batch axis first for a batch."""
        t = np.asarray(t, dtype=float)
        if np.any(t < 0.0) or np.any(t > self.t[-1] * (1 + 1e-12)):
            raise ArgumentError(f"t must lie in [0, {self.t[-1]:g}] (the grid's end), got values outside it")
        i = np.clip(np.floor(t / self.step).astype(int), 0, self.t.size - 2)
        r = (t - self.t[i]) / self.step
        w00, w10, w01, w11 = (np.expand_dims(w, -1) for w in hermite_weights(r, self.step))
        x, d = self.x, self.x_dot
        return w00 * x[..., i, :] + w10 * d[..., i, :] + w01 * x[..., i + 1, :] + w11 * d[..., i + 1, :]

    def __repr__(self) -> str:
        batch = f"batch of {self.x.shape[0]}, " if self.x.ndim == 3 else ""
        return f"LinearDDESolution({batch}{self.x.shape[-1]} states, t in [0, {self.t[-1]:g}], step {self.step:g})"


def default_step(sys: LinearDDE) -> float:
    """A step resolving the fastest time scale ``1 / r`` ten times, ``r`` the spectral radius of ``A0``
    plus ``sum_k ||A_k||_2``; the shortest delay divided by the smallest whole number that gets below it,
    and one that divides every delay when one nearby does (then the order stays four).

    Parameters
    ----------
    sys : LinearDDE

    Returns
    -------
    float
        The RK4 step.
    """
    scale = float(np.max(np.abs(np.linalg.eigvals(sys.A0))) + sum(np.linalg.norm(Ak, 2) for Ak, _ in sys.delays))
    target = 1.0 / (_STEPS_PER_SCALE * max(scale, 1e-12))
    if not sys.delays:
        return target
    delays = [tau for _, tau in sys.delays]
    shortest = min(delays)
    first = math.ceil(shortest / target)
    for count in range(first, 4 * first + 1):  # a step dividing every delay, if one is near
        h = shortest / count
        if all(abs(tau / h - round(tau / h)) <= 1e-9 * tau / h for tau in delays):
            return h
    return shortest / first


def _histories(history, n: int) -> tuple[list[Callable], bool]:
    """The history as a list of callables and whether it is a batch."""

    def as_callable(h, index):
        if callable(h):
            return h
        value = np.asarray(h, dtype=float)
        if value.shape != (n,) or not np.all(np.isfinite(value)):
            where = "history" if index is None else f"history[{index}]"
            raise ArgumentError(
                f"{where} must be a callable h(t) or a constant state of shape ({n},) with finite "
                f"entries, got shape {value.shape}"
            )
        return lambda t, value=value: value

    if callable(history):
        return [history], False
    if isinstance(history, (list, tuple)) and history and (callable(history[0]) or np.ndim(history[0]) == 1):
        return [as_callable(h, k) for k, h in enumerate(history)], True
    array = np.asarray(history, dtype=float)
    if array.ndim == 2:
        return [as_callable(row, k) for k, row in enumerate(array)], True
    return [as_callable(history, None)], False


def _evaluate(h: Callable, t: float, n: int, name: str) -> np.ndarray:
    value = np.asarray(h(t), dtype=float)
    if value.shape != (n,) or not np.all(np.isfinite(value)):
        raise ArgumentError(f"{name}({t!r}) must return {n} finite values, got {value!r}")
    return value


def _history_values(hist, times: np.ndarray, n: int) -> np.ndarray:
    """The history at ``times``: one vectorised call for a scipy piecewise polynomial, else one call each."""
    if isinstance(hist, PPoly):
        values = np.asarray(hist(times), dtype=float)
        if values.shape != (times.size, n) or not np.all(np.isfinite(values)):
            raise ArgumentError(f"the history spline must give {n} finite values per time, got shape {values.shape}")
        return values
    return np.array([_evaluate(hist, float(s), n, "history") for s in times]).reshape(times.size, n)


def solve_linear_dde(
    sys: LinearDDE, t_end: float, history, u: Callable | None = None, *, step: float | None = None
) -> LinearDDESolution:
    """Solve ``x' = A0 x + sum_k A_k x(t - tau_k) + B u(t)`` on ``[0, t_end]`` by RK4 (module docstring).

    Parameters
    ----------
    sys : LinearDDE
        The equation (its ``B`` is needed only with ``u``).
    t_end : float
        The final time (> 0); the grid runs to its first point at or after ``t_end``.
    history : callable, array of shape (n,), or a list of them (or an array (batch, n))
        ``h(t)`` for ``t <= 0`` returning the state (shape (n,)), or a constant state; a list
        solves a batch, one history each, together. A scipy piecewise polynomial (for example a
        ``CubicHermiteSpline`` through sampled past points) is evaluated in one vectorised call.
    u : callable, optional
        The input ``u(t)`` (shape (m,) for ``B`` of shape (n, m)), the same for the whole batch.
    step : float, optional
        The RK4 step; at most the shortest delay; default :func:`default_step`.

    Returns
    -------
    LinearDDESolution
        ``t`` (shape (m,)), ``x`` (shape (m, n), or (batch, m, n)) and a dense output ``sol(t)``.

    Raises
    ------
    ArgumentTypeError
        ``sys`` is not a ``LinearDDE``, or ``u`` is not callable.
    ArgumentError
        ``t_end`` or ``step`` out of range, a history or input of the wrong shape, ``u`` without ``B``.

    Examples
    --------
    ``x' = -x(t - 1)`` from ``x = 1`` before 0: by the method of steps ``x(2) = 1 - 2 + 1/2``.

    >>> import numpy as np
    >>> from stickslip_ctrl.dde import LinearDDE
    >>> from stickslip_ctrl.integrate import solve_linear_dde
    >>> sol = solve_linear_dde(LinearDDE(np.zeros((1, 1)), [(-np.eye(1), 1.0)]), 2.0, [1.0], step=0.01)
    >>> round(float(sol.x[-1, 0]), 8)
    -0.5
    """
    if not isinstance(sys, LinearDDE):
        raise ArgumentTypeError(f"sys must be a LinearDDE, got {type(sys).__name__}")
    t_end = check_real("t_end", t_end, positive=True)
    if u is not None and not callable(u):
        raise ArgumentTypeError(f"u must be a callable u(t), got {type(u).__name__}")
    if u is not None and sys.B is None:
        raise ArgumentError("an input u needs the system's input matrix B")
    h = default_step(sys) if step is None else check_real("step", step, positive=True)
    shortest = min((tau for _, tau in sys.delays), default=math.inf)
    if h > shortest:
        raise ArgumentError(f"step must be at most the shortest delay {shortest:g}, got {h!r}")
    n = sys.dimension
    histories, batched = _histories(history, n)
    steps = int(math.ceil(t_end / h - 1e-9))
    t = np.arange(steps + 1) * h
    X, F = _march(sys, histories, u, h, steps)
    if not batched:
        X, F = X[0], F[0]
    return LinearDDESolution(t=t, x=X, x_dot=F, step=h)


def _march(sys: LinearDDE, histories: list[Callable], u, h: float, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """The RK4 steps for the whole batch: states ``X`` and derivatives ``F``, shape (batch, steps + 1, n)."""
    n, batch, K = sys.dimension, len(histories), len(sys.delays)
    x0 = np.array([_evaluate(hist, 0.0, n, "history") for hist in histories])
    past, counts, offsets, weights = _delay_tables(sys, histories, h, steps)
    delay_matrices = np.array([Ak for Ak, _ in sys.delays]).reshape(K, n, n)
    Bu = _inputs(sys, u, h, steps)
    Bu = np.zeros((len(_STAGES), 1, n)) if Bu is None else Bu
    X, F = np.empty((batch, steps + 1, n)), np.empty((batch, steps + 1, n))  # every entry is written
    _rk4_march(n)(
        np.ascontiguousarray(sys.A0),
        delay_matrices,
        x0,
        past,
        counts,
        offsets,
        weights,
        Bu,
        u is not None,
        h,
        steps,
        X,
        F,
    )
    return X, F


def _inputs(sys: LinearDDE, u, h: float, steps: int):
    """``B u`` at every stage time, an array (stages, steps + 1, n), or None. The stage times are the
    half-step grid (a step's end is the next step's start), so ``u`` is called once at each."""
    if u is None:
        return None
    m = sys.B.shape[1]
    half = np.array([sys.B @ _evaluate(u, k * 0.5 * h, m, "u") for k in range(2 * steps + 3)])
    return np.stack([half[round(2 * c) :: 2][: steps + 1] for c in _STAGES])


def _delay_tables(sys: LinearDDE, histories: list[Callable], h: float, steps: int):
    """How ``x(t_i + c h - tau_k)`` is read for every step ``i``, stage offset ``c`` and delay ``k``.

    On the uniform grid the delayed point lies ``q = c - tau_k / h`` steps after ``t_i``: the
    first ``counts[k, c]`` steps read the history before 0 (``past``, evaluated once, up front),
    the others the Hermite interpolant on grid interval ``i + offsets[k, c]`` with the fixed
    ``weights[k, c]``.
    """
    n, K, S = sys.dimension, len(sys.delays), len(_STAGES)
    counts, offsets, weights = np.zeros((K, S), np.int64), np.zeros((K, S), np.int64), np.zeros((K, S, 4))
    for k, (_, tau) in enumerate(sys.delays):
        for j, c in enumerate(_STAGES):
            q = c - tau / h
            base = math.floor(q + 1e-12)
            offsets[k, j], weights[k, j] = base, hermite_weights(max(q - base, 0.0), h)
            counts[k, j] = min(steps + 1, max(0, -base))  # the steps whose delayed point lies before 0
    past = np.zeros((len(histories), K, S, max(int(counts.max(initial=0)), 1), n))
    for k, (_, tau) in enumerate(sys.delays):
        for j, c in enumerate(_STAGES):
            times = np.arange(counts[k, j]) * h + (c * h - tau)
            for b, hist in enumerate(histories):
                past[b, k, j, : counts[k, j]] = _history_values(hist, times, n)
    return past, counts, offsets, weights


@nb.njit(cache=True, inline="always", fastmath=True)
def _delayed(Ak, b, stage, i, past, counts, offsets, weights, X, F, lagged, out, n):
    """``sum_k A_k x(t_i + c h - tau_k)`` into ``out`` for trajectory ``b`` (``c`` the stage's offset);
    ``n`` the state dimension."""
    for r in range(n):
        out[r] = 0.0
    for k in range(Ak.shape[0]):
        if i < counts[k, stage]:
            for q in range(n):
                lagged[q] = past[b, k, stage, i, q]
        else:
            j = i + offsets[k, stage]
            w00, w10, w01, w11 = weights[k, stage, 0], weights[k, stage, 1], weights[k, stage, 2], weights[k, stage, 3]
            if w01 == 0.0 and w11 == 0.0:  # on a grid point
                for q in range(n):
                    lagged[q] = X[b, j, q]
            else:
                for q in range(n):
                    lagged[q] = w00 * X[b, j, q] + w10 * F[b, j, q] + w01 * X[b, j + 1, q] + w11 * F[b, j + 1, q]
        for r in range(n):
            acc = 0.0
            for q in range(n):
                acc += Ak[k, r, q] * lagged[q]
            out[r] += acc


@nb.njit(cache=True, inline="always", fastmath=True)
def _rate(A0, x, delayed, Bu, forced, stage, i, out, n):
    """``A0 x + (the delayed terms) (+ B u)`` into ``out``; ``n`` the state dimension."""
    for r in range(n):
        acc = delayed[r] + (Bu[stage, i, r] if forced else 0.0)
        for q in range(n):
            acc += A0[r, q] * x[q]
        out[r] = acc


@functools.cache
def _rk4_march(N: int):
    """The RK4 march for state dimension ``N``: RK4 for each trajectory of a batch.

    The delayed terms do not depend on the stage's state, so they are read once per stage time: at
    ``t_i + h/2`` for the two middle stages, and the one at ``t_i + h`` is the next step's at
    ``t_{i+1}`` (the same point of the same, already final, grid). ``N`` is compiled in as a
    constant, so the loops over the state have a known length, which LLVM unrolls and vectorises;
    each dimension is compiled once per process (and
    cached on disk).
    """

    @nb.njit(cache=True, parallel=True, fastmath=True)
    def march(A0, Ak, x0, past, counts, offsets, weights, Bu, forced, h, steps, X, F):
        for b in nb.prange(x0.shape[0]):
            k1, k2, k3, k4, y, lagged = np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N), np.empty(N)
            d_start, d_half, d_end = np.empty(N), np.empty(N), np.empty(N)
            X[b, 0] = x0[b]
            _delayed(Ak, b, 0, 0, past, counts, offsets, weights, X, F, lagged, d_start, N)
            for i in range(steps):
                x = X[b, i]
                _rate(A0, x, d_start, Bu, forced, 0, i, k1, N)
                F[b, i] = k1
                _delayed(Ak, b, 1, i, past, counts, offsets, weights, X, F, lagged, d_half, N)
                for r in range(N):
                    y[r] = x[r] + 0.5 * h * k1[r]
                _rate(A0, y, d_half, Bu, forced, 1, i, k2, N)
                for r in range(N):
                    y[r] = x[r] + 0.5 * h * k2[r]
                _rate(A0, y, d_half, Bu, forced, 1, i, k3, N)
                _delayed(Ak, b, 2, i, past, counts, offsets, weights, X, F, lagged, d_end, N)
                for r in range(N):
                    y[r] = x[r] + h * k3[r]
                _rate(A0, y, d_end, Bu, forced, 2, i, k4, N)
                for r in range(N):
                    X[b, i + 1, r] = x[r] + h / 6.0 * (k1[r] + 2.0 * k2[r] + 2.0 * k3[r] + k4[r])
                    d_start[r] = d_end[r]
            _rate(A0, X[b, steps], d_start, Bu, forced, 0, steps, k1, N)
            F[b, steps] = k1

    return march
