"""Worst-case designs over uncertain parameters, against independent references."""

import dataclasses

import numpy as np
import pytest

from stickslip_ctrl import design_output_feedback, design_state_feedback
from stickslip_ctrl.analysis import torsional_design_model
from stickslip_ctrl.dde import spectral_abscissa
from stickslip_ctrl.dde.system import observer_based_loop
from stickslip_ctrl.synthesis.robust import as_uncertainty, coupled_observer_abscissa


@pytest.fixture(scope="module")
def scenarios(params):
    """Three operating points of the benchmark box: its corners (3, 1.5 x) and (9, 0.5 x) and the nominal."""
    return [
        dataclasses.replace(params, omega0=3.0, v0=1.5 * params.v0),
        dataclasses.replace(params, omega0=9.0, v0=0.5 * params.v0),
        params,
    ]


@pytest.fixture(scope="module")
def robust(params, scenarios):
    return design_state_feedback(params, "spectral", uncertainty=scenarios, n_starts=2, max_evaluations=600)


def test_the_worst_case_objective_is_the_max_of_the_scenarios_abscissae(robust, scenarios):
    # each scenario's abscissa one by one, from its own design model, by the certified root search
    one_by_one = [spectral_abscissa(torsional_design_model(p).system.with_state_feedback(robust.F)) for p in scenarios]
    report = robust.robustness
    assert report.objective == pytest.approx(max(one_by_one), abs=1e-9)
    assert report.check_worst_abscissa == pytest.approx(max(one_by_one), abs=1e-9)  # explicit scenarios: the grid
    assert report.nominal_abscissa == pytest.approx(one_by_one[2], abs=1e-9) == robust.alpha
    assert np.linalg.norm(robust.F) <= 3418.1


def test_the_robust_gain_beats_the_nominal_gain_in_the_worst_case(robust, output_design, scenarios):
    nominal_F = output_design.F
    worst_nominal = max(
        spectral_abscissa(torsional_design_model(p).system.with_state_feedback(nominal_F)) for p in scenarios
    )
    assert robust.robustness.objective < worst_nominal - 0.1


def test_the_coupled_loop_gradient_matches_central_differences(model, scenarios, output_design):
    plant = torsional_design_model(scenarios[0]).system
    F, G = output_design.F, output_design.G
    result = coupled_observer_abscissa(plant, model.system, F, G)
    assert result.abscissa == pytest.approx(
        spectral_abscissa(observer_based_loop(plant, model.system, F, G)), abs=1e-10
    )
    h = 1e-5
    for i, j in [(0, 0), (1, 1), (3, 0)]:
        step = np.zeros_like(G)
        step[i, j] = h
        up = spectral_abscissa(observer_based_loop(plant, model.system, F, G + step))
        down = spectral_abscissa(observer_based_loop(plant, model.system, F, G - step))
        assert result.gradient[i, j] == pytest.approx((up - down) / (2 * h), rel=1e-4, abs=1e-6)


def test_the_robust_observer_is_judged_on_the_coupled_loops(params, scenarios, robust):
    # the observer bound of the benchmark (2000): at the default 352 the coupled loops are barely stable
    design = design_output_feedback(
        params, state_feedback=robust, uncertainty=scenarios, n_starts=1, max_evaluations=800, gain_limit=2000.0
    )
    nominal = torsional_design_model(params).system
    loops = [
        spectral_abscissa(observer_based_loop(torsional_design_model(p).system, nominal, robust.F, design.G))
        for p in scenarios
    ]
    assert design.robustness.check_worst_abscissa == pytest.approx(max(loops), abs=1e-9)
    assert max(loops) < 0


def test_uncertainty_is_checked_by_name(params):
    with pytest.raises(ValueError, match="'depth' is not an uncertain DrillingParameters field"):
        as_uncertainty(params, {"depth": (1, 2)})
    with pytest.raises(ValueError, match="needs low <= high"):
        as_uncertainty(params, {"omega0": (9.0, 3.0)})
    with pytest.raises(ValueError, match="must be a pair"):
        as_uncertainty(params, {"omega0": 3.0})
    with pytest.raises(ValueError, match="omega0"):
        as_uncertainty(params, {"omega0": (-1.0, 3.0)})  # DrillingParameters refuses the low corner
    with pytest.raises(TypeError, match="sequence of DrillingParameters"):
        as_uncertainty(params, 3.0)
    with pytest.raises(ValueError, match="c_margin must be >= 0"):
        design_state_feedback(params, "lmi", c_margin=-0.01)


def test_a_box_starts_from_its_corners_and_centre_and_checks_a_finer_grid(params):
    box = as_uncertainty(params, {"omega0": (3.0, 9.0), "v0": (0.5 * params.v0, 1.5 * params.v0)})
    initial = {(p.omega0, p.v0) for p in box.initial()}
    assert initial == {
        (3.0, 0.5 * params.v0),
        (3.0, 1.5 * params.v0),
        (9.0, 0.5 * params.v0),
        (9.0, 1.5 * params.v0),
        (6.0, params.v0),
    }
    assert len(box.check_grid(7)) == 49


@pytest.fixture(scope="module")
def polytopic(params):
    return design_state_feedback(
        params, "lmi", uncertainty={"omega0": (3.0, 9.0), "v0": (0.5 * params.v0, 1.5 * params.v0)}, check_points=3
    )


def test_the_polytopic_certificate_holds_at_every_vertex_and_inside(polytopic, params):
    from stickslip_ctrl.analysis import design_model_from_coefficients

    cert = polytopic.certificate
    assert len(cert.vertices) == 2 and cert.verify()
    (c_lo, c_hi) = sorted(float(A1[1, 0]) for _, A1, _ in cert.vertices)
    # numpy eigenvalues of (37) at the vertices and at random points of the segment between them,
    # the systems built afresh from c (not the solver's matrices)
    rng = np.random.default_rng(3)
    for c in [c_lo, c_hi, *rng.uniform(c_lo, c_hi, 20)]:
        sys = design_model_from_coefficients(c, params.rho, 1.0)
        assert cert.max_eigenvalue_at(sys.A0, sys.delays[0][0], sys.B) < 0
    # the segment covers every scenario of the check grid: each one's c lies inside it
    for p in [
        dataclasses.replace(params, omega0=w, v0=v)
        for w in (3.0, 6.0, 9.0)
        for v in (0.5 * params.v0, params.v0, 1.5 * params.v0)
    ]:
        assert c_lo <= torsional_design_model(p).c <= c_hi
    # and the spectral check agrees: every point of the check grid is stable with this gain
    assert polytopic.robustness.check_worst_abscissa < 0


def test_the_polytopic_certificate_costs_gain(polytopic, lmi_design):
    # one (S, X) for c in [-7.87, -0.87] needs a much larger gain than the nominal certificate
    assert polytopic.certificate.objective > 3 * lmi_design.certificate.objective


def test_the_nominal_certificate_holds_over_one_percent_in_c(lmi_design, model):
    from stickslip_ctrl.analysis import design_model_from_coefficients

    cert, c = lmi_design.certificate, model.c
    low, high = lmi_design.certified_c
    assert low <= c * 1.01 and high >= c * 0.99  # c < 0: 1.01 c is the lower end

    # the interval against numpy eigenvalues of (37) on models built afresh from c
    def worst(value):
        sys = design_model_from_coefficients(value, model.params.rho, model.tau_n0)
        return cert.max_eigenvalue_at(sys.A0, sys.delays[0][0], sys.B)

    for value in (c * 1.0099, c * 0.9901, low + 1e-9, high - 1e-9):
        assert worst(value) < 0
    for value in (low - 1e-3 * abs(c), high + 1e-3 * abs(c)):
        assert worst(value) > 0  # and not wider: the ends are where (37) breaks


def test_validate_says_whether_the_start_lies_in_the_certified_domain(params, lmi_design):
    from stickslip_ctrl.validation import validate

    run = validate(params, lmi_design, "fig8", t_end=60.0)
    # the Fig. 8 history is the averaged equilibrium (x = 0) with phi'(0) = -2.5: the supremum of
    # x^T S^-1 x over it is the value at x(0) = (0, -2.5, 0, 0)
    expected = 2.5**2 * np.linalg.inv(lmi_design.certificate.S)[1, 1]
    assert run.history_level == pytest.approx(expected, rel=1e-9)
    assert run.certified_level == lmi_design.domain_level
    assert run.inside_certified_domain == (expected <= lmi_design.domain_level)
    assert validate(params, None, "fig3", t_end=60.0).inside_certified_domain is None


def test_the_domain_objective_enlarges_the_certified_domain_under_its_gain_bound(params, lmi_design):
    from stickslip_ctrl.validation import validate

    bound = 2.0 * lmi_design.certificate.objective
    wide = design_state_feedback(params, "lmi", objective="domain", gain_bound=bound)
    assert wide.certificate.verify() and wide.certificate.objective <= bound * (1 + 1e-6)
    assert np.linalg.norm(wide.F, 2) <= bound * (1 + 1e-6)
    # the domain level recomputed from S (the largest x^T S^-1 x level clear of phi' = -omega0)
    e2 = np.array([0.0, 1.0, 0.0, 0.0])
    assert wide.domain_level == pytest.approx(params.omega0**2 / (e2 @ wide.certificate.S @ e2), rel=1e-12)
    assert wide.domain_level > 2.0 * lmi_design.domain_level
    # and with it the Fig. 8 start, outside the gain-optimal certificate's domain, lies inside
    assert validate(params, wide, "fig8", t_end=60.0).inside_certified_domain
    assert not validate(params, lmi_design, "fig8", t_end=60.0).inside_certified_domain
    with pytest.raises(ValueError, match="objective='domain' needs gain_bound"):
        design_state_feedback(params, "lmi", objective="domain")
