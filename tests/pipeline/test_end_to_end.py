"""End to end on the bundled sample flights: files, truth recovery, HTML validity, screenshot."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fdtool.report import FLIGHT_FILES
from fdtool.report.truth import comparable_truth

#: regressors whose derivatives the sample truth files hold (nondimensional, fdtool names)
_NONDIM = re.compile(r"^(CX|CY|CZ|CL|CD|Cl|Cm|Cn)_(alpha|beta|p|q|r|de|da|dr|de_left|de_right|u|alphadot)$")


def test_every_file_written(identified):
    for fid, (d, log, truth, code) in identified.items():
        assert code == 0, f"{fid}: exit {code}"
        for f in FLIGHT_FILES:
            assert (d / f).is_file(), f"{fid}: {f} missing"
        figs = {p.name for p in (d / "figures").glob("*.png")}
        assert "timeline.png" in figs and any(f.startswith("estimates_") for f in figs)
        assert any(f.startswith("fit_") for f in figs)
        oc = json.loads((d / "outcome.json").read_text())
        assert oc["status"] == "ok" and len(oc["input_sha256"]) == 64 and oc["settings_hash"]
        assert oc["command_line"].startswith("fdtool identify") and oc["fdtool_version"]
        cols = pd.read_csv(d / "derivatives.csv").columns
        for c in ("model", "parameter", "value", "stderr", "stderr_conventional", "ci_low", "ci_high",
                  "confidence", "method", "unit", "r2"):
            assert c in cols
        assert not list(d.parent.glob(".*.tmp")), "temporary folders left behind"


def _poorly_determined(d: Path) -> set[str]:
    """Parameters the pipeline's own warnings call poorly determined or collinear."""
    warnings = json.loads((d / "outcome.json").read_text())["warnings"]
    return {m for w in warnings for m in re.findall(r"\b([A-Z][A-Za-z]*_[A-Za-z_]+)\b", w)
            if re.search(r"poorly determined|collinear|not determined|no content", w)}


#: known disagreements beyond 4σ on the bundled sample flights, by flight: parameter -> reason.
#: Each is a measured property of the simulated flight, not a stage defect: regression methods (equation
#: error, frequency domain) cannot see unmeasured process noise; a filter-error method would be needed.
_GUST = ("light Dryden turbulence: the gust roll rate p_g (MIL-F-8785C form, checked; sigma 4.5 deg/s against "
         "8.5 deg/s of measured p on this 2.9 m-span UAV at 100 m) enters the aerodynamics as p - p_g but not the "
         "measured p: unmeasured process noise that the roll response correlates with the regressors, a bias no "
         "standard error covers. Same simulation with p_g zeroed (linear gusts kept): every lateral derivative "
         "within 2.5 sigma; with only p_g kept: Cl_p 8 sigma off. Over 4 other seeds Cl_p is +7.6..+11.9 sigma, "
         "Cn_p -3.2..-9.6 sigma, Cl_da, Cl_dr -2.3..-8.1 sigma (always the same sign)")
KNOWN = {
    "uav_multisine": {p: _GUST for p in ("Cl_p", "Cl_da", "Cl_dr", "Cn_p")},
}


def _sample_ids() -> list[str]:
    from tests.pipeline.conftest import sample_flights

    return [log.name.split(".")[0] for log, _, _ in sample_flights()]


def _truth_after_failure(truth: dict) -> dict:
    """The truth of a failure flight as it holds after the (last) failure: its post-failure derivatives."""
    post = dict(truth)
    post["derivatives"] = dict(truth["failures"][-1]["derivatives_post"])
    post["failures"] = []
    return post


def _chord(fid: str) -> float | None:
    """The chord of the flight's aircraft config (for the truth's α̇ folding), m."""
    from fdtool.aircraft import AircraftConfig
    from tests.pipeline.conftest import sample_flights

    cfg = {log.name.split(".")[0]: c for log, c, _ in sample_flights()}.get(fid)
    return AircraftConfig.from_toml(cfg).chord_m if cfg else None


def _check_truth(fid: str, d: Path, truth: dict, known: dict[str, str], chord_m: float | None = None) -> None:
    tab = pd.read_csv(d / "derivatives.csv")
    true = comparable_truth(truth, tab["parameter"], chord_m)
    poor = _poorly_determined(d)
    checked, inside, bad = 0, 0, []
    for rec in tab.to_dict(orient="records"):
        p = rec["parameter"]
        if not _NONDIM.match(p) or p not in true or true[p] is None or p in poor or p in known:
            continue
        checked += 1
        t = float(true[p])
        inside += rec["ci_low"] <= t <= rec["ci_high"]
        if abs(rec["value"] - t) > 4 * rec["stderr"]:
            bad.append(f"{rec['model']}/{rec['method']} {p}: {rec['value']:.4g} ± {rec['stderr']:.2g}, truth {t:.4g}")
    assert checked >= 5, f"{fid}: only {checked} derivatives compared with the truth"
    assert not bad, f"{fid} ({inside}/{checked} inside their 95 % interval): " + "; ".join(bad)


@pytest.mark.parametrize("fid", _sample_ids())
def test_estimates_agree_with_truth(identified, identified_with_settings, fid):
    """Every nondimensional derivative of the truth file is within 4σ of its estimate (the design's
    truth-recovery criterion), unless the pipeline reported it as poorly determined or it is a
    known disagreement listed in KNOWN.

    A flight with a mid-flight failure is checked as an engineer would analyse it: with its own
    analysis settings (``configs/<flight id>.toml``: the flight after the failure, the stabilator
    sides as separate regressors) against the truth's post-failure derivatives."""
    d, log, truth, code = identified[fid]
    chord = _chord(fid)
    if truth.get("failures"):
        chord = None  # the truth's dimensional α̇ row is the one before the failure
        assert fid in identified_with_settings, \
            f"{fid}: a failure flight needs its analysis settings configs/{fid}.toml (post-failure split models)"
        d, log, truth, code = identified_with_settings[fid]
        assert code == 0, f"{fid} with configs/{fid}.toml: exit {code}"
        truth = _truth_after_failure(truth)
        fitted = set(pd.read_csv(d / "derivatives.csv")["parameter"])
        assert {"Cm_de_right", "CL_de_right", "Cl_de_right"} <= fitted, "the split models were not fitted"
    _check_truth(fid, d, truth, KNOWN.get(fid, {}), chord)


def test_identical_tables_on_rerun(identified, tmp_path: Path):
    from fdtool.cli.main import main
    from tests.pipeline.conftest import sample_flights

    log, cfg, _ = sample_flights()[0]
    fid = log.name.split(".")[0]
    with pytest.raises(SystemExit) as e:
        main(["identify", str(log), "--aircraft", str(cfg), "--out", str(tmp_path), "-q"])
    assert e.value.code == 0
    first = identified[fid][0]
    for f in ("derivatives.csv", "derivatives.json", "derivatives.md", "maneuvers.csv", "compat.json"):
        assert (tmp_path / fid / f).read_bytes() == (first / f).read_bytes(), f
    figs = sorted(p.name for p in (first / "figures").glob("*.png"))
    for f in figs:  # the figures too: no timestamps, same pixels
        assert (tmp_path / fid / "figures" / f).read_bytes() == (first / "figures" / f).read_bytes(), f


def test_report_is_valid_html(identified):
    html5lib = pytest.importorskip("html5lib")
    for fid, (d, *_rest) in identified.items():
        html = (d / "report.html").read_text()
        html5lib.HTMLParser(strict=True).parse(html)
        assert html.count("data:image/png;base64,") >= 3
        assert "src=\"http" not in html and "<link" not in html  # self-contained, offline


@pytest.mark.skipif(not Path("/usr/bin/chromium").exists() and not shutil.which("chromium"),
                    reason="chromium not installed")
def test_report_screenshot(identified, tmp_path: Path):
    d = next(iter(identified.values()))[0]
    shot = tmp_path / "report.png"
    exe = shutil.which("chromium") or "/usr/bin/chromium"
    p = subprocess.run([exe, "--headless", "--disable-gpu", "--no-sandbox", f"--screenshot={shot}",
                        "--window-size=1200,4000", (d / "report.html").as_uri()],
                       capture_output=True, text=True, timeout=180)
    assert p.returncode == 0, p.stderr[-2000:]
    assert shot.read_bytes().startswith(b"\x89PNG")


def test_existing_results_not_overwritten(identified, capsys):
    from fdtool.cli.main import main

    fid, (d, log, truth, _) = next(iter(identified.items()))
    before = (d / "derivatives.csv").read_bytes()
    cfg = json.loads((d / "outcome.json").read_text())
    from tests.pipeline.conftest import sample_flights

    cfgp = next(c for l, c, _ in sample_flights() if l == log)
    with pytest.raises(SystemExit) as e:
        main(["identify", str(log), "--aircraft", str(cfgp), "--out", str(d.parent), "-q"])
    assert e.value.code == 2 and "--overwrite" in capsys.readouterr().err
    assert (d / "derivatives.csv").read_bytes() == before and cfg["status"] == "ok"


def test_unreadable_and_no_maneuver_among_good(samples, tmp_path: Path, capsys):
    """One good flight, one corrupt file and one without any maneuver: exit 1, the good one written, nothing else."""
    import fdtool
    from fdtool.cli.main import main

    log, cfg, truth = samples[0]
    corrupt = tmp_path / "corrupt.mcap"
    corrupt.write_bytes(log.read_bytes()[: 3000])
    # the trim before the first maneuver of the sample flight: no maneuver at all
    t0 = min(m["t_start"] for m in truth.get("maneuvers", [{"t_start": 4.0}]))
    quiet = fdtool.read(log).slice(0.0, max(2.0, t0 - 0.5))
    calm = fdtool.io.write(quiet, tmp_path / "calm.csv")
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as e:
        main(["identify", str(log), str(corrupt), str(calm), "--aircraft", str(cfg), "--out", str(out),
              "--set", "report.figures=false"])
    err = capsys.readouterr().err
    assert e.value.code == 1
    assert "corrupt" in err and "calm" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == [log.name.split(".")[0]]
    assert (out / log.name.split(".")[0] / "report.html").exists()


def test_python_api(samples):
    import fdtool

    log, cfg, truth = samples[0]
    o = fdtool.identify(log, aircraft=cfg, estimation__methods=("ee",), compat__enabled=False)
    assert o.status == "ok" and o.results and all(r.method == "ee" for r in o.results)
    assert o.flight is not None and o.segments and np.isfinite(o.table()["value"]).all()
    with pytest.raises(fdtool.ReaderError):
        fdtool.identify(log.with_name("does_not_exist.mcap"), aircraft=cfg)


def test_interrupted_report_leaves_nothing(samples, tmp_path: Path, monkeypatch):
    """A failure (or Ctrl-C) while the outputs are written leaves no flight folder and no temporary one."""
    import fdtool.report as rep
    from fdtool.pipeline import process_flight
    from fdtool.settings import Settings

    log, cfg, _ = samples[0]
    real = rep.write_outcome

    def boom(outcome, folder):
        (Path(folder) / "derivatives.csv").read_text()  # the tables are already there...
        raise KeyboardInterrupt  # ...when the run is interrupted

    monkeypatch.setattr(rep, "write_outcome", boom)
    with pytest.raises(KeyboardInterrupt):
        process_flight(log, cfg, Settings.from_toml(None, {"report.figures": False, "compat.enabled": False}),
                       tmp_path)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setattr(rep, "write_outcome", real)
