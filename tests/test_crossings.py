"""Tau-decomposition against closed forms and against the collocation spectrum."""

import math

import numpy as np
import pytest

from stickslip_ctrl.dde import LinearDDE, spectral_abscissa
from stickslip_ctrl.dde.crossings import delay_crossings


@pytest.mark.parametrize("a, b", [(1.0, 2.0), (0.5, -3.0), (-0.2, 1.5)])
def test_first_order_crossing_closed_form(a, b):
    # s + a + b exp(-s tau) at s = i omega: omega = sqrt(b^2 - a^2), cos(omega tau) = -a/b and
    # sin(omega tau) = omega/b.
    crossings = delay_crossings([1.0, a], [b])
    omega = math.sqrt(b * b - a * a)
    assert crossings.frequencies == pytest.approx([omega], rel=1e-12)
    tau0 = (math.atan2(omega / b, -a / b) % (2 * math.pi)) / omega
    taus = [c.tau for c in crossings.crossings(tau0 + 2 * 2 * math.pi / omega + 1e-9)]
    assert taus == pytest.approx([tau0 + 2 * math.pi * k / omega for k in range(3)], rel=1e-12)
    assert all(c.direction == 1 for c in crossings.crossings(50.0))  # first order: always destabilising


def test_no_crossing_when_delay_term_is_weak():
    crossings = delay_crossings([1.0, 2.0], [1.0])
    assert crossings.frequencies.size == 0
    assert crossings.stable_intervals(100.0) == [(0.0, 100.0)]


@pytest.mark.parametrize("q, p", [([1.0, 0.3, 2.0], [-1.0]), ([1.0, 0.1, 3.0], [0.5, -1.0]), ([1.0, 1.0], [-2.0])])
def test_unstable_count_agrees_with_spectral_abscissa(q, p):
    crossings = delay_crossings(q, p)
    d = len(q) - 1
    # companion form of q(D) x + p(D) x(t - tau) = 0
    A0 = np.zeros((d, d))
    A0[:-1, 1:] = np.eye(d - 1)
    A0[-1, :] = -np.array(q[::-1][:-1]) / q[0]
    A1 = np.zeros((d, d))
    pad = np.zeros(d)
    pad[: len(p)] = np.array(p[::-1])
    A1[-1, :] = -pad / q[0]
    boundaries = [c.tau for c in crossings.crossings(30.0)]
    for tau in np.linspace(0.05, 30.0, 60):
        if boundaries and min(abs(tau - b) for b in boundaries) < 0.05:
            continue
        alpha = spectral_abscissa(LinearDDE(A0, [(A1, tau)]))
        assert (crossings.unstable_count(tau) == 0) == (alpha < 0), tau


def test_invalid_polynomials():
    with pytest.raises(ValueError, match="deg q must exceed deg p"):
        delay_crossings([1.0, 2.0], [1.0, 0.0])
    with pytest.raises(ValueError, match="zero polynomial"):
        delay_crossings([1.0, 2.0], [0.0])
    with pytest.raises(ValueError, match="s = 0"):
        delay_crossings([1.0, 1.0, 1.0], [-1.0])
    with pytest.raises(ValueError, match="finite"):
        delay_crossings([1.0, np.nan], [1.0])
