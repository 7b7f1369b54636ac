"""An independent reference for the averaged torsional model (30)-(31) with the delay (15).

Method of steps with scipy's ``solve_ivp`` (DOP853, tight tolerances): the solution is built
interval by interval, each no longer than the smallest delay, so the delayed value always lies
in the part already computed, read from the dense output of earlier intervals. The delay is
found by ``brentq`` on (15) at every right-hand-side call. Slow, simple, and sharing no code
with the package's simulator.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq


class MethodOfSteps:
    def __init__(self, params, A, tau_crit, phi_history, theta0, theta_dot0, phi_dot0, feedforward):
        self.p, self.A, self.tau_crit = params, A, tau_crit
        self.phi_history = phi_history  # callable, s <= 0
        self.segments = []  # (t0, t1, dense)
        self.state0 = np.array([phi_history(0.0), phi_dot0, theta0, theta_dot0])
        self.R = feedforward
        self.start = 0.0

    def phi(self, s):
        if s <= 0.0:
            return self.phi_history(s)
        for t0, t1, dense in reversed(self.segments):
            if t0 <= s <= t1 + 1e-15:
                return float(dense(min(s, t1))[0])
        raise ValueError(f"no solution at {s}")

    def delay(self, t, phi_now):
        p = self.p
        target = 2 * math.pi / p.n

        def residual(tau):
            return p.omega0 * tau + phi_now - self.phi(t - tau) - target

        # below t - start the delayed time would fall in the interval being computed
        return brentq(residual, max(t - self.start, 0.0), 5.0 * p.tau_n0, xtol=1e-15, rtol=1e-15)

    def rhs(self, t, z, current):
        p = self.p
        phi, phi_dot, theta, theta_dot = z
        tau = self.delay(t, phi) if current is None else current(t, phi)
        delayed = self.phi(t - tau)
        bit = -p.n * p.v0 * p.beta * self.A * (p.tau_n0 - self.tau_crit) + p.n * p.v0 / p.omega0 * (
            p.beta * self.A - 1.0
        ) * (phi - delayed)
        return [phi_dot, -(phi - theta) - bit, theta_dot, ((phi - theta) + self.R) / p.rho]

    def run(self, t_end, step=0.1):
        t, z = 0.0, self.state0
        while t < t_end - 1e-14:
            t1 = min(t + step, t_end)
            self.start = t
            sol = solve_ivp(
                lambda s, y: self.rhs(s, y, None),
                (t, t1),
                z,
                method="DOP853",
                rtol=1e-12,
                atol=1e-12,
                dense_output=True,
            )
            if not sol.success:
                raise RuntimeError(sol.message)
            self.segments.append((t, t1, sol.sol))
            t, z = t1, sol.y[:, -1]
        return self

    def __call__(self, times):
        return np.array([[*self._dense(s)] for s in times])

    def _dense(self, s):
        if s <= 0:
            return self.state0
        for t0, t1, dense in self.segments:
            if t0 <= s <= t1 + 1e-15:
                return dense(min(s, t1))
        raise ValueError(s)
