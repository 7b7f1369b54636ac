"""A law exported for the drive: the discrete ``control.StateSpace`` at the control period.

References: the simulator's own sampled run (python-control's ``forced_response`` of the export on
the run's measurement record gives the command the simulator held; for the observer, whose delay
line reads the delayed state at whole samples, to first order in the period), ``units.state_feedback_in_si``
for the SI gains, and the bilinear integrator ``(h / 2) (z + 1) / (z - 1)`` for ``"tustin"``.
"""

import control
import numpy as np
import pytest

from stickslip_ctrl.baselines import industrial_baselines
from stickslip_ctrl.errors import ArgumentError, ArgumentTypeError
from stickslip_ctrl.simulate import ObserverFeedback, StateFeedback, TopDrive, simulate
from stickslip_ctrl.synthesis import paper_gains


@pytest.fixture(scope="module")
def z_torque(model):
    return industrial_baselines(model)["Z-Torque"].law(model)


def test_the_export_replays_the_simulator_s_sampled_law_on_its_record(params, z_torque):
    h = 0.02
    run = simulate(params, controller=z_torque, t_end=30.0, output_step=h / 2, top_drive=TopDrive(sample_period=h))
    k = np.arange(1400)
    at = 2 * k  # the samples' instants: the state is continuous there
    record = np.vstack([run.theta[at], run.theta_dot[at], run.theta[at] - run.phi[at] - z_torque.feedforward])
    exported = z_torque.discrete(h)
    assert exported.dt == h and exported.input_labels == ["top-drive angle", "top-drive speed", "string torque"]
    replay = control.forced_response(exported, T=k * h, U=record, X0=run.xhat[:1, 0]).outputs
    held = run.torque[2 * k + 1] - z_torque.feedforward  # half-way through each period
    assert np.max(np.abs(replay - held)) <= 1e-9 * np.max(np.abs(held))


def test_a_state_feedback_exports_its_gain_in_si(model):
    from stickslip_ctrl.rig import example_rig
    from stickslip_ctrl.units import state_feedback_in_si

    system = example_rig().physical
    F = paper_gains()["F_spectral"]
    law = StateFeedback(F=F, feedforward=model.feedforward, twist_offset=model.twist_offset)
    exported = law.discrete(0.01, system=system)
    assert exported.nstates == 0 and exported.dt == 0.01
    assert np.allclose(exported.D, state_feedback_in_si(F, system).si, rtol=1e-13, atol=0.0)


def test_tustin_is_the_bilinear_integrator(z_torque):
    h = 0.05
    exported = z_torque.discrete(h, method="tustin")
    c, d = float(z_torque.C[0, 0]), z_torque.D[0]
    z = 1.3 + 0.4j
    speed_column = exported(z)[0, 1]
    assert speed_column == pytest.approx(c * h / 2 * (z + 1) / (z - 1) + d[1], rel=1e-12)


def test_the_observer_s_export_with_its_delay_line_converges_at_first_order(params, model):
    # an observer (42) whose sampled loop is stable at these periods: a moderate state feedback and
    # the placed observer gain (the paper's observer-based design bears no period of a drive)
    from stickslip_ctrl.simulate.export import delay_line_length
    from stickslip_ctrl.simulate.initial import fig3_initial_conditions
    from stickslip_ctrl.synthesis import placed_observer_gain

    F = np.array([[12.55, 9.846, -12.81, -21.94]])
    law = ObserverFeedback(
        F=F,
        G=placed_observer_gain(model.system),
        observer=model.system,
        feedforward=model.feedforward,
        twist_offset=model.twist_offset,
    )
    errors = []
    for parts in (10, 20, 40):
        h = model.tau_n0 / parts
        run = simulate(
            params,
            controller=law,
            t_end=5.0,
            output_step=h / 2,
            top_drive=TopDrive(sample_period=h),
            initial=fig3_initial_conditions(params, model),
        )
        k = np.arange(int(4.5 / h))
        record = np.vstack(
            [run.theta[2 * k], run.theta_dot[2 * k], run.theta[2 * k] - run.phi[2 * k] - law.feedforward]
        )
        exported = law.discrete(h)
        line = delay_line_length(model.tau_n0, h)
        assert line == parts and exported.nstates == 4 + line  # the delayed matrix reads x_c1 alone
        assert exported.state_labels[4:6] == ["x_c1(k-1)", "x_c1(k-2)"]
        # the estimate's history is constant (the Fig. 3 start): its x_c1 fills the line
        start = np.concatenate([run.xhat[:, 0], np.repeat(run.xhat[0, 0], line)])
        replay = np.asarray(control.forced_response(exported, T=k * h, U=record, X0=start).outputs).reshape(-1)
        held = run.torque[2 * k + 1] - law.feedforward
        errors.append(np.max(np.abs(replay - held)) / np.max(np.abs(held)))
    assert errors[-1] < 5e-3
    for coarse, fine in zip(errors, errors[1:], strict=False):
        assert 1.6 < coarse / fine < 2.6  # first order in h


def test_what_cannot_be_exported_is_refused_by_name(model, z_torque):
    with pytest.raises(ArgumentError, match="method"):
        z_torque.discrete(0.01, method="euler")
    with pytest.raises(ArgumentError, match="sample_period"):
        z_torque.discrete(0.0)
    with pytest.raises(ArgumentTypeError, match="PhysicalDrillingSystem"):
        z_torque.discrete(0.01, system="rig")


def test_a_rig_design_s_json_carries_its_si_gains_and_refuses_edited_ones():
    import json

    from stickslip_ctrl.rig import example_rig
    from stickslip_ctrl.synthesis import StateFeedbackDesign, design_state_feedback
    from stickslip_ctrl.units import GAIN_UNITS, state_feedback_in_si

    rig = example_rig()
    design = design_state_feedback(rig.design_target, "lmi")
    saved = json.loads(design.to_json())
    assert np.allclose(saved["F_si"], state_feedback_in_si(design.F, rig.physical).si, rtol=1e-15, atol=0.0)
    assert saved["F_si_units"] == list(GAIN_UNITS)
    saved["F_si"][0][1] *= 1.001
    with pytest.raises(ArgumentError, match="F_si does not match"):
        StateFeedbackDesign.from_json(json.dumps(saved))


def test_a_rig_with_a_sampled_drive_writes_the_exported_law_into_design_json(tmp_path):
    import json

    from stickslip_ctrl.analysis import torsional_design_model
    from stickslip_ctrl.jobs.rig_design import design_rig
    from stickslip_ctrl.rig import example_rig_path, read_rig
    from stickslip_ctrl.simulate.export import discrete_from_record
    from stickslip_ctrl.synthesis import StateFeedbackDesign

    text = example_rig_path().read_text(encoding="utf-8")
    for key in ("sample_period = 10.0", "latency = 20.0", "torque_lag = 5.0"):
        text = text.replace(f"# {key}", key)
    rig = read_rig(text)
    result = design_rig(rig, "lmi", tmp_path, log=lambda message: None)
    saved = (tmp_path / "design.json").read_text(encoding="utf-8")
    drive = json.loads(saved)["drive"]
    assert drive["sample_period_s"] == pytest.approx(0.01, rel=1e-12) and drive["latency_s"] == pytest.approx(0.02)
    read_back = discrete_from_record(drive)
    expected = result.design.law(torsional_design_model(rig.params)).discrete(0.01, system=rig.physical)
    assert read_back.dt == pytest.approx(0.01) and np.allclose(read_back.D, expected.D, rtol=1e-12, atol=0.0)
    assert StateFeedbackDesign.from_json(saved).F.shape == (1, 4)  # the record does not stop a reading back
    # the latency beyond this drive: the loop's own margin less the drive's 20 ms and the hold's 5 ms
    # (the lag's 5 ms is a state, not a delay: it eats a little more)
    margin = json.loads(saved)["latency_margin"]
    assert 0 < margin["margin_beyond_drive_ms"] < margin["margin_ms"] - 25.0
    with pytest.raises(ArgumentError, match="no discrete law"):
        discrete_from_record({"discrete": None, "note": "a law of another kind"})
