"""Issue 24 on the real UAV logs of ../shared/flight-data (skipped when absent): ``fdtool identify``
with the shipped configs writes the full result set on cubs2 (pose only) and ALFA (a folder of topic
CSVs), and says that no usable maneuver was found on the two PX4 test logs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fdtool.cli.main import main

pytestmark = pytest.mark.realdata

REPO = Path(__file__).resolve().parents[2]
FULL_SET = ("derivatives.csv", "derivatives.json", "derivatives.md", "maneuvers.csv", "maneuvers.json",
            "compat.json", "report.html", "outcome.json")


def _identify(args: list[str], capsys) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as e:
        main(["identify", *args])
    out = capsys.readouterr()
    return int(e.value.code), out.out, out.err


@pytest.mark.slow  # a whole real flight each (about a minute)
@pytest.mark.parametrize("log, config, derived", [
    ("cubs2/cub_stabilize_2025_11_13.mcap", "cubs2", ("p", "q", "r", "ax", "ay", "az", "V", "alpha", "beta")),
    ("alfa", "alfa", ("alpha", "beta")),
])
def test_identify_real_uav_log(flight_data_dir: Path, tmp_path: Path, capsys, log: str, config: str,
                               derived: tuple[str, ...]) -> None:
    code, _, err = _identify([str(flight_data_dir / log), "--aircraft", str(REPO / "configs" / f"{config}.toml"),
                              "--out", str(tmp_path)], capsys)
    # the analysis runs to the end (exit 0); its verdict may reject the flight (exit 4): the Cub's
    # moment fits explain almost nothing of Cm, Cl, Cn (R² < 0.05, issue 17's example of a flight
    # that must not be reported "ok"), which the verdict says
    assert code in (0, 4), err
    assert "Traceback" not in err and "internal error" not in err
    (folder,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    for name in FULL_SET:
        assert (folder / name).is_file(), name
    assert any((folder / "figures").glob("*.png"))
    outcome = json.loads((folder / "outcome.json").read_text())
    assert outcome["status"] == "ok"
    assert outcome["verdict"]["verdict"] in ("accepted", "review", "rejected")
    assert (code == 4) == (outcome["verdict"]["verdict"] == "rejected")
    # the compatibility check runs on logged rates and accelerations (ALFA), and is skipped, saying
    # why, when they are derived from the pose it would check (cubs2)
    derived_inputs = "p" in derived
    assert any(w.startswith("compat: skipped: its inputs") for w in outcome["warnings"]) == derived_inputs
    notes = " ".join(w for w in outcome["warnings"] if w.startswith("derive:"))
    for c in derived:  # each derived channel is announced with its bandwidth and noise
        assert f"{c}," in notes or f"{c} derived" in notes, c
    models = json.loads((folder / "derivatives.json").read_text())["models"]
    assert {m["model"] for m in models} >= {"Cm", "CZ", "Cl", "Cn"}


@pytest.mark.parametrize("log", ["px4/sample.ulg", "px4/sample_log_small.ulg"])
def test_px4_test_logs_no_usable_maneuver(flight_data_dir: Path, tmp_path: Path, capsys, log: str) -> None:
    """A multicopter and a VTOL on the ground: no wing-borne maneuver, said in one line, no traceback."""
    code, _, err = _identify([str(flight_data_dir / log), "--aircraft", str(REPO / "configs" / "px4.toml"),
                              "--out", str(tmp_path)], capsys)
    assert code == 1
    assert "no usable maneuver found" in err and "below the wing-borne airspeed" in err
    assert "Traceback" not in err and "internal error" not in err
    assert "REJECTED" in err and "no usable maneuver" in err  # the verdict says what the flight supports
    assert not any(tmp_path.iterdir())  # nothing half-written
    code, out, _ = _identify([str(flight_data_dir / log), "--aircraft", str(REPO / "configs" / "px4.toml"),
                              "--out", str(tmp_path), "--json"], capsys)
    (flight,) = json.loads(out)["flights"]
    assert code == 1 and flight["status"] == "failed"
    assert flight["verdict"]["verdict"] == "rejected"
    assert [f["rule"] for f in flight["verdict"]["findings"]] == ["no-usable-maneuver"]
