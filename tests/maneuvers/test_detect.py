"""Detection, input-type recognition and rating on simulated flights with known maneuvers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fdtool.errors import ConfigError, DataQualityWarning, FdtoolError
from fdtool.flight import Channel, FlightData
from fdtool.maneuvers import Segment, classify_input, detect_maneuvers, manual_segments
from fdtool.settings import ManeuverSettings, Settings

from .simflight import DEG, aircraft, make_flight

SPEC = (
    "de:doublet@10,width=1,amp=2;de:3211@30,dt=0.5,amp=2;de:multisine@50,T=12,fmax=2,amp=1.5;"
    "da:doublet@80,width=1.5,amp=8;dr:3211@100,dt=0.7,amp=3;da:multisine@120,T=15,fmax=2,amp=8;"
    "de:pulse@150,width=2,amp=2;dr:sweep@170,T=20,f0=0.2,f1=1.5,amp=3;da,dr:multisine@200,T=20,fmax=2,amp=8/3;"
    "de:sweep@230,T=20,f0=0.1,f1=2,amp=1,type=log"
)


def _match(truth: dict, segs: list[Segment], tol: float = 1.0) -> Segment | None:
    for s in segs:
        if s.axis == truth["axis"] and abs(s.t_start - truth["t_start"]) <= tol and abs(s.t_end - truth["t_end"]) <= tol:
            return s
    return None


@pytest.fixture(scope="module")
def flights():
    return [make_flight(SPEC, 260.0, seed=seed) for seed in (1, 2, 3)]


def test_truth_recovery_found_boundaries_and_kinds(flights):
    found = total = 0
    kinds_right = kinds_total = 0
    for sf in flights:
        segs = detect_maneuvers(sf.flight, aircraft())
        for m in sf.maneuvers:
            total += 1
            s = _match(m, segs)
            if s is None:
                continue
            found += 1
            if m["kind"] in ("doublet", "3-2-1-1", "multisine"):
                kinds_total += 1
                kinds_right += s.kind == m["kind"]
                assert s.kind == m["kind"], (m, s.kind, s.evidence["input"])
            # the controls moved are the ones the truth drove
            assert set(s.controls) == set(m["channels"])
        # nothing found that is not in the truth
        assert len(segs) == len(sf.maneuvers)
    assert found / total >= 0.95
    assert kinds_right == kinds_total > 0


def test_sweeps_and_pulses_recognised(flights):
    segs = detect_maneuvers(flights[0].flight, aircraft())
    for m in flights[0].maneuvers:
        if m["kind"] in ("sweep", "pulse"):
            assert _match(m, segs).kind == m["kind"]


@pytest.mark.parametrize("gust_deg,noise_scale", [(0.1, 1.0), (0.5, 1.0), (0.3, 3.0)])
def test_trim_with_turbulence_and_noise_is_never_usable(gust_deg, noise_scale):
    sf = make_flight("", 300.0, seed=11, gust_deg=gust_deg, noise_scale=noise_scale)
    segs = detect_maneuvers(sf.flight, aircraft())
    assert all(s.rating == "poor" for s in segs)


def test_trim_periods_between_maneuvers_hold_no_segment(flights):
    sf = flights[1]
    segs = detect_maneuvers(sf.flight, aircraft())
    for s in segs:
        # every segment overlaps a true maneuver
        assert any(s.t_start < m["t_end"] + 1 and s.t_end > m["t_start"] - 1 for m in sf.maneuvers)


def test_snr_threshold_effect():
    """Seed 002: SNR ≥ 3 usable, ≥ 10 good; raising the threshold drops weak maneuvers."""
    # noisy sensors (10x) and a small doublet: response SNR between 3 and 10
    sf = make_flight("de:doublet@10,width=1,amp=0.6", 30.0, seed=3, noise_scale=10.0)
    base = detect_maneuvers(sf.flight, aircraft())
    assert len(base) == 1
    s = base[0]
    assert 3.0 <= s.snr < 10.0 and s.rating == "usable"
    assert s.evidence["criteria"]["snr_usable"] and not s.evidence["criteria"]["snr_good"]
    lowered = detect_maneuvers(sf.flight, aircraft(), ManeuverSettings(snr_good=s.snr * 0.9))
    assert lowered[0].rating == "good"
    raised = detect_maneuvers(sf.flight, aircraft(), ManeuverSettings(snr_usable=s.snr * 2, snr_good=s.snr * 3))
    assert all(g.rating == "poor" for g in raised)


def test_correlation_threshold_effect():
    """Seed 002: |r| ≥ 0.9 between regressors spoils a maneuver; the threshold is a tuning parameter."""
    t = np.arange(0, 60, 0.02)
    # a slow sine: alpha follows de quasi-statically, the two regressors are collinear
    u = np.where((t >= 10) & (t < 50), 1.5 * DEG * np.sin(2 * np.pi * 0.1 * (t - 10)), 0.0)
    sf = make_flight("", 60.0, seed=3, extra={"de": u})
    segs = detect_maneuvers(sf.flight, aircraft(), ManeuverSettings(cond_usable=1e6, cond_good=1e6))
    assert len(segs) == 1
    s = segs[0]
    assert s.max_corr >= 0.9 and s.rating == "poor"
    assert s.evidence["most_correlated"] in ("alpha/de", "de/alpha")
    assert not s.evidence["criteria"]["corr_below_threshold"]
    # with the default conditioning limits the near-collinear pair also costs a rank (HDSIdent's check)
    d = detect_maneuvers(sf.flight, aircraft())[0]
    assert d.condition_number > 1000 and d.evidence["effective_rank"] < len(d.evidence["regressors_excited"])
    relaxed = detect_maneuvers(sf.flight, aircraft(),
                               ManeuverSettings(corr_threshold=0.999, cond_usable=1e6, cond_good=1e6))
    assert relaxed[0].rating in ("usable", "good")
    # a 3-2-1-1 decorrelates them
    sf2 = make_flight("de:3211@10,dt=0.5,amp=2", 30.0, seed=3)
    s2 = detect_maneuvers(sf2.flight, aircraft())[0]
    assert s2.max_corr < 0.9 and s2.rating == "good"


def test_power_threshold_effect():
    """Seed 002: a higher power threshold demands inputs closer to the modes; a lower one lets more through."""
    # short period ≈ 0.45 Hz: a 1.1 s doublet excites it, a 4 s doublet mostly lies below it
    sf = make_flight("de:doublet@10,width=1.1,amp=1;de:doublet@30,width=4,amp=1", 50.0, seed=3)
    band = (0.3, 0.7)

    def run(pt):
        return detect_maneuvers(sf.flight, aircraft(), ManeuverSettings(band_hz=band, power_threshold=pt))

    low, mid, high = run(0.1), run(0.5), run(0.95)
    fast = lambda segs: [s for s in segs if s.t_start < 20]  # noqa: E731
    slow = lambda segs: [s for s in segs if s.t_start >= 20]  # noqa: E731
    assert len(fast(low)) == 1 and len(slow(low)) == 1
    assert fast(low)[0].evidence["band_fraction"] > slow(low)[0].evidence["band_fraction"]
    assert slow(low)[0].evidence["criteria"]["band_power"]
    # at 0.5 the slow doublet no longer excites the band enough to be rated
    assert len(fast(mid)) == 1 and fast(mid)[0].evidence["criteria"]["band_power"]
    assert all(not s.evidence["criteria"]["band_power"] and s.rating == "poor" for s in slow(mid))
    assert high == []


def test_window_length_and_merge_gap():
    """Boundaries come from the control, not the windows: a longer window does not blur them.

    Control activity closer than ``merge_gap_s`` is one maneuver.
    """
    sf = make_flight("de:doublet@10,width=1,amp=2;de:doublet@16,width=1,amp=2", 40.0, seed=4)
    for w in (2.0, 4.0, 8.0):
        segs = detect_maneuvers(sf.flight, aircraft(), ManeuverSettings(window_s=w, merge_gap_s=1.0))
        assert [round(s.t_start, 1) for s in segs] == [10.0, 16.0]
        assert [round(s.t_end) for s in segs] == [12, 18]
    merged = detect_maneuvers(sf.flight, aircraft(), ManeuverSettings(window_s=8.0, merge_gap_s=5.0))
    assert len(merged) == 1 and merged[0].t_start == pytest.approx(10, abs=0.1)
    assert merged[0].t_end == pytest.approx(18, abs=0.1)


def test_predicted_stderr_matches_monte_carlo_of_equation_error():
    """σ from the information matrix equals the scatter of OLS estimates over noise realisations."""
    ac = aircraft()
    sf = make_flight("de:3211@5,dt=0.5,amp=2", 20.0, seed=8, noise_scale=0.0, gust_deg=0.0)
    f = sf.flight
    t = f.time
    sigma_qdot = 0.002
    rng = np.random.default_rng(9)
    flight = f.with_channels([Channel("qdot", t, 0.01 * np.sin(t) + sigma_qdot * rng.standard_normal(t.size), "rad/s^2")])
    seg = detect_maneuvers(flight, ac)[0]
    se = seg.predicted_stderr
    assert {"Cm_0", "Cm_alpha", "Cm_q", "Cm_de", "CZ_alpha"} <= set(se)
    i0, i1 = np.searchsorted(t, [seg.t_start, seg.t_end + 1e-9])
    V, rho = ac.flight_condition["V_mps"], ac.flight_condition["rho_kgm3"]
    qbar = 0.5 * rho * V**2
    X = np.column_stack([np.ones(i1 - i0), f.values("alpha")[i0:i1], f.values("q")[i0:i1] * ac.chord_m / (2 * V),
                         f.values("de")[i0:i1]])
    est = []
    for k in range(200):
        noise = np.random.default_rng(100 + k).standard_normal(i1 - i0) * sigma_qdot
        cm = ac.Iyy_kgm2 * noise / (qbar * ac.wing_area_m2 * ac.chord_m)
        est.append(np.linalg.lstsq(X, cm, rcond=None)[0])
    sd = np.std(est, axis=0)
    # the noise estimate of qdot (from the data, MAD) and 200 samples: 15 %
    for name, v in zip(("Cm_0", "Cm_alpha", "Cm_q", "Cm_de"), sd):
        assert se[name] == pytest.approx(v, rel=0.15), name
    # aileron and rudder never moved: their derivatives cannot be determined (no lateral segment at all)
    assert all(s.axis == "longitudinal" for s in detect_maneuvers(flight, ac))


def test_unmoved_control_derivatives_are_infinite():
    sf = make_flight("da:doublet@10,width=1.5,amp=8", 30.0, seed=2)
    seg = detect_maneuvers(sf.flight, aircraft())[0]
    assert seg.axis == "lateral" and seg.controls == ("da",)
    assert math.isinf(seg.predicted_stderr["Cl_dr"]) and math.isfinite(seg.predicted_stderr["Cl_da"])
    assert seg.to_dict()["predicted_stderr"]["Cl_dr"] is None
    # without geometry nothing is predicted, and the evidence says why
    seg2 = detect_maneuvers(sf.flight, None)[0]
    assert seg2.predicted_stderr == {} and "note" in seg2.evidence["stderr_basis"]


def test_manual_segments_replace_detection(flights):
    f = flights[0].flight
    s = ManeuverSettings(segments=((29.0, 35.0), (79.0, 85.0)))
    segs = detect_maneuvers(f, aircraft(), s)
    assert [g.kind for g in segs] == ["manual", "manual"]
    assert [g.axis for g in segs] == ["longitudinal", "lateral"]
    assert segs[0].t_start == pytest.approx(29.0, abs=0.02) and segs[0].t_end == pytest.approx(35.0, abs=0.02)
    assert segs[0].rating in ("usable", "good")
    direct = manual_segments([(29.0, 35.0)], f)
    assert direct[0].t_start == segs[0].t_start and direct[0].predicted_stderr == {}
    # settings from TOML-like dicts carry segments too
    st = Settings.from_dict({"maneuvers": {"segments": [[29, 35]]}})
    assert detect_maneuvers(f, aircraft(), st.maneuvers)[0].kind == "manual"


def test_manual_segment_errors(flights):
    f = flights[0].flight
    with pytest.raises(ConfigError, match="end must be after start"):
        manual_segments([(30.0, 20.0)], f)
    with pytest.raises(ConfigError, match="outside the flight"):
        manual_segments([(500.0, 600.0)], f)
    with pytest.raises(ConfigError, match="pair"):
        manual_segments([(1.0,)], f)
    with pytest.warns(DataQualityWarning, match="clipped"):
        segs = manual_segments([(250.0, 300.0)], f)
    assert segs[0].t_end <= f.t_end


def test_bad_input():
    t = np.arange(0, 10, 0.1)
    ragged = FlightData([Channel("de", t, np.zeros_like(t)), Channel("q", t[:-5] + 0.03, np.zeros(t.size - 5))])
    with pytest.raises(FdtoolError, match="resample"):
        detect_maneuvers(ragged, None)
    sf = make_flight("de:doublet@5,width=1,amp=2", 20.0, seed=1)
    with pytest.raises(ConfigError, match="step_s"):
        detect_maneuvers(sf.flight, None, ManeuverSettings(step_s=0.0))
    with pytest.raises(ConfigError, match="snr_usable"):
        detect_maneuvers(sf.flight, None, ManeuverSettings(snr_usable=20, snr_good=10))
    with pytest.raises(ConfigError, match="band_hz"):
        detect_maneuvers(sf.flight, None, ManeuverSettings(band_hz=(3.0, 1.0)))
    with pytest.raises(ConfigError, match="ManeuverSettings"):
        detect_maneuvers(sf.flight, None, Settings())
    # no controls logged: nothing to detect, no error
    assert detect_maneuvers(sf.flight.drop(["de", "da", "dr"]), None) == []
    # NaNs in a channel: warned and bridged
    v = sf.flight.values("alpha").copy()
    v[100:110] = np.nan
    with pytest.warns(DataQualityWarning, match="alpha"):
        segs = detect_maneuvers(sf.flight.with_channels([sf.flight["alpha"].replace(values=v)]), None)
    assert len(segs) == 1


def test_deterministic(flights):
    a = detect_maneuvers(flights[2].flight, aircraft())
    b = detect_maneuvers(flights[2].flight, aircraft())
    assert [x.to_dict() for x in a] == [y.to_dict() for y in b]


def test_segment_json_round_trip(flights):
    segs = detect_maneuvers(flights[0].flight, aircraft())
    for s in segs:
        d = json.loads(json.dumps(s.to_dict(), allow_nan=False))
        back = Segment.from_dict(d)
        assert (back.t_start, back.t_end, back.axis, back.kind, back.rating) == (s.t_start, s.t_end, s.axis, s.kind, s.rating)
        for k, v in s.predicted_stderr.items():
            assert back.predicted_stderr[k] == pytest.approx(v) or (math.isinf(v) and math.isinf(back.predicted_stderr[k]))
    with pytest.raises(ValueError):
        Segment(1.0, 0.5, "longitudinal", "doublet")
    with pytest.raises(ValueError):
        Segment(0.0, 1.0, "vertical", "doublet")


@pytest.mark.parametrize("kind,expected", [
    ([0, 0, 1, 1, -1, -1, 0, 0], "doublet"),
    ([0] + [1] * 6 + [-1] * 4 + [1] * 2 + [-1] * 2 + [0], "3-2-1-1"),
    ([0, 1, 1, 1, 1, 0], "pulse"),
    ([0, 1, 1, -1, -1, 1, 1, 0], "other"),
])
def test_classify_shapes(kind, expected):
    u = np.repeat(np.array(kind, dtype=float), 10) * 0.03
    assert classify_input(u, 20.0, 0.0)[0] == expected


def test_correlation_rate_criterion():
    """Seed 002's correlation rate: windows whose regressor correlations jump about do not pass."""
    sf = make_flight("de:3211@10,dt=0.5,amp=2", 30.0, seed=5)
    from fdtool.maneuvers.detect import LONGITUDINAL, FlightView, passing_windows, scan_axis

    s = ManeuverSettings()
    f = scan_axis(FlightView(sf.flight, s.band_hz), LONGITUDINAL, s)
    inside = (f.t_start >= 10.0) & (f.t_end <= 14.0)
    entering = (f.t_start < 10.0) & (f.t_end > 10.0)
    # steady inside the maneuver, jumping while the input enters the windows
    assert np.median(f.corr_rate[inside]) < np.max(f.corr_rate[entering])
    assert passing_windows(f, s).any()
    strict = ManeuverSettings(corr_rate_max=0.0)
    assert not passing_windows(f, strict).any()
    assert detect_maneuvers(sf.flight, aircraft(), strict) == []
