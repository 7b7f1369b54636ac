"""Chebyshev points, differentiation and barycentric interpolation on an interval.

Generic numerical building blocks (Trefethen, *Spectral Methods in MATLAB*, ch. 6;
Berrut & Trefethen, SIAM Review 46, 2004). Nothing here knows about delays or drilling.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..errors import ArgumentError

__all__ = ["chebyshev_points", "differentiation_matrix", "barycentric_row"]


@lru_cache(maxsize=64)
def _unit_chebyshev(N: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points ``cos(j pi/N)`` on [-1, 1] (j = 0..N, descending), D and barycentric weights."""
    if N < 1:
        raise ArgumentError(f"N must be >= 1, got {N}")
    j = np.arange(N + 1)
    x = np.cos(np.pi * j / N)
    c = np.where((j == 0) | (j == N), 2.0, 1.0) * (-1.0) ** j
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))  # negative-sum trick for the diagonal
    w = (-1.0) ** j * np.where((j == 0) | (j == N), 0.5, 1.0)
    for arr in (x, D, w):
        arr.setflags(write=False)
    return x, D, w


def chebyshev_points(N: int, a: float, b: float) -> np.ndarray:
    """The N+1 Chebyshev extreme points on [a, b], from ``b`` down to ``a``.

    Parameters
    ----------
    N : int
        The degree (N + 1 points).
    a, b : float
        The interval.

    Returns
    -------
    ndarray, shape (N + 1,)
    """
    x, _, _ = _unit_chebyshev(N)
    return a + (b - a) * (x + 1.0) / 2.0


def differentiation_matrix(N: int, a: float, b: float) -> np.ndarray:
    """Spectral differentiation matrix on the points of :func:`chebyshev_points`.

    Parameters
    ----------
    N : int
        The degree.
    a, b : float
        The interval.

    Returns
    -------
    ndarray, shape (N + 1, N + 1)
    """
    _, D, _ = _unit_chebyshev(N)
    return D * (2.0 / (b - a))


def barycentric_row(N: int, a: float, b: float, t: float) -> np.ndarray:
    """Values at ``t`` of the N+1 Lagrange basis polynomials on the Chebyshev points of [a, b].

    Parameters
    ----------
    N : int
        The degree.
    a, b : float
        The interval.
    t : float
        The evaluation point.

    Returns
    -------
    ndarray, shape (N + 1,)
    """
    x, _, w = _unit_chebyshev(N)
    nodes = a + (b - a) * (x + 1.0) / 2.0
    diff = t - nodes
    hit = np.flatnonzero(np.abs(diff) <= 1e-15 * max(1.0, abs(b - a)))
    if hit.size:
        row = np.zeros(N + 1)
        row[hit[0]] = 1.0
        return row
    q = w / diff
    return q / q.sum()
