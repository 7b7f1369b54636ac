"""Theorem 1 under the top drive's torque: the certified domain of a saturated state feedback.

A top drive holds its torque in ``[R_min, R_max]``; the state feedback ``R - R0 = R_ff + F x`` (35),
(44) then acts as ``R_fb = sat(F x)``. About the operating torque ``R0 + R_ff`` the feedback can
move the torque down by ``R0 + R_ff - R_min`` and up by ``R_max - R0 - R_ff``; the symmetric
saturation level ``u0`` is the smaller (for a drive that cannot brake, ``R_min = 0``, the lower
side binds whatever the capacity). :func:`~stickslip_ctrl.synthesis.saturated.saturated_razumikhin_feedback`
poses Theorem 1 (37) with the generalized sector condition for that saturated input and maximises
the certified domain of attraction (an ellipsoid, for any bounded delay) along the Fig. 3 state
``x = [0, -2.5, 0, 0]`` of (32); :func:`design_saturated_theorem1` is that design on a drilling
plant, and :func:`certified_fraction` the same certificate for any given gain (the paper's
Theorem 1 gain, say). Their ``fraction`` is the multiple of the Fig. 3 state the certified domain
holds: 1 would certify the Fig. 3 start under the drive.

The certificate asks the loop to decrease its Lyapunov function against the worst delayed state
of the recent past (Razumikhin's condition for any bounded delay); the averaged velocity-weakening
term ``c x1(t - tau)`` (34) is large (``c = -2.62`` on the default parameters), so the certified
gains are large (Theorem 1's ``||F||`` is in the thousands) and the domain is small against a
saturation level of about ``R0``. The design's domain is proportional to ``u0`` (the loop is
linear and ``sat`` homogeneous), so ``u0 / fraction`` is the saturation level that would certify
the Fig. 3 state (:attr:`SaturatedDesign.torque_to_certify`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .analysis import torsional_design_model
from .errors import ArgumentError, ArgumentTypeError
from .params import DrillingParameters, split_physical
from .simulate import RIG_SPEED_GAIN, TopDrive
from .simulate.initial import FIG3_SPEED_KICK

__all__ = [
    "SaturatedDesign",
    "saturation_level",
    "fig3_design_state",
    "design_saturated_theorem1",
    "certified_fraction",
]


def saturation_level(params: DrillingParameters, top_drive: TopDrive, model=None) -> float:
    """The symmetric level ``u0`` the top drive's torque range leaves the feedback ``R_fb`` (scaled).

    Parameters
    ----------
    params : DrillingParameters
        The plant (its ``nominal_torque`` ``R0``).
    top_drive : TopDrive
        The machine; it must limit the torque.
    model : TorsionalDesignModel, optional
        The design model whose feedforward ``R_ff`` (35) sets the operating torque (default
        ``torsional_design_model(params)``).

    Returns
    -------
    float
        ``min(R0 + R_ff - R_min, R_max - R0 - R_ff)``. Only the torque range enters: a power limit
        (which narrows the range at high top-drive speed) and a rate limit are not part of the
        certificate, though the simulator applies them to the law.

    Raises
    ------
    ArgumentTypeError
        ``top_drive`` is not a :class:`~stickslip_ctrl.simulate.TopDrive`.
    ArgumentError
        The drive has no torque limit (nothing saturates), or the operating torque lies outside
        its range.
    """
    if not isinstance(top_drive, TopDrive):
        raise ArgumentTypeError(f"top_drive must be a TopDrive, got {type(top_drive).__name__}")
    if top_drive.torque_range is None or not all(math.isfinite(v) for v in top_drive.torque_range):
        raise ArgumentError(
            f"top_drive {top_drive.name!r} has no finite torque range, so the feedback never saturates: "
            "use Theorem 1 itself (design_state_feedback(params, 'lmi'))"
        )
    model = torsional_design_model(params) if model is None else model
    operating = params.nominal_torque + model.feedforward
    low, high = top_drive.torque_range
    level = min(operating - low, high - operating)
    if not level > 0:
        raise ArgumentError(
            f"the operating torque R0 + R_ff = {operating:.6g} lies outside top_drive {top_drive.name!r}'s "
            f"range [{low:.6g}, {high:.6g}]: no feedback is left"
        )
    return float(level)


def fig3_design_state(model) -> np.ndarray:
    """The Fig. 3 start in the design state (32): ``[0, phi'(0), 0, 0]`` with ``phi'(0) = -2.5``.

    Parameters
    ----------
    model : TorsionalDesignModel

    Returns
    -------
    ndarray, shape (4,)
        Its history before ``t = 0`` is the averaged equilibrium, ``x = 0``, inside any domain.
    """
    return model.state(model.twist_offset, FIG3_SPEED_KICK, 0.0, 0.0)


@dataclass(frozen=True)
class SaturatedDesign:
    """A state feedback with its certified domain under a top drive's torque range.

    Attributes
    ----------
    F : ndarray, shape (1, 4)
        The gain on the design state (32), ``R_fb = F x`` before the drive's limits.
    fraction : float
        The multiple of the Fig. 3 state (:func:`fig3_design_state`) inside the certified domain.
    saturation_level : float
        ``u0`` (:func:`saturation_level`), scaled.
    torque_to_certify : float
        The saturation level that would certify the Fig. 3 state itself, ``u0 / fraction``
        (scaled; the domain scales with ``u0``); for a given gain (:func:`certified_fraction`)
        not defined (NaN).
    alpha : float
        The certificate's Razumikhin rate.
    top_drive : TopDrive
        The machine.
    certificate : SaturatedCertificate
        The LMI solution (its ``S``, ``G``, ``verify()``).
    record : LineSearch
        The line search over ``alpha``.
    seconds : float
        Wall time.
    parameters : DrillingParameters
        The plant.
    """

    F: np.ndarray
    fraction: float
    saturation_level: float
    torque_to_certify: float
    alpha: float
    top_drive: TopDrive
    certificate: object = field(repr=False)
    record: object = field(repr=False)
    seconds: float = math.nan
    parameters: DrillingParameters | None = field(default=None, repr=False)

    def law(self, model, *, switch_on: float = 0.0, baseline_speed_gain: float = RIG_SPEED_GAIN):
        """The simulator law of this gain on ``model``: ``R - R0 = R_ff + F x`` from ``switch_on``.

        Parameters
        ----------
        model : TorsionalDesignModel
        switch_on : float
        baseline_speed_gain : float

        Returns
        -------
        StateFeedback
        """
        from .simulate.builders import state_feedback

        return state_feedback(model, self.F, switch_on=switch_on, baseline_speed_gain=baseline_speed_gain)


def design_saturated_theorem1(
    params, top_drive: TopDrive, *, overdrive: float | None = None, alpha_range=(1e-3, 20.0)
) -> SaturatedDesign:
    """Theorem 1 for the saturated input: the gain with the largest certified domain along Fig. 3.

    Parameters
    ----------
    params : DrillingParameters or PhysicalDrillingSystem
        The plant.
    top_drive : TopDrive
        The machine whose torque range saturates the feedback.
    overdrive : float, optional
        ``k >= 1``: the unsaturated command stays within ``k u0`` on the domain.
    alpha_range : (float, float)
        The line search's range of the Razumikhin rate.

    Returns
    -------
    SaturatedDesign

    Raises
    ------
    ArgumentTypeError, ArgumentError
        See :func:`saturation_level`; bad ``overdrive`` or ``alpha_range``.
    LMIInfeasibleError
        No ``alpha`` gave a verified certificate.
    """
    from .synthesis.saturated import saturated_razumikhin_feedback

    started = time.perf_counter()
    nominal, model = _plant(params)
    level = saturation_level(nominal, top_drive, model)
    found = saturated_razumikhin_feedback(
        model.system, level, fig3_design_state(model), overdrive=overdrive, alpha_range=alpha_range
    )
    return _design(found, level, top_drive, nominal, started, designed=True)


def certified_fraction(params, gain, top_drive: TopDrive, *, alpha_range=(1e-3, 20.0)) -> SaturatedDesign:
    """The certified domain of a given gain under ``top_drive``, as a multiple of the Fig. 3 state.

    Parameters
    ----------
    params : DrillingParameters or PhysicalDrillingSystem
        The plant.
    gain : array_like, shape (1, 4)
        ``F`` on the design state (32) (a design's ``F``).
    top_drive : TopDrive
        The machine.
    alpha_range : (float, float)
        The line search's range.

    Returns
    -------
    SaturatedDesign
        ``F`` is ``gain``; ``torque_to_certify`` is NaN.

    Raises
    ------
    ArgumentTypeError, ArgumentError
        See :func:`saturation_level`; a gain of the wrong shape.
    LMIInfeasibleError
        The gain has no Razumikhin certificate for any bounded delay (for example the spectral
        designs, which are stable for the model's own delay only).
    """
    from .synthesis.saturated import saturated_domain

    started = time.perf_counter()
    nominal, model = _plant(params)
    level = saturation_level(nominal, top_drive, model)
    found = saturated_domain(model.system, gain, level, fig3_design_state(model), alpha_range=alpha_range)
    return _design(found, level, top_drive, nominal, started, designed=False)


def _plant(params):
    nominal, _ = split_physical(params)
    if not isinstance(nominal, DrillingParameters):
        raise ArgumentTypeError(
            f"params must be DrillingParameters or a PhysicalDrillingSystem, got {type(params).__name__}"
        )
    return nominal, torsional_design_model(nominal)


def _design(found, level, top_drive, nominal, started, designed: bool) -> SaturatedDesign:
    """The record of a certificate; the level that certifies Fig. 3 only for a designed gain."""
    certificate, record = found
    return SaturatedDesign(
        F=certificate.F,
        fraction=certificate.fraction,
        saturation_level=level,
        torque_to_certify=level / certificate.fraction if designed else math.nan,
        alpha=certificate.alpha,
        top_drive=top_drive,
        certificate=certificate,
        record=record,
        seconds=time.perf_counter() - started,
        parameters=nominal,
    )
