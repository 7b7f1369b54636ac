"""The averaged torsional dynamics (27)-(31) and the linear design model (32)-(35), (38)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._checks import check_real
from ..dde import LinearDDE
from ..errors import ArgumentError, ArgumentTypeError
from ..params import DrillingParameters
from .averaging import averaged_coefficients

__all__ = [
    "SURFACE_OUTPUTS",
    "design_model_from_coefficients",
    "TorsionalDesignModel",
    "torsional_design_model",
    "first_order_delay",
    "AveragedTorques",
    "averaged_torques",
    "linearised_torsional_poles",
]

#: ``C`` of (38): the surface angle ``theta`` and speed ``theta'`` are measured.
SURFACE_OUTPUTS = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


def design_model_from_coefficients(c: float, rho: float, tau_n0: float) -> LinearDDE:
    """The torsional design model (32)-(34) with the constant delay ``tau_n0`` (41).

    State ``x = [phi - n v0 beta A (tau_n0 - tau_n^crit), phi', theta, theta']``;
    ``A0``, ``A1 = c e2 e1^T`` and ``B = e4/rho`` as in (34), outputs ``C`` of (38).
    ``c = n v0 (beta A - 1)/omega0`` is the averaged velocity-weakening coefficient.

    Parameters
    ----------
    c : float
        The coefficient of the delayed term.
    rho : float
        The top-drive inertia ratio (> 0).
    tau_n0 : float
        The nominal delay (> 0).

    Returns
    -------
    LinearDDE
        ``A0``, one delay ``(A1, tau_n0)``, ``B`` and ``C``.
    """
    c = check_real("c", c)
    rho = check_real("rho", rho, positive=True)
    tau_n0 = check_real("tau_n0", tau_n0, positive=True)
    A0 = np.array(
        [[0.0, 1.0, 0.0, 0.0], [-(1.0 + c), 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [1.0 / rho, 0.0, -1.0 / rho, 0.0]]
    )
    A1 = np.zeros((4, 4))
    A1[1, 0] = c
    B = np.array([[0.0], [0.0], [0.0], [1.0 / rho]])
    return LinearDDE(A0, [(A1, tau_n0)], B=B, C=SURFACE_OUTPUTS)


# ---------------------------------------------------------------------------------------------
# The averaged torsional dynamics of a parameter set, (27)-(35)
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TorsionalDesignModel:
    """The design model (32)-(35) of a parameter set, with its averaging coefficients.

    Attributes
    ----------
    system : the ``LinearDDE`` of (41): ``A0, A1`` at the constant delay ``tau_n0``, ``B``, ``C`` of (38).
    c : ``n v0 (beta A - 1)/omega0`` of (34).
    A, tau_crit : the averaged contact slope and the slow-time critical delay of (24).
    twist_offset : ``n v0 beta A (tau_n0 - tau_crit)``, subtracted from ``phi`` in ``x1``.
    feedforward : ``R_ff = -n v0 beta A (tau_n0 - tau_crit)`` of (35).
    """

    system: LinearDDE
    c: float
    A: float
    tau_crit: float
    tau_n0: float
    twist_offset: float
    feedforward: float
    params: DrillingParameters = field(repr=False)

    def state(self, phi, phi_dot, theta, theta_dot) -> np.ndarray:
        """The design state ``x = [phi - twist_offset, phi', theta, theta']`` (32) (arrays broadcast)."""
        return np.stack(np.broadcast_arrays(np.asarray(phi, float) - self.twist_offset, phi_dot, theta, theta_dot))


def torsional_design_model(params: DrillingParameters, **averaging_options) -> TorsionalDesignModel:
    """The torsional design model (32)-(35) of ``params``, with ``A`` from the averaging analysis.

    Parameters
    ----------
    params : DrillingParameters
        The scaled parameters.
    **averaging_options
        Go to :func:`~stickslip_ctrl.analysis.averaging.averaged_coefficients` (``delays``, ``step``).

    Returns
    -------
    TorsionalDesignModel
        The ``LinearDDE`` design model (34) with outputs (38) as ``system``, the averaged slope
        ``A`` and ``tau_n^crit`` of (23)-(24), ``c = n v0 (beta A - 1) / omega0``, the twist offset
        and the feedforward torque ``R_ff`` of (35). The analysis costs a few seconds for a new
        ``(gamma_bar, eta_bar)`` and is cached per pair.

    Raises
    ------
    TypeError
        ``params`` is not a ``DrillingParameters``, or an unknown averaging option is given.

    Examples
    --------
    On the default parameters the open loop is unstable (the paper reports 0.2814):

    >>> from stickslip_ctrl import besselink2016, spectral_abscissa
    >>> from stickslip_ctrl.analysis import torsional_design_model
    >>> model = torsional_design_model(besselink2016())
    >>> round(model.c, 2), round(spectral_abscissa(model.system), 3)
    (-2.62, 0.281)
    """
    if not isinstance(params, DrillingParameters):
        raise ArgumentTypeError(f"params must be a DrillingParameters, got {type(params).__name__}")
    coefficients = averaged_coefficients(params, **averaging_options)
    A, tau_crit = coefficients.A, coefficients.tau_crit
    n, v0, beta = params.n, params.v0, params.beta
    c = n * v0 * (beta * A - 1.0) / params.omega0
    offset = n * v0 * beta * A * (params.tau_n0 - tau_crit)
    return TorsionalDesignModel(
        system=design_model_from_coefficients(c, params.rho, params.tau_n0),
        c=c,
        A=A,
        tau_crit=tau_crit,
        tau_n0=params.tau_n0,
        twist_offset=offset,
        feedforward=-offset,
        params=params,
    )


def first_order_delay(params: DrillingParameters, bit_speed_perturbation) -> np.ndarray:
    """``tau_n ~= 2 pi/(n (omega0 + phi'))`` (28); the bit speed must stay above ``-omega0``.

    Parameters
    ----------
    params : DrillingParameters
    bit_speed_perturbation : array_like
        ``phi'``, the bit speed relative to ``omega0``.

    Returns
    -------
    ndarray
        The delay at each speed.

    Raises
    ------
    ArgumentError
        A bit speed at or below ``-omega0`` (the bit not turning forwards).
    """
    phi_dot = np.asarray(bit_speed_perturbation, dtype=float)
    if np.any(~np.isfinite(phi_dot)) or np.any(phi_dot <= -params.omega0):
        raise ArgumentError(
            f"bit_speed_perturbation must be finite and > -omega0 = {-params.omega0} "
            "(a stopped bit has no finite delay)"
        )
    return 2.0 * math.pi / (params.n * (params.omega0 + phi_dot))


@dataclass(frozen=True)
class AveragedTorques:
    """Averaged torque-on-bit perturbations of (27) against the bit speed (Fig. 7).

    Attributes
    ----------
    bit_speed : ndarray
        The absolute bit speeds.
    cutting, contact, total : ndarray
        The averaged cutting and contact torques and their sum at each speed.
    """

    bit_speed: np.ndarray  # omega0 + phi', the absolute scaled bit speed
    cutting: np.ndarray  # n v0 (tau_n - tau_n0)
    contact: np.ndarray  # -n beta v0 A (tau_n - tau_crit)
    total: np.ndarray


def averaged_torques(params: DrillingParameters, bit_speed, **averaging_options) -> AveragedTorques:
    """Cutting, contact and total torque of (27) with the delay (28), at absolute bit speeds ``bit_speed``.

    Parameters
    ----------
    params : DrillingParameters
    bit_speed : array_like
        Absolute bit speeds (> 0).
    **averaging_options
        Passed to :func:`~stickslip_ctrl.analysis.averaging.averaged_coefficients`.

    Returns
    -------
    AveragedTorques
    """
    speed = np.asarray(bit_speed, dtype=float)
    tau_n = first_order_delay(params, speed - params.omega0)
    coefficients = averaged_coefficients(params, **averaging_options)
    cutting = params.n * params.v0 * (tau_n - params.tau_n0)
    contact = -params.n * params.beta * params.v0 * coefficients.A * (tau_n - coefficients.tau_crit)
    return AveragedTorques(bit_speed=speed, cutting=cutting, contact=contact, total=cutting + contact)


def linearised_torsional_poles(params: DrillingParameters, **averaging_options) -> np.ndarray:
    """Poles of the linearisation (14), (29) about the averaged equilibrium (open loop, ``R = R0 + R_ff``).

    (29): ``phi'' + (phi - theta) = const - k phi'`` with ``k = 2 pi v0 (beta A - 1)/omega0^2``,
    a negative damping when ``beta A < 1``.

    Parameters
    ----------
    params : DrillingParameters
    **averaging_options
        Passed to :func:`~stickslip_ctrl.analysis.averaging.averaged_coefficients`.

    Returns
    -------
    ndarray
        The two poles of (29).
    """
    A = averaged_coefficients(params, **averaging_options).A
    k = 2.0 * math.pi * params.v0 * (params.beta * A - 1.0) / params.omega0**2
    rho = params.rho
    M = np.array([[0.0, 1.0, 0.0, 0.0], [-1.0, -k, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [1.0 / rho, 0.0, -1.0 / rho, 0.0]])
    poles = np.linalg.eigvals(M)
    return poles[np.lexsort((-poles.imag, -poles.real))]
