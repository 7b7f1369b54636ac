"""The nonsmooth optimiser on problems whose minimiser is known in closed form."""

import math

import numpy as np
import pytest

from stickslip_ctrl.optimize import min_norm_in_hull, minimize_nonsmooth


def max_of_quadratics(x):
    # max of (x1 - 1)^2 + x2^2, (x1 + 1)^2 + x2^2/2 + 0.3 and x1 + 2 x2 - 5: the first two tie at the
    # minimiser, x1 = -0.075 (from (x1 - 1)^2 = (x1 + 1)^2 + 0.3), x2 = 0, value 1.075^2.
    values = [(x[0] - 1) ** 2 + x[1] ** 2, (x[0] + 1) ** 2 + 0.5 * x[1] ** 2 + 0.3, x[0] + 2 * x[1] - 5]
    grads = [np.array([2 * (x[0] - 1), 2 * x[1]]), np.array([2 * (x[0] + 1), x[1]]), np.array([1.0, 2.0])]
    k = int(np.argmax(values))
    return float(values[k]), grads[k]


def companion_abscissa(x):
    # A(x) = [[0, 1], [x - 1, -x]]: characteristic polynomial s^2 + x s + 1 - x. Its spectral
    # abscissa is -x/2 while the roots are complex and grows once they are real, so the minimum
    # is at the double root, x* = 2 sqrt(2) - 2, value 1 - sqrt(2) (not Lipschitz there).
    A = np.array([[0.0, 1.0], [x[0] - 1.0, -x[0]]])
    w, V = np.linalg.eig(A)
    k = int(np.argmax(w.real))
    left = np.linalg.inv(V)[k]
    dA = np.array([[0.0, 0.0], [1.0, -1.0]])
    return float(w[k].real), np.array([np.real(left @ dA @ V[:, k])])


def test_max_of_smooth_functions():
    result = minimize_nonsmooth(max_of_quadratics, [3.0, 2.0], seed=1)
    assert result.value == pytest.approx(1.075**2, abs=1e-8)
    assert np.allclose(result.x, [-0.075, 0.0], atol=1e-5)
    assert result.converged and result.stationarity <= 1e-6


def test_spectral_abscissa_of_a_matrix_family():
    result = minimize_nonsmooth(companion_abscissa, [3.0], seed=0)
    assert result.value == pytest.approx(1 - math.sqrt(2), abs=1e-7)
    assert result.x[0] == pytest.approx(2 * math.sqrt(2) - 2, abs=1e-4)


def test_seeded_runs_are_reproducible():
    a = minimize_nonsmooth(max_of_quadratics, [3.0, 2.0], seed=7)
    b = minimize_nonsmooth(max_of_quadratics, [3.0, 2.0], seed=7)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.history, b.history, equal_nan=True)


def test_min_norm_point_of_a_hull():
    # segment from (1, 1) to (1, -1): the nearest point to 0 is (1, 0), with equal weights
    point, weights = min_norm_in_hull(np.array([[1.0, 1.0], [1.0, -1.0]]))
    assert np.allclose(point, [1.0, 0.0], atol=1e-8)
    assert np.allclose(weights, [0.5, 0.5], atol=1e-8)
    # 0 inside the triangle: the min-norm point is 0
    point, _ = min_norm_in_hull(np.array([[1.0, 0.0], [-1.0, 1.0], [-1.0, -1.0]]))
    assert np.linalg.norm(point) < 1e-6


def test_bad_start():
    with pytest.raises(ValueError, match="x0"):
        minimize_nonsmooth(max_of_quadratics, [np.nan, 1.0])
    with pytest.raises(ValueError, match="not finite at x0"):
        minimize_nonsmooth(lambda x: (math.inf, np.zeros(2)), [0.0, 0.0])
