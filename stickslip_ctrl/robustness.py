"""Gain robustness across parameters: how far a design can be trusted off its design point.

:func:`sweep` evaluates designs (gains designed once, on the nominal parameters) over parameter
variations, a grid over named fields or seeded random samples within bounds. Per sample and
design it records

* the linear verdict: the spectral abscissa of the linear model of the loop that is simulated,
  *at that sample* (:func:`stickslip_ctrl.verdict.loop_system`): the rig's speed loop for the
  open loop (``None``), (44) for state feedback, and for output feedback the coupled 8-state loop
  of the sample's plant with the nominal observer (off the design point the separation principle
  does not hold). Where the sample has no averaged model (no axial limit cycle), the abscissa is
  NaN and ``linear_status`` says why;
* the nonlinear verdict: the full model from the Fig. 3 initial conditions with the controller
  as built on the nominal design model (feedforward, twist offset and observer of the design
  point), through the batched simulator: stick-slip eliminated or not on the verdict window
  (:mod:`stickslip_ctrl.verdict`, the same window for every design), bit bounce, metrics. The
  full model needs no averaging, so those columns are filled even where the linear ones are not.

Work is split into chunks of samples; each chunk is one batched simulation. The embedded
backend runs chunks in a local process pool; ``backend="dask"`` runs the same chunks on a Dask
cluster (a ``LocalCluster`` when ``address`` is None). Chunks are written to ``out`` as Parquet
files as they finish, so an interrupted sweep resumes where it stopped; the table is the same
whichever backend ran it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import multiprocessing
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._checks import check_count, check_real
from .dde.system import as_real_matrix
from .errors import ArgumentError, ArgumentTypeError
from .params import DrillingParameters, besselink2016
from .verdict import stick_slip_eliminated

__all__ = ["SweepSpec", "SweepPlan", "SweepResult", "sweep", "plan_sweep", "parse_grid", "parse_bounds",
           "benchmark_box", "DEFAULT_T_END"]

#: default simulated time per sample: the verdict window (:mod:`stickslip_ctrl.verdict`) of the
#: default open loop needs at least 36.9; 60 leaves its window [39.2, 60] after the transient
DEFAULT_T_END = 60.0
#: robustness maps (:meth:`SweepResult.map_figure`) have at most this many panels per row
MAP_COLUMNS = 4
#: spacing of the simulated output in a sweep (the verdicts come from the events, not from it)
SWEEP_OUTPUT_STEP = 0.05

_FIELDS = tuple(f.name for f in dataclasses.fields(DrillingParameters))
_VARIABLE = tuple(f for f in _FIELDS if f != "n")


def parse_grid(text: str) -> tuple[str, np.ndarray]:
    """``"omega0=3:9:13"`` -> ``("omega0", linspace(3, 9, 13))`` (``field=value`` for a single value)."""
    if "=" not in text:
        raise ArgumentError(f"a grid is field=start:stop:count, got {text!r}")
    name, spec = text.split("=", 1)
    parts = spec.split(":")
    try:
        if len(parts) == 1:
            values = np.array([float(parts[0])])
        elif len(parts) == 3:
            values = np.linspace(float(parts[0]), float(parts[1]), int(parts[2]))
        else:
            raise ValueError
    except ValueError as exc:
        raise ArgumentError(f"a grid is field=start:stop:count (or field=value), got {text!r}") from exc
    return name.strip(), values


def parse_bounds(text: str) -> tuple[str, tuple[float, float]]:
    """``"omega0=3:9"`` -> ``("omega0", (3.0, 9.0))``: an interval of a field (``low <= high``)."""
    name, _, spec = text.partition("=")
    parts = spec.split(":")
    try:
        if not name.strip() or len(parts) != 2:
            raise ValueError
        low, high = float(parts[0]), float(parts[1])
    except ValueError as exc:
        raise ArgumentError(f"bounds are field=low:high, got {text!r}") from exc
    if not (math.isfinite(low) and math.isfinite(high) and low <= high):
        raise ArgumentError(f"bounds need finite low <= high, got {text!r}")
    return name.strip(), (low, high)


def benchmark_box(params: DrillingParameters) -> dict:
    """The benchmark uncertainty box: ``omega0`` in [3, 9], ``v0`` in [0.5, 1.5] x the nominal."""
    return {"omega0": (3.0, 9.0), "v0": (0.5 * params.v0, 1.5 * params.v0)}


@dataclass(frozen=True)
class SweepSpec:
    """The samples of a sweep: one row of field values per sample (validated, deterministic)."""

    fields: tuple[str, ...]
    values: np.ndarray  # (samples, len(fields))

    @classmethod
    def build(cls, grid=None, samples=None, bounds=None, seed=0) -> SweepSpec:
        if (grid is None) == (samples is None):
            raise ArgumentError("give either grid (a dict field -> values) or samples with bounds, not both/neither")
        if grid is not None:
            if not isinstance(grid, dict) or not grid:
                raise ArgumentError("grid must be a non-empty dict field -> sequence of values")
            names, axes = [], []
            for name, values in grid.items():
                _check_field(name)
                arr = np.atleast_1d(np.asarray(values, dtype=float))
                if arr.ndim != 1 or arr.size == 0:
                    raise ArgumentError(f"grid[{name!r}] is an empty range")
                if not np.all(np.isfinite(arr)):
                    raise ArgumentError(f"grid[{name!r}] contains non-finite values")
                names.append(name)
                axes.append(arr)
            mesh = np.meshgrid(*axes, indexing="ij")
            return cls(tuple(names), np.stack([m.ravel() for m in mesh], axis=1))
        if isinstance(samples, bool) or int(samples) != samples or samples < 1:
            raise ArgumentError(f"samples must be a positive integer, got {samples!r}")
        if not isinstance(bounds, dict) or not bounds:
            raise ArgumentError("random samples need bounds: a dict field -> (low, high)")
        names, lows, highs = [], [], []
        for name, pair in bounds.items():
            _check_field(name)
            try:
                lo, hi = (float(v) for v in pair)
            except (TypeError, ValueError) as exc:
                raise ArgumentError(f"bounds[{name!r}] must be a pair (low, high), got {pair!r}") from exc
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ArgumentError(f"bounds[{name!r}] must be finite, got {pair!r}")
            if not lo < hi:
                raise ArgumentError(f"bounds[{name!r}] is an empty range: low {lo} must be below high {hi}")
            names.append(name)
            lows.append(lo)
            highs.append(hi)
        rng = np.random.default_rng(seed)
        u = rng.uniform(size=(int(samples), len(names)))
        return cls(tuple(names), np.array(lows) + u * (np.array(highs) - np.array(lows)))

    def parameters(self, base: DrillingParameters) -> list[DrillingParameters]:
        return [base.replace(**dict(zip(self.fields, row, strict=False))) for row in self.values]


def _check_field(name):
    if name not in _VARIABLE:
        raise ArgumentError(f"unknown or fixed parameter field {name!r}; sweepable fields are {list(_VARIABLE)}")


@dataclass(frozen=True)
class SweepResult:
    """The sweep table (one row per sample and design) and what produced it."""

    table: object  # pandas.DataFrame
    fields: tuple[str, ...]
    designs: tuple[str, ...]
    out: Path | None = None
    chunks_run: int = 0
    chunks_reused: int = 0
    window: tuple[float, float] | None = None  # the verdict window every design was judged on

    def robustness(self):
        """Per design: the fraction of samples where stick-slip is eliminated, and where the loop is linearly stable.

        ``linearly_stable`` is the fraction among the samples that have a linear verdict;
        ``linear_unknown`` counts those that have none (``linear_status``), ``not_simulated`` those
        the full model refused (``message``).
        """
        t = self.table.assign(linear_unknown=self.table["linear_stable"].isna(),
                              not_simulated=self.table["status"] == "not simulated")
        grouped = t.groupby("design", sort=False)
        return grouped.agg(eliminated=("stick_slip_eliminated", "mean"), linearly_stable=("linear_stable", "mean"),
                           bit_bounce=("bit_bounce", "mean"), samples=("sample", "count"),
                           linear_unknown=("linear_unknown", "sum"), not_simulated=("not_simulated", "sum"))

    def map_figure(self, x: str, y: str):
        """Robustness maps over two swept fields, one panel per design: stable / stick-slip / bit bounce."""
        from matplotlib.colors import ListedColormap
        from matplotlib.figure import Figure

        columns = min(len(self.designs), MAP_COLUMNS)
        rows = -(-len(self.designs) // columns)
        fig = Figure(figsize=(4 * columns, 3.6 * rows))
        axes = np.atleast_1d(fig.subplots(rows, columns, sharey=True, squeeze=False)).ravel()
        for ax in axes[len(self.designs):]:
            ax.set_visible(False)
        cmap = ListedColormap(["tab:green", "tab:orange", "tab:red"])
        for ax, name in zip(axes, self.designs, strict=False):
            d = self.table[self.table.design == name]
            code = np.where(d.bit_bounce, 2, np.where(d.stick_slip_eliminated, 0, 1))
            ax.scatter(d[x], d[y], c=code, cmap=cmap, vmin=0, vmax=2, s=30, marker="s")
            ax.set_title(name)
            ax.set_xlabel(x)
        for ax in axes[::columns]:
            ax.set_ylabel(y)
        fig.suptitle("green: stick-slip eliminated, orange: stick-slip, red: bit bounce")
        return fig


def _design_entries(designs: dict):
    """name -> (kind, F, G) with plain arrays, for pickling to workers; a simulator law or a
    baseline is ``("law", law, None)``."""
    from .baselines import Baseline
    from .synthesis import OutputFeedbackDesign, StateFeedbackDesign

    entries = {}
    for name, design in designs.items():
        if design is None:
            entries[name] = ("open", None, None)
        elif isinstance(design, Baseline):
            entries[name] = ("law", design.controller, None)
        elif hasattr(design, "pack") and hasattr(design, "torque_range"):
            entries[name] = ("law", design, None)
        elif isinstance(design, OutputFeedbackDesign):
            entries[name] = ("output", np.asarray(design.F), np.asarray(design.G))
        elif isinstance(design, StateFeedbackDesign):
            entries[name] = ("state", np.asarray(design.F), None)
        elif isinstance(design, (np.ndarray, list, tuple)):
            entries[name] = ("state", as_real_matrix(design, f"design {name!r} (a bare gain F)", (1, 4)), None)
        else:
            raise ArgumentTypeError(f"design {name!r} must be None (open loop), a StateFeedbackDesign, an "
                                    f"OutputFeedbackDesign, a bare gain F of shape (1, 4), a baseline "
                                    f"(stickslip_ctrl.baselines) or a simulator law, got {type(design).__name__}")
    return entries


def _controller(kind, F, G, nominal_model):
    from .simulate import observer_feedback, open_loop, state_feedback

    if kind == "law":
        return F
    if kind == "open":
        return open_loop(nominal_model)
    if kind == "state":
        return state_feedback(nominal_model, F)
    return observer_feedback(nominal_model, F, G)


def _linear_verdict(sample, kind, F, G, nominal_model):
    """(abscissa, status) of the simulated loop's linear model at ``sample`` (:mod:`.verdict`)."""
    from .analysis import torsional_design_model
    from .dde import SpectrumConvergenceError
    from .errors import NoAxialLimitCycleError
    from .verdict import controller_abscissa, loop_abscissa

    try:
        model = torsional_design_model(sample)
        if kind == "law":
            return controller_abscissa(model, F).abscissa, "ok"
        return loop_abscissa(model, kind, F=F, G=G, observer_model=nominal_model), "ok"
    except NoAxialLimitCycleError:
        return math.nan, "no axial limit cycle"
    except SpectrumConvergenceError:
        return math.nan, "spectrum did not converge"


def _simulate_each(samples, controller, init, t_end):
    """The batch in one run; if a sample is refused (``ValueError``), each sample alone, the refused
    ones reported by their message (batch = single runs, so the others are unchanged)."""
    from .simulate import simulate

    kwargs = dict(t_end=t_end, controller=controller, initial=init, output_step=SWEEP_OUTPUT_STEP)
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
    """Evaluate one chunk of samples for every design; returns a pandas DataFrame (picklable task)."""
    import pandas as pd

    from .analysis import torsional_design_model
    from .simulate import fig3_initial_conditions

    nominal = DrillingParameters(**task["nominal"])
    fields, rows, first = task["fields"], np.asarray(task["rows"]), task["first"]
    samples = [nominal.replace(**dict(zip(fields, row, strict=False))) for row in rows]
    nominal_model = torsional_design_model(nominal)
    init = fig3_initial_conditions(nominal, nominal_model)
    window = tuple(task["window"])
    records = []
    for name, (kind, F, G) in task["designs"].items():
        runs = _simulate_each(samples, _controller(kind, F, G, nominal_model), init, task["t_end"])
        # the window metrics of each distinct run (one batch, or one run per sample after a refusal)
        metrics = {id(run): (run.torsional_stick_fraction(window), run.bit_speed_range(window))
                   for run, _, _ in runs if run is not None}
        for k, (p, (run, b, refused)) in enumerate(zip(samples, runs, strict=False)):
            linear, linear_status = _linear_verdict(p, kind, F, G, nominal_model)
            row = {"sample": first + k, **{f: float(v) for f, v in zip(fields, rows[k], strict=False)}, "design": name,
                   "linear_abscissa": float(linear), "linear_stable": bool(linear < 0) if linear == linear else None,
                   "linear_status": linear_status}
            if run is None:
                row.update(status="not simulated", message=refused, bit_bounce=False,
                           torsional_stick_fraction=math.nan, bit_speed_range=math.nan, stick_slip_eliminated=False)
            else:
                ok = run.status[b] == "ok"
                bounce = run.events[b].bit_bounce
                stick_fraction, speed_range = metrics[id(run)]
                stick = float(stick_fraction[b]) if run.stop_time[b] >= window[0] else math.nan
                row.update(status=run.status[b], message="", bit_bounce=bounce is not None,
                           torsional_stick_fraction=stick, bit_speed_range=float(speed_range[b]) if ok else math.nan,
                           stick_slip_eliminated=stick_slip_eliminated(run.status[b], stick, bounce))
            records.append(row)
    frame = pd.DataFrame.from_records(records)
    frame["linear_stable"] = frame["linear_stable"].astype("boolean")  # NA where no linear verdict exists
    return frame


@dataclass(frozen=True)
class SweepPlan:
    """A sweep's samples, verdict window and output folder, checked before any work (:func:`plan_sweep`)."""

    spec: SweepSpec
    nominal: DrillingParameters
    t_end: float
    torsional_period: float
    chunk_size: int
    out: Path | None

    def window(self, transient: float):
        """The verdict window for a loop whose transient ends at ``transient`` (ValueError if too short)."""
        from .verdict import verdict_window

        return verdict_window(self.t_end, period=self.torsional_period, transient=transient)


def plan_sweep(*, params: DrillingParameters | None = None, grid=None, samples=None, bounds=None, seed: int = 0,
               t_end: float = DEFAULT_T_END, out=None, chunk_size: int = 50, open_loop: bool = False) -> SweepPlan:
    """Check a sweep's samples, horizon and folder before any design work (what :func:`sweep` checks first).

    ``t_end`` must leave room for the verdict window after the transient (:mod:`stickslip_ctrl.verdict`):
    at least three torsional periods for any design, and, with ``open_loop=True``, the open loop's
    transient besides. ``out``: not a file, and not the folder of a different sweep.
    """
    plan = _plan(params, grid, samples, bounds, seed, t_end, out, chunk_size)
    if open_loop:
        from .analysis import torsional_design_model
        from .verdict import loop_abscissa, transient_end

        plan.window(transient_end(loop_abscissa(torsional_design_model(plan.nominal), "open")))
    else:
        plan.window(0.0)
    return plan


def _plan(params, grid, samples, bounds, seed, t_end, out, chunk_size) -> SweepPlan:
    from .analysis import torsional_design_model
    from .verdict import torsional_period

    t_end = check_real("t_end", t_end, positive=True)
    chunk_size = check_count("chunk_size", chunk_size)
    nominal = params if params is not None else besselink2016()
    if not isinstance(nominal, DrillingParameters):
        raise ArgumentTypeError(f"params must be DrillingParameters, got {type(nominal).__name__}")
    spec = SweepSpec.build(grid=grid, samples=samples, bounds=bounds, seed=seed)
    for p in spec.parameters(nominal):  # validates every sample before any work starts
        _ = p.tau_n0
    plan = SweepPlan(spec=spec, nominal=nominal, t_end=t_end,
                     torsional_period=torsional_period(torsional_design_model(nominal)), chunk_size=chunk_size,
                     out=Path(out) if out is not None else None)
    if plan.out is not None:
        if plan.out.exists() and not plan.out.is_dir():
            raise ArgumentError(f"out = {str(plan.out)!r} is a file, not a folder")
        manifest = plan.out / "sweep.json"
        if manifest.exists() and _read_manifest(manifest).get("samples") != _sample_fingerprint(plan):
            raise ArgumentError(f"{plan.out} holds a different sweep (other samples, horizon, parameters or "
                             "package version); use another folder to start a new one")
    return plan


def _read_manifest(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ArgumentError(f"{path} cannot be read as a sweep manifest ({exc}); remove it or use another "
                            "folder") from exc


def sweep(designs: dict, *, params: DrillingParameters | None = None, grid=None, samples=None, bounds=None,
          seed: int = 0, t_end: float = DEFAULT_T_END, out=None, chunk_size: int = 50, backend: str = "embedded",
          address: str | None = None, workers: int | None = None, progress: bool = True) -> SweepResult:
    """Evaluate ``designs`` (name -> design, ``None`` for the open loop) over parameter variations.

    Give ``grid`` (dict field -> values: the full tensor grid) or ``samples`` with ``bounds`` (dict
    field -> (low, high), seeded uniform). ``out``: a folder for the Parquet chunks (resumable), kept in
    its subfolder ``chunks`` so that ``pandas.read_parquet(out / "chunks")`` reads the whole table; a
    folder written by an earlier version (chunks beside ``sweep.json``) has them moved there and resumes.
    ``backend``: ``"embedded"`` (a local process pool of ``workers``, default the CPU count) or
    ``"dask"`` (``address`` of a scheduler, or None for a ``LocalCluster`` of ``workers``). Worker
    processes are spawned, so a script that calls this needs the ``if __name__ == "__main__":`` guard;
    they exit if this process dies.

    Every design is judged on one verdict window (:mod:`stickslip_ctrl.verdict`), checked with
    each design's nominal transient before any sample runs: a ``t_end`` too short raises
    ``ValueError`` naming the minimum. A sample that cannot be evaluated does not stop the sweep:
    its row says why (``linear_status``, ``status`` and ``message``). A chunk in ``out`` whose rows
    are not the samples this sweep assigns it, or that cannot be read, is computed again (with a
    warning). On Ctrl-C the pool is stopped and ``KeyboardInterrupt`` propagates; the chunks already
    written stay, so the same call resumes.

    Parameters
    ----------
    designs : dict
        Name -> design (a design object, a bare state-feedback gain ``F`` of shape (1, 4), a
        :class:`~stickslip_ctrl.baselines.Baseline` or any simulator law such as a
        :class:`~stickslip_ctrl.simulate.LinearController`, or ``None`` for the rig's open loop).
        A baseline or a law runs as built (its feedforward that of the nominal point).
    params : DrillingParameters, optional
        The nominal point (default :func:`~stickslip_ctrl.params.besselink2016`).
    grid, samples, bounds, seed
        The parameter variations, as above.
    t_end : float
        Horizon of every run (the verdict window must fit).
    out : str or path, optional
        Folder of the resumable Parquet chunks.
    chunk_size : int
        Samples per chunk (and per batch of the simulator).
    backend, address, workers, progress
        Where the chunks run, as above; ``progress`` shows a progress bar.

    Returns
    -------
    SweepResult
        ``table`` (one row per sample and design: parameters, linear abscissa and verdict,
        nonlinear status, stick fraction, bit-speed range, ``stick_slip_eliminated``),
        ``robustness()`` and ``map_figure()``.

    Raises
    ------
    ArgumentError
        Bad grids, bounds or counts, or a ``t_end`` too short for the verdict window.

    Examples
    --------
    >>> from stickslip_ctrl.robustness import sweep
    >>> result = sweep({"open": None}, grid={"omega0": [5.0, 6.0]}, workers=1, progress=False)
    >>> result.table[["omega0", "stick_slip_eliminated", "linear_stable"]].to_numpy().tolist()
    [[5.0, False, False], [6.0, False, False]]
    """
    import pandas as pd

    if not isinstance(designs, dict) or not designs:
        raise ArgumentError("designs must be a non-empty dict name -> design (None for the open loop)")
    if backend not in ("embedded", "dask"):
        raise ArgumentError(f"backend must be 'embedded' or 'dask', got {backend!r}")
    workers = check_count("workers", workers) if workers is not None else (os.cpu_count() or 1)
    entries = _design_entries(designs)
    plan = _plan(params, grid, samples, bounds, seed, t_end, out, chunk_size)
    window = _common_window(plan, entries)
    tasks = []
    for k, first in enumerate(range(0, len(plan.spec.values), plan.chunk_size)):
        rows = plan.spec.values[first:first + plan.chunk_size]
        tasks.append({"index": k, "first": first, "rows": rows, "fields": plan.spec.fields,
                      "nominal": plan.nominal.as_dict(), "designs": entries, "t_end": plan.t_end,
                      "window": window})
    done: dict[int, pd.DataFrame] = {}
    if plan.out is not None:
        _write_manifest(plan, entries, len(tasks))
        _move_old_chunks(plan.out)
        for task in tasks:
            frame = _reuse_chunk(plan.out, task)
            if frame is not None:
                done[task["index"]] = frame
    todo = [t for t in tasks if t["index"] not in done]
    reused = len(done)

    def store(task, frame):
        done[task["index"]] = frame
        if plan.out is not None:
            # written beside the chunks folder, then moved in: read_parquet(out / CHUNKS) never sees a part file
            tmp = plan.out / (_chunk_path(plan.out, task["index"]).name + ".part")
            frame.to_parquet(tmp, index=False)
            tmp.replace(_chunk_path(plan.out, task["index"]))

    bar = _progress(len(tasks), reused, progress)
    try:
        if todo:
            _execute(todo, store, bar, backend, address, workers)
    finally:
        bar.close()
    table = pd.concat([done[k] for k in sorted(done)], ignore_index=True)
    table = table.sort_values(["sample", "design"], kind="stable", key=_design_order(list(entries)))
    table = table.reset_index(drop=True)
    return SweepResult(table=table, fields=plan.spec.fields, designs=tuple(entries), out=plan.out,
                       chunks_run=len(todo), chunks_reused=reused, window=tuple(window))


def _common_window(plan: SweepPlan, entries: dict) -> tuple[float, float]:
    """The verdict window, checked against every design's transient at the nominal point."""
    from .analysis import torsional_design_model
    from .verdict import controller_abscissa, loop_abscissa, transient_end

    model = torsional_design_model(plan.nominal)

    def abscissa(kind, F, G):
        return controller_abscissa(model, F).abscissa if kind == "law" else loop_abscissa(model, kind, F=F, G=G)

    transients = {name: transient_end(abscissa(*entry)) for name, entry in entries.items()}
    slowest = max(transients, key=transients.get)
    try:
        return plan.window(transients[slowest]).bounds
    except ValueError as exc:
        raise ArgumentError(f"design {slowest!r}: {exc}") from None


def _execute(todo, store, bar, backend, address, workers):
    if backend == "dask":
        _execute_dask(todo, store, bar, address, workers)
    elif workers == 1:
        for task in todo:
            store(task, run_chunk(task))
            bar.update(1)
    else:
        _execute_pool(todo, store, bar, workers)


def _execute_pool(todo, store, bar, workers):
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn, not fork: the parent may already run numba's threads
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_worker_init, initargs=(os.getpid(),))
    try:
        futures = {pool.submit(run_chunk, task): task for task in todo}
        for future in as_completed(futures):
            store(futures[future], future.result())
            bar.update(1)
    except BaseException:
        # Ctrl-C or a failed chunk: stop the workers now instead of letting them finish their chunks
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _execute_dask(todo, store, bar, address, workers):
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as exc:
        raise ImportError("backend='dask' needs Dask's distributed scheduler: python -m pip install "
                          "'stickslip-ctrl[dask]'") from exc

    cluster = None
    if address is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(address)
    try:
        futures = client.map(run_chunk, todo, pure=False)
        index = {f.key: t for f, t in zip(futures, todo, strict=False)}
        for future in as_completed(futures):
            store(index[future.key], future.result())
            bar.update(1)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _worker_init(parent_pid: int) -> None:
    """In each pool worker: one numba thread, Ctrl-C left to the parent, and exit when the parent is gone."""
    import signal
    import threading
    import time

    import numba

    numba.set_num_threads(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def watch():
        while True:
            if os.getppid() != parent_pid:
                os._exit(1)
            time.sleep(0.5)

    threading.Thread(target=watch, daemon=True, name="parent-watch").start()


#: the sweep folder's subfolder of Parquet chunks (``pandas.read_parquet(out / CHUNKS)`` reads them all)
CHUNKS = "chunks"


def _chunk_path(out: Path, index: int) -> Path:
    return out / CHUNKS / f"chunk-{index:05d}.parquet"


def _move_old_chunks(out: Path) -> None:
    """Chunks written by an earlier version sit in ``out`` itself: move them into ``out / CHUNKS``."""
    old = sorted(out.glob("chunk-*.parquet"))
    (out / CHUNKS).mkdir(parents=True, exist_ok=True)
    for path in old:
        target = out / CHUNKS / path.name
        if not target.exists():
            path.replace(target)
    if old:
        warnings.warn(f"moved {len(old)} chunk(s) written by an earlier version of the package from {out} into "
                      f"{out / CHUNKS}", stacklevel=3)


def _reuse_chunk(out: Path, task: dict):
    """The stored chunk if it holds exactly this task's rows, else None (with a warning if it was there)."""
    import pandas as pd

    path = _chunk_path(out, task["index"])
    if not path.exists():
        return None
    try:
        frame = pd.read_parquet(path)
    except Exception as exc:  # any unreadable file is recomputed
        warnings.warn(f"{path} cannot be read ({type(exc).__name__}: {exc}); computing it again", stacklevel=3)
        return None
    if not _chunk_matches(frame, task):
        warnings.warn(f"{path} does not hold the samples this sweep assigns to chunk {task['index']}; "
                      "computing it again", stacklevel=3)
        return None
    return frame


def _chunk_matches(frame, task) -> bool:
    designs = list(task["designs"])
    rows = np.asarray(task["rows"])
    expected = [(task["first"] + k, name) for k in range(len(rows)) for name in designs]
    needed = {"sample", "design", *task["fields"]}
    if not needed.issubset(frame.columns) or len(frame) != len(expected):
        return False
    if sorted(zip(frame["sample"].tolist(), frame["design"].tolist(), strict=False)) != sorted(expected):
        return False
    for j, name in enumerate(task["fields"]):
        values = frame[name].to_numpy(dtype=float)
        wanted = rows[frame["sample"].to_numpy() - task["first"], j]
        if not np.array_equal(values, wanted):
            return False
    return True


def _design_order(names):
    order = {n: i for i, n in enumerate(names)}

    def key(column):
        return column.map(order) if column.name == "design" else column
    return key


def _sample_fingerprint(plan: SweepPlan) -> str:
    """What fixes the samples and their verdicts, apart from the designs' gains."""
    from . import __version__

    h = hashlib.sha256()
    h.update(json.dumps([__version__, plan.spec.fields, plan.nominal.as_dict(), plan.t_end,
                         plan.chunk_size]).encode())
    h.update(np.ascontiguousarray(plan.spec.values).tobytes())
    return h.hexdigest()


def _design_fingerprint(entries: dict) -> str:
    h = hashlib.sha256()
    for name, (kind, F, G) in entries.items():
        h.update(name.encode() + kind.encode())
        if kind == "law":
            F = F.pack()
        for arr in (F, G):
            if arr is not None:
                h.update(np.ascontiguousarray(arr, dtype=float).tobytes())
    return h.hexdigest()


def _write_manifest(plan: SweepPlan, entries: dict, chunks: int) -> None:
    from . import __version__

    plan.out.mkdir(parents=True, exist_ok=True)
    manifest = plan.out / "sweep.json"
    designs = _design_fingerprint(entries)
    if manifest.exists():
        held = _read_manifest(manifest)
        if held.get("samples") != _sample_fingerprint(plan) or held.get("designs") != designs:
            raise ArgumentError(f"{plan.out} holds a different sweep (other samples, horizon, designs or package "
                             "version); use another folder to start a new one")
        return
    manifest.write_text(json.dumps({"samples": _sample_fingerprint(plan), "designs": designs,
                                    "version": __version__, "fields": plan.spec.fields,
                                    "design_names": list(entries), "t_end": plan.t_end, "chunks": chunks}, indent=2))


def _progress(total, initial, enabled):
    if enabled:  # imported only to show progress (tqdm.auto warns in a notebook without ipywidgets)
        try:
            from tqdm.auto import tqdm
        except ImportError:  # pragma: no cover - tqdm is a dependency
            enabled = False
    if not enabled:
        class _Null:
            def update(self, n):
                pass

            def close(self):
                pass
        return _Null()
    return tqdm(total=total, initial=initial, unit="chunk", desc="sweep")
