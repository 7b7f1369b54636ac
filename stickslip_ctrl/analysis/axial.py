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

import numpy as np
from scipy.optimize import brentq

from .._checks import check_count, check_real
from ..dde.crossings import DelayCrossings, delay_crossings
from ..errors import ArgumentError, BitBounceError, ConvergenceError
from ..integrate import HermiteHistory, hermite_cubic

__all__ = [
    "axial_crossings",
    "axial_critical_delay",
    "AxialStabilityChart",
    "axial_stability_chart",
    "AxialLimitCycle",
    "axial_limit_cycle",
]

SLIP, STICK, SLIP_UP = 0, 1, 2  # u~' > -1 (g = 0), u~' = -1 (g in [0, 1]), u~' < -1 (g = 1)


# ---------------------------------------------------------------------------------------------
# Linear stability of the axial equilibrium: (22) by tau-decomposition
# ---------------------------------------------------------------------------------------------

def axial_crossings(gamma_bar: float, eta_bar2: float) -> DelayCrossings:
    """Imaginary-axis crossings of ``P(s) = s^2 + gammab s + etab^2 + 1 - exp(-s taub_n)`` (22)."""
    gamma_bar = check_real("gamma_bar", gamma_bar, nonnegative=True)
    eta_bar2 = check_real("eta_bar2", eta_bar2, positive=True)
    return delay_crossings([1.0, gamma_bar, eta_bar2 + 1.0], [-1.0])


def axial_critical_delay(gamma_bar: float, eta_bar: float) -> float:
    """The smallest fast-time delay ``taub_n`` at which the axial equilibrium of (22) loses stability.

    ``0`` if it is unstable without delay, ``inf`` if no delay destabilises it.
    """
    eta_bar = check_real("eta_bar", eta_bar, positive=True)
    crossings = axial_crossings(gamma_bar, eta_bar ** 2)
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
    """

    gamma_bar: float
    tau_max: float
    eta_bar2: np.ndarray
    stable_intervals: tuple[tuple[tuple[float, float], ...], ...]
    boundary: np.ndarray

    def is_stable(self, tau_bar_n: float, eta_bar2: float) -> bool:
        """Stability at a point, from the tau-decomposition (not from the grid)."""
        return axial_crossings(self.gamma_bar, eta_bar2).unstable_count(tau_bar_n) == 0


def axial_stability_chart(gamma_bar: float, *, tau_max: float = 40.0, eta_bar2_max: float = 2.0,
                          points: int = 400) -> AxialStabilityChart:
    """The stability chart of Fig. 4 for one damping ``gamma_bar``, by tau-decomposition."""
    tau_max = check_real("tau_max", tau_max, positive=True)
    eta_bar2_max = check_real("eta_bar2_max", eta_bar2_max, positive=True)
    points = check_count("points", points, minimum=2)
    grid = np.linspace(eta_bar2_max / points, eta_bar2_max, int(points))
    intervals, boundary = [], []
    for e2 in grid:
        crossings = axial_crossings(gamma_bar, e2)
        intervals.append(tuple(crossings.stable_intervals(tau_max)))
        boundary.extend((c.tau, e2) for c in crossings.crossings(tau_max))
    return AxialStabilityChart(gamma_bar=float(gamma_bar), tau_max=tau_max, eta_bar2=grid,
                               stable_intervals=tuple(intervals),
                               boundary=np.array(boundary).reshape(-1, 2))


# ---------------------------------------------------------------------------------------------
# The axial stick-slip limit cycle: (19)-(21) with the Filippov stick phase
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class AxialLimitCycle:
    """One period of the axial stick-slip limit cycle of (19)-(21) (Fig. 5).

    The trace starts at the onset of the stick phase. ``contact`` is ``(lambda/v0b) g``;
    ``delta = u~(taub) - u~(taub - taub_n)`` the deviation of the depth of cut. In units of
    ``v0b`` the depth of cut is ``taub_n + delta``, which stays positive (no bit bounce).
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
            raise ArgumentError("g needs a finite lam_over_v0_bar; with the default (inf) only "
                             "contact = (lambda/v0b) g is defined")
        return self.contact / self.lam_over_v0_bar

    @property
    def min_depth_of_cut(self) -> float:
        """Smallest ``taub_n + delta`` over the period (depth of cut in units of ``v0b``)."""
        return float(self.tau_bar_n + self.delta.min())


class _AxialIntegrator:
    """RK4 for the slip phases, exact stick phase, switching instants located inside the step."""

    def __init__(self, eta_bar2, gamma_bar, tau, L, step):
        self.k = eta_bar2 + 1.0
        self.c = gamma_bar
        self.tau = tau
        self.L = L
        self.h = step
        self.u_hist = HermiteHistory()
        self.w_hist = HermiteHistory()
        self.breakpoints: list[float] = []

    def delayed(self, t):
        return self.u_hist(t - self.tau)

    def accel(self, t, u, w, mode):
        if mode == STICK:
            return 0.0
        a = -self.c * w - self.k * u + self.delayed(t)
        return a + self.L if mode == SLIP_UP else a

    def contact(self, t, u):
        """(lambda/v0b) g that keeps the stick: ``(etab^2 + 1) u - u(t - tau) - gammab``."""
        return self.k * u - self.delayed(t) - self.c

    def rk4(self, t, u, w, a, h, mode):
        k1u, k1w = w, a
        k2u, k2w = w + 0.5 * h * k1w, self.accel(t + 0.5 * h, u + 0.5 * h * k1u, w + 0.5 * h * k1w, mode)
        k3u, k3w = w + 0.5 * h * k2w, self.accel(t + 0.5 * h, u + 0.5 * h * k2u, w + 0.5 * h * k2w, mode)
        k4u, k4w = w + h * k3w, self.accel(t + h, u + h * k3u, w + h * k3w, mode)
        return u + h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u), w + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)

    def mode_at_stick_velocity(self, t, u):
        """Filippov: which mode follows when u~' reaches -1."""
        value = self.contact(t, u)
        if 0.0 <= value <= self.L:
            return STICK
        if value < 0.0:
            return SLIP
        return SLIP_UP


def _hermite_root(t0, h, f0, f1, d0, d1):
    """Root in (0, h) of the cubic Hermite interpolant of f with end slopes d0, d1."""
    return t0 + h * brentq(lambda r: hermite_cubic(r, h, f0, d0, f1, d1)[0], 0.0, 1.0, xtol=1e-15, rtol=1e-15)


def _simulate_axial(eta_bar2, gamma_bar, tau, L, step, t_end, u0, w0, on_stick=None):
    """Integrate (19) from a constant history ``u0``; yields the histories and switch log."""
    sim = _AxialIntegrator(eta_bar2, gamma_bar, tau, L, step)
    sim.u_hist.initial = lambda s: (u0, 0.0)
    t, u, w = 0.0, u0, w0
    mode = SLIP if w > -1.0 else (STICK if w == -1.0 else SLIP_UP)
    if mode == STICK:
        mode = sim.mode_at_stick_velocity(t, u)
        if mode != STICK:
            w += 1e-12 if mode == SLIP else -1e-12
    a = sim.accel(t, u, w, mode)
    sim.u_hist.append(t, u, w)
    sim.w_hist.append(t, w, a)
    switches = []  # (time, new mode)
    h_nominal = step
    while t < t_end:
        h = min(h_nominal, t_end - t)
        while sim.breakpoints and sim.breakpoints[0] <= t + 1e-12:
            sim.breakpoints.pop(0)
        if sim.breakpoints and sim.breakpoints[0] < t + h:
            h = sim.breakpoints[0] - t
        new_mode = mode
        if mode == STICK:
            t1 = t + h
            u1 = u - h
            c1 = sim.contact(t1, u1)
            if 0.0 <= c1 <= L:
                t, u = t1, u1
            else:
                bound = 0.0 if c1 < 0.0 else L
                te = brentq(lambda s, u=u, t=t, bound=bound: sim.contact(s, u - (s - t)) - bound, t, t1, xtol=1e-14,
                            rtol=1e-15)
                u, t = u - (te - t), te
                new_mode = SLIP if bound == 0.0 else SLIP_UP
            w = -1.0
            a = sim.accel(t, u, w, new_mode)
        else:
            u1, w1 = sim.rk4(t, u, w, a, h, mode)
            a1 = sim.accel(t + h, u1, w1, mode)
            crossed = (w1 <= -1.0) if mode == SLIP else (w1 >= -1.0)
            if crossed and w != -1.0:
                te = _hermite_root(t, h, w + 1.0, w1 + 1.0, a, a1)
                he = te - t
                if he > 0:
                    u1, _ = sim.rk4(t, u, w, a, he, mode)
                t, u, w = te, u1, -1.0
                new_mode = sim.mode_at_stick_velocity(t, u)
                if new_mode == mode:  # grazing: keep the mode, step off the switching surface
                    w = -1.0 + (1e-14 if mode == SLIP else -1e-14)
                a = sim.accel(t, u, w, new_mode)
            else:
                t, u, w, a = t + h, u1, w1, a1
        if new_mode != mode:
            switches.append((t, new_mode))
            sim.breakpoints.append(t + tau)
            if new_mode == STICK and on_stick is not None and on_stick(t, switches):
                sim.u_hist.append(t, u, w)
                sim.w_hist.append(t, w, a)
                break
            mode = new_mode
        sim.u_hist.append(t, u, w)
        sim.w_hist.append(t, w, a)
        depth = tau + u - sim.delayed(t)
        if depth < 0.0:
            raise BitBounceError(f"bit bounce in the axial model (19): depth of cut taub_n + delta = "
                                 f"{depth:.3g} < 0 at taub = {t:.6g}", time=t, state={"u": u, "u_dot": w})
    return sim, switches


def axial_limit_cycle(eta_bar2: float, gamma_bar: float, tau_bar_n: float, *,
                      lam_over_v0_bar: float = math.inf, step: float = 0.01, max_cycles: int = 400,
                      period_tol: float = 1e-9, samples: int = 1200,
                      initial_velocity: float = -0.5) -> AxialLimitCycle:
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
    """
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
        raise ArgumentError(f"tau_bar_n = {tau_bar_n!r} is not above the critical delay {critical:.6g} of (22): "
                         "the axial equilibrium is stable and has no stick-slip limit cycle to find")

    onsets: list[float] = []
    state = {"done": False}

    def on_stick(t, switches):
        onsets.append(t)
        if len(onsets) >= 5:
            periods = np.diff(onsets[-5:])
            if np.ptp(periods) <= period_tol * periods[-1]:
                state["done"] = True
                return True
        return False

    # A generous end time; the onset callback stops the run once the period has settled.
    t_cap = max_cycles * (tau_bar_n + 2.0 * math.pi / math.sqrt(eta_bar2 + 1.0))
    sim, switches = _simulate_axial(eta_bar2, gamma_bar, tau_bar_n, L, step, t_cap, 0.0, initial_velocity,
                                    on_stick=on_stick)
    if not state["done"]:
        periods = np.diff(onsets[-5:]) if len(onsets) >= 2 else np.array([])
        raise ConvergenceError(
            f"no periodic axial limit cycle within {max_cycles} cycles (taub = {t_cap:.4g}) for etab^2 = "
            f"{eta_bar2}, gammab = {gamma_bar}, taub_n = {tau_bar_n}; last stick-to-stick times: "
            f"{np.array2string(periods, precision=6)} (a long transient, or a cycle with several stick "
            "phases per period)", partial={"stick_onsets": list(onsets)})
    t_end = onsets[-1]
    period = onsets[-1] - onsets[-2]
    t0 = t_end - period
    # periodicity of the full DDE state: u over one delay and one period back
    window = np.linspace(t_end - max(tau_bar_n, period), t_end, 400)
    u_now = np.array([sim.u_hist(s) for s in window])
    u_before = np.array([sim.u_hist(s - period) for s in window])
    periodicity_error = float(np.max(np.abs(u_now - u_before)) / max(1.0, np.max(np.abs(u_now))))

    ts = np.linspace(t0, t_end, int(samples) + 1)
    u = np.array([sim.u_hist(s) for s in ts])
    w = np.array([sim.w_hist(s) for s in ts])
    delta = u - np.array([sim.u_hist(s - tau_bar_n) for s in ts])
    # contact value, by mode: stick intervals of the last period from the switch log
    modes = _mode_intervals(switches, t0, t_end)
    contact = np.zeros_like(ts)
    for (a, b, mode) in modes:
        inside = (ts >= a) & (ts <= b)
        if mode == STICK:
            contact[inside] = np.clip((eta_bar2 + 1.0) * u[inside] - (u[inside] - delta[inside]) - gamma_bar, 0.0, L)
        elif mode == SLIP_UP:
            contact[inside] = L
    mean_contact = _mean_contact(sim, modes, eta_bar2, gamma_bar, L, period)
    stick_time = sum(b - a for a, b, m in modes if m == STICK)
    if min(tau_bar_n + delta.min(), 0.0) < 0.0:
        raise BitBounceError("bit bounce on the limit cycle", time=float(ts[np.argmin(delta)]), state={})
    return AxialLimitCycle(eta_bar2=eta_bar2, gamma_bar=gamma_bar, tau_bar_n=tau_bar_n, lam_over_v0_bar=L,
                           period=float(period), mean_contact=float(mean_contact),
                           stick_fraction=float(stick_time / period), periodicity_error=periodicity_error,
                           cycles=len(onsets) - 1, step=step, t=ts - t0, u=u, u_dot=w, delta=delta,
                           contact=contact)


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


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)


def _mean_contact(sim, modes, eta_bar2, gamma_bar, L, period):
    """(1/T) * integral of (lambda/v0b) g over one period (23), by composite Gauss quadrature."""
    total = 0.0
    for a, b, mode in modes:
        if mode == SLIP_UP:
            total += L * (b - a)
        elif mode == STICK and b > a:
            edges = np.unique(np.concatenate([np.arange(a, b, sim.h), [b]]))
            for lo, hi in zip(edges[:-1], edges[1:], strict=False):
                mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
                for x, wgt in zip(_GAUSS_X, _GAUSS_W, strict=False):
                    s = mid + half * x
                    total += wgt * half * min(max(sim.contact(s, sim.u_hist(s)), 0.0), L)
    return total / period
