"""A bridge to python-control, which has no delay systems: Pade state spaces and exact frequency responses.

* :func:`to_statespace` replaces each delay by its Pade approximant (``control.pade``) and returns
  a ``control.StateSpace``; its poles converge to the delay equation's rightmost roots as the
  order grows.
* :func:`from_statespace` adds delayed terms to a ``control.StateSpace`` (``D`` must be zero: a
  delay equation here has no direct feedthrough).
* :func:`frequency_response` is the exact ``C Delta(j w)^-1 B`` as a
  ``control.FrequencyResponseData``; :func:`loop_frequency_response` the loop of a state feedback
  ``u = F x`` broken at the plant input, ``L(j w) = -F Delta(j w)^-1 B``.

Generic mathematics: nothing here knows about drilling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._checks import check_count
from ..errors import ArgumentError, ArgumentTypeError
from .system import LinearDDE, as_real_matrix

__all__ = [
    "to_statespace",
    "from_statespace",
    "frequency_response",
    "loop_frequency_response",
    "StabilityMargins",
    "stability_margins",
    "margins_figure",
]


def _pade_blocks(tau: float, order: int):
    """``(Ap, Bp, Cp, Dp)`` of the SISO Pade approximant of ``exp(-s tau)`` (order 0: the identity)."""
    import control

    if order == 0 or tau == 0.0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.ones((1, 1))
    num, den = control.pade(tau, order)
    siso = control.tf2ss(control.tf(num, den))
    return (np.asarray(siso.A, float), np.asarray(siso.B, float), np.asarray(siso.C, float), np.asarray(siso.D, float))


def to_statespace(sys: LinearDDE, pade_order: int):
    """A ``control.StateSpace`` with every delay of ``sys`` replaced by its order-``pade_order`` Pade approximant.

    Parameters
    ----------
    sys : LinearDDE
        ``x' = A0 x + sum_k A_k x(t - tau_k) + B u``, ``y = C x``.
    pade_order : int
        The order of each approximant (``control.pade``); the state grows by ``pade_order`` per
        delayed state component (only the components a delay acts on, the nonzero columns of ``A_k``).

    Returns
    -------
    control.StateSpace
        State ``[x, z_1, ..., z_K]`` (``z_k`` the approximants' states), inputs ``u`` (one zero
        input without ``B``), outputs ``y = C x`` (``x`` itself without ``C``), ``D = 0``.

    Raises
    ------
    ArgumentTypeError
        ``sys`` is not a ``LinearDDE``.

    Examples
    --------
    ``x' = -x(t - 1)``: the rightmost roots are ``W_0(-1) = -0.31813 +- 1.33724 i`` (Lambert W).

    >>> import numpy as np
    >>> from stickslip_ctrl.dde import LinearDDE
    >>> from stickslip_ctrl.dde.bridge import to_statespace
    >>> poles = to_statespace(LinearDDE(np.zeros((1, 1)), [(-np.eye(1), 1.0)]), 6).poles()
    >>> complex(np.round(poles[np.argmax(poles.real)], 5)) in (-0.31813 + 1.33724j, -0.31813 - 1.33724j)
    True
    """
    import control

    if not isinstance(sys, LinearDDE):
        raise ArgumentTypeError(f"sys must be a LinearDDE, got {type(sys).__name__}")
    order = check_count("pade_order", pade_order, minimum=0)
    d = sys.dimension
    blocks, A_x = [], sys.A0.copy()
    for Ak, tau in sys.delays:
        used = np.flatnonzero(np.any(Ak != 0.0, axis=0))  # the components this delay acts on
        Ap, Bp, Cp, Dp = _pade_blocks(tau, order)
        m = used.size
        S = np.zeros((m, d))
        S[np.arange(m), used] = 1.0  # selects x_used
        blocks.append((np.kron(np.eye(m), Ap), np.kron(np.eye(m), Bp) @ S, Ak[:, used] @ np.kron(np.eye(m), Cp)))
        A_x = A_x + float(Dp[0, 0]) * Ak[:, used] @ S
    n = d + sum(b[0].shape[0] for b in blocks)
    A = np.zeros((n, n))
    A[:d, :d] = A_x
    start = d
    for Az, Bz, Cz in blocks:
        size = Az.shape[0]
        A[start : start + size, start : start + size] = Az
        A[start : start + size, :d] = Bz
        A[:d, start : start + size] = Cz
        start += size
    B = np.zeros((n, 1 if sys.B is None else sys.B.shape[1]))  # python-control needs an input: a zero one
    if sys.B is not None:
        B[:d] = sys.B
    C_x = np.eye(d) if sys.C is None else sys.C
    C = np.hstack([C_x, np.zeros((C_x.shape[0], n - d))])
    return control.StateSpace(A, B, C, np.zeros((C.shape[0], B.shape[1])))


def from_statespace(ss, delays=()) -> LinearDDE:
    """The delay equation ``x' = A x + sum_k A_k x(t - tau_k) + B u``, ``y = C x`` of a ``control.StateSpace``
    with the delayed terms ``delays = [(A_k, tau_k), ...]`` added; a nonzero ``D`` is rejected, and an
    all-zero ``B`` (what :func:`to_statespace` gives a system without input) becomes ``B = None``.

    Parameters
    ----------
    ss : control.StateSpace
        A continuous-time system with ``D = 0``.
    delays : sequence of (array, float)
        The delayed terms ``(A_k, tau_k)``.

    Returns
    -------
    LinearDDE

    Raises
    ------
    ArgumentError
        A nonzero ``D``, a discrete-time system, or delayed matrices of the wrong shape.
    """
    import control

    if not isinstance(ss, control.StateSpace):
        raise ArgumentTypeError(f"ss must be a control.StateSpace, got {type(ss).__name__}")
    if ss.isdtime(strict=True):
        raise ArgumentError("ss must be a continuous-time system (dt = 0)")
    D = np.asarray(ss.D, float)
    if D.size and np.any(D != 0.0):
        raise ArgumentError("ss has a direct feedthrough D != 0, which a LinearDDE (y = C x) cannot hold")
    B = np.asarray(ss.B, float)
    return LinearDDE(
        np.asarray(ss.A, float), list(delays), B=B if B.shape[1] and np.any(B) else None, C=np.asarray(ss.C, float)
    )


def _omega(omega) -> np.ndarray:
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if omega.ndim != 1 or omega.size == 0 or not np.all(np.isfinite(omega)) or np.any(omega < 0):
        raise ArgumentError("omega must be a non-empty 1-D array of finite frequencies >= 0")
    return omega


def frequency_response(sys: LinearDDE, omega):
    """The exact ``C Delta(j w)^-1 B`` of ``sys`` at ``omega`` as a ``control.FrequencyResponseData``.

    Parameters
    ----------
    sys : LinearDDE
        A system with ``B`` and ``C``.
    omega : array_like
        Frequencies (rad per unit time).

    Returns
    -------
    control.FrequencyResponseData

    Raises
    ------
    ArgumentError
        ``sys`` lacks ``B`` or ``C``, or bad frequencies.
    """
    import control

    if sys.B is None or sys.C is None:
        raise ArgumentError("frequency_response needs the input matrix B and the output matrix C")
    omega = _omega(omega)
    response = np.stack([sys.C @ np.linalg.solve(sys.characteristic_matrix(1j * w), sys.B) for w in omega], axis=-1)
    return control.FrequencyResponseData(response, omega)


def loop_frequency_response(sys: LinearDDE, F, omega):
    """The loop of the state feedback ``u = F x`` broken at the plant input, ``L(j w) = -F Delta(j w)^-1 B``
    (with the package's ``u = +F x`` the closed loop is ``1 + L = 0`` at its roots), as a
    ``control.FrequencyResponseData``.

    Parameters
    ----------
    sys : LinearDDE
        A system with ``B``.
    F : array_like, shape (inputs, d)
        The state-feedback gain.
    omega : array_like
        Frequencies.

    Returns
    -------
    control.FrequencyResponseData

    Raises
    ------
    ArgumentError
        ``sys`` lacks ``B``, or bad frequencies.
    """
    import control

    if sys.B is None:
        raise ArgumentError("loop_frequency_response needs the input matrix B")
    F = as_real_matrix(F, "F", (sys.B.shape[1], sys.dimension))
    omega = _omega(omega)
    response = np.stack([-F @ np.linalg.solve(sys.characteristic_matrix(1j * w), sys.B) for w in omega], axis=-1)
    return control.FrequencyResponseData(response, omega)


@dataclass(frozen=True)
class StabilityMargins:
    """Stability margins of a state feedback ``u = F x`` on a delay equation, from the exact loop
    ``L(j w) = -F Delta(j w)^-1 B`` (:func:`stability_margins`).

    Attributes
    ----------
    gain_upper, gain_lower : float
        The gain factors ``k`` (on ``F``) nearest above and below 1 at which a root reaches the
        imaginary axis: ``k F`` is stabilising for ``gain_lower < k < gain_upper`` (inf / 0 when
        none is found). ``k = 0`` counts when the open loop has a root at ``s = 0``.
    gain_frequencies : tuple of float
        The phase-crossover frequencies (``L`` real and negative) the gain margins come from.
    phase_margin : float
        The smallest phase change (radians, absolute) that puts a root on the imaginary axis,
        over the gain crossovers ``|L(j w)| = 1``; inf without one.
    delay_margin : float
        The smallest added input delay ``theta`` (``u(t) = F x(t - theta)``) that does; inf without
        a gain crossover.
    delay_frequency : float
        The frequency of the root the delay margin puts on the axis.
    crossovers : tuple of float
        The gain-crossover frequencies.
    """

    gain_upper: float
    gain_lower: float
    gain_frequencies: tuple[float, ...]
    phase_margin: float
    delay_margin: float
    delay_frequency: float
    crossovers: tuple[float, ...]


def _loop(sys: LinearDDE, F: np.ndarray, w: float) -> complex:
    return complex((-F @ np.linalg.solve(sys.characteristic_matrix(1j * w), sys.B))[0, 0])


def _crossings(values: np.ndarray, omega: np.ndarray, refine) -> list[float]:
    """The roots of a real function of w sampled as ``values`` on ``omega``, refined by ``refine(a, b)``."""
    out = []
    for k in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) < 0):
        out.append(refine(omega[k], omega[k + 1]))
    return out


def stability_margins(sys: LinearDDE, F, *, omega_max: float | None = None, points: int = 20000) -> StabilityMargins:
    """Gain, phase and delay margins of ``u = F x`` (one input) from the exact frequency response.

    The loop is broken at the plant input, ``L(j w) = -F Delta(j w)^-1 B`` (the package's ``u = +F x``:
    the closed loop's roots solve ``1 + L = 0``). ``L`` is sampled on ``points`` log-spaced
    frequencies in ``[1e-4, omega_max]`` (default: 20 times ``||A0|| + sum ||A_k|| + ||B F||``, beyond
    which ``|L|`` only falls) and each sign change refined by Brent's method. The open loop may be
    unstable and may have a root at ``s = 0``: margins are read as the gains, phases and delays at
    which a closed-loop root reaches the imaginary axis, nearest to the design, so they need no
    encirclement count; ``w = 0`` is left out of the sampling (an indentation around a root there)
    and counted separately (``k = 0``).

    Parameters
    ----------
    sys : LinearDDE
        A system with a single input ``B``.
    F : array_like, shape (1, d)
        The state-feedback gain.
    omega_max : float, optional
        The highest frequency sampled.
    points : int
        Log-spaced frequencies sampled.

    Returns
    -------
    StabilityMargins

    Raises
    ------
    ArgumentError
        ``sys`` has no single input, or ``F`` has the wrong shape.
    """
    from scipy.optimize import brentq

    if sys.B is None or sys.B.shape[1] != 1:
        raise ArgumentError("stability_margins needs a single-input system (B of shape (d, 1))")
    F = as_real_matrix(F, "F", (1, sys.dimension))
    points = check_count("points", points, minimum=100)
    if omega_max is None:
        scale = np.linalg.norm(sys.A0, 2) + sum(np.linalg.norm(A, 2) for A, _ in sys.delays)
        omega_max = 20.0 * float(scale + np.linalg.norm(sys.B @ F, 2))
    omega = np.logspace(-4.0, np.log10(float(omega_max)), int(points))
    L = np.array([_loop(sys, F, w) for w in omega])

    def imag(w):
        return _loop(sys, F, w).imag

    def magnitude(w):
        return abs(_loop(sys, F, w)) - 1.0

    phase = [
        w for w in _crossings(L.imag, omega, lambda a, b: brentq(imag, a, b, xtol=1e-14)) if _loop(sys, F, w).real < 0
    ]
    gains = [-1.0 / _loop(sys, F, w).real for w in phase]
    at_zero = np.linalg.svd(sys.characteristic_matrix(0.0), compute_uv=False)
    singular = at_zero[-1] <= 1e-10 * max(at_zero[0], 1.0)  # an open-loop root at s = 0
    above = [k for k in gains if k > 1.0]
    below = [k for k in gains if k < 1.0] + ([0.0] if singular else [])
    cross = _crossings(np.abs(L) - 1.0, omega, lambda a, b: brentq(magnitude, a, b, xtol=1e-14))
    # exp(-j phi) L = -1 at a crossover: phi = arg(-L); an input delay theta gives phi = w theta (mod 2 pi)
    phases = [float(np.angle(-_loop(sys, F, w))) for w in cross]
    delays = [float(np.mod(p, 2 * np.pi)) / w for p, w in zip(phases, cross, strict=True)]
    best = int(np.argmin(delays)) if delays else None
    return StabilityMargins(
        gain_upper=min(above, default=np.inf),
        gain_lower=max(below, default=0.0),
        gain_frequencies=tuple(phase),
        phase_margin=min((abs(p) for p in phases), default=np.inf),
        delay_margin=delays[best] if best is not None else np.inf,
        delay_frequency=cross[best] if best is not None else np.nan,
        crossovers=tuple(cross),
    )


def margins_figure(sys: LinearDDE, F, *, omega=None, margins: StabilityMargins | None = None, fig=None):
    """Bode (magnitude, phase) and Nyquist plots of the exact loop ``L(j w)`` with the margins marked.

    ``omega``: the frequencies (default log-spaced over four decades around the crossovers);
    ``margins``: from :func:`stability_margins` (computed when not given). Draws into ``fig`` when
    given; returns the figure. The Nyquist curve is drawn for ``w > 0`` with its mirror dashed; the
    open loop's root at ``s = 0`` (if any) sends it to infinity as ``w -> 0``, so the view is
    limited to the region around ``-1``.

    Parameters
    ----------
    sys : LinearDDE
        A system with a single input.
    F : array_like, shape (1, d)
        The state-feedback gain.
    omega : array_like, optional
        Frequencies drawn.
    margins : StabilityMargins, optional
        The margins to mark.
    fig : matplotlib Figure, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    margins = stability_margins(sys, F) if margins is None else margins
    marked = [*margins.crossovers, *margins.gain_frequencies]
    if omega is None:
        centre = float(np.median(marked)) if marked else 1.0
        omega = np.logspace(np.log10(centre) - 2.5, np.log10(centre) + 1.5, 2000)
    omega = _omega(omega)
    L = loop_frequency_response(sys, F, omega).frdata[0, 0]
    fig = Figure(figsize=(10, 5)) if fig is None else fig
    axes = fig.subplot_mosaic([["magnitude", "nyquist"], ["phase", "nyquist"]])
    axes["magnitude"].loglog(omega, np.abs(L))
    axes["magnitude"].axhline(1.0, color="0.6", linewidth=0.8)
    axes["phase"].semilogx(omega, np.degrees(np.unwrap(np.angle(L))))
    for w in margins.crossovers:
        axes["magnitude"].axvline(w, color="tab:green", linestyle="--", linewidth=0.8)
        axes["phase"].axvline(w, color="tab:green", linestyle="--", linewidth=0.8)
    for w in margins.gain_frequencies:
        axes["phase"].axvline(w, color="tab:red", linestyle=":", linewidth=0.8)
    axes["magnitude"].set_ylabel("|L(jw)|")
    axes["phase"].set_ylabel("arg L(jw) (degrees)")
    axes["phase"].set_xlabel("w (scaled)")
    axes["magnitude"].set_title(
        f"phase margin {np.degrees(margins.phase_margin):.1f} deg, delay margin "
        f"{margins.delay_margin:.4g} (green: |L| = 1)",
        fontsize=9,
    )
    nyq = axes["nyquist"]
    nyq.plot(L.real, L.imag, color="tab:blue")
    nyq.plot(L.real, -L.imag, color="tab:blue", linestyle="--", linewidth=0.7)
    nyq.plot([-1.0], [0.0], "r+", ms=12)
    for k in (margins.gain_lower, margins.gain_upper):
        if 0 < k < np.inf:
            nyq.plot([-1.0 / k], [0.0], "rx", ms=8)
    nyq.add_patch(Circle((0, 0), 1.0, fill=False, color="0.6", linewidth=0.8))
    marks = [-1.0 / k for k in (margins.gain_lower, margins.gain_upper) if 0 < k < np.inf]
    left = min([-3.0, *[m - 0.5 for m in marks]])  # -1 and every -1/k in view
    nyq.set_xlim(left, 2.0)
    nyq.set_ylim(-0.5 * (2.0 - left), 0.5 * (2.0 - left))
    nyq.set_aspect("equal")
    nyq.set_xlabel("Re L")
    nyq.set_ylabel("Im L")
    nyq.set_title(
        f"Nyquist (x: -1/k at the gain margins; lower {margins.gain_lower:.3g}, upper {margins.gain_upper:.3g})",
        fontsize=9,
    )
    return fig
