"""The console script and the main job."""

import json
import subprocess
import sys

import pytest

from stickslip_ctrl.cli import main


def test_help_lists_the_reproduce_command(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    assert "reproduce" in capsys.readouterr().out


def test_reproduce_requires_out(capsys):
    with pytest.raises(SystemExit) as info:
        main(["reproduce"])
    assert info.value.code == 2
    assert "--out" in capsys.readouterr().err


def test_reproduce_writes_summary_that_matches_the_api(tmp_path):
    from stickslip_ctrl.analysis import torsional_design_model
    from stickslip_ctrl.dde import spectral_abscissa
    from stickslip_ctrl.params import besselink2016

    out = tmp_path / "results"
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    model = torsional_design_model(besselink2016())
    assert summary["alpha_open_loop"]["computed"] == pytest.approx(spectral_abscissa(model.system), abs=1e-12)
    assert summary["alpha_open_loop"]["paper"] == 0.2814
    assert summary["A"]["computed"] == model.A
    assert summary["axial_period"]["paper"] == 11.95
    assert summary["skipped"]  # says plainly what it did not run
    report = (out / "report.md").read_text()
    for name in summary["figures"]:
        assert (out / f"{name}.png").stat().st_size > 0
        assert f"({name}.png)" in report


def test_console_script_entry_point_runs():
    result = subprocess.run([sys.executable, "-m", "stickslip_ctrl.cli", "--help"], capture_output=True, text=True)
    assert result.returncode == 0 and "stickslip-ctrl" in result.stdout
