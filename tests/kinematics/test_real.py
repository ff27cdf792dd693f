"""Real flights: NASA F-18 HARV data-compatibility manoeuvres and Twin Otter flights (SIDPAC examples).

There is no truth for real data; the checks are that the reconstruction runs, converges,
fits the air data and attitude to about the instrument noise, and finds plausible
corrections: every determined error either small or not significant.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.errors import DataQualityWarning
from fdtool.kinematics import reconstruct

from ._real import DEG, load

pytestmark = pytest.mark.realdata

#: largest plausible instrument error of each kind (SI)
PLAUSIBLE = {"rate": 1.0 * DEG, "accel": 0.5, "scale": 0.2, "angle": 3.0 * DEG, "V": 5.0}

#: residual rms limits (SI): a few times the instrument noise of these data
RESID = {"V": 1.0, "alpha": 0.6 * DEG, "beta": 0.7 * DEG, "phi": 0.2 * DEG, "theta": 0.2 * DEG}


def _kind(p: str) -> str:
    if p[:1] in "pqr" and p.endswith("_bias") and len(p) == 6:
        return "rate"
    if p.startswith("a") and p.endswith("_bias") and len(p) == 7:
        return "accel"
    if p.endswith("_scale"):
        return "scale"
    return "V" if p == "V_bias" else "angle"


@pytest.mark.parametrize("name", ["compat_lon_example", "compat_lat_example", "dcmp_lon_example",
                                  "totter_lon_020213f1_018", "totter_lon_020213f1_017"])
def test_sidpac_flights_give_plausible_corrections(flight_data_dir, name):
    path = flight_data_dir / "sidpac" / f"{name}.mat"
    if not path.exists():
        pytest.skip(f"{path} not found")
    fl = load(path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = reconstruct(fl, None)
    assert res.info["converged"], name
    tb = res.table
    det = tb[tb["determined"]]
    assert len(det) >= 6
    for _, row in det.iterrows():
        dev = abs(row["value"] - row["nominal"])
        assert dev < PLAUSIBLE[_kind(row["parameter"])] or dev < 3 * row["stderr"], (name, row["parameter"])
    for c, lim in RESID.items():
        assert res.residuals[c]["rms"] < lim, (name, c, res.residuals[c]["rms"])
    # the corrected flight keeps every channel and stays finite
    assert res.corrected.names == fl.names
    assert all(np.all(np.isfinite(res.corrected.values(c))) for c in fl.names)


def test_harv_pitch_rate_bias_is_found(flight_data_dir):
    """compat_lon: the pitch-rate gyro bias is small and well determined; α needs a scale factor near 1.08."""
    path = flight_data_dir / "sidpac" / "compat_lon_example.mat"
    if not path.exists():
        pytest.skip(f"{path} not found")
    with pytest.warns(DataQualityWarning, match="'psi'.*repeats"):  # heading logged slower than 50 Hz
        res = reconstruct(load(path), None)
    tb = res.table.set_index("parameter")
    q = tb.loc["q_bias"]
    assert q["significant"] and abs(q["value"]) < 0.3 * DEG and q["stderr"] < 0.02 * DEG
    a = tb.loc["alpha_scale"]
    assert 1.0 < a["value"] < 1.15 and a["stderr"] < 0.05


def test_twin_otter_heading_is_flagged_as_held(flight_data_dir):
    """The Twin Otter heading is a slow, noisy sample-and-hold signal; the result says so."""
    path = flight_data_dir / "sidpac" / "totter_lon_020213f1_017.mat"
    if not path.exists():
        pytest.skip(f"{path} not found")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = reconstruct(load(path), None)
    assert any("'psi'" in w and "repeats" in w for w in res.warnings)
