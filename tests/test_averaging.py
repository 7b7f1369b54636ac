"""Averaging (23)-(24) and the averaged torsional model (27)-(35) on the default parameters."""

import math

import numpy as np
import pytest

from stickslip_ctrl.analysis import (
    averaged_coefficients,
    averaged_torques,
    axial_critical_delay,
    fast_time_averaged_coefficients,
    linearised_torsional_poles,
)
from stickslip_ctrl.analysis._axial_kernel import EXTRAPOLATED, SETTLED
from stickslip_ctrl.analysis.averaging import _limit_cycle_runs
from stickslip_ctrl.analysis.figures import fig4_stability_chart, fig5_axial_limit_cycle, fig7_averaged_torques
from stickslip_ctrl.dde import characteristic_roots


def test_fit_zero_crossing_is_the_critical_delay(params):
    # Sec. III: extrapolating the line to zero gives the critical delay of (22), within 2 %.
    coefficients = averaged_coefficients(params)
    critical = axial_critical_delay(params.gamma_bar, params.eta_bar)
    assert coefficients.tau_bar_crit == critical
    assert coefficients.fit_zero == pytest.approx(critical, rel=0.02)
    assert coefficients.tau_crit == pytest.approx(critical / params.sqrt_npsi)
    # the averages lie on the line: the residual is small against their spread
    assert coefficients.fit_rms < 0.01 * np.ptp(coefficients.mean_contact)


def test_slope_conditions_of_the_paper(params):
    # Sec. IV: A < 1 and beta A - 1 < 0 for drag bits.
    A = averaged_coefficients(params).A
    assert 0.0 < A < 1.0
    assert params.beta * A - 1.0 < 0.0


def test_design_model_reproduces_the_paper(model):
    # the reconstruction (besselink2016): c within 0.01 of -2.625; the paper's alpha(F = 0) = 0.2814 within 0.002.
    assert model.c == pytest.approx(-2.625, abs=0.01)
    roots = characteristic_roots(model.system)
    assert roots.abscissa == pytest.approx(0.2814, abs=2e-3)
    assert np.min(np.abs(roots.roots)) < 1e-10  # rigid-body mode


def test_design_model_agrees_with_the_averaged_torques(model, params):
    # slow motion: A1 x(t - tau) ~ A1 x - tau A1 x', so the delay term acts as a damping tau A1[1, 0]
    # on the bit speed, which must be the slope of the averaged torque on bit (27)-(28) in the bit
    # speed (computed there through the delay (28), not through c), and it has no static stiffness
    A0, (A1, tau) = model.system.A0, model.system.delays[0]
    assert tau == params.tau_n0 and np.count_nonzero(A1) == 1
    h = 1e-4
    torques = averaged_torques(params, [params.omega0 - h, params.omega0 + h])
    slope = (torques.total[1] - torques.total[0]) / (2 * h)
    assert tau * A1[1, 0] == pytest.approx(slope, rel=1e-6)
    assert A0[1, 0] + A1[1, 0] == pytest.approx(-1.0, abs=1e-14)  # only the string's stiffness is static


def test_the_feedforward_holds_the_averaged_equilibrium(model, params):
    # at x = 0 (the bit at the twist offset, the top drive at rest in the rotating frame), the
    # feedforward torque alone balances the averaged torque on bit: the averaged model stays there
    from stickslip_ctrl.simulate import InitialConditions, OpenLoop, simulate

    init = InitialConditions.constant(u=0.0, phi=model.twist_offset, u_dot0=0.0, phi_dot0=0.0)
    run = simulate(
        params, t_end=5.0, controller=OpenLoop(model.feedforward, speed_gain=0.0), initial=init, dynamics="averaged"
    )
    assert run.success
    assert np.max(np.abs(run.phi_dot)) < 1e-9 and np.max(np.abs(run.theta_dot)) < 1e-9
    x = model.state(run.phi, run.phi_dot, run.theta, run.theta_dot)
    assert np.max(np.abs(x)) < 1e-9


def test_cache_returns_the_same_result(params):
    first = averaged_coefficients(params)
    assert averaged_coefficients(params) == first
    assert averaged_coefficients(params.replace(v0=3.0)).A == first.A  # cached per (gammab, etab)


def test_linearised_poles_are_the_first_order_delay_ode(model, params):
    # (29) follows from (30) with phi(t) - phi(t - tau_n) ~ tau_n0 phi': A0 + A1 with c x1 -> -c tau x2.
    A0, (A1, tau) = model.system.A0, model.system.delays[0]
    M = A0 + A1
    M[1, 1] -= model.c * tau
    expected = np.linalg.eigvals(M)
    poles = linearised_torsional_poles(params)
    assert np.allclose(np.sort_complex(poles), np.sort_complex(expected), atol=1e-12)
    assert poles[0].real > 0  # the torsional equilibrium is unstable (Sec. IV)


def test_total_torque_is_velocity_weakening(params):
    # Fig. 7: cutting torque weakens, contact strengthens, the total weakens at the nominal speed.
    speeds = params.omega0 * np.array([0.99, 1.0, 1.01])
    torques = averaged_torques(params, speeds)
    assert np.all(np.diff(torques.cutting) < 0)
    assert np.all(np.diff(torques.contact) > 0)
    assert np.all(np.diff(torques.total) < 0)
    assert torques.cutting[1] == pytest.approx(0.0, abs=1e-12)  # tau_n = tau_n0 at nominal speed
    # (27) has -total on its right side, so the slope at nominal speed is the negative damping of
    # (29): d total/d phi' = 2 pi v0 (beta A - 1)/omega0^2 < 0.
    slope = (torques.total[2] - torques.total[0]) / (0.02 * params.omega0)
    A = averaged_coefficients(params).A
    assert slope == pytest.approx(2 * math.pi * params.v0 * (params.beta * A - 1) / params.omega0**2, rel=1e-3)


def test_stopped_bit_is_rejected(params):
    with pytest.raises(ValueError, match="omega0"):
        averaged_torques(params, [0.0, 1.0])


def test_figures_return_figures(params):
    from matplotlib.figure import Figure

    for fig in (fig4_stability_chart(points=10), fig5_axial_limit_cycle(params), fig7_averaged_torques(params)):
        assert isinstance(fig, Figure) and fig.axes


@pytest.mark.slow
@pytest.mark.parametrize("gamma_bar", [0.0365, 0.05, 0.067])
@pytest.mark.parametrize("eta_bar", [0.231, 0.3162, 0.424])
def test_the_compiled_averaging_agrees_with_the_python_analysis(gamma_bar, eta_bar):
    # the grid spans +-20 % on psi, eta and gamma around the defaults; the reference is the package's
    # earlier pure-Python limit-cycle computation (tests/reference_axial.py), at the same fit delays
    from reference_axial import reference_limit_cycle

    from stickslip_ctrl.analysis.averaging import default_fit_delays

    fast = fast_time_averaged_coefficients(gamma_bar, eta_bar)
    delays = default_fit_delays(gamma_bar, eta_bar)
    reference = [reference_limit_cycle(eta_bar**2, gamma_bar, tau, step=0.02) for tau in delays]
    A = np.polyfit(delays, [mean for _, mean, _ in reference], 1)[0]
    assert fast.A == pytest.approx(A, rel=1e-4)
    # the fast path extrapolates the cycle-to-cycle approach (Aitken) where the reference integrated
    # on until the period settled to 1e-9 (which leaves it up to about 1e-6 from the limit cycle):
    # against runs settled to 1e-13 (a convergence study) the extrapolation is within 1e-7
    long_periods, long_means = _long_runs(gamma_bar, eta_bar, delays)
    assert np.allclose(fast.periods, long_periods, rtol=1e-7, atol=0)
    assert np.allclose(fast.mean_contact, long_means, rtol=1e-7, atol=0)


def _long_runs(gamma_bar, eta_bar, delays):
    """Periods and mean contacts of the compiled runs without extrapolation, settled to 1e-13."""
    periods, means, status, _ = _limit_cycle_runs(
        eta_bar**2, gamma_bar, delays, 0.02, period_tol=1e-13, extrapolation_tol=0.0
    )
    assert np.all(status == SETTLED)
    return periods, means


def test_aitken_limit_of_a_geometric_sequence_and_refusal_of_an_oscillating_one():
    from stickslip_ctrl.analysis._axial_kernel import _aitken

    x = [3.0 + 2.0 * 0.8**k for k in (5, 6, 7)]  # closed form: the limit 3 and the ratio 0.8
    limit, ratio = _aitken(*x)
    assert limit == pytest.approx(3.0, rel=1e-14) and ratio == pytest.approx(0.8, rel=1e-12)
    assert all(math.isnan(v) for v in _aitken(*[3.0 + 2.0 * (-0.8) ** k for k in (5, 6, 7)]))
    assert all(math.isnan(v) for v in _aitken(*[3.0 + 2.0 * 1.1**k for k in (5, 6, 7)]))  # diverging


def test_the_averaging_stops_on_the_extrapolated_limit_in_fewer_cycles():
    # against runs settled to 1e-13 (about 200 cycles): within 1e-7, in under 0.7x the cycles that
    # the period tolerance of 1e-9 alone needs
    from stickslip_ctrl.analysis.axial import EXTRAPOLATION_TOL

    gamma_bar, eta_bar, taus = 0.05, 0.3162, np.array([8.0, 16.0])
    runs = {
        tol: _limit_cycle_runs(eta_bar**2, gamma_bar, taus, 0.02, period_tol=1e-9, extrapolation_tol=tol)
        for tol in (0.0, EXTRAPOLATION_TOL)
    }
    periods, means, status, cycles = runs[EXTRAPOLATION_TOL]
    assert np.all(runs[0.0][2] == SETTLED) and np.all(status == EXTRAPOLATED)
    assert np.all(cycles < 0.7 * runs[0.0][3])
    long_periods, long_means = _long_runs(gamma_bar, eta_bar, taus)
    assert np.allclose(periods, long_periods, rtol=1e-7, atol=0)
    assert np.allclose(means, long_means, rtol=1e-7, atol=0)


def test_without_a_geometric_approach_the_run_goes_on_to_the_period_tolerance():
    # at etab = 0.8 (far outside +-20 % of the defaults) the approach to the cycle is not monotone
    # geometric: the extrapolation never accepts, and the result is the plain settled run's, unchanged
    from stickslip_ctrl.analysis.averaging import default_fit_delays
    from stickslip_ctrl.analysis.axial import EXTRAPOLATION_TOL

    gamma_bar, eta_bar = 0.05, 0.8
    taus = default_fit_delays(gamma_bar, eta_bar)[:2]
    runs = [
        _limit_cycle_runs(eta_bar**2, gamma_bar, taus, 0.02, period_tol=1e-9, extrapolation_tol=tol)
        for tol in (0.0, EXTRAPOLATION_TOL)
    ]
    assert np.all(runs[1][2] == SETTLED)
    for plain, extrapolating in zip(runs[0], runs[1], strict=True):
        assert np.array_equal(plain, extrapolating)


def test_an_unsettled_or_failed_cycle_is_reported_not_averaged():
    from stickslip_ctrl.analysis import axial_limit_cycle
    from stickslip_ctrl.analysis._axial_kernel import NOT_SETTLED, batch_mean_contact
    from stickslip_ctrl.errors import ConvergenceError

    # a run stopped long before it settles: its status says so and its mean is NaN
    taus = np.array([12.0, 14.0])
    period, mean, status, _ = batch_mean_contact(
        1.1,
        0.05,
        taus,
        math.inf,
        0.02,
        np.array([50.0, 50.0]),
        -0.5,
        1e-9,
        np.array([80.0, 80.0]),
        np.array([20000, 20000]),
        64,
    )
    assert list(status) == [NOT_SETTLED] * 2 and np.all(np.isnan(mean)) and np.all(np.isnan(period))
    with pytest.raises(ConvergenceError, match="no periodic axial limit cycle") as info:
        axial_limit_cycle(0.1, 0.05, 12.0, max_cycles=4)
    assert info.value.partial["stick_onsets"]


def test_a_batch_computes_each_pair_once(params):
    # six parameter sets with two distinct (gamma_bar, eta_bar) pairs, new to the cache: two analyses
    from stickslip_ctrl.analysis import averaging
    from stickslip_ctrl.simulate import simulate

    first = params.replace(psi=params.psi * 1.0123)  # psi moves gamma_bar and eta_bar
    second = params.replace(eta=params.eta * 0.9871)
    batch = [
        first,
        first.replace(omega0=5.0),
        first.replace(v0=5.0),
        second,
        second.replace(rho=9.0),
        second.replace(omega0=7.0),
    ]
    before = averaging._coefficients.cache_info().misses
    simulate(batch, t_end=1.0)
    assert averaging._coefficients.cache_info().misses - before == 2
