"""Input signals, orthogonal multisines, input specs and ``fdtool design-input``."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import chirp

from fdtool.errors import ConfigError
from fdtool.sim.inputs import (
    InputEvent,
    build_inputs,
    design_input,
    doublet,
    events_to_maneuvers,
    frequency_sweep,
    orthogonal_multisine,
    parse_input_spec,
    pulse,
    relative_peak_factor,
    schroeder_phases,
    three_two_one_one,
)

DEG = math.pi / 180.0
T_FINE = np.round(np.arange(0.0, 30.0, 0.01), 10)


# --- step inputs ---------------------------------------------------------------
def test_doublet_timing_and_levels_exact():
    u = doublet(T_FINE, 5.0, 1.0, 0.03)
    assert np.all(u[(T_FINE >= 5.0) & (T_FINE < 6.0)] == 0.03)
    assert np.all(u[(T_FINE >= 6.0) & (T_FINE < 7.0)] == -0.03)
    assert np.all(u[(T_FINE < 5.0) | (T_FINE >= 7.0)] == 0.0)
    assert np.count_nonzero(u == 0.03) == 100 and np.count_nonzero(u == -0.03) == 100


def test_3211_timing_and_levels_exact():
    u = three_two_one_one(T_FINE, 2.0, 0.5, 0.02)
    edges = [2.0, 3.5, 4.5, 5.0, 5.5]
    levels = [0.02, -0.02, 0.02, -0.02]
    for (a, b), lev in zip(zip(edges[:-1], edges[1:]), levels):
        m = (T_FINE >= a - 1e-9) & (T_FINE < b - 1e-9)
        assert np.all(u[m] == lev), (a, b)
        assert np.count_nonzero(m) == round((b - a) / 0.01)
    assert np.all(u[(T_FINE < 2.0) | (T_FINE >= 5.5 - 1e-9)] == 0.0)


def test_pulse():
    u = pulse(T_FINE, 1.0, 2.0, -0.1)
    assert np.all(u[(T_FINE >= 1.0) & (T_FINE < 3.0 - 1e-9)] == -0.1)
    assert np.count_nonzero(u) == 200


@pytest.mark.parametrize("kind,method", [("linear", "linear"), ("log", "logarithmic")])
def test_sweep_matches_scipy_chirp(kind, method):
    t = np.arange(0, 40, 0.005)
    u = frequency_sweep(t, 5.0, 20.0, 0.1, 2.0, 0.02, kind=kind)
    m = (t >= 5.0) & (t < 25.0)
    ref = 0.02 * chirp(t[m] - 5.0, f0=0.1, t1=20.0, f1=2.0, method=method, phi=-90.0)
    np.testing.assert_allclose(u[m], ref, atol=1e-12)
    assert np.all(u[~m] == 0.0)
    assert u[m][0] == 0.0


def test_generators_reject_bad_widths():
    with pytest.raises(ConfigError, match="doublet width"):
        doublet(T_FINE, 0.0, 0.0, 1.0)
    with pytest.raises(ConfigError, match="3-2-1-1 dt"):
        three_two_one_one(T_FINE, 0.0, -1.0, 1.0)
    with pytest.raises(ConfigError, match="sweep kind"):
        frequency_sweep(T_FINE, 0.0, 1.0, 0.1, 1.0, 1.0, kind="cubic")


# --- multisines ----------------------------------------------------------------
def test_multisine_seed001_harmonics_orthogonality_rpf_and_power():
    # seed 001: 0.1 Hz harmonics (T = 10 s) over 0.2-3 Hz, every third harmonic per axis
    d = orthogonal_multisine(["de", "da", "dr"], 10.0, 0.01, f_max_hz=3.0, amplitudes=[2 * DEG, 1.5 * DEG, 2 * DEG])
    np.testing.assert_allclose(d.frequencies_hz["da"], np.arange(0.2, 3.0 + 1e-9, 0.3), atol=1e-12)
    np.testing.assert_allclose(d.frequencies_hz["de"], np.arange(0.3, 3.0 + 1e-9, 0.3), atol=1e-12)
    np.testing.assert_allclose(d.frequencies_hz["dr"], np.arange(0.4, 3.0 + 1e-9, 0.3), atol=1e-12)
    O = d.orthogonality()
    assert np.max(np.abs(O - np.eye(3))) < 1e-10
    for a in d.axes:
        assert 1.0 <= d.rpf[a] <= 1.2, (a, d.rpf[a])
        assert d.rpf[a] == pytest.approx(relative_peak_factor(d.signals[a]))
        # power only at the designed harmonics (FFT of the record)
        P = np.abs(np.fft.rfft(d.signals[a])) ** 2
        others = np.setdiff1d(np.arange(P.size), d.harmonics[a])
        assert P[others].max() < 1e-20 * P.sum()
        assert np.max(np.abs(d.signals[a])) == pytest.approx(d.amplitudes[a], rel=1e-12)
        assert abs(d.signals[a][0]) < 1e-12  # starts at zero: no step when switched on
    assert d.amplitudes == {"de": 2 * DEG, "da": 1.5 * DEG, "dr": 2 * DEG}


def test_multisine_assignment_by_role_not_by_order():
    a = orthogonal_multisine(["dr", "de", "da"], 10.0, 0.01, f_max_hz=3.0)
    b = orthogonal_multisine(["da", "de", "dr"], 10.0, 0.01, f_max_hz=3.0)
    for ax in ("da", "de", "dr"):
        np.testing.assert_array_equal(a.frequencies_hz[ax], b.frequencies_hz[ax])
    g = orthogonal_multisine(["dr", "de", "da"], 10.0, 0.01, f_max_hz=3.0, order="given")
    assert g.frequencies_hz["dr"][0] == pytest.approx(0.2)


def test_plain_schroeder_phases():
    m = 7
    k = np.arange(1, m + 1)
    np.testing.assert_allclose(np.exp(1j * schroeder_phases(m)), np.exp(-1j * np.pi * k**2 / m), atol=1e-12)
    rec = np.cumsum(np.pi * k**2 / m)
    np.testing.assert_allclose(np.exp(1j * schroeder_phases(m, recursive=True)), np.exp(-1j * rec), atol=1e-12)
    d = orthogonal_multisine(["de", "da", "dr"], 20.0, 0.01, f_max_hz=2.0, optimise=False, zero_start=False)
    for a in d.axes:
        M = d.frequencies_hz[a].size
        np.testing.assert_allclose(np.exp(1j * d.phases[a]), np.exp(1j * schroeder_phases(M)), atol=1e-12)
        assert 1.0 < d.rpf[a] < 1.5
    assert np.max(np.abs(d.orthogonality() - np.eye(3))) < 1e-10


def test_multisine_evaluate_matches_record_and_is_deterministic():
    d1 = orthogonal_multisine(["de", "da"], 12.0, 0.02, f_max_hz=1.5, amplitudes=0.05)
    d2 = orthogonal_multisine(["de", "da"], 12.0, 0.02, f_max_hz=1.5, amplitudes=0.05)
    for a in d1.axes:
        np.testing.assert_array_equal(d1.signals[a], d2.signals[a])
        np.testing.assert_allclose(d1.evaluate(a, d1.time + 3.0, t_start=3.0), d1.signals[a], atol=1e-14)
        assert np.all(d1.evaluate(a, np.array([2.9, 15.0 + 1e-6]), t_start=3.0) == 0.0)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(duration_s=10.005, dt=0.01, f_max_hz=2.0), "whole number of dt"),
        (dict(duration_s=2.0, dt=0.01, f_max_hz=1.0), "fewer than the 3 axes"),
        (dict(duration_s=10.0, dt=0.1, f_max_hz=5.0), "Nyquist"),
        (dict(duration_s=10.0, dt=0.01, f_max_hz=2.0, amplitudes=[1.0, 2.0]), "2 amplitude"),
        (dict(duration_s=10.0, dt=0.01, f_max_hz=2.0, f_base_hz=0.15), "not an integer"),
    ],
)
def test_multisine_bad_designs(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        orthogonal_multisine(["de", "da", "dr"], **kwargs)


# --- specs and events ------------------------------------------------------------
SPEC = ("de:doublet@5,width=1,amp=2;de:3211@20,dt=0.5,amp=2;da:doublet@40,width=1,amp=3;dr:pulse@50,width=2,amp=2;"
        "de:sweep@55,T=20,f0=0.1,f1=2,amp=1;de,da,dr:multisine@80,T=20,fmax=2,amp=2")


def test_parse_brief_spec():
    ev = parse_input_spec(SPEC)
    assert [e.kind for e in ev] == ["doublet", "3-2-1-1", "doublet", "pulse", "sweep", "multisine"]
    assert [(e.t_start, e.t_end) for e in ev] == [(5, 7), (20, 23.5), (40, 42), (50, 52), (55, 75), (80, 100)]
    assert [e.axis for e in ev] == ["longitudinal", "longitudinal", "lateral", "lateral", "longitudinal", "both"]
    assert ev[0].params["amplitude"] == pytest.approx(2 * DEG)
    assert ev[5].channels == ("de", "da", "dr")
    assert ev[5].params["amplitude"] == pytest.approx((2 * DEG,) * 3)
    man = events_to_maneuvers(ev)
    assert man[1] == {"t_start": 20.0, "t_end": 23.5, "axis": "longitudinal", "kind": "3-2-1-1", "channels": ["de"]}


def test_build_inputs_levels_adding_and_multisine_on_sim_time_base():
    ev = parse_input_spec(SPEC + ";de:pulse@5.5,width=0.2,amp=1")
    t = np.round(np.arange(0, 110, 0.02), 10)
    u = build_inputs(ev, t)
    assert set(u) == {"de", "da", "dr"}
    assert u["de"][t == 5.0][0] == pytest.approx(2 * DEG)
    assert u["de"][t == 5.6][0] == pytest.approx(3 * DEG)  # doublet + pulse add
    assert u["de"][t == 6.5][0] == pytest.approx(-2 * DEG)
    assert u["da"][t == 41.0][0] == pytest.approx(-3 * DEG)
    m = (t >= 80) & (t < 100)
    U = np.vstack([u[c][m] for c in ("de", "da", "dr")])
    G = (U @ U.T) / np.outer(np.linalg.norm(U, axis=1), np.linalg.norm(U, axis=1))
    assert np.max(np.abs(G - np.eye(3))) < 1e-10
    for c in ("de", "da", "dr"):
        # the peak is set on the design grid (50 samples per top period): a coarser time base
        # may miss the crest a little, and no sample exceeds the amplitude by more than 0.2 %
        peak = np.max(np.abs(u[c][m]))
        assert 0.99 * 2 * DEG < peak < 1.002 * 2 * DEG


def test_multisine_spec_amplitude_list_and_band():
    (ev,) = parse_input_spec("de,da,dr:multisine@10,T=10,fmin=0.2,fmax=3,amp=2/1.5/1")
    assert ev.params["amplitude"] == pytest.approx((2 * DEG, 1.5 * DEG, 1 * DEG))
    u = build_inputs([ev], np.round(np.arange(0, 25, 0.01), 10))
    assert 0.99 * 1.5 * DEG < np.max(np.abs(u["da"])) < 1.002 * 1.5 * DEG
    # the signal does not depend on the time base it is evaluated on
    t2 = np.round(np.arange(0, 25, 0.002), 10)
    u2 = build_inputs([ev], t2)
    np.testing.assert_allclose(u2["da"][::5], u["da"], atol=1e-15)


def test_throttle_amplitude_is_a_fraction():
    (ev,) = parse_input_spec("throttle:doublet@1,width=2,amp=0.05")
    assert ev.params["amplitude"] == 0.05 and ev.axis == "longitudinal"


@pytest.mark.parametrize(
    "spec,match",
    [
        ("", "empty"),
        ("de:wiggle@5,amp=1", "unknown input kind 'wiggle'"),
        ("de:doublet@5,width=1", "needs amp="),
        ("de:doublet@5,amp=1,wdth=1", "unknown key 'wdth'"),
        ("q:doublet@5,amp=1", "'q' is not a control channel"),
        ("de:doublet@x,amp=1", "start time 'x'"),
        ("de:doublet 5 amp 1", "expected 'channels:kind@t_start"),
        ("de,da:multisine@0,T=10,fmax=2,amp=1/2/3", "3 amplitudes for 2 channels"),
        ("de:doublet@5,amp=1,width=-1", "width must be positive"),
        ("de:sweep@5,T=10,f0=0.1,f1=2,amp=1,type=cubic", "type must be"),
        ("de:doublet@1,amp=1;;de:doublet@5,amp=zz", "amp 'zz'"),
        ("missing_file.csv", "input file not found"),
    ],
)
def test_bad_specs_name_the_bad_part(spec, match):
    with pytest.raises(ConfigError, match=match):
        parse_input_spec(spec)


def test_toml_events(tmp_path):
    p = tmp_path / "events.toml"
    p.write_text(
        '[[event]]\nchannels = ["de"]\nkind = "doublet"\nt_start = 3.0\nwidth = 0.5\namp = 2.0\n'
        '[[event]]\nchannel = "da"\nkind = "3211"\nt_start = 10\ndt = 0.4\namp = 1.0\n'
    )
    ev = parse_input_spec(str(p))
    assert [(e.kind, e.t_start, e.t_end) for e in ev] == [("doublet", 3.0, 4.0), ("3-2-1-1", 10.0, 12.8)]
    bad = tmp_path / "bad.toml"
    bad.write_text('[[event]]\nchannels = ["de"]\nkind = "doublet"\namp = 1\n')
    with pytest.raises(ConfigError, match="event 1: needs 't_start'"):
        parse_input_spec(str(bad))


def test_user_csv_sequence(tmp_path):
    p = tmp_path / "seq.csv"
    p.write_text("time [s],de [deg],dr\n0,0,0\n1,2,0.01\n2,0,0\n")
    (ev,) = parse_input_spec(str(p) + "@10")
    assert ev.kind == "user" and ev.channels == ("de", "dr") and (ev.t_start, ev.t_end) == (10.0, 12.0)
    u = build_inputs([ev], np.array([9.0, 10.5, 11.0, 13.0]))
    np.testing.assert_allclose(u["de"], [0, DEG, 2 * DEG, 0])
    np.testing.assert_allclose(u["dr"], [0, 0.005, 0.01, 0])  # no unit: rad


@pytest.mark.parametrize(
    "text,match",
    [
        ("time [s],de [deg]\n0,0\n0,1\n", "not strictly increasing"),
        ("time [s],q [rad/s]\n0,0\n1,1\n", "'q' is not a control channel"),
        ("time [s],de [m]\n0,0\n1,1\n", "not convertible"),
        ("time [s],de [furlong]\n0,0\n1,1\n", "unknown unit 'furlong'"),
        ("speed,de\n0,0\n1,1\n", "first column must be the time"),
        ("time [s],de [deg]\n0,0\n1,\n", "missing or non-finite"),
        ("time [s],de [deg]\n0,0\n", "at least 2 rows"),
        ("time [s],de [deg]\n0,0\n1,0\n", "zero everywhere"),
    ],
)
def test_bad_user_csv(tmp_path, text, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ConfigError, match=match):
        parse_input_spec(str(p))


def test_event_to_dict_is_json_ready():
    import json

    ev = parse_input_spec("de,da,dr:multisine@80,T=20,fmax=2,amp=2")
    json.dumps([e.to_dict() for e in ev])
    assert isinstance(ev[0], InputEvent)


# --- design-input ------------------------------------------------------------------
def test_design_input_csv_round_trips_through_the_spec_parser(tmp_path):
    d = design_input(["de", "da", "dr"], 20.0, 2.0, amplitudes=2 * DEG, dt=0.02)
    csv_path, png_path = d.write(tmp_path / "ms.csv")
    assert png_path.exists() and png_path.stat().st_size > 1000
    (ev,) = parse_input_spec(str(csv_path))
    assert ev.kind == "user" and ev.channels == ("de", "da", "dr")
    u = build_inputs([ev], d.time)
    for a in d.axes:
        np.testing.assert_allclose(u[a], d.signals[a], atol=1e-12)
    with pytest.raises(ConfigError, match="exists; use --overwrite"):
        d.write(tmp_path / "ms.csv")
    d.write(tmp_path / "ms.csv", overwrite=True)


@pytest.mark.parametrize("kind", ["sweep", "doublet", "3211"])
def test_design_input_other_kinds_take_turns(kind):
    d = design_input(["de", "dr"], 15.0, 2.0, amplitudes=[1 * DEG, 2 * DEG], kind=kind, dt=0.02)
    assert d.time.size == 2 * 750
    # the CSV of a design with turns parses into one maneuver per axis
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as tmp:
        csv_path, _ = d.write(Path(tmp) / "turns.csv", plot=False)
        ev = parse_input_spec(str(csv_path))
    assert [e.channels for e in ev] == [("de",), ("dr",)]
    assert [e.axis for e in ev] == ["longitudinal", "lateral"]
    assert ev[0].t_end <= 15.0 <= ev[1].t_start
    u = build_inputs(ev, d.time)
    for a in d.axes:
        np.testing.assert_allclose(u[a], d.signals[a], atol=1e-12)
    first, second = d.time < 15.0, d.time >= 15.0
    assert np.all(d.signals["de"][second] == 0) and np.all(d.signals["dr"][first] == 0)
    assert np.max(np.abs(d.signals["dr"])) == pytest.approx(2 * DEG, rel=1e-3)
    assert [e.channels for e in d.events] == [("de",), ("dr",)]
    f_lo, f_peak, f_hi = d.frequencies_hz["de"]
    assert f_lo <= f_peak <= f_hi
    assert "RPF" in d.summary()


def test_design_input_doublet_default_width_centres_the_band():
    d = design_input(["de"], 30.0, 2.0, f_min_hz=0.2, kind="doublet", dt=0.01)
    w = d.events[0].params["width_s"]
    assert w == pytest.approx(2.3 / (2 * math.pi * math.sqrt(0.4)))
    assert d.frequencies_hz["de"][1] == pytest.approx(math.sqrt(0.4), rel=0.1)


def test_cli_design_input(tmp_path, capsys):
    from fdtool.cli.main import main

    out = tmp_path / "ms.csv"
    main(["design-input", "--axes", "de,da,dr", "--duration", "20", "--fmax", "2", "--amp", "2/2/1", "-o", str(out)])
    text = capsys.readouterr().out
    assert "de: RPF" in text and "da: RPF" in text and "dr: RPF" in text and "harmonics" in text
    rpf = [float(line.split("RPF ")[1].split(",")[0]) for line in text.splitlines() if "RPF" in line]
    assert all(1.0 <= r <= 1.2 for r in rpf)
    assert out.exists() and out.with_suffix(".png").exists()
    assert out.read_text().splitlines()[0] == "time [s],de [deg],da [deg],dr [deg]"
    before = out.read_bytes()
    with pytest.raises(SystemExit) as e:
        main(["design-input", "--axes", "de", "--duration", "20", "--fmax", "2", "-o", str(out)])
    assert e.value.code == 2
    assert "exists; use --overwrite" in capsys.readouterr().err
    assert out.read_bytes() == before
    with pytest.raises(SystemExit) as e:
        main(["design-input", "--axes", "de,xx", "--duration", "20", "--fmax", "2", "-o", str(tmp_path / "x.csv")])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "'xx' is not a control channel" in err and "Traceback" not in err
    assert not (tmp_path / "x.csv").exists()
    with pytest.raises(SystemExit) as e:
        main(["design-input", "--axes", "de", "--duration", "20", "--fmax", "2", "--amp", "1/2", "-o",
              str(tmp_path / "y.csv")])
    assert e.value.code == 2 and "--amp has 2 values for 1 axes" in capsys.readouterr().err


# --- real flight -----------------------------------------------------------------
def _fit_shape(t, y, shape, starts, widths):
    """Least-squares fit of ``level * shape(t, t0, w, 1) + trim`` over a grid of t0, w."""
    best = None
    for t0 in starts:
        for w in widths:
            X = np.column_stack([shape(t, t0, w, 1.0), np.ones_like(t)])
            c = np.linalg.lstsq(X, y, rcond=None)[0]
            rms = float(np.sqrt(np.mean((X @ c - y) ** 2)))
            if best is None or rms < best[0]:
                best = (rms, t0, w, c[0])
    return best


def test_generators_describe_the_real_hfb320_elevator_inputs(flight_data_dir):
    # HFB-320 (Jategaonkar TC4, real flight): an elevator 3-2-1-1 then a long pulse, dt 0.1 s
    path = flight_data_dir / "jategaonkar" / "hfb320_1_10.asc"
    if not path.exists():
        pytest.skip(f"{path} not found")
    d = np.loadtxt(path)
    t, de = d[:, 0], d[:, 1]
    m = t < 20
    rms, t0, step, level = _fit_shape(t[m], de[m], three_two_one_one, np.arange(3.0, 7.0, 0.05),
                                      np.arange(0.5, 1.5, 0.02))
    assert 0.9 < step < 1.2 and 3.5 < t0 < 5.5
    assert 0.4 * DEG < level < 0.8 * DEG
    assert rms < 0.2 * level  # the rest is the actuator's finite rate and unequal levels
    m = (t > 20) & (t < 50)
    rms, t0, width, level = _fit_shape(t[m], de[m], pulse, np.arange(24.0, 28.0, 0.05), np.arange(14.0, 18.0, 0.1))
    assert 15.0 < width < 17.0 and rms < 0.1 * level


def test_plot_inputs_into_given_axes():
    import matplotlib.pyplot as plt

    from fdtool.plotting.inputs import plot_inputs

    d = orthogonal_multisine(["de", "da"], 10.0, 0.02, f_max_hz=2.0)
    fig, axs = plt.subplots(2, 1)
    assert plot_inputs(d, ax=list(axs)) is fig
    assert len(axs[0].lines) == 2 and len(axs[1].lines) == 2
    assert axs[1].get_xlim()[1] == pytest.approx(3.0)  # 1.5 × the top harmonic
    plt.close(fig)
    fig = plot_inputs(design_input(["dr"], 10.0, 2.0, kind="doublet"))
    assert len(fig.axes) == 2
    plt.close(fig)
