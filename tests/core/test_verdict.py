"""The verdict rules (fdtool.verdict): one test per rule, and a good flight accepted."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fdtool.aircraft import AircraftConfig
from fdtool.flight import Channel, FlightData
from fdtool.settings import Settings
from fdtool.verdict import (NONWHITE_FRACTION, REJECT_R2, Verdict, judge, model_findings, poor_reason, worst)
from fdtool.vocabulary import Segment

from tests.report._results import ols_result

T = np.arange(0.0, 60.0, 0.02)


def _aircraft() -> AircraftConfig:
    return AircraftConfig(name="Test", wing_area_m2=49.2, span_m=11.8, chord_m=4.9, mass_kg=17000.0,
                          Ixx_kgm2=3e4, Iyy_kgm2=1.6e5, Izz_kgm2=1.9e5)


def _flight(**change) -> FlightData:
    """A steady flight at 200 m/s, 3000 m, with small motions; ``change`` replaces channels."""
    s = np.sin(0.7 * T)
    ch = {"de": 0.02 * s, "da": 0.02 * s, "dr": 0.01 * s, "p": 0.05 * s, "q": 0.02 * s, "r": 0.01 * s,
          "phi": 0.1 * s, "theta": 0.05 + 0.01 * s, "alpha": 0.05 + 0.01 * s, "beta": 0.01 * s,
          "V": 200.0 + s, "h": 3000.0 + 5 * s, "ax": 0.5 + 0 * s, "ay": 0.1 * s, "az": -9.81 + 0.5 * s}
    ch.update(change)
    return FlightData([Channel(n, T, v, "") for n, v in ch.items()], {"path": "x.csv"})


def _segments(axes=("longitudinal", "lateral"), rating="good") -> list[Segment]:
    out = []
    for k, axis in enumerate(axes):
        out.append(Segment(t_start=5.0 + 20 * k, t_end=20.0 + 20 * k, axis=axis, kind="doublet",
                           controls=("de",) if axis == "longitudinal" else ("da", "dr"), rating=rating,
                           snr=30.0, max_corr=0.3, dominant_freq_hz=0.5, condition_number=4.0))
    return out


def _results(axes=("longitudinal", "lateral")):
    out = []
    if "longitudinal" in axes:
        out.append(ols_result("Cm", names=("Cm_alpha", "Cm_q", "Cm_de", "Cm_0"), truth=(-0.4, -8.0, -0.6, 0.01)))
    if "lateral" in axes:
        out.append(ols_result("Cl", names=("Cl_beta", "Cl_p", "Cl_da", "Cl_0"), truth=(-0.1, -0.4, 0.05, 0.001),
                              seed=1))
    return out


def _judge(flight=None, segments=None, results=None, warnings=()):
    segs = _segments() if segments is None else segments
    used = [s for s in segs if s.rating != "poor"]
    return judge(_flight() if flight is None else flight, _aircraft(), segs, used,
                 _results() if results is None else results, list(warnings), Settings())


def test_good_flight_is_accepted():
    v = _judge()
    assert v.verdict == "accepted", v.findings
    assert set(v.models.values()) == {"accepted"}
    assert v.axes["longitudinal"].startswith("identified: Cm")
    assert v.axes["lateral"].startswith("identified: Cl")
    assert v.counts()["error"] == v.counts()["caution"] == 0


def test_departed_flight_is_rejected_with_every_model():
    phi = np.where(T > 30, np.minimum((T - 30) * 0.5, 3.0), 0.0)  # rolls past 120 deg in the lateral maneuver
    v = _judge(flight=_flight(phi=phi))
    assert v.verdict == "rejected"
    assert set(v.models.values()) == {"rejected"}
    assert any(f.rule == "departed" and f.severity == "error" and "bank" in f.message for f in v.findings)


def test_departure_warning_of_a_stage_rejects():
    v = _judge(warnings=["read: simulated flight departed: h = -4986 m at 400 s"])
    assert v.verdict == "rejected" and any(f.rule == "departed" for f in v.findings)


def test_implausible_data_rejects():
    v = _judge(flight=_flight(h=-634.0 + 0 * T))
    assert v.verdict == "rejected"
    assert [f.rule for f in v.findings if f.severity == "error"] == ["implausible-data"]
    v = _judge(flight=_flight(az=np.where(T > 10, -200.0, -9.81)))
    assert any(f.rule == "implausible-data" and "az" in f.message for f in v.findings)


def test_one_axis_unexcited_is_review_and_said_per_axis():
    v = _judge(segments=_segments(("longitudinal",)), results=_results(("longitudinal",)))
    assert v.verdict == "review"
    assert v.models == {"Cm (ee)": "accepted"}
    assert v.axes["lateral"].startswith("not identified: no lateral maneuver found")
    assert [f.rule for f in v.findings if f.severity == "caution"] == ["axis-unexcited"]


def test_axis_not_logged_is_a_note():
    fl = _flight().drop(["da", "dr"])
    v = _judge(flight=fl, segments=_segments(("longitudinal",)), results=_results(("longitudinal",)))
    assert v.verdict == "accepted"
    assert "no da/dr" in v.axes["lateral"].replace("dstab", "").replace("/ ", "") or "not logged" in v.axes["lateral"]
    assert any(f.rule == "axis-not-logged" and f.severity == "note" for f in v.findings)


def test_axis_with_only_poor_maneuvers_says_why_and_how_to_admit_them():
    segs = _segments()
    ev = {"criteria": {"snr_usable": True, "controls_moved": True, "corr_below_threshold": False,
                       "cond_usable": True, "band_power": True}, "most_correlated": ["beta", "p"]}
    segs[1] = dataclasses.replace(segs[1], rating="poor", max_corr=0.93, evidence=ev)
    v = _judge(segments=segs, results=_results(("longitudinal",)))
    assert v.verdict == "review"
    text = v.axes["lateral"]
    assert "all 1 lateral maneuver(s) rated poor" in text and "|r| = 0.93" in text and "beta / p" in text
    f = [f for f in v.findings if f.rule == "axis-unexcited"][0]
    assert "--set maneuvers.corr_threshold=0.94" in f.remedy and "--segment 25.00:40.00" in f.remedy
    reason, remedy = poor_reason(segs[1], Settings())
    assert "maneuvers.corr_threshold = 0.9" in reason


def test_poor_fit_review_and_very_poor_fit_rejected():
    r = ols_result()
    low = dataclasses.replace(r, fit={**r.fit, "r2": 0.4})
    assert [f.severity for f in model_findings(low) if f.rule == "poor-fit"] == ["caution"]
    none = dataclasses.replace(r, fit={**r.fit, "r2": REJECT_R2 / 4})
    v = _judge(results=[none, _results(("lateral",))[0]])
    assert v.models["Cm (ee)"] == "rejected" and v.models["Cl (ee)"] == "accepted" and v.verdict == "rejected"


def test_structured_residuals_are_a_caution():
    r = ols_result()
    t = r.time
    # the measured output with a slow oscillation the model does not have
    slow = dataclasses.replace(r, measured=r.measured + 0.01 * np.sin(2 * np.pi * 0.3 * t))
    v = _judge(results=[slow, _results(("lateral",))[0]])
    f = [f for f in v.findings if f.rule == "non-white-residuals"]
    assert f and f[0].scope == "Cm (ee)" and v.models["Cm (ee)"] == "review"
    assert v.models["Cl (ee)"] == "accepted"
    assert not [f for f in model_findings(r, {"Cm": NONWHITE_FRACTION / 2}) if f.rule == "non-white-residuals"]


def test_methods_disagreeing_is_a_caution():
    r = ols_result()
    agree = {"with": "fd", "parameters": {"Cm_alpha": {"difference": 0.1, "combined_stderr": 0.01, "agrees": False},
                                          "Cm_q": {"difference": 0.0, "combined_stderr": 0.1, "agrees": True}}}
    f = [f for f in model_findings(dataclasses.replace(r, agreement=agree)) if f.rule == "methods-disagree"]
    assert len(f) == 1 and f[0].severity == "caution" and "Cm_alpha" in f[0].message and "Cm_q" not in f[0].message


def test_wide_interval_caution_for_a_primary_note_for_a_secondary():
    r = ols_result(noise=0.2)  # every derivative poorly determined
    sev = {f.message.split(" ")[0]: f.severity for f in model_findings(r) if f.rule == "wide-interval"}
    assert sev and set(sev.values()) == {"caution"} and set(sev) <= {"Cm_alpha", "Cm_q", "Cm_de"}
    r = ols_result("Cn", names=("Cn_beta", "Cn_r", "Cn_da", "Cn_0"), truth=(0.1, -0.2, 1e-5, 0.0))
    sev = {f.message.split(" ")[0]: f.severity for f in model_findings(r) if f.rule == "wide-interval"}
    assert sev == {"Cn_da": "note"}  # near zero: a wide relative σ is not a caution


def test_envelope_spread_is_a_caution():
    V = np.where(T < 25, 150.0, 220.0)
    v = _judge(flight=_flight(V=V))
    assert v.verdict == "review" and any(f.rule == "out-of-envelope" for f in v.findings)


def test_verdict_round_trip_and_worst():
    v = _judge(segments=_segments(("longitudinal",)), results=_results(("longitudinal",)))
    assert Verdict.from_dict(v.to_dict()) == v
    assert worst(["accepted", "rejected", "review"]) == "rejected" and worst([]) == "accepted"


@pytest.mark.parametrize("models,expected", [(["Cm", "CZ", "Cl", "Cn", "CY"], "accepted"), (["Cm", "CX"], "review")])
def test_sample_flight_verdict(models, expected):
    """The F-4 sample flight: accepted without the body-axis CX model, whose residuals are structured
    (R² 0.87, the issue's example); with CX, review, and the lateral axis said to be unidentified
    when its models are not asked for."""
    from pathlib import Path

    from fdtool.pipeline import process_flight

    repo = Path(__file__).resolve().parents[2]
    o = process_flight(repo / "sample_data/f4_doublets.mcap", repo / "configs/f4.toml",
                       Settings.from_toml(None, {"estimation.models": models, "estimation.methods": ["ee"]}))
    assert o.ok, o.error
    assert o.verdict.verdict == expected, [f for f in o.verdict.findings if f.severity != "note"]
    if "CX" in models:
        assert o.verdict.models["CX (ee)"] == "review" and o.verdict.models["Cm (ee)"] == "accepted"
        assert any(f.rule == "non-white-residuals" and f.scope == "CX (ee)" for f in o.verdict.findings)
        assert o.verdict.axes["lateral"].startswith("not identified")


def test_simulated_departure_in_the_truth_file():
    """The simulator records a departure in the truth file: during the maneuvers used it rejects, after
    them it is a note."""
    segs = _segments()
    used = segs
    early = {"departure": {"channel": "h", "t_s": 30.0, "message": "x: altitude -50 m, below 0 m"}}
    v = judge(_flight(), _aircraft(), segs, used, _results(), [], Settings(), truth=early)
    assert v.verdict == "rejected" and any(f.rule == "departed" and "-50 m" in f.message for f in v.findings)
    late = {"departure": {"channel": "h", "t_s": 55.0}}
    v = judge(_flight(), _aircraft(), segs, used, _results(), [], Settings(), truth=late)
    assert v.verdict == "accepted" and any(f.rule == "departed" and f.severity == "note" for f in v.findings)


def test_departed_simulated_flight_is_rejected_end_to_end(tmp_path):
    """The issue's case: an open-loop F-4 flight with maneuvers after it departed (the simulator's
    truth records the departure at 175 s): rejected, on the recorded departure and on the data."""
    import json
    import warnings

    from fdtool.io import write
    from fdtool.pipeline import process_flight
    from fdtool.sim.simulate import simulate_flight

    spec = ("de:doublet@5,width=1,amp=0.5;da:doublet@20,width=1,amp=1.5;dr:doublet@35,width=1,amp=1.5;"
            "de:doublet@250,width=1,amp=0.5;da:doublet@300,width=1,amp=1.5")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the departure warning and the diverged states' overflow
        sim = simulate_flight("f4", spec, 400.0, dt=0.05, fidelity="linear", autopilot="off", noise=0.05, seed=3)
    assert sim.truth["departure"] is not None
    log = write(sim.flight, tmp_path / "f4dep.csv")
    (tmp_path / "f4dep.csv.truth.json").write_text(json.dumps(sim.truth, default=str))
    from pathlib import Path

    cfg = Path(__file__).resolve().parents[2] / "configs" / "f4.toml"
    o = process_flight(log, cfg, Settings.from_toml(None, {"estimation.methods": ["ee"]}))
    assert o.ok, o.error
    assert o.verdict.verdict == "rejected" and set(o.verdict.models.values()) == {"rejected"}
    rules = {f.rule for f in o.verdict.findings if f.severity == "error"}
    assert {"departed", "implausible-data"} <= rules


def test_failure_verdict_only_for_a_flight_without_usable_maneuvers():
    """A flight whose maneuvers were all poor is rejected with the reason; other failures are not judged."""
    from fdtool.verdict import failure_verdict

    v = failure_verdict("NoUsableManeuverError", "x.ulg: no usable maneuver found (2 segment(s), all rated poor)")
    assert v is not None and v.verdict == "rejected"
    assert [(f.rule, f.severity, f.scope) for f in v.findings] == [("no-usable-maneuver", "error", "flight")]
    assert "--segment" in v.findings[0].remedy and set(v.axes) == {"longitudinal", "lateral"}
    assert failure_verdict("ReaderError", "x.ulg: no such file") is None
    assert failure_verdict("EstimationError", "singular") is None
