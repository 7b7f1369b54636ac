import math

import numpy as np
import pytest

from stickslip_ctrl import besselink2016
from stickslip_ctrl.analysis import design_model_from_coefficients, torsional_design_model
from stickslip_ctrl.synthesis import paper_gains

#: The reconstructed design-model coefficients (besselink2016's docstring: rho = 10, n omega0 = 24, c = -2.625).
PAPER_C, PAPER_RHO, PAPER_TAU = -2.625, 10.0, 2.0 * math.pi / 24.0

#: Observer gain printed in (50) of the paper (typed once, in the package's paper_gains).
PAPER_G_OPT = paper_gains()["G_spectral"]
#: State-feedback gain printed in (50); it reproduces the paper's abscissa only as R_fb = -F_opt x.
PAPER_F_OPT = -paper_gains()["F_spectral"]


@pytest.fixture
def design_model():
    return design_model_from_coefficients(PAPER_C, PAPER_RHO, PAPER_TAU)


@pytest.fixture(scope="session")
def params():
    """The default parameter set."""
    return besselink2016()


@pytest.fixture(scope="session")
def model(params):
    """Its torsional design model, from the averaging analysis (cached)."""
    return torsional_design_model(params)


@pytest.fixture(scope="session")
def lmi_design(params):
    """Theorem 1 state feedback for the default parameters."""
    from stickslip_ctrl import design_state_feedback

    return design_state_feedback(params, "lmi")


@pytest.fixture(scope="session")
def output_design(params):
    """Spectral state feedback and observer for the default parameters (about a minute)."""
    from stickslip_ctrl import design_output_feedback

    return design_output_feedback(params)


def lowest_abscissa_nearby(abscissa_of, gain, limit, seed, count=40, relative_step=1e-3):
    """The lowest ``abscissa_of(trial)`` over ``count`` random gains at ``relative_step x limit``
    from ``gain``, each put back onto the bound ``||trial||_F <= limit`` (a local-optimality probe)."""
    rng = np.random.default_rng(seed)
    lowest = np.inf
    for _ in range(count):
        step = rng.normal(size=gain.shape)
        trial = gain + relative_step * limit * step / np.linalg.norm(step)
        if np.linalg.norm(trial) > limit:
            trial *= limit / np.linalg.norm(trial)  # feasible: back onto the bound
        lowest = min(lowest, abscissa_of(trial))
    return lowest
