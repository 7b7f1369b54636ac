"""A top drive that runs the law as a rig does: sampled with a zero-order hold, with latency, a
torque lag and noisy sensors.

References: the continuous run as the limit of the sampled one (a zero-order hold errs at first
order in the period), the held command read off the recorded state at the sample the latency
points to, the closed form of a first-order lag between two samples, and the statistics of white
Gaussian noise (mean, standard deviation, autocorrelation within a few standard errors).
"""

import dataclasses
import math

import numpy as np
import pytest

from stickslip_ctrl.errors import ArgumentError, ArgumentTypeError
from stickslip_ctrl.simulate import StateFeedback, TopDrive, simulate
from stickslip_ctrl.synthesis import paper_gains


@pytest.fixture(scope="module")
def law(model):
    """The paper's spectral gain without its bit-angle entry (the held command then needs no twist offset)."""
    F = np.atleast_2d(paper_gains()["F_spectral"]).copy()
    F[0, 0] = 0.0
    return StateFeedback(F=F, feedforward=model.feedforward, twist_offset=model.twist_offset)


def _command(law, run, at):
    """``R - R0`` the state feedback asks for at the recorded samples ``at``."""
    x = np.stack([run.phi[at], run.phi_dot[at], run.theta[at], run.theta_dot[at]])
    return law.feedforward + (np.atleast_2d(law.F) @ x)[0]


def test_the_zero_order_hold_converges_to_the_continuous_law_at_first_order(params, law):
    continuous = simulate(params, controller=law, t_end=40.0)
    errors = []
    for h in (0.04, 0.02, 0.01):
        run = simulate(params, controller=law, t_end=40.0, top_drive=TopDrive(sample_period=h))
        assert run.status == "ok"
        errors.append(np.max(np.abs(run.phi_dot - continuous.phi_dot)))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 1.6) & (ratios < 2.6)), (errors, ratios)


def test_the_law_reads_the_sample_its_latency_points_to(params, law):
    h, periods = 0.02, 3
    run = simulate(
        params, controller=law, t_end=20.0, output_step=h / 2, top_drive=TopDrive(sample_period=h, latency=periods * h)
    )
    k = np.arange(periods, 999)
    held = run.torque[2 * k + 1]  # half-way to the next sample
    expected = _command(law, run, 2 * (k - periods))
    assert run.status == "ok"
    assert np.max(np.abs(held - expected)) <= 1e-9 * np.max(np.abs(expected))
    first = run.torque[1 : 2 * periods : 2]  # before the latency has passed: the first sample
    assert np.allclose(first, _command(law, run, np.zeros(periods, dtype=int)), rtol=1e-12, atol=0.0)


def test_the_torque_lag_is_a_first_order_lag_between_samples(params, law):
    T, h, dt = 0.05, 0.1, 0.001
    run = simulate(params, controller=law, t_end=3.0, output_step=dt, top_drive=TopDrive(sample_period=h, torque_lag=T))
    assert run.status == "ok"
    for k in (5, 15, 25):
        j = round(k * h / dt)
        span = slice(j, j + round(h / dt))
        target = _command(law, run, np.array([j]))[0]
        closed = target + (run.torque[j] - target) * np.exp(-(run.t[span] - run.t[j]) / T)
        assert np.max(np.abs(run.torque[span] - closed)) <= 1e-6 * abs(run.torque[j] - target)


def test_the_sensor_noise_is_white_at_the_requested_level_and_each_trajectory_s_own(params, model):
    sigma, gain, h = 0.01, 5.0, 0.1
    F = np.array([[0.0, 0.0, 0.0, -gain]])
    law = StateFeedback(F=F, feedforward=model.feedforward, twist_offset=model.twist_offset)
    drive = TopDrive(sample_period=h, noise=(0.0, sigma, 0.0), noise_seed=3)
    run = simulate(params, controller=law, t_end=200.0, output_step=h / 2, top_drive=drive)
    k = np.arange(0, 1999)
    noise = -(run.torque[2 * k + 1] - law.feedforward) / gain - run.theta_dot[2 * k]  # R_ff - k (theta' + n)
    n = noise.size
    assert abs(noise.mean()) <= 4 * sigma / math.sqrt(n)
    assert abs(noise.std() - sigma) <= 4 * sigma / math.sqrt(2 * n)
    for lag in (1, 2, 5):
        assert abs(np.corrcoef(noise[:-lag], noise[lag:])[0, 1]) <= 4 / math.sqrt(n)
    other = StateFeedback(F=2 * F, feedforward=model.feedforward, twist_offset=model.twist_offset)
    batch = simulate([params, params], controller=[other, law], t_end=200.0, output_step=h / 2, top_drive=drive)
    assert np.array_equal(batch.torque[1], run.torque)  # not the batch's: the trajectory's own
    reseeded = simulate(
        params, controller=law, t_end=200.0, output_step=h / 2, top_drive=TopDrive(sample_period=h, noise=(0, sigma, 0))
    )
    assert not np.array_equal(reseeded.torque, run.torque)


def test_a_drive_without_timing_changes_nothing(params, law):
    plain = simulate(params, controller=law, t_end=30.0)
    held = simulate(params, controller=law, t_end=30.0, top_drive=TopDrive(torque_lag=0.0, noise_seed=7))
    assert np.array_equal(plain.data, held.data, equal_nan=True)


def test_bad_timing_is_named(params):
    with pytest.raises(ArgumentError, match="sample_period"):
        TopDrive(sample_period=0.0)
    with pytest.raises(ArgumentError, match="give a sample_period"):
        TopDrive(latency=0.02)
    with pytest.raises(ArgumentError, match="give a sample_period"):
        TopDrive(noise=(0.0, 0.01, 0.0))
    with pytest.raises(ArgumentError, match="whole number of control periods"):
        TopDrive(sample_period=0.01, latency=0.025)
    with pytest.raises(ArgumentError, match="whole number of control periods"):
        TopDrive(sample_period=0.01, latency=1.01)
    with pytest.raises(ArgumentError, match="torque_lag"):
        TopDrive(torque_lag=-1.0)
    with pytest.raises(ArgumentTypeError, match="noise"):
        TopDrive(sample_period=0.01, noise=(0.1, 0.2))
    with pytest.raises(ArgumentError, match=r"noise\[1\] \(speed\)"):
        TopDrive(sample_period=0.01, noise=(0.1, -0.2, 0.0))
    with pytest.raises(ArgumentError, match="noise_seed"):
        TopDrive(sample_period=0.01, noise_seed=-1)
    assert TopDrive(sample_period=0.01, latency=0.02).latency_samples == 2


def test_a_drive_in_si_units_is_scaled_by_the_rig_s_time_scale():
    from stickslip_ctrl.rig import example_rig

    system = example_rig().physical
    drive = TopDrive.from_si(system, sample_period=0.01, latency=0.02, torque_lag=0.005, noise=(1e-3, 1.0, 0.5))
    t_star = system.time_scale
    assert drive.sample_period == pytest.approx(0.01 / t_star, rel=1e-15)
    assert drive.latency_samples == 2 and drive.torque_lag == pytest.approx(0.005 / t_star, rel=1e-15)
    angle, speed, torque = drive.noise
    assert angle == 1e-3
    assert speed == pytest.approx(2 * math.pi / 60 * t_star, rel=1e-15)  # 1 rpm in rad/s, times t*
    assert torque == pytest.approx(500.0 / system.C, rel=1e-15)  # 0.5 kN m over the torque scale


def test_the_drive_loop_without_a_drive_is_the_law_s_own_loop(model, law):
    from stickslip_ctrl.baselines import industrial_baselines
    from stickslip_ctrl.drive_loop import drive_loop
    from stickslip_ctrl.simulate import ObserverFeedback
    from stickslip_ctrl.verdict import controller_abscissa, neutral_free_abscissa

    F, G = paper_gains()["F_spectral"], paper_gains()["G_spectral"]
    observer = ObserverFeedback(
        F=F, G=G, observer=model.system, feedforward=model.feedforward, twist_offset=model.twist_offset
    )
    for each in (law, observer, industrial_baselines(model)["Z-Torque"].law(model)):
        own = controller_abscissa(model, each)
        assert neutral_free_abscissa(drive_loop(model, each)).abscissa == pytest.approx(own.abscissa, abs=1e-7)


def test_the_drive_loop_is_the_delay_plant_closed_by_the_lagged_law(model, law):
    """Independently: the design model as a DelayPlant measuring its state ``latency + h / 2`` late,
    closed by the lag ``r' = (F x - r) / T`` written as a DynamicController."""
    from stickslip_ctrl.dde import DelayPlant, DynamicController, spectral_abscissa
    from stickslip_ctrl.drive_loop import drive_loop

    h, periods, T = 0.01, 2, 0.02
    system = model.system
    plant = DelayPlant(system.A0, system.B, np.eye(4), delays=system.delays, output_delay=periods * h + h / 2)
    F = np.atleast_2d(law.F)
    lag = DynamicController([[-1.0 / T]], F / T, [[1.0]], np.zeros((1, 4)))
    drive = TopDrive(sample_period=h, latency=periods * h, torque_lag=T)
    assert spectral_abscissa(drive_loop(model, law, drive)) == pytest.approx(
        spectral_abscissa(plant.closed_loop(lag)), abs=1e-9
    )


def test_the_latency_margin_is_the_delay_margin_and_the_simulation_s_limit(params, model):
    """The margin of a state feedback against the exact delay margin of ``dde.bridge``, and the
    averaged model (30)-(31) near its equilibrium, sampled: at 95 % of the margin its oscillation
    decays at the delayed loop's abscissa, at 105 % it does not decay."""
    from stickslip_ctrl.dde.bridge import stability_margins
    from stickslip_ctrl.drive_loop import drive_loop, latency_margin
    from stickslip_ctrl.simulate.initial import nominal_initial_conditions
    from stickslip_ctrl.verdict import neutral_free_abscissa

    F = paper_gains()["F_spectral"]
    law = StateFeedback(F=F, feedforward=model.feedforward, twist_offset=model.twist_offset)
    assert latency_margin(model, law, tol=1e-9).margin == pytest.approx(
        stability_margins(model.system, F).delay_margin, rel=1e-6
    )
    h = 0.002
    margin = latency_margin(model, law, TopDrive(sample_period=h)).margin  # beyond the hold's h / 2
    kicked = dataclasses.replace(nominal_initial_conditions(params, model), phi_dot0=-0.01)
    rates = []
    for fraction in (0.95, 1.05):
        drive = TopDrive(sample_period=h, latency=round(fraction * margin / h) * h)
        run = simulate(params, controller=law, initial=kicked, dynamics="averaged", t_end=60.0, top_drive=drive)
        speed = np.abs(run.phi_dot)
        rate = math.inf  # a run that stopped: the oscillation grew until the bit stalled
        if run.status == "ok":
            early, late = (speed[(run.t > a) & (run.t < a + 10)].max() for a in (10.0, 50.0))
            rate = np.log(late / early) / 40.0
        rates.append((rate, neutral_free_abscissa(drive_loop(model, law, drive)).abscissa))
    (decay, predicted), (growth, _) = rates
    assert predicted < 0 and decay == pytest.approx(predicted, rel=0.05)
    assert growth > 0


def test_a_rig_file_gives_its_drive_s_timing_in_ms():
    from stickslip_ctrl.rig import RigFileError, example_rig_path, read_rig

    text = example_rig_path().read_text(encoding="utf-8")
    for key in ("sample_period = 10.0", "latency = 20.0", "torque_lag = 5.0", "noise = [1e-3", "encoder_counts = 6000"):
        assert f"# {key}" in text
        text = text.replace(f"# {key}", key)
    rig = read_rig(text)
    expected = TopDrive.from_si(
        rig.physical, sample_period=0.01, latency=0.02, torque_lag=0.005, noise=(1e-3, 0.5, 0.5)
    )
    drive = rig.top_drive
    assert (drive.sample_period, drive.latency, drive.torque_lag, drive.noise) == (
        expected.sample_period,
        expected.latency,
        expected.torque_lag,
        expected.noise,
    )
    assert drive.torque_range is not None and "10 ms period" in drive.name
    assert drive.encoder_resolution == pytest.approx(2 * math.pi / 6000)
    with pytest.raises(RigFileError, match="encoder_counts"):
        read_rig(text.replace("encoder_counts = 6000", "encoder_counts = 0.5"))
    with pytest.raises(RigFileError, match="latency = 25 ms must be a whole number of control periods of 10 ms"):
        read_rig(text.replace("latency = 20.0", "latency = 25.0"))
    with pytest.raises(RigFileError, match=r"noise must be \[angle rad, speed rpm, torque kN m\]"):
        read_rig(text.replace("noise = [1e-3, 0.5, 0.5]", "noise = 0.5"))


def test_the_abscissa_gradient_through_an_input_delay_is_the_central_difference(model):
    from stickslip_ctrl.dde import spectral_abscissa, state_feedback_abscissa
    from stickslip_ctrl.dde.spectrum import delayed_state_feedback

    F = np.atleast_2d(paper_gains()["F_spectral"]) * 0.8
    h = 0.03
    result = state_feedback_abscissa(model.system, F, input_delay=h)
    assert result.abscissa == pytest.approx(spectral_abscissa(delayed_state_feedback(model.system, F, h)), abs=1e-12)
    for j in range(4):
        step = np.zeros_like(F)
        step[0, j] = 1e-6 * max(1.0, abs(F[0, j]))
        up = state_feedback_abscissa(model.system, F + step, input_delay=h).abscissa
        down = state_feedback_abscissa(model.system, F - step, input_delay=h).abscissa
        assert result.gradient[0, j] == pytest.approx((up - down) / (2 * step[0, j]), rel=1e-4, abs=1e-9)


def test_a_design_that_knows_its_latency_beats_one_that_does_not_there(params, model, output_design):
    from stickslip_ctrl import design_state_feedback
    from stickslip_ctrl.dde import spectral_abscissa
    from stickslip_ctrl.dde.spectrum import delayed_state_feedback
    from stickslip_ctrl.synthesis import StateFeedbackDesign

    latency = 0.08  # beyond the latency-blind design's margin of about 0.074
    aware = design_state_feedback(params, "spectral", latency=latency)
    blind = output_design.state_feedback
    assert aware.latency == latency and StateFeedbackDesign.from_json(aware.to_json()).latency == latency
    assert aware.alpha == pytest.approx(spectral_abscissa(delayed_state_feedback(model.system, aware.F, latency)))
    assert aware.alpha < 0 < spectral_abscissa(delayed_state_feedback(model.system, blind.F, latency))
    with pytest.raises(ValueError, match="latency"):
        design_state_feedback(params, "spectral", latency=-0.01)


def test_a_robust_design_that_knows_its_latency(params):
    """``uncertainty=`` with ``latency=``: every scenario's loop has the feedback that much late; the
    nominal ``alpha`` is that of the delayed loop written out by hand (the one-mode loop plus the
    term ``B F x(t - h)``), and the worst case that of the check grid's delayed loops."""
    from stickslip_ctrl import design_state_feedback
    from stickslip_ctrl.analysis import torsional_design_model
    from stickslip_ctrl.dde import LinearDDE, spectral_abscissa

    latency = 0.08

    def by_hand(p, F):
        sys = torsional_design_model(p).system
        return LinearDDE(sys.A0, [*sys.delays, (sys.B @ F, latency)])

    box = {"omega0": (5.0, 7.0)}
    design = design_state_feedback(
        params, "spectral", uncertainty=box, latency=latency, max_evaluations=200, check_points=2
    )
    assert design.latency == latency
    assert design.alpha == pytest.approx(spectral_abscissa(by_hand(params, design.F)), rel=1e-9)
    worst = max(spectral_abscissa(by_hand(dataclasses.replace(params, omega0=w), design.F)) for w in (5.0, 7.0))
    assert design.robustness.check_worst_abscissa == pytest.approx(worst, rel=1e-9)


def test_the_latency_frontier_follows_the_latency_margin(params, model):
    """At the nominal point, from the Fig. 3 state, the paper's spectral gain ends stick-slip under
    latencies within its margin (about 71 ms on the example rig, less the hold's 5 ms) and not
    beyond it."""
    from stickslip_ctrl.drive_loop import latency_margin
    from stickslip_ctrl.latency_frontier import LATENCY_RATE_HZ, latency_frontier
    from stickslip_ctrl.rig import example_rig

    t_star = example_rig().physical.time_scale
    law = StateFeedback(F=paper_gains()["F_spectral"], feedforward=model.feedforward, twist_offset=model.twist_offset)
    limit_ms = 1e3 * t_star * latency_margin(model, law).margin - 500.0 / LATENCY_RATE_HZ
    latencies = (0.0, 10.0 * math.floor(limit_ms / 10.0), 10.0 * math.ceil(limit_ms / 10.0) + 10.0)
    frontier = latency_frontier(
        params,
        {"spectral": law},
        time_scale=t_star,
        latencies_ms=latencies,
        rates_hz=(),
        grid={"omega0": [params.omega0], "v0": [params.v0]},
        workers=1,
    )
    table = frontier.table
    assert list(table.latency_ms) == list(latencies) and (table.points == 1).all()
    assert list(table.eliminated) == [1.0, 1.0, 0.0]
    assert "| spectral | 100% | 100% | 0% |" in frontier.markdown()
    with pytest.raises(ArgumentError, match="whole number of control periods"):
        latency_frontier(params, {"spectral": law}, time_scale=t_star, latencies_ms=(15.0,), rates_hz=())


def test_the_longest_control_period_is_bracketed_by_its_own_runs(params):
    from stickslip_ctrl.latency_frontier import largest_sample_period
    from stickslip_ctrl.simulate import as_scenario
    from stickslip_ctrl.validation import validate

    gain = paper_gains()["F_spectral"]
    limit = largest_sample_period(params, gain, scenario="fig8", rel_tol=0.05)
    assert 0 < limit.period < limit.failed_period <= limit.period * 1.05
    # the bracket re-run by hand: a zero-order-hold drive at each end, no latency
    for period, ends in ((limit.period, True), (limit.failed_period, False)):
        scenario = as_scenario("fig8").with_top_drive(TopDrive(sample_period=period))
        assert validate(params, gain, scenario).stick_slip_eliminated is ends
    # the linear loop's estimate (its mean hold delay h / 2 at the latency margin) is of the same order
    assert 0.5 < limit.linear_estimate / limit.period < 2.0
    with pytest.raises(ArgumentError, match="rel_tol"):
        largest_sample_period(params, gain, rel_tol=1.5)
    with pytest.raises(ArgumentError, match="min_period"):
        largest_sample_period(params, gain, min_period=5.0)


def test_the_encoder_reads_the_absolute_angle_in_whole_steps(params, model):
    step, gain, h = 0.05, 5.0, 0.1
    law = StateFeedback(F=np.array([[0.0, 0.0, -gain, 0.0]]), feedforward=model.feedforward, twist_offset=0.0)
    drive = TopDrive(sample_period=h, encoder_resolution=step)
    run = simulate(params, controller=law, t_end=20.0, output_step=h / 2, top_drive=drive)
    k = np.arange(1, 199)
    read = -(run.torque[2 * k + 1] - law.feedforward) / gain  # the held command's angle, sample k
    absolute = params.omega0 * k * h + read
    assert np.max(np.abs(absolute / step - np.round(absolute / step))) < 1e-6  # whole steps
    assert np.max(np.abs(read - run.theta[2 * k])) <= step / 2 + 1e-9  # the nearest one
    assert np.any(np.abs(read - run.theta[2 * k]) > step / 10)  # and it did round
    exact = simulate(params, controller=law, t_end=20.0, output_step=h / 2, top_drive=TopDrive(sample_period=h))
    assert not np.array_equal(exact.torque, run.torque)
    with pytest.raises(ArgumentError, match="encoder act at the drive's samples"):
        TopDrive(encoder_resolution=step)
    with pytest.raises(ArgumentError, match="encoder_resolution"):
        TopDrive(sample_period=h, encoder_resolution=-1.0)


def test_an_encoder_in_counts_per_revolution():
    from stickslip_ctrl.rig import example_rig

    drive = TopDrive.from_si(example_rig().physical, sample_period=0.01, encoder_counts=6000)
    assert drive.encoder_resolution == pytest.approx(2 * math.pi / 6000)
    with pytest.raises(ArgumentError, match="encoder_counts"):
        TopDrive.from_si(example_rig().physical, sample_period=0.01, encoder_counts=0)
