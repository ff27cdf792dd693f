"""``fdtool estimate``: outputs, columns, overwrite protection, bad input (one line, exit 2)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from fdtool.cli.main import main
from fdtool.io import write

from .helpers import F4, simulate

AIRCRAFT = """
[aircraft]
name = "F-4 test"
[geometry]
wing_area_m2 = {S}
span_m = {b}
chord_m = {c}
[mass]
mass_kg = {m}
Ixx_kgm2 = {Ixx}
Iyy_kgm2 = {Iyy}
Izz_kgm2 = {Izz}
Ixz_kgm2 = {Ixz}
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("est")
    fl, ac, _ = simulate(21, duration=12.0, coloured_noise=0.003)
    log = write(fl, d / "flight.csv")
    cfg = d / "f4.toml"
    cfg.write_text(AIRCRAFT.format(S=F4.wing_area_m2, b=F4.span_m, c=F4.chord_m, m=F4.mass_kg, Ixx=F4.Ixx_kgm2,
                                   Iyy=F4.Iyy_kgm2, Izz=F4.Izz_kgm2, Ixz=F4.Ixz_kgm2))
    return log, cfg


def _run(capsys: pytest.CaptureFixture, *args: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as e:
        main(list(args))
        raise SystemExit(0)
    out = capsys.readouterr()
    return int(e.value.code or 0), out.out, out.err


def test_estimate_writes_tables(files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    log, cfg = files
    out = tmp_path / "res"
    code, stdout, err = _run(capsys, "estimate", str(log), "--aircraft", str(cfg), "--method", "both",
                             "--segment", "0:12", "--out", str(out))
    assert code == 0, err
    df = pd.read_csv(out / "derivatives.csv")
    for col in ("model", "parameter", "value", "stderr", "stderr_conventional", "ci_low", "ci_high",
                "confidence", "method", "unit"):
        assert col in df.columns
    assert set(df["method"]) == {"ee", "fd"}
    cm = df[(df.model == "Cm") & (df.method == "ee")].set_index("parameter")
    assert cm.loc["Cm_alpha", "value"] == pytest.approx(-0.4, abs=0.02)
    assert (cm["stderr"] >= 0).all() and "Cm_0" in cm.index
    doc = json.loads((out / "derivatives.json").read_text())
    assert {m["model"] for m in doc["models"]} >= {"Cm", "Cn"}
    assert all("r2" in m["fit"] and "condition_number" in m["fit"] for m in doc["models"])
    ee_cm = next(m for m in doc["models"] if m["model"] == "Cm" and m["method"] == "ee")
    corr = ee_cm["regressor_correlation"]
    assert corr["regressors"] == ["alpha", "q", "de"] and len(corr["matrix"]) == 3
    assert corr["matrix"][0][0] == pytest.approx(1.0)
    assert ee_cm["segments"] == [[0.0, 12.0]] and len(doc["provenance"]["input_sha256"]) == 64
    assert (out / "figures" / "estimates_Cm.png").exists() and (out / "figures" / "fit_Cm_ee.png").exists()
    assert not (out / "report.html").exists()
    assert "Cm by ee" in stdout
    # an existing output is not overwritten silently
    code, _, err = _run(capsys, "estimate", str(log), "--aircraft", str(cfg), "--segment", "0:12",
                        "--out", str(out), "--method", "ee", "--no-figures")
    assert code == 2 and "--overwrite" in err and err.count("\n") == 1
    code, _, err = _run(capsys, "estimate", str(log), "--aircraft", str(cfg), "--segment", "0:12",
                        "--out", str(out), "--method", "ee", "--no-figures", "--overwrite")
    assert code == 0, err
    assert set(pd.read_csv(out / "derivatives.csv")["method"]) == {"ee"}


@pytest.mark.parametrize("args, match", [
    (["missing.csv", "--segment", "0:5"], "no such file"),
    (["LOG", "--segment", "5:1"], "END must be after START"),
    (["LOG", "--segment", "0:5", "--set", "estimation.methods=['ml']"], "estimation.methods"),
    (["LOG", "--segment", "0:5", "--set", "estimation.models=['Cq']"], "unknown model 'Cq'"),
    (["LOG", "--segment", "50:60"], "outside the flight"),
])
def test_bad_input(files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture, args: list[str],
                   match: str) -> None:
    log, cfg = files
    args = [str(log) if a == "LOG" else a for a in args]
    code, _, err = _run(capsys, "estimate", *args, "--aircraft", str(cfg), "--out", str(tmp_path / "o"),
                        "--no-figures")
    assert code == 2
    assert match in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_bad_aircraft(files: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    log, _ = files
    bad = tmp_path / "bad.toml"
    bad.write_text("[geometry]\nwing_area_m2 = 1\n")
    code, _, err = _run(capsys, "estimate", str(log), "--aircraft", str(bad), "--segment", "0:5",
                        "--out", str(tmp_path / "o"))
    assert code == 2 and "bad.toml" in err
