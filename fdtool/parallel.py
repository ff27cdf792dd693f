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
"""

from __future__ import annotations

import multiprocessing as mp
import os
import threading
import warnings
from typing import Any, Callable, Sequence, TypeVar

T = TypeVar("T")
R = TypeVar("R")

#: the function and items of the running map: forked workers inherit them
_JOB: tuple[Callable[[Any], Any], Sequence[Any]] | None = None


def local_processes(requested: int | None = None, n_jobs: int = 2) -> int:
    """How many processes :func:`fork_map` uses for ``n_jobs`` jobs.

    ``requested`` when given (1 = this process); otherwise 2 when the machine has
    two cores or more, the platform forks, and this is the main thread of a process
    that is not itself a worker; else 1.
    """
    if requested is not None:
        return max(1, min(int(requested), max(n_jobs, 1)))
    if (n_jobs < 2 or (os.cpu_count() or 1) < 2 or "fork" not in mp.get_all_start_methods()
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


def _run(i: int) -> tuple[str, Any, list[tuple[type, str]]]:
    """Job ``i`` of the map the worker inherited."""
    assert _JOB is not None
    fn, items = _JOB
    return _call(fn, items[i])


class Pending:
    """Jobs started by :func:`fork_start` (or run by :func:`fork_map`); :meth:`get` waits for their results."""

    def __init__(self, fn: Callable[[Any], Any], items: Sequence[Any], processes: int) -> None:
        global _JOB
        self._fn, self._items = fn, list(items)
        self._pool: Any = None
        self._async: Any = None
        if processes >= 1:  # 0: nothing starts now, get() computes here
            prev, _JOB = _JOB, (self._fn, self._items)
            try:
                # the workers are forked here, with the jobs in their memory
                self._pool = mp.get_context("fork").Pool(max(1, min(processes, len(self._items))))
                self._async = self._pool.map_async(_run, range(len(self._items)), chunksize=1)
            except OSError:  # no processes to be had: the same work here, in get()
                self.cancel()
            finally:
                _JOB = prev

    def get(self) -> list[Any]:
        """The results in job order (computed here now when no process was started)."""
        if self._async is None:
            outs = [_call(self._fn, x) for x in self._items]
        else:
            try:
                outs = self._async.get()
            finally:
                self.cancel()
        return _collect(outs)

    def cancel(self) -> None:
        """Stop the workers (results not wanted any more)."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


def _run_item(item: Any) -> tuple[str, Any, list[tuple[type, str]]]:
    """``fn(item)`` in a :class:`Worker`: fn inherited at fork, the item sent (pickled)."""
    assert _JOB is not None
    return _call(_JOB[0], item)


class Worker:
    """One forked process that runs ``fn`` on items submitted later, while this one goes on.

    For jobs whose inputs appear one by one during a stage (each model's fit, as the
    next one is being fitted).  ``fn`` is inherited at fork, so a closure over large
    data (the flight) costs nothing; each submitted item is sent pickled, so keep the
    items small.  Where forking is not safe (:func:`local_processes`), the jobs run in
    this process when :meth:`results` is called.  Results, order, re-issued warnings
    and the first error are those of a plain loop, as with :func:`fork_map`.
    """

    def __init__(self, fn: Callable[[Any], Any]) -> None:
        global _JOB
        self._fn = fn
        self._items: list[Any] = []
        self._async: list[Any] = []
        self._pool: Any = None
        if local_processes(None, 2) > 1:
            prev, _JOB = _JOB, (fn, ())
            try:
                self._pool = mp.get_context("fork").Pool(1)
            except OSError:  # no process to be had: the jobs run here, in results()
                self._pool = None
            finally:
                _JOB = prev

    def submit(self, item: Any) -> None:
        """Queue ``fn(item)`` (it starts at once in the worker)."""
        self._items.append(item)
        if self._pool is not None:
            self._async.append(self._pool.apply_async(_run_item, (item,)))

    def results(self) -> list[Any]:
        """``[fn(item) for item in submitted]``, waiting for the worker; the worker then exits."""
        if self._pool is None:
            outs = [_call(self._fn, x) for x in self._items]
        else:
            try:
                outs = [a.get() for a in self._async]
            finally:
                self.cancel()
        self._items, self._async = [], []
        return _collect(outs)

    def cancel(self) -> None:
        """Stop the worker (results not wanted any more)."""
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None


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
