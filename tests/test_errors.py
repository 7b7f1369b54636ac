"""The package's errors: one base, each also the built-in a caller would catch."""

import numpy as np
import pytest

from stickslip_ctrl import besselink2016, design_state_feedback
from stickslip_ctrl.dde import ComplexCoefficientError, LinearDDE, RootCountError, SpectrumConvergenceError
from stickslip_ctrl.errors import (
    ArgumentError,
    ArgumentTypeError,
    BitBounceError,
    ConvergenceError,
    NoAxialLimitCycleError,
    NumericalError,
    StickSlipError,
)
from stickslip_ctrl.synthesis import LMIInfeasibleError, NoStabilizingGainError


@pytest.mark.parametrize(
    "error, builtin",
    [
        (ArgumentError, ValueError),
        (ArgumentTypeError, TypeError),
        (NumericalError, RuntimeError),
        (SpectrumConvergenceError, RuntimeError),
        (RootCountError, RuntimeError),
        (LMIInfeasibleError, RuntimeError),
        (NoStabilizingGainError, RuntimeError),
        (BitBounceError, RuntimeError),
        (ConvergenceError, RuntimeError),
        (NoAxialLimitCycleError, ValueError),
        (ComplexCoefficientError, TypeError),
    ],
)
def test_every_error_is_a_stick_slip_error_and_its_builtin(error, builtin):
    assert issubclass(error, StickSlipError) and issubclass(error, builtin)
    assert not issubclass(StickSlipError, RuntimeError)  # the base itself is a plain Exception


def test_argument_checks_raise_the_right_class_with_the_argument_named():
    params = besselink2016()
    with pytest.raises(ArgumentTypeError, match="DrillingParameters.omega0 must be a real number"):
        params.replace(omega0="fast")
    with pytest.raises(ArgumentError, match="DrillingParameters.omega0 must be > 0"):
        params.replace(omega0=-1.0)
    with pytest.raises(ArgumentTypeError, match="A0 must be a real matrix"):
        LinearDDE(object(), [])
    with pytest.raises(ArgumentError, match="A0 must be 2-D"):
        LinearDDE([1.0, 2.0], [])


def test_numerical_failures_are_stick_slip_errors():
    # no input (B = 0) and an unstable A0: no gain can satisfy (37)
    sys = LinearDDE(np.diag([1.0, -1.0, -1.0, -1.0]), [(0.1 * np.eye(4), 0.3)], B=np.zeros((4, 1)))
    with pytest.raises(StickSlipError):
        design_state_feedback(sys, "lmi", grid=4)


def test_design_arguments_are_named_when_wrong():
    params = besselink2016()
    with pytest.raises(ArgumentError, match="grid must be an integer >= 2, got 0"):
        design_state_feedback(params, "lmi", grid=0)
    with pytest.raises(ArgumentError, match=r"starts\[0\] must have the gain's shape \(1, 4\), got \(2, 2\)"):
        design_state_feedback(params, "spectral", starts=[np.ones((2, 2))], max_evaluations=5)
