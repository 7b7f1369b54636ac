"""Gains, states and torques between the scaled model (12)-(17) and SI units.

The scaling (16)-(17) of Besselink et al. (2016) measures time in ``t* = sqrt(I1/C)`` and torque
in ``C`` (``Rb = R/C``); angles stay in radians. The design state of (32),

    x = [phi - n v0 beta A (tau_n0 - tau_n^crit),  phi',  theta,  theta'],

holds the bit angle relative to the nominally rotating reference (less the constant twist of the
feedforward (35)), the bit speed relative to the nominal ``Omega0``, and the same two for the top
drive; ``'`` is ``d/d tau`` with ``tau = t/t*``. In SI the speeds are ``x2/t*`` and ``x4/t*``
[rad/s], so the feedback torque ``R_fb = C F x`` [N m] has the SI gains

    K = C [F1, t* F2, F3, t* F4]    [N m/rad, N m s/rad, N m/rad, N m s/rad],

and the observer (42), ``xh' = ... + G (y - C xh)`` with the measured ``y = (theta, theta')``,
has the SI innovation gain ``G_SI = (1/t*) S G S_y^-1``, ``S = diag(1, 1/t*, 1, 1/t*)``,
``S_y = diag(1, 1/t*)`` (row ``i`` in the unit of ``d x_i/dt`` per unit of the measurement).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ArgumentError, ArgumentTypeError
from .params import PhysicalDrillingSystem

__all__ = [
    "SIGain",
    "SIObserverGain",
    "state_feedback_in_si",
    "observer_gain_in_si",
    "state_to_si",
    "state_from_si",
    "RAD_PER_S_TO_RPM",
]

#: the design state of (32) in SI, in order
STATE_NAMES = (
    "bit angle relative to the nominal rotation, less the feedforward twist (35)",
    "bit speed relative to the nominal speed Omega0",
    "top-drive angle relative to the nominal rotation",
    "top-drive speed relative to the nominal speed Omega0",
)
STATE_UNITS = ("rad", "rad/s", "rad", "rad/s")
GAIN_UNITS = ("N m/rad", "N m s/rad", "N m/rad", "N m s/rad")
#: the measured outputs of (38)
OUTPUT_NAMES = ("top-drive angle", "top-drive speed")
OUTPUT_UNITS = ("rad", "rad/s")
RAD_PER_S_TO_RPM = 60.0 / (2.0 * math.pi)


def _system(system) -> PhysicalDrillingSystem:
    if not isinstance(system, PhysicalDrillingSystem):
        raise ArgumentTypeError(f"system must be a PhysicalDrillingSystem (SI), got {type(system).__name__}")
    return system


def _state_scale(system: PhysicalDrillingSystem) -> np.ndarray:
    """``diag(S)``: the SI state is ``S x`` (angles unchanged, speeds divided by ``t*``)."""
    t_star = system.time_scale
    return np.array([1.0, 1.0 / t_star, 1.0, 1.0 / t_star])


def _gain_row(F, name: str, size: int) -> np.ndarray:
    row = np.asarray(F, dtype=float)
    if row.size != size:
        raise ArgumentError(f"{name} must hold {size} gains, got shape {row.shape}")
    if not np.all(np.isfinite(row)):
        raise ArgumentError(f"{name} must be finite, got {row.ravel().tolist()}")
    return row.reshape(1, size)


@dataclass(frozen=True)
class SIGain:
    """A state-feedback gain ``R_fb = F x`` of (32) in scaled and in SI units.

    Attributes
    ----------
    scaled : ndarray, shape (1, 4)
        ``F`` on the scaled state (torque in units of ``C``).
    si : ndarray, shape (1, 4)
        The same gain in SI: top-drive torque [N m] per unit of each SI state, ``GAIN_UNITS``.
    torque_scale, time_scale : float
        ``C`` [N m/rad] and ``t*`` [s] of the rig.
    """

    scaled: np.ndarray
    si: np.ndarray
    torque_scale: float
    time_scale: float

    states = STATE_NAMES
    state_units = STATE_UNITS
    units = GAIN_UNITS

    def torque(self, state_si) -> np.ndarray:
        """The feedback torque ``R_fb`` [N m] for SI states (shape (4,) or (m, 4))."""
        state = np.asarray(state_si, dtype=float)
        if state.shape[-1:] != (4,):
            raise ArgumentError(f"state_si must have 4 entries on its last axis (SI state of (32)), got {state.shape}")
        return state @ self.si[0]

    def rows(self) -> list[dict]:
        """One row per state: its meaning, SI unit, scaled gain and SI gain with unit (for a table)."""
        return [
            {"state": name, "state_unit": unit, "scaled_gain": float(f), "si_gain": float(k), "si_unit": gu}
            for name, unit, f, k, gu in zip(
                STATE_NAMES, STATE_UNITS, self.scaled[0], self.si[0], GAIN_UNITS, strict=True
            )
        ]

    @staticmethod
    def markdown_cells(row: dict, precision: int = 6) -> str:
        """One row of :meth:`rows` as Markdown table cells: the state with its unit, the scaled gain,
        the SI gain with its unit."""
        return (
            f"{row['state']} [{row['state_unit']}] | {row['scaled_gain']:.{precision}g} | "
            f"{row['si_gain']:.{precision}g} {row['si_unit']}"
        )

    def __str__(self) -> str:
        lines = [f"{'state':<78} {'scaled':>10} {'SI':>12}  unit"]
        lines += [
            f"{r['state'] + ' [' + r['state_unit'] + ']':<78} {r['scaled_gain']:>10.5g} {r['si_gain']:>12.5g}  "
            f"{r['si_unit']}"
            for r in self.rows()
        ]
        return "\n".join(lines)


@dataclass(frozen=True)
class SIObserverGain:
    """An observer gain ``G`` of (42) in scaled and in SI units (see the module docstring).

    ``si[i, j]`` is in the unit of ``d x_i/dt`` (``STATE_UNITS[i]`` per second) per unit of the
    measurement ``j`` (``OUTPUT_UNITS[j]``).

    Attributes
    ----------
    scaled : ndarray, shape (4, 2)
    si : ndarray, shape (4, 2)
    time_scale : float
        ``t* = sqrt(I1/C)`` in seconds.
    """

    scaled: np.ndarray
    si: np.ndarray
    time_scale: float

    states = STATE_NAMES
    outputs = OUTPUT_NAMES


def state_feedback_in_si(F, system: PhysicalDrillingSystem) -> SIGain:
    """The gain ``F`` of ``R_fb = F x`` (scaled state (32), scaled torque) in SI units of ``system``.

    Parameters
    ----------
    F : array_like, shape (1, 4)
    system : PhysicalDrillingSystem

    Returns
    -------
    SIGain

    Examples
    --------
    >>> import numpy as np
    >>> from stickslip_ctrl.rig import example_rig
    >>> rig = example_rig()
    >>> gain = state_feedback_in_si(np.array([[0.0, -1.0, 0.0, 0.0]]), rig.physical)
    >>> bool(np.isclose(gain.si[0, 1], -rig.physical.C * rig.physical.time_scale))
    True
    """
    system = _system(system)
    scaled = _gain_row(F, "F", 4)
    si = system.C * scaled / _state_scale(system)
    return SIGain(scaled=scaled, si=si, torque_scale=system.C, time_scale=system.time_scale)


def observer_gain_in_si(G, system: PhysicalDrillingSystem) -> SIObserverGain:
    """The observer gain ``G`` (4 x 2) of (42) in SI units of ``system``.

    Parameters
    ----------
    G : array_like, shape (4, 2)
    system : PhysicalDrillingSystem

    Returns
    -------
    SIObserverGain

    Raises
    ------
    ArgumentError
        ``G`` not a finite 4 x 2 array.
    """
    system = _system(system)
    scaled = np.asarray(G, dtype=float)
    if scaled.shape != (4, 2) or not np.all(np.isfinite(scaled)):
        raise ArgumentError(f"G must be a finite 4 x 2 array, got shape {scaled.shape}")
    t_star = system.time_scale
    output_scale = np.array([1.0, 1.0 / t_star])
    si = _state_scale(system)[:, None] * scaled / output_scale[None, :] / t_star
    return SIObserverGain(scaled=scaled, si=si, time_scale=t_star)


def state_to_si(x, system: PhysicalDrillingSystem) -> np.ndarray:
    """The scaled design state (32) (shape (..., 4)) in SI: [rad, rad/s, rad, rad/s].

    Parameters
    ----------
    x : array_like, shape (..., 4)
    system : PhysicalDrillingSystem

    Returns
    -------
    ndarray
    """
    return np.asarray(x, dtype=float) * _state_scale(_system(system))


def state_from_si(x_si, system: PhysicalDrillingSystem) -> np.ndarray:
    """The inverse of :func:`state_to_si`.

    Parameters
    ----------
    x_si : array_like, shape (..., 4)
    system : PhysicalDrillingSystem

    Returns
    -------
    ndarray
    """
    return np.asarray(x_si, dtype=float) / _state_scale(_system(system))
