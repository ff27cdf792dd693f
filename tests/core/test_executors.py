"""fdtool.executors: a worker that dies or runs out of time fails only its own job; the rest go on."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from fdtool.errors import ConfigError
from fdtool.executors import JobFailed, LocalExecutor, SerialExecutor, make_executor

from .._procs import HAVE_PROC, children, running


def _job(x: object) -> tuple[object, int]:
    if x == "die":
        os.kill(os.getpid(), signal.SIGKILL)  # as the out-of-memory killer would
    if x == "exit":
        os._exit(7)
    if x == "hang":
        time.sleep(60)
    if x == "raise":
        raise ValueError("bad item")
    if x == "unpicklable":
        return (lambda: 0), os.getpid()  # type: ignore[return-value]
    return x, os.getpid()


def test_dead_slow_and_failing_jobs_fail_alone() -> None:
    items = ["a", "die", "b", "hang", "raise", "exit", "unpicklable", "c", "d"]
    t0 = time.monotonic()
    with LocalExecutor(2, timeout_s=1.5) as ex:
        got = dict(ex.map_unordered(_job, items))
    assert time.monotonic() - t0 < 30
    assert sorted(got) == list(range(len(items)))
    ok = {i: r[0] for i, r in got.items() if not isinstance(r, JobFailed)}
    assert ok == {0: "a", 2: "b", 7: "c", 8: "d"}
    failed = {items[i]: r for i, r in got.items() if isinstance(r, JobFailed)}
    assert failed["die"].kind == "died" and "worker died (killed by SIGKILL" in failed["die"].reason
    assert failed["exit"].kind == "died" and "exit status 7" in failed["exit"].reason
    assert failed["hang"].kind == "timeout" and "time limit of 1.5 s" in failed["hang"].reason
    assert failed["raise"].kind == "error" and "ValueError: bad item" in failed["raise"].reason
    assert failed["unpicklable"].kind == "error" and "could not be sent" in failed["unpicklable"].reason
    assert os.getpid() not in {r[1] for r in got.values() if not isinstance(r, JobFailed)}


def test_no_worker_left_after_the_batch() -> None:
    with LocalExecutor(2) as ex:
        list(ex.map_unordered(_job, ["a", "b", "c"]))
        assert ex._slots == []
    assert not [c for c in children(os.getpid()) if running(c)]


@pytest.mark.skipif(not HAVE_PROC, reason="needs Linux /proc")
@pytest.mark.parametrize("machinery", ["batch workers", "figure workers"])
def test_workers_die_with_a_killed_parent(machinery: str) -> None:
    """SIGKILL the process that started them: its workers (the batch's LocalExecutor, or the
    forked processes of fdtool.parallel that draw a flight's figures) are gone within seconds."""
    if machinery == "batch workers":
        body = """
            from fdtool.executors import LocalExecutor
            with LocalExecutor(2) as ex:
                print("ready", flush=True)
                list(ex.map_unordered(time.sleep, [60, 60, 60]))
        """
    else:
        body = """
            from fdtool.parallel import fork_start
            pending = fork_start(time.sleep, [60, 60], workers=2)
            print("ready", flush=True)
            pending.get()
        """
    code = "import time\n" + textwrap.dedent(body)
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "ready"
        t0 = time.monotonic()
        while len(children(p.pid)) < 1 and time.monotonic() - t0 < 30:
            time.sleep(0.02)
        time.sleep(0.2)  # the workers have set their parent-death signal
        workers = children(p.pid)
        assert workers
    finally:
        p.kill()
        p.communicate()
    t0 = time.monotonic()
    while any(running(w) for w in workers) and time.monotonic() - t0 < 5:
        time.sleep(0.05)
    assert not any(running(w) for w in workers), f"{machinery} outlived their parent"


def test_make_executor_options() -> None:
    assert isinstance(make_executor("local", 1), SerialExecutor)
    assert isinstance(make_executor("local", 1, timeout_s=5.0), LocalExecutor)  # a limit needs a worker
    for kw, msg in [(dict(kind="nope"), "unknown executor"), (dict(jobs=-1), "--jobs"),
                    (dict(scheduler="tcp://x:1"), "--executor dask"), (dict(timeout_s=0.0), "--timeout-s"),
                    (dict(timeout_s=float("nan")), "--timeout-s"),
                    (dict(kind="dask", timeout_s=5.0), "--timeout-s needs --executor local")]:
        with pytest.raises(ConfigError, match=msg):
            make_executor(**kw)
