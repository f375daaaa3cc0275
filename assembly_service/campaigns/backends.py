"""The campaign back ends, behind one `concurrent.futures.Executor`: a local process pool (the default), or a
Dask distributed cluster (`--scheduler tcp://HOST:8786`, through `dask.distributed.Client.get_executor()`)."""
from __future__ import annotations

import os
from collections.abc import Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from contextlib import contextmanager
from typing import Any


class SerialExecutor(Executor):
    """Runs each submission at once in this process (the benchmark's serial baseline, and --workers 1)."""

    def submit(self, fn, /, *args: Any, **kwargs: Any) -> Future:  # type: ignore[override]
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller through the future
            future.set_exception(exc)
        return future


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@contextmanager
def open_executor(scheduler: str | None = None, workers: int | None = None,
                  client: Any = None) -> Iterator[tuple[Executor, int]]:
    """(executor, how many trials it runs at once). `scheduler`: a Dask scheduler address; `client`: an
    already connected dask.distributed.Client (the tests' LocalCluster); neither: a local process pool."""
    if client is not None or scheduler is not None:
        from dask.distributed import Client

        own = client is None
        client = client if client is not None else Client(scheduler, timeout="30s")
        try:
            slots = sum(client.nthreads().values()) or 1
            yield client.get_executor(pure=False), slots
        finally:
            if own:
                client.close()
        return
    n = workers or default_workers()
    if n == 1:
        yield SerialExecutor(), 1
        return
    pool = ProcessPoolExecutor(max_workers=n)
    try:
        yield pool, n
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
