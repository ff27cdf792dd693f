"""Issue 24 on simulated flights: derived channels through the pipeline, requirements from the models,
missing-source errors, and ``fdtool batch DIR`` over a folder of flights."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest

from fdtool.aircraft import load_aircraft
from fdtool.cli.main import main
from fdtool.dsp.smoothing import fourier_smoothing
from fdtool.errors import DataQualityWarning, MappingError
from fdtool.flight import Channel, FlightData
from fdtool.pipeline import prepare_flight, process_flight
from fdtool.requirements import required_channels, wanted_channels
from fdtool.settings import Settings

REPO = Path(__file__).resolve().parents[2]
POSE = ("pos_n", "pos_e", "pos_d", "phi", "theta", "psi")
COMMANDS = ("de", "da", "dr", "throttle")


@pytest.fixture(scope="module")
def pose_only(tmp_path_factory):
    """fdtool's simulator writing only the pose (mocap-like noise) and the commands, as a CSV log."""
    from fdtool.io import write
    from fdtool.sim.simulate import simulate_flight

    r = simulate_flight("aerosonde", "de:doublet@2,width=1,amp=2;da:doublet@7,width=1,amp=3;dr:doublet@12,width=1,amp=3",
                        18.0, dt=0.01, noise=0.0, seed=4, flight_id="pose_only")
    tf = r.true_flight
    t = tf.time
    rng = np.random.default_rng(11)
    noise = {"pos_n": 1e-3, "pos_e": 1e-3, "pos_d": 1e-3, "phi": np.radians(0.1), "theta": np.radians(0.1),
             "psi": np.radians(0.1)}
    chans = [Channel(n, t, tf.values(n) + rng.normal(0, noise.get(n, 0.0), t.size) * (n in noise), tf[n].unit)
             for n in POSE + COMMANDS]
    log = write(FlightData(chans, {"flight_id": "pose_only"}), tmp_path_factory.mktemp("pose") / "pose_only.csv")
    return log, tf


def test_requirements_follow_the_models_and_compat() -> None:
    ac = load_aircraft("aerosonde")
    req = required_channels(ac, Settings())
    assert set(req) == {"p", "q", "r", "ax", "ay", "az", "V"}  # compat inputs + what every axis's models use
    assert "compat input" in req["ax"] and any("Cm" in why for why in req["q"])
    assert set(wanted_channels(ac, Settings())) == {"alpha", "beta"}  # one axis's models only
    lon = Settings.from_toml(None, {"estimation.models": ["Cm"], "compat.enabled": False})
    assert set(required_channels(ac, lon)) == {"p", "q", "r", "V", "alpha"}
    assert required_channels(ac, lon, "maneuvers") == {}
    assert set(required_channels(ac, Settings(), "compat")) == {"p", "q", "r", "ax", "ay", "az"}


def test_missing_source_named_with_nearest_names() -> None:
    """An optional map entry whose source is misspelt: the error names the source, not the canonical name."""
    from fdtool.aircraft import AircraftConfig

    ac = load_aircraft("aerosonde")
    t = np.arange(0, 5, 0.02)
    logged = {"/imu/gyro_x": "rad/s", "/imu/gyro_Y": "rad/s", "/imu/gyro_z": "rad/s", "/imu/accel_x": "m/s^2",
              "/imu/accel_y": "m/s^2", "/imu/accel_z": "m/s^2", "/air_data/true_airspeed": "m/s",
              "/actuators/elevator": "rad"}
    raw = FlightData([Channel(n, t, np.sin(t) + 20.0, u) for n, u in logged.items()], {"path": "typo.csv"})
    with pytest.raises(MappingError) as e:
        prepare_flight(raw, ac, Settings(), "typo.csv")
    msg = str(e.value)
    assert "typo.csv: required channel(s) missing: q" in msg
    assert "source '/imu/gyro_y' of [channels.q] is not in the log (nearest in the log: /imu/gyro_Y," in msg
    # a required channel with no map entry: how it could be derived
    bare = AircraftConfig.from_dict({k: v for k, v in ac.to_dict().items() if k != "channels"})
    with pytest.raises(MappingError, match=r"p for compat input.*no \[channels.p\] entry.*log phi, theta, psi to derive it"):
        prepare_flight(raw, bare, Settings(), "typo.csv")


def test_pose_only_flight_derived_rates_within_stated_accuracy(pose_only) -> None:
    """Through the pipeline: the derived rates agree with the simulated truth within their stated accuracy.

    The stated accuracy is the bandwidth and the noise σ the ``derive`` step records: within the
    bandwidth (the truth low-passed at the same cut-off) the RMS error is within 1.5 σ, and the
    derived rate carries the motion (RMS error against the full truth under 25 % of its spread).
    """
    log, tf = pose_only
    # the whole flight as one range: the short doublets are collinear with the rates they excite
    # (maneuver detection rightly rates them poor), and this test is about the derived channels
    settings = Settings.from_toml(None, {"compat.enabled": False, "estimation.methods": ["ee"],
                                         "maneuvers.segments": [[1.0, 17.0]]})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataQualityWarning)
        out = process_flight(log, "aerosonde", settings, stop_after="estimate")
    assert out.ok, out.error
    fl = out.flight
    notes = [w for w in out.warnings if w.startswith("derive:")]
    assert any("p, q, r derived from phi, theta, psi" in w and "bandwidth" in w for w in notes)
    assert any("zero wind" in w for w in notes)
    steps = [s.params["group"] for s in fl.history if s.name == "derive"]
    assert steps == ["velocity", "rates", "specific_force", "air_data"]
    t = fl.time
    inner = slice(100, -100)
    for name in ("p", "q", "r"):
        c = fl[name]
        assert c.source == "derived(phi,theta,psi)" and c.meta["derived"] == "rates"
        truth = np.interp(t, tf.time, tf.values(name))
        in_band = fourier_smoothing(truth, fl.dt, cutoff_hz=c.meta["cutoff_hz"])[0]
        err = np.sqrt(np.mean((c.values - in_band)[inner] ** 2))
        assert err <= 1.5 * c.meta["noise_std"], (name, err, c.meta["noise_std"])
        assert np.sqrt(np.mean((c.values - truth)[inner] ** 2)) < 0.25 * np.std(truth), name
    # still air in the simulation: the airspeed from the ground velocity is the true one
    V = np.interp(t, tf.time, tf.values("V"))
    assert np.sqrt(np.mean((fl.values("V") - V)[inner] ** 2)) < 0.05
    assert {r.model for r in out.results} >= {"Cm", "Cl"}


def test_batch_over_a_folder_of_flights(tmp_path: Path, capsys) -> None:
    """``fdtool batch DIR``: 6 simulated logs and one corrupt file give 6 results and one recorded failure."""
    from fdtool.io import write
    from fdtool.sim.simulate import simulate_flight

    d = tmp_path / "logs"
    d.mkdir()
    cfg = REPO / "configs" / "f4.toml"
    for i in range(6):
        r = simulate_flight(cfg, "de:doublet@2,width=1,amp=2;da:doublet@7,width=1,amp=3", 12.0, dt=0.04,
                            fidelity="linear", noise=0.03, seed=200 + i, flight_id=f"f_{i}")
        write(r.flight, d / f"f_{i}.csv")
        (d / f"f_{i}.csv.truth.json").write_text(json.dumps(r.truth))
    (d / "corrupt.csv").write_text("time,q\n1,garbage\nxx\n")
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as e:
        main(["batch", str(d), "--aircraft", str(cfg), "--out", str(out), "--method", "ee", "--set",
              "compat.enabled=false", "--set", "report.figures=false", "-q", "--json"])
    assert e.value.code == 1
    flights = json.loads(capsys.readouterr().out)["flights"]
    assert len(flights) == 7  # the truth files are not logs
    assert sorted(f["flight_id"] for f in flights if f["status"] == "ok") == [f"f_{i}" for i in range(6)]
    failed = [f for f in flights if f["status"] == "failed"]
    assert len(failed) == 1 and failed[0]["flight_id"] == "corrupt" and failed[0]["error_type"] == "ReaderError"
    assert sorted(p.parent.name for p in out.glob("*/outcome.json")) == [f"f_{i}" for i in range(6)]
    assert "corrupt" in (out / "summary.csv").read_text()  # the failure is recorded in the campaign


def test_missing_input_among_several_found_before_any_work(tmp_path: Path, pose_only) -> None:
    log, _ = pose_only
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as e:
        main(["identify", str(log), str(tmp_path / "nope.ulg"), "--aircraft", "aerosonde", "--out", str(out), "-q"])
    assert e.value.code == 2
    assert not out.exists() or not any(out.iterdir())
