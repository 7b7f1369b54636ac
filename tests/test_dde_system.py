"""Validation of LinearDDE: every rule names what is wrong."""

import numpy as np
import pytest

from stickslip_ctrl.dde import LinearDDE


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"A0": np.ones((2, 3))}, "A0"),
        ({"A0": [[np.nan, 0], [0, 1]]}, "A0"),
        ({"A0": [1.0, 2.0]}, "A0"),
        ({"A0": np.eye(2), "delays": [(np.eye(3), 1.0)]}, r"delays\[0\] matrix"),
        ({"A0": np.eye(2), "delays": [(np.eye(2), -1.0)]}, r"delays\[0\] delay"),
        ({"A0": np.eye(2), "delays": [(np.eye(2), float("inf"))]}, r"delays\[0\] delay"),
        ({"A0": np.eye(2), "delays": [(np.eye(2), 1.0), np.eye(2)]}, r"delays\[1\]"),
        ({"A0": np.eye(2), "delays": [(np.full((2, 2), np.inf), 1.0)]}, r"delays\[0\] matrix"),
        ({"A0": np.eye(2), "B": np.ones((3, 1))}, "B"),
        ({"A0": np.eye(2), "C": np.ones((1, 3))}, "C"),
        ({"A0": np.eye(2), "C": [[1.0, np.nan]]}, "C"),
    ],
)
def test_construction_errors_name_the_argument(kwargs, message):
    with pytest.raises(ValueError, match=message):
        LinearDDE(**kwargs)


def test_feedback_and_observer_forms(design_model):
    F = np.array([[1.0, 2.0, 3.0, 4.0]])
    G = np.arange(8.0).reshape(4, 2)
    assert np.array_equal(design_model.with_state_feedback(F).A0, design_model.A0 + design_model.B @ F)
    assert np.array_equal(design_model.observer_error(G).A0, design_model.A0 - G @ design_model.C)
    assert design_model.with_state_feedback(F).delays[0][1] == design_model.delays[0][1]


@pytest.mark.parametrize("F", [np.ones((1, 3)), np.ones((2, 4)), [[1.0, 2.0, np.inf, 0.0]]])
def test_bad_feedback_gain_names_F(design_model, F):
    with pytest.raises(ValueError, match="F"):
        design_model.with_state_feedback(F)


def test_bad_observer_gain_names_G(design_model):
    with pytest.raises(ValueError, match="G"):
        design_model.observer_error(np.ones((4, 3)))


def test_missing_input_or_output_matrix_is_reported():
    sys = LinearDDE(np.eye(2))
    with pytest.raises(ValueError, match="needs an input matrix B"):
        sys.with_state_feedback(np.ones((1, 2)))
    with pytest.raises(ValueError, match="needs an output matrix C"):
        sys.observer_error(np.ones((2, 1)))


def test_characteristic_matrix_definition():
    A0, A1 = np.array([[0.0, 1.0], [-2.0, -0.1]]), np.array([[0.0, 0.0], [0.5, 0.0]])
    sys = LinearDDE(A0, [(A1, 0.3)])
    s = 0.2 + 1.1j
    assert np.allclose(sys.characteristic_matrix(s), s * np.eye(2) - A0 - A1 * np.exp(-0.3 * s))
