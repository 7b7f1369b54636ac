"""A scenario: what a run starts from, when the controller takes over and which top drive applies it.

The paper's closed-loop figures are runs of one plant under one law from one start. A
:class:`Scenario` holds everything of such a run but the plant and the law: the initial state
and history, the switch-on time, the horizon, the observer's initial error and the
:class:`~stickslip_ctrl.simulate.TopDrive`. ``validate``, ``compare``, ``sweep`` and ``reproduce``
take one, so a scenario defined once reaches all of them. :data:`SCENARIOS` holds the paper's:

* ``"fig3"`` and ``"fig8"``: the Fig. 3 initial conditions (the averaged equilibrium with
  ``phi'(0) = -2.5``, :func:`~stickslip_ctrl.simulate.fig3_initial_conditions`), the law on from
  ``tau = 0`` (Fig. 3 shows the open loop, Fig. 8 the state feedback);
* ``"fig9"``: the same start, the law switched on at ``tau = 25`` during the open loop's stick-slip;
* ``"fig10"``: the same start, the observer's downhole estimates 10 % off at the start and the
  surface ones exact (Figs. 10-12);
* ``"nominal"`` (not the paper's): the averaged equilibrium without the kick
  (:func:`~stickslip_ctrl.simulate.nominal_initial_conditions`): does a law keep stick-slip away?

Every paper scenario has a 10 % initial observer error; it matters only to a law with an observer.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

from .._checks import check_real
from ..errors import ArgumentError, ArgumentTypeError
from .builders import as_law
from .controllers import RIG_SPEED_GAIN
from .initial import InitialConditions, fig3_initial_conditions, nominal_initial_conditions
from .laws import UNLIMITED, TopDrive, TorqueLaw

__all__ = ["Scenario", "SCENARIOS", "as_scenario", "DEFAULT_OBSERVER_ERROR"]

#: the relative error of an observer's initial downhole estimates in the paper's scenarios (Fig. 10)
DEFAULT_OBSERVER_ERROR = 0.1


@dataclass(frozen=True)
class Scenario:
    """A run's start, switch-on, horizon, observer error and top drive (module docstring).

    Parameters
    ----------
    name : str
        A label for tables and reports.
    initial : InitialConditions or callable, optional
        The initial state and history, or ``initial(params, model) -> InitialConditions`` to build
        them for each plant (``model`` its design model). Default: the Fig. 3 initial conditions.
    switch_on : float
        When the law takes over from the rig's speed loop (>= 0).
    t_end : float or None
        The horizon; ``None``: the runner's own default.
    observer_initial_error : float
        The relative error of an observer's initial downhole estimates.
    top_drive : TopDrive
        The machine that applies the torque (default unlimited).
    stuck_bit : {"settling", "held"}
        What a torsionally stuck bit does axially (:func:`~stickslip_ctrl.simulate.simulate`).
    string : StringChain or ScaledString, optional
        The drill string the runs use (:func:`~stickslip_ctrl.string.string_chain`; default the
        paper's one-element string), kept scaled.

    Raises
    ------
    ArgumentError, ArgumentTypeError
        A negative switch-on, a non-positive horizon, an ``initial`` that is neither initial
        conditions nor callable, a ``top_drive`` that is not a :class:`TopDrive`.
    """

    name: str
    initial: InitialConditions | Callable | None = field(default=None, repr=False)
    switch_on: float = 0.0
    t_end: float | None = None
    observer_initial_error: float = DEFAULT_OBSERVER_ERROR
    top_drive: TopDrive = UNLIMITED
    stuck_bit: str = "settling"
    string: object = None

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ArgumentTypeError(f"name must be a non-empty string, got {self.name!r}")
        if self.initial is not None and not (isinstance(self.initial, InitialConditions) or callable(self.initial)):
            raise ArgumentTypeError(
                "initial must be InitialConditions, a callable (params, model) -> "
                f"InitialConditions or None, got {type(self.initial).__name__}"
            )
        object.__setattr__(self, "switch_on", check_real("switch_on", self.switch_on, nonnegative=True))
        if self.t_end is not None:
            object.__setattr__(self, "t_end", check_real("t_end", self.t_end, positive=True))
            if self.t_end <= self.switch_on:
                raise ArgumentError(f"t_end = {self.t_end} must come after switch_on = {self.switch_on}")
        object.__setattr__(
            self, "observer_initial_error", check_real("observer_initial_error", self.observer_initial_error)
        )
        if not isinstance(self.top_drive, TopDrive):
            raise ArgumentTypeError(f"top_drive must be a TopDrive, got {type(self.top_drive).__name__}")
        from .core import _checked_stuck_bit

        _checked_stuck_bit(self.stuck_bit)
        if self.string is not None:
            from ._string_pack import as_scaled_string

            object.__setattr__(self, "string", as_scaled_string(self.string))

    def initial_conditions(self, params, model=None) -> InitialConditions:
        """The run's initial conditions for ``params``.

        Parameters
        ----------
        params : DrillingParameters
            The plant.
        model : TorsionalDesignModel, optional
            Its design model (default: computed).

        Returns
        -------
        InitialConditions
        """
        if isinstance(self.initial, InitialConditions):
            return self.initial
        if model is None:
            from ..analysis import torsional_design_model

            model = torsional_design_model(params)
        if self.initial is None:
            return fig3_initial_conditions(params, model)
        init = self.initial(params, model)
        if not isinstance(init, InitialConditions):
            raise ArgumentTypeError(
                f"scenario {self.name!r}: initial(params, model) must return InitialConditions, "
                f"got {type(init).__name__}"
            )
        return init

    def law(self, design, model, *, baseline_speed_gain: float = RIG_SPEED_GAIN) -> TorqueLaw:
        """The simulator law of ``design`` on ``model`` in this scenario (its switch-on, observer error).

        Parameters
        ----------
        design : None, TorqueLaw, design result, baseline or bare gain
            As :func:`~stickslip_ctrl.simulate.builders.as_law` takes it.
        model : TorsionalDesignModel
            The design model the law is built on.
        baseline_speed_gain : float
            The rig's speed loop before the switch-on.

        Returns
        -------
        TorqueLaw
            The law; the top drive is applied when the scenario runs (:meth:`simulate`).
        """
        built = as_law(design, model, switch_on=self.switch_on, baseline_speed_gain=baseline_speed_gain)
        return built.with_observer_error(self.observer_initial_error)

    def simulate(self, params, law, *, model=None, start=None, t_end: float | None = None, **options):
        """Run ``law`` on ``params`` in this scenario (under its top drive).

        Parameters
        ----------
        params : DrillingParameters or a sequence of them
            The plant, or a batch.
        law : TorqueLaw or a sequence of them (one per parameter set)
        model : TorsionalDesignModel, optional
            The design model of the parameters the initial conditions are built for (saves
            recomputing it).
        start : DrillingParameters, optional
            The parameters the initial conditions are built for, shared by the whole batch
            (default: each parameter set its own).
        t_end : float, optional
            The horizon (default the scenario's; one of the two is needed).
        **options
            Passed to :func:`~stickslip_ctrl.simulate.simulate` (``output_step``, ``max_steps``, ...).

        Returns
        -------
        SimulationResult
        """
        from ..params import DrillingParameters
        from .core import simulate

        horizon = t_end if t_end is not None else self.t_end
        if horizon is None:
            raise ArgumentError(f"scenario {self.name!r} has no t_end; pass t_end")
        if start is not None:
            init = self.initial_conditions(start, model)
        elif isinstance(params, DrillingParameters):
            init = self.initial_conditions(params, model)
        else:
            init = [self.initial_conditions(p) for p in params]
        return simulate(
            params,
            t_end=horizon,
            controller=law,
            initial=init,
            top_drive=self.top_drive,
            stuck_bit=self.stuck_bit,
            string=self.string,
            **options,
        )

    def with_top_drive(self, top_drive: TopDrive) -> Scenario:
        """This scenario under another top drive.

        Parameters
        ----------
        top_drive : TopDrive

        Returns
        -------
        Scenario
        """
        return dataclasses.replace(self, top_drive=top_drive)


#: the paper's scenarios (module docstring), by name
SCENARIOS = {
    "fig3": Scenario("fig3"),
    "fig8": Scenario("fig8"),
    "fig9": Scenario("fig9", switch_on=25.0),
    "fig10": Scenario("fig10"),
    "nominal": Scenario("nominal", initial=nominal_initial_conditions),
}


def as_scenario(scenario) -> Scenario:
    """A :class:`Scenario` from itself or the name of one of the paper's (:data:`SCENARIOS`).

    Parameters
    ----------
    scenario : Scenario or str

    Returns
    -------
    Scenario

    Raises
    ------
    ArgumentError
        An unknown name.
    ArgumentTypeError
        Neither a scenario nor a string.
    """
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, str):
        if scenario not in SCENARIOS:
            raise ArgumentError(f"scenario must be a Scenario or one of {sorted(SCENARIOS)}, got {scenario!r}")
        return SCENARIOS[scenario]
    raise ArgumentTypeError(
        f"scenario must be a Scenario or the name of one of {sorted(SCENARIOS)}, got {type(scenario).__name__}"
    )
