"""Real small-UAV flight without vanes: CMU ALFA Carbon-Z (ArduPlane, 10 Hz IMU, pitot, GNSS velocity).

Run as a user would: ``fdtool compat`` with ``configs/alfa.toml`` (``[sensors] air_data =
"pitot"``) on the folder of topic CSVs.  The reconstruction gives α, β and the wind from
GNSS velocity, attitude and the pitot, and its table and warnings agree: every parameter
the table reports as undetermined has a warning, and no determined one has.
"""

from __future__ import annotations

import json
import re
import warnings

import numpy as np
import pytest

from fdtool.pipeline import process_flight
from fdtool.settings import Settings

from ._alfa import DEG, load

pytestmark = pytest.mark.realdata


@pytest.fixture(scope="module")
def alfa_run(flight_data_dir, configs_dir, tmp_path_factory):
    folder = flight_data_dir / "alfa"
    if not folder.is_dir():
        pytest.skip(f"{folder} not found")
    out = tmp_path_factory.mktemp("alfa") / "compat"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        # what ``fdtool compat`` runs: the pipeline up to its compat stage, on the flight before the
        # engine cut at 116 s
        settings = Settings.from_dict({"maneuvers": {"segments": [[0.0, 110.0]]}, "report": {"figures": False}})
        o = process_flight(folder, configs_dir / "alfa.toml", settings, stop_after="compat", dest=out)
    assert o.status == "ok", o.error
    outcome = json.loads((out / "outcome.json").read_text())
    return o.compat, json.loads((out / "compat.json").read_text()), [str(w.message) for w in caught], folder, outcome


def test_alfa_table_and_warnings_agree(alfa_run):
    res, d, caught, _, outcome = alfa_run
    rows = {r["parameter"]: r for r in d["parameters"]}
    warned = {m.group(1) for w in d["warnings"] for m in [re.search(r"parameter (\S+) is not determined", w)] if m}
    undetermined = {p for p, r in rows.items() if not r["determined"]}
    assert warned == undetermined
    # the wind is reported once per component, determined, and no warning says otherwise
    assert list(res.table["parameter"]).count("wind_n") == 1
    assert rows["wind_n"]["determined"] and rows["wind_e"]["determined"]
    assert not any("wind" in w and "not determined" in w for w in d["warnings"] + caught + outcome["warnings"])
    # the run's own warnings (outcome.json) say what compat.json says, no more and no less
    in_outcome = {m.group(1) for w in outcome["warnings"]
                  for m in [re.search(r"parameter (\S+) is not determined", w)] if m}
    assert in_outcome == undetermined
    wind = d["info"]["wind"]
    assert wind["determined"] and wind["warnings"] == []
    # one estimator gives the wind: the output-error fit (at the pipeline's 19.4 Hz, the pitot's
    # rate, it determines it) or, where it could not, the direct airspeed fit, whose rows say so
    for p in ("wind_n", "wind_e"):
        if "fit" in wind:
            assert wind["fit"]["method"] == "airspeed" and rows[p]["source"].startswith("inertial velocity")
            assert rows[p]["note"]
        else:
            assert rows[p]["source"] == "output-error fit"
    assert [rows[p]["value"] for p in ("wind_n", "wind_e")] == pytest.approx(wind["wind_ned_mps"][:2], rel=1e-12)


def test_alfa_pitot_only_flight_gets_alpha_beta_and_wind(alfa_run, flight_data_dir):
    res, d, _, folder, _ = alfa_run
    assert res.info["converged"]
    tb = res.table.set_index("parameter")
    w = np.array([tb.loc["wind_n", "value"], tb.loc["wind_e", "value"]])
    s = np.array([tb.loc["wind_n", "stderr"], tb.loc["wind_e", "stderr"]])
    # the wind from the wind triangle (the aircraft circles through 600 deg of heading)
    assert np.hypot(*w) < 8.0 and np.all(s < 2.0)
    _, wind_ap = load(folder)
    # same order as ArduPilot's own estimate (whose sign convention in this export is unclear)
    assert abs(np.hypot(*w) - np.hypot(*wind_ap)) < 2.5
    c = res.corrected
    assert {"alpha", "beta", "wind_n", "wind_e"} <= set(c.names)
    for name in ("alpha", "beta"):
        ch = c[name]
        assert ch.meta["reconstructed"] and "vn ve vd phi theta psi V" in ch.source
        assert np.all(np.isfinite(ch.values))
    # measured airspeed is kept as the pitot's
    assert not c["V"].meta.get("reconstructed")
    alpha, beta = c.values("alpha"), c.values("beta")
    assert abs(np.median(alpha)) < 6 * DEG and abs(np.median(beta)) < 5 * DEG
    # rate-gyro biases of a MEMS IMU: under a few deg/s
    for p in ("p_bias", "q_bias", "r_bias"):
        if tb.loc[p, "determined"]:
            assert abs(tb.loc[p, "value"]) < 3 * DEG
    checks = {k for k, _ in res.skipped}
    assert "alpha scale/bias" in checks and "beta scale/bias" in checks
