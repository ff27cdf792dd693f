"""The bad-input matrix: every command × every bad input it can be given.

Each case must end with exit status 2, exactly one line on stderr (``fdtool: error: ...``,
naming the file, channel or setting), no traceback, nothing half-written in the output
folder, and the results already there untouched.  The commands run in this process (the
CLI's ``main``), so a case that hangs (a named pipe read) is caught by an alarm instead of
hanging the suite.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import sys
from pathlib import Path
from typing import Callable

import pytest

from fdtool.cli.main import main

REPO = Path(__file__).resolve().parents[2]
LOG = REPO / "sample_data" / "f4_failure.mcap"  # the smallest sample flight
AIRCRAFT = REPO / "configs" / "f4.toml"
QUICK = ["--set", "compat.enabled=false", "--set", "report.figures=false"]
#: a case that takes longer than this hangs (a bad input is refused before any analysis)
CASE_LIMIT_S = 60


# -- bad inputs --------------------------------------------------------------------------------------------


def _file(d: Path, name: str, data: bytes) -> Path:
    p = d / name
    p.write_bytes(data)
    return p


def _folder(d: Path, name: str) -> Path:
    p = d / name
    p.mkdir()
    return p


def _fifo(d: Path, name: str) -> Path:
    p = d / name
    os.mkfifo(p)
    return p


def _loop(d: Path, name: str) -> Path:
    p = d / name
    os.symlink(p.name, p)  # points at itself
    return p


def _aircraft_with(d: Path, name: str, old: str, new: str) -> Path:
    text = AIRCRAFT.read_text()
    assert old in text
    p = d / name
    p.write_text(text.replace(old, new, 1))
    return p


#: bad logs: name -> (maker(tmp dir) -> path, text the message must contain)
BAD_LOGS: dict[str, tuple[Callable[[Path], Path], str]] = {
    "missing": (lambda d: d / "nope.mcap", "no such file"),
    "empty": (lambda d: _file(d, "empty.csv", b""), "empty file"),
    "fifo": (lambda d: _fifo(d, "pipe.mcap"), "named pipe"),
    "device": (lambda d: Path("/dev/zero"), "character device"),
    "link_loop": (lambda d: _loop(d, "loop.mcap"), "symbolic link loop"),
    "empty_folder": (lambda d: _folder(d, "nothing"), "no CSV files"),
    "garbage": (lambda d: _file(d, "garbage.bin", b"\x00\x01not a log" * 50), "garbage.bin"),
    "corrupt_mcap": (lambda d: _file(d, "broken.mcap", b"\x89MCAP0\r\n" + bytes(range(256)) * 4), "broken.mcap"),
}

#: bad aircraft configs: name -> (maker, text of the message)
BAD_AIRCRAFT: dict[str, tuple[Callable[[Path], Path], str]] = {
    "missing": (lambda d: d / "none.toml", "none.toml"),
    "link_loop": (lambda d: _loop(d, "loop.toml"), "symbolic link loop"),
    "fifo": (lambda d: _fifo(d, "pipe.toml"), "not a regular file"),
    "delay_text": (lambda d: _aircraft_with(d, "delay.toml", "[sensors.alpha_vane]\n",
                                            '[sensors.alpha_vane]\ndelay_s = "abc"\n'), "delay_s"),
    "delay_negative": (lambda d: _aircraft_with(d, "neg.toml", "[sensors.alpha_vane]\n",
                                                "[sensors.alpha_vane]\ndelay_s = -0.05\n"), "delay_s"),
    "inertia_not_pd": (lambda d: _aircraft_with(d, "ixz.toml", "Ixz_kgm2 = 2982.8", "Ixz_kgm2 = 1.0e6"),
                       "positive definite"),
    "position_nan": (lambda d: _aircraft_with(d, "pos.toml", "position_m = [6.0, 0.0, 0.4]",
                                              "position_m = [nan, 0.0, 0.4]"), "position_m"),
    "mass_zero": (lambda d: _aircraft_with(d, "mass.toml", "mass_kg = 17690.1", "mass_kg = 0.0"), "mass_kg"),
    "not_toml": (lambda d: _file(d, "bin.toml", b"\xff\xfe\x00binary"), "bin.toml"),
}

#: bad --set values: name -> (argument, text of the message)
BAD_SETS: dict[str, tuple[str, str]] = {
    "freq_step_tiny": ("estimation.freq_step_hz=1e-7", "freq_step_hz"),
    "freq_grid_huge": ("estimation.freq_step_hz=1e-5", "frequencies"),
    "max_segments_inf": ("compat.max_segments=inf", "max_segments"),
    "dpi_huge": ("report.dpi=1000000", "dpi"),
    "step_tiny": ("maneuvers.step_s=1e-9", "step_s"),
    "window_steps": ("maneuvers.step_s=0.01", "steps per window"),
    "rate_nan": ("resample.rate_hz=nan", "rate_hz"),
    "int_400_digits": ("compat.max_iter=" + "9" * 400, "max_iter"),
    "unknown_key": ("estimation.nope=1", "nope"),
    "methods_none": ("estimation.methods=[]", "methods"),
}


def _baseline_variants() -> dict[str, tuple[bytes, str]]:
    good = {"format": "fdtool-baseline", "version": 1, "flights": {"x": {
        "input_sha256": "ab", "aircraft": "F-4", "parameters": [
            {"model": "Cm", "method": "ee", "parameter": "Cm_q", "value": -8.0, "stderr": 0.5, "unit": "1/rad"}]}}}

    def with_(**change) -> bytes:
        d = json.loads(json.dumps(good))
        for path, v in change.items():
            node = d
            keys = path.split("__")
            for k in keys[:-1]:
                node = node[int(k)] if isinstance(node, list) else node[k]
            last = keys[-1]
            if isinstance(node, list):
                node[int(last)] = v
            else:
                node[last] = v
        return json.dumps(d).encode()

    return {
        "not_json": (b"{ this is not json", "not a readable baseline"),
        "binary": (b"\xff\xfe\x00\x00garbage", "not a readable baseline"),
        "empty": (b"", "empty file"),
        "json_list": (b"[1, 2, 3]", "not an fdtool baseline"),
        "wrong_format": (with_(format="something-else"), "not an fdtool baseline"),
        "version_text": (with_(version="abc"), "version"),
        "version_newer": (with_(version=99), "newer"),
        "flights_list": (with_(flights=[1, 2]), "flights"),
        "flight_not_object": (with_(flights__x=3), "flight 'x'"),
        "parameters_missing": (with_(flights__x={"aircraft": "F-4"}), "parameters"),
        "parameter_not_object": (with_(flights__x__parameters=["Cm_q"]), "parameter 0"),
        "value_text": (with_(flights__x__parameters__0__value="big"), "value must be a number"),
        "value_null": (with_(flights__x__parameters__0__value=None), "value must be a number"),
        "name_missing": (with_(flights__x__parameters__0={"value": 1.0, "stderr": 0.1}), "model"),
        "provenance_type": (with_(flights__x__input_sha256=12), "input_sha256"),
        "deep_nesting": (b"[" * 100_000 + b"]" * 100_000, "baseline"),
    }


BAD_BASELINES = _baseline_variants()


# -- running a command ---------------------------------------------------------------------------------------


class _Hung(Exception):
    pass


def _alarm(signum, frame):  # noqa: ANN001
    raise _Hung(f"the command ran longer than {CASE_LIMIT_S} s")


def run(argv: list[str], capsys) -> tuple[int, str, str]:  # noqa: ANN001
    """``fdtool ARGV`` in this process: (exit status, stdout, stderr)."""
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(CASE_LIMIT_S)
    try:
        main(argv)
        code = 0
    except SystemExit as e:
        code = int(e.code or 0)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _tree(root: Path) -> dict[str, str]:
    """Every entry under ``root`` (hidden ones too) with the sha256 of each file."""
    out = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        out[rel] = hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() and not p.is_symlink() else "dir"
    return out


@pytest.fixture()
def out(tmp_path: Path) -> Path:
    """A results folder that already holds a flight's results (which must survive every case)."""
    o = tmp_path / "out"
    (o / "earlier").mkdir(parents=True)
    (o / "earlier" / "outcome.json").write_text('{"flight_id": "earlier", "status": "ok"}\n')
    (o / "earlier" / "derivatives.csv").write_text("model,method,parameter,value,stderr,unit\nCm,ee,Cm_q,-8,0.5,1/rad\n")
    return o


def assert_clean_failure(code: int, err: str, must_contain: str, out: Path, before: dict[str, str]) -> None:
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2, f"exit status {code}, stderr: {err!r}"
    assert len(lines) == 1 and lines[0].startswith("fdtool: error: "), f"stderr is not one error line: {err!r}"
    assert "Traceback" not in err and "internal error" not in err, err
    assert must_contain.lower() in lines[0].lower(), f"{must_contain!r} not in {lines[0]!r}"
    assert _tree(out) == before, "the output folder changed"


# -- commands ------------------------------------------------------------------------------------------------


def _log_commands(log: Path, ac: Path, out: Path) -> dict[str, list[str]]:
    return {
        "identify": ["identify", str(log), "--aircraft", str(ac), "--out", str(out), "-q", *QUICK],
        "batch": ["batch", str(log), "--aircraft", str(ac), "--out", str(out), "-q", *QUICK],
        "info": ["info", str(log), "--aircraft", str(ac)],
        "compat": ["compat", str(log), "--aircraft", str(ac), "--out", str(out / "c"), "--no-figures"],
        "estimate": ["estimate", str(log), "--aircraft", str(ac), "--out", str(out / "e"), "--no-figures"],
        "maneuvers": ["maneuvers", str(log), "--aircraft", str(ac), "--out", str(out / "m")],
        "regress": ["regress", str(log), "--baseline", str(REPO / "baselines" / "sample_flights.json"),
                    "--aircraft", str(ac), "--out", str(out), "-q", *QUICK],
    }


LOG_COMMANDS = ("identify", "batch", "info", "compat", "estimate", "maneuvers", "regress")


@pytest.mark.parametrize("case", sorted(BAD_LOGS))
@pytest.mark.parametrize("command", LOG_COMMANDS)
def test_bad_log(command: str, case: str, tmp_path: Path, out: Path, capsys) -> None:
    make, text = BAD_LOGS[case]
    (tmp_path / "in").mkdir()
    log = make(tmp_path / "in")
    before = _tree(out)
    code, _, err = run(_log_commands(log, AIRCRAFT, out)[command], capsys)
    assert_clean_failure(code, err, text, out, before)


@pytest.mark.parametrize("case", sorted(BAD_AIRCRAFT))
@pytest.mark.parametrize("command", ("identify", "batch", "info", "compat", "estimate", "maneuvers", "regress",
                                     "simulate"))
def test_bad_aircraft(command: str, case: str, tmp_path: Path, out: Path, capsys) -> None:
    make, text = BAD_AIRCRAFT[case]
    (tmp_path / "ac").mkdir()
    ac = make(tmp_path / "ac")
    before = _tree(out)
    if command == "simulate":
        argv = ["simulate", "--aircraft", str(ac), "--duration", "5", "--input", "de:doublet@1,width=1,amp=1",
                "-o", str(out / "sim.csv")]
    else:
        argv = _log_commands(LOG, ac, out)[command]
    code, _, err = run(argv, capsys)
    assert_clean_failure(code, err, text, out, before)


@pytest.mark.parametrize("case", sorted(BAD_SETS))
@pytest.mark.parametrize("command", ("identify", "batch", "compat", "estimate", "regress"))
def test_bad_setting(command: str, case: str, out: Path, capsys) -> None:
    arg, text = BAD_SETS[case]
    before = _tree(out)
    code, _, err = run(_log_commands(LOG, AIRCRAFT, out)[command] + ["--set", arg], capsys)
    assert_clean_failure(code, err, text, out, before)


@pytest.mark.parametrize("case", ["fifo", "device", "link_loop", "folder", "huge_value"])
@pytest.mark.parametrize("command", ("identify", "batch", "maneuvers"))
def test_bad_settings_file(command: str, case: str, tmp_path: Path, out: Path, capsys) -> None:
    d = tmp_path / "st"
    d.mkdir()
    path, text = {
        "fifo": (lambda: _fifo(d, "s.toml"), "not a regular file"),
        "device": (lambda: Path("/dev/zero"), "not a regular file"),
        "link_loop": (lambda: _loop(d, "s.toml"), "symbolic link loop"),
        "folder": (lambda: d, "directory"),
        "huge_value": (lambda: _file(d, "s.toml", b"[maneuvers]\ntrim_s = 1e300\n"), "trim_s"),
    }[case]
    settings = path()
    argv = _log_commands(LOG, AIRCRAFT, out)[command] + ["--settings", str(settings)]
    before = _tree(out)
    code, _, err = run(argv, capsys)
    assert_clean_failure(code, err, text, out, before)


@pytest.mark.parametrize("case", sorted(BAD_BASELINES))
@pytest.mark.parametrize("command", ("regress", "baseline-update"))
def test_bad_baseline(command: str, case: str, tmp_path: Path, out: Path, capsys) -> None:
    data, text = BAD_BASELINES[case]
    b = tmp_path / "baseline.json"
    b.write_bytes(data)
    if command == "regress":
        argv = ["regress", str(out / "earlier"), "--baseline", str(b), "-q"]
    else:
        argv = ["baseline", str(out / "earlier"), "--out", str(b), "--update"]
    before = _tree(out)
    code, _, err = run(argv, capsys)
    assert_clean_failure(code, err, text, out, before)
    assert b.read_bytes() == data  # a corrupt baseline is not "updated" either


@pytest.mark.parametrize("case", ["results_file", "outcome_list", "csv_text_value"])
def test_bad_results_folder(case: str, tmp_path: Path, out: Path, capsys) -> None:
    r = tmp_path / "res"
    r.mkdir()
    if case == "results_file":
        (r / "outcome.json").write_text("not json at all")
        text = "outcome.json"
    elif case == "outcome_list":
        (r / "outcome.json").write_text("[1, 2]")
        text = "not a flight outcome"
    else:
        (r / "outcome.json").write_text('{"flight_id": "r", "status": "ok"}')
        (r / "derivatives.csv").write_text("model,method,parameter,value,stderr\nCm,ee,Cm_q,abc,0.5\n")
        text = "value"
    before = _tree(out)
    code, _, err = run(["baseline", str(r), "--out", str(out / "b.json")], capsys)
    assert_clean_failure(code, err, text, out, before)


@pytest.mark.parametrize("argv, text", [
    (["simulate", "--aircraft", "f4", "--duration", "1e9", "-o", "{out}/x.csv"], "samples"),
    (["simulate", "--aircraft", "f4", "--duration", "10", "--rate", "inf", "-o", "{out}/x.csv"], "--rate"),
    (["design-input", "--axes", "de", "--duration", "10", "--fmax", "1", "--dt", "1e-9", "-o", "{out}/d.csv"],
     "samples"),
    (["batch", str(LOG), "--aircraft", "f4", "--out", "{out}", "--timeout-s", "-1"], "--timeout-s"),
    (["batch", str(LOG), "--aircraft", "f4", "--out", "{out}", "--timeout-s", "5", "--executor", "dask"],
     "--timeout-s"),
    (["identify", str(LOG), "--aircraft", "f4", "--out", "{out}/earlier/outcome.json"], "is a file"),
])
def test_bad_options(argv: list[str], text: str, out: Path, capsys) -> None:
    before = _tree(out)
    code, _, err = run([a.replace("{out}", str(out)) for a in argv], capsys)
    assert_clean_failure(code, err, text, out, before)


# -- output folders --------------------------------------------------------------------------------------------


def _mount(target: Path, options: str) -> bool:
    """A small tmpfs at ``target`` (root only; False where mounting is not allowed)."""
    import subprocess

    if sys.platform != "linux" or os.geteuid() != 0:
        return False
    target.mkdir(parents=True, exist_ok=True)
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(target)], capture_output=True)
    return r.returncode == 0


def _umount(target: Path) -> None:
    import subprocess

    subprocess.run(["umount", str(target)], capture_output=True)


@pytest.mark.parametrize("command", ("identify", "batch"))
def test_read_only_output_refused_before_the_analysis(command: str, tmp_path: Path, capsys) -> None:
    ro = tmp_path / "ro"
    if not _mount(ro, "size=1m,ro"):
        pytest.skip("needs root and tmpfs mounts for a read-only file system")
    try:
        code, _, err = run([command, str(LOG), "--aircraft", str(AIRCRAFT), "--out", str(ro / "res"), "-q"], capsys)
        assert code == 2 and err.count("\n") == 1 and "Read-only file system" in err and "Traceback" not in err
    finally:
        _umount(ro)


def test_full_disk_before_and_during_writing(tmp_path: Path, capsys) -> None:
    full = tmp_path / "full"
    if not _mount(full, "size=1100k"):
        pytest.skip("needs root and tmpfs mounts for a small file system")
    try:
        # 1.1 MB free: passes the check before the analysis, then the figures fill it
        code, _, err = run(["identify", str(LOG), "--aircraft", str(AIRCRAFT), "--out", str(full), "-q",
                            "--set", "compat.enabled=false"], capsys)
        errors = [x for x in err.splitlines() if not x.startswith("fdtool: warning:")]  # the analysis ran
        assert code == 2 and len(errors) == 1 and "No space left on device" in errors[0], err
        assert ".tmp" not in err  # the message names the results folder, not the temporary one
        assert sorted(os.listdir(full)) == []  # nothing half-written, no temporary folder, no lock
        (full / "filler").write_bytes(b"\0" * (800 << 10))
        code, _, err = run(["identify", str(LOG), "--aircraft", str(AIRCRAFT), "--out", str(full), "-q"], capsys)
        assert code == 2 and "KiB free" in err and err.count("\n") == 1  # refused before the analysis
    finally:
        _umount(full)


def test_permission_denied_output(tmp_path: Path, capsys) -> None:
    if os.geteuid() == 0:
        pytest.skip("root may write anywhere (the read-only test covers it)")
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o555)
    code, _, err = run(["identify", str(LOG), "--aircraft", str(AIRCRAFT), "--out", str(locked / "r"), "-q"], capsys)
    assert code == 2 and "Permission denied" in err and err.count("\n") == 1
