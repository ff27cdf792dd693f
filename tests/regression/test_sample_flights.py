"""The project's CI regression step: `fdtool regress` on the bundled sample flights against baselines/.

When a change moves the sample-flight derivatives on purpose (a better estimator,
regenerated sample data), update the baseline and commit it with the change::

    fdtool identify sample_data/f4_doublets.mcap --aircraft configs/f4.toml --out /tmp/r   # each flight
    fdtool baseline /tmp/r --out baselines/sample_flights.json --update

(see baselines/README.md); the update prints what moved.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from fdtool.aircraft import AircraftConfig
from fdtool.cli.main import main

from ..pipeline.conftest import REPO, identify_samples, sample_flights

BASELINE = REPO / "baselines" / "sample_flights.json"


def _run(argv: list[str]) -> int:
    with pytest.raises(SystemExit) as e:
        main(argv)
    return int(e.value.code)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    if not sample_flights():
        pytest.skip("no sample flights")
    return identify_samples(tmp_path_factory.mktemp("identify"))


def test_baseline_covers_every_sample_flight():
    base = json.loads(BASELINE.read_text())
    assert sorted(base["flights"]) == sorted(log.name.split(".")[0] for log, _, _ in sample_flights())


def test_sample_flights_match_baseline(results, tmp_path: Path, capsys):
    dirs = [str(d) for d, *_ in results.values()]
    junit = tmp_path / "regress.xml"
    code = _run(["regress", "--baseline", str(BASELINE), *dirs, "--junit", str(junit)])
    out = capsys.readouterr().out
    assert code == 0, out
    root = ET.parse(junit).getroot()
    assert int(root.get("failures")) == 0 and int(root.get("tests")) > 50


def test_deliberate_change_is_caught(results, tmp_path: Path, capsys):
    """A perturbed config (pitch inertia +30 %: every Cm derivative scales by 1.3) fails the regression."""
    fid = "f4_doublets"
    if fid not in results:
        pytest.skip("f4_doublets sample flight missing")
    d, log, truth, _ = results[fid]
    cfg = next(c for l, c, _ in sample_flights() if l == log)
    ac = AircraftConfig.from_toml(cfg)
    bad = ac.replace(Iyy_kgm2=ac.Iyy_kgm2 * 1.3, path="")
    bad_cfg = bad.write_toml(tmp_path / "f4_perturbed.toml")
    out = tmp_path / "out"
    assert _run(["identify", str(log), "--aircraft", str(bad_cfg), "--out", str(out), "-q",
                 "--set", "report.figures=false"]) == 0
    capsys.readouterr()
    junit = tmp_path / "j.xml"
    code = _run(["regress", "--baseline", str(BASELINE), str(out / fid), "-q", "--junit", str(junit)])
    text = capsys.readouterr().out
    assert code == 1 and "REGRESSED" in text
    assert "Cm:Cm_alpha" in text and "Cm:Cm_de" in text
    assert "aircraft config differ" in text  # the provenance note says why
    fails = [c.get("name") for c in ET.parse(junit).getroot().iter("testcase") if c.find("failure") is not None]
    assert "Cm_alpha" in fails and "Cm_de" in fails


def test_regress_identifies_logs_first(tmp_path: Path, capsys):
    """Given a log instead of results, regress identifies it (same default settings) and compares."""
    log = REPO / "sample_data" / "b747_lateral.csv"
    cfg = next((c for l, c, _ in sample_flights() if l == log), None)
    if cfg is None:
        pytest.skip("b747_lateral sample flight missing")
    code = _run(["regress", "--baseline", str(BASELINE), str(log), "--aircraft", str(cfg), "-q",
                 "--set", "report.figures=false", "--out", str(tmp_path / "r")])
    text = capsys.readouterr().out
    assert code == 0, text
    assert (tmp_path / "r" / "b747_lateral" / "derivatives.csv").exists()
    assert "settings differ" in text  # figures off: another settings hash, noted, numbers unchanged
