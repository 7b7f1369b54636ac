"""Runs and verdicts that cannot lie: divergence is a status, the verdict sees a settled bit speed,
the CLI keeps its promises, and every input error names its source."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

from stickslip_ctrl.jobs.cli import main
from stickslip_ctrl.simulate import LinearController, simulate, state_feedback
from stickslip_ctrl.simulate.core import DIVERGENCE_SPEED, DIVERGENCE_TORQUE
from stickslip_ctrl.validation import validate
from stickslip_ctrl.verdict import VERDICT_REASONS

# -- 1. divergence is a status ----------------------------------------------------------------------


def test_a_run_that_blows_up_is_diverged_not_ok(params, model):
    run = simulate(params, t_end=20.0, controller=state_feedback(model, [[1e3] * 4]))
    assert run.status == "diverged" and not run.success and "diverged" in run.message
    assert run.stop_time < 20.0
    # what was recorded before the stop is finite and within the documented bounds
    recorded = np.isfinite(run.torque)
    assert recorded.any() and np.all(np.isfinite(run.final_state))
    assert np.max(np.abs(params.nominal_torque + run.torque[recorded])) <= DIVERGENCE_TORQUE * params.nominal_torque
    assert np.max(np.abs(params.omega0 + run.phi_dot[recorded])) <= DIVERGENCE_SPEED * params.omega0


def test_validate_reports_the_paper_theorem1_gain_as_diverged(params):
    from stickslip_ctrl.synthesis import paper_gains

    result = validate(params, paper_gains()["F_theorem1"], "fig8")
    assert result.status == "diverged" and not result.stick_slip_eliminated
    assert result.verdict_reason == "diverged"
    assert result.peak_controller_torque <= DIVERGENCE_TORQUE * params.nominal_torque


def test_an_unstable_controller_is_named_when_it_diverges(params, model):
    law = LinearController(
        A=[[2.0]], B=[[0.0, 1.0, 0.0]], C=[[-5.0]], D=[[0.0, -200.0, 0.0]], feedforward=model.feedforward
    )
    run = simulate(params, t_end=60.0, controller=law)
    assert run.status == "diverged"
    assert "controller's own dynamics are unstable" in run.message and "2 > 0" in run.notes
    stable = dataclasses.replace(law, A=[[-2.0]])
    assert stable.own_instability() is None


# -- 2. a verdict that sees what a driller sees -----------------------------------------------------


@pytest.fixture(scope="module")
def example_params():
    from stickslip_ctrl.rig import example_rig

    return example_rig().params


def test_a_creeping_bit_is_a_stall_not_eliminated(example_params):
    # no stick in the window, but the bit swings between 0.15 and 10.3 and slows: a stall in the making
    short = validate(example_params, None, "fig3", baseline="constant_torque", t_end=50.0)
    assert short.torsional_stick_fraction == 0.0
    assert not short.stick_slip_eliminated and short.verdict_reason == "stall"
    assert short.mean_bit_speed < 0.9 * example_params.omega0
    stuck = validate(example_params, None, "fig3", baseline="constant_torque", t_end=150.0)
    assert stuck.torsional_stick_fraction == 1.0 and stuck.verdict_reason == "stall"


def test_a_bit_that_spins_up_is_a_run_away(example_params):
    result = validate(example_params, None, "fig3", baseline="nominal_torque", t_end=150.0)
    assert result.torsional_stick_fraction == 0.0
    assert not result.stick_slip_eliminated and result.verdict_reason == "run-away"
    assert result.mean_bit_speed > 1.1 * example_params.omega0


def test_a_settled_design_is_still_eliminated(params, lmi_design):
    result = validate(params, lmi_design, "fig8", t_end=60.0)
    assert result.stick_slip_eliminated and result.verdict_reason is None
    assert result.bit_speed_range <= 0.2 * params.omega0
    assert abs(result.mean_bit_speed - params.omega0) <= 0.1 * params.omega0


def test_the_open_loop_sticks_and_says_so(params):
    result = validate(params, None, "fig3", t_end=60.0)
    assert result.verdict_reason == "stick"


def test_sweep_and_compare_tables_carry_the_reason(params):
    from stickslip_ctrl.jobs.compare import compare
    from stickslip_ctrl.robustness import sweep

    table = sweep({"open": None}, grid={"omega0": [5.0, 6.0]}, workers=1, progress=False).table
    assert list(table.verdict_reason) == ["stick", "stick"]
    summary = sweep({"open": None}, grid={"omega0": [5.0, 6.0]}, workers=1, progress=False).robustness()
    assert summary.loc["open", "stick"] == 2 and set(VERDICT_REASONS) <= set(summary.columns)
    rows = compare(params, designs={}, t_end=60.0).table
    assert "reason" in rows.columns
    assert set(rows.loc[~rows.eliminated.astype(bool), "reason"]) <= set(VERDICT_REASONS)
    assert rows.loc[rows.eliminated.astype(bool), "reason"].isna().all()


# -- 3. the CLI's promises kept ----------------------------------------------------------------------


def test_design_without_a_rig_uses_the_default_parameters(tmp_path, params):
    from stickslip_ctrl.synthesis import StateFeedbackDesign

    assert main(["design", "--method", "lmi", "--out", str(tmp_path)]) == 0
    design = StateFeedbackDesign.from_json((tmp_path / "design.json").read_text())
    assert design.parameters == params
    assert "besselink2016()" in (tmp_path / "report.md").read_text()


@pytest.fixture(scope="module")
def rig_design_file(tmp_path_factory):
    """An LMI design for the example rig, saved by the CLI."""
    from stickslip_ctrl.rig import example_rig_path

    out = tmp_path_factory.mktemp("rig-design")
    assert main(["design", "--rig", str(example_rig_path()), "--method", "lmi", "--out", str(out)]) == 0
    return out / "design.json"


def test_sweep_gain_runs_around_the_design_own_parameters(tmp_path, rig_design_file):
    from stickslip_ctrl.rig import example_rig

    out = tmp_path / "sweep"
    argv = ["sweep", "--gain", str(rig_design_file), "--grid", "omega0=6", "--out", str(out), "--workers", "1"]
    assert main(argv) == 0
    manifest = json.loads((out / "sweep.json").read_text())
    assert manifest["nominal"] == example_rig().params.as_dict()


def test_sweep_gain_for_another_rig_is_refused_by_name(tmp_path, rig_design_file, lmi_design, capsys):
    default_design = tmp_path / "default.json"
    default_design.write_text(lmi_design.to_json())
    from stickslip_ctrl.rig import example_rig_path

    argv = ["sweep", "--gain", str(default_design), "--rig", str(example_rig_path()), "--grid", "omega0=6"]
    assert main([*argv, "--out", str(tmp_path / "x")]) == 1
    error = capsys.readouterr().err
    assert str(default_design) in error and "other parameters" in error


def test_a_field_given_twice_is_refused(tmp_path, capsys):
    argv = ["sweep", "--design", "open", "--grid", "omega0=5", "--grid", "omega0=6", "--out", str(tmp_path)]
    assert main(argv) == 1
    assert "names the field 'omega0' twice" in capsys.readouterr().err
    argv = ["sweep", "--design", "open", "--samples", "2", "--bounds", "v0=1:2", "--bounds", "v0=2:3"]
    assert main([*argv, "--out", str(tmp_path)]) == 1
    assert "names the field 'v0' twice" in capsys.readouterr().err


def test_max_steps_is_an_option_where_the_hint_names_it(tmp_path, capsys):
    argv = ["sweep", "--design", "open", "--grid", "omega0=6", "--max-steps", "100", "--workers", "1"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    assert "1 of 1 rows not simulated" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["sweep", "--design", "open", "--grid", "omega0=6", "--max-steps", "0", "--out", str(tmp_path / "b")])


@pytest.mark.parametrize(
    "edit, key",
    [
        (lambda d: d.update(alpha="fast"), "alpha"),
        (lambda d: d.update(surprise=1), "surprise"),
        (lambda d: d.update(F=[[1.0, 2.0, 3.0]]), "F"),
        (lambda d: d.pop("F"), "F"),
        (lambda d: d["certificate"].pop("S"), "certificate.S"),
    ],
)
def test_a_design_file_is_checked_by_its_schema(edit, key, tmp_path, lmi_design, capsys):
    data = json.loads(lmi_design.to_json())
    edit(data)
    path = tmp_path / "design.json"
    path.write_text(json.dumps(data))
    assert main(["sweep", "--gain", str(path), "--grid", "omega0=6", "--out", str(tmp_path / "x")]) == 1
    error = capsys.readouterr().err
    assert str(path) in error and key in error


def test_an_edited_chunk_is_computed_again(tmp_path):
    import pandas as pd

    from stickslip_ctrl.robustness import sweep

    kwargs = dict(grid={"omega0": [5.0, 6.0]}, workers=1, progress=False, out=tmp_path, chunk_size=1)
    first = sweep({"open": None}, **kwargs)
    chunk = tmp_path / "chunks" / "chunk-00000.parquet"
    frame = pd.read_parquet(chunk)
    frame.loc[0, "stick_slip_eliminated"] = True  # a valid chunk, its value edited
    frame.to_parquet(chunk, index=False)
    with pytest.warns(UserWarning, match="changed after it was written"):
        again = sweep({"open": None}, **kwargs)
    assert again.chunks_run == 1 and again.chunks_reused == 1
    assert again.table.equals(first.table)


def test_a_second_sweep_in_a_folder_is_refused_and_a_stale_lock_taken_over(tmp_path):
    from stickslip_ctrl.robustness import sweep

    kwargs = dict(grid={"omega0": [6.0]}, workers=1, progress=False, out=tmp_path)
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        import socket

        (tmp_path / "sweep.lock").write_text(json.dumps({"pid": holder.pid, "host": socket.gethostname()}))
        with pytest.raises(ValueError, match=f"in use by another sweep \\(process {holder.pid}"):
            sweep({"open": None}, **kwargs)
    finally:
        holder.kill()
        holder.wait()
    with pytest.warns(UserWarning, match="taking the folder over"):
        sweep({"open": None}, **kwargs)
    assert not (tmp_path / "sweep.lock").exists()  # released at the end


# -- 4. every input error names its source -----------------------------------------------------------


@pytest.mark.parametrize(
    "name, data, expected",
    [
        ("binary", bytes(range(256)), "not a text file"),
        ("latin1", "name = 'caf\xe9'\n".encode("latin-1"), "not UTF-8 text"),
    ],
)
def test_a_rig_file_that_is_not_utf8_text_names_the_file(name, data, expected, tmp_path):
    from stickslip_ctrl.rig import RigFileError, load_rig

    path = tmp_path / f"{name}.toml"
    path.write_bytes(data)
    with pytest.raises(RigFileError, match=expected) as info:
        load_rig(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize("encoding", ["utf-8-sig", "utf-16"])
def test_a_rig_file_with_a_byte_order_mark_reads(encoding, tmp_path):
    from stickslip_ctrl.rig import example_rig, example_rig_path, load_rig

    path = tmp_path / "rig.toml"
    path.write_bytes(example_rig_path().read_text(encoding="utf-8").encode(encoding))
    assert load_rig(path).params == example_rig().params


@pytest.mark.parametrize("value", [1e-300, 1e308])
def test_an_si_value_out_of_range_names_the_rig_key(value, tmp_path):
    from stickslip_ctrl.rig import RigFileError, example_rig_path, load_rig

    text = example_rig_path().read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if line.split("=")[0].strip() == "C"]
    assert len(lines) == 1
    path = tmp_path / "rig.toml"
    path.write_text(text.replace(lines[0], f"C = {value!r}"), encoding="utf-8")
    with pytest.raises(RigFileError) as info:
        load_rig(path)
    message = str(info.value)
    assert str(path) in message and f"C = {value:.6g} [N m/rad]" in message


@pytest.mark.parametrize("seed, error", [("a", TypeError), (-1, ValueError), (1.5, ValueError), (True, TypeError)])
def test_a_bad_seed_is_a_named_error(seed, error, params):
    from stickslip_ctrl import design_state_feedback
    from stickslip_ctrl.robustness import sweep

    with pytest.raises(error, match="seed"):
        design_state_feedback(params, "spectral", seed=seed, max_evaluations=5)
    with pytest.raises(error, match="seed"):
        sweep({"open": None}, samples=2, bounds={"omega0": (5.0, 6.0)}, seed=seed, workers=1, progress=False)


def test_too_many_samples_is_a_named_error():
    from stickslip_ctrl.robustness import parse_grid, sweep

    with pytest.raises(ValueError, match="samples must be an integer in"):
        sweep({"open": None}, samples=10**12, bounds={"omega0": (5.0, 6.0)}, workers=1, progress=False)
    with pytest.raises(ValueError, match="count of 'omega0=3:9:1000000000000'"):
        parse_grid("omega0=3:9:1000000000000")


def test_a_count_beyond_reach_names_real_min_or_the_delay():
    from stickslip_ctrl import LinearDDE, characteristic_roots
    from stickslip_ctrl.dde import SpectrumConvergenceError

    A0 = np.array([[-1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, -10, -4], [0, 0, 4, -10]])
    A1 = np.array([[3.0, 3, 3, 3], [0, -1.5, 0, 0], [0, 0, 3, -5], [0, 5, 5, 5]])
    with pytest.raises(ValueError, match="real_min = -25 is too far left"):
        characteristic_roots(LinearDDE(A0, [(A1, 1.0)]), real_min=-25)
    with pytest.raises(ValueError, match="real_min = -1e\\+06 is too far left"):
        characteristic_roots(LinearDDE(-np.eye(2), [(0.5 * np.eye(2), 1.0)]), real_min=-1e6)
    with pytest.raises(SpectrumConvergenceError, match="with the delay 1e\\+06"):
        characteristic_roots(LinearDDE(-np.eye(2), [(0.5 * np.eye(2), 1e6)]), count=2)


def test_an_absurd_blade_count_names_the_range():
    from stickslip_ctrl import DrillingParameters

    with pytest.raises(ValueError, match=r"n must be an integer in \[1, 1,000\]"):
        DrillingParameters(n=10**30, psi=1, eta=1, gamma=1, lam=1, beta=0.5, rho=1, omega0=1, v0=1)


def test_a_string_of_gain_limits_is_a_type_error(params):
    from stickslip_ctrl.synthesis import tradeoff

    with pytest.raises(TypeError, match="gain_limits must be a sequence of numbers"):
        tradeoff(params, "100")


def test_no_input_error_here_leaks_a_bare_python_error():
    # the categories above end in the package's own errors, never numpy's or Python's own
    from stickslip_ctrl.errors import StickSlipError
    from stickslip_ctrl.robustness import parse_grid

    for text in ("omega0=3:9:0", "omega0=a:b:c", "omega0"):
        with pytest.raises(StickSlipError):
            parse_grid(text)


# -- the top-drive frontier ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_frontier(params, lmi_design):
    from stickslip_ctrl.analysis import torsional_design_model
    from stickslip_ctrl.baselines import z_torque
    from stickslip_ctrl.frontier import top_drive_frontier

    laws = {"lmi": lmi_design, "Z-Torque": z_torque(torsional_design_model(params))}
    grid = {"omega0": [4.5, 6.0], "v0": [params.v0]}
    return top_drive_frontier(params, laws, capacities=(2.0, float("inf")), grid=grid, t_end=120.0, workers=1)


def test_the_frontier_counts_are_those_of_its_runs(small_frontier):
    for (start, capacity), result in small_frontier.sweeps.items():
        for law, group in result.table.groupby("design"):
            row = small_frontier.table[
                (small_frontier.table.law == law)
                & (small_frontier.table.start == start)
                & (small_frontier.table.capacity == capacity)
            ].iloc[0]
            assert row.eliminated == group.stick_slip_eliminated.mean()
            assert row.points == len(group)
            assert sum(row[reason] for reason in VERDICT_REASONS) == (~group.stick_slip_eliminated).sum()


def test_a_limited_top_drive_holds_every_run_of_the_frontier(small_frontier, params):
    capped = small_frontier.sweeps[("fig3", 2.0)].table
    assert np.all(capped.peak_torque[np.isfinite(capped.peak_torque)] <= 2.0 * params.nominal_torque + 1e-9)
    free = small_frontier.sweeps[("fig3", float("inf"))].table
    assert free[free.design == "lmi"].peak_torque.max() > 50 * params.nominal_torque  # the LMI asks for far more


def test_the_unlimited_column_is_a_sweep_without_a_top_drive(small_frontier, params, lmi_design):
    from stickslip_ctrl.analysis import torsional_design_model
    from stickslip_ctrl.baselines import z_torque
    from stickslip_ctrl.robustness import sweep

    laws = {"lmi": lmi_design, "Z-Torque": z_torque(torsional_design_model(params))}
    grid = {"omega0": [4.5, 6.0], "v0": [params.v0]}
    plain = sweep(laws, grid=grid, t_end=120.0, workers=1, progress=False).table
    ours = small_frontier.sweeps[("fig3", float("inf"))].table
    assert np.array_equal(ours.torsional_stick_fraction, plain.torsional_stick_fraction, equal_nan=True)
    assert list(ours.verdict_reason) == list(plain.verdict_reason)


def test_a_stall_names_the_torque_that_would_restart_it(params):
    # the kernel releases a stuck bit where the string torque reaches the turning bit's torque on
    # bit: the restart torque just before the first release is the string torque at it
    full = simulate(params, t_end=40.0, output_step=0.001)
    start, end = full.events.torsional_stick[0]
    cut = simulate(params, t_end=round(end - 0.002, 3), output_step=0.001)
    k = int(np.argmin(np.abs(full.t - end)))
    string_torque = params.nominal_torque + full.theta[k] - full.phi[k]
    assert cut.restart_torque() == pytest.approx(string_torque, rel=1e-3)
    assert np.isnan(full.restart_torque())  # the bit turns at t = 40
