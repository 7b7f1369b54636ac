"""One chunk of a sweep: every design's law on a batch of samples, with its linear and nonlinear verdicts."""

from __future__ import annotations

import math

import numpy as np

from ..params import DrillingParameters
from ..verdict import judge_run

__all__ = ["run_chunk"]


#: spacing of the simulated output in a sweep (the verdicts come from the events, not from it)
SWEEP_OUTPUT_STEP = 0.05


def _design_laws(designs: dict, model, scenario) -> dict:
    """name -> the simulator law of each design, built on the nominal ``model`` in ``scenario``
    (:meth:`~stickslip_ctrl.simulate.Scenario.law`; plain picklable objects for the workers)."""
    laws = {}
    for name, design in designs.items():
        try:
            laws[name] = scenario.law(design, model)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"design {name!r}: {exc}") from None
    return laws


def _linear_verdict(sample, law):
    """(abscissa, status) of the simulated loop's linear model at ``sample`` (:mod:`.verdict`)."""
    from ..analysis import torsional_design_model
    from ..dde import SpectrumConvergenceError
    from ..errors import NoAxialLimitCycleError
    from ..verdict import controller_abscissa

    try:
        return controller_abscissa(torsional_design_model(sample), law).abscissa, "ok"
    except NoAxialLimitCycleError:
        return math.nan, "no axial limit cycle"
    except SpectrumConvergenceError:
        return math.nan, "spectrum did not converge"


def _simulate_each(samples, controller, init, t_end, top_drive, max_steps=None, stuck_bit="settling", string=None):
    """The batch in one run; if a sample is refused (``ValueError``), each sample alone, the refused
    ones reported by their message (batch = single runs, so the others are unchanged)."""
    from ..simulate import simulate

    kwargs = dict(
        t_end=t_end,
        controller=controller,
        initial=init,
        output_step=SWEEP_OUTPUT_STEP,
        top_drive=top_drive,
        stuck_bit=stuck_bit,
        string=string,
    )
    if max_steps is not None:
        kwargs["max_steps"] = max_steps
    try:
        run = simulate(samples, **kwargs)
        return [(run, k, "") for k in range(len(samples))]
    except ValueError:
        pass
    results = []
    for p in samples:
        try:
            results.append((simulate([p], **kwargs), 0, ""))
        except ValueError as exc:
            results.append((None, 0, str(exc)))
    return results


def run_chunk(task: dict):
    """Evaluate one chunk of samples for every design; returns a pandas DataFrame (picklable task).

    Parameters
    ----------
    task : dict
        The chunk: its index, first sample, rows, fields, the nominal parameters, the laws, the
        horizon, the verdict window, the initial conditions and the top drive.

    Returns
    -------
    pandas.DataFrame
        One row per sample and design.
    """
    import pandas as pd

    nominal = DrillingParameters(**task["nominal"])
    fields, rows, first = task["fields"], np.asarray(task["rows"]), task["first"]
    samples = [nominal.replace(**dict(zip(fields, row, strict=False))) for row in rows]
    window = tuple(task["window"])
    records = []
    for name, law in task["designs"].items():
        runs = _simulate_each(
            samples,
            law,
            task["initial"],
            task["t_end"],
            task["top_drive"],
            task.get("max_steps"),
            task.get("stuck_bit", "settling"),
            task.get("string"),
        )
        # the window metrics of each distinct run (one batch, or one run per sample after a refusal)
        distinct = {id(run): run for run, _, _ in runs if run is not None}
        metrics = {key: run.torsional_stick_fraction(window) for key, run in distinct.items()}
        restarts = {key: run.restart_torque() for key, run in distinct.items()}
        peaks = {key: run.peak_torque() for key, run in distinct.items()}
        for k, (p, (run, b, refused)) in enumerate(zip(samples, runs, strict=False)):
            linear, linear_status = _linear_verdict(p, law)
            row = {
                "sample": first + k,
                **{f: float(v) for f, v in zip(fields, rows[k], strict=False)},
                "design": name,
                "linear_abscissa": float(linear),
                "linear_stable": bool(linear < 0) if linear == linear else None,
                "linear_status": linear_status,
            }
            if run is None:
                row.update(
                    status="not simulated",
                    message=refused,
                    bit_bounce=False,
                    torsional_stick_fraction=math.nan,
                    bit_speed_range=math.nan,
                    mean_bit_speed=math.nan,
                    peak_torque=math.nan,
                    restart_torque=math.nan,
                    stick_slip_eliminated=False,
                    verdict_reason="not simulated",
                )
            else:
                verdict = judge_run(run, window, b)
                stick_fraction = metrics[id(run)]
                stick = float(stick_fraction[b]) if run.stop_time[b] >= window[0] else math.nan
                row.update(
                    status=run.status[b],
                    message="",
                    bit_bounce=run.events[b].bit_bounce is not None,
                    torsional_stick_fraction=stick,
                    bit_speed_range=verdict.speed_range,
                    mean_bit_speed=verdict.mean_speed,
                    peak_torque=float(peaks[id(run)][b]),
                    restart_torque=float(restarts[id(run)][b]),
                    stick_slip_eliminated=verdict.eliminated,
                    verdict_reason=verdict.reason or "",  # "": eliminated (a string in every chunk and file)
                )
            records.append(row)
    frame = pd.DataFrame.from_records(records)
    frame["linear_stable"] = frame["linear_stable"].astype("boolean")  # NA where no linear verdict exists
    return frame
