"""Observer gains that put four roots of the error equation (45) on one vertical line, at least gain.

Why. The observer abscissa ``beta(G)`` of (47) is minimised on the gain bound (49) where four roots
share the rightmost real part, close to a quadruple root. There ``beta`` grows like the fourth
root of a perturbation, and local descents stall at points that differ from start to start (on
the default model they ended between -5.9 and -8.4 for seeds 0-9). This module builds that
configuration directly, which gives a start that does not depend on a seed.

How. For the torsional design model (34) with the surface outputs (38),

    A0 = [[0, 1, 0, 0], [-(1 + c), 0, 1, 0], [0, 0, 0, 1], [k, 0, -k, 0]],  A1 = c e2 e1^T,
    C = [e3, e4]^T  (k = 1/rho),

the characteristic function of ``e' = (A0 - G C) e + A1 e(t - tau)`` is (1-based gain entries)

    chi(s) = (s^2 + 1 + c - c e^{-s tau}) P(s) + k R(s),
    P(s) = s^2 + p1 s + p0,  p1 = G31 + G42,  p0 = G31 G42 + u (k + G41),  u = 1 - G32,
    R(s) = r2 s^2 + r1 s + r0,  r2 = G12,  r1 = u G11 + G12 G31 + G22,  r0 = u G21 + G22 G31 - u,

that is ``chi(s) = s^4 + p1 s^3 + c2 s^2 + c1 s + c0 - c e^{-s tau} (s^2 + p1 s + p0)`` with
``c2 = p0 + 1 + c + k r2``, ``c1 = (1 + c) p1 + k r1``, ``c0 = (1 + c) p0 + k r0``: affine in the
five coefficients ``(p1, p0, c2, c1, c0)``, which are all the eight gains can change.

* Four prescribed roots ``sigma +- i w1``, ``sigma +- i w2`` are four real linear conditions on
  the coefficients; given ``p1`` they fix ``(p0, c2, c1, c0)``.
* The gains with given coefficients form a two-parameter family, ``(u, G31)``; the rest follow,
  ``(G11, G21, G22)`` as the least-norm solution of its two linear equations.
* The least gain norm over ``(p1, u, G31)`` is found by BFGS, and ``sigma`` is lowered (by steps,
  then bisection) until it reaches the gain limit.
* The prescribed roots must be the rightmost ones; the result says whether they are.

The spacings ``w1, w2`` keep the four roots apart: a quadruple root (``w -> 0``) needs slightly
less gain (319.35 against 319.41 at ``sigma = -8`` on the defaults) but is too ill-conditioned
for a root finder to certify.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from .._checks import check_real
from ..dde import LinearDDE, SpectrumConvergenceError, spectral_abscissa
from ..errors import ArgumentError, ArgumentTypeError

__all__ = [
    "TorsionalObserverStructure",
    "torsional_observer_structure",
    "AssignedObserver",
    "assigned_observer_gain",
    "least_norm_observer_gain",
]

#: imaginary parts of the four assigned roots ``sigma +- i w``
DEFAULT_SPACING = (0.05, 0.15)
#: step of ``sigma`` while the least norm stays below the limit, and the bisection's tolerance
_SIGMA_STEP, _SIGMA_TOL = 1.0, 1e-4
#: the assigned roots count as rightmost when the spectral abscissa is within this of ``sigma``
_DOMINANCE_TOL = 1e-6
#: least-norm gains are sought from these ``(u, G31)`` when nothing nearer is known
_FIBRE_STARTS = tuple((u, v) for u in (-3.0, -1.0, 1.0, 3.0) for v in (-5.0, 0.0, 5.0))


@dataclass(frozen=True)
class TorsionalObserverStructure:
    """``c``, ``k = 1/rho`` and ``tau`` of a design model with the structure of (34), (38).

    Attributes
    ----------
    c : float
        The coefficient of the delayed term.
    k : float
        ``1/rho``.
    tau : float
        The delay.
    """

    c: float
    k: float
    tau: float


def torsional_observer_structure(sys: LinearDDE) -> TorsionalObserverStructure | None:
    """The structure of (34), (38) read from ``sys``, or None when ``sys`` does not have it.

    Parameters
    ----------
    sys : LinearDDE

    Returns
    -------
    TorsionalObserverStructure or None

    Raises
    ------
    ArgumentTypeError
        ``sys`` is not a ``LinearDDE``.
    """
    if not isinstance(sys, LinearDDE):
        raise ArgumentTypeError(f"sys must be a LinearDDE, got {type(sys).__name__}")
    if sys.dimension != 4 or len(sys.delays) != 1 or sys.C is None or sys.C.shape != (2, 4):
        return None
    ((A1, tau),) = sys.delays
    c, k = float(A1[1, 0]), float(sys.A0[3, 0])
    A0 = np.array([[0, 1, 0, 0], [-(1 + c), 0, 1, 0], [0, 0, 0, 1], [k, 0, -k, 0]], float)
    delayed = np.zeros((4, 4))
    delayed[1, 0] = c
    if not (
        np.array_equal(sys.A0, A0)
        and np.array_equal(A1, delayed)
        and np.array_equal(sys.C, np.eye(4)[2:])
        and k != 0.0
        and c != 0.0
    ):
        return None
    return TorsionalObserverStructure(c=c, k=k, tau=float(tau))


def _coefficient_line(structure: TorsionalObserverStructure, roots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(base, direction)``: the coefficients ``(p1, p0, c2, c1, c0)`` whose ``chi`` vanishes at
    ``roots`` (one of each conjugate pair) are ``base + p1 direction``."""
    rows, rhs = [], []
    for s in roots:
        delayed = -structure.c * np.exp(-s * structure.tau)
        # chi(s) = s^4 + delayed s^2 + p1 (s^3 + delayed s) + p0 delayed + c2 s^2 + c1 s + c0
        row = np.array([delayed, s**2, s, 1.0])
        free, along_p1 = s**4 + delayed * s**2, s**3 + delayed * s
        rows += [row.real, row.imag]
        rhs += [[-free.real, -along_p1.real], [-free.imag, -along_p1.imag]]
    solved = np.linalg.solve(np.array(rows), np.array(rhs))
    return np.concatenate([[0.0], solved[:, 0]]), np.concatenate([[1.0], solved[:, 1]])


def _fixed_entries(structure: TorsionalObserverStructure, coefficients: np.ndarray, u: float, g31: float):
    """What ``coefficients`` fix once ``1 - G32 = u`` and ``G31 = g31`` are chosen: ``G12 = r2``,
    ``G41``, ``G42``, and the right-hand side ``b`` of the two equations ``u G11 + G22 = b1``,
    ``u G21 + G31 G22 = b2`` left for ``(G11, G21, G22)``."""
    p1, p0, c2, c1, c0 = coefficients
    c, k = structure.c, structure.k
    r2, r1, r0 = (c2 - p0 - 1 - c) / k, (c1 - (1 + c) * p1) / k, (c0 - (1 + c) * p0) / k
    g41 = (p0 - g31 * (p1 - g31)) / u - k
    return r2, g41, p1 - g31, r1 - r2 * g31, r0 + u


def _gain(structure: TorsionalObserverStructure, coefficients: np.ndarray, u: float, g31: float) -> np.ndarray:
    """The least-norm gain with ``coefficients`` among those with ``1 - G32 = u`` and ``G31 = g31``."""
    r2, g41, g42, b1, b2 = _fixed_entries(structure, coefficients, u, g31)
    M = np.array([[u, 0.0, 1.0], [0.0, u, g31]])
    g11, g21, g22 = M.T @ np.linalg.solve(M @ M.T, np.array([b1, b2]))  # least norm
    return np.array([[g11, r2], [g21, g22], [g31, 1.0 - u], [g41, g42]])


def _squared_norm(structure: TorsionalObserverStructure, line, x) -> float:
    """``||_gain(...)||_F^2`` at ``x = (p1, u, G31)`` on the coefficient ``line``, in closed form."""
    p1, u, g31 = x
    base, direction = line
    r2, g41, g42, b1, b2 = _fixed_entries(structure, base + p1 * direction, u, g31)
    # ||(G11, G21, G22)||^2 = b^T (M M^T)^-1 b for M = [[u, 0, 1], [0, u, G31]]
    m11, m12, m22 = u * u + 1.0, g31, u * u + g31 * g31
    det = m11 * m22 - m12 * m12
    top = (m22 * b1 * b1 - 2.0 * m12 * b1 * b2 + m11 * b2 * b2) / det
    return top + r2 * r2 + g31 * g31 + (1.0 - u) ** 2 + g41 * g41 + g42**2


def _squared_norm_and_gradient(structure, line, x):
    """``_squared_norm`` and its gradient in ``x``, by complex steps (exact to rounding)."""
    if abs(x[1]) < 1e-9:  # u = 0: no finite G41
        return math.inf, np.zeros(3)
    value = _squared_norm(structure, line, x)
    gradient = np.array([_squared_norm(structure, line, x + 1e-30j * unit).imag * 1e30 for unit in np.eye(3)])
    return value.real, gradient


def _least_norm(structure, roots, x0s):
    """The least squared gain norm placing ``roots``, over ``x = (p1, u, G31)`` from the starts
    ``x0s``: ``(norm, x, line)``, with ``x = None`` if every start failed."""
    line = _coefficient_line(structure, roots)
    best = None
    for x0 in x0s:
        result = minimize(
            lambda x: _squared_norm_and_gradient(structure, line, x),
            x0,
            jac=True,
            method="BFGS",
            options={"gtol": 1e-10},
        )
        if np.isfinite(result.fun) and (best is None or result.fun < best.fun):
            best = result
    if best is None:
        return math.inf, None, line
    return math.sqrt(best.fun), best.x, line


def _gain_at(structure, line, x):
    p1, u, g31 = x
    base, direction = line
    return _gain(structure, base + p1 * direction, u, g31)


def least_norm_observer_gain(sys: LinearDDE, sigma: float, spacing=DEFAULT_SPACING) -> np.ndarray:
    """The least-norm observer gain placing roots of (45) at ``sigma +- i w`` for ``w`` in ``spacing``.

    ``sys`` must have the structure of the torsional design model (34), (38) (module docstring);
    whether the placed roots are the rightmost ones is not checked here.

    Parameters
    ----------
    sys : LinearDDE
        A design model with the structure of (34), (38).
    sigma : float
        The real part of the assigned roots.
    spacing : sequence of float
        Their imaginary parts.

    Returns
    -------
    ndarray, shape (4, 2)

    Raises
    ------
    ArgumentError
        ``sys`` lacks the structure.
    """
    structure = _structure_or_error(sys)
    roots = check_real("sigma", sigma) + 1j * _checked_spacing(spacing)
    _, x, line = _least_norm(structure, roots, _fibre_starts(roots))
    if x is None:
        raise ArgumentError(f"no finite gain places roots at sigma = {sigma} +- i {tuple(spacing)}")
    return _gain_at(structure, line, x)


@dataclass(frozen=True)
class AssignedObserver:
    """The least-norm gain whose four assigned roots, the rightmost ones, reach furthest left within
    the gain limit: ``sigma`` their real part, ``gain_norm`` ``||gain||_F``, ``abscissa`` the
    spectral abscissa of (45) at ``gain`` (``sigma`` to 1e-6 relative).

    Attributes
    ----------
    gain : ndarray, shape (4, 2)
    sigma, gain_norm, abscissa : float
        As above.
    """

    gain: np.ndarray
    sigma: float
    gain_norm: float
    abscissa: float


def assigned_observer_gain(
    sys: LinearDDE, gain_limit: float, spacing=DEFAULT_SPACING, sigma_min: float = -50.0
) -> AssignedObserver | None:
    """Four roots of (45) assigned at ``sigma +- i w``, rightmost, with ``sigma`` as low as
    ``gain_limit`` allows (down to ``sigma_min``).

    ``sigma`` is lowered from 0 in steps of 1, then bisected to 1e-4, while the least-norm gain
    stays within the limit and the assigned roots stay the rightmost ones. Returns None when
    ``sys`` lacks the structure of (34), (38) or ``sigma = 0`` is already out of reach.

    Parameters
    ----------
    sys : LinearDDE
        The design model.
    gain_limit : float
        The bound on ``||G||_F``.
    spacing : sequence of float
        The assigned roots' imaginary parts.
    sigma_min : float
        The lowest real part tried.

    Returns
    -------
    AssignedObserver or None

    Raises
    ------
    ArgumentError
        ``sigma_min >= 0``.
    """
    structure = torsional_observer_structure(sys)
    gain_limit = check_real("gain_limit", gain_limit, positive=True)
    sigma_min = check_real("sigma_min", sigma_min)
    if not sigma_min < 0.0:
        raise ArgumentError(f"sigma_min must be < 0, got {sigma_min!r}")
    spacing = _checked_spacing(spacing)
    if structure is None:
        return None

    def attempt(sigma, x0s):
        """The assignment at ``sigma`` if it is admissible (within the limit, rightmost), else None."""
        norm, x, line = _least_norm(structure, sigma + 1j * spacing, x0s)
        if x is None or norm > gain_limit:
            return None
        gain = _gain_at(structure, line, x)
        try:
            abscissa = spectral_abscissa(sys.observer_error(gain))
        except SpectrumConvergenceError:
            return None
        if abs(abscissa - sigma) > _DOMINANCE_TOL * max(1.0, abs(sigma)):
            return None
        return x, AssignedObserver(gain=gain, sigma=sigma, gain_norm=float(np.linalg.norm(gain)), abscissa=abscissa)

    high, found = 0.0, attempt(0.0, _fibre_starts(1j * spacing))
    if found is None:
        return None
    low = None
    while low is None and high > sigma_min:
        trial = max(high - _SIGMA_STEP, sigma_min)
        better = attempt(trial, [found[0]])
        high, found, low = (trial, better, None) if better is not None else (high, found, trial)
    while low is not None and high - low > _SIGMA_TOL:
        middle = 0.5 * (high + low)
        better = attempt(middle, [found[0]])
        high, found, low = (middle, better, low) if better is not None else (high, found, middle)
    return found[1]


def _fibre_starts(roots):
    """Starts ``(p1, u, G31)``: ``p1`` of the four roots' quartic, ``(u, G31)`` on a grid."""
    p1 = -2.0 * float(np.sum(np.real(roots)))  # minus the sum of the four roots
    return [np.array([p1, u, v]) for u, v in _FIBRE_STARTS]


def _checked_spacing(spacing) -> np.ndarray:
    try:
        values = np.asarray(spacing, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentTypeError(f"spacing must be two real numbers, got {spacing!r}") from None
    if values.shape != (2,) or not np.all(np.isfinite(values)) or not np.all(values > 0) or values[0] == values[1]:
        raise ArgumentError(
            f"spacing must be two distinct finite numbers > 0 (the imaginary parts of the assigned "
            f"roots), got {spacing!r}"
        )
    return values


def _structure_or_error(sys):
    structure = torsional_observer_structure(sys)
    if structure is None:
        raise ArgumentError(
            "sys does not have the structure of the torsional design model (34) with the surface "
            "outputs (38) (see stickslip_ctrl.synthesis.assignment)"
        )
    return structure
