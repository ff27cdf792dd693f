"""``fdtool info`` and :func:`fdtool.io.summary.describe`."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from fdtool import DataQualityWarning
from fdtool.cli.main import cli
from fdtool.io.summary import STANDARD_SET, describe

from . import makers

AIRCRAFT = """
[aircraft]
name = "test-ac"
[geometry]
wing_area_m2 = 10.0
span_m = 8.0
chord_m = 1.25
[mass]
mass_kg = 500.0
Ixx_kgm2 = 800.0
Iyy_kgm2 = 1000.0
Izz_kgm2 = 1600.0
[channels.p]
source = "/imu/data/angular_velocity.x"
unit = "rad/s"
[channels.beta]
source = "/vane/beta"
unit = "deg"
"""


def _ac(tmp_path, text=AIRCRAFT):
    p = tmp_path / "ac.toml"
    p.write_text(text)
    return p


def test_info_json_schema(tmp_path):
    path, truth = makers.make_ros2_mcap(tmp_path / "imu.mcap", n=300)
    res = CliRunner().invoke(cli, ["info", "--json", str(path)])
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)  # one JSON object, nothing else on stdout
    assert d["format"] == "mcap"
    assert d["duration_s"] == pytest.approx(2.99 + 0.00025 - 0.0, abs=0.01)
    by = {c["name"]: c for c in d["channels"]}
    g = by["/imu/data/angular_velocity.x"]
    assert g["unit"] == "rad/s" and g["samples"] == 300 and g["rate_hz"] == pytest.approx(100.0, rel=1e-6)
    assert g["gaps"] == []
    assert by["/air/V"]["rate_hz"] == pytest.approx(10.0, rel=1e-6)
    assert d["start_time"].startswith("2023-11-14T22:13:20")
    for c in d["channels"]:
        assert {"name", "unit", "rate_hz", "samples", "gaps"} <= set(c)


def test_info_with_aircraft_reports_found_and_missing(tmp_path):
    path, _ = makers.make_ros2_mcap(tmp_path / "imu.mcap", n=200)
    with pytest.warns(DataQualityWarning, match=r"beta <- /vane/beta"):
        res = CliRunner().invoke(cli, ["info", "--json", "--aircraft", str(_ac(tmp_path)), str(path)])
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    assert "p" in d["canonical_found"]
    assert d["canonical_found"]["p"]["source"] == "/imu/data/angular_velocity.x"
    assert "beta" in d["canonical_missing"] and "p" not in d["canonical_missing"]
    assert set(d["canonical_missing"]) == set(STANDARD_SET) - {"p"}
    assert d["map_absent"] == [{"channel": "beta", "missing_sources": ["/vane/beta"]}]


def test_info_canonical_columns_need_no_map(tmp_path):
    csv = makers.make_csv(tmp_path / "canon.csv")  # q [rad/s], alpha [deg], V [m/s], de [deg]
    ac = _ac(tmp_path, AIRCRAFT.split("[channels.p]")[0])
    d = describe(__import__("fdtool").read(csv), ac)
    assert set(d["canonical_found"]) >= {"q", "alpha", "V", "de"}
    assert "p" in d["canonical_missing"] and "alpha" not in d["canonical_missing"]


def test_info_text_output_and_gaps(tmp_path):
    p = tmp_path / "gap.csv"
    rows = ["time [s],x [deg]"] + [f"{t / 10},{t}" for t in list(range(0, 50)) + list(range(80, 100))]
    p.write_text("\n".join(rows) + "\n")
    res = CliRunner().invoke(cli, ["info", str(p)])
    assert res.exit_code == 0, res.stderr
    assert "format:     csv" in res.stdout
    assert "1 (longest 3.1 s at 4.90 s)" in res.stdout
    d = json.loads(CliRunner().invoke(cli, ["info", "--json", str(p)]).stdout)
    assert d["channels"][0]["gaps"] == [[4.9, 8.0]]


def test_info_several_files_are_one_flight(tmp_path):
    a, b = tmp_path / "flt-imu.csv", tmp_path / "flt-air.csv"
    a.write_text("%time,field.x\n1700000000000000000,1\n1700000000100000000,2\n1700000000200000000,3\n")
    b.write_text("%time,field.v\n1700000000050000000,10\n1700000000550000000,11\n")
    res = CliRunner().invoke(cli, ["info", "--json", str(a), str(b)])
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    names = {c["name"] for c in d["channels"]}
    assert names == {"/imu/x", "/air/v"}
    assert d["duration_s"] == pytest.approx(0.55)
    assert d["start_time_ns"] == 1_700_000_000_000_000_000


def test_info_bad_aircraft_config_exit_2(tmp_path):
    csv = makers.make_csv(tmp_path / "a.csv")
    missing = tmp_path / "nope.toml"
    res = CliRunner().invoke(cli, ["info", "--aircraft", str(missing), str(csv)])
    assert res.exit_code == 2 and str(missing) in res.stderr and "Traceback" not in res.stderr
    bad = _ac(tmp_path, AIRCRAFT.replace('unit = "deg"', 'unit = "furlong"'))
    res = CliRunner().invoke(cli, ["info", "--aircraft", str(bad), str(csv)])
    assert res.exit_code == 2 and "furlong" in res.stderr
