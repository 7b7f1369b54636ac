"""Packing a drill string for the kernel: the default one-element string, the inner nodes' start
and the step a string's fastest mode needs (:func:`~stickslip_ctrl.simulate.simulate`)."""

from __future__ import annotations

import numpy as np

from ..errors import ArgumentTypeError
from ..params import DrillingParameters
from ..string import ScaledString, StringChain
from . import _kernel as K
from .initial import InitialConditions


def as_scaled_string(string) -> ScaledString:
    """``string`` (None: the paper's one-element string) as a :class:`~stickslip_ctrl.string.ScaledString`."""
    if string is None:
        return ONE_ELEMENT
    if isinstance(string, StringChain):
        return string.scaled()
    if isinstance(string, ScaledString):
        return string
    raise ArgumentTypeError(
        f"string must be a StringChain (stickslip_ctrl.string.string_chain), a ScaledString or None, "
        f"got {type(string).__name__}"
    )


#: the paper's string: one element, the lumped model's own inertias and stiffnesses
ONE_ELEMENT = ScaledString(1, 0.0, *(np.array([value]) for value in (1.0, 1.0, 0.0, 1.0, 1.0, 0.0)))


def _fastest_mode_bound(p: DrillingParameters, string: ScaledString) -> float:
    """The fastest node frequency of the string, ``sqrt((k_j + k_{j+1}) / m_j)`` over its nodes,
    torsional and axial (scaled): by Gershgorin the chain's fastest mode is at most ``sqrt 2`` times
    it, so a step of its inverse keeps ``h w_max <= sqrt 2``, inside RK4's stability limit (2.8)."""
    k, m = string.stiffness, string.inertia
    ka = p.eta**2 * string.axial_stiffness
    torsional = np.append(k[1:] + k[:-1], k[-1]) / m  # the inner nodes and the bit
    axial = np.append(ka[1:] + ka[:-1], ka[-1]) / string.mass
    top = k[0] / (p.rho + string.top_inertia)
    return float(np.sqrt(max(torsional.max(), axial.max(), top)))


def _inner_nodes(y0: np.ndarray, init: InitialConditions, string: ScaledString) -> None:
    """The inner nodes' start: on the static shape between the top drive's and the bit's angle and
    speed (torsional), between the hook (no deviation) and the bit (axial)."""
    torsional, axial = string.compliance_fractions()
    for j in range(string.elements - 1):
        at = K.Y_STRING + K.NODE_WIDTH * j
        s, a = torsional[j], axial[j]
        y0[at + K.NODE_ANGLE] = init.theta0 + s * (init.phi[-1] - init.theta0)
        y0[at + K.NODE_SPEED] = init.theta_dot0 + s * (init.phi_dot0 - init.theta_dot0)
        y0[at + K.NODE_AXIAL], y0[at + K.NODE_AXIAL_SPEED] = a * init.u[-1], a * init.u_dot0
