"""``run_batch`` / ``fdtool batch``: isolation, resumption, same numbers as one-by-one, campaign outputs, Dask."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from fdtool.cli.main import main
from fdtool.batch import run_batch
from fdtool.pipeline import process_flight
from fdtool.settings import Settings

N_GOOD = 19
CFG = Path(__file__).resolve().parents[2] / "configs" / "f4.toml"
#: quick analysis: no compat (its own tests cover it), no figures (the report tests cover them)
FAST = {"compat.enabled": False, "report.figures": False}


def _simulate(folder: Path, n: int) -> list[Path]:
    from fdtool.io import write
    from fdtool.sim.sensors import SensorSpec
    from fdtool.sim.simulate import simulate_flight

    # seed 000's range noise convention, as these flights were made before the simulator's default
    # became the trim-relative excitation: with it one of the 19 aileron doublets (seed 111) rates
    # poor and its flight has fewer parameters, which the one-row-per-parameter check below would
    # take for a campaign-table fault
    noise = SensorSpec(noise_level=0.03, noise_scale="range")
    spec = "de:doublet@2,width=1,amp=2;da:doublet@8,width=1,amp=3;dr:doublet@13,width=1,amp=3"
    out = []
    for i in range(n):
        r = simulate_flight(CFG, spec, 18.0, dt=0.04, fidelity="linear", noise=noise, seed=100 + i,
                            flight_id=f"camp_{i:02d}")
        out.append(write(r.flight, folder / f"camp_{i:02d}.csv"))
    return out


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> tuple[list[Path], Path]:
    d = tmp_path_factory.mktemp("campaign_logs")
    logs = _simulate(d, N_GOOD)
    bad = d / "camp_99.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 4)  # MCAP magic, then garbage
    return logs + [bad], bad


@pytest.fixture(scope="module")
def batch_run(campaign, tmp_path_factory):
    logs, bad = campaign
    out = tmp_path_factory.mktemp("campaign_out")
    settings = Settings.from_toml(None, FAST)
    res = run_batch(logs, CFG, settings, out, jobs=2)
    return res, out, settings


def test_failure_is_isolated(batch_run, campaign):
    res, out, _ = batch_run
    assert res.n_ok == N_GOOD and res.n_failed == 1 and res.exit_code == 1
    failed = [o for o in res.outcomes if o.status == "failed"][0]
    assert failed.flight_id == "camp_99" and failed.error_type == "ReaderError" and "camp_99.mcap" in failed.error
    assert sorted(p.name for p in out.iterdir() if p.is_dir() and p.name.startswith("camp")) == \
        [f"camp_{i:02d}" for i in range(N_GOOD)]  # nothing for the corrupt file
    assert [o.flight_id for o in res.outcomes] == [p.name.split(".")[0] for p in campaign[0]]  # input order


def test_campaign_outputs(batch_run):
    res, out, _ = batch_run
    s = pd.read_csv(out / "summary.csv")
    assert set(s["flight_id"]) == {f"camp_{i:02d}" for i in range(N_GOOD)} | {"camp_99"}
    per = s[s.status == "ok"].groupby("flight_id").size()
    assert (per == per.iloc[0]).all() and per.iloc[0] > 10  # one row per flight and parameter
    bad = s[s.flight_id == "camp_99"]
    assert len(bad) == 1 and bad["status"].iloc[0] == "failed" and "camp_99" in bad["error"].iloc[0]
    html = (out / "campaign.html").read_text()
    assert 'href="camp_00/report.html"' in html and "camp_99" in html
    assert (out / "figures" / "Cm_Cm_q.png").exists()
    j = json.loads((out / "campaign.json").read_text())
    assert len(j["flights"]) == N_GOOD + 1
    html5lib = pytest.importorskip("html5lib")
    html5lib.HTMLParser(strict=True).parse(html)


def test_rerun_skips_done_flights(batch_run, campaign):
    res, out, settings = batch_run
    logs, _ = campaign
    stamp = {p: (out / p / "outcome.json").stat().st_mtime_ns for p in ("camp_00", "camp_05")}
    again = run_batch(logs, CFG, settings, out, jobs=1)
    assert again.n_skipped == N_GOOD and again.n_failed == 1 and again.n_ok == 0
    assert all((out / p / "outcome.json").stat().st_mtime_ns == t for p, t in stamp.items())
    # other settings: not up to date, and the old results are not replaced without overwrite
    other = Settings.from_toml(None, {**FAST, "estimation.methods": ["ee"]})
    changed = run_batch(logs[:2], CFG, other, out, jobs=1, campaign=False)
    assert changed.n_failed == 2 and all(o.error_type == "OutputExistsError" for o in changed.outcomes)


def test_same_numbers_as_one_by_one(batch_run, campaign, tmp_path: Path):
    res, out, settings = batch_run
    logs, _ = campaign
    for log in logs[:4]:
        o = process_flight(log, CFG, settings, tmp_path)
        assert o.status == "ok"
        for f in ("derivatives.csv", "derivatives.json", "maneuvers.csv"):
            assert (tmp_path / o.flight_id / f).read_bytes() == (out / o.flight_id / f).read_bytes()


def test_cli_batch(campaign, tmp_path: Path, capsys):
    logs, bad = campaign
    sel = [str(logs[0]), str(logs[1]), str(bad)]
    with pytest.raises(SystemExit) as e:
        main(["batch", *sel, "--aircraft", str(CFG), "--out", str(tmp_path), "--json",
              "--set", "compat.enabled=false", "--set", "report.figures=false"])
    d = json.loads(capsys.readouterr().out)
    assert e.value.code == 1 and d["exit_code"] == 1
    assert [f["status"] for f in d["flights"]] == ["ok", "ok", "failed"]
    with pytest.raises(SystemExit) as e:
        main(["batch", *sel[:2], "--aircraft", str(CFG), "--out", str(tmp_path),
              "--set", "compat.enabled=false", "--set", "report.figures=false"])
    cap = capsys.readouterr()
    assert e.value.code == 0 and "2 up to date" in cap.out
    with pytest.raises(SystemExit) as e:
        main(["batch", sel[0], "--aircraft", str(CFG), "--out", str(tmp_path), "--scheduler", "tcp://x:1"])
    assert e.value.code == 2 and "--executor dask" in capsys.readouterr().err


def test_dask_backend_gives_the_same_results(batch_run, campaign, tmp_path: Path):
    pytest.importorskip("distributed")
    res, out, settings = batch_run
    logs, bad = campaign
    d = run_batch(logs[:3] + [bad], CFG, settings, tmp_path, jobs=2, executor="dask", campaign=False)
    assert d.n_ok == 3 and d.n_failed == 1
    for log in logs[:3]:
        fid = log.name.split(".")[0]
        assert (tmp_path / fid / "derivatives.csv").read_bytes() == (out / fid / "derivatives.csv").read_bytes()
