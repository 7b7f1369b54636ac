"""The process pools kept for the life of this process: a sweep's chunks, or a stage of a job run
beside the main process.

Starting a pool costs seconds (each spawned worker imports the package and loads the compiled
kernels), which a frontier of a dozen sweeps would pay a dozen times. Workers are spawned (not
forked: the parent may already run numba's threads), run one numba thread each, leave Ctrl-C to
the parent and exit when the parent is gone.
"""

from __future__ import annotations

import atexit
import multiprocessing
import os

__all__ = ["kept_pool", "stop_pool"]

#: the pools, by worker count
_POOLS: dict = {}


def kept_pool(workers: int):
    """A process pool of ``workers``, kept for the next caller in this process.

    A pool that broke or was shut down is replaced; every pool is shut down when this process exits.

    Parameters
    ----------
    workers : int

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
    """
    from concurrent.futures import ProcessPoolExecutor

    pool = _POOLS.get(workers)
    if pool is None or getattr(pool, "_broken", False) or getattr(pool, "_shutdown_thread", False):
        if not _POOLS:
            atexit.register(_shutdown_pools)
        pool = _POOLS[workers] = ProcessPoolExecutor(
            max_workers=workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_worker_init,
            initargs=(os.getpid(),),
        )
    return pool


def stop_pool(workers: int) -> None:
    """Stop the kept pool of ``workers`` now (Ctrl-C, a failed task): its workers are terminated, not
    left to finish what they hold.

    Parameters
    ----------
    workers : int
    """
    pool = _POOLS.pop(workers, None)
    if pool is None:
        return
    for process in list(getattr(pool, "_processes", {}).values()):
        process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def _shutdown_pools():
    for pool in _POOLS.values():
        pool.shutdown(wait=True, cancel_futures=True)
    _POOLS.clear()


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
