"""The sweep folder: Parquet chunks that resume, the manifest and the fingerprints that guard it."""

from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ArgumentError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from . import SweepPlan

__all__ = ["CHUNKS"]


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
        warnings.warn(
            f"moved {len(old)} chunk(s) written by an earlier version of the package from {out} into {out / CHUNKS}",
            stacklevel=3,
        )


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
        warnings.warn(
            f"{path} does not hold the samples this sweep assigns to chunk {task['index']}; computing it again",
            stacklevel=3,
        )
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


def _sample_fingerprint(plan: SweepPlan) -> str:
    """What fixes the samples and their verdicts, apart from the designs' gains."""
    from .. import __version__

    h = hashlib.sha256()
    h.update(json.dumps([__version__, plan.spec.fields, plan.nominal.as_dict(), plan.t_end, plan.chunk_size]).encode())
    h.update(np.ascontiguousarray(plan.spec.values).tobytes())
    return h.hexdigest()


def _design_fingerprint(laws: dict, start) -> str:
    """What fixes the runs besides the samples: each law as the kernel runs it under the top drive,
    and the initial conditions."""
    initial, top_drive = start
    h = hashlib.sha256()
    for name, law in laws.items():
        h.update(name.encode())
        h.update(np.ascontiguousarray(law.with_top_drive(top_drive).pack()).tobytes())
    for array in (initial.history_t, initial.u, initial.u_dot, initial.phi, initial.phi_dot):
        h.update(np.ascontiguousarray(array).tobytes())
    h.update(json.dumps([initial.u_dot0, initial.phi_dot0, initial.theta0, initial.theta_dot0]).encode())
    return h.hexdigest()


def _read_manifest(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ArgumentError(
            f"{path} cannot be read as a sweep manifest ({exc}); remove it or use another folder"
        ) from exc


def _write_manifest(plan: SweepPlan, entries: dict, chunks: int, start) -> None:
    from .. import __version__

    plan.out.mkdir(parents=True, exist_ok=True)
    manifest = plan.out / "sweep.json"
    designs = _design_fingerprint(entries, start)
    if manifest.exists():
        held = _read_manifest(manifest)
        if held.get("samples") != _sample_fingerprint(plan) or held.get("designs") != designs:
            raise ArgumentError(
                f"{plan.out} holds a different sweep (other samples, horizon, designs or package "
                "version); use another folder to start a new one"
            )
        return
    manifest.write_text(
        json.dumps(
            {
                "samples": _sample_fingerprint(plan),
                "designs": designs,
                "version": __version__,
                "fields": plan.spec.fields,
                "design_names": list(entries),
                "t_end": plan.t_end,
                "chunks": chunks,
            },
            indent=2,
        )
    )
