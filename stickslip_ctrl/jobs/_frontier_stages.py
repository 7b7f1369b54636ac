"""The stages of ``reproduce`` that sweep the benchmark box: what top drive, what latency and what
string each compared controller bears (Figs. 16-18). Each takes the run's job (its parameters,
rig, output folder, figures and log) and the comparison's controllers."""

from __future__ import annotations

import math

from ..frontier import box_grid

#: the top drives of the frontier ``reproduce`` runs, in units of ``R0`` (``stickslip-ctrl compare``
#: runs every capacity of :data:`~stickslip_ctrl.frontier.DEFAULT_CAPACITIES` and both starts)
REPRODUCE_FRONTIER_CAPACITIES = (2.0, 5.0, math.inf)


def frontier_stage(job, comparison):
    """What top drive does each compared controller need (Fig. 16, frontier.csv): the fraction of a
    coarse grid of the benchmark box where it ends stick-slip from the Fig. 3 state under top drives
    of 2 and 5 ``R0`` and no torque limit (a rig's rate limit throughout)."""
    from ..frontier import top_drive_frontier

    params, rig = job.params, job.rig
    points, grid = _coarse_grid(job)
    rate = None if rig is None or rig.top_drive is None else rig.top_drive.rate_limit
    job.log(f"top-drive frontier on a {points} x {points} grid of the box, from the Fig. 3 state")
    frontier = top_drive_frontier(
        params,
        dict(comparison.controllers),
        capacities=REPRODUCE_FRONTIER_CAPACITIES,
        grid=grid,
        starts=("fig3",),
        rate_limit=rate,
        si_torque=None if rig is None or rig.physical is None else rig.physical.nominal_torque,
    )
    (job.out / "frontier.csv").write_text(frontier.table.to_csv(index=False))
    job.save(
        "fig16",
        frontier.figure(),
        f"Fig. 16: what top drive does each controller need? ({points} x {points} points of the box, Fig. 3 start)",
    )
    return frontier


def _coarse_grid(job) -> tuple[int, dict]:
    """The frontiers' grid of the benchmark box: points per field (2 quick, else 3) and field -> values."""
    points = 2 if job.quick else 3
    return points, box_grid(job.params, points)


def latency_stage(job, comparison):
    """How late and how slow may the rig's drive be (Fig. 17, latency_frontier.csv): the fraction of a
    coarse grid of the box where each compared controller ends stick-slip from the Fig. 3 state, against
    the latency at 100 Hz and against the control rate, under the rig's torque limits. Only for an SI
    rig, whose time scale turns ms into the model's time (None otherwise)."""
    from ..latency_frontier import latency_frontier

    rig = job.rig
    if rig is None or rig.physical is None:
        return None
    points, grid = _coarse_grid(job)
    job.log(f"latency frontier on a {points} x {points} grid of the box: the drive's latency and control rate")
    result = latency_frontier(
        job.params,
        dict(comparison.controllers),
        time_scale=rig.physical.time_scale,
        top_drive=rig.top_drive,
        grid=grid,
        quick=job.quick,
    )
    (job.out / "latency_frontier.csv").write_text(result.table.to_csv(index=False))
    job.save(
        "fig17",
        result.figure(),
        f"Fig. 17: how late and how slow may the drive be? ({points} x {points} points of the box, Fig. 3 start)",
    )
    return result


def spillover_stage(job, comparison):
    """Does each controller hold on a string with more than one mode (Fig. 18, spillover.csv): the
    loop's abscissa and the fraction of a coarse grid of the box where it ends stick-slip on the
    rig's multi-element strings beside the one-mode model, the package's string design included.
    Only for a rig with a ``[string]`` table (None otherwise)."""
    from ..spillover import spillover, string_design

    rig = job.rig
    if rig is None or rig.string is None:
        return None
    points, grid = _coarse_grid(job)
    job.log(f"spillover on a {points} x {points} grid of the box: every controller on the multi-element strings")
    name, design = string_design(rig)
    result = spillover(
        rig, {**dict(comparison.controllers), name: design}, grid=grid, quick=job.quick, top_drive=rig.top_drive
    )
    (job.out / "spillover.csv").write_text(result.table.to_csv(index=False))
    job.save(
        "fig18",
        result.figure(),
        f"Fig. 18: the closed-loop roots on the one-mode and the multi-element strings ({points} x {points} "
        "points of the box checked)",
    )
    return result
