"""Hermite histories: exact on cubics (the interpolant's defining property)."""

import numpy as np
import pytest

from stickslip_ctrl.integrate import HermiteHistory, hermite_interpolate


def cubic(t):
    return 2 * t**3 - t**2 + 0.5 * t - 3, 6 * t**2 - 2 * t + 0.5


def test_vectorised_interpolant_is_exact_on_a_cubic():
    t = np.array([-2.0, -1.3, -0.4, 0.0])
    x, dx = cubic(t)
    at = np.linspace(-2.0, 0.0, 37)
    value, slope = hermite_interpolate(t, x, dx, at)
    assert np.allclose(value, cubic(at)[0], atol=1e-12)
    assert np.allclose(slope, cubic(at)[1], atol=1e-11)


def test_scalar_history_matches_and_guards_its_range():
    history = HermiteHistory()
    for s in (-2.0, -1.3, -0.4, 0.0):
        history.append(s, *cubic(s))
    for s in (-1.9, -0.7, -0.01):
        assert history(s) == pytest.approx(cubic(s)[0], abs=1e-12)
    with pytest.raises(ValueError, match="no history"):
        history(-3.0)
    with pytest.raises(ValueError, match="after its last sample"):
        history(0.5)
    with pytest.raises(ValueError, match="must not decrease"):
        history.append(-1.0, 0.0, 0.0)


# ---------------------------------------------------------------------------------------------
# solve_linear_dde: generic RK4 for a LinearDDE
# ---------------------------------------------------------------------------------------------


def _scalar_delay():
    from stickslip_ctrl.dde import LinearDDE

    return LinearDDE(np.zeros((1, 1)), [(-np.eye(1), 1.0)])


def test_method_of_steps_from_a_constant_history_is_reproduced_exactly():
    # x' = -x(t - 1), x = 1 before 0: x = 1 - t, then 1 - t + (t-1)^2/2, then - (t-2)^3/6: cubics,
    # which RK4 with a cubic Hermite history integrates exactly (up to rounding)
    from stickslip_ctrl.integrate import solve_linear_dde

    sol = solve_linear_dde(_scalar_delay(), 3.0, [1.0], step=0.05)
    t = sol.t
    exact = np.where(
        t <= 1, 1 - t, np.where(t <= 2, 1 - t + (t - 1) ** 2 / 2, 1 - t + (t - 1) ** 2 / 2 - (t - 2) ** 3 / 6)
    )
    assert np.max(np.abs(sol.x[:, 0] - exact)) < 1e-13


def test_fourth_order_against_the_method_of_steps_for_a_smooth_history():
    # history sin(t): on [0, 1] x = cos(t - 1) - cos(1); on [1, 2] x = 1 - cos 1 - sin(t - 2) - sin 1 + cos(1)(t - 1)
    from stickslip_ctrl.integrate import solve_linear_dde

    def exact(t):
        return np.where(
            t <= 1, np.cos(t - 1) - np.cos(1), 1 - np.cos(1) - np.sin(t - 2) - np.sin(1) + np.cos(1) * (t - 1)
        )

    errors = []
    for h in (0.1, 0.05, 0.025):
        sol = solve_linear_dde(_scalar_delay(), 2.0, lambda t: np.array([np.sin(t)]), step=h)
        errors.append(np.max(np.abs(sol.x[:, 0] - exact(sol.t))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[-1] < 1e-7 and np.all(orders > 3.7)
    # the dense output between grid points, to the same order
    t = np.linspace(0.0, 2.0, 37)
    assert np.max(np.abs(sol(t)[:, 0] - exact(t))) < 1e-7


def test_several_delays_converge_at_fourth_order_on_a_common_grid_and_second_order_off_it():
    from stickslip_ctrl.dde import LinearDDE
    from stickslip_ctrl.integrate import default_step, solve_linear_dde

    rng = np.random.default_rng(3)
    A0, A1, A2 = (rng.normal(size=(3, 3)) for _ in range(3))
    history = lambda t: np.array([np.cos(t), 1.0 + t, np.exp(t)])  # noqa: E731

    def orders(tau2, counts):
        sys = LinearDDE(A0, [(A1, 0.7), (A2, tau2)])
        reference = solve_linear_dde(sys, 4.0, history, step=0.7 / 6400)
        errors = [
            np.max(np.abs(solve_linear_dde(sys, 4.0, history, step=0.7 / n)(3.5) - reference(3.5))) for n in counts
        ]
        return np.log2(np.array(errors[:-1]) / np.array(errors[1:])) / np.log2(counts[1] / counts[0]), sys

    # 1.4 = 2 x 0.7: every kink on the grid
    on_grid, sys = orders(1.4, [100, 200, 400])
    assert np.all(on_grid > 3.7)
    assert 1.4 / default_step(sys) == pytest.approx(round(1.4 / default_step(sys)), abs=1e-6)
    # 1.3: the kink at t = 1.3 falls inside a step (at the same fraction of it for n = 100 and 800)
    off_grid, _ = orders(1.3, [100, 800])
    assert off_grid[0] > 1.8


def test_without_delays_it_is_the_matrix_exponential_and_the_input_enters_through_B():
    from scipy.linalg import expm

    from stickslip_ctrl.dde import LinearDDE
    from stickslip_ctrl.integrate import solve_linear_dde

    A = np.array([[0.0, 1.0], [-4.0, -0.4]])
    x0 = np.array([1.0, 0.0])
    sol = solve_linear_dde(LinearDDE(A, []), 5.0, x0, step=0.005)
    assert np.allclose(sol.x[-1], expm(A * sol.t[-1]) @ x0, atol=1e-10)
    # x' = -x + cos t from 0: x = (cos t + sin t - exp(-t)) / 2
    forced = LinearDDE(-np.eye(1), [], B=np.ones((1, 1)))
    sol = solve_linear_dde(forced, 6.0, [0.0], u=lambda t: np.array([np.cos(t)]), step=0.01)
    exact = (np.cos(sol.t) + np.sin(sol.t) - np.exp(-sol.t)) / 2
    assert np.max(np.abs(sol.x[:, 0] - exact)) < 1e-9


def test_a_batch_equals_its_single_runs_and_decays_at_the_spectral_abscissa(design_model):
    from stickslip_ctrl.dde import spectral_abscissa
    from stickslip_ctrl.integrate import solve_linear_dde
    from stickslip_ctrl.synthesis import paper_gains

    closed = design_model.with_state_feedback(paper_gains()["F_spectral"])  # alpha = -1.30
    histories = [np.array([1.0, 0.0, 0.0, 0.0]), lambda t: np.array([0.0, np.cos(t), 0.1 * t, 0.0])]
    batch = solve_linear_dde(closed, 20.0, histories)
    for k, history in enumerate(histories):
        alone = solve_linear_dde(closed, 20.0, history)
        assert np.max(np.abs(batch.x[k] - alone.x)) <= 1e-12
    assert batch.x.shape == (2, batch.t.size, 4) and batch(np.array([1.0, 2.0])).shape == (2, 2, 4)
    # the envelope decays like exp(alpha t): compare the logarithmic slope of the norm late on
    norm = np.linalg.norm(batch.x[0], axis=1)
    late = batch.t > 10.0
    peaks = [np.max(norm[late & (batch.t >= a) & (batch.t < a + 2.5)]) for a in (10.0, 17.5)]
    rate = np.log(peaks[1] / peaks[0]) / 7.5
    assert rate == pytest.approx(spectral_abscissa(closed), abs=0.1)


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(t_end=0.0), ValueError, "t_end"),
        (dict(history=[1.0, 2.0]), ValueError, "history"),
        (dict(step=2.0), ValueError, "shortest delay"),
        (dict(u=lambda t: np.ones(1)), ValueError, "input matrix B"),
        (dict(u=3.0), TypeError, "callable"),
        (dict(history=lambda t: np.array([np.nan])), ValueError, "finite"),
    ],
)
def test_solve_linear_dde_rejects_bad_input(kwargs, error, message):
    from stickslip_ctrl.integrate import solve_linear_dde

    arguments = dict(sys=_scalar_delay(), t_end=1.0, history=[1.0]) | kwargs
    with pytest.raises(error, match=message):
        solve_linear_dde(**arguments)


def test_the_compiled_history_reproduces_cubics_and_derivative_jumps():
    # Cubic Hermite interpolation is exact for cubics (a closed form): two signals sampled on an
    # uneven grid with their exact slopes; the second has a slope jump at t = 1 (|t - 1| + t^3),
    # stored as different left and right slopes.
    from stickslip_ctrl.integrate.hermite_numba import (
        TIME,
        compact,
        grown,
        hermite_jet,
        hermite_value,
        left_slope_column,
        locate,
        new_history,
        right_slope_column,
        value_column,
    )

    times = np.array([0.0, 0.3, 0.45, 1.0, 1.2, 1.9, 2.5])
    signals = [
        (lambda t: 1 - 2 * t + 0.5 * t**2 - t**3, lambda t, side=0: -2 + t - 3 * t**2),
        (lambda t: abs(t - 1) + t**3, lambda t, side=0: np.sign(t - 1 if t != 1 else side) + 3 * t**2),
    ]
    H = new_history(10, len(signals))
    for i, t in enumerate(times):
        H[i, TIME] = t
        for c, (f, df) in enumerate(signals):
            H[i, value_column(c)] = f(t)
            H[i, left_slope_column(c)] = df(t, side=-0.5)  # the limit from the left
            H[i, right_slope_column(c)] = df(t, side=0.5)
    count = len(times)
    queries = np.random.default_rng(5).uniform(0.0, 2.5, 200)
    for s in queries:
        i = locate(H, count, s, 0)
        assert times[i] <= s <= times[i + 1]
        for c, (f, df) in enumerate(signals):
            value, slope, _ = hermite_jet(H, i, c, s)
            assert hermite_value(H, i, c, s) == pytest.approx(f(s), abs=1e-12)
            assert value == pytest.approx(f(s), abs=1e-12) and slope == pytest.approx(df(s), abs=1e-11)
    # compaction and growth keep every sample that stays
    G = grown(H, count, 20)
    kept = compact(G, count, 3)
    assert G.shape == (20, H.shape[1]) and kept == count - 3
    np.testing.assert_array_equal(G[:kept], H[3:count])


def test_the_compiled_history_second_derivative_and_its_bound():
    # On a cubic the Hermite interpolant is the cubic itself (a closed form), so the jet's second
    # derivative is 1 - 6 t and, on each interval, the bound is the larger |1 - 6 t| at its ends.
    from stickslip_ctrl.integrate.hermite_numba import (
        TIME,
        hermite_curvature_bound,
        hermite_jet,
        left_slope_column,
        locate,
        new_history,
        right_slope_column,
        value_column,
    )

    times = np.array([-1.0, -0.2, 0.1, 0.7, 1.6])
    H = new_history(8, 1)
    H[:5, TIME] = times
    H[:5, value_column(0)] = 2 + 0.5 * times**2 - times**3
    H[:5, left_slope_column(0)] = H[:5, right_slope_column(0)] = times - 3 * times**2
    for s in np.random.default_rng(9).uniform(-1.0, 1.6, 100):
        i = locate(H, 5, s, 0)
        value, slope, curvature = hermite_jet(H, i, 0, s)
        assert value == pytest.approx(2 + 0.5 * s**2 - s**3, abs=1e-12)
        assert slope == pytest.approx(s - 3 * s**2, abs=1e-11)
        assert curvature == pytest.approx(1 - 6 * s, abs=1e-10)
    for i in range(4):
        ends = np.abs(1 - 6 * times[i : i + 2])
        assert hermite_curvature_bound(H, i, 0) == pytest.approx(ends.max(), rel=1e-12)
