"""How a simulated flight is logged to MCAP: topics and units as an autopilot writes them.

A real autopilot does not log fdtool's canonical channels; it logs topics such as
``/imu`` (gyro and accelerometer), ``/attitude`` (a quaternion), ``/air_data``
(airspeed, vane angles in degrees, barometric altitude in feet) and
``/actuators`` (surface positions in degrees).  The simulator writes its MCAP
logs that way so that reading them exercises the aircraft config's channel map
(:data:`CHANNEL_MAP` is what ``configs/*.toml`` declare) and the unit
conversions, as a flight-test log would.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..channels import ChannelMap
from ..flight import Channel, FlightData
from ..units import parse_unit

#: canonical name -> (logged name "<topic>/<field>", logged unit)
AUTOPILOT_LAYOUT: dict[str, tuple[str, str]] = {
    "p": ("/imu/gyro_x", "rad/s"),
    "q": ("/imu/gyro_y", "rad/s"),
    "r": ("/imu/gyro_z", "rad/s"),
    "pdot": ("/imu/gyro_dot_x", "rad/s^2"),
    "qdot": ("/imu/gyro_dot_y", "rad/s^2"),
    "rdot": ("/imu/gyro_dot_z", "rad/s^2"),
    "ax": ("/imu/accel_x", "m/s^2"),
    "ay": ("/imu/accel_y", "m/s^2"),
    "az": ("/imu/accel_z", "m/s^2"),
    "V": ("/air_data/true_airspeed", "kt"),
    "alpha": ("/air_data/aoa", "deg"),
    "beta": ("/air_data/aos", "deg"),
    "qbar": ("/air_data/dynamic_pressure", "Pa"),
    "rho": ("/air_data/density", "kg/m^3"),
    "h": ("/air_data/baro_alt", "ft"),
    "mach": ("/air_data/mach", "1"),
    "vn": ("/local_position/vx", "m/s"),
    "ve": ("/local_position/vy", "m/s"),
    "vd": ("/local_position/vz", "m/s"),
    "pos_n": ("/local_position/x", "m"),
    "pos_e": ("/local_position/y", "m"),
    "pos_d": ("/local_position/z", "m"),
    "de": ("/actuators/elevator", "deg"),
    "de_left": ("/actuators/elevator_left", "deg"),
    "de_right": ("/actuators/elevator_right", "deg"),
    "da": ("/actuators/aileron", "deg"),
    "dr": ("/actuators/rudder", "deg"),
    "dstab": ("/actuators/stabilizer_diff", "deg"),
    "throttle": ("/actuators/throttle", "1"),
    "thrust": ("/engine/thrust", "N"),
}

#: the attitude is logged as a body(FRD)-to-NED quaternion, w x y z
QUATERNION_FIELDS = ("/attitude/q_w", "/attitude/q_x", "/attitude/q_y", "/attitude/q_z")

#: canonical channels an autopilot does not log (air-relative body velocities are derived)
NOT_LOGGED = ("u", "v", "w", "phi", "theta", "psi")


def euler_to_quaternion(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> tuple[np.ndarray, ...]:
    """Body-to-NED Hamilton quaternion (w, x, y, z) of 3-2-1 Euler angles (rad)."""
    cr, sr = np.cos(phi / 2), np.sin(phi / 2)
    cp, sp = np.cos(theta / 2), np.sin(theta / 2)
    cy, sy = np.cos(psi / 2), np.sin(psi / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def to_autopilot_layout(flight: FlightData) -> FlightData:
    """Rename and convert a canonical (SI) flight to the autopilot's topics and units.

    Channels without a place in :data:`AUTOPILOT_LAYOUT` are kept under ``/fdtool/<name>``.
    """
    out: list[Channel] = []
    for c in flight:
        if c.name in NOT_LOGGED:
            continue
        name, unit = AUTOPILOT_LAYOUT.get(c.name, (f"/fdtool/{c.name}", c.unit))
        out.append(Channel(name, c.time, parse_unit(unit).from_si(c.values), unit))
    if all(k in flight for k in ("phi", "theta", "psi")):
        t = flight["phi"].time
        quat = euler_to_quaternion(flight.values("phi"), flight.values("theta"), flight.values("psi"))
        out.extend(Channel(n, t, v, "1") for n, v in zip(QUATERNION_FIELDS, quat))
    return FlightData(out, flight.meta, flight.history)


def channel_map_dict() -> dict[str, Any]:
    """The ``[channels]`` table that reads :func:`to_autopilot_layout` logs (every entry optional).

    Entries name no unit: the log's own units (MCAP channel metadata) are used and
    checked against the canonical dimension.
    """
    d: dict[str, Any] = {k: {"source": src, "optional": True} for k, (src, _) in AUTOPILOT_LAYOUT.items()}
    d["quaternion"] = {"source": list(QUATERNION_FIELDS), "frame": "NED-FRD", "optional": True}
    return d


CHANNEL_MAP = ChannelMap.from_dict(channel_map_dict(), "fdtool.sim.logger")
