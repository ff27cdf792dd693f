import numpy as np
import pytest

from fdtool import AircraftConfig, Channel, ConfigError, FlightData, MappingError, apply_mapping
from fdtool.channels import ChannelMap, enu_flu_to_ned_frd, quaternion_to_euler


def _euler_to_quat(phi, theta, psi):
    cr, sr = np.cos(phi / 2), np.sin(phi / 2)
    cp, sp = np.cos(theta / 2), np.sin(theta / 2)
    cy, sy = np.cos(psi / 2), np.sin(psi / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def test_canonical_columns_need_no_map():
    t = np.arange(5) * 0.1
    f = FlightData([Channel("alpha", t, np.full(5, 2.0), "deg"), Channel("V", t, np.full(5, 100.0), "ft/s"),
                    Channel("ax", t, np.full(5, 1.0), "g"), Channel("qbar", t, np.full(5, 100.0), "psf")])
    g = apply_mapping(f, required=["alpha", "V"])
    assert g["alpha"].values[0] == pytest.approx(np.radians(2.0))
    assert g["V"].values[0] == pytest.approx(30.48)
    assert g["ax"].values[0] == pytest.approx(9.80665)
    assert g["qbar"].unit == "Pa"


def test_map_entry_calibration_sign_and_missing_report():
    t = np.arange(5) * 0.1
    f = FlightData([Channel("servo2", t, np.full(5, 1600.0), "us"), Channel("gyro_y", t, np.full(5, 10.0), "")])
    cmap = ChannelMap.from_dict({
        "de": {"source": "servo2", "unit": "deg", "scale": 0.05, "offset": -75.0, "sign": -1},
        "q": {"source": "gyro_y", "unit": "deg/s"},
    })
    g = apply_mapping(f, cmap)
    assert g["de"].values[0] == pytest.approx(-np.radians(0.05 * 1600 - 75))
    assert g["q"].values[0] == pytest.approx(np.radians(10.0))
    with pytest.raises(MappingError) as e:
        apply_mapping(f, cmap, required=["q", "p", "r"])
    assert "p, r" in str(e.value)
    bad = ChannelMap.from_dict({"p": {"source": "nope_x", "unit": "rad/s"}, "r": {"source": "nope_z", "unit": "rad/s"}})
    with pytest.raises(MappingError, match="nope_x.*nope_z"):
        apply_mapping(f, bad)


def test_config_errors_name_the_setting():
    with pytest.raises(ConfigError, match=r"\[channels.q\] unit 'm' is m"):
        ChannelMap.from_dict({"q": {"source": "x", "unit": "m"}})
    with pytest.raises(ConfigError, match="not a canonical channel"):
        ChannelMap.from_dict({"pitchrate": {"source": "x"}})
    with pytest.raises(ConfigError, match="unknown unit 'furlong'"):
        ChannelMap.from_dict({"V": {"source": "x", "unit": "furlong"}})


def test_flu_vector_group_converts_to_frd():
    t = np.arange(3) * 0.1
    f = FlightData([Channel(f"/imu/av.{c}", t, np.full(3, v), "rad/s") for c, v in zip("xyz", (0.1, 0.2, 0.3))])
    cmap = ChannelMap.from_dict({"rates": {"source": ["/imu/av.x", "/imu/av.y", "/imu/av.z"], "frame": "FLU"}})
    g = apply_mapping(f, cmap)
    assert (g["p"].values[0], g["q"].values[0], g["r"].values[0]) == pytest.approx((0.1, -0.2, -0.3))


def test_quaternion_ned_and_enu_give_same_euler():
    phi, theta, psi = 0.3, -0.2, 1.1
    qw, qx, qy, qz = _euler_to_quat(phi, theta, psi)
    assert quaternion_to_euler(qw, qx, qy, qz) == pytest.approx((phi, theta, psi))
    # ROS: the same attitude as an FLU-body -> ENU-earth quaternion
    s = np.sqrt(0.5)
    # q_enu_flu = q_enu_ned * q_ned_frd * q_frd_flu (inverse of the conversion)
    from fdtool.channels import _quat_mul
    q_enu_ned = (0.0, s, s, 0.0)  # its own inverse up to sign
    q_frd_flu = (0.0, 1.0, 0.0, 0.0)
    q_ros = _quat_mul(_quat_mul(q_enu_ned, (qw, qx, qy, qz)), q_frd_flu)
    back = enu_flu_to_ned_frd(*q_ros)
    got = quaternion_to_euler(*back)
    assert got == pytest.approx((phi, theta, psi), abs=1e-12)
    t = np.arange(2) * 0.1
    f = FlightData([Channel(n, t, np.full(2, v), "") for n, v in zip(["ox", "oy", "oz", "ow"], (q_ros[1], q_ros[2], q_ros[3], q_ros[0]))])
    cmap = ChannelMap.from_dict({"quaternion": {"source": ["ox", "oy", "oz", "ow"], "order": "xyzw", "frame": "ENU-FLU"}})
    g = apply_mapping(f, cmap)
    assert (g["phi"].values[0], g["theta"].values[0], g["psi"].values[0]) == pytest.approx((phi, theta, psi))


def test_derived_air_data():
    t = np.arange(3) * 0.1
    f = FlightData([Channel("u", t, np.full(3, 100.0), "m/s"), Channel("v", t, np.full(3, 5.0), "m/s"),
                    Channel("w", t, np.full(3, 8.0), "m/s"), Channel("h", t, np.zeros(3), "m")])
    g = apply_mapping(f)
    assert g["alpha"].values[0] == pytest.approx(np.arctan2(8, 100))
    assert g["rho"].values[0] == pytest.approx(1.225, rel=1e-4)
    assert g["qbar"].values[0] == pytest.approx(0.5 * 1.225 * (100**2 + 25 + 64), rel=1e-4)


def test_aircraft_config_round_trip(tmp_path):
    text = """
[aircraft]
name = "F-4"
[geometry]
wing_area_m2 = 49.24
span_m = 11.80
chord_m = 4.877
[mass]
mass_kg = 17690.0
Ixx_kgm2 = 33895.0
Iyy_kgm2 = 165681.0
Izz_kgm2 = 189543.0
Ixz_kgm2 = 2983.0
cg_m = [0.0, 0.0, 0.0]
[sensors.alpha_vane]
position_m = [5.0, 0.0, 0.0]
[channels.q]
source = "/imu/angular_velocity.y"
unit = "rad/s"
sign = 1.0
"""
    p = tmp_path / "f4.toml"
    p.write_text(text)
    ac = AircraftConfig.from_toml(p)
    assert ac.name == "F-4" and ac.Ixz_kgm2 == 2983.0
    np.testing.assert_allclose(ac.sensor_position("alpha_vane"), [5.0, 0, 0])
    assert ac.channels.specs["q"].source == ("/imu/angular_velocity.y",)
    q = tmp_path / "again.toml"
    ac.write_toml(q)
    ac2 = AircraftConfig.from_toml(q)
    assert ac2.to_dict() == ac.to_dict()


@pytest.mark.parametrize("patch,msg", [
    ("span_m = 11.80", "missing geometry.span_m"),
    ("mass_kg = 17690.0", "missing mass.mass_kg"),
])
def test_aircraft_config_missing_keys(tmp_path, patch, msg):
    text = ("[geometry]\nwing_area_m2 = 1.0\nspan_m = 11.80\nchord_m = 1.0\n"
            "[mass]\nmass_kg = 17690.0\nIxx_kgm2 = 1.0\nIyy_kgm2 = 1.0\nIzz_kgm2 = 1.0\n").replace(patch, "")
    p = tmp_path / "a.toml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=msg):
        AircraftConfig.from_toml(p)


def test_aircraft_config_typo_and_bad_toml(tmp_path):
    p = tmp_path / "a.toml"
    p.write_text("[geometry]\nwing_area = 1.0\n")
    with pytest.raises(ConfigError, match="unknown key.*wing_area"):
        AircraftConfig.from_toml(p)
    p.write_text("[geometry\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        AircraftConfig.from_toml(p)
    with pytest.raises(ConfigError, match="not found"):
        AircraftConfig.from_toml(tmp_path / "none.toml")
