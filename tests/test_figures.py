"""Figure functions draw where they are told: on the caller's axes (ax=) or into the caller's figure (fig=)."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from stickslip_ctrl.analysis.figures import (
    fig4_stability_chart,
    fig5_axial_limit_cycle,
    fig6_averaged_contact,
    fig7_averaged_torques,
)
from stickslip_ctrl.dde.bridge import margins_figure
from stickslip_ctrl.simulate import simulate
from stickslip_ctrl.simulate.figures import velocity_figure
from stickslip_ctrl.synthesis import paper_gains
from stickslip_ctrl.synthesis.figures import tradeoff_figure


def _front():
    return pd.DataFrame(
        {
            "gain_limit": [10.0, 100.0],
            "abscissa": [0.1, -0.5],
            "gain_norm": [10.0, 100.0],
            "converged": [True, True],
            "stabilizing": [False, True],
        }
    )


@pytest.mark.parametrize(
    "draw",
    [
        lambda ax, params: fig4_stability_chart((0.0,), points=10, ax=ax),
        lambda ax, params: fig6_averaged_contact(gamma_bars=(0.05,), ax=ax),
        lambda ax, params: fig7_averaged_torques(params, ax=ax),
        lambda ax, params: tradeoff_figure(_front(), ax=ax),
    ],
    ids=["fig4", "fig6", "fig7", "tradeoff"],
)
def test_a_one_panel_figure_draws_on_the_axes_it_is_given(draw, params):
    host = Figure()
    left, right = host.subplots(1, 2)
    returned = draw(right, params)
    assert returned is host
    assert right.lines or right.collections  # drawn on the given axes ...
    assert not left.lines and not left.collections  # ... and only there


@pytest.mark.parametrize(
    "draw",
    [
        lambda fig, params, model: fig5_axial_limit_cycle(params, fig=fig),
        lambda fig, params, model: velocity_figure(simulate(params, t_end=2.0), "run", fig=fig),
        lambda fig, params, model: margins_figure(model.system, paper_gains()["F_spectral"], fig=fig),
    ],
    ids=["fig5", "velocity", "margins"],
)
def test_a_several_panel_figure_draws_into_the_figure_it_is_given(draw, params, model):
    host = Figure()
    assert draw(host, params, model) is host
    assert len(host.axes) >= 2 and all(ax.lines for ax in host.axes)


def test_figure_formats_are_checked_before_any_work(tmp_path):
    from stickslip_ctrl.jobs.cli import main
    from stickslip_ctrl.jobs.reproduce import reproduce

    with pytest.raises(ValueError, match="format must be one of"):
        reproduce(tmp_path / "r", format="jpg")
    assert not (tmp_path / "r").exists() or not any((tmp_path / "r").iterdir())
    with pytest.raises(SystemExit):
        main(["reproduce", "--out", str(tmp_path / "r"), "--format", "bmp"])


def test_the_velocity_figure_adds_torque_switch_on_and_zoom_panels(params):
    run = simulate(params, t_end=4.0)
    fig = velocity_figure(run, "run", torque=True, switch_on=1.5, zoom=(3.0, 3.5))
    axial, bit, torque, zoomed = fig.axes
    assert np.allclose(torque.lines[0].get_ydata(), run.torque)  # the recorded top-drive torque R - R0
    assert all(any(np.allclose(line.get_xdata(), 1.5) for line in ax.lines) for ax in (axial, bit, torque))
    assert zoomed.get_xlim() == (3.0, 3.5) and zoomed.lines[0].get_xdata().min() >= 3.0
    with pytest.raises(ValueError, match="zoom"):
        velocity_figure(run, "run", zoom=(2.0, 1.0))
