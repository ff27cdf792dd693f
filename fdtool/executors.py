"""Executors for batches: in-process, a local process pool, or a Dask cluster.

All three run the same top-level job function (one flight per job) and yield
``(index, result)`` pairs as jobs finish, so the batch code does not care where
a flight ran.  A job's result must be small and picklable (the pipeline returns
``outcome.json`` content; the tables are on disk).

Why processes and not threads: the stages are numpy/scipy code that holds the
GIL for much of the time (Python loops in readers, matplotlib figure drawing),
so only processes use both cores of a small machine.
"""

from __future__ import annotations

import os
import sys
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Callable, Iterator, Sequence

from .errors import ConfigError

EXECUTORS = ("local", "dask")


class SerialExecutor:
    """Runs jobs one after the other in this process (``--jobs 1``)."""

    def __enter__(self) -> "SerialExecutor":
        return self

    def __exit__(self, *exc: Any) -> None:
        return None

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, fn(item))`` in order."""
        for i, it in enumerate(items):
            yield i, fn(it)


class LocalExecutor:
    """A local process pool of ``jobs`` workers.

    Workers are forked on Linux (cheap start, no re-import of numpy/scipy per
    worker); elsewhere they are spawned.  Each worker runs several flights in turn
    (the job function keeps no state between flights, so isolation holds).
    """

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> "LocalExecutor":
        import multiprocessing as mp

        method = "fork" if sys.platform.startswith("linux") else "spawn"
        self._pool = ProcessPoolExecutor(max_workers=self.jobs, mp_context=mp.get_context(method))
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, fn(item))`` as the workers finish them."""
        assert self._pool is not None, "use LocalExecutor as a context manager"
        futs: dict[Future, int] = {self._pool.submit(fn, it): i for i, it in enumerate(items)}
        pending = set(futs)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in sorted(done, key=lambda f: futs[f]):
                yield futs[f], f.result()


class DaskExecutor:
    """Jobs on a Dask cluster (``--executor dask``; needs the ``dask`` extra).

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``).  When None a local
        cluster with ``jobs`` single-threaded worker processes is started for the
        batch and shut down after it.
    jobs : int
        Workers of the local cluster.
    """

    def __init__(self, scheduler: str | None, jobs: int) -> None:
        self.scheduler = scheduler
        self.jobs = jobs
        self._client: Any = None
        self._cluster: Any = None

    def __enter__(self) -> "DaskExecutor":
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ConfigError("--executor dask needs the 'dask' extra: pip install 'fdtool[dask]'") from None
        try:
            if self.scheduler:
                self._client = Client(self.scheduler, timeout="20s")
            else:
                # one thread per worker: the flights' numerics are not thread-safe to share a GIL profitably
                self._cluster = LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                             dashboard_address=None)
                self._client = Client(self._cluster)
        except OSError as e:
            raise ConfigError(f"--scheduler {self.scheduler}: cannot connect to the Dask scheduler ({e})") from None
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, fn(item))`` as the cluster finishes them."""
        from distributed import as_completed

        # pure=False: two flights with equal arguments are still two jobs (and no result caching across batches)
        futs = self._client.map(fn, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futs)}
        for f in as_completed(futs):
            yield index[f.key], f.result()


def make_executor(kind: str = "local", jobs: int = 1, scheduler: str | None = None) -> Any:
    """The executor for ``--executor KIND --jobs N [--scheduler ADDRESS]``.

    Parameters
    ----------
    kind : {"local", "dask"}
    jobs : int
        Workers; 0 means one per CPU.  ``local`` with one job runs in this process.
    scheduler : str, optional
        Dask scheduler address (only with ``dask``).
    """
    if kind not in EXECUTORS:
        raise ConfigError(f"--executor {kind!r}: unknown executor (known: {', '.join(EXECUTORS)})")
    if jobs < 0:
        raise ConfigError(f"--jobs {jobs}: must be 0 (one per CPU) or a positive number")
    n = jobs or (os.cpu_count() or 1)
    if scheduler and kind != "dask":
        raise ConfigError("--scheduler needs --executor dask")
    if kind == "dask":
        return DaskExecutor(scheduler, n)
    return SerialExecutor() if n == 1 else LocalExecutor(n)
