"""The four-root observer assignment: roots where asked, least gain norm, rightmost, seed-free designs."""

import numpy as np
import pytest
from conftest import lowest_abscissa_nearby
from scipy.optimize import approx_fprime, minimize

from stickslip_ctrl import design_output_feedback
from stickslip_ctrl.analysis.torsional import design_model_from_coefficients
from stickslip_ctrl.dde import LinearDDE, characteristic_roots, spectral_abscissa
from stickslip_ctrl.synthesis import DEFAULT_G_LIMIT
from stickslip_ctrl.synthesis.assignment import (
    DEFAULT_SPACING,
    assigned_observer_gain,
    least_norm_observer_gain,
    torsional_observer_structure,
)

# the default model's structure with other coefficients, so that c, k = 1/rho and tau all enter
OTHER_MODEL = design_model_from_coefficients(-1.5, 4.0, 0.4)


def _by_imaginary_part(roots):
    roots = np.asarray(roots)
    return roots[np.argsort(roots.imag)]


def _assigned(sigma):
    return _by_imaginary_part([sigma + 1j * w for w in DEFAULT_SPACING] + [sigma - 1j * w for w in DEFAULT_SPACING])


@pytest.mark.parametrize("which", ["default", "other"])
def test_the_least_norm_gain_places_the_four_roots(model, which):
    # the root finder (collocation + Newton), not the coefficient algebra, finds the roots
    sys, sigma = (model.system, -6.0) if which == "default" else (OTHER_MODEL, -3.0)
    G = least_norm_observer_gain(sys, sigma)
    roots = characteristic_roots(sys.observer_error(G), real_min=sigma - 0.5).roots
    near = _by_imaginary_part(roots[np.abs(roots.real - sigma) < 1e-3])
    assert near.size == 4
    np.testing.assert_allclose(near, _assigned(sigma), atol=1e-8)


def _det_conditions(sys, sigma):
    ((A1, tau),) = sys.delays

    def conditions(g):
        G = g.reshape(4, 2)
        out = []
        for w in DEFAULT_SPACING:
            s = sigma + 1j * w
            value = np.linalg.det(s * np.eye(4) - sys.A0 + G @ sys.C - A1 * np.exp(-s * tau)) / abs(s) ** 4
            out += [value.real, value.imag]
        return np.array(out)

    return conditions


@pytest.mark.parametrize("which", ["default", "other"])
def test_no_gain_placing_the_roots_has_a_smaller_norm(model, which):
    # a second method: SLSQP over all eight gains with det Delta(s_j) = 0 as constraints (scaled to
    # unit gradients), from perturbed copies of the gain; every end point that places the roots
    # has at least the same norm
    sys, sigma = (model.system, -6.0) if which == "default" else (OTHER_MODEL, -3.0)
    G = least_norm_observer_gain(sys, sigma)
    conditions = _det_conditions(sys, sigma)
    scale = np.linalg.norm(approx_fprime(G.ravel(), conditions, 1e-7), axis=1)
    rng = np.random.default_rng(3)
    for _ in range(4):
        g0 = G.ravel() * (1.0 + 0.05 * rng.normal(size=8))
        result = minimize(
            lambda g: g @ g,
            g0,
            jac=lambda g: 2 * g,
            method="SLSQP",
            constraints=[{"type": "eq", "fun": lambda g: conditions(g) / scale}],
            options={"maxiter": 500, "ftol": 1e-14},
        )
        assert np.max(np.abs(conditions(result.x))) < 1e-8
        assert np.linalg.norm(result.x) >= np.linalg.norm(G) * (1 - 1e-6)


def test_the_assignment_reaches_the_bound_with_its_roots_rightmost(model):
    found = assigned_observer_gain(model.system, DEFAULT_G_LIMIT)
    assert DEFAULT_G_LIMIT * (1 - 1e-3) <= found.gain_norm <= DEFAULT_G_LIMIT
    assert found.gain_norm == pytest.approx(np.linalg.norm(found.gain), rel=1e-12)
    error = model.system.observer_error(found.gain)
    assert spectral_abscissa(error) == pytest.approx(found.sigma, abs=1e-6)
    np.testing.assert_allclose(
        _by_imaginary_part(characteristic_roots(error, count=4).roots), _assigned(found.sigma), atol=1e-7
    )
    # a 10 % smaller limit cannot reach as far
    assert assigned_observer_gain(model.system, 0.9 * DEFAULT_G_LIMIT).sigma > found.sigma + 0.1


def test_a_model_without_the_structure_gets_none_or_a_clear_error(model):
    other = LinearDDE(np.diag([-1.0, -2.0, -3.0, -4.0]), [(np.eye(4) * 0.1, 0.5)], C=np.eye(4)[2:])
    assert torsional_observer_structure(other) is None
    assert assigned_observer_gain(other, 100.0) is None
    with pytest.raises(ValueError, match="structure of the torsional design model"):
        least_norm_observer_gain(other, -1.0)
    with pytest.raises(TypeError, match="LinearDDE"):
        assigned_observer_gain(model.system.A0, 100.0)
    with pytest.raises(ValueError, match="gain_limit"):
        assigned_observer_gain(model.system, -1.0)
    with pytest.raises(ValueError, match="spacing"):
        least_norm_observer_gain(model.system, -1.0, spacing=(0.1, 0.1))
    with pytest.raises(ValueError, match="sigma_min"):
        assigned_observer_gain(model.system, 100.0, sigma_min=1.0)


def test_one_start_is_the_assignment(params, model):
    design = design_output_feedback(
        params, state_feedback=_cheap_state_feedback(params), n_starts=1, max_evaluations=100
    )
    assert len(design.optimizer.starts) == 1
    np.testing.assert_array_equal(
        design.optimizer.starts[0], assigned_observer_gain(model.system, DEFAULT_G_LIMIT).gain
    )


def _cheap_state_feedback(params):
    from stickslip_ctrl import design_state_feedback

    return design_state_feedback(params, "spectral", n_starts=1, max_evaluations=50)


def test_a_converged_observer_is_locally_optimal(output_design, model):
    # as for the state feedback: random feasible perturbations of relative size 1e-3 do not lower beta
    assert output_design.converged
    base = spectral_abscissa(model.system.observer_error(output_design.G))
    lowest = lowest_abscissa_nearby(
        lambda G: spectral_abscissa(model.system.observer_error(G)), output_design.G, DEFAULT_G_LIMIT, seed=11
    )
    assert lowest >= base - 1e-6


@pytest.mark.slow
def test_seeds_agree_on_the_observer_optimum(params, output_design):
    # the observer optimum at the default bound does not depend on the seeded starts: seeds 0-9
    # within 0.02 of each other, each at most -3.5 (the target)
    sf = output_design.state_feedback
    betas = [design_output_feedback(params, state_feedback=sf, seed=seed).beta for seed in range(10)]
    assert max(betas) <= -3.5
    assert max(betas) - min(betas) <= 0.02, betas
