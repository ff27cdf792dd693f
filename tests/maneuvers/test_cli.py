"""``fdtool maneuvers``, the ``--segment`` option, the outputs and the timeline figure."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import click
import pytest
from click.testing import CliRunner

from fdtool.cli.main import main
from fdtool.cli.options import parse_segment, parse_segments, segment_option
from fdtool.errors import ConfigError
from fdtool.io import write
from fdtool.maneuvers import detect_maneuvers
from fdtool.pipeline import process_flight
from fdtool.report.tables import maneuvers_json
from fdtool.plotting.maneuvers import plot_maneuvers
from fdtool.settings import Settings

from .simflight import aircraft, make_flight

SPEC = "de:doublet@10,width=1,amp=2;da:doublet@30,width=1.5,amp=8"


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    d = tmp_path_factory.mktemp("log")
    sf = make_flight(SPEC, 50.0, seed=1)
    return write(sf.flight, d / "flight.csv")


def _run(args, capsys):
    code = 0
    try:
        main(args)
    except SystemExit as e:  # main() exits only on errors
        code = e.code
    out = capsys.readouterr()
    return code, out.out, out.err


def test_parse_segment():
    assert parse_segment("12.5:30") == (12.5, 30.0)
    assert parse_segment(" 0:1e1 ") == (0.0, 10.0)
    assert parse_segments(["1:2", "3:4"]) == ((1.0, 2.0), (3.0, 4.0))
    for bad, msg in [("12-30", "START:END"), ("a:b", "START:END"), ("30:12", "END must be after START"),
                     ("1:inf", "finite"), ("5", "START:END")]:
        with pytest.raises(ConfigError, match=msg):
            parse_segment(bad)


def test_segment_option_in_a_command():
    @click.command()
    @segment_option
    def cmd(segment):
        click.echo(repr(segment))

    r = CliRunner().invoke(cmd, ["--segment", "1:2", "--segment", "3.5:4"])
    assert r.exit_code == 0 and r.output.strip() == "((1.0, 2.0), (3.5, 4.0))"
    assert CliRunner().invoke(cmd, []).output.strip() == "()"
    r = CliRunner().invoke(cmd, ["--segment", "4:3"])
    assert r.exit_code == 2 and "--segment" in r.output and "END must be after START" in r.output


def test_cli_writes_tables_and_figure(log, configs_dir, tmp_path, capsys):
    out = tmp_path / "out"
    code, text, err = _run(["maneuvers", str(log), "--aircraft", str(configs_dir / "f4.toml"), "--out", str(out)], capsys)
    assert code == 0, err
    assert "2 maneuver(s)" in text and "doublet" in text and "longitudinal" in text and "lateral" in text
    rows = list(csv.DictReader(open(out / "maneuvers.csv")))
    assert [r["axis"] for r in rows] == ["longitudinal", "lateral"]
    for r in rows:
        assert {"t_start", "t_end", "axis", "kind", "rating", "snr", "max_corr", "dominant_freq_hz"} <= set(r)
    assert float(rows[0]["t_start"]) == pytest.approx(10.0, abs=0.1)
    doc = json.load(open(out / "maneuvers.json"))
    assert doc["provenance"]["settings_hash"] == Settings().hash() and len(doc["provenance"]["input_sha256"]) == 64
    assert [s["kind"] for s in doc["segments"]] == ["doublet", "doublet"]
    assert "Cm_de" in doc["segments"][0]["predicted_stderr"]
    assert (out / "figures" / "timeline.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.load(open(out / "outcome.json"))["last_stage"] == "maneuvers"
    # never overwritten silently
    before = (out / "maneuvers.csv").read_bytes()
    code, _, err = _run(["maneuvers", str(log), "-a", str(configs_dir / "f4.toml"), "-o", str(out)], capsys)
    assert code == 2 and "exists" in err and "--overwrite" in err and "Traceback" not in err
    assert (out / "maneuvers.csv").read_bytes() == before
    # manual segments replace detection
    code, text, err = _run(["maneuvers", str(log), "-a", str(configs_dir / "f4.toml"), "-o", str(out), "--overwrite",
                            "--segment", "9:13"], capsys)
    assert code == 0, err
    rows = list(csv.DictReader(open(out / "maneuvers.csv")))
    assert len(rows) == 1 and rows[0]["kind"] == "manual" and float(rows[0]["t_end"]) == pytest.approx(13.0, abs=0.05)


def test_cli_settings_file(log, configs_dir, tmp_path, capsys):
    st = tmp_path / "s.toml"
    st.write_text("[maneuvers]\nsegments = [[29.0, 34.0]]\n")
    code, text, err = _run(["maneuvers", str(log), "-a", str(configs_dir / "f4.toml"), "-o", str(tmp_path / "o"),
                            "--settings", str(st)], capsys)
    assert code == 0, err
    assert "manual" in text and "lateral" in text
    bad = tmp_path / "bad.toml"
    bad.write_text("[maneuvers]\nwindow_sec = 3\n")
    code, _, err = _run(["maneuvers", str(log), "-a", str(configs_dir / "f4.toml"), "-o", str(tmp_path / "o2"),
                         "--settings", str(bad)], capsys)
    assert code == 2 and "window_sec" in err and not (tmp_path / "o2").exists()


def test_cli_bad_input(log, configs_dir, tmp_path, capsys):
    ac = str(configs_dir / "f4.toml")
    code, _, err = _run(["maneuvers", str(tmp_path / "missing.csv"), "-a", ac, "-o", str(tmp_path / "o")], capsys)
    assert code == 2 and "missing.csv" in err and "Traceback" not in err
    code, _, err = _run(["maneuvers", str(log), "-a", str(tmp_path / "nope.toml"), "-o", str(tmp_path / "o")], capsys)
    assert code == 2 and "nope.toml" in err
    code, _, err = _run(["maneuvers", str(log), "-a", ac, "-o", str(tmp_path / "o"), "--segment", "13:9"], capsys)
    assert code == 2 and "--segment" in err
    code, _, err = _run(["maneuvers", str(log), "-a", ac, "-o", str(tmp_path / "o"), "--segment", "500:600"], capsys)
    assert code == 2 and "outside the flight" in err
    # a log without control channels: one line naming the problem, nothing written
    sf = make_flight("", 20.0, seed=2)
    nocontrols = write(sf.flight.drop(["de", "da", "dr"]), tmp_path / "nc.csv")
    code, _, err = _run(["maneuvers", str(nocontrols), "-a", ac, "-o", str(tmp_path / "o3")], capsys)
    assert code == 2 and "control" in err and not (tmp_path / "o3").exists()
    # truncated file
    trunc = tmp_path / "trunc.csv"
    trunc.write_bytes(log.read_bytes()[:300])
    code, _, err = _run(["maneuvers", str(trunc), "-a", ac, "-o", str(tmp_path / "o4")], capsys)
    assert code == 2 and "Traceback" not in err


def test_pipeline_stops_after_maneuvers(log, configs_dir, tmp_path):
    ac = configs_dir / "f4.toml"
    o = process_flight(log, ac, stop_after="maneuvers")
    assert o.ok and o.out_dir == "" and len(o.segments) == 2 and o.flight.is_uniform and o.results == ()
    assert o.compat is None and "compat" not in o.timings and "estimation" not in o.timings
    quick = Settings.from_dict({"report": {"figures": False}})
    o = process_flight(log, ac, quick, stop_after="maneuvers", dest=tmp_path / "m")
    assert o.ok and sorted(p.name for p in (tmp_path / "m").iterdir()) == ["maneuvers.csv", "maneuvers.json",
                                                                           "outcome.json"]
    again = process_flight(log, ac, quick, stop_after="maneuvers", dest=tmp_path / "m")
    assert again.status == "failed" and again.error_type == "OutputExistsError" and "--overwrite" in again.error
    # an empty result still makes a valid file
    doc = json.loads(maneuvers_json([], o.flight, o.flight_id, {}, Settings()))
    assert doc["segments"] == [] and doc["rate_hz"] == pytest.approx(50.0)


def test_plot_maneuvers_returns_figure():
    import matplotlib.pyplot as plt

    sf = make_flight(SPEC, 50.0, seed=1)
    segs = detect_maneuvers(sf.flight, aircraft())
    fig = plot_maneuvers(segs, sf.flight)
    assert len(fig.axes) >= 2
    titles = [a.get_title(loc="left") for a in fig.axes]
    assert "longitudinal: 1 maneuver(s)" in titles and "lateral: 1 maneuver(s)" in titles
    plt.close(fig)
    f2, ax = plt.subplots()
    assert plot_maneuvers([s.to_dict() for s in segs], sf.flight, ax=ax) is f2
    plt.close(f2)


def test_help_lists_command():
    r = subprocess.run([sys.executable, "-m", "fdtool", "maneuvers", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "--segment" in r.stdout and "--overwrite" in r.stdout
