"""Issue 17's command-line behaviours: inputs and folders checked first, errors once naming the stage,
the verdict in the exit status and on the console, warnings once as they occur, --json with derivatives."""

from __future__ import annotations

import json
from pathlib import Path

from fdtool.cli.main import main

REPO = Path(__file__).resolve().parents[2]
F4 = REPO / "sample_data" / "f4_doublets.mcap"
CFG = REPO / "configs" / "f4.toml"


def _run(args: list[str]) -> int:
    try:
        main(args)
    except SystemExit as e:
        return int(e.code or 0)
    return 0


def test_missing_log_named_once_before_any_stage(tmp_path: Path, capsys):
    code = _run(["identify", str(F4), str(tmp_path / "nope.mcap"), "--aircraft", str(CFG), "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("nope.mcap") == 1 and "no such file" in err
    assert "aircraft" not in err and "f4_doublets" not in err  # nothing was analysed, not even the good log
    assert not any(tmp_path.iterdir())


def test_existing_results_folder_refused_before_reading(tmp_path: Path, capsys):
    (tmp_path / "f4_doublets").mkdir()
    code = _run(["identify", str(F4), "--aircraft", str(CFG), "--out", str(tmp_path), "--json"])
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert code == 2 and d["exit_code"] == 2
    assert d["flights"][0]["stage"] == "output" and d["flights"][0]["error_type"] == "OutputExistsError"
    assert "read" not in cap.err  # refused before the log was read


def test_stage_command_refuses_an_existing_folder_first(tmp_path: Path, capsys):
    out = tmp_path / "m"
    out.mkdir()
    code = _run(["maneuvers", str(F4), "--aircraft", str(CFG), "--out", str(out), "--set", "report.figures=false"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("exists; use --overwrite") == 1


def test_identify_json_verdict_derivatives_and_warnings_once(tmp_path: Path, capsys):
    code = _run(["identify", str(F4), "--aircraft", str(CFG), "--out", str(tmp_path), "--json", "--no-figures"])
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    f = d["flights"][0]
    assert code == 0 and d["exit_code"] == 0  # review: written, usable with care
    assert f["verdict"]["verdict"] == "review" and f["verdict"]["models"]["Cm (ee)"] == "accepted"
    assert set(f["verdict"]["axes"]) == {"longitudinal", "lateral"}
    params = {r["parameter"] for r in f["derivatives"]}
    assert {"Cm_alpha", "Cl_p", "Cn_beta"} <= params and all("ci_low" in r for r in f["derivatives"])
    # the one warning of this flight (the fd fit's), streamed as it occurred, once
    assert len(f["warnings"]) == 1 and cap.err.count("CX_q is poorly determined") == 1
    assert "report" in f["timings_s"] and f["timings_s"]["total"] >= f["timings_s"]["report"]
    assert not (tmp_path / "f4_doublets" / "figures").exists()  # --no-figures
    oc = json.loads((tmp_path / "f4_doublets" / "outcome.json").read_text())
    assert oc["verdict"] == f["verdict"]


def test_rejected_flight_exits_4(tmp_path: Path, capsys):
    """A flight whose maneuvers' data are implausible (the accelerometers mapped with a wrong scale, x 20:
    over 15 g) is rejected, and the command exits 4."""
    text = CFG.read_text()
    old = 'az = { source = "/imu/accel_z", optional = true }'
    assert old in text
    cfg = tmp_path / "f4_bad.toml"
    cfg.write_text(text.replace(old, 'az = { source = "/imu/accel_z", optional = true, scale = 20.0 }'))
    code = _run(["identify", str(F4), "--aircraft", str(cfg), "--out", str(tmp_path / "o"), "--no-figures",
                 "--method", "ee", "--set", "compat.enabled=false"])
    cap = capsys.readouterr()
    assert code == 4, cap.err[-1500:]
    assert "REJECTED" in cap.out and "az reaches" in cap.out
    oc = json.loads((tmp_path / "o" / "f4_doublets" / "outcome.json").read_text())
    assert oc["status"] == "ok" and oc["verdict"]["verdict"] == "rejected"
    assert set(oc["verdict"]["models"].values()) == {"rejected"}
