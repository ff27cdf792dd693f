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


def test_estimate_of_several_files_takes_each_as_a_segment(files: tuple[Path, Path], tmp_path: Path) -> None:
    """``fdtool estimate A B``: the files are the records of one analysis, each one segment used by every
    model (listed with its reason in derivatives.json and outcome.json)."""
    log, cfg = files
    fl2, _, _ = simulate(6, duration=12.0, coloured_noise=0.003)
    log2 = write(fl2, tmp_path / "second.csv")
    out = tmp_path / "two"
    assert _run("estimate", str(log), str(log2), "--aircraft", str(cfg), "--set", "report.figures=false",
                "--set", "estimation.methods=['ee']", "--out", str(out)) == 0
    d = json.loads((out / "derivatives.json").read_text())
    for m in d["models"]:
        assert [u["used"] for u in m["segment_use"]] == [True, True]
        assert all(u["reason"].startswith("user segment: used by every model") for u in m["segment_use"])
        assert m["fit"]["n_segments"] == 2
    o = json.loads((out / "outcome.json").read_text())
    assert len(o["summary"]["segment_use"]) == len(d["models"])
    segs = d["models"][0]["segment_use"]
    assert segs[0]["t_end"] < segs[1]["t_start"]  # the second record after the first, nothing across the boundary


def test_state_space_rows_need_only_their_channels() -> None:
    from fdtool.aircraft import AircraftConfig
    from fdtool.pipeline import STAGE_CHANNELS, stage_channels
    from fdtool.settings import Settings

    ac = AircraftConfig.from_dict({
        "geometry": {"wing_area_m2": 1.0, "span_m": 1.0, "chord_m": 1.0},
        "mass": {"mass_kg": 1.0, "Ixx_kgm2": 1.0, "Iyy_kgm2": 1.0, "Izz_kgm2": 1.0},
        "models": {"Z": {"output": "az", "regressors": ["w", "q", "de"], "intercept": False},
                   "M": {"output": "q_dot", "regressors": ["w", "q", "de"], "intercept": False}}})
    assert stage_channels("estimate", ac, Settings()) == ("az", "w", "q", "de")
    assert stage_channels("maneuvers", ac, Settings()) == STAGE_CHANNELS["maneuvers"]
    mixed = Settings.from_dict({"estimation": {"models": ["Z", "Cm"]}})
    assert stage_channels("estimate", ac, mixed) == STAGE_CHANNELS["estimate"]  # a coefficient model needs all
