"""The compiled-loop helpers of stickslip_ctrl._numba_views: borrowed views and functions compiled
without reference counts."""

import numba as nb
import numpy as np
import pytest

from stickslip_ctrl._numba_views import borrowed, keep_alive, without_refcounts


@without_refcounts
def _weighted_tail_sum(a, start):
    view = a[start:]  # a view needs no runtime
    total = 0.0
    for i in range(view.shape[0]):
        total += (i + 1) * view[i]
    return total


@nb.njit
def _sum_through_a_borrowed_view(a):
    view = borrowed(a)
    total = _weighted_tail_sum(view, 0)
    keep_alive(a)
    return total


def test_a_function_without_refcounts_computes_as_numpy_does():
    a = np.random.default_rng(4).normal(size=50)
    want = float(np.sum(np.arange(1, 41) * a[10:]))
    assert _weighted_tail_sum(a, 10) == pytest.approx(want, rel=1e-13)
    assert _sum_through_a_borrowed_view(a) == pytest.approx(float(np.sum(np.arange(1, 51) * a)), rel=1e-13)


def test_a_function_without_refcounts_may_not_allocate():
    # the safety the kernel relies on: numba refuses an allocation there when it compiles
    @without_refcounts
    def allocates(n):
        return np.zeros(n).sum()

    with pytest.raises(nb.core.errors.TypingError):
        allocates(3)
