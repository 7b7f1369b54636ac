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

__all__ = ["CHUNKS", "LOCK", "SweepFolder"]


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
    the initial conditions, the step budget, the stuck-bit rule, the top drive's power limit, how a
    sampled or lagged drive runs the law (period, latency, lag, noise and its seed, encoder) and a
    string of more than one element."""
    initial, top_drive, max_steps, stuck_bit, string = start
    h = hashlib.sha256()
    for name, law in laws.items():
        h.update(name.encode())
        h.update(law.with_top_drive(top_drive).fingerprint())
    for array in (initial.history_t, initial.u, initial.u_dot, initial.phi, initial.phi_dot):
        h.update(np.ascontiguousarray(array).tobytes())
    h.update(
        json.dumps(
            [initial.u_dot0, initial.phi_dot0, initial.theta0, initial.theta_dot0, max_steps, stuck_bit]
            + [top_drive.power_limit]
        ).encode()
    )
    if top_drive.sample_period is not None or top_drive.torque_lag > 0.0:  # how the drive runs the law
        timing = [top_drive.sample_period, top_drive.latency, top_drive.torque_lag, top_drive.noise]
        h.update(json.dumps([*timing, top_drive.noise_seed, top_drive.encoder_resolution]).encode())
    if string is not None and string.elements > 1:
        for array in (*string.arrays, np.float64(string.top_inertia)):
            h.update(np.ascontiguousarray(array).tobytes())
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
                "nominal": plan.nominal.as_dict(),
                "design_names": list(entries),
                "t_end": plan.t_end,
                "chunks": chunks,
            },
            indent=2,
        )
    )


#: the sweep folder's lock file, held while a sweep writes to the folder
LOCK = "sweep.lock"


def _file_checksum(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class SweepFolder:
    """A sweep's output folder while the sweep runs: locked, with a manifest that fingerprints the
    sweep and keeps the checksum of every chunk written.

    A chunk is reused only if its bytes have the checksum the manifest recorded when it was written;
    an edited (or unrecorded) chunk is computed again, with a warning. The lock file names the
    process that holds the folder: a second sweep into the same folder is refused while that process
    lives, and a lock left by a process that is gone (killed) is taken over, with a warning.

    Parameters
    ----------
    plan : SweepPlan
        The sweep (its folder ``plan.out``).
    entries : dict
        The designs' laws.
    chunks : int
        The number of chunks.
    start : tuple
        ``(initial conditions, top drive, max_steps)``.

    Raises
    ------
    ArgumentError
        Another live sweep holds the folder, or it holds a different sweep.
    """

    def __init__(self, plan: SweepPlan, entries: dict, chunks: int, start):
        self.out = plan.out
        self.out.mkdir(parents=True, exist_ok=True)
        self._lock()
        try:
            _write_manifest(plan, entries, chunks, start)
            _move_old_chunks(self.out)
        except BaseException:
            self.close()
            raise

    def _lock(self) -> None:
        import os
        import socket

        path = self.out / LOCK
        me = {"pid": os.getpid(), "host": socket.gethostname()}
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            holder = _lock_holder(path)
            if holder is not None and _alive(holder) and holder.get("pid") != me["pid"]:
                raise ArgumentError(
                    f"{self.out} is in use by another sweep (process {holder.get('pid')} on {holder.get('host')}); "
                    "wait for it to finish or use another folder"
                ) from None
            warnings.warn(f"{path} was left by a sweep that is gone ({holder}); taking the folder over", stacklevel=4)
            path.write_text(json.dumps(me))
            return
        with os.fdopen(fd, "w") as file:
            file.write(json.dumps(me))

    def reuse(self, task: dict):
        """The stored chunk of ``task`` if it is the one this sweep wrote (checksum) and holds its rows."""
        path = _chunk_path(self.out, task["index"])
        frame = _reuse_chunk(self.out, task)  # None (with a warning) for a file unreadable or of other rows
        if frame is None:
            return None
        recorded = _read_manifest(self.out / "sweep.json").get("checksums", {}).get(path.name)
        if recorded != _file_checksum(path):
            why = "has no recorded checksum" if recorded is None else "was changed after it was written"
            warnings.warn(f"{path} {why}; computing it again", stacklevel=3)
            return None
        return frame

    def write(self, task: dict, frame) -> None:
        """Write a chunk (a part file moved into place) and record its checksum in the manifest."""
        path = _chunk_path(self.out, task["index"])
        # written beside the chunks folder, then moved in: read_parquet(out / CHUNKS) never sees a part file
        tmp = self.out / (path.name + ".part")
        frame.to_parquet(tmp, index=False)
        checksum = _file_checksum(tmp)
        tmp.replace(path)
        manifest = self.out / "sweep.json"
        held = _read_manifest(manifest)
        held.setdefault("checksums", {})[path.name] = checksum
        part = manifest.with_suffix(".json.part")
        part.write_text(json.dumps(held, indent=2))
        part.replace(manifest)

    def close(self) -> None:
        """Release the lock (if this process holds it)."""
        import os

        path = self.out / LOCK
        holder = _lock_holder(path)
        if holder is not None and holder.get("pid") == os.getpid():
            path.unlink(missing_ok=True)


def _lock_holder(path: Path) -> dict | None:
    try:
        holder = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return holder if isinstance(holder, dict) else None


def _alive(holder: dict) -> bool:
    """Whether the lock's process still runs (a process on another host is taken to be alive)."""
    import os
    import socket

    if holder.get("host") != socket.gethostname():
        return True
    try:
        os.kill(int(holder.get("pid")), 0)
    except (ProcessLookupError, ValueError, TypeError):
        return False
    except PermissionError:
        return True
    return True
