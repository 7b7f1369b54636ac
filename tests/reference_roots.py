"""An independent check of characteristic roots: the argument principle on det Delta(s).

Used by the tests as a second method beside the Chebyshev collocation of ``stickslip_ctrl.dde``.
The determinant is evaluated in double precision, so near a cluster of roots (a near-multiple
root, where det Delta is tiny and dominated by cancellation) keep the contour clear of it, and
confirm the roots themselves with :func:`refine_root` (40-digit Newton on det Delta).
Every root with ``Re s >= a`` of ``det(s I - A0 - sum_k A_k exp(-s tau_k)) = 0`` satisfies
``|s| <= ||A0||_2 + sum_k ||A_k||_2 exp(-a tau_k)`` (take norms in ``s v = A0 v + ...``), so the
rectangle ``[a, R] x [-R, R]`` with that ``R`` holds all of them; the winding number of det Delta
around its boundary counts them.
"""

import numpy as np


def _det(A0, delays, s):
    M = s[:, None, None] * np.eye(A0.shape[0]) - A0
    for Ak, tau in delays:
        M = M - Ak * np.exp(-s * tau)[:, None, None]
    return np.linalg.det(M)


def _winding(A0, delays, path, max_step=0.3, max_points=2_000_000):
    """Winding number of det Delta along the closed polygon ``path``, refined until no phase step exceeds max_step."""
    t = np.linspace(0.0, 1.0, 4001)
    corners = np.append(path, path[0])
    lengths = np.abs(np.diff(corners))
    cum = np.concatenate([[0.0], np.cumsum(lengths)]) / lengths.sum()

    def point(u):
        k = np.clip(np.searchsorted(cum, u, side="right") - 1, 0, len(path) - 1)
        frac = (u - cum[k]) / (cum[k + 1] - cum[k])
        return corners[k] + frac * (corners[k + 1] - corners[k])

    while True:
        d = _det(A0, delays, point(t))
        steps = np.angle(d[1:] / d[:-1])
        bad = np.abs(steps) > max_step
        if not bad.any():
            return float(np.sum(steps) / (2 * np.pi))
        if t.size > max_points:
            raise RuntimeError("argument principle: the phase does not resolve (a root on the contour?)")
        mids = 0.5 * (t[:-1] + t[1:])[bad]
        t = np.sort(np.concatenate([t, mids]))


def count_roots_right_of(sys, a):
    """The number of characteristic roots of the LinearDDE ``sys`` with ``Re s > a`` (argument principle)."""
    R = np.linalg.norm(sys.A0, 2) + sum(np.linalg.norm(Ak, 2) * np.exp(-a * tau) for Ak, tau in sys.delays) + 1.0
    path = np.array([a - 1j * R, R - 1j * R, R + 1j * R, a + 1j * R])
    winding = _winding(sys.A0, sys.delays, path)
    count = round(winding)
    assert abs(winding - count) < 1e-6, winding
    return count


def refine_root(sys, s0, digits=40):
    """The root of det Delta nearest ``s0`` by Newton (mpmath's findroot) at ``digits`` digits."""
    import mpmath as mp

    with mp.workdps(digits):
        A0 = mp.matrix(sys.A0.tolist())
        terms = [(mp.matrix(Ak.tolist()), mp.mpf(tau)) for Ak, tau in sys.delays]
        eye = mp.eye(sys.dimension)

        def det(s):
            M = s * eye - A0
            for Ak, tau in terms:
                M = M - Ak * mp.exp(-s * tau)
            return mp.det(M)

        return complex(mp.findroot(det, mp.mpc(s0), tol=mp.mpf(10) ** (-digits + 10), maxsteps=200))
