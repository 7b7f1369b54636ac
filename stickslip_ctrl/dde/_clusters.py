"""Near-multiple roots: clusters resolved by contour moments, and the confirmation of collocated roots."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from . import _confirm, _newton
from ._collocation import _among, _Prepared
from ._roots import _MERGE_TOL, CharacteristicRoots

# Roots this close (relative) form a cluster: a near-multiple root, which Newton resolves only to
# about sqrt(tol) one by one while the cluster's mean is as accurate as a simple root.
_CLUSTER_RADIUS = 1e-4


# Points on the circle around a cluster for its contour moments (the trapezoidal rule converges
# geometrically, with ratio sqrt(cluster size / distance to the nearest other root)); a moment of
# order zero farther than _COUNT_SLACK from an integer means a root sits too close to the circle.
_CLUSTER_POINTS = 32


_COUNT_SLACK = 1e-3


def _circle_weights(prep: _Prepared, center: complex, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit-circle nodes ``w_j`` and trapezoidal weights of ``(1 / 2 pi i) \\oint f h ds`` on
    ``|s - center| = radius`` (``h`` the log-derivative of det Delta): the integral is ``sum_j f_j weights_j``."""
    w = np.exp(2j * np.pi * (np.arange(_CLUSTER_POINTS) + 0.5) / _CLUSTER_POINTS)
    with np.errstate(all="ignore"):
        weights = prep.log_derivative(center + radius * w) * radius * w / _CLUSTER_POINTS
    return w, weights


def _moment_roots(prep: _Prepared, center: complex, radius: float, expected: int) -> np.ndarray | None:
    """The roots inside ``|s - center| = radius`` from contour moments, or None if not ``expected`` many.

    With ``h = (det Delta)'/det Delta`` the power sums of ``w_i = (s_i - center) / radius`` over
    the roots inside are ``(1 / 2 pi i) \\oint w^p h ds`` (the argument principle; Delves & Lyness,
    Math. Comp. 21, 1967), computed by the trapezoidal rule; Newton's identities turn them into a
    polynomial whose roots are the ``w_i``. This resolves a near-multiple root (where Newton
    converges only linearly and each member to about the square root of the rounding level)
    to nearly full precision, and an exact multiple root with its multiplicity.
    """
    w, weights = _circle_weights(prep, center, radius)
    if not np.all(np.isfinite(weights)):
        return None
    sums = [np.sum(weights * w**p) for p in range(expected + 1)]
    if abs(sums[0] - expected) > _COUNT_SLACK:
        return None
    elementary = [1.0 + 0j]
    for m in range(1, expected + 1):  # Newton's identities
        elementary.append(sum((-1) ** (i - 1) * elementary[m - i] * sums[i] for i in range(1, m + 1)) / m)
    coefficients = [(-1) ** m * e for m, e in enumerate(elementary)]
    roots = center + radius * np.roots(coefficients)
    if center.imag == 0.0:  # a cluster on the real axis of a real system: exactly conjugate-symmetric
        roots = _conjugate_symmetric(roots)
    return roots


def _conjugate_symmetric(roots: np.ndarray) -> np.ndarray:
    """``roots`` made closed under conjugation: nearly real ones real, the others as exact pairs.

    The moment polynomial's roots come in conjugate pairs up to rounding, and an odd number of them
    is real; the real ones are paired with themselves, the others upper with lower by real part.
    """
    n = roots.size
    order = np.argsort(np.abs(roots.imag))
    real = order[: n % 2] if n % 2 else order[:0]
    rest = order[n % 2 :]
    # among the rest, a pair whose imaginary parts are both rounding-small is a real pair
    tiny = 1e-10 * (1.0 + np.abs(roots[rest]))
    real = np.concatenate([real, rest[np.abs(roots[rest].imag) <= tiny]])
    complex_ = rest[np.abs(roots[rest].imag) > tiny]
    upper = complex_[roots[complex_].imag > 0]
    lower = complex_[roots[complex_].imag < 0]
    if upper.size != lower.size:  # not conjugate-symmetric even roughly: leave it
        return roots
    upper = upper[np.argsort(roots[upper].real)]
    lower = lower[np.argsort(roots[lower].real)]
    pairs = 0.5 * (roots[upper] + roots[lower].conj())
    return np.concatenate([roots[real].real + 0j, pairs, pairs.conj()])


def _checked_multiples(prep: _Prepared, result: CharacteristicRoots) -> CharacteristicRoots:
    """Merged roots (multiplicity > 1) checked by the argument principle on circles around them.

    Several collocation eigenvalues can refine onto one point of a near-multiple root: onto one
    member (whose partner is then counted twice), or, from real starts, onto the real centre of a
    close complex pair (where ``det Delta`` is tiny but not zero). The number of roots inside a
    circle of radius ten times the merge tolerance (at most half the distance to the nearest other
    root) is the true multiplicity; if it is zero, the point is no root, and the circle is widened
    (tenfold, up to a hundred times the cluster radius) until
    it holds the merged number of roots, which its contour moments then resolve.
    """
    roots, mult = list(result.roots), list(result.multiplicities)
    changed = False
    for i in np.flatnonzero(result.multiplicities > 1):
        others = np.abs(np.delete(result.roots, i) - result.roots[i])
        limit = _CLUSTER_RADIUS * (1.0 + abs(result.roots[i]))
        start = 10.0 * _MERGE_TOL * (1.0 + abs(result.roots[i]))  # ten times the merge tolerance
        radius = min(start, 0.5 * float(others.min())) if others.size else start
        counted = _count_inside(prep, result.roots[i], radius)
        if counted is not None and 1 <= counted < mult[i]:
            mult[i], changed = counted, True
        elif counted == 0:
            while counted == 0 and radius < limit * 100.0:
                radius *= 10.0
                counted = _count_inside(prep, result.roots[i], radius)
            split = _moment_roots(prep, complex(result.roots[i]), radius, mult[i]) if counted == mult[i] else None
            if split is not None:
                roots[i], mult[i], changed = list(split), [1] * len(split), True
    if not changed:
        return result
    return _replace_roots(prep, result, roots, mult)


def _count_inside(prep: _Prepared, center: complex, radius: float) -> int | None:
    """Roots inside ``|s - center| = radius`` (argument principle, trapezoidal rule), or None if unclear."""
    inside = complex(np.sum(_circle_weights(prep, center, radius)[1]))
    counted = round(inside.real) if np.isfinite(inside) else None
    return counted if counted is not None and abs(inside - counted) <= 10 * _COUNT_SLACK else None


def _replace_roots(prep: _Prepared, result: CharacteristicRoots, roots: list, mult: list) -> CharacteristicRoots:
    """``result`` with entries replaced (an entry may have become a list of roots), re-sorted."""
    s, m, error = [], [], []
    for entry, k, e in zip(roots, mult, result.collocation_errors, strict=True):
        entries = entry if isinstance(entry, list) else [entry]
        counts = k if isinstance(k, list) else [k]
        s += entries
        m += counts
        error += [e] * len(entries)
    s = np.array(s, dtype=complex)
    order = np.lexsort((-s.imag, -s.real))
    residuals, v, w = prep.vectors(s[order])
    resolved = np.ones(s.size, bool)
    return dataclasses.replace(
        result,
        roots=s[order],
        residuals=residuals,
        multiplicities=np.array(m)[order],
        right_vectors=v,
        left_vectors=w,
        collocation_errors=np.array(error)[order],
        resolved=resolved,
    )


def _refine_clusters(
    prep: _Prepared, eigs: np.ndarray, s: np.ndarray, status: np.ndarray, collocation: np.ndarray
) -> np.ndarray:
    """Replace the Newton values of roots that converged only linearly by their cluster's moment roots.

    ``eigs`` are the refined collocation eigenvalues (closed under conjugation, conjugates exact),
    ``s`` and ``status`` their Newton results, ``collocation`` every collocation eigenvalue (to keep
    the circle clear of other roots). Returns the indices whose roots were replaced.
    """
    slow = np.flatnonzero(((status == _newton.STAGNATED) | (status == _newton.UNFINISHED)) & (eigs.imag >= 0.0))
    if slow.size == 0:
        return slow
    done = np.zeros(eigs.size, bool)
    replaced = np.zeros(eigs.size, bool)
    for i in slow:
        if done[i]:
            continue
        # collocation eigenvalues of a cluster carry errors near the square root of the collocation
        # error; their Newton values lie closer together
        # (and on an ill-conditioned cluster Newton stops wherever rounding noise leaves it): how far
        # Newton moved the eigenvalue measures how far the members may lie apart
        reach = _CLUSTER_RADIUS * (1.0 + abs(eigs[i])) + 4.0 * abs(s[i] - eigs[i])
        near = (np.abs(eigs - eigs[i]) <= reach) | (np.abs(s - s[i]) <= reach)
        if np.count_nonzero(near) < 2:  # an isolated root: Newton's value is as good as it gets
            continue
        near |= _among(eigs, eigs[near].conj())  # a cluster on the real axis holds its conjugates
        members = np.flatnonzero(near)
        center = complex(np.mean(eigs[members]))
        if np.all(_among(eigs[members].conj(), eigs[members])):
            center = complex(center.real, 0.0)  # closed under conjugation: on the real axis exactly
        spread = max(
            float(np.max(np.abs(eigs[members] - center))),
            float(np.max(np.abs(s[members] - center))),
            1e-12 * (1.0 + abs(center)),
        )
        outside = np.abs(collocation - center)
        outside = outside[outside > reach * 2.0]
        distance = float(outside.min()) if outside.size else 1.0 + abs(center)
        radius = math.sqrt(spread * distance)
        done[members] = True
        if not 3.0 * spread <= radius <= distance / 3.0:
            continue
        roots = _moment_roots(prep, center, radius, members.size)
        if roots is None:
            continue
        # members and moment roots are paired in order of imaginary part (then real part)
        order = np.argsort(eigs[members].imag + 1e-3 * eigs[members].real)
        s[members[order]] = roots[np.argsort(roots.imag + 1e-3 * roots.real)]
        replaced[members] = True
        if center.imag > reach:  # the conjugate cluster gets the conjugate roots
            mates = np.flatnonzero(_among(eigs, eigs[members].conj()))
            mates = mates[np.argsort(eigs[mates].imag - 1e-3 * eigs[mates].real)[::-1]]
            s[mates] = s[members[order]].conj()
            done[mates] = replaced[mates] = True
    return np.flatnonzero(replaced)


def _confirmed(
    prep: _Prepared, eigs: np.ndarray, tol: float, N: int, collocation: np.ndarray | None = None
) -> CharacteristicRoots:
    """Refine collocation eigenvalues, keep those that reach the residual, merge duplicates.

    The system is real, so its roots and the collocation eigenvalues come in conjugate pairs:
    only those with ``Im >= 0`` are refined by Newton, and each refined root off the real axis
    brings its conjugate (with conjugate null vectors). Roots on which Newton converged only
    linearly (clusters) are then replaced by their cluster's contour-moment roots.
    """
    upper = np.ascontiguousarray(eigs[eigs.imag >= 0.0], dtype=complex)
    eigs, s, res, status, v, w = prep.refine_mirrored(upper)
    replaced = _refine_clusters(prep, eigs, s, status, eigs if collocation is None else collocation)
    resolved = status == _newton.CONVERGED
    if replaced.size:
        res[replaced], v[replaced], w[replaced] = prep.vectors(s[replaced])
        resolved[replaced] = True
    roots, residuals, mult, v, w, errors, resolved, discarded = _confirm.merged(
        eigs, s, res, v, w, resolved, tol, _MERGE_TOL
    )
    merged = CharacteristicRoots(
        roots=roots,
        residuals=residuals,
        multiplicities=mult,
        nodes=N,
        discarded=discarded,
        right_vectors=v,
        left_vectors=w,
        collocation_errors=errors,
        resolved=resolved,
    )
    return _checked_multiples(prep, merged)


def _cluster_means(roots: np.ndarray, multiplicities: np.ndarray) -> list[tuple[complex, int]]:
    """(multiplicity-weighted mean, total multiplicity) of each cluster of ``roots`` (``_CLUSTER_RADIUS``)."""
    clusters: list[list[int]] = []
    for i, r in enumerate(roots):
        for members in clusters:
            if abs(r - roots[members[0]]) <= _CLUSTER_RADIUS * (1.0 + abs(roots[members[0]])):
                members.append(i)
                break
        else:
            clusters.append([i])
    out = []
    for members in clusters:
        weights = multiplicities[members].astype(float)
        out.append((complex(np.sum(roots[members] * weights) / weights.sum()), int(weights.sum())))
    return out


def _with_cluster_mates(confirmed: CharacteristicRoots, selected: CharacteristicRoots) -> tuple[np.ndarray, np.ndarray]:
    """(roots, multiplicities) of the confirmed roots that are selected or share a cluster with one.

    A selection by count can cut a cluster (a near-double root) in two; the cluster test needs it whole.
    """
    if selected.roots.size == 0:
        return selected.roots, selected.multiplicities
    dist = np.abs(confirmed.roots[:, None] - selected.roots[None, :])
    keep = np.any(dist <= _CLUSTER_RADIUS * (1.0 + np.abs(selected.roots))[None, :], axis=1)
    return confirmed.roots[keep], confirmed.multiplicities[keep]


def _same_clusters(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray], rel: float) -> bool:
    """The same clusters (mean within ``rel``, same total multiplicity) in both ``(roots, multiplicities)``.

    The test of convergence for near-multiple roots: their members move from one degree to the
    next by about sqrt(tol), their mean does not.
    """
    ca, cb = _cluster_means(*a), _cluster_means(*b)
    if len(ca) != len(cb) or not ca:
        return False
    for mean, mult in ca:
        if not any(m == mult and abs(mean - other) <= rel * (1.0 + abs(mean)) for other, m in cb):
            return False
    return True
