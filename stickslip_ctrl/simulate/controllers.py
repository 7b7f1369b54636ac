"""Top-drive torque laws for the full-model simulation: ``R - R0 = R_ff + R_fb`` (35).

* :class:`OpenLoop`: the rig without stick-slip control, ``R - R0 = R_ff - k theta'``: the
  feedforward of (35) and the rig's own proportional top-drive speed loop of gain ``k``
  (``speed_gain``; 0 gives a constant torque).
* :class:`StateFeedback`: ``R_fb = F x`` with ``x`` built from the full state as in (32).
* :class:`ObserverFeedback`: ``R_fb = F xhat`` with the observer (42), integrated alongside with
  its constant delay and fed by the surface measurements ``y = C x`` (38) only.

Each design law can be switched on at a time ``switch_on``; before it the rig's open loop runs
(``R_ff - k theta'`` with ``k = baseline_speed_gain``). Build them from a design model with
:func:`open_loop`, :func:`state_feedback` and :func:`observer_feedback`, whose default ``k`` is
:data:`RIG_SPEED_GAIN`.

Why the open loop holds the top-drive speed: (14) with a constant torque has no stable mean
speed. The depth of cut (5) is the hook's feed per revolution, so the torque on bit falls as the
bit speeds up (the ``-1`` in ``c`` of (34)); with the inertia ``1 + rho`` of the whole string this
gives a real root ``s ~ -c tau_n0/(1 + rho) > 0`` of (32)-(34) at ``F = 0`` (0.064 for the
defaults, besides the oscillatory pair at 0.281). A constant torque therefore drifts: ``R_ff``
alone slows the bit into a permanent stick (the cut deepens while the hook feeds), ``R = R0``
spins it up without bound. With the speed loop the drift root is stable, the mean bit speed stays
nominal (``R_ff`` balances the averaged torque on bit there) and the torsional stick-slip limit
cycle of Fig. 3 runs for good. Large ``k`` approaches the constant top-drive speed of the
paper's reference [2].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._checks import check_real
from ..analysis.torsional import SURFACE_OUTPUTS, TorsionalDesignModel
from ..dde import LinearDDE
from ..dde.system import as_real_matrix
from ..errors import ArgumentError
from . import _kernel as K

__all__ = ["OpenLoop", "StateFeedback", "ObserverFeedback", "open_loop", "state_feedback", "observer_feedback",
           "RIG_SPEED_GAIN"]


#: Default gain ``k`` of the rig's top-drive speed loop ``R_fb = -k theta'`` (scaled torque per
#: scaled speed). Stiff: its time constant ``rho/k = 0.05`` for ``rho = 10`` is far below the
#: torsional period ``2 pi``; on the default parameters the open-loop limit cycle's peak bit speed
#: is then within 3 % of the ``k -> infinity`` (constant top-drive speed) limit
#: (``benchmarks/simulate.py`` prints the sweep over ``k``).
RIG_SPEED_GAIN = 200.0


def _header(kind: int, feedforward: float, twist_offset: float = 0.0, switch_on: float = 0.0, F=None,
            speed_gain: float = 0.0) -> np.ndarray:
    """The kernel's controller array with the fields every law shares (layout in ``_kernel``)."""
    ctrl = np.zeros(K.CTRL_SIZE)
    ctrl[K.C_KIND], ctrl[K.C_FEEDFORWARD] = kind, feedforward
    ctrl[K.C_TWIST], ctrl[K.C_SWITCH_ON] = twist_offset, switch_on
    if F is not None:
        ctrl[K.C_F:K.C_F + 4] = F[0]
    ctrl[K.C_SPEED_GAIN] = speed_gain
    return ctrl


def _check_feedback_fields(law) -> None:
    """Validate, in place, the fields state feedback and observer-based feedback share."""
    object.__setattr__(law, "F", as_real_matrix(law.F, "F", (1, 4)))
    object.__setattr__(law, "feedforward", check_real("feedforward", law.feedforward))
    object.__setattr__(law, "twist_offset", check_real("twist_offset", law.twist_offset))
    object.__setattr__(law, "switch_on", check_real("switch_on", law.switch_on, nonnegative=True))
    object.__setattr__(law, "baseline_speed_gain",
                       check_real("baseline_speed_gain", law.baseline_speed_gain, nonnegative=True))


@dataclass(frozen=True)
class OpenLoop:
    """``R - R0 = feedforward - speed_gain * theta'``: the rig without stick-slip control.

    ``speed_gain = 0`` is a constant top-drive torque (no stable mean speed, module docstring).
    """

    feedforward: float
    speed_gain: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "feedforward", check_real("feedforward", self.feedforward))
        object.__setattr__(self, "speed_gain", check_real("speed_gain", self.speed_gain, nonnegative=True))

    def pack(self) -> np.ndarray:
        return _header(K.KIND_OPEN, self.feedforward, speed_gain=self.speed_gain)


@dataclass(frozen=True)
class StateFeedback:
    """``R - R0 = R_ff + F x`` for ``t >= switch_on``, ``x = [phi - twist_offset, phi', theta, theta']`` (32).

    Before ``switch_on``: ``R - R0 = R_ff - baseline_speed_gain * theta'`` (the rig's open loop).
    """

    F: np.ndarray
    feedforward: float
    twist_offset: float
    switch_on: float = 0.0
    baseline_speed_gain: float = 0.0

    def __post_init__(self):
        _check_feedback_fields(self)

    def pack(self) -> np.ndarray:
        return _header(K.KIND_STATE, self.feedforward, self.twist_offset, self.switch_on, self.F,
                       self.baseline_speed_gain)


@dataclass(frozen=True)
class ObserverFeedback:
    """Observer-based output feedback (42): ``R_fb = F xhat`` for ``t >= switch_on``.

    ``xhat' = A0 xhat + A1 xhat(t - tau) + B R_fb + G (y - C xhat)`` with ``y = [theta, theta']``;
    ``observer`` is the design model (a ``LinearDDE`` with one delay, ``B`` and ``C``).
    ``observer_initial_error`` scales the initial downhole estimates: ``phihat = (1 + e) phi`` on the
    whole initial history and ``phihat'(0) = (1 + e) phi'(0)``; the surface ones are exact (Fig. 10).
    Before ``switch_on`` the rig's open loop ``R_ff - baseline_speed_gain * theta'`` drives the
    string and the observer is fed that torque.
    """

    F: np.ndarray
    G: np.ndarray
    observer: LinearDDE = field(repr=False)
    feedforward: float
    twist_offset: float
    switch_on: float = 0.0
    observer_initial_error: float = 0.1
    baseline_speed_gain: float = 0.0

    def __post_init__(self):
        _check_feedback_fields(self)
        object.__setattr__(self, "G", as_real_matrix(self.G, "G", (4, 2)))
        if not isinstance(self.observer, LinearDDE) or self.observer.dimension != 4 or len(self.observer.delays) != 1:
            raise ArgumentError("observer must be a 4-state LinearDDE with exactly one delay (the design model)")
        if self.observer.B is None or self.observer.B.shape != (4, 1):
            raise ArgumentError("observer must have an input matrix B of shape (4, 1)")
        if self.observer.C is None or not np.array_equal(self.observer.C, SURFACE_OUTPUTS):
            raise ArgumentError("observer must measure the surface outputs C = [[0,0,1,0],[0,0,0,1]] of (38)")
        object.__setattr__(self, "observer_initial_error",
                           check_real("observer_initial_error", self.observer_initial_error))

    def pack(self) -> np.ndarray:
        ctrl = _header(K.KIND_OBSERVER, self.feedforward, self.twist_offset, self.switch_on, self.F,
                       self.baseline_speed_gain)
        ctrl[K.C_G:K.C_G + 8] = self.G.ravel()
        A1, tau = self.observer.delays[0]
        ctrl[K.C_OBS_A0:K.C_OBS_A0 + 16] = self.observer.A0.ravel()
        ctrl[K.C_OBS_A1:K.C_OBS_A1 + 16] = A1.ravel()
        ctrl[K.C_OBS_B:K.C_OBS_B + 4] = self.observer.B[:, 0]
        ctrl[K.C_OBS_DELAY] = tau
        return ctrl

    @property
    def observer_delay(self) -> float:
        return self.observer.delays[0][1]


def open_loop(model: TorsionalDesignModel, *, speed_gain: float = RIG_SPEED_GAIN) -> OpenLoop:
    """The rig's open loop for ``model``: ``R - R0 = R_ff - speed_gain * theta'`` ((35), module docstring).

    ``speed_gain=0`` gives the constant feedforward torque ``R_ff`` alone.
    """
    return OpenLoop(model.feedforward, speed_gain=speed_gain)


def state_feedback(model: TorsionalDesignModel, F, *, switch_on: float = 0.0,
                   baseline_speed_gain: float = RIG_SPEED_GAIN) -> StateFeedback:
    """State feedback ``R_fb = F x`` (Theorem 1, (44)) on top of the feedforward of ``model``.

    Before ``switch_on`` the rig's open loop (:func:`open_loop` with ``baseline_speed_gain``) runs.
    """
    return StateFeedback(F=F, feedforward=model.feedforward, twist_offset=model.twist_offset, switch_on=switch_on,
                         baseline_speed_gain=baseline_speed_gain)


def observer_feedback(model: TorsionalDesignModel, F, G, *, switch_on: float = 0.0,
                      observer_initial_error: float = 0.1,
                      baseline_speed_gain: float = RIG_SPEED_GAIN) -> ObserverFeedback:
    """Observer-based output feedback (42) built on the design model of ``model``.

    Before ``switch_on`` the rig's open loop (:func:`open_loop` with ``baseline_speed_gain``) runs.
    """
    return ObserverFeedback(F=F, G=G, observer=model.system, feedforward=model.feedforward,
                            twist_offset=model.twist_offset, switch_on=switch_on,
                            observer_initial_error=observer_initial_error,
                            baseline_speed_gain=baseline_speed_gain)
