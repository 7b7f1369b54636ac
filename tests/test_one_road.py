"""One road from a design to a run: a law, a scenario and a design method defined only here reach
simulate, validate, compare, sweep, the linear verdict and the CLI with no change to the package."""

from dataclasses import dataclass

import numpy as np
import pytest

from stickslip_ctrl.dde import characteristic_roots
from stickslip_ctrl.simulate import (
    InitialConditions,
    LinearController,
    MeasurementLaw,
    Scenario,
    TopDrive,
    TorqueLaw,
    simulate,
    state_feedback,
    with_torque_range,
)
from stickslip_ctrl.verdict import controller_abscissa

TORQUE_GAIN = 0.5


@dataclass(frozen=True)
class TorqueProportional(MeasurementLaw):
    """``R_fb = -k T``: a proportional law on the measured string torque, known to no package module."""

    gain: float
    feedforward: float
    torque_range: tuple | None = None
    torque_rate_limit: float | None = None
    switch_on: float = 0.0
    baseline_speed_gain: float = 0.0

    def as_linear(self):
        return LinearController(
            A=np.zeros((0, 0)),
            B=None,
            C=None,
            D=[[0.0, 0.0, -self.gain]],
            feedforward=self.feedforward,
            switch_on=self.switch_on,
            baseline_speed_gain=self.baseline_speed_gain,
            torque_range=self.torque_range,
            torque_rate_limit=self.torque_rate_limit,
        )


def _custom_start(params, model):
    """A start of this file's own: the averaged twist with the bit slowed to half speed, the top drive at rest."""
    return InitialConditions.constant(
        u=0.0, phi=model.twist_offset, u_dot0=0.0, phi_dot0=-0.5 * params.omega0, length=4.0 * params.tau_n0
    )


def test_a_law_written_against_the_protocol_is_a_torque_law(model):
    law = TorqueProportional(TORQUE_GAIN, model.feedforward)
    assert isinstance(law, TorqueLaw)
    with pytest.raises(TypeError):  # the protocol's one obligation left undone
        type("Incomplete", (MeasurementLaw,), {})()


def test_a_custom_law_runs_in_the_simulator_as_its_linear_form(params, model):
    law = TorqueProportional(TORQUE_GAIN, model.feedforward)
    mine = simulate(params, t_end=30.0, controller=law)
    direct = simulate(params, t_end=30.0, controller=law.as_linear())
    assert mine.success
    assert np.array_equal(mine.data, direct.data, equal_nan=True)
    # the law acts: R - R0 - R_ff = -k (theta - phi - R_ff) on the recorded trajectory
    twist = mine.theta - mine.phi
    assert np.allclose(mine.torque - model.feedforward, -TORQUE_GAIN * (twist - model.feedforward), atol=1e-9)


def test_a_custom_law_has_its_linear_verdict(model):
    # -k (theta - phi) is the static gain F = [k, 0, -k, 0] on the design state; the loop keeps the
    # neutral rotation mode (F [1, 0, 1, 0] = 0), which the verdict leaves out
    law = TorqueProportional(TORQUE_GAIN, model.feedforward)
    verdict = controller_abscissa(model, law)
    by_hand = model.system.with_state_feedback([[TORQUE_GAIN, 0.0, -TORQUE_GAIN, 0.0]])
    roots = characteristic_roots(by_hand, count=4).roots
    away_from_zero = roots[np.abs(roots) > 1e-8]
    assert verdict.neutral_rotation
    assert verdict.abscissa == pytest.approx(away_from_zero.real.max(), abs=1e-9)


def test_a_custom_law_runs_through_validate_compare_and_sweep(params, model):
    from stickslip_ctrl.jobs.compare import compare
    from stickslip_ctrl.robustness import sweep
    from stickslip_ctrl.validation import validate

    law = TorqueProportional(TORQUE_GAIN, model.feedforward)
    verdict = controller_abscissa(model, law).abscissa
    checked = validate(params, law, "fig8", t_end=80.0)
    assert checked.loop_abscissa == verdict
    assert np.array_equal(checked.simulation.data, simulate(params, t_end=80.0, controller=law).data, equal_nan=True)
    table = compare(params, designs={"mine": law}, t_end=80.0).table
    rows = table[table.controller == "mine"]
    assert len(rows) == 2 and (rows.linear_abscissa == verdict).all()
    unlimited = rows[rows.torque_range == "none"].iloc[0]
    assert unlimited.stick_fraction == pytest.approx(checked.torsional_stick_fraction, abs=0.02)
    result = sweep({"mine": law}, grid={"omega0": [6.0]}, t_end=80.0, workers=1, progress=False)
    row = result.table.iloc[0]
    assert row.linear_abscissa == pytest.approx(verdict, abs=1e-12)
    assert row.status == "ok"


def test_a_custom_scenario_runs_through_validate_compare_and_sweep(params, model, lmi_design):
    from stickslip_ctrl.jobs.compare import compare
    from stickslip_ctrl.robustness import sweep
    from stickslip_ctrl.validation import validate

    capacity = 3.0 * params.nominal_torque
    scenario = Scenario(
        "half speed, late", initial=_custom_start, switch_on=5.0, t_end=60.0, top_drive=TopDrive((0.0, capacity))
    )
    checked = validate(params, lmi_design, scenario)
    law = state_feedback(model, lmi_design.F, switch_on=5.0)
    by_hand = simulate(
        params, t_end=60.0, controller=with_torque_range(law, (0.0, capacity)), initial=_custom_start(params, model)
    )
    assert checked.scenario == "half speed, late" and checked.t_end == 60.0
    assert np.array_equal(checked.simulation.data, by_hand.data, equal_nan=True)
    applied = params.nominal_torque + checked.simulation.torque
    assert np.nanmin(applied) >= -1e-12 and np.nanmax(applied) <= capacity + 1e-9
    assert checked.simulation.saturated_time > 0.0  # the LMI gain asks for far more than 3 R0
    table = compare(params, designs={"lmi": lmi_design}, scenario=scenario).table
    row = table[(table.controller == "lmi") & (table.torque_range == "none")].iloc[0]
    assert row.peak_torque_over_R0 <= 3.0 + 1e-9  # the scenario's top drive holds the "unlimited" column too
    result = sweep({"lmi": lmi_design}, grid={"omega0": [params.omega0]}, scenario=scenario, workers=1, progress=False)
    assert result.table.iloc[0].torsional_stick_fraction == pytest.approx(
        checked.simulation.torsional_stick_fraction(result.window), abs=1e-12
    )


def test_a_top_drive_holds_any_law_with_the_law_own_range(params, model, lmi_design):
    law = with_torque_range(lmi_design.law(model), (0.5 * params.nominal_torque, 10.0 * params.nominal_torque))
    drive = TopDrive((0.0, 2.0 * params.nominal_torque), rate_limit=50.0)
    held = law.with_top_drive(drive)
    assert held.torque_range == (0.5 * params.nominal_torque, 2.0 * params.nominal_torque)
    assert held.torque_rate_limit == 50.0
    unheld = lmi_design.law(model)
    assert unheld.with_top_drive(TopDrive()) is unheld
    run = simulate(params, t_end=20.0, controller=law, top_drive=drive)
    direct = simulate(params, t_end=20.0, controller=held)
    assert np.array_equal(run.data, direct.data, equal_nan=True)
    with pytest.raises(ValueError, match="do not overlap"):
        law.with_top_drive(TopDrive((20.0 * params.nominal_torque, 30.0 * params.nominal_torque)))
    with pytest.raises(TypeError, match="top_drive"):
        simulate(params, t_end=1.0, top_drive=(0.0, 1.0))


def test_a_top_drive_in_si_units_scales_by_the_rig(params):
    from stickslip_ctrl.rig import example_rig

    rig = example_rig()
    system = rig.physical
    drive = TopDrive.from_si(system, torque_range=(0.0, 40e3), rate_limit=100e3)
    # in units of the nominal torque on bit, scaled and SI agree
    assert drive.torque_range[1] / rig.params.nominal_torque == pytest.approx(40e3 / system.nominal_torque, rel=1e-9)
    # |dR/dt| in N m/s: scaled torque C, scaled time sqrt(I1/C)
    assert drive.rate_limit * system.C / system.time_scale == pytest.approx(100e3, rel=1e-12)
    with pytest.raises(ValueError, match="N m"):
        TopDrive.from_si(system, torque_range=(10.0, 0.0))


def test_a_registered_design_method_is_offered_by_the_cli(lmi_design):
    from stickslip_ctrl.jobs.cli import _parser
    from stickslip_ctrl.synthesis import design_methods, register_design_method, unregister_design_method

    register_design_method("test-fixed-gain", lambda target: lmi_design, description="a gain fixed by a test")
    try:
        parser = _parser()
        args = parser.parse_args(["design", "--method", "test-fixed-gain", "--out", "x"])
        assert args.method == "test-fixed-gain"
        args = parser.parse_args(["sweep", "--design", "test-fixed-gain", "--grid", "omega0=6", "--out", "x"])
        assert args.design == ["test-fixed-gain"]
        assert design_methods()["test-fixed-gain"].build(None) is lmi_design
        with pytest.raises(ValueError, match="registered already"):
            register_design_method("test-fixed-gain", lambda target: None, description="again")
    finally:
        unregister_design_method("test-fixed-gain")
    with pytest.raises(SystemExit):
        _parser().parse_args(["design", "--method", "test-fixed-gain", "--out", "x"])
