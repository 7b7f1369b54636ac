"""The one registry of design methods: what ``stickslip-ctrl design --method`` and ``sweep --design`` offer.

Each :class:`DesignMethod` names a way to make a design for a plant and the scenario its check on
the full model runs in. ``rig_design``, the CLI, ``reproduce`` and ``compare`` read the methods
from here, so a method registered with :func:`register_design_method` (by the package or by a
user, before building the CLI's parser) is offered everywhere. The package registers:

* ``"lmi"``: Theorem 1 (:func:`~stickslip_ctrl.synthesis.design_state_feedback`, ``method="lmi"``);
* ``"spectral"``: the spectral abscissa (46), (48) under the default gain bound;
* ``"output"``: observer-based output feedback (42), (47), (49) on the surface measurements,
  checked in the Fig. 10 scenario;
* ``"robust"``: the worst-case spectral state feedback over an uncertainty box (default the
  benchmark box, ``omega0`` in [3, 9], ``v0`` in [0.5, 1.5] x nominal);
* ``"top-drive"``: :func:`~stickslip_ctrl.top_drive_design.design_for_top_drive` for the rig's top
  drive (``top_drive=``; default ``0 <= R <= 5 R0``);
* ``"saturated-lmi"``: Theorem 1 for the input saturated by the rig's top drive, its certified
  domain maximised along the Fig. 3 state
  (:func:`~stickslip_ctrl.saturated_design.design_saturated_theorem1`; same default drive).

A method's ``build(target, **options)`` takes the plant (``DrillingParameters`` or
``PhysicalDrillingSystem``) and returns a design with ``law(model, ...)``
(:class:`~stickslip_ctrl.simulate.laws.Design`). ``uncertainty`` is passed only to methods that
declare ``takes_uncertainty``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..errors import ArgumentError, ArgumentTypeError

__all__ = [
    "DesignMethod",
    "register_design_method",
    "unregister_design_method",
    "design_methods",
    "design_method",
    "design",
]


@dataclass(frozen=True)
class DesignMethod:
    """A named way to design a controller.

    Parameters
    ----------
    name : str
        The name the CLI and the runners use.
    build : callable
        ``build(target, **options) -> design`` (a design with ``law(model, ...)``).
    description : str
        One line for ``--help``.
    check_scenario : str
        The paper scenario its full-model check runs in (``"fig8"`` or ``"fig10"``).
    takes_uncertainty : bool
        Whether ``build`` accepts ``uncertainty=`` (a box of parameter intervals).
    takes_top_drive : bool
        Whether ``build`` accepts ``top_drive=`` (the rig's :class:`~stickslip_ctrl.simulate.TopDrive`).
    """

    name: str
    build: Callable
    description: str
    check_scenario: str = "fig8"
    takes_uncertainty: bool = False
    takes_top_drive: bool = False


_REGISTRY: dict[str, DesignMethod] = {}


def register_design_method(
    name: str,
    build: Callable,
    *,
    description: str,
    check_scenario: str = "fig8",
    takes_uncertainty: bool = False,
    takes_top_drive: bool = False,
    replace: bool = False,
) -> DesignMethod:
    """Add a design method to the registry (module docstring).

    Parameters
    ----------
    name : str
        A new name (letters, digits, ``-`` and ``_``), or an existing one with ``replace=True``.
    build : callable
        ``build(target, **options) -> design``.
    description : str
        One line for ``--help``.
    check_scenario : str
        The scenario of its full-model check.
    takes_uncertainty : bool
        Whether ``build`` takes ``uncertainty=``.
    takes_top_drive : bool
        Whether ``build`` takes ``top_drive=``.
    replace : bool
        Allow replacing a registered method.

    Returns
    -------
    DesignMethod

    Raises
    ------
    ArgumentError
        A taken name without ``replace``, a malformed name, or ``"open"`` (the open loop's name).
    ArgumentTypeError
        ``build`` is not callable.
    """
    if not isinstance(name, str) or not name or not all(ch.isalnum() or ch in "-_" for ch in name):
        raise ArgumentError(f"name must be a non-empty word of letters, digits, '-' and '_', got {name!r}")
    if name == "open":
        raise ArgumentError("'open' names the rig's open loop in sweeps; choose another name")
    if name in _REGISTRY and not replace:
        raise ArgumentError(f"design method {name!r} is registered already; pass replace=True to replace it")
    if not callable(build):
        raise ArgumentTypeError(f"build must be callable, got {type(build).__name__}")
    method = DesignMethod(name, build, description, check_scenario, takes_uncertainty, takes_top_drive)
    _REGISTRY[name] = method
    return method


def unregister_design_method(name: str) -> None:
    """Remove a registered method.

    Parameters
    ----------
    name : str

    Raises
    ------
    ArgumentError
        No such method.
    """
    design_method(name)
    del _REGISTRY[name]


def design_methods() -> dict[str, DesignMethod]:
    """The registered methods by name, in registration order (a copy).

    Returns
    -------
    dict
    """
    return dict(_REGISTRY)


def design_method(name: str) -> DesignMethod:
    """The registered method ``name``.

    Parameters
    ----------
    name : str

    Returns
    -------
    DesignMethod

    Raises
    ------
    ArgumentError
        An unknown name (the message lists the registered ones).
    """
    if name not in _REGISTRY:
        raise ArgumentError(f"method must be one of {list(_REGISTRY)}, got {name!r}")
    return _REGISTRY[name]


def design(target, method: str, *, uncertainty=None):
    """Design ``method`` for ``target``.

    Parameters
    ----------
    target : DrillingParameters or PhysicalDrillingSystem
        The plant.
    method : str
        A registered method.
    uncertainty : dict, optional
        For a method that takes one: ``field -> (low, high)``.

    Returns
    -------
    object
        The design (with ``law(model, ...)``).

    Raises
    ------
    ArgumentError
        An unknown method, or ``uncertainty`` for a method that takes none.
    """
    chosen = design_method(method)
    if uncertainty is None:
        return chosen.build(target)
    if not chosen.takes_uncertainty:
        raise ArgumentError(f"design method {method!r} takes no uncertainty")
    return chosen.build(target, uncertainty=uncertainty)


def _lmi(target):
    from .design import design_state_feedback

    return design_state_feedback(target, "lmi")


def _spectral(target):
    from .design import design_state_feedback

    return design_state_feedback(target, "spectral")


def _output(target):
    from .observer_design import design_output_feedback

    return design_output_feedback(target)


def _robust(target, uncertainty=None):
    from ..params import split_physical
    from ..robustness import benchmark_box
    from .design import design_state_feedback

    box = benchmark_box(split_physical(target)[0]) if uncertainty is None else uncertainty
    return design_state_feedback(target, "spectral", uncertainty=box)


register_design_method("lmi", _lmi, description="Theorem 1: the Razumikhin LMI with the alpha line search")
register_design_method("spectral", _spectral, description="least spectral abscissa under the default gain bound")
register_design_method(
    "output", _output, check_scenario="fig10", description="observer-based output feedback on the surface measurements"
)
register_design_method(
    "robust",
    _robust,
    takes_uncertainty=True,
    description="worst-case spectral state feedback over an uncertainty box (default: the benchmark box)",
)


def _top_drive(target, top_drive=None):
    from ..top_drive_design import design_for_top_drive

    return design_for_top_drive(target, _drive_or_default(target, top_drive)).design


def _drive_or_default(target, top_drive):
    """The rig's top drive, or ``0 <= R <= 5 R0`` for a plant without one."""
    from ..params import split_physical
    from ..simulate import TopDrive

    return TopDrive.with_capacity(split_physical(target)[0], 5.0) if top_drive is None else top_drive


register_design_method(
    "top-drive",
    _top_drive,
    takes_top_drive=True,
    description="the low-gain spectral state feedback that ends stick-slip most often under the rig's top drive "
    "(default 0 <= R <= 5 R0), chosen by simulation on a 3 x 3 grid of the benchmark box",
)


def _saturated_lmi(target, top_drive=None):
    from ..analysis import torsional_design_model
    from ..dde import spectral_abscissa
    from ..params import PhysicalDrillingSystem, split_physical
    from ..saturated_design import design_saturated_theorem1
    from .results import StateFeedbackDesign

    params, drive = split_physical(target)[0], _drive_or_default(target, top_drive)
    saturated = design_saturated_theorem1(target, drive)
    return StateFeedbackDesign(
        F=saturated.F,
        method="saturated-lmi",
        alpha=spectral_abscissa(torsional_design_model(params).system.with_state_feedback(saturated.F)),
        seconds=saturated.seconds,
        converged=saturated.record.converged,
        evaluations=len(saturated.record.trials),
        message=(
            f"{saturated.record.message}; certifies {saturated.fraction:.4g} x the Fig. 3 state under "
            f"{drive.name!r} (saturation level {saturated.saturation_level:.4g})"
        ),
        parameters=params,
        physical=target if isinstance(target, PhysicalDrillingSystem) else None,
    )


register_design_method(
    "saturated-lmi",
    _saturated_lmi,
    takes_top_drive=True,
    description="Theorem 1 for the input saturated by the rig's top drive (default 0 <= R <= 5 R0), "
    "the certified domain maximised along the Fig. 3 state",
)
