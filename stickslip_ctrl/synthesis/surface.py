"""The drilling design model as a plant on the surface measurements, and fixed-order laws on it.

A rig measures the top-drive angle, its speed and the string torque at the top drive
(:data:`~stickslip_ctrl.simulate.MEASUREMENTS`), and the top-drive torque is its input.
:func:`surface_plant` writes the torsional design model (32)-(34) as a
:class:`~stickslip_ctrl.dde.DelayPlant` from the feedback torque ``R_fb`` to the measurements a
controller reads (an input latency optional), so that
:func:`~stickslip_ctrl.synthesis.design_fixed_order` tunes a controller of the structure rigs
run; :func:`fixed_order_law` turns the result into the simulator's
:class:`~stickslip_ctrl.simulate.LinearController` on the same measurements.
"""

from __future__ import annotations

import numpy as np

from ..dde import DelayPlant
from ..errors import ArgumentError

__all__ = [
    "surface_plant",
    "fixed_order_law",
    "design_on_string",
    "DEFAULT_SURFACE_MEASUREMENTS",
    "STRING_MEASUREMENTS",
]

#: what a top drive's controller reads by default: its speed and the string torque
DEFAULT_SURFACE_MEASUREMENTS = ("speed", "torque")
#: what :func:`design_on_string` reads by default: the angle too (an integral action on the speed)
STRING_MEASUREMENTS = ("angle", "speed", "torque")


def surface_plant(model, measurements=DEFAULT_SURFACE_MEASUREMENTS, *, latency: float = 0.0, string=None) -> DelayPlant:
    """The design model (32)-(34) from ``R_fb`` to the chosen surface measurements.

    Parameters
    ----------
    model : TorsionalDesignModel
    measurements : sequence of {"angle", "speed", "torque"}
        The outputs, in order.
    latency : float
        An input delay (the drive's and the measurement's latency, scaled time).
    string : StringChain or ScaledString, optional
        The plant on an ``N``-element string
        (:func:`~stickslip_ctrl.analysis.string_model.string_design_model`; the torque then the
        top element's); default the paper's one-mode string.

    Returns
    -------
    DelayPlant
        With ``output_names`` the measurements.

    Raises
    ------
    ArgumentError
        An unknown or repeated measurement.
    """
    from ..simulate import MEASUREMENT_OUTPUTS, MEASUREMENTS

    names = tuple(measurements)
    if not names or len(set(names)) != len(names) or any(n not in MEASUREMENTS for n in names):
        raise ArgumentError(f"measurements must be distinct names among {MEASUREMENTS}, got {measurements!r}")
    rows = [MEASUREMENTS.index(n) for n in names]
    system, outputs = model.system, MEASUREMENT_OUTPUTS
    if string is not None:
        from ..analysis.string_model import string_design_model

        on_string = string_design_model(model, string)
        system, outputs = on_string.system, on_string.measurements
    return DelayPlant(system.A0, system.B, outputs[rows], delays=system.delays, input_delay=latency, output_names=names)


def design_on_string(
    model,
    string,
    *,
    measurements=STRING_MEASUREMENTS,
    order: int = 0,
    strings=(),
    seed: int = 0,
    gain_limit: float | None = None,
    max_evaluations: int = 3000,
):
    """A fixed-order law on the surface measurements designed on the ``N``-element string.

    The designs of the one-mode model put their crossover above the string's second mode and lose
    stability on a longer string (:mod:`stickslip_ctrl.spillover`); this one minimises the loop's
    abscissa on ``string`` itself (and on ``strings``: a design that must hold for every
    discretisation), with :func:`~stickslip_ctrl.synthesis.design_fixed_order` on
    :func:`surface_plant`. Without the angle among the measurements the rigid rotation's root at
    ``s = 0`` is the law's to keep and is left out of the objective.

    Parameters
    ----------
    model : TorsionalDesignModel
    string : StringChain or ScaledString
    measurements : sequence of {"angle", "speed", "torque"}
    order : int
        The controller's order (0: a static gain on the measurements).
    strings : sequence of StringChain or ScaledString
        Further strings the law must stabilise.
    seed : int
    gain_limit : float, optional
    max_evaluations : int
        As :func:`~stickslip_ctrl.synthesis.design_fixed_order` takes them.

    Returns
    -------
    FixedOrderDesign
        Its ``law(model)`` runs on the simulator with ``string=`` (:func:`~stickslip_ctrl.simulate.simulate`).
    """
    from .fixed_order import design_fixed_order

    plant = surface_plant(model, measurements, string=string)
    plants = [surface_plant(model, measurements, string=s) for s in strings]
    invariant = () if "angle" in measurements else (0.0,)
    return design_fixed_order(
        plant,
        order,
        plants=plants,
        invariant_roots=invariant,
        seed=seed,
        gain_limit=gain_limit,
        max_evaluations=max_evaluations,
    )


def fixed_order_law(design, model, *, switch_on: float = 0.0, baseline_speed_gain: float | None = None):
    """The simulator's law of a fixed-order design on the surface measurements.

    Parameters
    ----------
    design : FixedOrderDesign
        A design on a :func:`surface_plant` (its ``measurements`` name the controller's inputs).
    model : TorsionalDesignModel
        The model whose feedforward (35) the law adds.
    switch_on : float
    baseline_speed_gain : float, optional
        The rig's speed loop before the switch-on (default the rig's gain).

    Returns
    -------
    LinearController

    Raises
    ------
    ArgumentError
        A design whose plant had no surface measurements, or too many controller states.
    """
    from ..simulate import MEASUREMENTS, RIG_SPEED_GAIN, LinearController

    if design.measurements is None or any(n not in MEASUREMENTS for n in design.measurements):
        raise ArgumentError("the design's plant must be a surface_plant (its outputs named surface measurements)")
    K = design.controller
    columns = [MEASUREMENTS.index(n) for n in design.measurements]
    B, D = np.zeros((K.order, len(MEASUREMENTS))), np.zeros((1, len(MEASUREMENTS)))
    B[:, columns], D[:, columns] = K.Bc, K.Dc
    return LinearController(
        A=K.Ac,
        B=B,
        C=K.Cc,
        D=D,
        feedforward=model.feedforward,
        switch_on=switch_on,
        baseline_speed_gain=RIG_SPEED_GAIN if baseline_speed_gain is None else baseline_speed_gain,
        name=f"fixed-order controller (order {K.order}) on {', '.join(design.measurements)}",
    )
