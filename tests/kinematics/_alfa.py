"""Canonical flight from the CMU ALFA Carbon-Z CSV topics (ROS FLU / ENU; ArduPilot attitude in deg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fdtool.flight import Channel, FlightData

DEG = np.pi / 180.0
P = "/mavros/"

# canonical -> (source channel, factor to SI) ; FLU -> FRD negates y and z, ENU -> NED swaps x/y, negates z
MAP = {
    "p": (P + "imu/data_raw/angular_velocity.x", 1.0), "q": (P + "imu/data_raw/angular_velocity.y", -1.0),
    "r": (P + "imu/data_raw/angular_velocity.z", -1.0),
    "ax": (P + "imu/data_raw/linear_acceleration.x", 1.0), "ay": (P + "imu/data_raw/linear_acceleration.y", -1.0),
    "az": (P + "imu/data_raw/linear_acceleration.z", -1.0),
    "phi": (P + "nav_info/roll/measured", DEG), "theta": (P + "nav_info/pitch/measured", DEG),
    "psi": (P + "nav_info/yaw/measured", DEG), "V": (P + "nav_info/airspeed/measured", 1.0),
    "vn": (P + "local_position/velocity/twist.linear.y", 1.0), "ve": (P + "local_position/velocity/twist.linear.x", 1.0),
    "vd": (P + "local_position/velocity/twist.linear.z", -1.0),
}
UNITS = {"p": "rad/s", "q": "rad/s", "r": "rad/s", "ax": "m/s^2", "ay": "m/s^2", "az": "m/s^2", "phi": "rad",
         "theta": "rad", "psi": "rad", "V": "m/s", "vn": "m/s", "ve": "m/s", "vd": "m/s"}


def load(folder: Path, rate_hz: float = 10.0, t_end: float = 110.0) -> tuple[FlightData, np.ndarray]:
    """The ALFA flight before the engine cut as a uniform canonical flight, and ArduPilot's wind (N, E), m/s."""
    import warnings

    from fdtool import read
    from fdtool.errors import DataQualityWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataQualityWarning)
        raw = read(folder)
    chans = []
    for name, (src, f) in MAP.items():
        c = raw[src]
        v = c.values * f
        if name == "psi":
            v = np.unwrap(v)  # ±180 deg heading
        chans.append(Channel(name, c.time, v, UNITS[name], source=src))
    fl = FlightData(chans, {"flight_id": "alfa_carbonZ"})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DataQualityWarning)
        fl = fl.resample(rate_hz, t_end=t_end)
    w = raw[P + "wind_estimation/twist.linear.x"]
    sel = w.time <= t_end
    wind_ap = np.array([np.mean(raw[P + "wind_estimation/twist.linear.y"].values[sel]), np.mean(w.values[sel])])
    return fl, wind_ap
