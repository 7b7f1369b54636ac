"""Theorem 1 with a saturated input (the generalized sector condition) and its drilling use.

References: the scalar delay equation's closed form (its constant history ``x* = b u0 / (a + a1)`` is
an equilibrium for every delay, so no certified domain reaches it, and the sector condition should
come close to it); the linear region ``|F x| <= u0`` (the sector condition must certify more for a
large gain); the homogeneity of a saturated linear loop (the designed domain scales with ``u0``);
and simulation of the saturated linear loop from random points of the certified domain, with a
constant and a time-varying delay (the certificate holds for any bounded delay), by a fixed-step
RK4 written here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from stickslip_ctrl import besselink2016
from stickslip_ctrl.analysis import torsional_design_model
from stickslip_ctrl.dde import LinearDDE
from stickslip_ctrl.errors import ArgumentError
from stickslip_ctrl.saturated_design import (
    certified_fraction,
    design_saturated_theorem1,
    fig3_design_state,
    saturation_level,
)
from stickslip_ctrl.simulate import TopDrive, simulate
from stickslip_ctrl.simulate.initial import fig3_initial_conditions
from stickslip_ctrl.synthesis import LMIInfeasibleError
from stickslip_ctrl.synthesis.saturated import saturated_domain, saturated_razumikhin_feedback


def _scalar(a, a1, tau=0.5):
    return LinearDDE(np.array([[a]]), [(np.array([[a1]]), tau)], B=np.array([[1.0]]))


def _saturated_run(sys, F, u0, x_start, t_end, delay, h=1e-3):
    """RK4 of ``x' = A0 x + A1 x(t - delay(t)) + B sat(F x)`` from the constant history ``x_start``;
    the delayed state by linear interpolation on the step grid. Returns the states and ``|F x|``."""
    A0, A1, B = sys.A0, sys.delays[0][0], sys.B
    steps = int(round(t_end / h))
    x = np.empty((steps + 1, A0.shape[0]))
    x[0] = x_start

    def past(t):
        s = t / h
        if s <= 0:
            return x[0]
        k = int(math.floor(s))
        return x[k] + (s - k) * (x[k + 1] - x[k]) if k < steps else x[k]

    def rhs(t, state, delayed):
        u = np.clip(F @ state, -u0, u0)
        return A0 @ state + A1 @ delayed + B @ u

    for k in range(steps):
        t = k * h
        lag = [delay(t), delay(t + h / 2), delay(t + h)]
        assert min(lag) >= h, "the step must stay below the delay"
        k1 = rhs(t, x[k], past(t - lag[0]))
        k2 = rhs(t, x[k] + h / 2 * k1, past(t + h / 2 - lag[1]))
        k3 = rhs(t, x[k] + h / 2 * k2, past(t + h / 2 - lag[1]))
        k4 = rhs(t, x[k] + h * k3, past(t + h - lag[2]))
        x[k + 1] = x[k] + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x, np.abs(x @ F.T)


@pytest.mark.parametrize("a1", [0.5, -0.5, 0.2])
def test_the_designed_scalar_domain_reaches_the_equilibrium_bound(a1):
    # x' = x + a1 x(t - tau) + sat(u): the domain cannot reach 1 / (1 + |a1|) (a constant history
    # there is an equilibrium of the loop for a1 > 0, the worst delayed state for a1 < 0)
    certificate, record = saturated_razumikhin_feedback(_scalar(1.0, a1), 1.0, [1.0])
    bound = 1.0 / (1.0 + abs(a1))
    assert certificate.fraction < bound
    assert certificate.fraction == pytest.approx(bound, rel=3e-3)
    assert certificate.verify() and record.converged


def test_a_given_large_gain_is_certified_beyond_its_linear_region():
    sys = _scalar(1.0, 0.2)
    certificate, _ = saturated_domain(sys, [[-5.0]], 1.0, [1.0])
    assert 0.2 * 4 < certificate.fraction < 1.0 / 1.2  # four times the linear region |5 x| <= 1
    assert certificate.verify()


@pytest.mark.parametrize("delay", ["constant", "varying"])
def test_the_certificate_holds_along_simulated_saturated_runs(delay):
    # a 2-state unstable oscillator with a delayed coupling and a large given gain: the loop
    # saturates through most of its certified domain
    A0 = np.array([[0.1, 1.0], [-1.0, 0.1]])
    A1 = np.array([[0.0, 0.0], [0.3, 0.0]])
    sys = LinearDDE(A0, [(A1, 0.5)], B=np.array([[0.0], [1.0]]))
    F = np.array([[-3.0, -10.0]])
    certificate, _ = saturated_domain(sys, F, 1.0, [1.0, 0.0])
    lag = (lambda t: 0.5) if delay == "constant" else (lambda t: 0.5 * (1.0 + 0.8 * math.sin(3.0 * t)))
    rng = np.random.default_rng(7)
    saturated = 0
    for _ in range(6):
        direction = rng.normal(size=2)
        start = direction / math.sqrt(certificate.domain_value(direction)[0]) * 0.999  # on the domain's edge
        states, command = _saturated_run(sys, F, 1.0, start, 30.0, lag, h=5e-3)
        values = certificate.domain_value(states)
        assert values.max() <= 1.0 + 1e-6, "a run left the certified domain"
        assert values[-1] < 1e-3 * values[0]
        saturated += bool(command.max() > 1.0)
    assert saturated >= 4  # the sector condition, not the linear region, carried these runs


def test_a_start_beyond_the_equilibrium_bound_is_not_attracted():
    # the check above can fail: past the scalar bound the saturated loop runs away
    sys = _scalar(1.0, 0.2)
    states, _ = _saturated_run(sys, np.array([[-5.0]]), 1.0, [1.01 / 1.2], 10.0, lambda t: 0.5)
    assert states[-1, 0] > 10.0


@pytest.fixture(scope="module")
def params():
    return besselink2016()


@pytest.fixture(scope="module")
def design(params):
    return design_saturated_theorem1(params, TopDrive.with_capacity(params, 5.0))


def test_the_drilling_design_s_domain_scales_with_the_saturation_level(params, design):
    model = torsional_design_model(params)
    braking = TopDrive(torque_range=(-5.0 * params.nominal_torque, 5.0 * params.nominal_torque))
    wider = design_saturated_theorem1(params, braking)
    ratio = wider.saturation_level / design.saturation_level
    assert design.saturation_level == pytest.approx(params.nominal_torque + model.feedforward, rel=1e-12)
    assert wider.fraction / design.fraction == pytest.approx(ratio, rel=2e-3)
    assert wider.torque_to_certify == pytest.approx(design.torque_to_certify, rel=2e-3)


def test_the_drilling_certificate_holds_along_simulated_saturated_runs(params, design):
    model = torsional_design_model(params)
    sys, certificate = model.system, design.certificate
    assert certificate.verify()
    rng = np.random.default_rng(3)
    fig3 = fig3_design_state(model)
    starts = [fig3 * design.fraction * 0.999] + [
        v / math.sqrt(certificate.domain_value(v)[0]) * 0.999 for v in rng.normal(size=(3, 4))
    ]
    for start in starts:
        states, _ = _saturated_run(sys, design.F, design.saturation_level, start, 12.0, lambda t: model.tau_n0)
        values = certificate.domain_value(states)
        assert values.max() <= 1.0 + 1e-6
        assert values[-1] < 1e-2 * values[0]


def test_the_saturated_law_stays_in_the_drive_s_range_on_the_full_model(params, design):
    model = torsional_design_model(params)
    drive = design.top_drive
    law, start = design.law(model), fig3_initial_conditions(params, model)
    run = simulate(params, t_end=20.0, controller=law, initial=start, top_drive=drive)
    torque = params.nominal_torque + run.torque
    torque = torque[np.isfinite(torque)]
    low, high = drive.torque_range
    assert torque.min() >= low - 1e-9 and torque.max() <= high + 1e-9
    assert np.isclose(torque, low).any() or np.isclose(torque, high).any()  # the law did saturate


def test_the_registered_method_is_the_design(params, design):
    from stickslip_ctrl.dde import spectral_abscissa
    from stickslip_ctrl.synthesis import design_method

    made = design_method("saturated-lmi").build(params)
    model = torsional_design_model(params)
    assert made.method == "saturated-lmi"
    np.testing.assert_allclose(made.F, design.F, rtol=1e-6)
    assert made.alpha == pytest.approx(spectral_abscissa(model.system.with_state_feedback(design.F)), abs=1e-6)


def test_the_paper_s_theorem_1_gain_certifies_a_sliver_of_the_fig3_state(params, design):
    from stickslip_ctrl.synthesis import design_state_feedback

    given = certified_fraction(params, design_state_feedback(params, "lmi").F, design.top_drive)
    assert given.certificate.verify()
    assert 0 < given.fraction <= design.fraction * (1 + 1e-3)  # the design maximised it
    assert math.isnan(given.torque_to_certify)


def test_a_tampered_certificate_fails_its_check(design):
    from dataclasses import replace

    assert not replace(design.certificate, F=np.zeros((1, 4))).verify()


def test_bad_inputs_are_named(params):
    model = torsional_design_model(params)
    with pytest.raises(ArgumentError, match="no finite torque range"):
        saturation_level(params, TopDrive())
    with pytest.raises(ArgumentError, match="lies outside"):
        saturation_level(params, TopDrive(torque_range=(2.0 * params.nominal_torque, 3.0 * params.nominal_torque)))
    with pytest.raises(TypeError, match="top_drive must be a TopDrive"):
        saturation_level(params, (0, 5))
    with pytest.raises(ArgumentError, match="direction must be"):
        saturated_razumikhin_feedback(model.system, 1.0, [0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ArgumentError, match="input_bound must be"):
        saturated_razumikhin_feedback(model.system, -1.0, [1.0, 0.0, 0.0, 0.0])
    with pytest.raises(ArgumentError, match="overdrive must be >= 1"):
        saturated_razumikhin_feedback(model.system, 1.0, [1.0, 0.0, 0.0, 0.0], overdrive=0.5)
    with pytest.raises(ArgumentError, match="gain must be a finite 1 x 4"):
        saturated_domain(model.system, [[1.0, 2.0]], 1.0, [1.0, 0.0, 0.0, 0.0])
    with pytest.raises(LMIInfeasibleError, match="no verified certificate"):
        saturated_domain(model.system, np.zeros((1, 4)), 1.0, [1.0, 0.0, 0.0, 0.0], grid=3, iterations=0)
