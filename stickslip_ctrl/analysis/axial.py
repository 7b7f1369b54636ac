"""Fast axial dynamics, Section III: stability chart (22) and stick-slip limit cycles (19)-(21).

In fast time ``taub = tau sqrt(n psi)`` with the torsional speed frozen (constant delay),

    u~'' + gammab u~' + etab^2 u~ = -u~ + u~(taub - taub_n) + (lambda/v0b) g(u~'),        (19)
    g in (1 - Sign(1 + u~'))/2                                                          (21)

``u~' = -1`` is the bit standing still axially. There ``g`` is set-valued (Filippov): the
contact term ``(lambda/v0b) g`` takes the value that keeps ``u~'' = 0``,

    (lambda/v0b) g = (etab^2 + 1) u~ - u~(taub - taub_n) - gammab,

and the stick ends when that value leaves ``[0, lambda/v0b]``. While the value stays inside,
the limit cycle does not depend on ``lambda/v0b`` at all, which is why the analysis of the
paper needs only ``(gammab, etab, taub_n)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from .._checks import check_count, check_real
from ..dde.crossings import DelayCrossings, delay_crossings
from ..errors import ArgumentError, BitBounceError, ConvergenceError
from . import _axial_kernel as _ak
from ._axial_kernel import SLIP, SLIP_UP, STICK

__all__ = [
    "axial_crossings",
    "axial_critical_delay",
    "AxialStabilityChart",
    "axial_stability_chart",
    "AxialLimitCycle",
    "axial_limit_cycle",
]


# ---------------------------------------------------------------------------------------------
# Linear stability of the axial equilibrium: (22) by tau-decomposition
# ---------------------------------------------------------------------------------------------


def axial_crossings(gamma_bar: float, eta_bar2: float) -> DelayCrossings:
    """Imaginary-axis crossings of ``P(s) = s^2 + gammab s + etab^2 + 1 - exp(-s taub_n)`` (22).

    Parameters
    ----------
    gamma_bar : float
        The fast-time damping ``gammab >= 0``.
    eta_bar2 : float
        The fast-time ``etab^2 > 0``.

    Returns
    -------
    DelayCrossings
        The crossing frequencies and the delays at which each root pair crosses.
    """
    gamma_bar = check_real("gamma_bar", gamma_bar, nonnegative=True)
    eta_bar2 = check_real("eta_bar2", eta_bar2, positive=True)
    return delay_crossings([1.0, gamma_bar, eta_bar2 + 1.0], [-1.0])


def axial_critical_delay(gamma_bar: float, eta_bar: float) -> float:
    """The smallest fast-time delay ``taub_n`` at which the axial equilibrium of (22) loses stability.

    ``0`` if it is unstable without delay, ``inf`` if no delay destabilises it (cached per pair).

    Parameters
    ----------
    gamma_bar, eta_bar : float
        The fast-time damping and stiffness of (19).

    Returns
    -------
    float
        The critical fast-time delay (0 or inf as above).
    """
    return _critical_delay(
        check_real("gamma_bar", gamma_bar, nonnegative=True), check_real("eta_bar", eta_bar, positive=True)
    )


@lru_cache(maxsize=1024)
def _critical_delay(gamma_bar: float, eta_bar: float) -> float:
    crossings = axial_crossings(gamma_bar, eta_bar**2)
    if crossings.unstable_at_zero:
        return 0.0
    first = crossings.first_crossing()
    # stable for small delays, so the first crossing of the axis is destabilising
    return math.inf if first is None else first.tau


@dataclass(frozen=True)
class AxialStabilityChart:
    """Stability of (22) in the ``(taub_n, etab^2)`` plane for one ``gammab`` (Fig. 4).

    ``stable_intervals[i]`` lists the stable delay intervals at ``eta_bar2[i]``;
    ``boundary`` is the set of crossing points ``(taub_n, etab^2)``, the curves of Fig. 4.

    Attributes
    ----------
    gamma_bar : float
        The damping of the chart.
    tau_max : float
        The largest delay charted.
    eta_bar2 : ndarray
        The grid of ``etab^2``.
    stable_intervals : tuple
        Per ``etab^2``, the stable ``(start, end)`` delay intervals.
    boundary : ndarray, shape (k, 2)
        The crossing points ``(taub_n, etab^2)``.
    """

    gamma_bar: float
    tau_max: float
    eta_bar2: np.ndarray
    stable_intervals: tuple[tuple[tuple[float, float], ...], ...]
    boundary: np.ndarray

    def is_stable(self, tau_bar_n: float, eta_bar2: float) -> bool:
        """Stability at a point, from the tau-decomposition (not from the grid)."""
        return axial_crossings(self.gamma_bar, eta_bar2).unstable_count(tau_bar_n) == 0


def axial_stability_chart(
    gamma_bar: float, *, tau_max: float = 40.0, eta_bar2_max: float = 2.0, points: int = 400
) -> AxialStabilityChart:
    """The stability chart of Fig. 4 for one damping ``gamma_bar``, by tau-decomposition.

    Parameters
    ----------
    gamma_bar : float
        The fast-time damping ``gammab >= 0``.
    tau_max : float
        The largest delay of the chart.
    eta_bar2_max : float
        The largest ``etab^2`` of the chart.
    points : int
        Grid points in ``etab^2``.

    Returns
    -------
    AxialStabilityChart
    """
    tau_max = check_real("tau_max", tau_max, positive=True)
    eta_bar2_max = check_real("eta_bar2_max", eta_bar2_max, positive=True)
    points = check_count("points", points, minimum=2)
    grid = np.linspace(eta_bar2_max / points, eta_bar2_max, int(points))
    intervals, boundary = [], []
    for e2 in grid:
        crossings = axial_crossings(gamma_bar, e2)
        intervals.append(tuple(crossings.stable_intervals(tau_max)))
        boundary.extend((c.tau, e2) for c in crossings.crossings(tau_max))
    return AxialStabilityChart(
        gamma_bar=float(gamma_bar),
        tau_max=tau_max,
        eta_bar2=grid,
        stable_intervals=tuple(intervals),
        boundary=np.array(boundary).reshape(-1, 2),
    )


# ---------------------------------------------------------------------------------------------
# The axial stick-slip limit cycle: (19)-(21) with the Filippov stick phase
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AxialLimitCycle:
    """One period of the axial stick-slip limit cycle of (19)-(21) (Fig. 5).

    The trace starts at the onset of the stick phase. ``contact`` is ``(lambda/v0b) g``;
    ``delta = u~(taub) - u~(taub - taub_n)`` the deviation of the depth of cut. In units of
    ``v0b`` the depth of cut is ``taub_n + delta``, which stays positive (no bit bounce).

    Attributes
    ----------
    eta_bar2, gamma_bar, tau_bar_n : float
        The fast-time parameters and the constant delay of the cycle.
    lam_over_v0_bar : float
        ``lambda/v0b`` (inf: the contact never saturates).
    period, mean_contact, stick_fraction : float
        The cycle's period, its average of ``(lambda/v0b) g`` and the fraction it spends in stick.
    periodicity_error : float
        The largest difference of the whole state one period apart.
    cycles : int
        Cycles integrated before the period settled.
    step : float
        The RK4 step.
    t, u, u_dot, delta, contact : ndarray
        One period of the trace from the stick onset.
    """

    eta_bar2: float
    gamma_bar: float
    tau_bar_n: float
    lam_over_v0_bar: float
    period: float
    mean_contact: float
    stick_fraction: float
    periodicity_error: float
    cycles: int
    step: float
    t: np.ndarray = field(repr=False)
    u: np.ndarray = field(repr=False)
    u_dot: np.ndarray = field(repr=False)
    delta: np.ndarray = field(repr=False)
    contact: np.ndarray = field(repr=False)

    @property
    def g(self) -> np.ndarray:
        """The contact nonlinearity ``g`` in [0, 1] (needs a finite ``lam_over_v0_bar``)."""
        if not math.isfinite(self.lam_over_v0_bar):
            raise ArgumentError(
                "g needs a finite lam_over_v0_bar; with the default (inf) only contact = (lambda/v0b) g is defined"
            )
        return self.contact / self.lam_over_v0_bar

    @property
    def min_depth_of_cut(self) -> float:
        """Smallest ``taub_n + delta`` over the period (depth of cut in units of ``v0b``)."""
        return float(self.tau_bar_n + self.delta.min())


#: defaults of :func:`axial_limit_cycle`: at most this many cycles, until four successive
#: stick-to-stick times agree to this relative tolerance, from the equilibrium kicked to this speed
#: (a weakly damped, soft axial string such as the example rig's, etab^2 = 0.0068, needs about 700)
MAX_CYCLES, PERIOD_TOL, KICK = 2000, 1e-9, -0.5
#: the averaging's runs also stop once the extrapolated period and mean contact settle to this
#: relative tolerance (see ``_axial_kernel.integrate_to_limit_cycle``); over its last four cycles
EXTRAPOLATION_TOL, EXTRAPOLATION_PERIODS = 1e-8, 4


def _capacities(
    tau_bar_n: float, eta_bar2: float, step: float, max_cycles: int, periods_read: int = 1
) -> tuple[float, float, int, int]:
    """End time, history kept, history capacity and switch-log capacity of a limit-cycle run.

    The history keeps ``(periods_read + 2) (taub_n + 2 pi / sqrt(etab^2 + 1))`` of the past, more
    than the last ``periods_read`` periods (each at most ``taub_n + 2 pi / sqrt(etab^2 + 1)``) and
    the delay before them that are read afterwards.
    """
    t_cap = max_cycles * (tau_bar_n + 2.0 * math.pi / math.sqrt(eta_bar2 + 1.0))
    keep = (periods_read + 2.0) * (tau_bar_n + 2.0 * math.pi / math.sqrt(eta_bar2 + 1.0))
    log = 6 * max_cycles + 16  # a slip-stick-slip cycle switches two or three times
    return t_cap, keep, int(min(t_cap, 4.0 * keep) / step) + 2 * log + 16, log


def _run_to_limit_cycle(eta_bar2, gamma_bar, tau_bar_n, L, step, max_cycles, period_tol, initial_velocity):
    """The compiled run of :mod:`._axial_kernel`; its arrays trimmed, and an error for a failed run."""
    t_cap, keep, size, log = _capacities(tau_bar_n, eta_bar2, step, max_cycles)
    par = np.array([eta_bar2 + 1.0, gamma_bar, tau_bar_n, L, 0.0])
    T, U, W, ACC = (np.empty(size) for _ in range(4))
    SW_T, SW_M, ONSETS, info = np.empty(log), np.empty(log, np.int64), np.empty(log), np.zeros(_ak.N_INFO)
    _ak.integrate_to_limit_cycle(
        par,
        step,
        t_cap,
        initial_velocity,
        period_tol,
        keep,
        T,
        U,
        W,
        ACC,
        SW_T,
        SW_M,
        ONSETS,
        info,
        0.0,
        np.empty(_ak.N_EX),
    )
    status, count, n_sw, n_on = (int(v) for v in info[:4])
    onsets = ONSETS[:n_on].copy()
    _raise_for(status, info, onsets, eta_bar2, gamma_bar, tau_bar_n, max_cycles, t_cap)
    return par, T[:count], U[:count], W[:count], ACC[:count], SW_T[:n_sw], SW_M[:n_sw], onsets


def _raise_for(status, info, onsets, eta_bar2, gamma_bar, tau_bar_n, max_cycles, t_cap) -> None:
    where = f"etab^2 = {eta_bar2}, gammab = {gamma_bar}, taub_n = {tau_bar_n}"
    t = float(info[_ak.I_TIME])
    if status == _ak.BOUNCE:
        raise BitBounceError(
            f"bit bounce in the axial model (19): the depth of cut taub_n + delta fell below 0 at "
            f"taub = {t:.6g} ({where})",
            time=t,
            state={"u": float(info[_ak.I_U]), "u_dot": float(info[_ak.I_W])},
        )
    if status in (_ak.HISTORY_FULL, _ak.LOG_FULL):
        raise ConvergenceError(
            f"the axial run outgrew its arrays at taub = {t:.6g} ({where}): more switches per "
            "cycle than a stick-slip cycle has",
            partial={"stick_onsets": list(onsets)},
        )
    if status == _ak.NOT_SETTLED:
        periods = np.diff(onsets[-5:]) if len(onsets) >= 2 else np.array([])
        raise ConvergenceError(
            f"no periodic axial limit cycle within {max_cycles} cycles (taub = {t_cap:.4g}) for {where}; last "
            f"stick-to-stick times: {np.array2string(periods, precision=6)} (a long transient, or a cycle with "
            "several stick phases per period)",
            partial={"stick_onsets": list(onsets)},
        )


def _check_cycle_arguments(eta_bar2, gamma_bar, tau_bar_n, lam_over_v0_bar, step, max_cycles):
    eta_bar2 = check_real("eta_bar2", eta_bar2, positive=True)
    gamma_bar = check_real("gamma_bar", gamma_bar, nonnegative=True)
    tau_bar_n = check_real("tau_bar_n", tau_bar_n, positive=True)
    L = check_real("lam_over_v0_bar", lam_over_v0_bar, positive=True, allow_inf=True)
    step = check_real("step", step, positive=True)
    if step >= tau_bar_n / 4:
        raise ArgumentError(f"step must be below tau_bar_n/4 = {tau_bar_n / 4:.4g}, got {step!r}")
    max_cycles = check_count("max_cycles", max_cycles, minimum=4)
    critical = axial_critical_delay(gamma_bar, math.sqrt(eta_bar2))
    if tau_bar_n <= critical:
        raise ArgumentError(
            f"tau_bar_n = {tau_bar_n!r} is not above the critical delay {critical:.6g} of (22): "
            "the axial equilibrium is stable and has no stick-slip limit cycle to find"
        )
    return eta_bar2, gamma_bar, tau_bar_n, L, step, max_cycles


def axial_limit_cycle(
    eta_bar2: float,
    gamma_bar: float,
    tau_bar_n: float,
    *,
    lam_over_v0_bar: float = math.inf,
    step: float = 0.01,
    max_cycles: int = MAX_CYCLES,
    period_tol: float = PERIOD_TOL,
    samples: int = 1200,
    initial_velocity: float = KICK,
) -> AxialLimitCycle:
    """The stable axial stick-slip limit cycle of (19)-(21) for a constant delay (Fig. 5).

    Integrates from the equilibrium history with the kick ``u~'(0) = initial_velocity`` until
    the time between successive stick onsets changes by less than ``period_tol`` (relative)
    over three cycles, then checks periodicity of the whole state (the history segment of
    length ``taub_n`` as well as ``u~, u~'``) one period apart.

    Parameters
    ----------
    eta_bar2, gamma_bar, tau_bar_n : the fast-time ``etab^2 > 0``, ``gammab >= 0``, ``taub_n > 0``.
    lam_over_v0_bar : ``lambda/v0b``, the largest contact value; ``inf`` (default) never saturates.
    step : RK4 step in fast time (must be below ``tau_bar_n``).

    Returns
    -------
    AxialLimitCycle

    Raises
    ------
    BitBounceError
        The depth of cut reaches zero on the cycle.
    ConvergenceError
        The period does not settle within ``max_cycles``.
    ArgumentError
        A step too large, or a delay at which the equilibrium is stable (no cycle).
    """
    eta_bar2, gamma_bar, tau_bar_n, L, step, max_cycles = _check_cycle_arguments(
        eta_bar2, gamma_bar, tau_bar_n, lam_over_v0_bar, step, max_cycles
    )
    par, T, U, W, ACC, sw_t, sw_m, onsets = _run_to_limit_cycle(
        eta_bar2, gamma_bar, tau_bar_n, L, step, max_cycles, period_tol, initial_velocity
    )
    u_of, w_of = CubicHermiteSpline(T, U, W), CubicHermiteSpline(T, W, ACC)
    t_end = onsets[-1]
    period = onsets[-1] - onsets[-2]
    t0 = t_end - period
    # periodicity of the full DDE state: u over one delay and one period back
    window = np.linspace(t_end - max(tau_bar_n, period), t_end, 400)
    u_now = u_of(window)
    periodicity_error = float(np.max(np.abs(u_now - u_of(window - period))) / max(1.0, np.max(np.abs(u_now))))

    ts = np.linspace(t0, t_end, int(samples) + 1)
    u, w = u_of(ts), w_of(ts)
    delta = u - u_of(ts - tau_bar_n)
    # contact value, by mode: stick intervals of the last period from the switch log
    modes = _mode_intervals(list(zip(sw_t, sw_m, strict=True)), t0, t_end)
    contact = np.zeros_like(ts)
    for a, b, mode in modes:
        inside = (ts >= a) & (ts <= b)
        if mode == STICK:
            contact[inside] = np.clip((eta_bar2 + 1.0) * u[inside] - (u[inside] - delta[inside]) - gamma_bar, 0.0, L)
        elif mode == SLIP_UP:
            contact[inside] = L
    mean_contact = _ak.mean_contact(par, step, T, U, W, T.size, sw_t, sw_m, sw_t.size, t0, t_end)
    stick_time = sum(b - a for a, b, m in modes if m == STICK)
    if min(tau_bar_n + delta.min(), 0.0) < 0.0:
        raise BitBounceError("bit bounce on the limit cycle", time=float(ts[np.argmin(delta)]), state={})
    return AxialLimitCycle(
        eta_bar2=eta_bar2,
        gamma_bar=gamma_bar,
        tau_bar_n=tau_bar_n,
        lam_over_v0_bar=L,
        period=float(period),
        mean_contact=float(mean_contact),
        stick_fraction=float(stick_time / period),
        periodicity_error=periodicity_error,
        cycles=len(onsets) - 1,
        step=step,
        t=ts - t0,
        u=u,
        u_dot=w,
        delta=delta,
        contact=contact,
    )


def _mode_intervals(switches, t0, t1):
    """The (start, end, mode) pieces of [t0, t1] from the switch log."""
    mode_before = SLIP
    for time, mode in switches:
        if time <= t0:
            mode_before = mode
    pieces, start, mode = [], t0, mode_before
    for time, new in switches:
        if t0 < time < t1:
            pieces.append((start, time, mode))
            start, mode = time, new
    pieces.append((start, t1, mode))
    return pieces
