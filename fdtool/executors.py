"""Executors for batches: in-process, a local pool of worker processes, or a Dask cluster.

All three run the same top-level job function (one flight per job) and yield
``(index, result)`` pairs as jobs finish, so the batch code does not care where
a flight ran.  A job's result must be small and picklable (the pipeline returns
``outcome.json`` content; the tables are on disk).  A job that produced no result
(its worker died, it ran out of time, or it raised) yields a :class:`JobFailed`
instead, and the other jobs go on.

Why processes and not threads: the stages are numpy/scipy code that holds the
GIL for much of the time (Python loops in readers, matplotlib figure drawing),
so only processes use both cores of a small machine.

Why not ``concurrent.futures.ProcessPoolExecutor``: when one of its workers dies
(the out-of-memory killer, a SIGKILL) the whole pool breaks and every pending
flight fails with ``BrokenProcessPool``, and nothing tells which flight killed it.
:class:`LocalExecutor` gives each worker one flight at a time over its own pipe, so
it knows which flight a dead worker held, fails only that one, starts a fresh
worker for the rest, and can stop a flight that runs past its time limit.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from collections import deque
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Sequence

from .errors import ConfigError

EXECUTORS = ("local", "dask")


@dataclass(frozen=True)
class JobFailed:
    """A job that gave no result.

    Attributes
    ----------
    kind : str
        ``"died"`` (its worker process ended: killed, out of memory, crashed),
        ``"timeout"`` (stopped at the time limit) or ``"error"`` (the job raised, or
        its result could not be sent).
    reason : str
        One line ("worker died (killed by SIGKILL, as the out-of-memory killer does)").
    """

    kind: str
    reason: str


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


def _describe_exit(code: int | None) -> str:
    """Why a worker ended, from its exit code (negative: the signal that killed it)."""
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = f"signal {-code}"
        hint = ", as the out-of-memory killer does" if -code == signal.SIGKILL else ""
        return f"worker died (killed by {name}{hint})"
    return f"worker died (exit status {code})"


def _worker_main(conn: Any, fn: Callable[[Any], Any], parent_pid: int) -> None:
    """A worker's loop: receive ``(index, item)``, send ``(index, ("ok", result) | ("error", text))``."""
    from .parallel import die_with_parent

    die_with_parent(parent_pid)
    try:
        # its own process group: a flight's forked figure workers can be stopped with it, and
        # Ctrl-C in a terminal reaches the batch (which stops the workers), not every process
        os.setpgid(0, 0)
    except OSError:  # pragma: no cover - not permitted (a session leader)
        pass
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):  # the batch is gone
            break
        if msg is None:
            break
        k, item = msg
        try:
            out: tuple[str, Any] = ("ok", fn(item))
        except BaseException as e:  # noqa: BLE001 - reported as this job's failure
            out = ("error", f"{type(e).__name__}: {' '.join(str(e).split())}")
        try:
            conn.send((k, out))
        except Exception as e:  # an unpicklable result
            conn.send((k, ("error", f"the job's result could not be sent: {type(e).__name__}: {e}")))
    conn.close()


class _Slot:
    """One worker process and the job it holds."""

    def __init__(self, ctx: Any, fn: Callable[[Any], Any]) -> None:
        here, there = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_worker_main, args=(there, fn, os.getpid()), daemon=True,
                                name="fdtool-batch-worker")
        self.proc.start()
        there.close()
        self.conn = here
        self.job: int | None = None
        self.started = 0.0

    def give(self, k: int, item: Any) -> None:
        self.job, self.started = k, time.monotonic()
        self.conn.send((k, item))

    def stop(self, kill: bool) -> None:
        """End the worker (and, when killing, its process group: the flight's own workers)."""
        pid = self.proc.pid
        if kill and pid is not None:
            for send in (os.killpg, os.kill):
                try:
                    send(pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError, OSError):
                    pass
        else:
            try:
                self.conn.send(None)
            except OSError:
                pass
        self.proc.join(timeout=None if kill else 10.0)
        if self.proc.is_alive():  # did not stop when asked: stop it
            self.stop(kill=True)
            return
        self.conn.close()


class LocalExecutor:
    """A local pool of ``jobs`` worker processes, one flight at a time each.

    Workers are forked on Linux (cheap start, no re-import of numpy/scipy per
    worker); elsewhere they are spawned.  Each worker runs several flights in turn
    (the job function keeps no state between flights, so isolation holds).  A worker
    that dies fails only the flight it held (:class:`JobFailed` ``"died"``) and is
    replaced by a fresh one; a flight that runs past ``timeout_s`` is stopped (its
    worker and that worker's process group are killed) and fails with ``"timeout"``.
    Workers die with this process (:func:`fdtool.parallel.die_with_parent`).

    Parameters
    ----------
    jobs : int
        Worker processes.
    timeout_s : float, optional
        Time limit per job, s (None: no limit).
    """

    def __init__(self, jobs: int, timeout_s: float | None = None) -> None:
        self.jobs = max(1, int(jobs))
        self.timeout_s = timeout_s
        self._slots: list[_Slot] = []
        self._lost: list[tuple[int, JobFailed]] = []
        self._ctx: Any = None

    def __enter__(self) -> "LocalExecutor":
        import multiprocessing as mp

        self._ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
        return self

    def __exit__(self, *exc: Any) -> None:
        # on an error or Ctrl-C of the batch the workers' flights are not wanted any more
        kill = exc[0] is not None if exc else False
        for s in self._slots:
            s.stop(kill=kill or s.job is not None)
        self._slots = []

    def map_unordered(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, fn(item))`` (or ``(index, JobFailed)``) as the workers finish them."""
        from multiprocessing.connection import wait

        assert self._ctx is not None, "use LocalExecutor as a context manager"
        todo = deque(enumerate(items))
        for _ in range(min(self.jobs, len(todo))):
            self._slots.append(_Slot(self._ctx, fn))
        for s in list(self._slots):
            self._dispatch(s, todo, fn)
        while self._lost or any(s.job is not None for s in self._slots):
            while self._lost:
                yield self._lost.pop(0)
            busy = [s for s in self._slots if s.job is not None]
            if not busy:
                continue
            timeout = None
            if self.timeout_s is not None:
                timeout = max(0.0, min(s.started + self.timeout_s for s in busy) - time.monotonic())
            ready = set(wait([s.conn for s in busy] + [s.proc.sentinel for s in busy], timeout=timeout))
            for s in busy:
                k = s.job
                assert k is not None
                failed: JobFailed | None = None
                if s.conn in ready:
                    try:
                        got, (kind, value) = s.conn.recv()
                    except (EOFError, OSError):  # died before sending its result
                        s.proc.join(timeout=5.0)
                        failed = JobFailed("died", _describe_exit(s.proc.exitcode))
                    else:
                        s.job = None
                        yield got, (value if kind == "ok" else JobFailed("error", str(value)))
                        self._dispatch(s, todo, fn)
                elif s.proc.sentinel in ready:
                    s.proc.join(timeout=5.0)
                    failed = JobFailed("died", _describe_exit(s.proc.exitcode))
                elif self.timeout_s is not None and time.monotonic() - s.started >= self.timeout_s:
                    failed = JobFailed("timeout", f"stopped at the time limit of {self.timeout_s:g} s (--timeout-s)")
                if failed is not None:
                    self._replace(s, todo, fn)
                    yield k, failed
        for s in self._slots:
            s.stop(kill=False)
        self._slots = []

    def _replace(self, s: _Slot, todo: deque, fn: Callable[[Any], Any], retry: bool = True) -> None:
        """Kill slot ``s`` (and its process group) and start a fresh worker if flights remain."""
        s.stop(kill=True)
        s.job = None
        self._slots.remove(s)
        if todo:
            fresh = _Slot(self._ctx, fn)
            self._slots.append(fresh)
            self._dispatch(fresh, todo, fn, retry)

    def _dispatch(self, s: _Slot, todo: deque, fn: Callable[[Any], Any], retry: bool = True) -> None:
        """Give slot ``s`` the next job; a worker that cannot take it (it died meanwhile) is replaced
        once, and if the fresh one cannot take it either the error is that job's result."""
        if not todo or s not in self._slots:
            return
        k, item = todo.popleft()
        try:
            s.give(k, item)
        except OSError as e:
            if retry:  # it died after sending its last result: the job goes to a fresh worker
                todo.appendleft((k, item))
                self._replace(s, todo, fn, retry=False)
            else:  # no worker can be had
                self._lost.append((k, JobFailed("died", f"no worker could take the flight ({e})")))
                self._replace(s, todo, fn, retry=False)


class DaskExecutor:
    """Jobs on a Dask cluster (``--executor dask``; needs the ``dask`` extra).

    A job whose task fails (its worker died more often than Dask retries, or the job
    raised) yields a :class:`JobFailed`; the others go on.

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
        """Yield ``(index, fn(item))`` (or ``(index, JobFailed)``) as the cluster finishes them."""
        from distributed import as_completed

        # pure=False: two flights with equal arguments are still two jobs (and no result caching across batches)
        futs = self._client.map(fn, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futs)}
        for f in as_completed(futs):
            try:
                res = f.result()
            except Exception as e:  # noqa: BLE001 - that flight's failure, not the batch's
                kind = "died" if type(e).__name__ == "KilledWorker" else "error"
                what = "worker died" if kind == "died" else "the job failed"
                res = JobFailed(kind, f"{what} ({type(e).__name__}: {' '.join(str(e).split())})")
            yield index[f.key], res


def make_executor(kind: str = "local", jobs: int = 1, scheduler: str | None = None,
                  timeout_s: float | None = None) -> Any:
    """The executor for ``--executor KIND --jobs N [--scheduler ADDRESS] [--timeout-s S]``.

    Parameters
    ----------
    kind : {"local", "dask"}
    jobs : int
        Workers; 0 means one per CPU.  ``local`` with one job and no time limit runs
        in this process.
    scheduler : str, optional
        Dask scheduler address (only with ``dask``).
    timeout_s : float, optional
        Time limit per flight, s (``local`` only: a flight past it is stopped by
        killing its worker, which a Dask task cannot be).
    """
    if kind not in EXECUTORS:
        raise ConfigError(f"--executor {kind!r}: unknown executor (known: {', '.join(EXECUTORS)})")
    if jobs < 0:
        raise ConfigError(f"--jobs {jobs}: must be 0 (one per CPU) or a positive number")
    n = jobs or (os.cpu_count() or 1)
    if scheduler and kind != "dask":
        raise ConfigError("--scheduler needs --executor dask")
    if timeout_s is not None:
        import math

        if not (math.isfinite(timeout_s) and timeout_s > 0):
            raise ConfigError(f"--timeout-s {timeout_s!r}: must be a positive number of seconds")
        if kind == "dask":
            raise ConfigError("--timeout-s needs --executor local (a running Dask task cannot be stopped)")
    if kind == "dask":
        return DaskExecutor(scheduler, n)
    if n == 1 and timeout_s is None:
        return SerialExecutor()
    return LocalExecutor(n, timeout_s)
