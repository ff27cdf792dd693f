"""fdtool.parallel: forked jobs give the results, order, warnings and errors of a plain loop."""

from __future__ import annotations

import os
import warnings

import pytest

from fdtool.errors import DataQualityWarning, EstimationError
from fdtool.parallel import Worker, fork_map, fork_start, local_processes


def _job(x: int) -> tuple[int, int]:
    if x == 3:
        warnings.warn(f"job {x} warns", DataQualityWarning, stacklevel=2)
    return x * x, os.getpid()


def test_results_in_order_and_the_same_as_a_loop() -> None:
    items = list(range(9))
    with pytest.warns(DataQualityWarning):
        serial = fork_map(_job, items, processes=1)
    with pytest.warns(DataQualityWarning):
        forked = fork_map(_job, items, processes=2)
    assert [r for r, _ in serial] == [r for r, _ in forked] == [x * x for x in items]
    assert {pid for _, pid in serial} == {os.getpid()}
    if local_processes(None, 9) > 1:
        assert os.getpid() not in {pid for _, pid in forked}  # it did run elsewhere


@pytest.mark.parametrize("processes", [1, 2])
def test_warnings_reissued_and_first_error_raised(processes: int) -> None:
    captured = {"x": 10}

    def job(x: int) -> int:  # a closure: fine, the workers are forked
        if x == 2:
            warnings.warn("two", DataQualityWarning, stacklevel=2)
        if x >= 4:
            raise EstimationError(f"bad {x}")
        return x + captured["x"]

    with pytest.warns(DataQualityWarning, match="two"):
        assert fork_map(job, [0, 1, 2, 3], processes=processes) == [10, 11, 12, 13]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(EstimationError, match="bad 4"):
            fork_map(job, [0, 2, 4, 5], processes=processes)


def test_fork_start_returns_at_once_and_get_waits() -> None:
    pending = fork_start(_job, [1, 2, 3])
    with pytest.warns(DataQualityWarning, match="job 3 warns"):
        assert [r for r, _ in pending.get()] == [1, 4, 9]
    cancelled = fork_start(_job, [5, 6])
    cancelled.cancel()  # a failed flight: the workers go, nothing is left running


def test_no_processes_inside_a_worker() -> None:
    inner = fork_map(lambda _: local_processes(None, 4), [0, 1], processes=2)
    assert inner == [1, 1]


def test_worker_runs_items_submitted_later_in_order() -> None:
    big = {"offset": 100}  # inherited at fork, never pickled

    def job(x: int) -> tuple[int, int]:
        if x == 2:
            warnings.warn("two", DataQualityWarning, stacklevel=2)
        return x + big["offset"], os.getpid()

    w = Worker(job)
    for x in (3, 1, 2):
        w.submit(x)
    with pytest.warns(DataQualityWarning, match="two"):
        out = w.results()
    assert [r for r, _ in out] == [103, 101, 102]
    if local_processes(None, 2) > 1:
        assert {pid for _, pid in out} != {os.getpid()}  # it did run elsewhere
    w.cancel()  # harmless after results()


def test_worker_raises_the_first_error_and_runs_here_inside_a_worker() -> None:
    def failing(x: int) -> int:
        if x >= 2:
            raise EstimationError(f"bad {x}")
        return x

    w = Worker(failing)
    for x in (0, 2, 3):
        w.submit(x)
    with pytest.raises(EstimationError, match="bad 2"):
        w.results()

    def nested(_: int) -> list[int]:
        inner = Worker(lambda y: os.getpid())  # a worker of a worker runs its jobs in place
        inner.submit(0)
        return [inner.results()[0], os.getpid()]

    outs = fork_map(nested, [0, 1], processes=2)
    assert all(a == b for a, b in outs)


def test_cancel_at_once_never_hangs() -> None:
    """Cancelling while a worker is sending a result: a multiprocessing.Pool could hang there
    (its terminate waited on a lock held by the killed worker); plain forked children cannot."""
    for _ in range(40):
        fork_start(_job, [1, 2, 3], workers=2).cancel()
        w = Worker(lambda x: x)
        w.submit(1)
        w.cancel()


def test_a_result_that_cannot_be_sent_is_an_error_naming_why() -> None:
    if local_processes(None, 2) < 2:
        pytest.skip("no forked workers here")
    with pytest.raises(RuntimeError, match="could not be sent"):
        fork_map(lambda x: (lambda: x), [1, 2], processes=2)  # a lambda does not pickle


def test_a_worker_that_dies_loses_its_jobs_with_an_error() -> None:
    if local_processes(None, 2) < 2:
        pytest.skip("no forked workers here")
    parent = os.getpid()

    def die(x: int) -> int:
        if os.getpid() != parent:
            os._exit(3)  # a crash in the worker
        return x

    with pytest.raises(RuntimeError, match="died before sending"):
        fork_start(die, [1, 2], workers=1).get()
    w = Worker(die)
    w.submit(1)
    with pytest.raises(RuntimeError, match="died before sending"):
        w.results()


def _slow(x: int) -> int:
    import time

    time.sleep(0.02)
    return x * x


def test_maps_running_at_once_keep_their_own_jobs() -> None:
    """Each map's job counter lives as long as its workers (a freed counter's shared memory went
    to the next map's, and the two maps took each other's jobs)."""
    a = fork_start(_slow, list(range(6)), workers=2)
    b = fork_start(_slow, list(range(10, 16)), workers=2)
    w = Worker(_slow)
    for x in (20, 21):
        w.submit(x)
    assert b.get() == [x * x for x in range(10, 16)]
    assert w.results() == [400, 441]
    assert a.get() == [x * x for x in range(6)]
