"""Kills and races (issue 13): ``fdtool identify`` and ``fdtool batch`` as separate processes, killed
with SIGKILL (as the out-of-memory killer would) or run twice at once into one ``--out``.

Promises checked: a killed run leaves no partial result folder and the next run sweeps what it
left; a killed batch worker fails only its flight; a killed batch leaves no worker running; of
two runs of one flight into one folder exactly one succeeds and the other fails with exit
status 2, the winner's results intact.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fdtool.io import sha256_file

from .._procs import HAVE_PROC, children, running

REPO = Path(__file__).resolve().parents[2]
SMALL = REPO / "sample_data" / "f4_failure.mcap"  # the smallest sample flight
OTHER = REPO / "sample_data" / "f4_doublets.mcap"
CFG = REPO / "configs" / "f4.toml"
QUICK = ["--set", "compat.enabled=false", "--set", "report.figures=false"]
WAIT_S = 120  # longest wait for a subprocess to reach a stage (the machine may be loaded)


def fdtool(*args: str, **kw) -> subprocess.Popen:  # noqa: ANN003
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.Popen([sys.executable, "-m", "fdtool.cli.main", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, **kw)


def wait_for(cond, what: str, proc: subprocess.Popen | None = None, timeout: float = WAIT_S):  # noqa: ANN001
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        got = cond()
        if got:
            return got
        if proc is not None and proc.poll() is not None:
            return None
        time.sleep(0.01)
    pytest.fail(f"timed out waiting for {what}")


def age(path: Path, seconds: float) -> None:
    t = time.time() - seconds
    os.utime(path, (t, t), follow_symlinks=False)


needs_proc = pytest.mark.skipif(not HAVE_PROC, reason="needs Linux /proc")


@needs_proc
@pytest.mark.slow
def test_identify_killed_mid_run_leaves_no_result_and_the_next_run_sweeps(tmp_path: Path) -> None:
    from fdtool.cli.main import main

    out = tmp_path / "out"
    for attempt in range(3):  # the report stage, where the temporary folder exists, lasts a second or two
        shutil.rmtree(out, ignore_errors=True)
        p = fdtool("identify", str(SMALL), "--aircraft", str(CFG), "--out", str(out), "-q",
                   "--set", "compat.enabled=false")  # figures on: the report takes a while
        tmp = wait_for(lambda: next((d for d in out.glob(".f4_failure.*.tmp") if d.is_dir()), None)
                       if out.is_dir() else None, "the temporary results folder", p)
        kids = children(p.pid)
        p.kill()
        p.communicate()
        if tmp is not None:
            break
    else:
        pytest.skip("the run finished before it could be killed in its report stage")
    assert not (out / "f4_failure").exists()  # no partial result folder in place
    assert tmp.is_dir()
    t0 = time.monotonic()
    while any(running(k) for k in kids) and time.monotonic() - t0 < 5:
        time.sleep(0.05)
    assert not any(running(k) for k in kids), "the figure workers outlived the killed run"
    # the next run, once the leftovers are older than the sweep threshold, removes them
    for leftover in out.iterdir():
        age(leftover, 3600)
    with pytest.raises(SystemExit) as e:
        main(["identify", str(SMALL), "--aircraft", str(CFG), "--out", str(out), "-q", *QUICK])
    assert e.value.code == 0
    assert sorted(x.name for x in out.iterdir()) == ["f4_failure"]
    assert json.loads((out / "f4_failure" / "outcome.json").read_text())["status"] == "ok"


def _batch_inputs(tmp_path: Path, n: int = 3) -> list[Path]:
    logs = tmp_path / "logs"
    logs.mkdir()
    out = []
    for i in range(n):
        out.append(logs / f"b{i}.mcap")
        shutil.copy(SMALL, out[-1])
    return out


def _lock_holder(out: Path) -> tuple[str, int] | None:
    """(flight id, pid) of a flight being analysed: its lock file names the worker."""
    for lock in sorted(out.glob(".*.lock")) if out.is_dir() else []:
        try:
            return lock.name[1:-len(".lock")], int(lock.read_text().strip())
        except (OSError, ValueError):  # being written
            continue
    return None


@needs_proc
@pytest.mark.slow
def test_batch_worker_killed_fails_only_its_flight(tmp_path: Path) -> None:
    logs = _batch_inputs(tmp_path)
    out = tmp_path / "out"
    p = fdtool("batch", *map(str, logs), "--aircraft", str(CFG), "--out", str(out), "--jobs", "2", "--json", *QUICK)
    held = wait_for(lambda: _lock_holder(out), "a flight to start", p)
    assert held is not None, p.communicate()
    victim, pid = held
    assert pid != p.pid  # a worker, not the batch
    os.kill(pid, signal.SIGKILL)
    stdout, stderr = p.communicate(timeout=WAIT_S)
    d = json.loads(stdout)
    assert p.returncode == 1 and d["exit_code"] == 1, stderr
    status = {f["flight_id"]: f for f in d["flights"]}
    assert status[victim]["status"] == "failed" and "worker died" in status[victim]["error"]
    assert "SIGKILL" in status[victim]["error"] and status[victim]["error_type"] == "WorkerError"
    others = [f"b{i}" for i in range(3) if f"b{i}" != victim]
    assert all(status[o]["status"] == "ok" for o in others)
    for o in others:
        assert json.loads((out / o / "outcome.json").read_text())["status"] == "ok"
    assert not (out / victim).exists()
    assert [x.name for x in out.iterdir() if x.name.startswith(".")] == []  # its leftovers swept at once
    assert "Traceback" not in stderr


@needs_proc
@pytest.mark.slow
def test_killed_batch_leaves_no_worker_running(tmp_path: Path) -> None:
    logs = _batch_inputs(tmp_path)
    out = tmp_path / "out"
    p = fdtool("batch", *map(str, logs), "--aircraft", str(CFG), "--out", str(out), "--jobs", "2", *QUICK)
    assert wait_for(lambda: _lock_holder(out), "a flight to start", p) is not None, p.communicate()
    workers = children(p.pid)
    assert workers
    p.kill()
    p.communicate()
    t0 = time.monotonic()
    while any(running(w) for w in workers) and time.monotonic() - t0 < 5:
        time.sleep(0.05)
    assert not any(running(w) for w in workers), "batch workers outlived their parent by 5 s"
    assert not any((out / f"b{i}").exists() and not (out / f"b{i}" / "outcome.json").exists() for i in range(3))


@pytest.mark.slow
def test_two_runs_of_one_flight_into_one_folder(tmp_path: Path) -> None:
    """Same flight id, different logs, one --out, no --overwrite: exactly one wins, the other fails
    with exit status 2 and one error line, and the winner's results are whole."""
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    shutil.copy(SMALL, a / "flt.mcap")
    shutil.copy(OTHER, b / "flt.mcap")
    out = tmp_path / "out"
    runs = {log: fdtool("identify", str(log), "--aircraft", str(CFG), "--out", str(out), "-q", *QUICK)
            for log in (a / "flt.mcap", b / "flt.mcap")}
    results = {log: (p.wait(timeout=WAIT_S), p.stderr.read()) for log, p in runs.items()}
    for p in runs.values():
        p.stdout.close()
        p.stderr.close()
    codes = sorted(c for c, _ in results.values())
    assert codes == [0, 2], results
    winner = next(log for log, (c, _) in results.items() if c == 0)
    loser_err = next(err for c, err in results.values() if c == 2)
    errors = [x for x in loser_err.splitlines() if x.startswith("fdtool: error:")]
    assert len(errors) == 1 and ("exists; use --overwrite" in errors[0] or "another fdtool run" in errors[0])
    assert "Traceback" not in loser_err
    outcome = json.loads((out / "flt" / "outcome.json").read_text())
    assert outcome["status"] == "ok" and outcome["input_sha256"] == sha256_file(winner)
    for f in ("derivatives.csv", "derivatives.json", "maneuvers.csv", "report.html"):
        assert (out / "flt" / f).stat().st_size > 0
    assert sorted(x.name for x in out.iterdir()) == ["flt"]


def test_batch_time_limit_stops_the_flight(tmp_path: Path) -> None:
    from fdtool.batch import run_batch
    from fdtool.settings import Settings

    out = tmp_path / "out"
    res = run_batch([SMALL], CFG, Settings.from_toml(None, {"compat.enabled": False}), out, timeout_s=0.2,
                    campaign=False)
    (o,) = res.outcomes
    assert o.status == "failed" and o.error_type == "WorkerError" and "time limit of 0.2 s" in o.error
    assert res.exit_code == 1  # not the input's fault
    assert list(out.iterdir()) == []  # nothing half-written, the stopped flight's leftovers swept
