"""A design for a given top drive: the candidate kept is the one its own runs rank first, and its
law stays within the top drive."""

import numpy as np
import pytest

from stickslip_ctrl.simulate import TopDrive


@pytest.fixture(scope="module")
def top_drive_design(params):
    from stickslip_ctrl.top_drive_design import design_for_top_drive

    drive = TopDrive.with_capacity(params, 5.0, rate_limit=300.0)
    return design_for_top_drive(params, drive, gain_limits=(30.0, 100.0), points=2, t_end=120.0, workers=1)


def test_the_kept_candidate_ends_stick_slip_most_often(top_drive_design):
    table = top_drive_design.candidates
    assert list(table.gain_limit) == [30.0, 100.0] and list(table.note) == ["", ""]
    assert top_drive_design.eliminated == table.eliminated.max()
    assert np.linalg.norm(top_drive_design.design.F) <= top_drive_design.gain_limit * (1 + 1e-9)


def test_a_candidate_counts_are_its_runs(top_drive_design, params):
    from stickslip_ctrl.robustness import benchmark_box, sweep
    from stickslip_ctrl.simulate import Scenario

    box = benchmark_box(params)
    grid = {name: np.linspace(low, high, 2) for name, (low, high) in box.items()}
    scenario = Scenario("check", top_drive=top_drive_design.top_drive)
    table = sweep(
        {"kept": top_drive_design.design}, grid=grid, t_end=120.0, scenario=scenario, workers=1, progress=False
    ).table
    assert table.stick_slip_eliminated.mean() == top_drive_design.eliminated
    held = table.peak_torque[np.isfinite(table.peak_torque)]
    assert np.all(held <= 5.0 * params.nominal_torque + 1e-9)


def test_the_kept_design_runs_as_a_law(top_drive_design, model):
    law = top_drive_design.law(model)
    assert np.array_equal(law.F, top_drive_design.design.F)


def test_bad_arguments_are_named(params):
    from stickslip_ctrl.top_drive_design import design_for_top_drive

    with pytest.raises(TypeError, match="top_drive"):
        design_for_top_drive(params, (0.0, 5.0))
    with pytest.raises(ValueError, match="gain_limits"):
        design_for_top_drive(params, TopDrive.with_capacity(params, 5.0), gain_limits=[-1.0])
    with pytest.raises(ValueError, match="points"):
        design_for_top_drive(params, TopDrive.with_capacity(params, 5.0), points=1)
    with pytest.raises(ValueError, match="schedule"):
        design_for_top_drive(params, TopDrive.with_capacity(params, 5.0), schedule=1)


def test_a_bound_on_the_bit_torque_gain_keeps_only_candidates_within_it(top_drive_design, params):
    from stickslip_ctrl.top_drive_design import design_for_top_drive

    table = top_drive_design.candidates
    gains = list(table.bit_torque_gain)
    assert all(g >= 1.0 for g in gains)  # the static balance passes a bit torque on whole
    assert top_drive_design.gains.bit_torque == pytest.approx(
        gains[list(table.gain_limit).index(top_drive_design.gain_limit)], rel=1e-12
    )
    drive, options = top_drive_design.top_drive, {"gain_limits": (30.0, 100.0), "points": 2, "t_end": 120.0}
    lowest = min(gains)
    kept = design_for_top_drive(params, drive, max_bit_torque_gain=lowest * (1 + 1e-9), workers=1, **options)
    assert kept.gains.bit_torque == pytest.approx(lowest, rel=1e-12)
    skipped = kept.candidates[kept.candidates.bit_torque_gain > lowest * (1 + 1e-9)]
    assert skipped.eliminated.isna().all() and (skipped.note == "bit-torque gain above max_bit_torque_gain").all()
    one = {**options, "gain_limits": (30.0,)}
    with pytest.raises(ValueError, match=r"within max_bit_torque_gain=1: theirs are"):
        design_for_top_drive(params, drive, max_bit_torque_gain=1.0, workers=1, **one)
    with pytest.raises(ValueError, match=">= 1"):
        design_for_top_drive(params, drive, max_bit_torque_gain=0.5, workers=1, **options)


def test_a_design_for_a_sampled_late_drive_knows_the_drive_s_delay(params):
    """By default the candidates' feedback acts as late as the drive's: its latency plus half its
    control period; each candidate's alpha is then the abscissa of that delayed loop, written out by
    hand (the one-mode loop plus the term ``B F x(t - h)``), and ``latency=`` overrides it."""
    from stickslip_ctrl.analysis import torsional_design_model
    from stickslip_ctrl.dde import LinearDDE, spectral_abscissa
    from stickslip_ctrl.top_drive_design import design_for_top_drive

    drive = TopDrive(torque_range=(0.0, 5.0 * params.nominal_torque), sample_period=0.01, latency=0.02)
    kept = design_for_top_drive(params, drive, gain_limits=(100.0,), points=2, t_end=120.0, workers=1)
    assert kept.latency == pytest.approx(0.025)
    sys = torsional_design_model(params).system
    late = LinearDDE(sys.A0, [*sys.delays, (sys.B @ kept.design.F, 0.025)])
    assert kept.candidates.alpha.iloc[0] == pytest.approx(spectral_abscissa(late), rel=1e-9)
    assert kept.design.latency == pytest.approx(0.025)
    with pytest.raises(ValueError, match="latency"):
        design_for_top_drive(params, drive, gain_limits=(100.0,), points=2, latency=-1.0)
