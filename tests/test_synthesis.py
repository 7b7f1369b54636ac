"""Controller synthesis: Theorem 1 LMI and the spectral designs, on the default parameters."""

import numpy as np
import pytest

from stickslip_ctrl import design_state_feedback
from stickslip_ctrl.dde import LinearDDE, characteristic_roots, spectral_abscissa
from stickslip_ctrl.synthesis import LMIInfeasibleError, paper_gains, state_and_error_loop


@pytest.fixture(scope="module")
def lmi(lmi_design):
    return lmi_design


@pytest.fixture(scope="module")
def output_feedback(output_design):
    return output_design


def test_lmi_certificate_is_verified(lmi):
    cert = lmi.certificate
    assert cert.verify()
    assert cert.max_eigenvalue < 0 and cert.min_eigenvalue_S > 0
    assert np.allclose(cert.F, lmi.F)
    assert lmi.F.shape == (1, 4)
    assert lmi.domain_level > 0 and lmi.domain_radius > 0


def test_lmi_gain_is_stabilising_for_every_constant_delay(lmi, model, params):
    # Lemma 1 holds for any bounded delay: check the closed loop (44) on a grid over (0, 2 tau_n0].
    assert lmi.alpha < 0
    A1 = model.system.delays[0][0]
    A_closed = model.system.A0 + model.system.B @ lmi.F
    for tau in np.linspace(0.02, 2.0, 12) * params.tau_n0:
        assert spectral_abscissa(LinearDDE(A_closed, [(A1, tau)])) < 0, tau
    # (37) implies that A0 + B F + A1 and A0 + B F - A1 are Hurwitz: with A1 S + S A1^T <= alpha S +
    # A1 S A1^T / alpha, the Schur complement of (37) is a Lyapunov inequality for A0 + B F +- A1
    assert np.max(np.linalg.eigvals(A_closed + A1).real) < 0
    assert np.max(np.linalg.eigvals(A_closed - A1).real) < 0


def test_printed_theorem1_gain_fails_the_necessary_condition(model):
    # A0 + A1 + B F is not Hurwitz for the printed Theorem 1 gain (so it cannot satisfy (37)).
    F = paper_gains()["F_theorem1"]
    A = model.system.A0 + model.system.delays[0][0] + model.system.B @ F
    assert np.max(np.linalg.eigvals(A).real) > 0


def test_lmi_line_search_record(lmi):
    from stickslip_ctrl.synthesis import LMITrial
    from stickslip_ctrl.synthesis.lmi import solve_razumikhin_lmi

    trials = lmi.record.trials
    assert all(isinstance(t, LMITrial) for t in trials)
    objectives = [t.objective for t in trials if t.status == "optimal"]
    assert lmi.certificate.objective == pytest.approx(min(objectives))
    assert np.linalg.norm(lmi.F, 2) <= lmi.certificate.objective * (1 + 1e-6)  # ||F|| <= its certified bound
    # a local minimum in alpha, probed by direct solves at the tolerance's distance on either side
    best = lmi.certificate
    scale = next(t.input_scale for t in trials if t.alpha == best.alpha)

    def system(A0, A1, B):  # (37) does not involve the delay (Lemma 1)
        return LinearDDE(A0, [(A1, 1.0)], B=B)

    vertices = [system(*v) for v in best.vertices]
    for factor in (1 - 2e-2, 1 + 2e-2):
        probe, status = solve_razumikhin_lmi(
            system(best.A0, best.A1, best.B), best.alpha * factor, input_scale=scale, vertices=vertices
        )
        assert status == "optimal" and probe.objective >= best.objective * (1 - 1e-6)


def test_the_line_search_handles_infeasible_alphas_inside_its_bracket(model):
    from stickslip_ctrl.synthesis.lmi import razumikhin_state_feedback

    reference, _ = razumikhin_state_feedback(model.system)
    # a coarse grid whose upper neighbours (30, 1000) are infeasible: Brent must search through +inf
    cert, record = razumikhin_state_feedback(model.system, alpha_range=(0.9, 1000.0), grid=3)
    assert any(t.status != "optimal" and t.alpha > 10 for t in record.trials)
    assert record.converged
    assert cert.objective == pytest.approx(reference.objective, rel=1e-4)


def test_the_old_record_keys_still_work_with_a_deprecation_warning(lmi):
    with pytest.warns(DeprecationWarning, match="record.trials"):
        assert lmi.record["tried"] == lmi.record.trials
    with pytest.warns(DeprecationWarning, match="use .alpha"):
        assert lmi.spectral_abscissa == lmi.alpha


def test_infeasible_lmi_raises_a_clear_error():
    # no input (B = 0) and an unstable A0: no gain can satisfy (37)
    sys = LinearDDE(np.diag([1.0, -1.0, -1.0, -1.0]), [(0.1 * np.eye(4), 0.3)], B=np.zeros((4, 1)))
    with pytest.raises(LMIInfeasibleError, match="infeasible for every alpha") as info:
        design_state_feedback(sys, "lmi", grid=4)
    assert info.value.tried


def test_spectral_targets_and_separation(output_feedback, model):
    # Targets on besselink2016(): alpha(F) <= -1.30 and beta(G) <= -3.29 (paper: -1.3029, -3.2955).
    assert output_feedback.alpha <= -1.30
    assert output_feedback.beta <= -3.29
    # the paper's -F_opt on our computed design model still gives about the paper's -1.30
    # (G_opt sits at a sharp nonsmooth minimum, so its abscissa moves with the 4th digit of c:
    # it is checked at the table's c = -2.625 in test_dde_spectrum)
    gains = paper_gains()
    assert spectral_abscissa(model.system.with_state_feedback(gains["F_spectral"])) == pytest.approx(-1.30, abs=0.01)
    # separation principle: the roots of (43) are those of (44) together with those of (45);
    # compare the four rightmost of the joint 8-state system with the four rightmost of the union
    # The optimum is a cluster (four roots within about 0.05 of each other, one pair near-double),
    # which double precision resolves member by member only to about 1e-8 |s|, in the 8-state loop
    # and in (44) alike (measured against 40-digit references: up to 7e-9 and 1.4e-8). So: each
    # joint root against a 40-digit reference root of (44) or (45) to 1e-7 (relative), and the mean
    # of the four to 1e-8 (measured 2.4e-9 absolute).
    from reference_roots import refine_root

    F, G = output_feedback.F, output_feedback.G
    joint = characteristic_roots(state_and_error_loop(model.system, F, G), count=4).roots
    parts = (model.system.with_state_feedback(F), model.system.observer_error(G))
    union = np.array([(refine_root(part, s), s) for part in parts for s in characteristic_roots(part, count=4).roots])
    union = union[np.lexsort((-union[:, 1].imag, -union[:, 1].real))][:4, 0]
    for s in union:
        assert np.min(np.abs(joint - s)) <= 1e-7 * (1 + abs(s))
    assert abs(np.mean(joint) - np.mean(union)) <= 1e-8 * (1 + abs(np.mean(union)))
    for s in output_feedback.roots:  # the design reports the union of (44) and (45)
        assert np.min(np.abs(joint - s)) <= 1e-7 * (1 + abs(s))
    assert abs(np.mean(output_feedback.roots) - np.mean(union)) <= 1e-8


def test_spectral_design_reports_its_optimiser(output_feedback):
    sf = output_feedback.state_feedback
    assert sf.method == "spectral"
    assert sf.optimizer.runs and all(r.evaluations > 0 for r in sf.optimizer.runs)
    assert output_feedback.G.shape == (4, 2)


def test_unknown_options_are_rejected(params):
    with pytest.raises(TypeError, match="unexpected keyword.*alpha_rnge"):
        design_state_feedback(params, "lmi", alpha_rnge=(1, 2))
    with pytest.raises(TypeError, match="unexpected keyword.*grid"):
        design_state_feedback(params, "spectral", grid=3)
    with pytest.raises(ValueError, match="method"):
        design_state_feedback(params, "newton")
    with pytest.raises(TypeError, match="DrillingParameters or a LinearDDE"):
        design_state_feedback(np.eye(4))


def test_bad_alpha_range(params):
    with pytest.raises(ValueError, match="alpha_range"):
        design_state_feedback(params, "lmi", alpha_range=(2.0, 1.0))


def test_spectral_search_stays_within_the_gain_limit(model):
    from stickslip_ctrl.synthesis.spectral import minimize_feedback_abscissa

    design = minimize_feedback_abscissa(model.system, starts=[np.zeros((1, 4))], gain_limit=50.0, max_evaluations=200)
    assert np.linalg.norm(design.gain) <= 50.0
    assert design.abscissa < spectral_abscissa(model.system)  # it still improves on the open loop
    with pytest.raises(ValueError, match="gain_limit"):
        minimize_feedback_abscissa(model.system, starts=[np.full((1, 4), 100.0)], gain_limit=50.0)


def test_designs_round_trip_through_json(params, lmi, output_feedback):
    import json

    from stickslip_ctrl.synthesis import OutputFeedbackDesign, StateFeedbackDesign
    from stickslip_ctrl.validation import validate

    text = lmi.to_json()
    json.loads(text)  # plain JSON
    back = StateFeedbackDesign.from_json(text)
    assert np.array_equal(back.F, lmi.F) and back.alpha == lmi.alpha and back.converged == lmi.converged
    assert back.certified_c == lmi.certified_c and back.certificate.verify()  # the certificate checks again
    assert np.array_equal(back.certificate.S, lmi.certificate.S)
    # a loaded design runs like the original
    assert (
        validate(params, back, "fig8", t_end=60.0).torsional_stick_fraction
        == validate(params, lmi, "fig8", t_end=60.0).torsional_stick_fraction
    )
    again = OutputFeedbackDesign.from_json(output_feedback.to_json())
    assert np.array_equal(again.G, output_feedback.G) and again.beta == output_feedback.beta
    assert np.array_equal(again.roots, output_feedback.roots)
    assert np.array_equal(again.observer.A0, output_feedback.observer.A0)
    assert np.array_equal(again.state_feedback.F, output_feedback.state_feedback.F)
    with pytest.raises(ValueError, match="output_feedback"):
        StateFeedbackDesign.from_json(output_feedback.to_json())
    with pytest.raises(ValueError, match="not a JSON design"):
        StateFeedbackDesign.from_json("{")
    with pytest.raises(ValueError, match="schema version"):
        StateFeedbackDesign.from_json(text.replace('"schema_version": 1', '"schema_version": 99'))
