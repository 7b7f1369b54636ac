"""A design for a given top drive: the state feedback whose gain bound a top drive can apply.

The paper's designs decay fast because their gains are large, and a top drive cannot deliver the
torque they ask for (hundreds of ``R0`` at the switch-on). :func:`design_for_top_drive` walks the
low-gain end of the decay-rate/gain front instead: for each gain bound of ``gain_limits`` it
designs the spectral state feedback (worst case over the uncertainty box when one is given), runs
it on the full model under the top drive from the Fig. 3 state of a coarse grid of the box
(simulation in the loop), and keeps the bound whose law ends stick-slip at the most points
(ties: the faster worst-case decay). The result reports every candidate, so a user sees what the
top drive buys.

With ``schedule=k`` each candidate is a gain schedule instead (:class:`ScheduledDesign`): the
spectral state feedback designed at every node of a ``k``-per-field grid of the box, applied on
each plant at the gain interpolated at its operating point
(:class:`~stickslip_ctrl.simulate.ScheduledStateFeedback`); a rig knows its set-point ``omega0`` and
measures its rate of penetration ``v0``. One gain for the whole box has to stabilise its most
velocity-weakening corner too, which a low gain cannot (its worst abscissa over the box stays
positive); a schedule lets each point keep a low gain of its own.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ._checks import check_count, check_real
from .analysis import torsional_design_model
from .drive_loop import measurement_delay
from .errors import ArgumentError, ArgumentTypeError
from .loop_gains import loop_gains
from .params import DrillingParameters, split_physical
from .simulate import TopDrive

__all__ = ["TopDriveDesign", "ScheduledDesign", "design_for_top_drive", "DEFAULT_GAIN_LIMITS"]

#: the gain bounds ``||F||_2`` tried, from the low-gain end of the front up to a tenth of the
#: paper's own gain (3,418)
DEFAULT_GAIN_LIMITS = (10.0, 20.0, 30.0, 50.0, 100.0, 200.0, 300.0)


@dataclass(frozen=True, eq=False)
class ScheduledDesign:
    """State feedback gains designed at the nodes of a grid of the operating box (gain scheduling).

    Attributes
    ----------
    fields : tuple of str
        The scheduled fields (the box's).
    axes : tuple of ndarray
        The node values of each field.
    gains : ndarray, shape (*(len(a) for a in axes), 4)
        The spectral design's ``F`` at each node.
    alphas : ndarray
        Each node's design abscissa.
    node_gain_limits : ndarray
        The gain bound each node was designed under (the candidate's, or the next larger one
        where no gain within it stabilises the node).
    nominal : DrillingParameters
        The plant the unscheduled parameters come from.
    """

    fields: tuple
    axes: tuple
    gains: np.ndarray
    alphas: np.ndarray
    node_gain_limits: np.ndarray
    nominal: DrillingParameters

    def law(self, model=None, *, switch_on: float = 0.0, baseline_speed_gain: float | None = None):
        """The scheduled law: on each plant, the gain interpolated at its operating point.

        Parameters
        ----------
        model : TorsionalDesignModel, optional
            Unused: the law chooses each plant's model itself (accepted so that every design has
            the same ``law(model)``).
        switch_on : float
        baseline_speed_gain : float, optional
            Default the rig's speed-loop gain.

        Returns
        -------
        ScheduledStateFeedback
        """
        from .simulate import RIG_SPEED_GAIN
        from .simulate.scheduled import ScheduledStateFeedback

        gain = RIG_SPEED_GAIN if baseline_speed_gain is None else baseline_speed_gain
        return ScheduledStateFeedback(
            fields=self.fields,
            axes=self.axes,
            gains=self.gains,
            nominal=self.nominal,
            switch_on=switch_on,
            baseline_speed_gain=gain,
        )

    def gain_at(self, params) -> np.ndarray:
        """The interpolated gain at ``params`` (:meth:`ScheduledStateFeedback.gain_at`).

        Parameters
        ----------
        params : DrillingParameters

        Returns
        -------
        ndarray, shape (1, 4)
        """
        return self.law().gain_at(params)


def _scheduled_design(nominal, box, nodes, limit, limits, seed, memo=None, latency=0.0, string=None) -> ScheduledDesign:
    """The spectral design at every node of a ``nodes``-per-field grid of ``box`` under ``limit``
    (the next larger bound of ``limits`` at a node no gain within it stabilises). ``memo`` keeps
    each node's outcome per bound across the candidates (a seeded design is the same every time)."""
    from .synthesis import design_state_feedback
    from .synthesis.spectral import NoStabilizingGainError

    memo = {} if memo is None else memo
    fields = tuple(box)
    axes = tuple(np.linspace(low, high, nodes) for low, high in box.values())
    shape = tuple(a.size for a in axes)
    gains, alphas, used = np.empty((*shape, 4)), np.empty(shape), np.empty(shape)
    for index in np.ndindex(*shape):
        point = nominal.replace(**{f: float(a[i]) for f, a, i in zip(fields, axes, index, strict=True)})
        for bound in [v for v in limits if v >= limit]:
            if (index, bound) not in memo:
                try:
                    memo[(index, bound)] = design_state_feedback(
                        point, "spectral", gain_limit=bound, seed=seed, latency=latency, string=string
                    )
                except NoStabilizingGainError as exc:
                    memo[(index, bound)] = exc
            design = memo[(index, bound)]
            if not isinstance(design, NoStabilizingGainError):
                break
        else:
            raise design
        gains[index], alphas[index], used[index] = design.F[0], design.alpha, bound
    return ScheduledDesign(fields, axes, gains, alphas, used, nominal)


def _worst_scheduled(checked, design: ScheduledDesign, points: int, latency: float = 0.0, string=None) -> float:
    """The worst abscissa of the scheduled loop over the check grid (each point's own gain, acting
    ``latency`` late, on ``string`` if given)."""
    from .dde import spectral_abscissa
    from .synthesis.robust import _Models

    loops = _Models(string)
    return max(spectral_abscissa(loops.loop(p, design.gain_at(p), latency)) for p in checked.check_grid(points))


@dataclass(frozen=True)
class TopDriveDesign:
    """The design :func:`design_for_top_drive` keeps, with every candidate it tried.

    Attributes
    ----------
    design : StateFeedbackDesign or ScheduledDesign
        The kept state feedback, one gain or a schedule (its ``law(model)`` runs in the simulator).
    top_drive : TopDrive
        The top drive it was chosen for.
    gain_limit : float
        The kept gain bound.
    worst_abscissa : float
        Its worst linear abscissa over the check grid of the box (the nominal one without a box).
    eliminated : float
        The fraction of the coarse grid where it ends stick-slip under the top drive.
    candidates : pandas.DataFrame
        Per gain bound: ``gain_limit``, ``alpha`` (nominal), ``worst_abscissa``, ``eliminated``,
        ``bit_torque_gain`` and ``noise_gain`` (the nominal loop's H-infinity gains,
        :func:`~stickslip_ctrl.loop_gains.loop_gains`) and a count per verdict reason.
    seconds : float
        Wall time.
    gains : LoopGains or None
        The kept design's nominal loop gains.
    latency : float
        The delay through which the candidates' feedback acted in their design and checks.
    """

    design: object
    top_drive: TopDrive
    gain_limit: float
    worst_abscissa: float
    eliminated: float
    candidates: object = field(repr=False)
    seconds: float = math.nan
    gains: object = None
    latency: float = 0.0

    def law(self, model, *, switch_on: float = 0.0, baseline_speed_gain: float | None = None):
        """The kept design's law on ``model`` (see :meth:`StateFeedbackDesign.law`).

        Parameters
        ----------
        model : TorsionalDesignModel
        switch_on : float
        baseline_speed_gain : float, optional
            Default the rig's speed-loop gain.

        Returns
        -------
        StateFeedback or ScheduledStateFeedback
        """
        from .simulate import RIG_SPEED_GAIN

        gain = RIG_SPEED_GAIN if baseline_speed_gain is None else baseline_speed_gain
        return self.design.law(model, switch_on=switch_on, baseline_speed_gain=gain)


def design_for_top_drive(
    params,
    top_drive: TopDrive,
    *,
    uncertainty=None,
    gain_limits=DEFAULT_GAIN_LIMITS,
    points: int = 3,
    t_end: float = 200.0,
    seed: int = 0,
    workers: int | None = None,
    stuck_bit: str = "settling",
    schedule: int | None = None,
    max_bit_torque_gain: float | None = None,
    latency: float | None = None,
    string=None,
) -> TopDriveDesign:
    """The state feedback for ``top_drive``: the gain bound whose law ends stick-slip most often.

    Parameters
    ----------
    params : DrillingParameters or PhysicalDrillingSystem
        The nominal plant.
    top_drive : TopDrive
        The machine, for example ``TopDrive.with_capacity(params, 5.0)``.
    uncertainty : dict, optional
        ``field -> (low, high)``: design worst case over this box and judge on a grid of it
        (default: the nominal design, judged on the benchmark box).
    gain_limits : sequence of float
        The bounds on ``||F||_2`` tried (module docstring).
    points : int
        Grid points per field of the coarse grid the candidates are run on (>= 2).
    t_end : float
        The horizon of those runs.
    seed : int
        The designs' seed.
    workers : int, optional
        Worker processes of the runs.
    stuck_bit : {"settling", "held"}
        The stuck-bit rule of the runs (:func:`~stickslip_ctrl.simulate.simulate`).
    schedule : int, optional
        Nodes per field of a gain schedule over the box (>= 2; :class:`ScheduledDesign`): each
        candidate designs the spectral state feedback at every node under its gain bound, and
        the law applies the gain interpolated at each plant's operating point. Default: one gain.
    max_bit_torque_gain : float, optional
        Keep only candidates whose nominal loop passes at most this multiple of a torque at the
        bit on to the top drive (the H-infinity norm ``bit_torque_gain``; it is at least 1, the
        static balance of the string); the others are not run.
    latency : float, optional
        The delay ``h >= 0`` through which the candidates' feedback acts in their design and
        linear checks (``design_state_feedback(..., latency=h)``). Default the drive's own: its
        measurement latency plus half its control period (the zero-order hold's mean delay), zero
        for a continuous drive. The drive's torque lag is a state of the runs, not a delay here.
    string : StringChain or ScaledString, optional
        A multi-element string (:func:`~stickslip_ctrl.string.string_chain`): the candidates are
        designed and checked on its loop (``design_state_feedback(..., string=)``) and run on it.
        The loop gains stay the one-mode model's.

    Returns
    -------
    TopDriveDesign

    Raises
    ------
    ArgumentTypeError
        ``top_drive`` is not a :class:`~stickslip_ctrl.simulate.TopDrive`.
    ArgumentError
        No gain bound, a bound that is not positive, too few points, a ``max_bit_torque_gain``
        below 1 or that no candidate meets (their gains in the message).
    NoStabilizingGainError
        With ``uncertainty``: no bound gave a design that stabilises every scenario (each
        candidate's failure is in its message).
    """
    import pandas as pd

    from .robustness import benchmark_box, sweep
    from .simulate import Scenario
    from .synthesis.robust import as_uncertainty
    from .synthesis.spectral import NoStabilizingGainError
    from .verdict import VERDICT_REASONS

    started = time.perf_counter()
    if not isinstance(top_drive, TopDrive):
        raise ArgumentTypeError(f"top_drive must be a TopDrive, got {type(top_drive).__name__}")
    limits = sorted(float(v) for v in np.atleast_1d(np.asarray(gain_limits, dtype=float)))
    if not limits or not all(v > 0 and math.isfinite(v) for v in limits):
        raise ArgumentError(f"gain_limits must be positive finite numbers, got {gain_limits!r}")
    points = check_count("points", points, minimum=2)
    if max_bit_torque_gain is not None:
        max_bit_torque_gain = check_real("max_bit_torque_gain", max_bit_torque_gain, positive=True)
        if max_bit_torque_gain < 1.0:
            raise ArgumentError(
                f"max_bit_torque_gain must be >= 1 (the static balance passes the bit's torque on whole), "
                f"got {max_bit_torque_gain!r}"
            )
    if schedule is not None:
        schedule = check_count("schedule", schedule, minimum=2)
    latency = measurement_delay(top_drive) if latency is None else check_real("latency", latency, nonnegative=True)
    nominal, _ = split_physical(params)
    if not isinstance(nominal, DrillingParameters):
        raise ArgumentTypeError(
            f"params must be DrillingParameters or a PhysicalDrillingSystem, got {type(params).__name__}"
        )
    box = benchmark_box(nominal) if uncertainty is None else uncertainty
    checked = as_uncertainty(nominal, box)
    grid = {name: np.linspace(low, high, points) for name, (low, high) in box.items()}
    scenario = Scenario("fig3 under the top drive", top_drive=top_drive, stuck_bit=stuck_bit, string=string)
    model = torsional_design_model(nominal)
    rows, designs, nodes = [], {}, {}  # nodes: a schedule's node designs, shared by the candidates
    for limit in limits:
        try:
            design, alpha, worst = _candidate(
                params, checked, box, uncertainty, schedule, limit, limits, seed, nodes, latency, string
            )
        except NoStabilizingGainError as exc:  # no gain this small stabilises every scenario
            rows.append(
                {
                    "gain_limit": limit,
                    "alpha": math.nan,
                    "worst_abscissa": exc.abscissa,
                    "eliminated": math.nan,
                    "note": str(exc),
                }
            )
            continue
        gains = loop_gains(model, design.law(model))
        row = {"gain_limit": limit, "alpha": alpha, "worst_abscissa": worst, "bit_torque_gain": gains.bit_torque}
        row["noise_gain"] = gains.noise
        if max_bit_torque_gain is not None and not gains.bit_torque <= max_bit_torque_gain:
            rows.append({**row, "eliminated": math.nan, "note": "bit-torque gain above max_bit_torque_gain"})
            continue  # not run: it could not be kept
        table = sweep(
            {"candidate": design},
            params=nominal,
            grid=grid,
            t_end=t_end,
            scenario=scenario,
            workers=workers,
            progress=False,
        ).table
        designs[limit] = design
        rows.append(
            {
                **row,
                "eliminated": float(table.stick_slip_eliminated.mean()),
                "note": "",
                **{r: int((table.verdict_reason == r).sum()) for r in VERDICT_REASONS},
            }
        )
    candidates = pd.DataFrame.from_records(rows)
    tried = candidates[candidates.eliminated.notna()]
    if tried.empty and max_bit_torque_gain is not None and candidates.bit_torque_gain.notna().any():
        raise ArgumentError(
            f"no candidate's bit-torque gain is within max_bit_torque_gain={max_bit_torque_gain:g}: theirs are "
            + ", ".join(
                f"{g:.4g} (gain bound {b:g})"
                for b, g in zip(candidates.gain_limit, candidates.bit_torque_gain, strict=True)
            )
        )
    if tried.empty:
        raise NoStabilizingGainError(
            f"no gain bound of {limits} gives a state feedback that stabilises every scenario of the box; "
            "try larger bounds",
            gain=None,
            abscissa=float(candidates.worst_abscissa.min()),
            design=None,
        )
    best = tried.sort_values(["eliminated", "worst_abscissa"], ascending=[False, True]).iloc[0]
    kept = designs[float(best.gain_limit)]
    return TopDriveDesign(
        design=kept,
        top_drive=top_drive,
        gain_limit=float(best.gain_limit),
        worst_abscissa=float(best.worst_abscissa),
        eliminated=float(best.eliminated),
        candidates=candidates,
        seconds=time.perf_counter() - started,
        gains=loop_gains(model, kept.law(model)),
        latency=latency,
    )


def _candidate(params, checked, box, uncertainty, schedule, limit, limits, seed, nodes, latency, string=None):
    """One candidate under the gain bound ``limit``: ``(design, alpha, worst abscissa over the box)``
    (a schedule's alpha is its worst node's; ``nodes`` memoises its node designs across candidates);
    the feedback acts ``latency`` late throughout, on ``string`` if given."""
    from .synthesis import design_state_feedback
    from .synthesis.robust import DEFAULT_CHECK_POINTS, check_over

    if schedule is not None:
        design = _scheduled_design(checked.nominal, box, schedule, limit, limits, seed, nodes, latency, string)
        worst = _worst_scheduled(checked, design, DEFAULT_CHECK_POINTS, latency, string)
        return design, float(np.max(design.alphas)), worst
    options = {"gain_limit": limit, "seed": seed, "latency": latency, "string": string}
    if uncertainty is not None:
        options["uncertainty"] = uncertainty
    design = design_state_feedback(params, "spectral", **options)
    return design, design.alpha, check_over(checked, design.F, input_delay=latency, string=string)[0]
