"""Hermite histories: exact on cubics (the interpolant's defining property)."""

import numpy as np
import pytest

from stickslip_ctrl.integrate import HermiteHistory, hermite_interpolate


def cubic(t):
    return 2 * t ** 3 - t ** 2 + 0.5 * t - 3, 6 * t ** 2 - 2 * t + 0.5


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
