"""Industrial baselines: their rules on the lumped model, and their linear loops checked independently."""

import numpy as np
import pytest

from stickslip_ctrl.baselines import best_pi, industrial_baselines, lumped_equivalents
from stickslip_ctrl.dde import characteristic_roots, spectral_abscissa
from stickslip_ctrl.rig import example_rig
from stickslip_ctrl.simulate import MEASUREMENT_OUTPUTS
from stickslip_ctrl.verdict import controller_abscissa, controller_loop


@pytest.fixture(scope="module")
def baselines(model):
    return industrial_baselines(model)


@pytest.mark.parametrize("name", ["SoftSpeed PI", "best PI"])
def test_a_pi_loop_is_the_static_gain_on_the_top_drive_angle(baselines, model, name):
    # the PI with its integrator state (5 states, the neutral rotation root left out) against the
    # static gain F = [0, 0, -ki, -kp] on the 4-state design model: the integrated speed error is theta
    gains = baselines[name].gains
    static = spectral_abscissa(model.system.with_state_feedback([[0.0, 0.0, -gains["k_i"], -gains["k_p"]]]))
    result = controller_abscissa(model, baselines[name].controller)
    assert result.neutral_rotation
    assert result.abscissa == pytest.approx(static, abs=1e-8)


def _transfer_residual(model, law, s):
    """``1 - K(s) P(s)``, relative: the loop's characteristic function from the two transfer functions."""
    A1, tau = model.system.delays[0]
    plant = s * np.eye(4) - model.system.A0 - A1 * np.exp(-s * tau)
    P = MEASUREMENT_OUTPUTS @ np.linalg.solve(plant, model.system.B)  # m / u, 3 x 1
    K = law.D + law.C @ np.linalg.solve(s * np.eye(law.states) - law.A, law.B)  # u / m, 1 x 3
    KP = (K @ P).item()
    return abs(1.0 - KP) / (1.0 + abs(KP))


@pytest.mark.parametrize("name", ["soft torque", "Z-Torque"])
def test_torque_feedback_roots_solve_the_transfer_function_loop(baselines, model, name):
    # the rightmost roots of the augmented LinearDDE solve 1 = K(s) P(s), built from the plant's
    # and the controller's transfer functions instead (a second construction of the loop)
    law = baselines[name].controller
    roots = characteristic_roots(controller_loop(model, law), count=4).roots
    roots = roots[np.abs(roots) > 1e-6]  # not the neutral rotation root, where P has its pole
    assert roots[0].real == pytest.approx(controller_abscissa(model, law).abscissa, abs=1e-10)
    for s in roots[:2]:
        assert _transfer_residual(model, law, s) < 1e-9


def test_no_pi_stabilises_the_default_design_model(model, baselines):
    # a finer grid than best_pi's start (31 x 31 over the same decades) finds nothing lower than its optimum
    best = baselines["best PI"].gains
    grid = np.logspace(-2, 3, 31)
    lowest = min(
        spectral_abscissa(model.system.with_state_feedback([[0.0, 0.0, -ki, -kp]]), complete=False)
        for kp in grid
        for ki in grid
    )
    assert best["abscissa"] <= lowest + 1e-9
    assert best["abscissa"] > 0.0  # the best PI still leaves the torsional mode unstable
    local = [
        spectral_abscissa(
            model.system.with_state_feedback([[0.0, 0.0, -best["k_i"] * (1 + b), -best["k_p"] * (1 + a)]]),
            complete=False,
        )
        for a in np.linspace(-0.02, 0.02, 5)
        for b in np.linspace(-0.02, 0.02, 5)
    ]
    assert min(local) >= best["abscissa"] - 1e-7


def test_best_pi_is_reproducible(model):
    a, b = best_pi(model, seed=0), best_pi(model, seed=0)
    assert a.gains == b.gains


def test_the_lumped_equivalents_are_those_of_the_si_system():
    # zeta = sqrt(I1 C), omega_s = sqrt(C/I1), J = I2 of the SI rig, in the scaled units of (16)
    rig = example_rig()
    system, model_params = rig.physical, rig.params
    from stickslip_ctrl.analysis import torsional_design_model

    eq = lumped_equivalents(torsional_design_model(model_params))
    t_star = system.time_scale
    assert eq.impedance == pytest.approx(np.sqrt(system.I1 * system.C) / (system.C * t_star), rel=1e-12)
    assert eq.stick_slip_frequency == pytest.approx(np.sqrt(system.C / system.I1) * t_star, rel=1e-12)
    assert eq.top_drive_inertia == pytest.approx(system.I2 / system.I1, rel=1e-12)


def test_every_baseline_names_its_source_and_rule(baselines):
    assert list(baselines) == ["stiff speed loop", "SoftSpeed PI", "soft torque", "Z-Torque", "best PI"]
    for b in baselines.values():
        assert b.source and b.rule and b.gains
