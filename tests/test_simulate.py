"""Full-model simulator: stick phases, batching, convergence, input checks."""

import math
from pathlib import Path

import numpy as np
import pytest

from stickslip_ctrl.simulate import (
    InitialConditions,
    OpenLoop,
    StateFeedback,
    fig3_initial_conditions,
    open_loop,
    simulate,
    state_feedback,
)


@pytest.fixture(scope="module")
def fig3(params):
    return simulate(params, t_end=40.0)


def test_open_loop_shows_axial_and_torsional_stick(fig3, params):
    # The default open loop: R_ff and the rig's top-drive speed loop (simulate.controllers).
    assert fig3.status == "ok"
    ev = fig3.events
    assert len(ev.axial_stick) > 10  # axial stick-slip, the fast limit cycle
    assert len(ev.torsional_stick) >= 1  # the bit stops turning
    # lam is large enough that the axial stick never saturates the contact multiplier (no lift-off)
    assert len(ev.lift) == 0 and np.nanmax(fig3.g) < 1.0
    assert np.nanmin(fig3.phi_dot) == pytest.approx(-params.omega0, abs=1e-9)
    after = fig3.t > ev.torsional_stick[0, 1]
    assert np.nanmax(fig3.phi_dot[after] + params.omega0) > 1.5 * params.omega0  # and later spins fast
    # a recurring cycle: at least three stick phases longer than a blade pass, none of the gaps
    # between them (or from the last to the end) longer than 10 time units
    long_sticks = [a for a, b in ev.torsional_stick if b - a > params.tau_n0]
    assert len(long_sticks) >= 3
    assert np.max(np.diff(long_sticks + [fig3.t[-1]])) < 10.0, long_sticks
    assert np.nanmin(fig3.depth_of_cut) > 0.0  # no bit bounce
    assert ev.bit_bounce is None


def test_open_loop_limit_cycle_is_stationary(params):
    # Over a long run the stick-slip neither dies out nor drifts: the late cycles repeat (period
    # and stick duration), the peak bit speed is the same in two late windows, and the mean speed
    # is the nominal one that R_ff balances (the speed loop has no steady offset there).
    run = simulate(params, t_end=240.0)
    sticks = np.array([(a, b) for a, b in run.events.torsional_stick if b - a > params.tau_n0])
    late = sticks[sticks[:, 0] > 120.0]
    periods, durations = np.diff(late[:, 0]), late[:, 1] - late[:, 0]
    assert late.shape[0] >= 10
    assert np.std(periods) < 0.01 * np.mean(periods)
    assert np.ptp(durations) < 0.15 * np.mean(durations)
    speed = run.phi_dot + params.omega0
    peaks = [np.max(speed[(run.t >= a) & (run.t <= b)]) for a, b in ((120.0, 180.0), (180.0, 240.0))]
    assert peaks[0] > 2.0 * params.omega0
    assert peaks[1] == pytest.approx(peaks[0], rel=0.02)
    assert np.mean(speed[run.t >= 120.0]) == pytest.approx(params.omega0, rel=0.05)


def test_constant_torque_open_loop_has_no_stable_mean_speed(params, model):
    # Without the speed loop the drift root of (32)-(34) (tests/test_dde_spectrum.py) shows: the
    # feedforward alone ends in a permanent stick, the nominal torque spins the string up.
    init = fig3_initial_conditions(params, model)
    stall = simulate(params, t_end=100.0, controller=OpenLoop(model.feedforward), initial=init)
    assert stall.status == "ok"
    last = stall.events.torsional_stick[-1]
    assert last[1] == pytest.approx(100.0) and last[0] < 50.0  # stuck for good from before tau = 50
    spin = simulate(params, t_end=150.0, controller=OpenLoop(0.0), initial=init)
    speed = spin.phi_dot + params.omega0
    early, late = np.mean(speed[spin.t <= 50.0]), np.mean(speed[spin.t >= 100.0])
    assert late > 3.0 * early > 3.0 * params.omega0


def _rolling_torque(run, params):
    """n (d/L* - v0 tau_n0 - beta lambda g) of (13) from the output fields: the torque on the bit if it turns."""
    return params.n * (run.depth_of_cut - params.v0 * params.tau_n0 - params.beta * params.lam * run.g)


def test_stick_phases_obey_their_constraints(fig3, params):
    # The torsional stick rule (simulate.core): while stuck the bit stands still and the rock's
    # reaction carries the string torque, which stays below the torque the turning bit would feel
    # (slip would turn it backwards); the stick ends when the two meet, and the bit then accelerates.
    # The axial contact (18) keeps acting: in axial stick u' = -v0 with g in [0, 1].
    ev = fig3.events
    t = fig3.t
    twist = fig3.theta - fig3.phi
    rolling = _rolling_torque(fig3, params)
    for a, b in ev.torsional_stick:
        inside = (t > a + 1e-9) & (t < b - 1e-9)
        assert np.allclose(fig3.phi_dot[inside], -params.omega0, atol=1e-9)  # bit stopped
        # the reaction (torque_on_bit is interpolated linearly between steps: h^2/8 |twist''| ~ 1e-6)
        assert np.allclose(fig3.torque_on_bit[inside], twist[inside], atol=1e-6)
        assert np.all(rolling[inside] >= twist[inside] - 1e-9)  # the rock can hold it
        if b < t[-1] - 0.1:
            k = np.searchsorted(t, b)  # first output after the release
            assert rolling[k - 1] - twist[k - 1] < 0.05  # they met (to the output spacing)
            assert np.all(np.diff(fig3.phi_dot[k : k + 5]) > 0)  # and the bit accelerates
    for a, b in ev.axial_stick[:40]:
        inside = (t > a + 1e-9) & (t < b - 1e-9)
        assert np.allclose(fig3.u_dot[inside], -params.v0, atol=1e-9)
        assert np.all((fig3.g[inside] >= 0) & (fig3.g[inside] <= 1))


def test_one_stick_phase_per_torsional_cycle_at_any_event_tolerance(params):
    # The release rule has no creep: after the transient, every torsional cycle (an upward crossing
    # of the nominal bit speed, read off the output grid) holds exactly one stick phase, and the
    # events and the cycle do not depend on the tolerance the switches are located to.
    runs = {tol: simulate(params, t_end=300.0, event_tol=tol) for tol in (1e-13, 1e-10)}
    periods = {}
    for tol, run in runs.items():
        sticks = run.events.torsional_stick
        late = sticks[sticks[:, 0] > 60.0]
        speed = (run.phi_dot + params.omega0)[run.t > 60.0]
        cycles = np.sum((speed[:-1] < params.omega0) & (speed[1:] >= params.omega0))
        assert abs(len(late) - cycles) <= 1 and cycles >= 25  # the window may cut one cycle
        periods[tol] = np.mean(np.diff(late[:, 0]))
        # the cycle of the rule before the change (8.21, peak 15.0): the same to 1 %
        assert periods[tol] == pytest.approx(8.21, rel=0.01)
        assert np.max(speed) == pytest.approx(15.0, rel=0.01)
    counts = [sum(len(ev) for ev in (r.events.axial_stick, r.events.torsional_stick)) for r in runs.values()]
    assert counts[1] == pytest.approx(counts[0], rel=0.01)
    assert periods[1e-10] == pytest.approx(periods[1e-13], rel=5e-4)


def test_stick_metrics_do_not_depend_on_the_log_or_the_batch(params, model):
    # The uncapped reference: the sign of phi' + omega0 on a fine output grid. Every sample of a
    # 3 x 3 grid, alone and in one batch, with a tiny event log and the default one: the stick
    # fraction from the events equals the fraction of output samples where the bit stands still,
    # to the grid's resolution (two samples per stick phase).
    grid = [params.replace(omega0=w, v0=v) for w in (3.0, 6.0, 9.0) for v in (3.0, 5.5, 8.0)]
    ctrl, init = open_loop(model), fig3_initial_conditions(params, model)
    kwargs = dict(t_end=40.0, controller=ctrl, initial=init, output_step=0.002)
    window = (20.0, 40.0)
    batch = simulate(grid, **kwargs)
    tiny = simulate(grid, max_events=4, **kwargs)
    assert np.array_equal(batch.data, tiny.data, equal_nan=True)
    for b, p in enumerate(grid):
        alone = simulate(p, max_events=4, **kwargs)
        assert alone.status == batch.status[b]
        stuck = np.abs(batch.phi_dot[b] + p.omega0) <= 1e-9
        inside = (batch.t >= window[0]) & (batch.t <= window[1]) & (batch.t <= batch.stop_time[b])
        if not inside.any():
            continue
        reference = np.mean(stuck[inside]) * inside.sum() / np.sum((batch.t >= window[0]) & (batch.t <= window[1]))
        phases = len(batch.events[b].torsional_stick)
        resolution = (2 * phases + 2) * 0.002 / (window[1] - window[0])
        for run in (batch, tiny):
            assert run.torsional_stick_fraction(window)[b] == pytest.approx(reference, abs=resolution)
        assert alone.torsional_stick_fraction(window) == pytest.approx(
            batch.torsional_stick_fraction(window)[b], abs=1e-12
        )
        # the kernel's own accumulated stick time agrees with the event log
        total = np.sum(np.diff(batch.events[b].torsional_stick, axis=1))
        assert batch.stick_time[b] == pytest.approx(total, abs=1e-9)


def test_runaway_step_counts_are_refused_before_running(params, model):
    huge = state_feedback(model, np.array([[0.0, 0.0, 0.0, -1e9]]))
    with pytest.raises(ValueError, match=r"max_steps.*larger max_steps"):
        simulate(params, t_end=10.0, controller=huge)
    with pytest.raises(ValueError, match="max_steps"):
        simulate(params, t_end=10.0, max_steps=100)
    with pytest.raises(ValueError, match="max_events"):
        simulate(params, t_end=1.0, max_events=-5)
    with pytest.raises(ValueError, match="event_tol"):
        simulate(params, t_end=1.0, event_tol=0.0)


def test_delay_satisfies_the_implicit_equation(fig3, params):
    # (15): phi(t) - phi(t - tau_n) + omega0 tau_n = 2 pi/n, checked on the output grid by interpolation.
    t, phi, tau = fig3.t, fig3.phi, fig3.tau_n
    k = np.arange(200, 1500, 37)
    behind = np.interp(t[k] - tau[k], t, phi)
    residual = phi[k] - behind + params.omega0 * tau[k] - 2 * math.pi / params.n
    assert np.max(np.abs(residual)) < 2e-4  # linear interpolation of phi on a 0.01 grid


def test_batch_equals_single_runs(params, model):
    variants = [params, params.replace(v0=params.v0 * 1.1), params.replace(omega0=params.omega0 * 0.9)]
    ctrl = open_loop(model)  # with the rig's speed loop
    init = fig3_initial_conditions(params, model)
    batch = simulate(variants, t_end=5.0, controller=ctrl, initial=init)
    for b, p in enumerate(variants):
        single = simulate(p, t_end=5.0, controller=ctrl, initial=init)
        assert np.max(np.abs(batch.data[b] - single.data[0])) <= 1e-12
    assert batch.phi_dot.shape == (3, batch.t.size)


def test_a_batch_with_repeated_trajectories_equals_single_runs(params, model):
    # a repeated (parameters, controller, initial condition) triple is packed once and copied: every
    # row still equals its own single run, whichever of the three repeats
    other = params.replace(v0=params.v0 * 1.1)
    speed_loop, constant = open_loop(model), open_loop(model, speed_gain=0.0)
    init = fig3_initial_conditions(params, model)
    still = InitialConditions.constant(
        u=init.u[-1], phi=init.phi[-1], u_dot0=0.0, phi_dot0=0.0, length=init.history_t[-1] - init.history_t[0]
    )
    runs = [
        (params, speed_loop, init),
        (other, speed_loop, init),
        (params, speed_loop, init),
        (params, constant, init),
        (params, speed_loop, still),
        (other, speed_loop, init),
    ]
    batch = simulate([r[0] for r in runs], t_end=5.0, controller=[r[1] for r in runs], initial=[r[2] for r in runs])
    for b, (p, ctrl, start) in enumerate(runs):
        single = simulate(p, t_end=5.0, controller=ctrl, initial=start)
        assert np.array_equal(batch.data[b], single.data[0]), b
        assert np.array_equal(batch.events[b].axial_stick, single.events.axial_stick), b
    assert not np.array_equal(batch.data[0], batch.data[3]) and not np.array_equal(batch.data[0], batch.data[4])
    assert batch.events[0].axial_stick is not batch.events[2].axial_stick


def test_one_squeeze_rule_for_single_runs(params, model):
    from stickslip_ctrl.simulate import Events

    init = fig3_initial_conditions(params, model)
    single = simulate(params, t_end=2.0, controller=open_loop(model), initial=init)
    batch = simulate([params], t_end=2.0, controller=open_loop(model), initial=init)
    n = single.t.size
    # a single run: no batch axis anywhere
    assert single.phi_dot.shape == (n,) and single.xhat.shape == (4, n)
    assert isinstance(single.status, str) and isinstance(single.events, Events)
    assert np.ndim(single.stop_time) == np.ndim(single.steps) == np.ndim(single.step_size) == 0
    assert single.final_state.shape == (10,) and np.ndim(single.stick_time) == 0
    assert isinstance(single.ok, bool) and single.success and single.message == "reached t_end"
    # a batch of one: a batch axis everywhere, the same numbers
    assert batch.phi_dot.shape == (1, n) and batch.xhat.shape == (1, 4, n)
    assert batch.status == (single.status,)
    assert np.array_equal(batch.events[0].torsional_stick, single.events.torsional_stick)
    assert batch.stop_time.shape == batch.steps.shape == batch.step_size.shape == (1,)
    assert batch.final_state.shape == (1, 10) and batch.ok.shape == (1,)
    assert np.array_equal(batch.final_state[0], single.final_state)
    assert batch.message == "every trajectory reached t_end"
    assert "single run" in repr(single) and len(repr(batch)) < 200


def test_step_convergence_before_the_first_stick(params, model):
    # RK4 with located switches: halving the step shrinks the error by about 2^4.
    init = fig3_initial_conditions(params, model)
    ctrl = OpenLoop(model.feedforward)
    h0 = 0.08 / params.sqrt_npsi
    runs = [simulate(params, t_end=3.0, controller=ctrl, initial=init, step=h0 / 2**k) for k in range(3)]
    e1 = np.max(np.abs(runs[0].phi_dot - runs[2].phi_dot))
    e2 = np.max(np.abs(runs[1].phi_dot - runs[2].phi_dot))
    assert e2 < 1e-5
    assert math.log2(e1 / e2) > 2.5


def test_state_feedback_switches_on_at_the_requested_time(params, model):
    F = np.array([[-5.0, -20.0, 3.0, -10.0]])
    ctrl = StateFeedback(F=F, feedforward=model.feedforward, twist_offset=model.twist_offset, switch_on=2.0)
    r = simulate(params, t_end=4.0, controller=ctrl, initial=fig3_initial_conditions(params, model))
    before, after = r.t < 2.0 - 1e-9, r.t > 2.0 + 1e-9
    assert np.allclose(r.torque[before], model.feedforward)
    x = np.stack([r.phi - model.twist_offset, r.phi_dot, r.theta, r.theta_dot])
    assert np.allclose(r.torque[after], model.feedforward + (F @ x)[0][after], atol=1e-12)
    assert r.events.controller_on == pytest.approx(2.0)


def test_rig_speed_loop_runs_before_the_switch_on(params, model):
    F = np.array([[-5.0, -20.0, 3.0, -10.0]])
    ctrl = state_feedback(model, F, switch_on=2.0, baseline_speed_gain=30.0)
    r = simulate(params, t_end=4.0, controller=ctrl, initial=fig3_initial_conditions(params, model))
    before, after = r.t < 2.0 - 1e-9, r.t > 2.0 + 1e-9
    assert np.allclose(r.torque[before], model.feedforward - 30.0 * r.theta_dot[before], atol=1e-12)
    x = np.stack([r.phi - model.twist_offset, r.phi_dot, r.theta, r.theta_dot])
    assert np.allclose(r.torque[after], model.feedforward + (F @ x)[0][after], atol=1e-12)
    loop = simulate(
        params, t_end=1.0, controller=open_loop(model, speed_gain=30.0), initial=fig3_initial_conditions(params, model)
    )
    assert np.allclose(loop.torque, model.feedforward - 30.0 * loop.theta_dot, atol=1e-12)
    with pytest.raises(ValueError, match="speed_gain"):
        OpenLoop(model.feedforward, speed_gain=-1.0)
    with pytest.raises(ValueError, match="baseline_speed_gain"):
        state_feedback(model, F, baseline_speed_gain=float("nan"))


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(t_end=0.0), "t_end"),
        (dict(t_end=-1.0), "t_end"),
        (dict(t_end=float("nan")), "t_end"),
        (dict(t_end=1.0, step=1.0), "step"),
        (dict(t_end=1.0, output_step=2.0), "output_step"),
    ],
)
def test_bad_arguments(params, model, kwargs, message):
    with pytest.raises(ValueError, match=message):
        simulate(
            params, controller=OpenLoop(model.feedforward), initial=fig3_initial_conditions(params, model), **kwargs
        )


def test_bad_gains_and_shapes(model):
    with pytest.raises(ValueError, match="F"):
        StateFeedback(F=[[1.0, 2.0, np.inf, 0.0]], feedforward=0.0, twist_offset=0.0)
    with pytest.raises(ValueError, match="F"):
        StateFeedback(F=np.ones((1, 3)), feedforward=0.0, twist_offset=0.0)
    with pytest.raises(ValueError, match="switch_on"):
        StateFeedback(F=np.ones((1, 4)), feedforward=0.0, twist_offset=0.0, switch_on=-1.0)


def test_history_shorter_than_the_delay_is_rejected(params, model):
    short = InitialConditions.constant(
        u=0.0, phi=model.twist_offset, u_dot0=0.0, phi_dot0=0.0, length=0.5 * params.tau_n0
    )
    with pytest.raises(ValueError, match="shorter than the delay"):
        simulate(params, t_end=1.0, controller=OpenLoop(model.feedforward), initial=short)


def test_batch_argument_lengths_must_match(params, model):
    with pytest.raises(ValueError, match="one per parameter set"):
        simulate(
            [params, params], t_end=1.0, controller=[OpenLoop(0.0)] * 3, initial=fig3_initial_conditions(params, model)
        )
    with pytest.raises(TypeError, match="DrillingParameters"):
        simulate([params, "p"], t_end=1.0)


def test_initial_conditions_validation():
    with pytest.raises(ValueError, match="history_t"):
        InitialConditions(
            history_t=[0.0, -1.0], u=[0, 0], u_dot=[0, 0], phi=[0, 0], phi_dot=[0, 0], u_dot0=0.0, phi_dot0=0.0
        )
    with pytest.raises(ValueError, match="phi must be a finite array"):
        InitialConditions(
            history_t=[-1.0, 0.0], u=[0, 0], u_dot=[0, 0], phi=[0, np.nan], phi_dot=[0, 0], u_dot0=0.0, phi_dot0=0.0
        )


def test_averaged_model_matches_method_of_steps_reference(params, model):
    # (30)-(31) with the state-dependent delay (15), smooth (no switching): our RK4 with the
    # delay solved on the Hermite history against solve_ivp(DOP853, 1e-12) by the method of steps.
    from reference_sdde import MethodOfSteps

    offset = model.twist_offset
    init = InitialConditions.constant(u=0.0, phi=offset, u_dot0=0.0, phi_dot0=-0.2, length=4 * params.tau_n0)
    ours = simulate(
        params,
        t_end=8.0,
        controller=OpenLoop(model.feedforward),
        initial=init,
        dynamics="averaged",
        step=0.2 / params.sqrt_npsi,
        output_step=0.05,
    )
    assert ours.status == "ok"
    # the bit speed stays positive, so no stick phase is involved
    assert np.min(ours.phi_dot) > -params.omega0 + 1.0
    reference = MethodOfSteps(params, model.A, model.tau_crit, lambda s: offset, 0.0, 0.0, -0.2, model.feedforward).run(
        8.0, step=0.15
    )
    ref = reference(ours.t)
    assert np.max(np.abs(ours.phi - ref[:, 0])) < 1e-6
    assert np.max(np.abs(ours.phi_dot - ref[:, 1])) < 1e-6
    assert np.max(np.abs(ours.theta_dot - ref[:, 3])) < 1e-6


def test_the_averaged_models_default_step_matches_the_method_of_steps(params, model):
    # its own default step (tau_n0/10, ten times the full model's on these parameters) against the
    # independent method-of-steps solution (solve_ivp, DOP853, 1e-12), as in the test above
    from reference_sdde import MethodOfSteps

    offset = model.twist_offset
    init = InitialConditions.constant(u=0.0, phi=offset, u_dot0=0.0, phi_dot0=-0.2, length=4 * params.tau_n0)
    ours = simulate(
        params, t_end=8.0, controller=OpenLoop(model.feedforward), initial=init, dynamics="averaged", output_step=0.05
    )
    full_default = simulate(params, t_end=0.1, controller=OpenLoop(model.feedforward), initial=init)
    assert ours.status == "ok" and ours.step_size > 5 * full_default.step_size
    reference = MethodOfSteps(params, model.A, model.tau_crit, lambda s: offset, 0.0, 0.0, -0.2, model.feedforward).run(
        8.0, step=0.15
    )(ours.t)
    assert np.max(np.abs(ours.phi - reference[:, 0])) < 1e-6
    assert np.max(np.abs(ours.phi_dot - reference[:, 1])) < 1e-6


def test_axial_model_limit_cycle_period_and_convergence(params):
    # The fast axial model (19) with a constant delay: the default parameters have etab^2 = 0.1,
    # gammab = 0.05, taub_n0 = 10, the case of Fig. 5 (period 11.95 in the paper). Reference: the
    # independent event-driven integrator of stickslip_ctrl.analysis.axial at a fine step.
    from stickslip_ctrl.analysis import axial_limit_cycle

    reference = axial_limit_cycle(0.1, 0.05, 10.0, step=0.005).period
    init = InitialConditions.constant(u=0.0, phi=0.0, u_dot0=-0.5 * params.v0, phi_dot0=0.0, length=2 * params.tau_n0)
    errors = []
    for fast_step in (0.16, 0.08, 0.04):
        run = simulate(
            params,
            t_end=60.0,
            controller=OpenLoop(0.0),
            initial=init,
            dynamics="axial",
            step=fast_step / params.sqrt_npsi,
        )
        onsets = run.events.axial_stick[:, 0]
        periods = np.diff(onsets)[-10:] * params.sqrt_npsi  # in fast time
        assert np.ptp(periods) < 1e-9  # converged onto the limit cycle
        assert periods.mean() == pytest.approx(11.95, rel=5e-3)
        errors.append(abs(periods.mean() - reference))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    print("axial period errors", errors, "observed orders", orders)
    assert errors[-1] < 1e-7
    assert orders[0] > 2.5


def test_bit_bounce_stops_one_trajectory_and_its_metrics_say_so(params, model):
    # A bit thrown upwards (u' = -600) lifts off the rock at once: that run stops with its event,
    # the other of the batch carries on, and the bounced run's final-window range is NaN, not a warning.
    import warnings

    thrown = InitialConditions.constant(
        u=0.0, phi=model.twist_offset, u_dot0=-600.0, phi_dot0=0.0, length=2 * params.tau_n0
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run = simulate([params, params], t_end=4.0, initial=[thrown, fig3_initial_conditions(params, model)])
        ranges = run.bit_speed_range()
    assert run.status == ("bit bounce", "ok")
    assert not run.success and run.message == "1 of 2 trajectories reached t_end; 1 stopped (bit bounce)"
    bounce = run.events[0].bit_bounce
    assert bounce is not None and 0.0 < bounce < 0.1
    assert np.isnan(ranges[0]) and np.isfinite(ranges[1])
    assert np.all(np.isnan(run.phi_dot[0, run.t > bounce + 0.01]))


def test_a_history_that_outgrows_its_storage_is_reproduced():
    # the bit sticks for half the run at a constant torque: the delay grows to ~33 (12,500 steps),
    # so the history outgrows its initial 4,096 samples twice; the kernel that wrote the reference
    # (tests/data/make_history_growth_reference.py, commit fe85e87) counted references on every
    # array, today's borrows views of arrays owned until the run ends
    import sys

    sys.path.insert(0, str(Path(__file__).parent / "data"))
    from make_history_growth_reference import FIELDS, run

    ref = np.load(Path(__file__).parent / "data" / "history_growth_reference.npz")
    result = run()
    assert np.nanmax(result.tau_n) / result.step_size > 3 * 4096
    np.testing.assert_array_equal(result.t, ref["t"])
    assert result.stick_time == pytest.approx(float(ref["stick_time"]), rel=0, abs=1e-12)
    for field in FIELDS:
        want = ref[field]
        np.testing.assert_allclose(
            getattr(result, field), want, rtol=0, atol=1e-12 * max(1.0, np.abs(want).max()), err_msg=field
        )


def _intervals_by_state_machine(times, codes, starts, ends, t_stop):
    """A second method for one kind's intervals: walk the log with an open/closed state."""
    rows, open_at = [], None
    for t, c in zip(times, codes, strict=True):
        if c in starts and open_at is None:
            open_at = t
        elif c in ends and open_at is not None:
            rows.append((open_at, t))
            open_at = None
    if open_at is not None:
        rows.append((open_at, t_stop))
    return np.array(rows, dtype=float).reshape(-1, 2)


def test_events_from_a_log_agree_with_a_state_machine():
    # random logs with repeated starts, ends before any start, bounces and interleaved kinds
    from stickslip_ctrl.simulate import Events
    from stickslip_ctrl.simulate import _kernel as K

    kinds = {
        "axial_stick": (K.EV_AXIAL_STICK_START, K.EV_AXIAL_STICK_END),
        "lift": (K.EV_LIFT_START, K.EV_LIFT_END),
        "torsional_stick": (K.EV_TORSIONAL_STICK_START, K.EV_TORSIONAL_STICK_END),
        "saturated": (K.EV_SATURATION_START, K.EV_SATURATION_END),
        "rate_limited": (K.EV_RATE_LIMIT_START, K.EV_RATE_LIMIT_END),
    }
    rng = np.random.default_rng(7)
    for size in [0, 1, 2, 3, *rng.integers(4, 60, size=200)]:
        codes = rng.integers(K.EV_AXIAL_STICK_START, K.EV_RATE_LIMIT_END + 1, size=size)
        times = np.sort(rng.uniform(0.0, 10.0, size=size))
        events = Events.from_log(times, codes, 12.0)
        for name, (start, end) in kinds.items():
            want = _intervals_by_state_machine(times, codes, {start}, {end, K.EV_BOUNCE}, 12.0)
            assert np.array_equal(getattr(events, name), want), (name, codes)
        bounces = times[codes == K.EV_BOUNCE]
        assert events.bit_bounce == (bounces[0] if bounces.size else None)


def test_the_delay_solve_ends_within_rounding_from_any_start():
    # (15) on a smooth history with exact slopes: whichever start (off by 1e-10 to 1e-2), the
    # returned tau leaves a residual of (15) at the solver's own tolerance (1e-14 of 2 pi/n, twice
    # for margin) on the interpolant, and the returned phi(t - tau) is the interpolant's there. A
    # Newton solve stopped a step too early would leave curvature x step^2 (1e-9 from a 1e-4 start).
    from stickslip_ctrl.integrate.hermite_numba import (
        TIME,
        hermite_value,
        left_slope_column,
        locate,
        new_history,
        right_slope_column,
        value_column,
    )
    from stickslip_ctrl.simulate import _kernel as K

    grid = np.linspace(-2.0, 0.0, 101)
    H = new_history(128, K.N_HIST)
    H[:101, TIME] = grid
    H[:101, value_column(K.H_PHI)] = 0.3 * np.sin(2 * grid) - 0.2 * grid
    H[:101, left_slope_column(K.H_PHI)] = H[:101, right_slope_column(K.H_PHI)] = 0.6 * np.cos(2 * grid) - 0.2
    omega0, target = 6.0, 2 * math.pi / 4
    rng = np.random.default_rng(3)
    for phi_now in rng.uniform(-0.5, 0.5, 20):
        cursor = np.zeros(2, dtype=np.int64)
        exact, *_ = K._solve_delay(0.0, phi_now, H, 101, cursor, 0.26, omega0, target)
        for offset in (1e-10, 1e-8, -1e-6, 1e-4, -1e-2):
            cursor[:] = 0
            tau, ok, phi_delayed, i, slope, curvature = K._solve_delay(
                0.0, phi_now, H, 101, cursor, exact * (1 + offset), omega0, target
            )
            j = locate(H, 101, -tau, 0)
            on_interpolant = hermite_value(H, j, K.H_PHI, -tau)
            assert ok
            assert abs(omega0 * tau + phi_now - on_interpolant - target) <= 2e-14 * target, (phi_now, offset)
            assert phi_delayed == pytest.approx(on_interpolant, abs=1e-14)
            assert tau == pytest.approx(exact, rel=1e-14)
