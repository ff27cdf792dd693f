"""The folder rule (fdtool.io.inputs): one flight of topic files vs a folder of flights; globs; missing inputs."""

from __future__ import annotations

from pathlib import Path

import pytest

from fdtool.errors import ReaderError
from fdtool.io.inputs import csv_time_span, flight_inputs, folder_is_one_flight

T0_NS = 1_531_943_810_820_000_000  # an epoch clock (ALFA's start)


def _topic(path: Path, t0_ns: int, n: int = 20, dt_ns: int = 100_000_000, field: str = "field.data") -> Path:
    rows = [f"%time,{field}"] + [f"{t0_ns + i * dt_ns},{i * 0.1}" for i in range(n)]
    path.write_text("\n".join(rows) + "\n")
    return path


def _relative(path: Path, n: int = 20) -> Path:
    path.write_text("time [s],q [rad/s]\n" + "".join(f"{i * 0.02},{i}\n" for i in range(n)))
    return path


def test_topic_files_sharing_an_epoch_clock_are_one_flight(tmp_path: Path) -> None:
    d = tmp_path / "flight"
    d.mkdir()
    _topic(d / "run-imu.csv", T0_NS)
    _topic(d / "run-rc.csv", T0_NS + 500_000_000, field="field.channels0")
    (d / "notes.txt.md").write_text("not a log")
    assert csv_time_span(d / "run-imu.csv") == (T0_NS, T0_NS + 19 * 100_000_000)
    assert folder_is_one_flight(d)
    assert flight_inputs([d]) == [d]
    # overridable: each file its own flight
    assert flight_inputs([d], flight_per_file=True) == [d / "run-imu.csv", d / "run-rc.csv"]


def test_files_with_own_clocks_are_a_folder_of_flights(tmp_path: Path) -> None:
    d = tmp_path / "flights"
    d.mkdir()
    logs = [_relative(d / f"sim_{i}.csv") for i in range(3)]
    (d / "sim_0.csv.truth.json").write_text("{}")  # the simulator's truth: not a log
    assert not folder_is_one_flight(d)
    assert flight_inputs([d]) == logs
    assert flight_inputs([d], flight_per_file=False) == [d]
    # epoch clocks that do not overlap: two recordings, not one
    e = tmp_path / "two"
    e.mkdir()
    _topic(e / "a.csv", T0_NS)
    _topic(e / "b.csv", T0_NS + 10**12)
    assert not folder_is_one_flight(e)
    assert len(flight_inputs([e])) == 2


def test_other_formats_and_subfolders(tmp_path: Path) -> None:
    d = tmp_path / "campaign"
    d.mkdir()
    (d / "a.mcap").write_bytes(b"x")
    (d / "b.ulg").write_bytes(b"x")
    topics = d / "alfa_like"
    topics.mkdir()
    _topic(topics / "x-imu.csv", T0_NS)
    _topic(topics / "x-rc.csv", T0_NS)
    assert flight_inputs([d]) == [d / "a.mcap", topics, d / "b.ulg"]
    deeper = d / "more"
    (deeper / "inner").mkdir(parents=True)
    _relative(deeper / "one.csv")
    _relative(deeper / "two.csv")
    with pytest.raises(ReaderError, match="folder of several flights inside"):
        flight_inputs([d])


def test_globs_and_missing_inputs(tmp_path: Path) -> None:
    a, b = _relative(tmp_path / "a.csv"), _relative(tmp_path / "b.csv")
    assert flight_inputs([str(tmp_path / "*.csv")]) == [a, b]
    with pytest.raises(ReaderError, match=r"nope\.csv: no such file.*; .*\*\.ulg: no files match \(nothing was analysed\)"):
        flight_inputs([a, tmp_path / "nope.csv", str(tmp_path / "*.ulg")])
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ReaderError, match="holds no log file"):
        flight_inputs([empty])
    with pytest.raises(ReaderError, match="no input"):
        flight_inputs([])
