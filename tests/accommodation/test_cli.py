"""``fdtool accommodate``: outputs, the report, overwrite protection, bad input (one line, exit 2)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from ..estimation.test_cli import _run  # runs fdtool's main(), returns (exit code, stdout, stderr)
from .test_model import MODEL_FILE


def test_seed_case_writes_report(tmp_path: Path, capsys: pytest.CaptureFixture, configs_dir: Path) -> None:
    html5lib = pytest.importorskip("html5lib")
    out = tmp_path / "acc"
    code, stdout, err = _run(capsys, "accommodate", str(configs_dir / "b747.toml"), "--failure", "dr:stuck=-5.7deg",
                             "--slow", "dstab", "--samples", "0", "--duration", "60", "--out", str(out))
    assert code == 0, err
    assert "Method 2 (PI regulator): dstab -29.51" in stdout and "NOT accepted" in stdout
    doc = json.loads((out / "accommodation.json").read_text())
    pi = doc["methods"]["pi"]
    assert pi["commands"][0]["value_deg"] == pytest.approx(-29.51, abs=0.01)
    assert pi["feasible"] is False and doc["methods"]["mixer"]["accepted"] is False
    assert doc["model"]["A"][0][2] == -205.0 and doc["failures"][0]["position_deg"] == pytest.approx(-5.7)
    html = (out / "accommodation.html").read_text()
    html5lib.HTMLParser(strict=True).parse(html)  # raises on any parse error
    assert "data:image/png;base64," in html and "<script" not in html and "http://" not in html
    assert "does not accommodate" in html
    md = (out / "accommodation.md").read_text()
    assert "## Method 2 — PI-type optimal regulator" in md and "-29.51" in md
    assert (out / "figures" / "responses.png").read_bytes().startswith(b"\x89PNG")
    # an existing result is not overwritten unasked; with --overwrite it is
    code, _, err = _run(capsys, "accommodate", "b747", "--failure", "dr:stuck=-5.7deg", "--slow", "dstab",
                        "--samples", "0", "--out", str(out))
    assert code == 2 and "exists; use --overwrite" in err and len(err.strip().splitlines()) == 1
    code, _, err = _run(capsys, "accommodate", "b747", "--failure", "da:stuck=0.1rad", "--slow", "dstab",
                        "--samples", "0", "--no-figures", "--overwrite", "--out", str(out))
    assert code == 0, err
    assert json.loads((out / "accommodation.json").read_text())["failures"][0]["name"] == "da"
    assert not (out / "figures").exists()


def test_model_file_with_uncertainty_same_numbers_every_run(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    f = tmp_path / "m.toml"
    f.write_text(MODEL_FILE)
    docs = []
    for name in ("a", "b"):
        code, _, err = _run(capsys, "accommodate", str(f), "--failure", "da:stuck=0.1rad", "--slow", "dstab",
                            "--samples", "200", "--seed", "3", "--no-figures", "--out", str(tmp_path / name))
        assert code == 0, err
        docs.append((tmp_path / name / "accommodation.json").read_text())
    assert docs[0] == docs[1]
    d = json.loads(docs[0])
    q = d["methods"]["mixer"]["commands"][0]
    assert q["stderr"] > 0 and math.isfinite(q["sample_std"])
    assert d["uncertainty"]["n_samples"] == 200


@pytest.mark.parametrize("args, match", [
    (["--failure", "da:stuck=0.1"], "give the angle's unit"),
    (["--failure", "xx:stuck=1deg"], "no input 'xx'"),
    (["--failure", "da:stuck=1deg", "--slow", "dstab", "--track", "p,phi"], "tracked outputs"),
    (["--failure", "da:stuck=1deg", "--q", "a"], "--q"),
])
def test_bad_input_one_line_exit_2(args: list[str], match: str, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    code, _, err = _run(capsys, "accommodate", "b747", *args, "--samples", "0", "--out", str(tmp_path / "x"))
    assert code == 2 and match in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_result_folder_needs_the_aircraft(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    res = tmp_path / "res"
    res.mkdir()
    (res / "derivatives.json").write_text(json.dumps({"models": []}))
    (res / "outcome.json").write_text(json.dumps({"status": "ok", "aircraft": "B-747-200"}))
    code, _, err = _run(capsys, "accommodate", str(res), "--failure", "da:stuck=1deg", "--out", str(tmp_path / "x"))
    assert code == 2 and "--aircraft" in err and "B-747-200" in err
    code, _, err = _run(capsys, "accommodate", str(res), "--aircraft", "configs/b747.toml", "--failure",
                        "da:stuck=1deg", "--out", str(tmp_path / "x"))
    assert code == 2 and "no identified derivative" in err
