"""Closed-loop validation on the full nonlinear model (the paper's Figs. 3 and 8-12)."""

import numpy as np
import pytest

from stickslip_ctrl.simulate import InitialConditions, observer_feedback, simulate
from stickslip_ctrl.validation import validate


@pytest.fixture(scope="module")
def open_loop_run(params):
    return validate(params, None, "fig3")


def test_open_loop_shows_torsional_stick_slip(open_loop_run, params):
    # The rig's open loop (R_ff and its top-drive speed loop): stick-slip still running in the
    # final window, the bit stopping and spinning up to more than twice the nominal speed.
    assert open_loop_run.status == "ok"
    assert open_loop_run.first_torsional_stick is not None
    assert 0.05 < open_loop_run.torsional_stick_fraction < 0.5
    assert open_loop_run.bit_speed_range > 2.0 * params.omega0
    assert not open_loop_run.stick_slip_eliminated


@pytest.mark.parametrize("which", ["lmi", "spectral", "output"])
def test_designs_eliminate_torsional_stick_slip(which, params, lmi_design, output_design, open_loop_run):
    if which == "lmi":
        v = validate(params, lmi_design, "fig8")
    elif which == "spectral":
        v = validate(params, output_design.state_feedback, "fig8")
    else:
        v = validate(params, output_design, "fig10")
    assert v.status == "ok" and v.bit_bounce is None
    assert v.torsional_stick_fraction == 0.0
    assert v.stick_slip_eliminated
    # the final-window bit-speed range at least 10x smaller than the open loop's
    assert v.bit_speed_range * 10 <= open_loop_run.bit_speed_range
    assert v.time_scale_ratio > 1  # the closed loop stays slower than the axial limit cycle (Remark 2)


def test_switching_on_during_stick_slip_removes_it(params, lmi_design, open_loop_run):
    v = validate(params, lmi_design, "fig9")
    assert v.first_torsional_stick is not None and v.first_torsional_stick < 25.0  # stick-slip was running
    assert v.stick_slip_eliminated
    assert v.simulation.events.controller_on == pytest.approx(25.0)
    # up to the switch-on it is the open loop itself
    before = v.simulation.t < 25.0 - 1e-9  # (the step ending at the switch-on is cut there)
    assert np.max(np.abs(v.simulation.phi_dot[before] - open_loop_run.simulation.phi_dot[before])) < 1e-12


def test_observer_errors_settle_into_the_band_of_the_unmodelled_torque(params, model, output_design):
    # The observer (42) uses the averaged design model; the full model's bit torque differs from it by
    # d(t) (the axial vibrations and the delay variation). Then e = xhat - x obeys
    # e' = (A0 - G C) e + A1 e(t - tau) - e2 d(t): once the initial error has decayed (at rate |beta|),
    # each |e_i| is at most about ||T_i||_inf sup|d|, T_i the transfer from d to e_i.
    v = validate(params, output_design, "fig10")
    run = v.simulation
    A1, tau = model.system.delays[0]
    x1 = run.phi - model.twist_offset
    delayed = np.interp(run.t - tau, run.t, x1, left=x1[0])
    d = (-(run.phi - run.theta) - run.torque_on_bit) - (-(1 + model.c) * x1 + run.theta + model.c * delayed)
    final = run.t >= v.final_window[0]
    A = model.system.A0 - output_design.G @ model.system.C
    omegas = np.linspace(0.0, 300.0, 6001)
    gains = np.array(
        [np.abs(np.linalg.solve(1j * w * np.eye(4) - A - A1 * np.exp(-1j * w * tau), [0, 1, 0, 0.0])) for w in omegas]
    ).max(axis=0)
    band = gains * np.max(np.abs(d[final]))
    assert np.all(v.observer_error_envelope <= band)
    # and from below: the axial vibrations keep exciting the error. For any signal the coefficient
    # c = 2/T int e exp(-i w t) dt is at most 2 max|e|; in steady state c(e_i) = T_i(jw) c(d), so at
    # the dominant frequency w of d, max|e_i| >= |T_i(jw)| |c(d)| / 2.
    t, dw = run.t[final], d[final] - np.mean(d[final])
    spectrum = np.abs(np.fft.rfft(dw))
    w = 2 * np.pi * np.fft.rfftfreq(t.size, t[1] - t[0])[np.argmax(spectrum)]
    c_d = 2.0 / (t[-1] - t[0]) * np.trapezoid(dw * np.exp(-1j * w * t), t)
    T_w = np.abs(np.linalg.solve(1j * w * np.eye(4) - A - A1 * np.exp(-1j * w * tau), [0, 1, 0, 0.0]))
    assert np.all(v.observer_error_envelope >= 0.5 * T_w * np.abs(c_d))


def test_observer_errors_vanish_without_axial_vibrations(params, model, output_design):
    # On the averaged model (30)-(31), with no axial vibrations, the error tends to zero at rate |beta|.
    init = InitialConditions.constant(
        u=0.0, phi=model.twist_offset, u_dot0=0.0, phi_dot0=-1.0, length=4 * params.tau_n0
    )
    ctrl = observer_feedback(model, output_design.F, output_design.G)
    run = simulate(params, t_end=20.0, controller=ctrl, initial=init, dynamics="averaged")
    assert run.status == "ok"
    x = model.state(run.phi, run.phi_dot, run.theta, run.theta_dot)
    error = np.abs(run.xhat - x)[:, run.t >= 15.0]
    assert error.max() < 1e-6


@pytest.mark.parametrize("baseline", ["constant_torque", "nominal_torque"])
def test_constant_torque_readings_do_not_give_a_stationary_cycle(params, baseline):
    # R - R0 = R_ff ends stuck for good; R = R0 spins up (the drift root, simulate.controllers).
    v = validate(params, None, "fig3", baseline=baseline)
    assert v.status == "ok" and v.bit_bounce is None
    speed = v.simulation.phi_dot + params.omega0
    final = v.simulation.t >= v.final_window[0]
    if baseline == "constant_torque":
        assert v.torsional_stick_fraction == 1.0
    else:
        assert np.mean(speed[final]) > 2.0 * params.omega0


def test_bad_scenarios(params, lmi_design):
    with pytest.raises(ValueError, match="baseline"):
        validate(params, None, "fig3", baseline="zero")
    with pytest.raises(ValueError, match="baseline"):
        validate(params, lmi_design, "fig9", baseline="nominal_torque")
    with pytest.raises(ValueError, match="scenario"):
        validate(params, lmi_design, "fig99")
    with pytest.raises(TypeError, match="law"):  # a scenario does not choose the law: the design does
        validate(params, object(), "fig10")
    with pytest.raises(ValueError, match="nominal_torque"):
        validate(params, lmi_design, "fig3", baseline="nominal_torque")


def test_a_bare_gain_validates_like_its_design(params, lmi_design):
    from stickslip_ctrl.validation import validate

    bare = validate(params, np.asarray(lmi_design.F), "fig8", t_end=60.0)
    full = validate(params, lmi_design, "fig8", t_end=60.0)
    assert np.array_equal(bare.simulation.data, full.simulation.data, equal_nan=True)
    assert bare.stick_slip_eliminated == full.stick_slip_eliminated
    with pytest.raises(ValueError, match="bare gain"):
        validate(params, np.ones((1, 3)), "fig8")
    with pytest.raises(TypeError, match="bare gain"):
        validate(params, "F", "fig8")
