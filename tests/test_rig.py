"""Rig files, SI gains and metrics, and the rig workflow of the CLI (issue: your own rig in SI units)."""

import json
import math
import re

import numpy as np
import pytest

from stickslip_ctrl import besselink2016, design_output_feedback, design_state_feedback
from stickslip_ctrl.analysis import torsional_design_model
from stickslip_ctrl.errors import ArgumentError
from stickslip_ctrl.jobs.cli import main
from stickslip_ctrl.rig import RigFileError, example_rig, example_rig_path, load_rig, read_rig
from stickslip_ctrl.synthesis import OutputFeedbackDesign, StateFeedbackDesign
from stickslip_ctrl.units import observer_gain_in_si, state_feedback_in_si, state_from_si, state_to_si


@pytest.fixture(scope="module")
def rig():
    return example_rig()


@pytest.fixture(scope="module")
def lmi(rig):
    return design_state_feedback(rig.physical, "lmi")


def _example_table() -> str:
    text = example_rig_path().read_text()
    return text[text.index("[physical]") :]


# --- the example rig ------------------------------------------------------------------------------


def test_the_example_rig_follows_from_its_handbook_data(rig):
    # the file derives M, K, C and I1 from pipe and collar dimensions; recompute them here from
    # steel's handbook values (E = 206 GPa, G = 79.3 GPa, 7850 kg/m^3) and the stated geometry
    E, G, density = 206e9, 79.3e9, 7850.0
    pipe_area, pipe_polar = math.pi / 4 * (0.127**2 - 0.1086**2), math.pi / 32 * (0.127**4 - 0.1086**4)
    collar_area, collar_polar = (math.pi / 4 * (0.2032**2 - 0.0714**2), math.pi / 32 * (0.2032**4 - 0.0714**4))
    string, collars = 3000.0, 150.0
    s = rig.physical
    assert s.C == pytest.approx(G * pipe_polar / string, rel=5e-3)
    assert s.K == pytest.approx(E * pipe_area / string, rel=5e-3)
    assert s.M == pytest.approx(density * (collar_area * collars + pipe_area * string / 3), rel=5e-3)
    assert s.I1 == pytest.approx(density * (collar_polar * collars + pipe_polar * string / 3), rel=5e-3)
    assert s.Omega0 * 60 / (2 * math.pi) == pytest.approx(60.0, rel=1e-3)
    assert s.V0 * 3600 == pytest.approx(11.0, rel=1e-3)


def test_the_example_rigs_design_model_is_the_defaults(rig):
    # the file's claim: c, rho and tau_n0 within a fraction of a per cent of besselink2016()
    ours, default = torsional_design_model(rig.params), torsional_design_model(besselink2016())
    assert ours.c == pytest.approx(default.c, rel=5e-3)
    assert rig.params.rho == default.params.rho
    assert rig.params.tau_n0 == pytest.approx(besselink2016().tau_n0, rel=2e-3)


# --- reading rig files ----------------------------------------------------------------------------


def test_a_scaled_rig_file_is_read_as_parameters():
    p = besselink2016()
    text = "name = 'paper'\n[scaled]\n" + "\n".join(f"{k} = {v!r}" for k, v in p.as_dict().items())
    rig = read_rig(text)
    assert rig.params == p and rig.physical is None and rig.design_target == p and rig.name == "paper"


@pytest.mark.parametrize(
    "text, words",
    [
        ("[physical]\nM = 1.0\n", ["missing key(s)", "V0 [m/s]", "Omega0 [rad/s]"]),
        ("[scaled]\nn = 4\n[physical]\nM = 1.0\n", ["exactly one table", "[scaled]", "[physical]"]),
        ("name = 'x'\n", ["exactly one table", "none"]),
        ("table = 1\n", ["unknown key(s) ['table']"]),
        ("[physical\nM = 1", ["not a valid TOML file"]),
    ],
)
def test_a_malformed_rig_file_is_refused_with_its_words(text, words):
    with pytest.raises(RigFileError) as info:
        read_rig(text, source="my_rig.toml")
    assert "my_rig.toml" in str(info.value)
    for word in words:
        assert word in str(info.value)


def test_a_bad_value_is_named_with_its_unit():
    table = _example_table()
    with pytest.raises(RigFileError, match=r"V0 \[m/s\] must be > 0.*got -1"):
        read_rig(table.replace("V0 = 3.056e-3", "V0 = -1.0"))
    with pytest.raises(RigFileError, match=r"C \[N m/rad\]"):
        read_rig(table.replace("C = 314.0", "C = 'stiff'"))
    with pytest.raises(RigFileError, match=r"unknown key\(s\) \['Omega'\]"):
        read_rig(table.replace("Omega0 = 6.283", "Omega0 = 6.283\nOmega = 1.0"))
    with pytest.raises(FileNotFoundError, match="no rig file"):
        load_rig("/no/such/rig.toml")


# --- SI units -------------------------------------------------------------------------------------


def test_si_torque_recomputed_from_si_states_is_the_scaled_torque_times_C(rig, lmi):
    rng = np.random.default_rng(7)
    x = rng.normal(size=(5, 4))
    x_si = state_to_si(x, rig.physical)
    assert np.allclose(state_from_si(x_si, rig.physical), x, rtol=1e-15)
    # the scaled feedback torque R_fb = F x is in units of C (17)
    assert np.allclose(lmi.F_si.torque(x_si), rig.physical.C * (x @ lmi.F[0]), rtol=1e-12)
    # speeds in SI: the scaled speed is d/dtau with tau = t/t*, so a scaled 1 is 1/t* rad/s
    t_star = math.sqrt(rig.physical.I1 / rig.physical.C)
    assert x_si[0, 1] == pytest.approx(x[0, 1] / t_star)
    assert [row["si_unit"] for row in lmi.F_si.rows()] == ["N m/rad", "N m s/rad", "N m/rad", "N m s/rad"]


def test_si_observer_gain_maps_si_innovations_to_si_rates(rig):
    rng = np.random.default_rng(3)
    G, innovation = rng.normal(size=(4, 2)), rng.normal(size=2)  # y - C xhat, scaled (theta, theta')
    t_star = rig.physical.time_scale
    rate_scaled = G @ innovation  # d xhat/dtau
    rate_si = observer_gain_in_si(G, rig.physical).si @ (innovation * np.array([1.0, 1.0 / t_star]))
    assert np.allclose(rate_si, state_to_si(rate_scaled, rig.physical) / t_star, rtol=1e-12)


def test_a_design_from_si_is_the_scaled_design_with_si_gains(rig, lmi):
    scaled = design_state_feedback(rig.params, "lmi")
    assert np.array_equal(lmi.F, scaled.F) and lmi.physical == rig.physical and lmi.parameters == rig.params
    with pytest.raises(ArgumentError, match="designed from scaled parameters"):
        scaled.F_si  # noqa: B018
    loaded = StateFeedbackDesign.from_json(lmi.to_json())
    assert loaded.physical == rig.physical and np.array_equal(loaded.F_si.si, lmi.F_si.si)
    output = design_output_feedback(rig.physical, state_feedback=lmi, n_starts=1, max_evaluations=200)
    assert output.state_feedback.physical == rig.physical
    back = OutputFeedbackDesign.from_json(output.to_json())
    assert np.array_equal(back.G_si.si, output.G_si.si)
    old = json.loads(lmi.to_json())
    for key in ("parameters", "physical", "F_si", "F_si_units"):  # a file saved before these keys existed
        del old[key]
    assert StateFeedbackDesign.from_json(json.dumps(old)).physical is None


def test_si_metrics_of_a_run(rig, lmi):
    from stickslip_ctrl.validation import validate

    opened = validate(rig.physical, None, "fig3").si()
    closed = validate(rig.physical, lmi, "fig8").si()
    assert opened["nominal_speed_rpm"] == pytest.approx(60.0, rel=1e-3)
    # a bit in stick-slip stops (0 rpm) and then overshoots the nominal speed: its range exceeds 60 rpm
    assert not opened["stick_slip_eliminated"] and opened["bit_speed_range_rpm"] > opened["nominal_speed_rpm"]
    assert closed["stick_slip_eliminated"] and closed["bit_speed_range_rpm"] < 0.1 * opened["bit_speed_range_rpm"]
    assert closed["t_end_s"] == pytest.approx(100.0 * rig.physical.time_scale)
    with pytest.raises(ArgumentError, match="scaled parameters"):
        validate(rig.params, None, "fig3").si()


def test_a_bare_state_feedback_checks_its_size():
    with pytest.raises(ArgumentError, match="4 gains"):
        state_feedback_in_si(np.ones(3), example_rig().physical)


# --- the command line -----------------------------------------------------------------------------


def test_design_cli_on_the_example_rig(tmp_path, capsys):
    assert main(["design", "--rig", str(example_rig_path()), "--method", "lmi", "--out", str(tmp_path)]) == 0
    design = StateFeedbackDesign.from_json((tmp_path / "design.json").read_text())
    assert design.physical == example_rig().physical and design.converged
    report = (tmp_path / "report.md").read_text()
    assert "N m s/rad" in report and "Rightmost roots" in report
    # the check runs under the rig's own top drive (0-50 kN m, 100 kN m/s, 600 kW), which cannot give
    # the Theorem 1 gain the 147 R0 it asks for: stick-slip goes on there (without the 600 kW limit the
    # same run ends in a stall), and the report says so
    drive = "rig top drive (0-50 kN m, 100 kN m/s, 600 kW)"
    assert f"| top_drive | {drive} | {drive} |" in report
    assert "| stick_slip_eliminated | False | False |" in report
    assert "| verdict_reason | stick | stick |" in report
    # the string section: the one-element string is the design model itself (its loop through the
    # string code has the design's own abscissa), and on the pipe's 20 elements the gain is unstable
    rows = dict(re.findall(r"^\| (one mode \(the design model\)|\d+ elements) \| ([-+0-9.e]+) \|$", report, re.M))
    assert float(rows["one mode (the design model)"]) == pytest.approx(design.alpha, abs=5e-4)
    assert float(rows["20 elements"]) > 0
    # design.json carries the latency margin the report states, in scaled time and in ms
    record = json.loads((tmp_path / "design.json").read_text())["latency_margin"]
    assert f"{record['margin']:.4g} ({record['margin_ms']:.4g} ms)" in report
    assert record["margin_ms"] == pytest.approx(1e3 * example_rig().physical.time_scale * record["margin"])
    assert record["largest_sample_period_linear"] == pytest.approx(2 * record["margin"])
    # the rig's drive cannot hold the gain even in continuous time, so no control period ends it
    assert record["largest_sample_period"] == 0 and record["sample_period_failed"] == 0
    assert "does not end stick-slip even in continuous time" in report


def test_design_cli_refuses_a_bad_rig_file(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(_example_table().replace("n = 4 ", "n = 4.5 "))
    assert main(["design", "--rig", str(bad), "--method", "lmi", "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "bad.toml" in err and "PhysicalDrillingSystem.n" in err


def test_sweep_cli_with_a_rig_a_saved_design_and_a_bare_gain(tmp_path, capsys):
    rig_file = str(example_rig_path())
    assert main(["design", "--rig", rig_file, "--method", "lmi", "--out", str(tmp_path / "d")]) == 0
    bare = tmp_path / "gain.json"
    bare.write_text(
        json.dumps(StateFeedbackDesign.from_json((tmp_path / "d" / "design.json").read_text()).F.ravel().tolist())
    )
    assert (
        main(
            [
                "sweep",
                "--rig",
                rig_file,
                "--gain",
                str(tmp_path / "d" / "design.json"),
                "--gain",
                str(bare),
                "--grid",
                "omega0=5.5:6.5:2",
                "--out",
                str(tmp_path / "s"),
            ]
        )
        == 0
    )
    import pandas as pd

    table = pd.read_csv(tmp_path / "s" / "table.csv")
    by_design = table.groupby("design")["stick_slip_eliminated"].apply(list).to_dict()
    assert by_design == {"gain0:design": [True, True], "gain1:gain": [True, True]}
    with pytest.raises(SystemExit) as info:  # nothing to evaluate: a usage error
        main(["sweep", "--grid", "omega0=5:7:2", "--out", str(tmp_path / "t")])
    assert info.value.code == 2 and "at least one --design or --gain" in capsys.readouterr().err


@pytest.mark.slow
def test_reproduce_on_a_rig_leaves_out_the_papers_numbers(tmp_path):
    from stickslip_ctrl.jobs.reproduce import reproduce

    summary = reproduce(tmp_path, quick=True, log=lambda message: None, rig=example_rig())
    assert summary["paper_gains_on_this_model"] is None and summary["alpha_open_loop"]["paper"] is None
    assert summary["si"]["scenarios"]["fig8_lmi"]["stick_slip_eliminated"]
    report = (tmp_path / "report.md").read_text()
    assert "| quantity | computed |\n" in report and "## In SI units" in report and "F_opt" not in report


def test_a_rig_file_top_drive_is_read_in_kilonewton_metres():
    from stickslip_ctrl.simulate import TopDrive

    rig = example_rig()
    system = rig.physical
    # 50 kN m against the SI nominal torque, the rate limit back in N m/s and the power in W
    assert rig.top_drive.torque_range[1] / rig.params.nominal_torque == pytest.approx(50e3 / system.nominal_torque)
    assert rig.top_drive.rate_limit * system.C / system.time_scale == pytest.approx(100e3)
    assert rig.top_drive.power_limit * system.C / system.time_scale == pytest.approx(600e3)
    assert rig.top_drive == TopDrive.from_si(
        system, torque_range=(0.0, 50e3), rate_limit=100e3, power_limit=600e3, name=rig.top_drive.name
    )


@pytest.mark.parametrize(
    "table, message",
    [
        ("torque_range = [50.0, 0.0]", "R_min < R_max"),
        ("torque_range = [0.0, 50.0]\nrate_limit = -1.0", "rate_limit"),
        ("torque_range = 50.0", "pair"),
        ('torque_range = [0.0, "a"]', "numbers"),
        ("rate_limit = 100.0", "misses torque_range"),
        ("torque_range = [0.0, 50.0]\npower = 500.0", "unknown key"),
    ],
)
def test_a_bad_top_drive_table_names_the_key_and_unit(table, message):
    text = example_rig_path().read_text(encoding="utf-8").split("[top_drive]")[0] + "[top_drive]\n" + table + "\n"
    with pytest.raises(RigFileError, match=message) as info:
        read_rig(text, source="rig.toml")
    assert "rig.toml: [top_drive]" in str(info.value)


def test_a_scaled_rig_cannot_hold_an_si_top_drive():
    text = "[scaled]\n" + "\n".join(f"{k} = {v!r}" for k, v in besselink2016().as_dict().items())
    text += "\n[top_drive]\ntorque_range = [0.0, 50.0]\n"
    with pytest.raises(RigFileError, match="needs a \\[physical\\] rig"):
        read_rig(text, source="scaled.toml")
