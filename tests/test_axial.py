"""Fast axial dynamics: stability chart (22), limit cycle (19)-(21)."""

import math

import numpy as np
import pytest

from stickslip_ctrl.analysis import axial_critical_delay, axial_crossings, axial_limit_cycle, axial_stability_chart
from stickslip_ctrl.dde import LinearDDE, spectral_abscissa
from stickslip_ctrl.errors import BitBounceError, ConvergenceError


def axial_linear_dde(gamma_bar, eta_bar2, tau):
    """(19) with g = 0 as a first-order system: the independent route to (22)."""
    A0 = np.array([[0.0, 1.0], [-(eta_bar2 + 1.0), -gamma_bar]])
    A1 = np.array([[0.0, 0.0], [1.0, 0.0]])
    return LinearDDE(A0, [(A1, tau)])


@pytest.mark.parametrize("eta_bar2", [0.1, 0.5, 1.5])
def test_critical_delay_undamped_closed_form(eta_bar2):
    # gammab = 0: P(i w) = 0 needs -w^2 + etab^2 + 1 = exp(-i w tau) = -1, so w^2 = etab^2 + 2 and
    # w tau = pi; the other branch (w = etab, w tau = 2 pi) comes later.
    expected = math.pi / math.sqrt(eta_bar2 + 2.0)
    assert axial_critical_delay(0.0, math.sqrt(eta_bar2)) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("gamma_bar", [0.0, 0.2, 0.4, 0.6])
def test_stability_chart_agrees_with_spectral_abscissa(gamma_bar):
    chart = axial_stability_chart(gamma_bar, tau_max=30.0, eta_bar2_max=2.0, points=8)
    rng = np.random.default_rng(4)
    checked = 0
    for eta_bar2 in chart.eta_bar2:
        boundary = np.array([c.tau for c in axial_crossings(gamma_bar, eta_bar2).crossings(30.0)])
        for tau in rng.uniform(0.05, 30.0, 12):
            if boundary.size and np.min(np.abs(boundary - tau)) < 0.05:
                continue  # too close to a crossing for a sign test
            alpha = spectral_abscissa(axial_linear_dde(gamma_bar, eta_bar2, tau))
            assert chart.is_stable(tau, eta_bar2) == (alpha < 0.0), (gamma_bar, eta_bar2, tau, alpha)
            inside = any(lo < tau < hi for lo, hi in chart.stable_intervals[list(chart.eta_bar2).index(eta_bar2)])
            assert inside == (alpha < 0.0)
            checked += 1
    assert checked > 50


def test_damping_enlarges_the_stable_region():
    # Sec. III: an increase in gammab increases the stable region; the critical delay grows with it.
    crit = [axial_critical_delay(g, math.sqrt(0.1)) for g in (0.0, 0.2, 0.4, 0.6)]
    assert np.all(np.diff(crit) > 0)


@pytest.fixture(scope="module")
def paper_cycle():
    return axial_limit_cycle(0.1, 0.05, 10.0)


def test_limit_cycle_period_matches_paper(paper_cycle):
    # Fig. 5: etab^2 = 0.1, gammab = 0.05, taub_n = 10 gives taub_a = 11.95.
    assert paper_cycle.period == pytest.approx(11.95, rel=5e-3)
    assert paper_cycle.periodicity_error < 1e-6
    assert paper_cycle.min_depth_of_cut > 0.0  # no bit bounce


def test_limit_cycle_period_converges_with_the_step():
    periods = [axial_limit_cycle(0.1, 0.05, 10.0, step=h).period for h in (0.08, 0.04, 0.02)]
    e1, e2 = abs(periods[0] - periods[1]), abs(periods[1] - periods[2])
    order = math.log2(e1 / e2)
    assert e2 < 1e-7
    assert order > 2.5  # RK4 with located switching instants: observed about 4


def test_stick_phase_is_a_filippov_sliding_mode(paper_cycle):
    stick = paper_cycle.contact > 0.0
    assert stick.any() and (~stick).any()
    assert np.allclose(paper_cycle.u_dot[stick], -1.0, atol=1e-12)  # u~' = -1 holds in stick
    assert np.all(paper_cycle.u_dot[~stick] >= -1.0 - 1e-9)  # never below: no saturation with L = inf


def test_averages_satisfy_the_period_identities(paper_cycle):
    # Averaging (19) over a period kills u~'' and u~' and <u~(t - tau)> = <u~>, so
    # <(lambda/v0b) g> = etab^2 <u~>; and (26): <delta> = 0. Both independent of the quadrature used.
    t, u = paper_cycle.t, paper_cycle.u
    mean_u = np.trapezoid(u, t) / paper_cycle.period
    assert paper_cycle.mean_contact == pytest.approx(0.1 * mean_u, rel=1e-4)
    assert np.trapezoid(paper_cycle.delta, t) / paper_cycle.period == pytest.approx(0.0, abs=1e-4)
    # and the sampled trace integrates to the Gauss-quadrature mean
    sampled_mean = np.trapezoid(paper_cycle.contact, t) / paper_cycle.period
    assert sampled_mean == pytest.approx(paper_cycle.mean_contact, rel=1e-4)


def test_saturated_contact_lifts_the_bit_and_bounce_is_reported():
    # With a small lambda/v0b the stick cannot hold: g saturates at 1, the bit moves up
    # (u~' < -1) and the depth of cut taub_n + delta eventually goes negative: bit bounce,
    # outside the model, reported with its time rather than integrated through.
    with pytest.raises(BitBounceError, match="bit bounce") as info:
        axial_limit_cycle(0.1, 0.05, 10.0, lam_over_v0_bar=3.0)
    assert info.value.time > 0.0
    assert info.value.state["u_dot"] < -1.0


def test_g_needs_finite_bound(paper_cycle):
    with pytest.raises(ValueError, match="finite lam_over_v0_bar"):
        _ = paper_cycle.g


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(eta_bar2=0.1, gamma_bar=0.05, tau_bar_n=1.0), "critical delay"),
        (dict(eta_bar2=-0.1, gamma_bar=0.05, tau_bar_n=10.0), "eta_bar2"),
        (dict(eta_bar2=0.1, gamma_bar=-0.05, tau_bar_n=10.0), "gamma_bar"),
        (dict(eta_bar2=0.1, gamma_bar=0.05, tau_bar_n=float("nan")), "tau_bar_n"),
        (dict(eta_bar2=0.1, gamma_bar=0.05, tau_bar_n=10.0, step=5.0), "step"),
        (dict(eta_bar2=0.1, gamma_bar=0.05, tau_bar_n=10.0, lam_over_v0_bar=0.0), "lam_over_v0_bar"),
    ],
)
def test_limit_cycle_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        axial_limit_cycle(**kwargs)


def test_limit_cycle_reports_non_convergence():
    with pytest.raises(ConvergenceError, match="no periodic axial limit cycle") as info:
        axial_limit_cycle(0.1, 0.05, 10.0, max_cycles=4)
    assert "stick_onsets" in info.value.partial
