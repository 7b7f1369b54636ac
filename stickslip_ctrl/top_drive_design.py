"""A design for a given top drive: the state feedback whose gain bound a top drive can apply.

The paper's designs decay fast because their gains are large, and a top drive cannot deliver the
torque they ask for (hundreds of ``R0`` at the switch-on). :func:`design_for_top_drive` walks the
low-gain end of the decay-rate/gain front instead: for each gain bound of ``gain_limits`` it
designs the spectral state feedback (worst case over the uncertainty box when one is given), runs
it on the full model under the top drive from the Fig. 3 state of a coarse grid of the box
(simulation in the loop), and keeps the bound whose law ends stick-slip at the most points
(ties: the faster worst-case decay). The result reports every candidate, so a user sees what the
top drive buys.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ._checks import check_count
from .errors import ArgumentError, ArgumentTypeError
from .params import DrillingParameters, split_physical
from .simulate import TopDrive

__all__ = ["TopDriveDesign", "design_for_top_drive", "DEFAULT_GAIN_LIMITS"]

#: the gain bounds ``||F||_2`` tried, from the low-gain end of the front up to a tenth of the
#: paper's own gain (3,418)
DEFAULT_GAIN_LIMITS = (10.0, 20.0, 30.0, 50.0, 100.0, 200.0, 300.0)


@dataclass(frozen=True)
class TopDriveDesign:
    """The design :func:`design_for_top_drive` keeps, with every candidate it tried.

    Attributes
    ----------
    design : StateFeedbackDesign
        The kept state feedback (its ``law(model)`` runs in the simulator).
    top_drive : TopDrive
        The top drive it was chosen for.
    gain_limit : float
        The kept gain bound.
    worst_abscissa : float
        Its worst linear abscissa over the check grid of the box (the nominal one without a box).
    eliminated : float
        The fraction of the coarse grid where it ends stick-slip under the top drive.
    candidates : pandas.DataFrame
        Per gain bound: ``gain_limit``, ``alpha`` (nominal), ``worst_abscissa``, ``eliminated`` and a
        count per verdict reason.
    seconds : float
        Wall time.
    """

    design: object
    top_drive: TopDrive
    gain_limit: float
    worst_abscissa: float
    eliminated: float
    candidates: object = field(repr=False)
    seconds: float = math.nan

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
        StateFeedback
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

    Returns
    -------
    TopDriveDesign

    Raises
    ------
    ArgumentTypeError
        ``top_drive`` is not a :class:`~stickslip_ctrl.simulate.TopDrive`.
    ArgumentError
        No gain bound, a bound that is not positive, too few points.
    NoStabilizingGainError
        With ``uncertainty``: no bound gave a design that stabilises every scenario (each
        candidate's failure is in its message).
    """
    import pandas as pd

    from .robustness import benchmark_box, sweep
    from .simulate import Scenario
    from .synthesis import design_state_feedback
    from .synthesis.robust import as_uncertainty, check_over
    from .synthesis.spectral import NoStabilizingGainError
    from .verdict import VERDICT_REASONS

    started = time.perf_counter()
    if not isinstance(top_drive, TopDrive):
        raise ArgumentTypeError(f"top_drive must be a TopDrive, got {type(top_drive).__name__}")
    limits = sorted(float(v) for v in np.atleast_1d(np.asarray(gain_limits, dtype=float)))
    if not limits or not all(v > 0 and math.isfinite(v) for v in limits):
        raise ArgumentError(f"gain_limits must be positive finite numbers, got {gain_limits!r}")
    points = check_count("points", points, minimum=2)
    nominal, _ = split_physical(params)
    if not isinstance(nominal, DrillingParameters):
        raise ArgumentTypeError(
            f"params must be DrillingParameters or a PhysicalDrillingSystem, got {type(params).__name__}"
        )
    box = benchmark_box(nominal) if uncertainty is None else uncertainty
    checked = as_uncertainty(nominal, box)
    grid = {name: np.linspace(low, high, points) for name, (low, high) in box.items()}
    scenario = Scenario("fig3 under the top drive", top_drive=top_drive)
    rows, designs = [], {}
    for limit in limits:
        options = {"gain_limit": limit, "seed": seed}
        if uncertainty is not None:
            options["uncertainty"] = uncertainty
        try:
            design = design_state_feedback(params, "spectral", **options)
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
        worst = check_over(checked, design.F)[0]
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
                "gain_limit": limit,
                "alpha": design.alpha,
                "worst_abscissa": worst,
                "eliminated": float(table.stick_slip_eliminated.mean()),
                "note": "",
                **{r: int((table.verdict_reason == r).sum()) for r in VERDICT_REASONS},
            }
        )
    candidates = pd.DataFrame.from_records(rows)
    tried = candidates[candidates.eliminated.notna()]
    if tried.empty:
        raise NoStabilizingGainError(
            f"no gain bound of {limits} gives a state feedback that stabilises every scenario of the box; "
            "try larger bounds",
            gain=None,
            abscissa=float(candidates.worst_abscissa.min()),
            design=None,
        )
    best = tried.sort_values(["eliminated", "worst_abscissa"], ascending=[False, True]).iloc[0]
    return TopDriveDesign(
        design=designs[float(best.gain_limit)],
        top_drive=top_drive,
        gain_limit=float(best.gain_limit),
        worst_abscissa=float(best.worst_abscissa),
        eliminated=float(best.eliminated),
        candidates=candidates,
        seconds=time.perf_counter() - started,
    )
