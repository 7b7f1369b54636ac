"""The side-by-side comparison: its columns recomputed from the raw trajectories, the torque range, the CLI."""

import numpy as np
import pandas as pd
import pytest

from stickslip_ctrl.jobs.cli import main
from stickslip_ctrl.jobs.compare import COLUMNS, TORQUE_RANGE_FACTOR, compare
from stickslip_ctrl.verdict import controller_abscissa, torsional_period, transient_end, verdict_window


@pytest.fixture(scope="module")
def baselines_only(params):
    return compare(params, designs={})


def test_the_table_has_every_controller_with_and_without_the_range(baselines_only):
    table = baselines_only.table
    assert list(table.columns) == list(COLUMNS)
    assert len(table) == 2 * len(baselines_only.controllers)
    assert set(table.torque_range) == {"none", f"0 <= R <= {TORQUE_RANGE_FACTOR:g} R0"}


def test_one_row_recomputed_from_its_trajectory(baselines_only, params, model):
    # SoftSpeed PI with the torque range: every column from the raw run, by other routes than compare's
    result = baselines_only
    k = int(np.flatnonzero((result.table.controller == "SoftSpeed PI") & (result.table.torque_range != "none"))[0])
    row, run, R0 = result.table.iloc[k], result.runs, params.nominal_torque
    law = result.controllers["SoftSpeed PI"]
    window = verdict_window(
        result.t_end, period=torsional_period(model), transient=transient_end(controller_abscissa(model, law).abscissa)
    )
    a, b = window.bounds
    stuck = run.events[k].torsional_stick
    stuck_time = sum(max(0.0, min(e, b) - max(s, a)) for s, e in stuck)
    inside = (run.t >= a) & (run.t <= b)
    speed = params.omega0 + run.phi_dot[k, inside]
    saturated = run.events[k].saturated
    assert row.window_start == a
    assert row.stick_fraction == pytest.approx(stuck_time / (b - a), abs=1e-12)
    assert row.eliminated == (stuck_time == 0.0 and run.status[k] == "ok")
    assert (row.bit_speed_min, row.bit_speed_max) == (speed.min(), speed.max())
    assert row.mean_bit_speed == pytest.approx(speed.mean(), rel=1e-12)
    assert row.peak_torque_over_R0 == pytest.approx(np.max(np.abs(R0 + run.torque[k])) / R0, rel=1e-12)
    assert row.rms_torque_over_R0 == pytest.approx(
        np.sqrt(np.mean((run.torque[k, inside] - law.feedforward) ** 2)) / R0, rel=1e-12
    )
    assert row.saturated_time == pytest.approx(float(np.sum(saturated[:, 1] - saturated[:, 0])), rel=1e-9)
    assert row.saturated_time > 0.0


def test_the_torque_range_holds_on_every_limited_run(baselines_only, params):
    table, run = baselines_only.table, baselines_only.runs
    R = params.nominal_torque + run.torque
    limited = (table.torque_range != "none").to_numpy()
    assert np.nanmin(R[limited]) >= -1e-9
    assert np.nanmax(R[limited]) <= TORQUE_RANGE_FACTOR * params.nominal_torque + 1e-9
    assert (table.saturated_time[~limited] == 0.0).all()


def test_compare_cli_refuses_bad_arguments(capsys):
    with pytest.raises(SystemExit):
        main(["compare", "--out", " "])
    with pytest.raises(SystemExit):
        main(["compare", "--out", "x", "--workers", "0"])
    assert "--workers" in capsys.readouterr().err


@pytest.mark.slow
def test_compare_cli_writes_its_files(tmp_path):
    assert main(["compare", "--out", str(tmp_path), "--quick", "--workers", "2"]) == 0
    for name in ("compare.csv", "compare.md", "compare.png", "maps.csv", "maps.png"):
        assert (tmp_path / name).is_file(), name
    table = pd.read_csv(tmp_path / "compare.csv")
    assert {"Theorem 1 (LMI)", "robust state feedback", "Z-Torque"} <= set(table.controller)
    maps = pd.read_csv(tmp_path / "maps.csv", index_col=0)
    assert len(maps) == len(table) // 2 and (maps.samples == 12).all()


def test_the_longest_control_period_reads_as_what_the_search_found():
    from types import SimpleNamespace

    from stickslip_ctrl.jobs.compare_output import _period

    def row(period, failed):
        return SimpleNamespace(largest_sample_period=period, sample_period_failed=failed)

    assert _period(row(0.1, 0.101), 0.956) == "0.1 (95.6 ms)"
    assert _period(row(2.0, float("inf")), None) == ">= 2"  # ends it at the longest period tried
    assert _period(row(0.0, 0.001), None) == "< 0.001"  # fails at the shortest period tried
    assert _period(row(0.0, 0.0), None) == "none"  # not even the continuous law ends it
    assert _period(row(float("nan"), float("nan")), None) == "-"  # not searched
