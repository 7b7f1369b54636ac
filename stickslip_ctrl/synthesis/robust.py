"""Worst-case spectral designs over uncertain parameters.

A rig's parameters are uncertain (formation, depth, bit wear) and drift while drilling. Given an
uncertainty set (a box over :class:`~stickslip_ctrl.params.DrillingParameters` fields, or an
explicit list of parameter sets), each *scenario* has its own averaged design model (32)-(35),
and the design minimises the worst spectral abscissa over the scenarios:

* state feedback: ``max_i alpha_i(F)``, ``alpha_i`` that of (44) for scenario ``i``;
* output feedback: ``max_i`` of the abscissa of the coupled 8-state loop of scenario ``i``'s
  plant with the observer (42) built on the *nominal* model (as a rig would implement it; off the
  nominal point the separation principle does not hold), for a given ``F``.

A maximum of abscissae is nonsmooth where two scenarios share it, which the BFGS + gradient
sampling of :mod:`stickslip_ctrl.optimize` handles; the gradient is that of the active scenario.

For a box the scenarios are chosen adaptively: the corners and the centre first; then the design
is checked on a finer *check grid* (``check_points`` per uncertain field; not an acceptance grid),
its worst point is added, and the design repeated from the last gain, until the worst abscissa on
the check grid is within ``check_tol`` (default 0.01) of the design's own objective, or
``max_rounds`` is reached (then ``converged`` is False and the message says so).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass, field

import numpy as np

from .._checks import check_count, check_real
from ..dde import LinearDDE, spectral_abscissa
from ..dde.spectrum import _rightmost, delayed_state_feedback
from ..dde.system import observer_based_loop
from ..errors import ArgumentError, ArgumentTypeError
from ..params import DrillingParameters
from .spectral import SpectralDesign, _feedback_evaluator, _minimize

__all__ = [
    "Uncertainty",
    "RobustReport",
    "as_uncertainty",
    "worst_case_state_feedback",
    "worst_case_observer",
    "coupled_observer_abscissa",
    "coefficient_polytope",
    "check_over",
]

#: per uncertain field, the points of the check grid
DEFAULT_CHECK_POINTS = 7
#: the check grid's worst abscissa may exceed the design's objective by this much
DEFAULT_CHECK_TOL = 0.01
#: most design rounds (each adds the check grid's worst point to the scenarios)
DEFAULT_MAX_ROUNDS = 6

_FIELDS = tuple(f.name for f in dataclasses.fields(DrillingParameters))


@dataclass(frozen=True)
class Uncertainty:
    """An uncertainty set: a box ``{field: (low, high)}`` around ``nominal``, or explicit scenarios.

    Attributes
    ----------
    nominal : DrillingParameters
    box : dict or None
        ``{field: (low, high)}``, or None for explicit scenarios.
    scenarios : tuple of DrillingParameters
        The explicit scenarios.
    """

    nominal: DrillingParameters
    box: dict | None = None
    scenarios: tuple[DrillingParameters, ...] = ()

    def initial(self) -> list[DrillingParameters]:
        """The scenarios a design starts from: the box's corners and centre, or the explicit ones."""
        if self.box is None:
            return list(self.scenarios)
        corners = [
            self._at(dict(zip(self.box, values, strict=True))) for values in itertools.product(*self.box.values())
        ]
        return corners + [self._at({name: 0.5 * (lo + hi) for name, (lo, hi) in self.box.items()})]

    def check_grid(self, points: int) -> list[DrillingParameters]:
        """The tensor grid with ``points`` values per uncertain field (the explicit scenarios for a list)."""
        if self.box is None:
            return list(self.scenarios)
        axes = [np.linspace(lo, hi, points) for lo, hi in self.box.values()]
        return [self._at(dict(zip(self.box, values, strict=False))) for values in itertools.product(*axes)]

    def _at(self, values: dict) -> DrillingParameters:
        return dataclasses.replace(self.nominal, **{k: float(v) for k, v in values.items()})

    def describe(self, scenario: DrillingParameters) -> dict:
        """The uncertain fields' values of ``scenario`` (all differing fields for explicit scenarios)."""
        names = (
            list(self.box)
            if self.box is not None
            else [f for f in _FIELDS if getattr(scenario, f) != getattr(self.nominal, f)]
        )
        return {name: float(getattr(scenario, name)) for name in names}


def as_uncertainty(nominal: DrillingParameters, uncertainty) -> Uncertainty:
    """Check and normalise the ``uncertainty=`` argument of the design functions.

    A dict ``{field: (low, high)}`` over :class:`DrillingParameters` fields (``low <= high``, both
    values valid for the field), or a non-empty sequence of :class:`DrillingParameters`.

    Parameters
    ----------
    nominal : DrillingParameters
    uncertainty : dict or sequence of DrillingParameters

    Returns
    -------
    Uncertainty

    Raises
    ------
    ArgumentError
        An unknown field, an empty or reversed interval, a value the field refuses, or an empty sequence.
    ArgumentTypeError
        Neither a dict nor a sequence of parameter sets.
    """
    if not isinstance(nominal, DrillingParameters):
        raise ArgumentTypeError(
            "uncertainty needs the nominal point as DrillingParameters (the scenarios' design "
            f"models come from the averaging analysis), got {type(nominal).__name__}"
        )
    if isinstance(uncertainty, dict):
        if not uncertainty:
            raise ArgumentError("uncertainty must name at least one field")
        box = {}
        for name, bounds in uncertainty.items():
            if name not in _FIELDS or name == "n":
                raise ArgumentError(
                    f"uncertainty: {name!r} is not an uncertain DrillingParameters field; "
                    f"choose from {[f for f in _FIELDS if f != 'n']}"
                )
            try:
                lo, hi = bounds
            except (TypeError, ValueError) as exc:
                raise ArgumentError(f"uncertainty[{name!r}] must be a pair (low, high), got {bounds!r}") from exc
            lo, hi = check_real(f"uncertainty[{name!r}] low", lo), check_real(f"uncertainty[{name!r}] high", hi)
            if not lo <= hi:
                raise ArgumentError(f"uncertainty[{name!r}] needs low <= high, got ({lo:g}, {hi:g})")
            box[name] = (lo, hi)
        result = Uncertainty(nominal=nominal, box=box)
        result._at({k: v[0] for k, v in box.items()})  # DrillingParameters validates each bound's value
        result._at({k: v[1] for k, v in box.items()})
        return result
    try:
        scenarios = tuple(uncertainty)
    except TypeError as exc:
        raise ArgumentTypeError(
            "uncertainty must be a dict {field: (low, high)} or a sequence of DrillingParameters, "
            f"got {type(uncertainty).__name__}"
        ) from exc
    if not scenarios or not all(isinstance(s, DrillingParameters) for s in scenarios):
        raise ArgumentTypeError("uncertainty as a sequence must hold DrillingParameters (at least one)")
    return Uncertainty(nominal=nominal, scenarios=scenarios)


@dataclass(frozen=True)
class RobustReport:
    """How a worst-case design covers its uncertainty set.

    Attributes
    ----------
    objective : float
        The design's worst abscissa over its scenarios (what it minimised).
    nominal_abscissa : float
        The abscissa at the nominal point (the price of robustness, against the nominal design's).
    check_worst_abscissa : float
        The worst abscissa over the check grid (certified root searches), and ``check_worst_point``
        where (the uncertain fields' values).
    scenarios : tuple of dict
        The scenarios the final round designed over (uncertain fields' values).
    rounds : int
        Design rounds (each added the check grid's worst point).
    converged : bool
        The check grid's worst is within ``check_tol`` of the objective and the last optimiser run
        was stationary; ``message`` says otherwise why not.
    check_points : int
        Points per uncertain field of the check grid.
    time_scale_ratio : float or None
        For state feedback on a parameter set: the nominal axial limit-cycle frequency over the
        nominal decay rate ``-alpha`` (Remark 2 asks it to stay large).
    """

    objective: float
    nominal_abscissa: float
    check_worst_abscissa: float
    check_worst_point: dict
    scenarios: tuple[dict, ...]
    rounds: int
    converged: bool
    message: str
    check_points: int
    optimizer: SpectralDesign | None = field(default=None, repr=False)
    time_scale_ratio: float | None = None


@dataclass(frozen=True)
class _Gradient:
    abscissa: float
    gradient: np.ndarray


def _worst(evaluators, gain, tol):
    """The largest abscissa over the scenarios and its gradient (that of the active scenario)."""
    results = [evaluate(gain, tol) for evaluate in evaluators]
    worst = max(results, key=lambda r: r.abscissa)
    return _Gradient(abscissa=worst.abscissa, gradient=worst.gradient)


def coupled_observer_abscissa(
    plant: LinearDDE, observer: LinearDDE, F, G, *, tol: float = 1e-10, complete: bool = True
) -> _Gradient:
    """Abscissa of :func:`~stickslip_ctrl.dde.system.observer_based_loop` and its gradient in ``G``.

    ``G`` enters the loop's ``A0`` as ``-[0; G (Ch - C), G Ch]`` (rows of the error ``e``), so with
    the rightmost root's right and left null vectors ``v = [vx; ve]``, ``w = [wx; we]``:
    ``ds = -we^H dG ((Ch - C) vx + Ch ve) / (w^H Delta'(s) v)``.

    Parameters
    ----------
    plant, observer : LinearDDE
    F : array_like, shape (1, 4)
    G : array_like, shape (4, 2)
    tol : float
        The roots' relative residual.
    complete : bool
        Certify the abscissa by the argument principle.

    Returns
    -------
    AbscissaGradient-like
        ``abscissa`` and ``gradient`` in ``G``.
    """
    loop = observer_based_loop(plant, observer, F, G)
    _, s, v, w, denominator = _rightmost(loop, tol, complete)
    d = plant.dimension
    vx, ve, we = v[:d], v[d:], w[d:]
    measured = (observer.C - plant.C) @ vx + observer.C @ ve
    gradient = np.real(-np.outer(we.conj(), measured) / denominator)
    return _Gradient(abscissa=float(s.real), gradient=gradient)


class _Models:
    """Each scenario's design model (32)-(35), built once; with ``string`` (a ``StringChain`` or
    ``ScaledString``), the model on that string, and :attr:`picked` the map from its states to those
    of (32) on which the gain acts (the identity on the one-mode model)."""

    def __init__(self, string=None):
        self._models: dict[str, LinearDDE] = {}
        self._string = string
        self.picked = np.eye(4)

    def __call__(self, p: DrillingParameters) -> LinearDDE:
        from ..analysis.torsional import torsional_design_model

        key = repr(p.as_dict())
        if key not in self._models:
            model = torsional_design_model(p)
            if self._string is None:
                self._models[key] = model.system
            else:
                from ..analysis.string_model import string_design_model

                on_string = string_design_model(model, self._string)
                self._models[key], self.picked = on_string.system, on_string.bit_state
        return self._models[key]

    def loop(self, p: DrillingParameters, F, input_delay: float = 0.0) -> LinearDDE:
        """The loop of the gain ``F`` (on the states of (32)) at ``p``, acting ``input_delay`` late."""
        return delayed_state_feedback(self(p), np.asarray(F) @ self.picked, input_delay)


def _adaptive(uncertainty: Uncertainty, design_round, check, *, check_points, check_tol, max_rounds):
    """Design over the scenarios, check on the grid, add its worst point, repeat (module docstring)."""
    check_points = check_count("check_points", check_points, minimum=2)
    check_tol = check_real("check_tol", check_tol, positive=True)
    max_rounds = check_count("max_rounds", max_rounds)
    scenarios = uncertainty.initial()
    grid = uncertainty.check_grid(check_points)
    start = None
    for rounds in range(1, max_rounds + 1):
        design = design_round(scenarios, start)
        values = [check(p, design.gain) for p in grid]
        worst = int(np.argmax(values))
        covered = values[worst] <= design.abscissa + check_tol
        if covered or uncertainty.box is None or rounds == max_rounds:
            break
        scenarios = scenarios + [grid[worst]]
        start = design.gain
    if covered:
        message = design.message
    else:
        message = (
            f"after {rounds} rounds the check grid's worst abscissa {values[worst]:.4g} still exceeds the "
            f"objective {design.abscissa:.4g} by more than {check_tol:g}; " + design.message
        )
    report = RobustReport(
        objective=design.abscissa,
        nominal_abscissa=check(uncertainty.nominal, design.gain),
        check_worst_abscissa=float(values[worst]),
        check_worst_point=uncertainty.describe(grid[worst]),
        scenarios=tuple(uncertainty.describe(p) for p in scenarios),
        rounds=rounds,
        converged=bool(covered and design.converged),
        message=message,
        check_points=check_points,
        optimizer=design,
    )
    return design, report


def worst_case_state_feedback(
    uncertainty: Uncertainty,
    starts,
    *,
    gain_limit: float,
    seed: int = 0,
    tol: float = 1e-10,
    time_limit: float | None = None,
    max_evaluations: int | None = None,
    check_points: int = DEFAULT_CHECK_POINTS,
    check_tol: float = DEFAULT_CHECK_TOL,
    max_rounds: int = DEFAULT_MAX_ROUNDS,
    string=None,
    input_delay: float = 0.0,
    **options,
) -> tuple[SpectralDesign, RobustReport]:
    """``F`` minimising ``max_i alpha_i(F)`` over the scenarios under ``||F|| <= gain_limit`` (module docstring).

    With ``string``, each scenario's loop is on that multi-element string (the gain, of shape (1, 4),
    on the bit's and the top drive's states, as ``design_state_feedback(..., string=)`` puts it);
    with ``input_delay`` ``h``, each loop's feedback acts ``h`` late (a drive's latency).

    Parameters
    ----------
    uncertainty : Uncertainty
    starts : sequence of array_like
        Starting gains.
    gain_limit : float
        The bound on ``||F||``.
    seed : int
        Seeds the gradient sampling.
    tol : float
        The roots' relative residual.
    time_limit : float, optional
        A wall-clock budget (seconds).
    max_evaluations : int, optional
        A budget of abscissa evaluations.
    check_points : int
        Points per field of the check grid.
    check_tol : float
        The check grid's tolerance on the objective.
    max_rounds : int
        Rounds of adding the check grid's worst point.
    string : StringChain or ScaledString, optional
        The string the loops are on (default the one-mode model).
    input_delay : float
        The latency ``h >= 0`` of the feedback.
    **options
        Passed to the nonsmooth minimiser.

    Returns
    -------
    (SpectralDesign, RobustReport)
    """
    model_of = _Models(string)

    def evaluator(sys):
        return _feedback_evaluator(sys, None if string is None else model_of.picked, input_delay)

    def design_round(scenarios, start):
        evaluators = [evaluator(model_of(p)) for p in scenarios]
        first = [start] if start is not None else []
        return _minimize(
            lambda F, t: _worst(evaluators, F, t),
            (1, 4),
            first + list(starts),
            seed=seed,
            tol=tol,
            gain_limit=gain_limit,
            time_limit=time_limit,
            max_evaluations=max_evaluations,
            **options,
        )

    def check(p, F):
        return spectral_abscissa(model_of.loop(p, F, input_delay))

    return _adaptive(
        uncertainty, design_round, check, check_points=check_points, check_tol=check_tol, max_rounds=max_rounds
    )


def worst_case_observer(
    uncertainty: Uncertainty,
    F,
    starts,
    *,
    gain_limit: float,
    seed: int = 0,
    tol: float = 1e-10,
    time_limit: float | None = None,
    max_evaluations: int | None = None,
    check_points: int = DEFAULT_CHECK_POINTS,
    check_tol: float = DEFAULT_CHECK_TOL,
    max_rounds: int = DEFAULT_MAX_ROUNDS,
    **options,
) -> tuple[SpectralDesign, RobustReport]:
    """``G`` minimising the worst abscissa of the coupled loops (nominal observer, each scenario's plant).

    Parameters
    ----------
    uncertainty : Uncertainty
    F : array_like, shape (1, 4)
        The state feedback.
    starts : sequence of array_like
        Starting observer gains.
    gain_limit : float
        The bound on ``||G||_F``.
    seed : int
        Seeds the gradient sampling.
    tol : float
        The roots' relative residual.
    time_limit : float, optional
        A wall-clock budget (seconds).
    max_evaluations : int, optional
        A budget of abscissa evaluations.
    check_points : int
        Points per field of the check grid.
    check_tol : float
        The check grid's tolerance on the objective.
    max_rounds : int
        Rounds of adding the check grid's worst point.
    **options
        Passed to the nonsmooth minimiser.

    Returns
    -------
    (SpectralDesign, RobustReport)
    """
    model_of = _Models()
    nominal = model_of(uncertainty.nominal)

    def design_round(scenarios, start):
        systems = [model_of(p) for p in scenarios]
        evaluators = [
            lambda G, t, sys=sys: coupled_observer_abscissa(sys, nominal, F, G, tol=t, complete=False)
            for sys in systems
        ]
        first = [start] if start is not None else []
        return _minimize(
            lambda G, t: _worst(evaluators, G, t),
            (nominal.dimension, nominal.C.shape[0]),
            first + list(starts),
            seed=seed,
            tol=tol,
            gain_limit=gain_limit,
            time_limit=time_limit,
            max_evaluations=max_evaluations,
            **options,
        )

    def check(p, G):
        return spectral_abscissa(observer_based_loop(model_of(p), nominal, F, G))

    return _adaptive(
        uncertainty, design_round, check, check_points=check_points, check_tol=check_tol, max_rounds=max_rounds
    )


def coefficient_polytope(
    uncertainty: Uncertainty, check_points: int = DEFAULT_CHECK_POINTS
) -> tuple[list[LinearDDE], dict]:
    """The vertices of the box of design-model coefficients ``(c, rho)`` spanned by the scenarios.

    The design model's ``A0``, ``A1`` and ``B`` (34) are affine in ``c`` and ``1/rho``, so the box
    ``[c_min, c_max] x [1/rho_max, 1/rho_min]`` maps onto a polytope of ``(A0, A1, B)`` whose vertices
    are its corners. ``c = n v0 (beta A - 1)/omega0`` is taken over the check grid and the corners
    (for fields that leave ``A`` unchanged, such as ``omega0`` and ``v0``, it is monotone in each
    and its extremes are at corners; fields that change ``A`` are sampled on the grid). Returns the
    vertex systems (at the nominal delay: the Razumikhin certificate holds for any bounded delay)
    and the ranges.

    Parameters
    ----------
    uncertainty : Uncertainty
    check_points : int
        Points per field of the grid.

    Returns
    -------
    (list of LinearDDE, dict)
    """
    from ..analysis.torsional import design_model_from_coefficients, torsional_design_model

    points = uncertainty.check_grid(check_points) + uncertainty.initial() + [uncertainty.nominal]
    c_values = [torsional_design_model(p).c for p in points]
    rho_values = [p.rho for p in points]
    tau = torsional_design_model(uncertainty.nominal).tau_n0
    ranges = {"c": (min(c_values), max(c_values)), "rho": (min(rho_values), max(rho_values))}
    vertices = [
        design_model_from_coefficients(c, rho, tau)
        for c in sorted(set(ranges["c"]))
        for rho in sorted(set(ranges["rho"]))
    ]
    return vertices, ranges


def check_over(
    uncertainty: Uncertainty, F, check_points: int = DEFAULT_CHECK_POINTS, *, input_delay: float = 0.0, string=None
) -> tuple[float, dict, float]:
    """(worst alpha of (44) over the check grid, where, alpha at the nominal point) for a gain ``F``.

    Parameters
    ----------
    uncertainty : Uncertainty
    F : array_like, shape (1, 4)
    check_points : int
        Points per field.
    input_delay : float
        The delay ``h >= 0`` through which the feedback acts.
    string : StringChain or ScaledString, optional
        The loops on that string, the gain on the bit's and the top drive's states.

    Returns
    -------
    (float, dict, float)
    """
    model_of = _Models(string)
    grid = uncertainty.check_grid(check_points)
    values = [spectral_abscissa(model_of.loop(p, F, input_delay)) for p in grid]
    worst = int(np.argmax(values))
    return (
        float(values[worst]),
        uncertainty.describe(grid[worst]),
        spectral_abscissa(model_of.loop(uncertainty.nominal, F, input_delay)),
    )
