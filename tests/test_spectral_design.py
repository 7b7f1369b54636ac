"""Spectral designs you can trust: converged, reproducible, honest about budgets and failures."""

import numpy as np
import pytest
from conftest import lowest_abscissa_nearby

from stickslip_ctrl import design_output_feedback, design_state_feedback
from stickslip_ctrl.dde import LinearDDE, spectral_abscissa
from stickslip_ctrl.synthesis import DEFAULT_F_LIMIT, NoStabilizingGainError, paper_gains


@pytest.fixture(scope="module")
def spectral(output_design):
    return output_design.state_feedback


def test_the_default_bound_is_the_paper_gain_norm_and_the_default_beats_the_paper(spectral):
    paper_F = paper_gains()["F_spectral"]
    assert DEFAULT_F_LIMIT == pytest.approx(np.linalg.norm(paper_F, 2), rel=1e-12)
    assert np.linalg.norm(spectral.F, 2) <= np.linalg.norm(paper_F, 2) * (1 + 1e-9)
    assert spectral.alpha <= -1.3029  # the paper's alpha(F_opt), at no larger gain


def test_a_converged_design_is_locally_optimal(spectral, model):
    # Random feasible perturbations of relative size 1e-3 (in the admissible ball) do not lower
    # the abscissa by more than 1e-3 x 1e-3: a non-stationary point, whose sampled gradients are
    # 10-1e5 in these units, would lose 1e-2 and more along some of 40 random directions.
    assert spectral.converged and spectral.stationarity <= 1e-3
    base = spectral_abscissa(model.system.with_state_feedback(spectral.F))
    lowest = lowest_abscissa_nearby(
        lambda F: spectral_abscissa(model.system.with_state_feedback(F)), spectral.F, DEFAULT_F_LIMIT, seed=7
    )
    assert lowest >= base - 1e-6


def test_the_same_call_gives_the_same_gain_bit_for_bit(params):
    a = design_state_feedback(params, "spectral", n_starts=2, max_evaluations=400)
    b = design_state_feedback(params, "spectral", n_starts=2, max_evaluations=400)
    assert np.array_equal(a.F, b.F)


def test_n_starts_is_honoured_and_a_small_budget_says_so(params):
    design = design_state_feedback(params, "spectral", n_starts=3, max_evaluations=60)
    assert len(design.optimizer.starts) == 3
    assert not design.converged and "budget" in design.message
    assert design.evaluations <= 60 + 60  # the last line search may finish its step


@pytest.mark.slow
def test_seeds_agree_on_the_state_feedback_optimum(params):
    # The state-feedback optimum at the default bound (the paper's gain norm) does not depend on
    # the seeded starts: seeds 0-9 within 0.02 of each other, each at most -1.93.
    alphas = [design_state_feedback(params, "spectral", seed=seed).alpha for seed in range(10)]
    assert max(alphas) <= -1.93
    assert max(alphas) - min(alphas) <= 0.02, alphas


def test_an_unstabilisable_model_raises_with_its_evidence():
    # B = 0: no gain moves the unstable root s = 1 of A0 (one delay on a stable state)
    sys = LinearDDE(
        np.diag([1.0, -1.0, -2.0, -3.0]), [(np.diag([0.0, 0.1, 0.0, 0.0]), 0.3)], B=np.zeros((4, 1)), C=np.eye(4)[2:]
    )
    with pytest.raises(NoStabilizingGainError, match="stabilises") as info:
        design_state_feedback(sys, "spectral", n_starts=1, start_from_lmi=False, max_evaluations=50)
    assert info.value.abscissa == pytest.approx(1.0, abs=1e-9)  # the root that no F can move
    assert info.value.gain.shape == (1, 4)


def test_a_given_state_feedback_is_used_unchanged(params, lmi_design):
    design = design_output_feedback(params, state_feedback=lmi_design, n_starts=1, max_evaluations=200)
    assert design.F is lmi_design.F and design.state_feedback is lmi_design
    assert design.alpha == lmi_design.alpha
    with pytest.raises(ValueError, match="not both"):
        design_output_feedback(params, state_feedback=lmi_design, state_feedback_options={"seed": 1})


def test_the_observer_reaches_its_target(output_design):
    assert output_design.beta <= -3.5
    assert output_design.active_roots >= 1


def test_the_lmi_line_search_reports_its_convergence(lmi_design):
    low, high = lmi_design.record.bracket
    assert lmi_design.converged and high / low - 1 <= 1e-2
    assert low <= lmi_design.certificate.alpha <= high


def test_the_tradeoff_is_monotone_and_reports_limits_too_small(params, model):
    from stickslip_ctrl.synthesis import tradeoff

    front = tradeoff(params, [300.0, 1e-3, 10.0], max_evaluations=200, n_starts=2)
    assert list(front.gain_limit) == [1e-3, 10.0, 300.0]
    tiny = front.iloc[0]
    # ||F|| <= 1e-3 cannot move the open-loop pair at +0.281 (F = 0) below zero
    assert not tiny.stabilizing and tiny.abscissa == pytest.approx(spectral_abscissa(model.system), abs=1e-2)
    assert np.all(np.diff(front.abscissa) <= 1e-12)  # warm starts: never worse with a larger limit
    assert np.all(front.gain_norm <= front.gain_limit * (1 + 1e-9))
    assert front.time_scale_ratio.iloc[-1] > 1.0
    observer = tradeoff(params, [1.0, 100.0], kind="observer", max_evaluations=200, n_starts=2)
    assert observer.abscissa.iloc[1] <= observer.abscissa.iloc[0]
