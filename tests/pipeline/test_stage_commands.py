"""``fdtool maneuvers``, ``compat`` and ``estimate`` run the pipeline of ``fdtool identify`` and stop after
their stage: the same flight and settings give the same numbers and the same files from every command."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pandas as pd
import pytest

from fdtool.cli.main import main
from fdtool.io import write

from ..estimation.helpers import F4, simulate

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
    d = tmp_path_factory.mktemp("stages")
    fl, _, _ = simulate(5, duration=16.0, coloured_noise=0.003)
    log = write(fl, d / "flight.csv")
    cfg = d / "f4.toml"
    cfg.write_text(AIRCRAFT.format(S=F4.wing_area_m2, b=F4.span_m, c=F4.chord_m, m=F4.mass_kg, Ixx=F4.Ixx_kgm2,
                                   Iyy=F4.Iyy_kgm2, Izz=F4.Izz_kgm2, Ixz=F4.Ixz_kgm2))
    return log, cfg


def _run(*args: str) -> int:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            main(list(args))
    except SystemExit as e:
        return int(e.code or 0)
    return 0


def test_estimate_and_identify_give_the_same_numbers(files: tuple[Path, Path], tmp_path: Path) -> None:
    log, cfg = files
    common = ["--aircraft", str(cfg), "--set", "report.figures=false"]
    assert _run("estimate", str(log), *common, "--out", str(tmp_path / "est")) == 0
    assert _run("identify", str(log), *common, "--out", str(tmp_path / "id"), "-q") == 0
    est, ident = tmp_path / "est", tmp_path / "id" / "flight"
    a, b = pd.read_csv(est / "derivatives.csv"), pd.read_csv(ident / "derivatives.csv")
    assert len(a) > 10 and set(a["method"]) == {"ee", "fd"}
    pd.testing.assert_frame_equal(a, b)  # every value, σ, interval and fit statistic, bit for bit
    for name in ("maneuvers.csv", "compat.csv"):
        assert (est / name).read_text() == (ident / name).read_text(), name
    ja, jb = (json.loads((d / "compat.json").read_text()) for d in (est, ident))
    assert ja["parameters"] == jb["parameters"] and ja["enabled"] is True
    # the stage command stops before the report page; identify writes it
    assert not (est / "report.html").exists() and (ident / "report.html").exists()
    assert json.loads((est / "outcome.json").read_text())["last_stage"] == "estimate"


def test_maneuvers_and_compat_stop_after_their_stage(files: tuple[Path, Path], tmp_path: Path) -> None:
    log, cfg = files
    common = ["--aircraft", str(cfg), "--set", "report.figures=false"]
    assert _run("maneuvers", str(log), *common, "--out", str(tmp_path / "m")) == 0
    assert _run("compat", str(log), *common, "--out", str(tmp_path / "c")) == 0
    assert _run("identify", str(log), *common, "--out", str(tmp_path / "id"), "-q") == 0
    ident = tmp_path / "id" / "flight"
    assert sorted(p.name for p in (tmp_path / "m").iterdir()) == ["maneuvers.csv", "maneuvers.json", "outcome.json"]
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["compat.csv", "compat.json", "maneuvers.csv",
                                                                  "maneuvers.json", "outcome.json"]
    for d in (tmp_path / "m", tmp_path / "c"):
        assert (d / "maneuvers.csv").read_text() == (ident / "maneuvers.csv").read_text()
    assert (tmp_path / "c" / "compat.csv").read_text() == (ident / "compat.csv").read_text()
    # the same analysis rate from every command
    rates = {json.loads((d / "outcome.json").read_text())["summary"]["rate_hz"] for d in (tmp_path / "m", ident)}
    assert rates == {50.0}
