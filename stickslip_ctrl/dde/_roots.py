"""What a root search returns: :class:`CharacteristicRoots`, :class:`AbscissaGradient`, and their set operations."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import NumericalError
from . import counting

# Refined roots closer than this (relative) are one root, counted with multiplicity.
_MERGE_TOL = 1e-6


class SpectrumConvergenceError(NumericalError):
    """The collocation did not converge within ``max_nodes``; ``.partial`` holds the last result."""

    def __init__(self, message: str, partial: CharacteristicRoots | None):
        super().__init__(message)
        self.partial = partial


@dataclass(frozen=True)
class CharacteristicRoots:
    """Characteristic roots of a linear DDE, rightmost first.

    Attributes
    ----------
    roots : complex array
        Newton-refined roots, sorted by decreasing real part (then decreasing imaginary part).
    residuals : float array
        Relative residual of each root (see the module docstring).
    multiplicities : int array
        How many collocation eigenvalues refined onto each root (the algebraic
        multiplicity for a well-resolved root).
    nodes : int
        Chebyshev degree ``N`` of the final collocation (``N + 1`` nodes; 0 for an ODE).
    discarded : complex array
        Collocation eigenvalues that were not confirmed as roots (Newton did not converge to
        a small residual near them): spurious eigenvalues of the discretisation.
    right_vectors, left_vectors : complex arrays, shape (len(roots), d)
        Unit null vectors: ``Delta(s) v = 0`` and ``w^H Delta(s) = 0``.
    collocation_errors : float array
        Relative distance from each root to its collocation eigenvalue before refinement:
        how far the discretisation was from converged for that root.
    resolved : bool array
        True where Newton converged quadratically or the root was resolved from its cluster's
        contour moments; False where Newton stopped on rounding noise (an ill-conditioned root:
        accurate only to about its residual times its condition number).
    count_certificate : RootCount or None
        The independent count that certifies the roots complete (``complete=True``): how many roots
        lie right of its ``real_min``, found by the argument principle. ``None`` when not counted.
    frequency_windows : int
        How many collocations of the frequency-shifted equation completed the roots at high
        frequencies (0: the plain collocation of degree ``nodes`` found them all).
    """

    roots: np.ndarray
    residuals: np.ndarray
    multiplicities: np.ndarray
    nodes: int
    discarded: np.ndarray
    right_vectors: np.ndarray
    left_vectors: np.ndarray
    collocation_errors: np.ndarray
    resolved: np.ndarray
    count_certificate: counting.RootCount | None = None
    frequency_windows: int = 0

    @property
    def abscissa(self) -> float:
        """Real part of the rightmost root."""
        return float(self.roots[0].real)


#: the fields of :class:`CharacteristicRoots` with one entry per root
_ROOT_FIELDS = (
    "roots",
    "residuals",
    "multiplicities",
    "right_vectors",
    "left_vectors",
    "collocation_errors",
    "resolved",
)


@dataclass(frozen=True)
class AbscissaGradient:
    """Spectral abscissa of a closed loop and its gradient with respect to the gain.

    ``gradient[i, j]`` is ``d abscissa / d gain[i, j]``, valid where the rightmost root
    (or conjugate pair) is simple; ``root`` is that root (the one with ``Im >= 0``).

    Attributes
    ----------
    abscissa : float
        The spectral abscissa.
    gradient : ndarray
        Its gradient in the gain.
    root : complex
        The rightmost root.
    nodes : int
        The collocation degree that resolved it.
    """

    abscissa: float
    gradient: np.ndarray
    root: complex
    nodes: int


def _restrict(result: CharacteristicRoots, real_min: float | None, count: int | None) -> CharacteristicRoots:
    """The roots of ``result`` that the caller asked for."""
    keep = np.ones(result.roots.size, bool)
    if real_min is not None:
        keep &= result.roots.real >= real_min
    idx = np.flatnonzero(keep)
    if count is not None:
        idx = idx[:count]
    return dataclasses.replace(result, **{name: getattr(result, name)[idx] for name in _ROOT_FIELDS})


def _united(a: CharacteristicRoots, b: CharacteristicRoots) -> CharacteristicRoots:
    """The roots of ``a`` and those of ``b`` not already among them (within ``_MERGE_TOL``), sorted."""
    new = np.array([not np.any(np.abs(a.roots - s) <= _MERGE_TOL * (1.0 + abs(s))) for s in b.roots], bool)
    joined = {name: np.concatenate([getattr(a, name), getattr(b, name)[new]]) for name in _ROOT_FIELDS}
    order = np.lexsort((-joined["roots"].imag, -joined["roots"].real))
    return dataclasses.replace(
        a,
        discarded=np.concatenate([a.discarded, b.discarded]),
        **{name: value[order] for name, value in joined.items()},
    )


def _found(result: CharacteristicRoots, region: counting.RootCount) -> int:
    """Roots of ``result`` (with multiplicity) in the counted region."""
    return int(result.multiplicities[result.roots.real >= region.real_min].sum())


def _same_roots(a: np.ndarray, b: np.ndarray, rel: float) -> bool:
    """Same number of roots, each of ``b`` within ``rel`` (relative) of one of ``a`` and vice versa."""
    if a.size != b.size or a.size == 0:
        return False
    dist = np.abs(a[:, None] - b[None, :]) / (1.0 + np.abs(a)[:, None])
    return bool(np.all(dist.min(axis=0) <= rel) and np.all(dist.min(axis=1) <= rel))
