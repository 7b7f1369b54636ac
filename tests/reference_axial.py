"""The package's earlier, pure-Python axial limit-cycle computation, kept as an independent reference.

:func:`stickslip_ctrl.analysis.axial.axial_limit_cycle` now runs a compiled integrator
(``stickslip_ctrl.analysis._axial_kernel``); this is the same algorithm written in plain Python
(scipy's ``brentq``, the package's ``HermiteHistory``), as it stood before, so the tests can
compare the two on a grid of parameters.
"""

import math

import numpy as np
from scipy.optimize import brentq

from stickslip_ctrl.analysis.axial import _mode_intervals  # the (start, end, mode) pieces of the switch log
from stickslip_ctrl.errors import BitBounceError
from stickslip_ctrl.integrate import HermiteHistory, hermite_cubic

SLIP, STICK, SLIP_UP = 0, 1, 2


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
                te = brentq(
                    lambda s, u=u, t=t, bound=bound: sim.contact(s, u - (s - t)) - bound, t, t1, xtol=1e-14, rtol=1e-15
                )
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
            raise BitBounceError(
                f"bit bounce in the axial model (19): depth of cut taub_n + delta = {depth:.3g} < 0 at taub = {t:.6g}",
                time=t,
                state={"u": u, "u_dot": w},
            )
    return sim, switches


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


def reference_limit_cycle(
    eta_bar2,
    gamma_bar,
    tau_bar_n,
    *,
    lam_over_v0_bar=math.inf,
    step=0.01,
    max_cycles=400,
    period_tol=1e-9,
    initial_velocity=-0.5,
):
    """(period, mean contact, cycles) of the axial limit cycle, the earlier Python way."""
    onsets = []

    def on_stick(t, switches):
        onsets.append(t)
        if len(onsets) >= 5:
            periods = np.diff(onsets[-5:])
            return bool(np.ptp(periods) <= period_tol * periods[-1])
        return False

    t_cap = max_cycles * (tau_bar_n + 2.0 * math.pi / math.sqrt(eta_bar2 + 1.0))
    sim, switches = _simulate_axial(
        eta_bar2, gamma_bar, tau_bar_n, lam_over_v0_bar, step, t_cap, 0.0, initial_velocity, on_stick=on_stick
    )
    t_end, period = onsets[-1], onsets[-1] - onsets[-2]
    modes = _mode_intervals(switches, t_end - period, t_end)
    return period, _mean_contact(sim, modes, eta_bar2, gamma_bar, lam_over_v0_bar, period), len(onsets) - 1
