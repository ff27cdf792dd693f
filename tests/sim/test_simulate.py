"""simulate_flight, the truth file and ``fdtool simulate`` (formats, determinism, bad input)."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path
import sys

import numpy as np
import pytest

import fdtool
from fdtool.channels import CANONICAL
from fdtool.errors import ConfigError
from fdtool.sim.sensors import SensorSpec
from fdtool.sim.simulate import simulate_flight

SPEC = "de:doublet@1,width=1,amp=0.5;da:doublet@4,width=1,amp=1"


@pytest.fixture(scope="module")
def f4_noisy():
    return simulate_flight("f4", SPEC, 8.0, dt=0.02, noise=0.05, seed=7)


def test_truth_file_content(f4_noisy) -> None:
    t = f4_noisy.truth
    for key in ("derivatives", "dimensional", "instrument_errors", "maneuvers", "failures", "seed",
                "fdtool_version", "aircraft", "flight_condition", "noise", "fidelity"):
        assert key in t, key
    assert t["seed"] == 7 and t["fdtool_version"] == fdtool.__version__ and t["fidelity"] == "nonlinear"
    assert t["derivatives"]["Cm_alpha"] == -0.4 and t["dimensional"]["M_de"] == pytest.approx(-11.385, rel=1e-3)
    assert t["dimensional_seed000"]["X_alpha"] == pytest.approx(27.22 * 0.3048, rel=1e-3)
    assert [(m["t_start"], m["t_end"], m["axis"], m["kind"]) for m in t["maneuvers"]] == [
        (1.0, 3.0, "longitudinal", "doublet"), (4.0, 6.0, "lateral", "doublet")]
    assert t["noise"]["noise_level"] == 0.05 and t["instrument_errors"]["noise_level"] == 0.05
    assert t["flight_condition"]["trim"]["residual"] < 1e-9
    json.dumps(t, allow_nan=False)  # JSON-ready


def test_flight_is_canonical_si_and_uniform(f4_noisy) -> None:
    f = f4_noisy.flight
    assert f.is_uniform and f.dt == pytest.approx(0.02) and f.duration == pytest.approx(8.0)
    for c in f:
        assert c.name in CANONICAL and c.unit == CANONICAL[c.name][0], c.name
    for n in ("p", "q", "r", "pdot", "qdot", "rdot", "ax", "ay", "az", "phi", "theta", "psi", "V", "alpha", "beta",
              "u", "v", "w", "vn", "ve", "vd", "pos_n", "pos_e", "pos_d", "h", "rho", "qbar", "mach", "de", "da",
              "dr", "throttle", "thrust"):
        assert n in f, n
    assert np.median(f.values("az")) == pytest.approx(-9.8, abs=0.2)


def test_noise_is_scaled_from_the_excitation_about_trim(f4_noisy) -> None:
    true, meas = f4_noisy.true_flight, f4_noisy.flight
    ie = f4_noisy.truth["instrument_errors"]
    # control deflections carry no noise; states carry sigma = level x RMS excursion from trim over the
    # maneuvers and their 3 s free response (doublets at 1-3 s and 4-6 s: one window, 1 s to the end)
    assert np.array_equal(true.values("de"), meas.values("de"))
    assert ie["noise_scale"] == "excitation" and ie["excitation_windows_s"] == [[1.0, 8.0]]
    t = true.time
    inside = t >= 1.0
    trim = f4_noisy.truth["flight_condition"]["trim"]
    for n, x0 in (("q", 0.0), ("theta", trim["theta_rad"]), ("p", 0.0)):
        sigma = 0.05 * np.sqrt(np.mean((true.values(n)[inside] - x0) ** 2))
        assert ie["noise_sigma"][n] == pytest.approx(sigma, rel=1e-9), n
        resid = meas.values(n) - true.values(n)
        assert np.std(resid) == pytest.approx(sigma, rel=0.12)  # 401 samples: ±3.5 sigma of the estimate
    # the pitot is away from the CG (lever arm): its airspeed is referred to the trim airspeed
    V0 = f4_noisy.truth["flight_condition"]["V_mps"]
    assert ie["noise_sigma"]["V"] == pytest.approx(0.05 * np.sqrt(np.mean((true.values("V")[inside] - V0) ** 2)),
                                                   rel=0.05)


def test_seed000_range_noise_stays_available() -> None:
    spec = SensorSpec(noise_level=0.05, noise_scale="range", lever_arms=False)
    r = simulate_flight("f4", SPEC, 8.0, dt=0.02, noise=spec, seed=7, fidelity="linear")
    for n in ("q", "theta", "V"):
        sigma = 0.05 * np.ptp(r.true_flight.values(n)) / 3
        assert r.truth["instrument_errors"]["noise_sigma"][n] == pytest.approx(sigma, rel=1e-12)
    assert r.truth["noise"]["noise_scale"] == "range"


def test_same_seed_same_numbers_other_seed_other_noise() -> None:
    a = simulate_flight("f4", SPEC, 3.0, noise=0.05, seed=11, fidelity="linear")
    b = simulate_flight("f4", SPEC, 3.0, noise=0.05, seed=11, fidelity="linear")
    c = simulate_flight("f4", SPEC, 3.0, noise=0.05, seed=12, fidelity="linear")
    assert np.array_equal(a.flight.matrix(a.flight.names), b.flight.matrix(b.flight.names))
    assert a.truth == b.truth
    assert not np.array_equal(a.flight.values("q"), c.flight.values("q"))
    assert np.array_equal(a.true_flight.values("q"), c.true_flight.values("q"))


def test_turbulence_enters_the_air_data_and_is_deterministic() -> None:
    kw = dict(duration_s=4.0, dt=0.02, noise=0.0)
    calm = simulate_flight("aerosonde", None, seed=1, **kw).true_flight
    t1 = simulate_flight("aerosonde", None, seed=1, turbulence="light", **kw)
    t2 = simulate_flight("aerosonde", None, seed=1, turbulence="light", **kw)
    assert np.ptp(calm.values("alpha")) < 1e-9
    assert np.ptp(t1.true_flight.values("alpha")) > 1e-3
    assert {"wind_n", "wind_e", "wind_d"} <= set(t1.flight.names)
    assert np.array_equal(t1.flight.values("alpha"), t2.flight.values("alpha"))
    assert t1.truth["turbulence"] == {"model": "Dryden", "intensity": "light"}


def test_sensor_spec_errors_land_in_the_truth() -> None:
    spec = SensorSpec(noise_level=0.0, biases={"q": 0.01}, scale_factors={"V": 1.02}, delays_s={"alpha": 0.04})
    r = simulate_flight("f4", SPEC, 4.0, noise=spec, seed=0, fidelity="linear")
    ie = r.truth["instrument_errors"]
    assert ie["biases"]["q"] == 0.01 and ie["scale_factors"]["V"] == 1.02 and ie["delays_s"]["alpha"] == 0.04
    assert np.allclose(r.flight.values("q") - r.true_flight.values("q"), 0.01)


def test_raw_input_arrays() -> None:
    t = np.arange(201) * 0.02
    de = np.where((t > 1) & (t < 2), math.radians(0.5), 0.0)
    r = simulate_flight("f4", {"de": de}, 4.0, fidelity="linear")
    f = r.true_flight
    assert np.allclose(f.values("de") - f.values("de")[0], de)
    assert r.truth["maneuvers"] == []


@pytest.mark.parametrize("kwargs,match", [
    (dict(aircraft="configs/nope.toml"), "not found"),
    (dict(fidelity="exact"), "fidelity"),
    (dict(duration_s=-1.0), "duration"),
    (dict(dt=0.0), "dt"),
    (dict(seed=-3), "seed"),
    (dict(noise=5.0), "noise"),
    (dict(inputs="de:wobble@1,amp=1"), "unknown input kind"),
    (dict(inputs={"flap": np.zeros(201)}), "not 'flap'"),
    (dict(inputs={"de": np.zeros(7)}), "samples"),
    (dict(turbulence="stormy"), "intensity"),
    (dict(aircraft="b747"), "fidelity 'linear'"),
])
def test_bad_arguments(kwargs, match, repo_dir) -> None:
    args = dict(aircraft="f4", inputs=None, duration_s=4.0, dt=0.02)
    args.update(kwargs)
    if str(args["aircraft"]).startswith("configs/"):
        args["aircraft"] = str(repo_dir / args["aircraft"])
    with pytest.raises(ConfigError, match=match):
        simulate_flight(args.pop("aircraft"), args.pop("inputs"), args.pop("duration_s"), **args)


def _run(args, cwd):
    return subprocess.run([sys.executable, "-m", "fdtool", *args], cwd=cwd, capture_output=True, text=True)


# an absolute config path: the CLI runs in a temporary folder, where a bare name is not found
# when fdtool is installed from a wheel (CI)
F4 = str(Path(__file__).resolve().parents[2] / "configs" / "f4.toml")
CLI = ["simulate", "--aircraft", F4, "--input", "de:doublet@1,width=1,amp=0.5", "--noise", "5%", "--seed", "3",
       "--duration", "3", "--fidelity", "linear"]


@pytest.mark.parametrize("fmt", ["mcap", "csv", "parquet"])
def test_cli_writes_log_and_truth_bit_for_bit(fmt, tmp_path) -> None:
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        r = _run([*CLI, "--format", fmt, "-o", f"flight.{fmt}"], tmp_path / d)
        assert r.returncode == 0, r.stderr
        assert "wrote" in r.stdout
    a, b = tmp_path / "a", tmp_path / "b"
    assert (a / f"flight.{fmt}").read_bytes() == (b / f"flight.{fmt}").read_bytes()
    assert (a / f"flight.{fmt}.truth.json").read_bytes() == (b / f"flight.{fmt}.truth.json").read_bytes()
    f = fdtool.apply_mapping(fdtool.read(a / f"flight.{fmt}"), fdtool.load_aircraft(F4))
    assert set(f.names) >= {"q", "alpha", "de", "az", "phi", "theta", "psi"}
    truth = json.loads((a / f"flight.{fmt}.truth.json").read_text())
    assert truth["seed"] == 3 and truth["noise"]["noise_level"] == 0.05


def test_cli_refuses_to_overwrite(tmp_path) -> None:
    assert _run([*CLI, "-o", "f.csv"], tmp_path).returncode == 0
    before = (tmp_path / "f.csv").read_bytes()
    r = _run([*CLI, "--seed", "4", "-o", "f.csv"], tmp_path)
    assert r.returncode == 2 and "exists" in r.stderr and "--overwrite" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert (tmp_path / "f.csv").read_bytes() == before
    r = _run([*CLI, "--seed", "4", "-o", "f.csv", "--overwrite"], tmp_path)
    assert r.returncode == 0 and (tmp_path / "f.csv").read_bytes() != before


@pytest.mark.parametrize("extra,match", [
    (["--noise", "five"], "--noise"),
    (["--noise", "7"], "--noise"),
    (["--failure", "de_left:melted@1"], "kind"),
    (["--input", "de:doublet@x"], "start time"),
    (["--turbulence", "stormy"], "--turbulence"),
    (["--rate", "0"], "--rate"),
    (["--autopilot", "always"], "--autopilot"),
])
def test_cli_bad_input_one_line_exit_2(extra, match, tmp_path) -> None:
    r = _run([*CLI, *extra, "-o", "f.csv"], tmp_path)
    assert r.returncode == 2, r.stderr
    assert match in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []  # nothing half-written


def test_cli_departure_is_warned_and_stated_and_the_autopilot_holds(tmp_path) -> None:
    base = ["simulate", "--aircraft", F4, "--input", "de:doublet@5,width=1,amp=0.5", "--duration", "250",
            "--rate", "10", "--fidelity", "linear"]
    r = _run([*base, "--autopilot", "off", "-o", "open.csv"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "fdtool: warning: open: simulated flight left its flight condition at t = " in r.stderr
    assert "DEPARTED at" in r.stdout and "autopilot: off" in r.stdout
    truth = json.loads((tmp_path / "open.csv.truth.json").read_text())
    assert truth["departure"]["channel"] == "V" and truth["warnings"] == [truth["departure"]["message"]]
    r = _run([*base, "-o", "held.csv"], tmp_path)  # auto: 250 s is a long flight
    assert r.returncode == 0 and "warning" not in r.stderr, r.stderr
    assert "autopilot: between: longitudinal (de, throttle); lateral (da, dr)" in r.stdout
    truth = json.loads((tmp_path / "held.csv.truth.json").read_text())
    assert truth["departure"] is None and truth["autopilot"]["disengaged_s"] == [[5.0, 10.0]]


def test_cli_unknown_suffix_needs_format(tmp_path) -> None:
    r = _run([*CLI, "-o", "f.log"], tmp_path)
    assert r.returncode == 2 and "--format" in r.stderr


SAMPLES = ("f4_doublets.mcap", "f4_failure.mcap", "uav_multisine.parquet", "b747_lateral.csv")


def test_sample_flights_exist_small_and_consistent_with_their_truth(repo_dir) -> None:
    d = repo_dir / "sample_data"
    total = 0
    for name in SAMPLES:
        truth_path = d / f"{name}.truth.json"
        total += (d / name).stat().st_size + truth_path.stat().st_size
        truth = json.loads(truth_path.read_text())
        raw = fdtool.read(d / name)
        if name.endswith(".mcap"):  # autopilot topics (fdtool.sim.logger), read through the config's map
            assert any(n.startswith("/imu/") for n in raw.names) and "/attitude/q_w" in raw.names
        f = fdtool.apply_mapping(raw, fdtool.load_aircraft(repo_dir / "configs" / truth["aircraft"]["config"]))
        # air-relative body velocities are not logged (an autopilot derives them)
        names = [n for n in f.names if n in truth["channels"]]
        assert set(truth["channels"]) - set(names) <= {"u", "v", "w"}, name
        assert all(n in CANONICAL for n in names)
        assert truth["maneuvers"], name
        assert (repo_dir / "configs" / truth["aircraft"]["config"]).exists()
    assert total <= 5 * 1024 * 1024
    fail = json.loads((d / "f4_failure.mcap.truth.json").read_text())["failures"][0]
    assert fail["surface"] == "de_left" and fail["effectiveness_loss"] == pytest.approx(0.667)
    kinds = {(m["axis"], m["kind"]) for m in json.loads((d / "f4_doublets.mcap.truth.json").read_text())["maneuvers"]}
    assert kinds == {("longitudinal", "doublet"), ("longitudinal", "3-2-1-1"), ("lateral", "doublet")}


def test_sample_script_regenerates_the_same_bytes(repo_dir, tmp_path) -> None:
    """The linear B-747 flight is cheap to remake: two runs of the script give the same bytes,
    and the same flight as the committed one (same maneuvers, seed and channels)."""
    for d in ("a", "b"):
        r = subprocess.run([sys.executable, str(repo_dir / "scripts" / "make_sample_data.py"), "b747_lateral",
                            "--out", str(tmp_path / d)], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
    for name in ("b747_lateral.csv", "b747_lateral.csv.truth.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    new = json.loads((tmp_path / "a" / "b747_lateral.csv.truth.json").read_text())
    old = json.loads((repo_dir / "sample_data" / "b747_lateral.csv.truth.json").read_text())
    for key in ("seed", "maneuvers", "channels", "dimensional", "derivatives"):
        assert new[key] == old[key], key


def test_cli_sensor_spec_file(tmp_path) -> None:
    (tmp_path / "sens.toml").write_text("[sensors]\nnoise_level = 0.01\n[sensors.biases]\nq = 0.002\n"
                                        "[sensors.delays_s]\nalpha = 0.04\n")
    r = _run([*CLI[:-4], "--sensors", "sens.toml", "--duration", "3", "-o", "f.parquet"], tmp_path)
    assert r.returncode == 0, r.stderr
    truth = json.loads((tmp_path / "f.parquet.truth.json").read_text())
    assert truth["noise"]["noise_level"] == 0.05  # --noise 5% overrides the file's level
    assert truth["instrument_errors"]["biases"] == {"q": 0.002}
    assert truth["instrument_errors"]["delays_s"] == {"alpha": 0.04}
    (tmp_path / "bad.toml").write_text("[sensors]\nnoise = 0.01\n")
    r = _run([*CLI, "--sensors", "bad.toml", "-o", "g.csv"], tmp_path)
    assert r.returncode == 2 and "unknown key" in r.stderr and "bad.toml" in r.stderr
