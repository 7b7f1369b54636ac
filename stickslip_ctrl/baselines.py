"""The stick-slip controllers rigs run today, tuned by their published rules, on the lumped model.

Every builder takes a design model (:func:`~stickslip_ctrl.analysis.torsional_design_model`, which
carries the parameters and the feedforward ``R_ff``) and returns a :class:`Baseline`: a simulator
law (:class:`~stickslip_ctrl.simulate.LinearController` or the open loop) with its source, its
rule and the numbers the rule gave. :func:`industrial_baselines` returns them all.

**The lumped model's equivalents of pipe data.** The published rules are written for a
distributed drill string: its characteristic (wave) impedance ``zeta = J sqrt(G rho_steel)`` and
its first natural frequency with the top drive held. The lumped model (1)-(4) has one torsional
spring ``C`` and the inertia ``I1`` below it, so (:func:`lumped_equivalents`)

* impedance ``zeta = sqrt(I1 C)`` (that of a spring-mass pair: ``C/omega = I1 omega`` at its
  natural frequency; the distributed string's ``zeta = sqrt(I_string k_string)`` in the same
  form), **1** in the scaled units of (16) (torque ``C``, time ``sqrt(I1/C)``);
* stick-slip frequency ``omega_s = sqrt(C/I1)``, the natural frequency with the top drive held,
  **1** scaled (the open-loop limit cycle of Fig. 3 turns slower, 6.9 time units per cycle, because
  the bit sticks for part of it);
* top-drive inertia ``J = I2``, **rho** scaled.

A rig file (:mod:`stickslip_ctrl.rig`) lumps its pipe into ``I1`` and ``C`` the same way, so the
rules see the string's own numbers through these equivalents.

**The rules** (each builder's docstring states its own):

* :func:`stiff_speed_loop`: the conventional top-drive speed control, a proportional loop of
  gain :data:`~stickslip_ctrl.simulate.RIG_SPEED_GAIN`;
* :func:`softspeed_pi`: the SoftSpeed PI tuning (Kyllingstad and Nessjoen, SPE/IADC 119660,
  2009): the integral gain cancels the top drive's inertia at the stick-slip frequency,
  ``k_i = J omega_s^2``, and the proportional gain equals the string's impedance, ``k_p = zeta``,
  so the top drive absorbs the torsional wave at ``omega_s`` instead of reflecting it;
* :func:`soft_torque`: the Soft Torque Rotary System (Javanmardi and Gaspard, 1992; Dwars,
  SPE/IADC 173037, 2015): a stiff speed loop whose set point is lowered by the high-pass filtered
  string torque, ``theta'_set = -HP(T)/zeta`` (the gain that makes the top drive yield to the
  torque like a damper of the string's impedance), the high-pass corner ``omega_s/4`` below the
  stick-slip frequency so the mean speed is held;
* :func:`z_torque`: Z-Torque's impedance matching (Dwars 2015): the top drive made to look like an
  infinitely long pipe, ``theta'_set = -T/zeta`` on the unfiltered torque, with a slow integral of
  the speed (time constant ten stick-slip periods) to hold the mean speed;
* :func:`best_pi`: the PI speed loop (``k_p``, ``k_i``) of least spectral abscissa on the design
  model, by the package's nonsmooth optimiser: the best any PI can do on the linear model.

The published rules' filter details beyond these are not in the lumped model; the choices above
are made once here and are the same for every parameter set. Controllers with an integrator
get back-calculation anti-windup with tracking time ``T_t = T_i = k_p/k_i`` (Astrom and Hagglund,
*Advanced PID Control*, 2006, sec. 3.5).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ._checks import check_real
from .analysis.torsional import TorsionalDesignModel
from .dde import state_feedback_abscissa
from .errors import NumericalError
from .optimize import minimize_nonsmooth
from .simulate.builders import open_loop
from .simulate.controllers import RIG_SPEED_GAIN, LinearController

__all__ = [
    "Baseline",
    "LumpedEquivalents",
    "lumped_equivalents",
    "stiff_speed_loop",
    "softspeed_pi",
    "soft_torque",
    "z_torque",
    "best_pi",
    "pi_speed_loop",
    "industrial_baselines",
    "BASELINES",
]

#: the high-pass corner of the soft-torque filter, as a fraction of the stick-slip frequency
SOFT_TORQUE_CORNER = 0.25
#: Z-Torque's mean-speed integral: its time constant in stick-slip periods
Z_TORQUE_MEAN_PERIODS = 10.0


@dataclass(frozen=True)
class LumpedEquivalents:
    """Pipe data of the published rules, as the lumped model has them (module docstring), scaled.

    Attributes
    ----------
    impedance : float
        ``zeta = sqrt(I1 C)`` (scaled: 1).
    stick_slip_frequency : float
        ``omega_s = sqrt(C/I1)`` (scaled: 1).
    top_drive_inertia : float
        ``J = I2`` (scaled: ``rho``).
    """

    impedance: float
    stick_slip_frequency: float
    top_drive_inertia: float


@dataclass(frozen=True)
class Baseline:
    """A baseline controller: the simulator law, where its rule comes from, and what the rule gave.

    Attributes
    ----------
    name : str
        The label in tables.
    controller : TorqueLaw
        The simulator law, tuned on the model the baseline was built for.
    source : str
        Where the rule is published.
    rule : str
        The rule in one line.
    gains : dict
        The numbers the rule gave.
    """

    name: str
    controller: object = field(repr=False)
    source: str
    rule: str
    gains: dict

    def law(self, model: TorsionalDesignModel, *, switch_on: float = 0.0, baseline_speed_gain: float = RIG_SPEED_GAIN):
        """The baseline's law with its tuned gains and ``model``'s feedforward (35).

        Parameters
        ----------
        model : TorsionalDesignModel
            The design model whose feedforward the law holds (the gains stay those of the rule
            on the model the baseline was tuned for).
        switch_on : float
            0 (the default): the baseline is the rig's controller from the start; later, it takes
            over from the speed loop of gain ``baseline_speed_gain``.
        baseline_speed_gain : float
            That speed loop's gain.

        Returns
        -------
        TorqueLaw
        """
        law = self.controller
        if law.feedforward != model.feedforward:
            law = dataclasses.replace(law, feedforward=model.feedforward)
        return law if switch_on == 0.0 else law.switched_on(switch_on, baseline_speed_gain)


def lumped_equivalents(model: TorsionalDesignModel) -> LumpedEquivalents:
    """``zeta = sqrt(I1 C)``, ``omega_s = sqrt(C/I1)`` and ``J = I2`` in the scaled units of (16): 1, 1, ``rho``.

    Parameters
    ----------
    model : TorsionalDesignModel
        The design model the rule is applied to (its parameters and feedforward).

    Returns
    -------
    LumpedEquivalents
    """
    return LumpedEquivalents(impedance=1.0, stick_slip_frequency=1.0, top_drive_inertia=model.params.rho)


def stiff_speed_loop(model: TorsionalDesignModel, *, speed_gain: float = RIG_SPEED_GAIN) -> Baseline:
    """The conventional stiff top-drive speed loop ``R_fb = -k theta'`` (``k = RIG_SPEED_GAIN``).

    The rig's open loop of the whole package (:func:`~stickslip_ctrl.simulate.open_loop`): a
    time constant ``rho/k`` far below the torsional period, so the top drive holds its speed and
    reflects the torsional wave.

    Parameters
    ----------
    model : TorsionalDesignModel
        The design model the rule is applied to (its parameters and feedforward).
    speed_gain : float
        The proportional gain ``k``.

    Returns
    -------
    Baseline
    """
    return Baseline(
        "stiff speed loop",
        open_loop(model, speed_gain=speed_gain),
        "conventional top-drive speed control",
        f"k_p = {speed_gain:g} (stiff)",
        {"k_p": speed_gain},
    )


def pi_speed_loop(
    model: TorsionalDesignModel, kp: float, ki: float, *, name: str = "PI speed loop"
) -> LinearController:
    """The PI speed loop ``R_fb = -k_p theta' - k_i x_i``, ``x_i' = theta'`` with back-calculation
    anti-windup (``T_t = k_p/k_i``), as a :class:`~stickslip_ctrl.simulate.LinearController`.

    Parameters
    ----------
    model : TorsionalDesignModel
        The design model the rule is applied to (its parameters and feedforward).
    kp : float
        The proportional gain (> 0).
    ki : float
        The integral gain (>= 0).
    name : str
        The law's label.

    Returns
    -------
    LinearController

    Raises
    ------
    ArgumentError
        ``kp <= 0`` or ``ki < 0``.
    """
    kp = check_real("kp", kp, positive=True)
    ki = check_real("ki", ki, nonnegative=True)
    return LinearController(
        A=[[0.0]],
        B=[[0.0, 1.0, 0.0]],
        C=[[-ki]],
        D=[[0.0, -kp, 0.0]],
        antiwindup=[-1.0 / kp],
        feedforward=model.feedforward,
        name=name,
    )


def softspeed_pi(model: TorsionalDesignModel) -> Baseline:
    """SoftSpeed (Kyllingstad and Nessjoen, SPE/IADC 119660, 2009): a PI speed loop with
    ``k_i = J omega_s^2`` (the integral term cancels the top drive's inertia at the stick-slip
    frequency) and ``k_p = zeta`` (the remaining real impedance matches the string's, so the wave
    at ``omega_s`` is absorbed), on the lumped equivalents (:func:`lumped_equivalents`).

    Parameters
    ----------
    model : TorsionalDesignModel
        The design model the rule is applied to (its parameters and feedforward).

    Returns
    -------
    Baseline
    """
    eq = lumped_equivalents(model)
    kp, ki = eq.impedance, eq.top_drive_inertia * eq.stick_slip_frequency**2
    return Baseline(
        "SoftSpeed PI",
        pi_speed_loop(model, kp, ki, name="SoftSpeed PI"),
        "Kyllingstad and Nessjoen, SPE/IADC 119660 (2009)",
        "k_i = J omega_s^2, k_p = zeta",
        {"k_p": kp, "k_i": ki},
    )


def soft_torque(model: TorsionalDesignModel, *, speed_gain: float = RIG_SPEED_GAIN) -> Baseline:
    """Soft Torque Rotary System (Javanmardi and Gaspard 1992; Dwars, SPE/IADC 173037, 2015): the stiff
    speed loop with its set point lowered by the high-pass filtered string torque,
    ``R_fb = -k (theta' + HP(T)/zeta)``, ``HP(T) = T - x_f``, ``x_f' = omega_c (T - x_f)``,
    ``omega_c = omega_s/4``.

    Parameters
    ----------
    model : TorsionalDesignModel
        The design model the rule is applied to (its parameters and feedforward).
    speed_gain : float
        The gain ``k`` of the stiff speed loop.

    Returns
    -------
    Baseline
    """
    eq = lumped_equivalents(model)
    k, h, wc = speed_gain, 1.0 / eq.impedance, SOFT_TORQUE_CORNER * eq.stick_slip_frequency
    law = LinearController(
        A=[[-wc]],
        B=[[0.0, 0.0, wc]],
        C=[[k * h]],
        D=[[0.0, -k, -k * h]],
        feedforward=model.feedforward,
        name="soft torque",
    )
    return Baseline(
        "soft torque",
        law,
        "Javanmardi and Gaspard (1992); Dwars, SPE/IADC 173037 (2015)",
        "theta'_set = -HP(T)/zeta, corner omega_s/4, stiff speed loop",
        {"k_p": k, "h": h, "corner": wc},
    )


def z_torque(model: TorsionalDesignModel, *, speed_gain: float = RIG_SPEED_GAIN) -> Baseline:
    """Z-Torque impedance matching (Dwars, SPE/IADC 173037, 2015): the stiff speed loop tracks
    ``theta'_set = -T/zeta - x_m/T_m``, the top drive yielding to the unfiltered torque as an
    infinitely long pipe of impedance ``zeta`` would, and ``x_m' = theta'`` a slow integral of the
    speed error (``T_m`` ten stick-slip periods) that returns the mean speed to its set point
    (back-calculation anti-windup with ``T_t = T_m``).

    Parameters
    ----------
    model : TorsionalDesignModel
        The design model the rule is applied to (its parameters and feedforward).
    speed_gain : float
        The gain ``k`` of the stiff speed loop.

    Returns
    -------
    Baseline
    """
    eq = lumped_equivalents(model)
    k, h = speed_gain, 1.0 / eq.impedance
    tm = Z_TORQUE_MEAN_PERIODS * 2.0 * math.pi / eq.stick_slip_frequency
    law = LinearController(
        A=[[0.0]],
        B=[[0.0, 1.0, 0.0]],
        C=[[-k / tm]],
        D=[[0.0, -k, -k * h]],
        antiwindup=[-1.0 / k],
        feedforward=model.feedforward,
        name="Z-Torque",
    )
    return Baseline(
        "Z-Torque",
        law,
        "Dwars, SPE/IADC 173037 (2015)",
        "theta'_set = -T/zeta - x_m/T_m, T_m = 10 stick-slip periods, stiff speed loop",
        {"k_p": k, "h": h, "T_m": tm},
    )


def _pi_abscissa(model: TorsionalDesignModel):
    """``(kp, ki) -> (abscissa, gradient)`` of the design model under ``F = [0, 0, -ki, -kp]``
    (the PI speed loop: the integrated speed error is the top-drive angle ``x3``)."""

    def objective(z):
        kp, ki = z
        result = state_feedback_abscissa(model.system, [[0.0, 0.0, -ki, -kp]], complete=False)
        return result.abscissa, np.array([-result.gradient[0, 3], -result.gradient[0, 2]])

    return objective


def best_pi(model: TorsionalDesignModel, *, seed: int = 0) -> Baseline:
    """The PI speed loop of least spectral abscissa on the design model (32)-(34).

    ``(k_p, k_i)`` minimise the abscissa of ``F = [0, 0, -k_i, -k_p]`` (a PI on the speed is that
    static gain on the design state: the integrated speed error is the top-drive angle) by
    :func:`~stickslip_ctrl.optimize.minimize_nonsmooth` from the best point of a logarithmic grid
    (``k_p``, ``k_i`` in [1e-2, 1e3], 13 x 13). ``gains`` records the abscissa reached and whether
    the optimiser converged.

    Parameters
    ----------
    model : TorsionalDesignModel
        The design model the rule is applied to (its parameters and feedforward).
    seed : int
        The seed of the optimiser's gradient sampling.

    Returns
    -------
    Baseline

    Raises
    ------
    NumericalError
        The search left the PI gains (``k_p > 0``, ``k_i >= 0``).
    """
    objective = _pi_abscissa(model)
    grid = np.logspace(-2, 3, 13)
    start = min(((kp, ki) for kp in grid for ki in grid), key=lambda z: objective(z)[0])
    result = minimize_nonsmooth(objective, np.array(start), seed=seed, relative_stationarity=True, max_evaluations=400)
    kp, ki = (float(v) for v in result.x)
    if not (kp > 0.0 and ki >= 0.0):
        raise NumericalError(
            f"the least-abscissa PI search left the PI gains (k_p > 0, k_i >= 0): k_p = {kp:.4g}, "
            f"k_i = {ki:.4g}, abscissa {result.value:.4g} ({result.message})"
        )
    law = pi_speed_loop(model, kp, ki, name="best PI")
    return Baseline(
        "best PI",
        law,
        "this package: least abscissa of the design model over (k_p, k_i)",
        "argmin alpha(F = [0, 0, -k_i, -k_p])",
        {
            "k_p": kp,
            "k_i": ki,
            "abscissa": float(result.value),
            "converged": bool(result.converged),
            "evaluations": int(result.evaluations),
        },
    )


#: the builders of :func:`industrial_baselines`, in table order
BASELINES = (stiff_speed_loop, softspeed_pi, soft_torque, z_torque, best_pi)


def industrial_baselines(model: TorsionalDesignModel) -> dict[str, Baseline]:
    """Every baseline of this module for ``model``, by name, in the order of :data:`BASELINES`.

    Parameters
    ----------
    model : TorsionalDesignModel
        The design model the rule is applied to (its parameters and feedforward).

    Returns
    -------
    dict
        Name -> :class:`Baseline`.
    """
    built = [builder(model) for builder in BASELINES]
    return {b.name: b for b in built}
