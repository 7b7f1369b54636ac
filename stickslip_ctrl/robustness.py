"""Gain robustness across parameters: how far a design can be trusted off its design point.

:func:`sweep` evaluates designs (gains designed once, on the nominal parameters) over parameter
variations, a grid over named fields or seeded random samples within bounds. Per sample and
design it records

* the linear verdict: the spectral abscissa of the closed-loop design model *at that sample*
  ((44) for state feedback, the larger of (44) and (45) for output feedback by the separation
  principle, the open loop's for ``None``);
* the nonlinear verdict: the full model from the Fig. 3 initial conditions with the controller
  as built on the nominal design model (feedforward, twist offset and observer of the design
  point), through the batched simulator: stick-slip eliminated or not, bit bounce, metrics.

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
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .params import DrillingParameters, besselink2016

__all__ = ["SweepSpec", "SweepResult", "sweep", "parse_grid"]

_FIELDS = tuple(f.name for f in dataclasses.fields(DrillingParameters))
_VARIABLE = tuple(f for f in _FIELDS if f != "n")


def parse_grid(text: str) -> tuple[str, np.ndarray]:
    """``"omega0=3:9:13"`` -> ``("omega0", linspace(3, 9, 13))`` (``field=value`` for a single value)."""
    if "=" not in text:
        raise ValueError(f"a grid is field=start:stop:count, got {text!r}")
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
        raise ValueError(f"a grid is field=start:stop:count (or field=value), got {text!r}") from exc
    return name.strip(), values


@dataclass(frozen=True)
class SweepSpec:
    """The samples of a sweep: one row of field values per sample (validated, deterministic)."""

    fields: tuple[str, ...]
    values: np.ndarray  # (samples, len(fields))

    @classmethod
    def build(cls, grid=None, samples=None, bounds=None, seed=0) -> "SweepSpec":
        if (grid is None) == (samples is None):
            raise ValueError("give either grid (a dict field -> values) or samples with bounds, not both/neither")
        if grid is not None:
            if not isinstance(grid, dict) or not grid:
                raise ValueError("grid must be a non-empty dict field -> sequence of values")
            names, axes = [], []
            for name, values in grid.items():
                _check_field(name)
                arr = np.atleast_1d(np.asarray(values, dtype=float))
                if arr.ndim != 1 or arr.size == 0:
                    raise ValueError(f"grid[{name!r}] is an empty range")
                if not np.all(np.isfinite(arr)):
                    raise ValueError(f"grid[{name!r}] contains non-finite values")
                names.append(name)
                axes.append(arr)
            mesh = np.meshgrid(*axes, indexing="ij")
            return cls(tuple(names), np.stack([m.ravel() for m in mesh], axis=1))
        if isinstance(samples, bool) or int(samples) != samples or samples < 1:
            raise ValueError(f"samples must be a positive integer, got {samples!r}")
        if not isinstance(bounds, dict) or not bounds:
            raise ValueError("random samples need bounds: a dict field -> (low, high)")
        names, lows, highs = [], [], []
        for name, pair in bounds.items():
            _check_field(name)
            try:
                lo, hi = (float(v) for v in pair)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"bounds[{name!r}] must be a pair (low, high), got {pair!r}") from exc
            if not (math.isfinite(lo) and math.isfinite(hi)):
                raise ValueError(f"bounds[{name!r}] must be finite, got {pair!r}")
            if not lo < hi:
                raise ValueError(f"bounds[{name!r}] is an empty range: low {lo} must be below high {hi}")
            names.append(name)
            lows.append(lo)
            highs.append(hi)
        rng = np.random.default_rng(seed)
        u = rng.uniform(size=(int(samples), len(names)))
        return cls(tuple(names), np.array(lows) + u * (np.array(highs) - np.array(lows)))

    def parameters(self, base: DrillingParameters) -> list[DrillingParameters]:
        return [base.replace(**dict(zip(self.fields, row))) for row in self.values]


def _check_field(name):
    if name not in _VARIABLE:
        raise ValueError(f"unknown or fixed parameter field {name!r}; sweepable fields are {list(_VARIABLE)}")


@dataclass(frozen=True)
class SweepResult:
    """The sweep table (one row per sample and design) and what produced it."""

    table: "object"  # pandas.DataFrame
    fields: tuple[str, ...]
    designs: tuple[str, ...]
    out: Path | None = None
    chunks_run: int = 0
    chunks_reused: int = 0

    def robustness(self):
        """Per design: the fraction of samples where stick-slip is eliminated, and linearly stable."""
        t = self.table
        grouped = t.groupby("design", sort=False)
        return grouped.agg(eliminated=("stick_slip_eliminated", "mean"), linearly_stable=("linear_stable", "mean"),
                           bit_bounce=("bit_bounce", "mean"), samples=("sample", "count"))

    def map_figure(self, x: str, y: str):
        """Robustness maps over two swept fields, one panel per design: stable / stick-slip / bit bounce."""
        from matplotlib.colors import ListedColormap
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4 * len(self.designs), 3.6))
        axes = np.atleast_1d(fig.subplots(1, len(self.designs), sharey=True))
        cmap = ListedColormap(["tab:green", "tab:orange", "tab:red"])
        for ax, name in zip(axes, self.designs):
            d = self.table[self.table.design == name]
            code = np.where(d.bit_bounce, 2, np.where(d.stick_slip_eliminated, 0, 1))
            ax.scatter(d[x], d[y], c=code, cmap=cmap, vmin=0, vmax=2, s=30, marker="s")
            ax.set_title(name)
            ax.set_xlabel(x)
        axes[0].set_ylabel(y)
        fig.suptitle("green: stick-slip eliminated, orange: stick-slip, red: bit bounce")
        return fig


def _design_entries(designs: dict, nominal: DrillingParameters):
    """name -> (kind, F, G) with plain arrays, for pickling to workers."""
    from .synthesis import OutputFeedbackDesign, StateFeedbackDesign

    entries = {}
    for name, design in designs.items():
        if design is None:
            entries[name] = ("open", None, None)
        elif isinstance(design, OutputFeedbackDesign):
            entries[name] = ("output", np.asarray(design.F), np.asarray(design.G))
        elif isinstance(design, StateFeedbackDesign):
            entries[name] = ("state", np.asarray(design.F), None)
        else:
            raise TypeError(f"design {name!r} must be None (open loop), a StateFeedbackDesign or an "
                            f"OutputFeedbackDesign, got {type(design).__name__}")
    return entries


def run_chunk(task: dict):
    """Evaluate one chunk of samples for every design; returns a pandas DataFrame (picklable task)."""
    import pandas as pd

    from .analysis import torsional_design_model
    from .dde import spectral_abscissa
    from .simulate import fig3_initial_conditions, observer_feedback, open_loop, simulate, state_feedback

    if task.get("threads"):
        import numba

        numba.set_num_threads(task["threads"])
    nominal = DrillingParameters(**task["nominal"])
    fields, rows, first = task["fields"], np.asarray(task["rows"]), task["first"]
    samples = [nominal.replace(**dict(zip(fields, row))) for row in rows]
    nominal_model = torsional_design_model(nominal)
    init = fig3_initial_conditions(nominal, nominal_model)
    records = []
    for name, (kind, F, G) in task["designs"].items():
        if kind == "open":
            controller = open_loop(nominal_model)
        elif kind == "state":
            controller = state_feedback(nominal_model, F)
        else:
            controller = observer_feedback(nominal_model, F, G)
        run = simulate(samples, t_end=task["t_end"], controller=controller, initial=init, output_step=0.05)
        window = (0.75 * task["t_end"], task["t_end"])
        stick = run.torsional_stick_fraction(window)
        speed_range = run.bit_speed_range(window)
        for k, p in enumerate(samples):
            model = torsional_design_model(p).system
            if kind == "open":
                linear = spectral_abscissa(model)
            elif kind == "state":
                linear = spectral_abscissa(model.with_state_feedback(F))
            else:
                linear = max(spectral_abscissa(model.with_state_feedback(F)),
                             spectral_abscissa(model.observer_error(G)))
            ok = run.status[k] == "ok"
            bounce = run.events[k].bit_bounce is not None
            records.append({"sample": first + k, **{f: float(v) for f, v in zip(fields, rows[k])}, "design": name,
                            "linear_abscissa": float(linear), "linear_stable": bool(linear < 0),
                            "status": run.status[k], "bit_bounce": bool(bounce),
                            "torsional_stick_fraction": float(stick[k]),
                            "bit_speed_range": float(speed_range[k]) if ok else math.nan,
                            "stick_slip_eliminated": bool(ok and stick[k] == 0.0 and not bounce)})
    return pd.DataFrame.from_records(records)


def sweep(designs: dict, *, params: DrillingParameters | None = None, grid=None, samples=None, bounds=None,
          seed: int = 0, t_end: float = 60.0, out=None, chunk_size: int = 50, backend: str = "embedded",
          address: str | None = None, workers: int | None = None, progress: bool = True) -> SweepResult:
    """Evaluate ``designs`` (name -> design, ``None`` for the open loop) over parameter variations.

    Give ``grid`` (dict field -> values: the full tensor grid) or ``samples`` with ``bounds`` (dict
    field -> (low, high), seeded uniform). ``out``: a folder for the Parquet chunks (resumable).
    ``backend``: ``"embedded"`` (a local process pool of ``workers``, default the CPU count) or
    ``"dask"`` (``address`` of a scheduler, or None for a ``LocalCluster`` of ``workers``). Worker
    processes are spawned, so a script that calls this needs the ``if __name__ == "__main__":`` guard.
    """
    import pandas as pd

    if not isinstance(designs, dict) or not designs:
        raise ValueError("designs must be a non-empty dict name -> design (None for the open loop)")
    if backend not in ("embedded", "dask"):
        raise ValueError(f"backend must be 'embedded' or 'dask', got {backend!r}")
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end must be finite and > 0, got {t_end!r}")
    if isinstance(chunk_size, bool) or int(chunk_size) != chunk_size or chunk_size < 1:
        raise ValueError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    nominal = params if params is not None else besselink2016()
    spec = SweepSpec.build(grid=grid, samples=samples, bounds=bounds, seed=seed)
    for p in spec.parameters(nominal):  # validates every sample before any work starts
        _ = p.tau_n0
    entries = _design_entries(designs, nominal)
    workers = int(workers) if workers else (os.cpu_count() or 1)
    tasks = []
    for k, first in enumerate(range(0, len(spec.values), int(chunk_size))):
        rows = spec.values[first:first + int(chunk_size)]
        tasks.append({"index": k, "first": first, "rows": rows, "fields": spec.fields, "nominal": nominal.as_dict(),
                      "designs": entries, "t_end": float(t_end), "threads": 1})
    out_dir = Path(out) if out is not None else None
    done: dict[int, "pd.DataFrame"] = {}
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        fingerprint = _fingerprint(spec, entries, nominal, t_end, chunk_size)
        manifest = out_dir / "sweep.json"
        if manifest.exists():
            if json.loads(manifest.read_text()).get("fingerprint") != fingerprint:
                raise ValueError(f"{out_dir} holds a different sweep; use another folder to start a new one")
        else:
            manifest.write_text(json.dumps({"fingerprint": fingerprint, "fields": spec.fields,
                                            "designs": list(entries), "chunks": len(tasks)}, indent=2))
        for task in tasks:
            path = out_dir / f"chunk-{task['index']:05d}.parquet"
            if path.exists():
                done[task["index"]] = pd.read_parquet(path)
    todo = [t for t in tasks if t["index"] not in done]
    reused = len(done)

    def store(task, frame):
        done[task["index"]] = frame
        if out_dir is not None:
            tmp = out_dir / f"chunk-{task['index']:05d}.parquet.part"
            frame.to_parquet(tmp, index=False)
            tmp.replace(out_dir / f"chunk-{task['index']:05d}.parquet")

    bar = _progress(len(tasks), reused, progress)
    if todo:
        if backend == "embedded":
            if workers == 1:
                for task in todo:
                    store(task, run_chunk(task))
                    bar.update(1)
            else:
                # spawn, not fork: the parent may already run numba's OpenMP threads
                with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
                    futures = {pool.submit(run_chunk, task): task for task in todo}
                    from concurrent.futures import as_completed

                    for future in as_completed(futures):
                        store(futures[future], future.result())
                        bar.update(1)
        else:
            from dask.distributed import Client, LocalCluster, as_completed

            cluster = None
            if address is None:
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None)
                client = Client(cluster)
            else:
                client = Client(address)
            try:
                futures = client.map(run_chunk, todo, pure=False)
                index = {f.key: t for f, t in zip(futures, todo)}
                for future in as_completed(futures):
                    store(index[future.key], future.result())
                    bar.update(1)
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    bar.close()
    table = pd.concat([done[k] for k in sorted(done)], ignore_index=True)
    table = table.sort_values(["sample", "design"], kind="stable", key=_design_order(list(entries)))
    table = table.reset_index(drop=True)
    return SweepResult(table=table, fields=spec.fields, designs=tuple(entries), out=out_dir,
                       chunks_run=len(todo), chunks_reused=reused)


def _design_order(names):
    order = {n: i for i, n in enumerate(names)}

    def key(column):
        return column.map(order) if column.name == "design" else column
    return key


def _fingerprint(spec, entries, nominal, t_end, chunk_size) -> str:
    h = hashlib.sha256()
    h.update(json.dumps([spec.fields, nominal.as_dict(), float(t_end), int(chunk_size)]).encode())
    h.update(np.ascontiguousarray(spec.values).tobytes())
    for name, (kind, F, G) in entries.items():
        h.update(name.encode() + kind.encode())
        for arr in (F, G):
            if arr is not None:
                h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()


def _progress(total, initial, enabled):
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
