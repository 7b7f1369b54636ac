"""Where a sweep's chunks run: in turn, a local process pool, or a Dask cluster; and the progress bar."""

from __future__ import annotations

import multiprocessing
import os

from .evaluate import run_chunk

__all__ = []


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
    pool = ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_worker_init,
        initargs=(os.getpid(),),
    )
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
        raise ImportError(
            "backend='dask' needs Dask's distributed scheduler: python -m pip install 'stickslip-ctrl[dask]'"
        ) from exc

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
