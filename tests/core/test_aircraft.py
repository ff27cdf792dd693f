"""Aircraft configs range-checked when they load (issue 13): bad values are one-line ConfigErrors."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from fdtool.aircraft import AircraftConfig, load_aircraft
from fdtool.errors import ConfigError

BASE = {
    "aircraft": {"name": "T"},
    "geometry": {"wing_area_m2": 49.2, "span_m": 11.8, "chord_m": 4.9},
    "mass": {"mass_kg": 17000.0, "Ixx_kgm2": 3.0e4, "Iyy_kgm2": 1.6e5, "Izz_kgm2": 1.9e5, "Ixz_kgm2": 3.0e3},
    "sensors": {"alpha_vane": {"position_m": [6.0, 0.0, 0.4], "delay_s": 0.02}},
}


def _with(table: str, key: str, value) -> dict:  # noqa: ANN001
    d = {k: dict(v) for k, v in BASE.items()}
    if table.startswith("sensors."):
        d["sensors"] = {"alpha_vane": {**BASE["sensors"]["alpha_vane"], key: value}}
    else:
        d[table] = {**d[table], key: value}
    return d


def test_good_config_loads() -> None:
    ac = AircraftConfig.from_dict(BASE, "t.toml")
    assert ac.sensors["alpha_vane"].delay_s == 0.02 and ac.Ixz_kgm2 == 3.0e3


@pytest.mark.parametrize("table, key, value, msg", [
    ("sensors.alpha_vane", "delay_s", "abc", "sensors.alpha_vane.delay_s must be a number, got 'abc'"),
    ("sensors.alpha_vane", "delay_s", -0.01, "delay_s = -0.01 must be >= 0 s"),
    ("sensors.alpha_vane", "delay_s", float("inf"), "delay_s must be a finite number"),
    ("sensors.alpha_vane", "delay_s", float("nan"), "delay_s must be a finite number"),
    ("sensors.alpha_vane", "position_m", [float("nan"), 0.0, 0.0], "three finite numbers"),
    ("sensors.alpha_vane", "position_m", "123", "list of three numbers"),
    ("sensors.alpha_vane", "position_m", [1.0, 2.0], "list of three numbers"),
    ("mass", "Ixz_kgm2", 1.0e5, "not positive definite"),
    ("mass", "Ixx_kgm2", -3.0e4, "Ixx_kgm2 must be a positive number"),
    ("mass", "Ixx_kgm2", 10 ** 400, "Ixx_kgm2 must be a number"),
    ("mass", "mass_kg", 0.0, "mass_kg must be a positive number"),
    ("mass", "cg_m", [0.0, float("inf"), 0.0], "cg_m must be three finite numbers"),
    ("geometry", "span_m", float("nan"), "span_m must be a positive number"),
    ("geometry", "chord_m", -1.0, "chord_m must be a positive number"),
    ("aero", "Cm_q", float("nan"), "aero.Cm_q must be a finite number"),
    ("flight_condition", "V_mps", "fast", "flight_condition.V_mps must be a number"),
    ("geometry", "rate_normalization", "c/2V", "geometry.rate_normalization = 'c/2V'"),
    ("geometry", "lateral_reference", "semi", "geometry.lateral_reference = 'semi'"),
    ("geometry", "moment_reference_m", [0.0, 1.0], "geometry.moment_reference_m must be a list of three"),
    ("sensors.alpha_vane", "bias", [0.0, "x", 0.0], "sensors.alpha_vane.bias must be a list of three numbers"),
    ("propulsion", "engines", {"position_m": [0, 0, 0]}, "propulsion.engines must be a list"),
    ("propulsion", "engines", [{"position_m": [0, 0, 0]}], "missing propulsion.engines\\[0\\].thrust_channel"),
    ("propulsion", "engines", [{"position_m": [0, 0, 0], "thrust_channel": "thrust", "pos": 1}],
     "unknown key\\(s\\) in propulsion.engines\\[0\\]: pos"),
])
def test_bad_values_are_named(table: str, key: str, value, msg: str) -> None:  # noqa: ANN001
    d = _with(table, key, value) if table in BASE or table.startswith("sensors.") else {**BASE, table: {key: value}}
    pattern = msg if "\\" in msg else msg.replace("(", r"\(").replace(")", r"\)")
    with pytest.raises(ConfigError, match=pattern) as e:
        AircraftConfig.from_dict(d, "t.toml")
    assert str(e.value).startswith("t.toml: ") and "\n" not in str(e.value)


def test_conventions_keys_round_trip() -> None:
    d = {**BASE, "geometry": {**BASE["geometry"], "moment_reference_m": [0.1, 0.0, -0.2], "rate_normalization": "V",
                              "lateral_reference": "half_span"},
         "sensors": {"rate_gyro": {"bias": [1e-3, 0.0, -1e-3]}},
         "propulsion": {"engines": [{"position_m": [-1.0, -3.0, 0.0], "thrust_channel": "thrust_left"}]}}
    ac = AircraftConfig.from_dict(d, "t.toml")
    assert ac.lateral_length_m == 5.9 and ac.rate_divisor == 1.0 and ac.sensors["rate_gyro"].bias == (1e-3, 0.0, -1e-3)
    assert ac.propulsion["engines"][0]["incidence_deg"] == 0.0 and ac.propulsion["engines"][0]["name"] == "engine1"
    back = AircraftConfig.from_dict(ac.to_dict(), "t.toml")
    assert back == ac.replace(path="t.toml")
    assert ac.conventions()["moment_reference"] == "[0.1, 0.0, -0.2] m from the CG (body axes)"
    assert AircraftConfig.from_dict(BASE).conventions()["moment_reference"] == "CG"


def test_reference_configs_pass(configs_dir: Path) -> None:
    for name in ("f4", "b747", "aerosonde"):
        ac = load_aircraft(configs_dir / f"{name}.toml")
        assert ac.Ixx_kgm2 * ac.Izz_kgm2 > ac.Ixz_kgm2 ** 2


def test_config_paths_that_are_not_files(tmp_path: Path) -> None:
    loop = tmp_path / "loop"  # no suffix: would be looked up by name if a loop read as "not there"
    os.symlink(loop.name, loop)
    with pytest.raises(ConfigError, match="symbolic link loop"):
        load_aircraft(loop)
    os.mkfifo(tmp_path / "pipe.toml")
    with pytest.raises(ConfigError, match="not a regular file"):
        load_aircraft(tmp_path / "pipe.toml")
    with pytest.raises(ConfigError, match="not a regular file"):
        load_aircraft("/dev/zero")
    os.symlink(tmp_path / "gone.toml", tmp_path / "broken.toml")
    with pytest.raises(ConfigError, match="broken symbolic link"):
        load_aircraft(tmp_path / "broken.toml")
