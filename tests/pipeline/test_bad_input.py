"""Bad input on the pipeline and on ``fdtool identify``: one-line messages, exit codes, nothing partial."""

from __future__ import annotations

import dataclasses

from pathlib import Path

import numpy as np
import pytest

from fdtool.cli.main import main
from fdtool.flight import Channel, FlightData
from fdtool.io import write
from fdtool.batch import exit_code, run_batch
from fdtool.pipeline import process_flight
from fdtool.settings import Settings

CFG = """
[aircraft]
name = "Test"
[geometry]
wing_area_m2 = 49.2
span_m = 11.8
chord_m = 4.9
[mass]
mass_kg = 17000.0
Ixx_kgm2 = 3.0e4
Iyy_kgm2 = 1.6e5
Izz_kgm2 = 1.9e5
"""


@pytest.fixture()
def cfg(tmp_path: Path) -> Path:
    p = tmp_path / "ac.toml"
    p.write_text(CFG)
    return p


def _csv(path: Path, names=("q", "alpha", "V", "de")) -> Path:
    t = np.arange(0, 5, 0.02)
    units = {"q": "rad/s", "alpha": "rad", "V": "m/s", "de": "rad"}
    write(FlightData([Channel(n, t, np.sin(t + i), units[n]) for i, n in enumerate(names)]), path)
    return path


def _run(argv: list[str]) -> int:
    with pytest.raises(SystemExit) as e:
        main(argv)
    return int(e.value.code)


def test_unreadable_file_fails_with_reader_error(tmp_path: Path, cfg: Path):
    bad = tmp_path / "broken.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\x00garbage" * 10)
    o = process_flight(bad, cfg, Settings(), tmp_path / "out")
    assert o.status == "failed" and o.error_type == "ReaderError" and o.stage == "read"
    assert "broken.mcap" in o.error and "\n" not in o.error and o.is_input_error
    assert not (tmp_path / "out" / "broken").exists()


def test_missing_channels_named(tmp_path: Path, cfg: Path):
    o = process_flight(_csv(tmp_path / "thin.csv"), cfg, Settings())
    assert o.status == "failed" and o.error_type == "MappingError" and o.stage == "mapping"
    for ch in ("p", "r", "ax", "ay", "az"):
        assert ch in o.error


def test_missing_file(tmp_path: Path, cfg: Path):
    o = process_flight(tmp_path / "nope.csv", cfg, Settings())
    assert o.error_type == "ReaderError" and "no such file" in o.error


def test_exit_codes_of_sets_of_flights(tmp_path: Path, cfg: Path):
    a = process_flight(tmp_path / "nope.csv", cfg)
    b = process_flight(_csv(tmp_path / "thin.csv"), cfg)
    assert exit_code([a, b]) == 2          # nothing could be done: input errors only
    b = dataclasses.replace(b, status="failed", error_type="EstimationError")
    assert exit_code([a, b]) == 1          # a flight failed in the analysis
    b = dataclasses.replace(b, status="ok")
    assert exit_code([a, b]) == 1 and exit_code([b]) == 0


def test_cli_identify_bad_inputs(tmp_path: Path, cfg: Path, capsys):
    out = tmp_path / "out"
    bad = tmp_path / "broken.mcap"
    bad.write_bytes(b"not a log at all")
    thin = _csv(tmp_path / "thin.csv")
    code = _run(["identify", str(bad), str(thin), "--aircraft", str(cfg), "--out", str(out), "-q"])
    err = capsys.readouterr().err
    assert code == 2
    assert "broken" in err and "required channel(s) missing" in err and "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())
    # usage errors
    assert _run(["identify", str(thin), "--aircraft", str(tmp_path / "none.toml"), "--out", str(out)]) == 2
    assert "none.toml" in capsys.readouterr().err
    assert _run(["identify", str(thin), "--aircraft", str(cfg), "--out", str(out), "--segment", "5:2"]) == 2
    assert "END must be after START" in capsys.readouterr().err
    assert _run(["identify", str(thin), "--aircraft", str(cfg), "--out", str(out), "--set", "estimation.nope=1"]) == 2
    assert "nope" in capsys.readouterr().err


def test_cli_identify_json_only_on_stdout(tmp_path: Path, cfg: Path, capsys):
    import json

    code = _run(["identify", str(tmp_path / "nope.csv"), "--aircraft", str(cfg), "--out", str(tmp_path / "o"),
                 "--json"])
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert code == 2 and d["exit_code"] == 2 and d["flights"][0]["error_type"] == "ReaderError"


def test_batch_duplicate_flight_ids_is_usage_error(tmp_path: Path, cfg: Path):
    from fdtool.errors import ConfigError

    (tmp_path / "a").mkdir()
    a1 = _csv(tmp_path / "x.csv")
    a2 = _csv(tmp_path / "a" / "x.csv")
    with pytest.raises(ConfigError, match="both write results"):
        run_batch([a1, a2], cfg, out_dir=tmp_path / "o", campaign=False)


def test_compat_uses_the_best_maneuvers_in_time_order():
    from types import SimpleNamespace as S

    from fdtool.pipeline import compat_segments

    segs = [S(t_start=float(i), rating=r, snr=snr) for i, (r, snr) in
            enumerate([("usable", 50), ("good", 12), ("good", 30), ("usable", 8), ("good", 12)])]
    picked = compat_segments(segs, 3)
    assert [s.t_start for s in picked] == [1.0, 2.0, 4.0]   # the three good ones, in time order
    assert compat_segments(segs, 0) == segs and compat_segments(segs, 9) == segs


def test_folder_of_topic_files_is_one_flight(tmp_path: Path, capsys) -> None:
    """A folder as the input of identify/batch: the merged read of its CSV files (as ``fdtool.read``
    does), hashed as that reader hashes it, never a crash."""
    import shutil

    from fdtool.io import input_sha256, read

    folder = tmp_path / "logs_of_flight"
    folder.mkdir()
    shutil.copy(Path(__file__).resolve().parents[2] / "sample_data" / "b747_lateral.csv", folder)
    out = tmp_path / "out"
    code = _run(["identify", str(folder), "--aircraft", "b747", "--out", str(out), "-q", "--set",
                 "compat.enabled=false", "--set", "report.figures=false", "--method", "ee"])
    assert code == 0, capsys.readouterr().err
    import json

    (res,) = [p for p in out.iterdir()]
    o = json.loads((res / "outcome.json").read_text())
    assert o["status"] == "ok" and o["input_sha256"] == input_sha256(folder) == read(folder).meta["sha256"]


def test_outcome_files_that_are_not_outcomes(tmp_path: Path) -> None:
    from fdtool.errors import ReaderError
    from fdtool.pipeline import FlightOutcome

    for text in ("[1, 2]", "{bad json", '{"timings_s": 3}'):
        (tmp_path / "outcome.json").write_text(text)
        with pytest.raises(ReaderError, match="outcome"):
            FlightOutcome.load(tmp_path)


def test_absurd_flight_length_refused_before_resampling(tmp_path: Path, cfg: Path) -> None:
    """One stray time stamp 500,000 s late would make the analysis grid 5·10^7 samples
    (gigabytes): the flight fails with a message naming the length and the rate.  (A stamp more
    than 10 days from the rest is dropped by the readers already: fdtool.io._common.time_base.)"""
    t = np.arange(0, 5, 0.01)
    t_bad = np.append(t, 5.0e5)
    names = ("p", "q", "r", "ax", "ay", "az", "V", "alpha", "de")
    units = {"p": "rad/s", "q": "rad/s", "r": "rad/s", "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2", "V": "m/s",
             "alpha": "rad", "de": "rad"}
    chans = [Channel(n, t_bad if n == "q" else t, np.sin(t_bad if n == "q" else t) + 100.0 * (n == "V"), units[n])
             for n in names]
    log = write(FlightData(chans), tmp_path / "stray.csv")
    o = process_flight(log, cfg, Settings(), tmp_path / "out")
    assert o.status == "failed" and o.error_type == "ReaderError" and o.is_input_error
    assert "samples, more than the 2e+07 an analysis takes" in o.error and "stray.csv" in o.error
    assert not (tmp_path / "out" / "stray").exists()
