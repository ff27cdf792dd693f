"""Both cores for one flight: independent jobs of a stage run in forked processes.

A flight's models, its maneuvers' coefficients and its report figures are
independent pieces of work, and most of their time is spent in Python (matplotlib,
small numpy operations) that holds the interpreter, so threads do not help.
:func:`fork_map` runs them in forked processes, which inherit the data (no
pickling of the inputs, closures allowed) and send back only the results.

It is used only where that is safe and useful (:func:`local_processes`): Linux
(fork), the main thread, a process that is not itself a worker (a batch already
runs one flight per core), two cores or more.  Everywhere else the jobs run in
this process, one after the other.  The results, their order and the warnings
the jobs raise (re-issued here, in job order) are the same either way, so the
numbers never depend on how they were computed.

The workers are plain ``os.fork`` children that talk to this process over pipes,
not a ``multiprocessing.Pool``: terminating a pool whose worker is sending a result
leaves the pool's result lock held by a dead process, and the terminate itself then
waits forever (it hung the test suite once in this project).  A child here shares no
lock with this process; cancelling kills it, and a job whose result never arrives
(a child that died) is an error, not retried here.  A child dies with this process
(:func:`die_with_parent`), so a killed flight or batch leaves no worker running.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
import sys
import threading
import time
import warnings
from multiprocessing.connection import Connection, wait
from typing import Any, Callable, Sequence, TypeVar

T = TypeVar("T")
R = TypeVar("R")

#: True in a forked worker (it runs its jobs itself, never forks again)
_IN_WORKER = False


def local_processes(requested: int | None = None, n_jobs: int = 2) -> int:
    """How many processes :func:`fork_map` uses for ``n_jobs`` jobs.

    ``requested`` when given (1 = this process); otherwise 2 when the machine has
    two cores or more, the platform forks, and this is the main thread of a process
    that is not itself a worker; else 1.
    """
    if requested is not None:
        return max(1, min(int(requested), max(n_jobs, 1)))
    if (n_jobs < 2 or (os.cpu_count() or 1) < 2 or "fork" not in mp.get_all_start_methods() or _IN_WORKER
            or mp.parent_process() is not None or threading.current_thread() is not threading.main_thread()):
        return 1
    return 2


def _call(fn: Callable[[Any], Any], x: Any) -> tuple[str, Any, list[tuple[type, str]]]:
    """``("ok", fn(x), warnings)`` or ``("error", exception, warnings)``."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            out: tuple[str, Any] = ("ok", fn(x))
        except Exception as e:  # handed to the caller, which raises it in job order
            out = ("error", e)
    return out[0], out[1], [(w.category, str(w.message)) for w in caught]


#: Linux prctl option: the signal this process gets when the thread that forked it ends
_PR_SET_PDEATHSIG = 1
_prctl: Any = None  # looked up once, in the parent, before any fork


def _lookup_prctl() -> Any:
    global _prctl
    if _prctl is None:
        _prctl = False
        if sys.platform.startswith("linux"):
            try:
                import ctypes

                _prctl = ctypes.CDLL(None, use_errno=True).prctl
            except (OSError, AttributeError):  # pragma: no cover - a C library without prctl
                _prctl = False
    return _prctl


def die_with_parent(parent_pid: int, sig: int = signal.SIGKILL) -> None:
    """Make this process (just forked or spawned by ``parent_pid``) end when its parent ends.

    On Linux the kernel sends ``sig`` when the parent dies (``prctl(PR_SET_PDEATHSIG)``),
    however it dies (a SIGKILL, the out-of-memory killer); elsewhere a daemon thread
    checks the parent once a second.  A worker whose parent is gone has nobody to send
    its results to, and would otherwise run on, holding memory and its flight's lock.

    Parameters
    ----------
    parent_pid : int
        The parent's pid, taken before the fork (if the parent died before this call,
        this process exits at once).
    sig : int
        Signal to receive (SIGKILL: no cleanup runs, the leftovers are swept later).
    """
    prctl = _lookup_prctl()
    if prctl and prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0:
        if os.getppid() != parent_pid:  # the parent died before the request took effect
            os._exit(1)
        return

    def watch() -> None:  # pragma: no cover - platforms without prctl
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="fdtool-parent-watch", daemon=True).start()


def _fork(child: Callable[[], None]) -> int | None:
    """Fork a worker that runs ``child()`` and exits; its pid, or None when no process can be had.

    The worker dies with this process (:func:`die_with_parent`): a killed flight leaves no
    figure workers behind.
    """
    global _IN_WORKER
    parent = os.getpid()
    _lookup_prctl()
    try:
        pid = os.fork()
    except OSError:
        return None
    if pid == 0:  # the worker: never returns into the caller's code
        code = 0
        try:
            die_with_parent(parent)
            _IN_WORKER = True
            child()
        except BaseException:  # its jobs' errors travel as results; anything else ends it
            code = 1
        finally:
            os._exit(code)  # no atexit handlers, no flushing of the parent's buffers
    return pid


def _send(conn: Connection, message: Any) -> None:
    """Send a job's outcome; one that cannot be pickled goes as an error naming why."""
    try:
        conn.send(message)
    except Exception as e:  # an unpicklable result or exception
        tag, (_, value, caught) = message[:-1], message[-1]
        err = RuntimeError(f"a job's result could not be sent from its worker: {type(e).__name__}: {e} "
                           f"({type(value).__name__})")
        conn.send(tag + (("error", err, caught),))


def _lost(i: int) -> tuple[str, Any, list[tuple[type, str]]]:
    """The outcome of job ``i`` whose worker died before sending it (a crash or the kernel's
    out-of-memory killer: not retried here, where it would do the same)."""
    return ("error", RuntimeError(f"the forked worker of job {i} died before sending its result"), [])


def _reap(pid: int, kill: bool) -> None:
    """Wait for worker ``pid`` (killing it first when its work is not wanted)."""
    try:
        if kill:
            os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    except (ProcessLookupError, ChildProcessError):
        pass


class Pending:
    """Jobs started by :func:`fork_start` (or run by :func:`fork_map`); :meth:`get` waits for their results."""

    def __init__(self, fn: Callable[[Any], Any], items: Sequence[Any], processes: int) -> None:
        self._fn, self._items = fn, list(items)
        self._workers: list[tuple[int, Connection]] = []
        if processes < 1 or not self._items:  # 0: nothing starts now, get() computes here
            return
        # the next job to take; only the workers use its lock, so killing one cannot block this process.
        # Held here while the workers live: freed, its shared memory would go to the next counter.
        self._counter = counter = mp.get_context("fork").Value("i", 0)
        for _ in range(min(processes, len(self._items))):
            recv, send = mp.Pipe(duplex=False)

            def child(send: Connection = send, recv: Connection = recv) -> None:
                recv.close()
                while True:
                    with counter.get_lock():
                        i = counter.value
                        counter.value += 1
                    if i >= len(self._items):
                        break
                    _send(send, (i, _call(self._fn, self._items[i])))
                send.close()

            pid = _fork(child)
            send.close()
            if pid is None:  # no more processes: the jobs go to the ones started, or are done here
                recv.close()
                break
            self._workers.append((pid, recv))

    def get(self) -> list[Any]:
        """The results in job order (computed here now when no process was started)."""
        if not self._workers:  # no process was started: the jobs run here
            return _collect([_call(self._fn, x) for x in self._items])
        outs: dict[int, Any] = {}
        conns = {conn: pid for pid, conn in self._workers}
        self._workers = []
        while conns:
            for conn in wait(list(conns)):
                try:
                    i, out = conn.recv()  # type: ignore[union-attr]
                    outs[i] = out
                except EOFError:  # that worker is done (or died: its missing jobs are errors)
                    conn.close()  # type: ignore[union-attr]
                    _reap(conns.pop(conn), kill=False)  # type: ignore[arg-type]
        return _collect([outs.get(i) or _lost(i) for i in range(len(self._items))])

    def cancel(self) -> None:
        """Stop the workers (results not wanted any more)."""
        for pid, conn in self._workers:
            _reap(pid, kill=True)
            conn.close()
        self._workers = []


_STOP = object()


class Worker:
    """One forked process that runs ``fn`` on items submitted later, while this one goes on.

    For jobs whose inputs appear one by one during a stage (each model's fit, as the
    next one is being fitted).  ``fn`` is inherited at fork, so a closure over large
    data (the flight) costs nothing; each submitted item is sent pickled (by a thread
    of this process, so :meth:`submit` never waits), so keep the items small.  Where
    forking is not safe (:func:`local_processes`), the jobs run in this process when
    :meth:`results` is called.  Results, order, re-issued warnings and the first error
    are those of a plain loop, as with :func:`fork_map`.
    """

    def __init__(self, fn: Callable[[Any], Any]) -> None:
        self._fn = fn
        self._items: list[Any] = []
        self._pid: int | None = None
        if local_processes(None, 2) < 2:
            return
        to_child, inbox = mp.Pipe(duplex=False)
        outbox, to_parent = mp.Pipe(duplex=False)

        def child() -> None:
            inbox.close()  # this side's ends of the two pipes
            outbox.close()
            # an explicit stop, not the end of the pipe: workers forked later hold copies of its
            # write end, so the end would come only when they have all exited
            while True:
                try:
                    kind, item = to_child.recv()
                except EOFError:
                    break
                if kind == "stop":
                    break
                _send(to_parent, (_call(fn, item),))
            to_parent.close()

        self._pid = _fork(child)
        to_child.close()
        to_parent.close()
        if self._pid is None:
            inbox.close()
            outbox.close()
            return
        self._results = outbox
        self._queue: queue.SimpleQueue[Any] = queue.SimpleQueue()

        def feed() -> None:  # pickling and writing here, so that submit() returns at once
            try:
                while (item := self._queue.get()) is not _STOP:
                    inbox.send(("job", item))
                inbox.send(("stop", None))
            except OSError:  # the worker was stopped
                pass
            finally:
                inbox.close()

        self._feeder = threading.Thread(target=feed, name="fdtool-worker-feed", daemon=True)
        self._feeder.start()

    def submit(self, item: Any) -> None:
        """Queue ``fn(item)`` (it starts in the worker as soon as the worker is free)."""
        self._items.append(item)
        if self._pid is not None:
            self._queue.put(item)

    def results(self) -> list[Any]:
        """``[fn(item) for item in submitted]``, waiting for the worker; the worker then exits."""
        items, self._items = self._items, []
        outs: list[Any] = []
        if self._pid is not None:
            try:
                while len(outs) < len(items):
                    outs.append(self._results.recv()[0])
            except EOFError:  # the worker died: what it did not send is lost
                pass
            self._stop(kill=False)
            return _collect(outs + [_lost(i) for i in range(len(outs), len(items))])
        return _collect([_call(self._fn, x) for x in items])

    def _stop(self, kill: bool) -> None:
        if self._pid is None:
            return
        self._queue.put(_STOP)
        _reap(self._pid, kill=kill)
        self._feeder.join()
        self._results.close()
        self._pid = None

    def cancel(self) -> None:
        """Stop the worker (results not wanted any more)."""
        self._stop(kill=True)


def fork_start(fn: Callable[[T], R], items: Sequence[T], workers: int = 1) -> Pending:
    """Start ``fn`` on ``items`` in ``workers`` forked processes and return at once.

    For work whose inputs are ready before the caller's next step is done (the
    report's time histories while the derivatives are estimated, its figures while
    the tables are written): the caller goes on in this process, the workers use
    the other core.  With ``workers=0``, or where forking is not safe
    (:func:`local_processes`), nothing starts now and :meth:`Pending.get` computes
    the results in this process.
    """
    return Pending(fn, items, workers if workers > 0 and local_processes(None, 2) > 1 else 0)


def _collect(outs: Sequence[tuple[str, Any, list[tuple[type, str]]]]) -> list[Any]:
    results: list[Any] = []
    for kind, value, caught in outs:
        for category, message in caught:
            warnings.warn(message, category, stacklevel=3)
        if kind == "error":
            raise value
        results.append(value)
    return results


def fork_map(fn: Callable[[T], R], items: Sequence[T], processes: int | None = None) -> list[R]:
    """``[fn(x) for x in items]``, in forked processes where :func:`local_processes` allows.

    Parameters
    ----------
    fn : callable
        Pure function of one item (a closure is fine: workers are forked).  Its
        result must be picklable.
    items : sequence
        Inputs, one job each.
    processes : int, optional
        Processes (default :func:`local_processes`).

    Returns
    -------
    list
        The results in the order of ``items``.

    Raises
    ------
    Exception
        The first job's exception (in job order), after re-issuing the warnings of
        the jobs before it.
    """
    items = list(items)
    procs = local_processes(processes, len(items))
    return Pending(fn, items, procs if procs > 1 else 0).get()
