"""When a run's stick-slip verdict can be trusted, and the linear verdict of the loop it simulates.

**The verdict window.** "Stick-slip eliminated" is judged on the final window
``[t_end - W, t_end]`` with ``W = max(3 T, t_end / 4)``. ``T = 2 pi / omega_t`` is the period of
the torsional mode: ``omega_t`` is the imaginary part of the rightmost oscillatory root of the
open-loop design model (32)-(34) with the rig's top-drive speed loop (6.93 time units on the
default parameters). Three periods are long enough for a recurring stick to show (Fig. 3 sticks
once per period). The window must also begin after the loop's transient,
``switch_on + 5 / |alpha|``, where ``alpha`` is the spectral abscissa of the simulated loop's
linear model. For a design (44)-(45), that is the time its initial error needs to decay by
``e^-5``. For the open loop (the speed loop's ``alpha = +0.31``), it is the time the torsional
instability needs to grow by ``e^5`` into stick-slip (the first stick of Fig. 3 comes at 14.5,
before 5/0.31 = 16.1). A horizon too short for both is a ``ValueError`` that names the minimum
``t_end``, ``max(transient + 3 T, 4 transient / 3)``.

**The linear verdict.** :func:`loop_system` is the linear model of the loop the simulator runs:

* ``"open"``: the rig's speed loop, ``F = [0, 0, 0, -k]`` on the design model;
* ``"state"``: ``A0 + B F`` (44);
* ``"output"``: the coupled 8-state loop of a plant model and the observer (42) built on another
  model (:func:`~stickslip_ctrl.dde.system.observer_based_loop`). Off the design point the
  separation principle does not hold, and the spectrum is not that of (44) and (45) apart.

:func:`controller_loop` and :func:`controller_abscissa` do the same for any of the simulator's
laws, a :class:`~stickslip_ctrl.simulate.LinearController` included: the design model with the
controller's states (:func:`~stickslip_ctrl.dde.system.dynamic_feedback_loop`).

**The neutral rotation mode.** The design model depends on the angles only through the twist
``theta - phi`` and the turned angle ``phi(t) - phi(t - tau)``, so turning bit and top drive
together by a constant is again a solution. A loop that reads neither angle alone (a speed loop,
torque feedback) keeps that symmetry: ``s = 0`` is then a root, with the eigenvector that shifts
``phi`` and ``theta`` alike, and the top-drive angle simply stays where the transient left it.
It says nothing about stick-slip, so :func:`controller_abscissa` leaves it out (and says so);
a loop that regulates the angle (a PI speed loop, the paper's designs) has no such root.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import check_real
from .analysis.torsional import TorsionalDesignModel
from .dde import LinearDDE, characteristic_roots, spectral_abscissa
from .dde.system import observer_based_loop, same_system
from .errors import ArgumentError, ArgumentTypeError, NumericalError
from .simulate.controllers import RIG_SPEED_GAIN
from .simulate.laws import TorqueLaw
from .simulate.results import _time_in

__all__ = [
    "RunVerdict",
    "judge_run",
    "VERDICT_REASONS",
    "SETTLED_RANGE",
    "SETTLED_MEAN",
    "LOOP_KINDS",
    "VerdictWindow",
    "LoopAbscissa",
    "neutral_free_abscissa",
    "loop_system",
    "loop_abscissa",
    "controller_loop",
    "controller_abscissa",
    "torsional_period",
    "transient_end",
    "verdict_window",
    "minimum_t_end",
]

#: the loops :func:`loop_system` builds: the rig's open loop, state feedback, observer-based feedback
LOOP_KINDS = ("open", "state", "output")
#: the window spans at least this many torsional periods ...
WINDOW_PERIODS = 3.0
#: ... and at least this fraction of the run
WINDOW_FRACTION = 0.25
#: the transient lasts this many time constants ``1 / |alpha|`` of the loop
TRANSIENT_TIME_CONSTANTS = 5.0


#: the bit speed has settled when its range on the verdict window is at most this fraction of
#: ``omega0`` (a torsional oscillation of +-10 % of the nominal speed: a stick-slip severity
#: ``(max - min) / (2 mean)`` of 0.1) ...
SETTLED_RANGE = 0.2
#: ... and its mean lies within this fraction of ``omega0``: further below is a stall in the making,
#: further above a run-away
SETTLED_MEAN = 0.1
#: why a run is not "stick-slip eliminated" (:class:`RunVerdict`): the bit stuck in the window;
#: it stuck for good (stuck at the window's end since before its middle) or creeps below the mean
#: band; it oscillates beyond the range band without sticking; it runs away above the mean band;
#: it bounced; it diverged; it stopped (or its window could not be held) before the window ended;
#: (in a sweep) the simulator refused the run
VERDICT_REASONS = ("stick", "stall", "oscillation", "run-away", "bounce", "diverged", "too short", "not simulated")


@dataclass(frozen=True)
class RunVerdict:
    """The stick-slip verdict on one run and the evidence it was read from.

    Attributes
    ----------
    eliminated : bool
        Stick-slip eliminated: the run reached the window's end with no bounce, the bit never
        stuck in the window, its speed range is within ``SETTLED_RANGE omega0`` and its mean
        within ``SETTLED_MEAN omega0`` of the nominal speed.
    reason : str or None
        The first condition that failed (:data:`VERDICT_REASONS`), None when eliminated.
    stick_fraction : float
        The time stuck over the window's length (NaN if the run stopped before the window).
    speed_min, speed_max, mean_speed : float
        The bit speed ``omega0 + phi'`` on the window (NaN as above).
    """

    eliminated: bool
    reason: str | None
    stick_fraction: float
    speed_min: float
    speed_max: float
    mean_speed: float

    @property
    def speed_range(self) -> float:
        """``speed_max - speed_min``."""
        return self.speed_max - self.speed_min


def judge_run(run, window, index: int | None = None) -> RunVerdict:
    """The verdict on one run of a :class:`~stickslip_ctrl.simulate.SimulationResult` (module docstring).

    Parameters
    ----------
    run : SimulationResult
        A single run, or a batch with ``index``.
    window : (float, float)
        The verdict window (:func:`verdict_window`).
    index : int, optional
        The trajectory of a batch.

    Returns
    -------
    RunVerdict

    Raises
    ------
    ArgumentError
        ``index`` missing for a batch, or a window outside the run.
    """

    def one(value):
        return value[_trajectory_index(run, index)] if run.batched else value

    a, b = (float(w) for w in window)
    status, events, stop = one(run.status), one(run.events), one(run.stop_time)
    omega0 = run.params[_trajectory_index(run, index) if run.batched else 0].omega0
    inside = (run.t >= a) & (run.t <= b)
    speed = omega0 + one(run.phi_dot)[inside]
    if stop < b - 1e-9 * max(1.0, b) or not np.all(np.isfinite(speed)):
        reason = "diverged" if status == "diverged" else "bounce" if events.bit_bounce is not None else "too short"
        return RunVerdict(False, reason, math.nan, math.nan, math.nan, math.nan)
    stick = _time_in(events.torsional_stick, a, b) / (b - a)
    low, high, mean = float(speed.min()), float(speed.max()), float(speed.mean())
    reason = _reason(status, events, stick, low, high, mean, omega0, a, b)
    return RunVerdict(reason is None, reason, stick, low, high, mean)


def _trajectory_index(run, index) -> int:
    if not run.batched:
        return 0
    if index is None:
        raise ArgumentError("judge_run needs index= for a batch")
    return int(index)


def _reason(status, events, stick, low, high, mean, omega0, a, b) -> str | None:
    """The first failed condition of the verdict, or None (:class:`RunVerdict`)."""
    if status == "diverged":
        return "diverged"
    if events.bit_bounce is not None:
        return "bounce"
    if status != "ok":
        return "too short"
    if stick > 0.0:
        last = events.torsional_stick[-1]
        stuck_for_good = last[1] >= b - 1e-9 * max(1.0, b) and last[0] <= 0.5 * (a + b)
        return "stall" if stuck_for_good else "stick"
    if mean < (1.0 - SETTLED_MEAN) * omega0:
        return "stall"
    if mean > (1.0 + SETTLED_MEAN) * omega0:
        return "run-away"
    if high - low > SETTLED_RANGE * omega0:
        return "oscillation"
    return None


def loop_system(
    model: TorsionalDesignModel,
    kind: str,
    *,
    F=None,
    G=None,
    speed_gain: float = RIG_SPEED_GAIN,
    observer_model: TorsionalDesignModel | None = None,
) -> LinearDDE:
    """The linear model (a ``LinearDDE``) of the loop the simulator runs on the plant ``model``.

    Parameters
    ----------
    model : TorsionalDesignModel
        The plant's design model (32)-(34), for example that of a swept parameter sample.
    kind : {"open", "state", "output"}
        The rig's open loop with its speed loop of gain ``speed_gain``; state feedback ``F`` (44);
        observer-based feedback ``F``, ``G`` (42) whose observer is built on ``observer_model``
        (default ``model``: then the spectrum is that of (44) and (45) together).

    Returns
    -------
    LinearDDE

    Raises
    ------
    ArgumentError
        An unknown kind, or a kind without its gains.
    """
    if kind not in LOOP_KINDS:
        raise ArgumentError(f"kind must be one of {LOOP_KINDS}, got {kind!r}")
    if kind == "open":
        speed_gain = check_real("speed_gain", speed_gain, nonnegative=True)
        return model.system.with_state_feedback([[0.0, 0.0, 0.0, -speed_gain]])
    if F is None or (kind == "output" and G is None):
        raise ArgumentError(f"kind {kind!r} needs F" + (" and G" if kind == "output" else ""))
    if kind == "state":
        return model.system.with_state_feedback(F)
    observer = (observer_model if observer_model is not None else model).system
    return observer_based_loop(model.system, observer, F, G)


def loop_abscissa(
    model: TorsionalDesignModel,
    kind: str,
    *,
    F=None,
    G=None,
    speed_gain: float = RIG_SPEED_GAIN,
    observer_model: TorsionalDesignModel | None = None,
) -> float:
    """The spectral abscissa of :func:`loop_system` (same arguments).

    For ``"output"`` with the observer built on the plant's own model, the separation principle
    makes it exactly ``max(alpha(F), beta(G))`` of (44)-(45), computed on the 4-state systems
    (better conditioned than the 8-state loop, whose collocation resolves multiple roots poorly).

    Parameters
    ----------
    model, kind, F, G, speed_gain, observer_model
        As :func:`loop_system` takes them.

    Returns
    -------
    float

    Raises
    ------
    ArgumentError
        As :func:`loop_system`.
    """
    if kind == "output" and (observer_model is None or same_system(observer_model.system, model.system)):
        if F is None or G is None:
            raise ArgumentError("kind 'output' needs F and G")
        return _separated_abscissa(model.system, F, G)
    return spectral_abscissa(loop_system(model, kind, F=F, G=G, speed_gain=speed_gain, observer_model=observer_model))


@dataclass(frozen=True)
class LoopAbscissa:
    """The spectral abscissa of a loop and whether its neutral rotation mode (module docstring) was left out.

    Attributes
    ----------
    abscissa : float
    neutral_rotation : bool
    """

    abscissa: float
    neutral_rotation: bool

    @property
    def stable(self) -> bool:
        return self.abscissa < 0.0


#: the eigenvector of the neutral rotation mode on the design state: phi and theta shifted alike
_ROTATION = np.array([1.0, 0.0, 1.0, 0.0])


def controller_loop(model: TorsionalDesignModel, controller: TorqueLaw) -> LinearDDE:
    """The linear model of ``controller`` (any simulator law) closing the loop on the plant ``model``.

    Parameters
    ----------
    model : TorsionalDesignModel
        The plant's design model (32)-(34).
    controller : TorqueLaw
        The law; it builds its own loop (:meth:`~stickslip_ctrl.simulate.TorqueLaw.linear_loop`):
        (44) for state feedback, the design model with the controller's states in ``[x; x_c]`` for
        a law on the measurements.

    Returns
    -------
    LinearDDE

    Raises
    ------
    ArgumentTypeError
        ``controller`` is not a :class:`~stickslip_ctrl.simulate.TorqueLaw`.
    """
    return _law(controller).linear_loop(model)


def _law(controller) -> TorqueLaw:
    if not isinstance(controller, TorqueLaw):
        raise ArgumentTypeError(
            f"controller must be one of the simulator's laws (a TorqueLaw), got {type(controller).__name__}"
        )
    return controller


def _rotation_neutral(loop: LinearDDE, rotation=None) -> bool:
    """Whether shifting phi and theta alike (the controller's states unchanged) is an equilibrium of
    ``loop``; ``rotation``: the plant's rigid rotation (default ``[1, 0, 1, 0]``), padded with zeros."""
    rotation = _ROTATION if rotation is None else np.asarray(rotation, dtype=float)
    e = np.zeros(loop.dimension)
    e[: rotation.size] = rotation
    static = loop.A0 + sum((Ak for Ak, _ in loop.delays), np.zeros_like(loop.A0))
    return bool(np.linalg.norm(static @ e) <= 1e-12 * max(1.0, np.linalg.norm(static)))


def controller_abscissa(model: TorsionalDesignModel, controller: TorqueLaw) -> LoopAbscissa:
    """The spectral abscissa of :func:`controller_loop`, without the neutral rotation mode (module docstring).

    Parameters
    ----------
    model : TorsionalDesignModel
        The plant's design model.
    controller : TorqueLaw
        The law. Where it knows a better-conditioned route
        (:meth:`~stickslip_ctrl.simulate.TorqueLaw.separated_abscissa`: an observer on ``model``'s
        own model goes by the separation principle, ``max(alpha(F), beta(G))``), that is used.

    Returns
    -------
    LoopAbscissa

    Raises
    ------
    ArgumentTypeError
        Not a simulator law.
    NumericalError
        A rotation-neutral loop whose computed roots pass ``s = 0`` without the root there.
    """
    separated = _law(controller).separated_abscissa(model)
    if separated is not None:
        return LoopAbscissa(separated, False)
    return neutral_free_abscissa(controller_loop(model, controller))


def neutral_free_abscissa(loop: LinearDDE, rotation=None) -> LoopAbscissa:
    """The spectral abscissa of a loop on ``[x; ...]`` (the design state first), without its neutral
    rotation mode where it has one (module docstring).

    Parameters
    ----------
    loop : LinearDDE
    rotation : array_like, optional
        The plant's rigid rotation on its first states (default ``[1, 0, 1, 0]`` of (32); on a
        string :attr:`~stickslip_ctrl.analysis.string_model.StringDesignModel.rotation`).

    Returns
    -------
    LoopAbscissa

    Raises
    ------
    NumericalError
        A rotation-neutral loop whose computed roots pass ``s = 0`` without the root there.
    """
    if not _rotation_neutral(loop, rotation):
        return LoopAbscissa(spectral_abscissa(loop), False)
    roots = characteristic_roots(loop, count=3).roots  # the rightmost, by decreasing real part
    tol = 1e-7 * max(1.0, float(np.max(np.abs(roots))))
    at_zero = np.flatnonzero(np.abs(roots) <= tol)
    if at_zero.size:
        return LoopAbscissa(float(np.delete(roots, at_zero[0])[0].real), True)
    if roots[-1].real < -tol:
        raise NumericalError(
            f"the loop is rotation-neutral, but its rightmost roots {roots} pass s = 0 without "
            "the root there: the spectrum cannot be trusted"
        )
    return LoopAbscissa(float(roots[0].real), True)  # the neutral root lies left of all of these


def _separated_abscissa(system: LinearDDE, F, G) -> float:
    """``max(alpha(F), beta(G))`` of (44)-(45): the observer-based loop's abscissa when the observer is
    the plant's own model (the separation principle)."""
    return max(spectral_abscissa(system.with_state_feedback(F)), spectral_abscissa(system.observer_error(G)))


def torsional_period(model: TorsionalDesignModel, speed_gain: float = RIG_SPEED_GAIN) -> float:
    """``T = 2 pi / omega_t``: ``omega_t`` the imaginary part of the rightmost oscillatory root of the open loop.

    The open loop is the design model with the rig's speed loop (``loop_system(model, "open")``).

    Parameters
    ----------
    model : TorsionalDesignModel
    speed_gain : float
        The rig's speed-loop gain.

    Returns
    -------
    float

    Raises
    ------
    ArgumentError
        No oscillatory root among the six rightmost.
    """
    roots = characteristic_roots(loop_system(model, "open", speed_gain=speed_gain), count=6).roots
    oscillatory = roots[roots.imag > 1e-8 * max(1.0, float(np.max(np.abs(roots))))]
    if oscillatory.size == 0:
        raise ArgumentError(
            "the open-loop design model has no oscillatory root among its six rightmost: "
            "no torsional period to judge stick-slip on"
        )
    return float(2.0 * math.pi / oscillatory[0].imag)


def transient_end(abscissa: float, switch_on: float = 0.0) -> float:
    """``switch_on + 5 / |abscissa|``: when the loop's transient is over (module docstring).

    Parameters
    ----------
    abscissa : float
        The loop's spectral abscissa.
    switch_on : float
        When the loop was closed.

    Returns
    -------
    float

    Raises
    ------
    ArgumentError
        An abscissa within 1e-6 of zero.
    """
    abscissa = check_real("abscissa", abscissa)
    if abs(abscissa) < 1e-6:
        raise ArgumentError(
            f"the loop's spectral abscissa {abscissa:.3g} is about 0: its transient never ends, so no "
            "finite horizon shows its steady state"
        )
    return float(switch_on) + TRANSIENT_TIME_CONSTANTS / abs(abscissa)


def minimum_t_end(period: float, transient: float) -> float:
    """The shortest ``t_end`` whose window (``W = max(3 T, t_end/4)``) begins after ``transient``.

    Parameters
    ----------
    period : float
        ``T``.
    transient : float
        The transient's end.

    Returns
    -------
    float
    """
    return max(transient + WINDOW_PERIODS * period, transient / (1.0 - WINDOW_FRACTION))


@dataclass(frozen=True)
class VerdictWindow:
    """The final window ``[start, end]`` a stick-slip verdict is read on, and what set it.

    Attributes
    ----------
    start, end : float
    torsional_period : float
    transient_end : float
    """

    start: float
    end: float
    torsional_period: float
    transient_end: float

    @property
    def minimum_t_end(self) -> float:
        return minimum_t_end(self.torsional_period, self.transient_end)

    @property
    def bounds(self) -> tuple[float, float]:
        return (self.start, self.end)


def verdict_window(t_end: float, *, period: float, transient: float) -> VerdictWindow:
    """The window ``[t_end - W, t_end]``, ``W = max(3 T, t_end / 4)``; ``ValueError`` if it starts too early.

    ``period`` is ``T`` (:func:`torsional_period`), ``transient`` the end of the transient
    (:func:`transient_end`).

    Parameters
    ----------
    t_end : float
    period : float
    transient : float

    Returns
    -------
    VerdictWindow

    Raises
    ------
    ArgumentError
        The window would begin before the transient ends.
    """
    t_end = check_real("t_end", t_end, positive=True)
    width = max(WINDOW_PERIODS * period, WINDOW_FRACTION * t_end)
    needed = minimum_t_end(period, transient)
    if t_end - width < transient - 1e-12 * max(1.0, t_end):
        raise ArgumentError(
            f"t_end = {t_end:g} is too short for a stick-slip verdict: the final window of "
            f"max(3 T, t_end/4) (T = {period:.3g}, the torsional period) must begin after the "
            f"transient ends at {transient:.3g}; use t_end >= {math.ceil(needed * 10) / 10:g}"
        )
    return VerdictWindow(start=t_end - width, end=t_end, torsional_period=period, transient_end=transient)
