"""Real small-UAV flight without vanes: CMU ALFA Carbon-Z (ArduPlane, 10 Hz IMU, pitot, GNSS velocity)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.kinematics import reconstruct

from ._alfa import DEG, load

pytestmark = pytest.mark.realdata


def test_alfa_pitot_only_flight_gets_alpha_beta_and_wind(flight_data_dir):
    folder = flight_data_dir / "alfa"
    if not folder.is_dir():
        pytest.skip(f"{folder} not found")
    fl, wind_ap = load(folder)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = reconstruct(fl, None)
    assert res.info["converged"]
    tb = res.table.set_index("parameter")
    assert list(tb.index).count("wind_n") == 1
    # the wind from the wind triangle (the aircraft circles through 600 deg of heading)
    assert tb.loc["wind_n", "determined"] and tb.loc["wind_e", "determined"]
    w = np.array([tb.loc["wind_n", "value"], tb.loc["wind_e", "value"]])
    assert np.hypot(*w) < 8.0
    # same order as ArduPilot's own estimate (whose sign convention in this export is unclear)
    assert abs(np.hypot(*w) - np.hypot(*wind_ap)) < 2.5
    c = res.corrected
    assert {"alpha", "beta", "wind_n", "wind_e"} <= set(c.names)
    alpha, beta = c.values("alpha"), c.values("beta")
    assert np.all(np.isfinite(alpha)) and np.all(np.isfinite(beta))
    assert abs(np.median(alpha)) < 6 * DEG and abs(np.median(beta)) < 5 * DEG
    # rate-gyro biases of a MEMS IMU: under a few deg/s
    for p in ("p_bias", "q_bias", "r_bias"):
        if tb.loc[p, "determined"]:
            assert abs(tb.loc[p, "value"]) < 3 * DEG
    checks = {k for k, _ in res.skipped}
    assert "alpha scale/bias" in checks and "beta scale/bias" in checks
