"""The python-control bridge: Pade state spaces, from_statespace, exact frequency responses."""

import math

import control
import numpy as np
import pytest

from stickslip_ctrl.dde import LinearDDE, characteristic_roots
from stickslip_ctrl.dde.bridge import frequency_response, from_statespace, loop_frequency_response, to_statespace
from stickslip_ctrl.synthesis import paper_gains


@pytest.fixture
def closed(design_model):
    return design_model.with_state_feedback(paper_gains()["F_spectral"])


def _rightmost(values, count):
    values = np.asarray(values)
    return values[np.lexsort((-values.imag, -values.real))][:count]


def test_pade_poles_converge_to_the_rightmost_roots(closed):
    exact = characteristic_roots(closed, count=4).roots
    errors = []
    for order in (1, 2, 4, 6):
        poles = _rightmost(closed.to_statespace(order).poles(), 4)
        errors.append(max(np.min(np.abs(poles - r)) for r in exact))
    assert np.all(np.diff(errors) < 0) and errors[-1] < 1e-6


def test_the_state_space_keeps_inputs_and_outputs_and_only_delayed_components_grow(design_model):
    ss = to_statespace(design_model, 3)
    # A1 = c e2 e1^T acts on one component: 3 approximant states
    assert ss.nstates == 4 + 3 and ss.ninputs == 1 and ss.noutputs == 2
    assert np.array_equal(ss.D, np.zeros((2, 1)))


def test_from_statespace_adds_the_delays_and_rejects_feedthrough(design_model):
    A1, tau = design_model.delays[0]
    ss = control.StateSpace(design_model.A0, design_model.B, design_model.C, np.zeros((2, 1)))
    back = LinearDDE.from_statespace(ss, [(A1, tau)])
    assert np.array_equal(from_statespace(ss, [(A1, tau)]).A0, back.A0)
    for s in (0.3 + 1.0j, -1.0 + 2.0j):
        assert np.array_equal(back.characteristic_matrix(s), design_model.characteristic_matrix(s))
    with pytest.raises(ValueError, match="feedthrough"):
        from_statespace(control.StateSpace(design_model.A0, design_model.B, design_model.C, np.ones((2, 1))))
    with pytest.raises(TypeError, match="StateSpace"):
        from_statespace(design_model)


def test_the_exact_frequency_response_agrees_with_a_high_order_pade_model(design_model):
    omega = np.linspace(0.1, 6.0, 25)
    exact = frequency_response(design_model, omega)
    pade = control.frequency_response(to_statespace(design_model, 10), omega)
    assert np.max(np.abs(exact.frdata - pade.complex)) < 1e-7 * np.max(np.abs(exact.frdata))


def test_the_loop_response_obeys_the_determinant_lemma(design_model):
    # det(Delta(jw) - B F) = det(Delta(jw)) (1 + L(jw)) with L = -F Delta^-1 B (u = +F x)
    F = paper_gains()["F_spectral"]
    omega = np.array([0.3, 1.0, 2.5, 7.0])
    L = loop_frequency_response(design_model, F, omega).frdata[0, 0]
    closed = design_model.with_state_feedback(F)
    for w, value in zip(omega, L, strict=True):
        lhs = np.linalg.det(closed.characteristic_matrix(1j * w))
        rhs = np.linalg.det(design_model.characteristic_matrix(1j * w)) * (1 + value)
        assert abs(lhs - rhs) <= 1e-9 * abs(lhs)


def test_bridge_bad_input(design_model):
    with pytest.raises(ValueError, match="pade_order"):
        to_statespace(design_model, -1)
    with pytest.raises(ValueError, match="omega"):
        frequency_response(design_model, [math.nan])
    with pytest.raises(ValueError, match="input matrix"):
        loop_frequency_response(LinearDDE(np.eye(2)), np.ones((1, 2)), [1.0])


def test_the_module_examples_run():
    import doctest

    from stickslip_ctrl.dde import bridge

    result = doctest.testmod(bridge)
    assert result.attempted > 0 and result.failed == 0


def test_each_margin_is_confirmed_by_a_closed_loop_spectrum(design_model):
    # the open loop is unstable (0.281 +- 0.952i, 0.064) and has a root at s = 0
    from stickslip_ctrl.dde import spectral_abscissa
    from stickslip_ctrl.dde.bridge import stability_margins

    F = paper_gains()["F_spectral"]
    margins = stability_margins(design_model, F)
    assert 0.0 < margins.gain_lower < 1.0 and 0.0 < margins.delay_margin < np.inf
    # F scaled by the lower gain margin puts a root on the imaginary axis at a phase crossover ...
    roots = characteristic_roots(design_model.with_state_feedback(margins.gain_lower * F), count=2).roots
    assert abs(roots[0].real) < 1e-9
    assert min(abs(abs(roots[0].imag) - w) for w in margins.gain_frequencies) < 1e-7
    # ... with stability on the design's side of it and instability beyond
    assert spectral_abscissa(design_model.with_state_feedback(1.01 * margins.gain_lower * F)) < 0
    assert spectral_abscissa(design_model.with_state_feedback(0.99 * margins.gain_lower * F)) > 0

    # an input delay equal to the delay margin puts a root at j * delay_frequency
    def delayed(theta):
        return LinearDDE(design_model.A0, [*design_model.delays, (design_model.B @ F, theta)])

    roots = characteristic_roots(delayed(margins.delay_margin), count=2).roots
    assert abs(roots[0].real) < 1e-9 and abs(abs(roots[0].imag) - margins.delay_frequency) < 1e-7
    assert (
        spectral_abscissa(delayed(0.99 * margins.delay_margin))
        < 0
        < spectral_abscissa(delayed(1.01 * margins.delay_margin))
    )
    # no upper gain margin found: larger gains stay stable here
    assert margins.gain_upper == np.inf
    assert spectral_abscissa(design_model.with_state_feedback(20.0 * F)) < 0
    # one gain crossover, where |L| = 1; the delay confirmed above turns the phase there by w theta,
    # which is therefore the phase margin
    assert len(margins.crossovers) == 1
    assert abs(abs(loop_frequency_response(design_model, F, list(margins.crossovers)).frdata[0, 0, 0]) - 1) < 1e-9
    assert margins.phase_margin == pytest.approx(margins.delay_margin * margins.delay_frequency, rel=1e-12)
