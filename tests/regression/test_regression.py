"""Baselines, comparisons, JUnit XML and the baseline/regress commands on results folders."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from fdtool.cli.main import main
from fdtool.errors import ConfigError, FdtoolError, ReaderError
from fdtool.pipeline import FlightOutcome
from fdtool.regression import (
    BaselineMismatchError,
    Tolerances,
    compare,
    junit_xml,
    load_baseline,
    load_results,
    make_baseline,
    write_baseline,
)
from fdtool.report import write_flight_outputs
from fdtool.settings import Settings

from ..report._results import ols_result
from ..report.test_report import _aircraft


def _results_dir(root: Path, fid: str = "f1", scale: float = 1.0, sha: str = "a" * 64,
                 aircraft: str = "Test", seed: int = 0) -> Path:
    rs = [ols_result(seed=seed, scale=scale), ols_result(method="fd", seed=seed + 1, scale=scale)]
    o = FlightOutcome(flight_id=fid, input_path=f"/data/{fid}.mcap", status="ok", settings_hash="s1",
                      input_sha256=sha, aircraft=aircraft, aircraft_sha256="ac1", results=tuple(rs))
    d = root / fid
    write_flight_outputs(o, d, Settings.from_dict({"report": {"figures": False, "html": False}}), _aircraft())
    return d


def _run(argv: list[str]) -> int:
    with pytest.raises(SystemExit) as e:
        main(argv)
    return int(e.value.code)


def test_unchanged_results_pass(tmp_path: Path):
    d = _results_dir(tmp_path / "r")
    base = make_baseline(load_results([tmp_path / "r"]))
    rep = compare(base, load_results([d]))
    assert rep.passed and rep.exit_code == 0 and len(rep.rows) == 8
    assert all(r["delta"] == 0 for r in rep.rows)


def test_real_change_fails_with_table(tmp_path: Path):
    base = make_baseline(load_results([_results_dir(tmp_path / "a")]))
    changed = load_results([_results_dir(tmp_path / "b", scale=1.3)])
    rep = compare(base, changed, Tolerances(sigma=3.0))
    assert not rep.passed and rep.exit_code == 1
    moved = {(r["method"], r["parameter"]) for r in rep.failures}
    assert ("ee", "Cm_q") in moved and ("fd", "Cm_q") in moved
    text = rep.format_table(only_failures=True)
    assert "Cm:Cm_q" in text and "FAIL" in text and "regressed" in text
    # a relative tolerance larger than the change lets it pass when both must be exceeded
    assert compare(base, changed, Tolerances(sigma=3.0, rel=0.5)).passed
    # a per-parameter override is used for that parameter only
    tol = Tolerances(sigma=3.0, overrides={"Cm_q": {"sigma": 1e9}, "Cm.fd.Cm_alpha": {"sigma": 1e9},
                                           "Cm_alpha": {"sigma": 1e9}, "Cm_de": {"sigma": 1e9}, "Cm_0": {"sigma": 1e9}})
    assert compare(base, changed, tol).passed


def test_structure_change_and_failed_flight(tmp_path: Path):
    base = make_baseline(load_results([_results_dir(tmp_path / "a")]))
    base["flights"]["f1"]["parameters"] = base["flights"]["f1"]["parameters"][1:] + [
        {"model": "Cm", "method": "ee", "parameter": "Cm_u", "value": 0.1, "stderr": 0.01, "unit": ""}]
    rep = compare(base, load_results([tmp_path / "a"]))
    st = {(r["method"], r["parameter"]): r["status"] for r in rep.rows}
    assert st[("ee", "Cm_u")] == "missing" and st[("ee", "Cm_alpha")] == "new" and rep.exit_code == 1


def test_mismatched_input_or_aircraft_is_usage_error(tmp_path: Path):
    base = make_baseline(load_results([_results_dir(tmp_path / "a")]))
    with pytest.raises(BaselineMismatchError, match="different input file"):
        compare(base, load_results([_results_dir(tmp_path / "b", sha="b" * 64)]))
    with pytest.raises(BaselineMismatchError, match="aircraft"):
        compare(base, load_results([_results_dir(tmp_path / "c", aircraft="Other")]))
    with pytest.raises(BaselineMismatchError, match="no baseline for flight 'f2'"):
        compare(base, load_results([_results_dir(tmp_path / "d", fid="f2")]))


def test_junit_parses(tmp_path: Path):
    base = make_baseline(load_results([_results_dir(tmp_path / "a")]))
    rep = compare(base, load_results([_results_dir(tmp_path / "b", scale=1.3)]), Tolerances(sigma=3.0))
    root = ET.fromstring(junit_xml(rep))
    assert root.tag == "testsuites" and int(root.get("tests")) == 8
    cases = root.findall(".//testcase")
    assert len(cases) == 8
    failed = [c for c in cases if c.find("failure") is not None]
    assert len(failed) == len(rep.failures) == int(root.get("failures")) > 0
    assert "combined σ" in failed[0].find("failure").get("message")


def test_tolerance_file_and_bad_values(tmp_path: Path):
    f = tmp_path / "tol.toml"
    f.write_text('[default]\nsigma = 2.0\nrel = 0.1\n[parameters]\nCm_q = { sigma = 5.0 }\n"Cm.fd.Cm_de" = { rel = 0.5 }\n')
    t = Tolerances.from_toml(f)
    assert t.for_param("Cm", "ee", "Cm_q") == (5.0, 0.1)
    assert t.for_param("Cm", "fd", "Cm_de") == (2.0, 0.5)
    assert Tolerances.from_toml(f, sigma=1.0).for_param("Cm", "ee", "Cm_alpha") == (1.0, 0.1)
    f.write_text("[default]\nsigma = -1\n")
    with pytest.raises(ConfigError, match="non-negative"):
        Tolerances.from_toml(f)
    f.write_text("[default]\nsgima = 1\n")
    with pytest.raises(ConfigError, match="sgima"):
        Tolerances.from_toml(f)


def test_write_baseline_needs_update_and_reports_changes(tmp_path: Path):
    a = _results_dir(tmp_path / "a")
    out = tmp_path / "base.json"
    write_baseline([a], out)
    assert load_baseline(out)["flights"]["f1"]["input_sha256"] == "a" * 64
    with pytest.raises(FdtoolError, match="--update"):
        write_baseline([a], out)
    b = _results_dir(tmp_path / "b", scale=1.3)
    _, changes = write_baseline([b], out, update=True)
    assert any("Cm.ee.Cm_q" in c and "->" in c for c in changes)
    (tmp_path / "junk.json").write_text("{}")
    with pytest.raises(ReaderError, match="not an fdtool baseline"):
        load_baseline(tmp_path / "junk.json")


def test_cli_baseline_and_regress(tmp_path: Path, capsys):
    a = _results_dir(tmp_path / "a")
    base = tmp_path / "base.json"
    main(["baseline", str(a), "--out", str(base)])
    assert base.exists()
    assert _run(["baseline", str(a), "--out", str(base)]) == 2
    capsys.readouterr()
    junit = tmp_path / "j.xml"
    assert _run(["regress", "--baseline", str(base), str(a), "--junit", str(junit)]) == 0
    assert "PASSED" in capsys.readouterr().out
    ET.parse(junit)
    b = _results_dir(tmp_path / "b", scale=1.3)
    assert _run(["regress", "--baseline", str(base), str(b), "--tolerance-sigma", "3"]) == 1
    out = capsys.readouterr().out
    assert "REGRESSED" in out and "Cm:Cm_q" in out
    assert _run(["regress", "--baseline", str(base), str(b), "--json"]) == 1
    d = json.loads(capsys.readouterr().out)
    assert d["passed"] is False and d["n_failed"] > 0
    # JUnit file exists: not overwritten silently
    assert _run(["regress", "--baseline", str(base), str(a), "--junit", str(junit)]) == 2
    assert "--overwrite" in capsys.readouterr().err
    c = _results_dir(tmp_path / "c", sha="c" * 64)
    assert _run(["regress", "--baseline", str(base), str(c)]) == 2
    assert "different input file" in capsys.readouterr().err
    assert _run(["regress", "--baseline", str(tmp_path / "nope.json"), str(a)]) == 2
    # a log without --aircraft
    log = tmp_path / "x.csv"
    log.write_text("time [s],q [rad/s]\n0,0\n")
    assert _run(["regress", "--baseline", str(base), str(log)]) == 2
    assert "--aircraft" in capsys.readouterr().err
