"""Report outputs: tables, figures and report.html from estimation results."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fdtool.aircraft import AircraftConfig
from fdtool.estimation.results import TABLE_COLUMNS
from fdtool.flight import Channel, FlightData
from fdtool.pipeline import FlightOutcome
from fdtool.report import FLIGHT_FILES, write_flight_outputs
from fdtool.report.figures import make_figures
from fdtool.report.tables import (
    FIT_COLUMNS,
    derivatives_csv,
    derivatives_frame,
    derivatives_json,
    derivatives_markdown,
    maneuvers_frame,
)
from fdtool.settings import Settings

from ._results import ols_result


def _aircraft() -> AircraftConfig:
    return AircraftConfig(name="Test", wing_area_m2=49.2, span_m=11.8, chord_m=4.9, mass_kg=17000.0,
                          Ixx_kgm2=3e4, Iyy_kgm2=1.6e5, Izz_kgm2=1.9e5, controls={"de": "trailing edge down positive"})


def _flight() -> FlightData:
    t = np.arange(0, 20, 0.02)
    chans = [Channel(n, t, v, u) for n, v, u in (
        ("de", 0.02 * np.sign(np.sin(t)), "rad"), ("alpha", 0.05 + 0.01 * np.sin(t), "rad"),
        ("q", 0.02 * np.cos(t), "rad/s"), ("V", 200 + 0 * t, "m/s"), ("az", -9.81 + 0.1 * np.sin(t), "m/s^2"))]
    return FlightData(chans, {"path": "x.csv", "format": "csv"})


def _outcome(results) -> FlightOutcome:
    segs = [{"t_start": 2.0, "t_end": 8.0, "axis": "longitudinal", "kind": "doublet", "controls": ("de",),
             "rating": "good", "snr": 25.0, "max_corr": 0.3, "dominant_freq_hz": 0.4, "condition_number": 5.0,
             "predicted_stderr": {"Cm_q": 0.2}},
            {"t_start": 12.0, "t_end": 15.0, "axis": "lateral", "kind": "other", "controls": ("da",),
             "rating": "poor", "snr": 1.0, "max_corr": 0.95, "dominant_freq_hz": 0.1, "condition_number": 80.0}]
    return FlightOutcome(flight_id="x", input_path="x.csv", status="ok", warnings=("resample: a <b>warning</b>",),
                         settings_hash="abc", input_sha256="0" * 64, aircraft="Test", results=tuple(results),
                         segments=tuple(segs), flight=_flight(),
                         summary={"duration_s": 20.0, "rate_hz": 50.0, "samples": 1000, "channels": ["de"],
                                  "channels_logged": 5, "maneuvers": 2, "maneuvers_used": 1, "models": ["Cm (ee)"],
                                  "format": "csv", "condition": {"V_mps": 200.0}})


def test_derivatives_frame_columns_and_fit_statistics():
    ee, fd = ols_result(method="ee"), ols_result(method="fd", seed=1)
    df = derivatives_frame([ee, fd])
    assert list(df.columns) == list(TABLE_COLUMNS) + ["cov_type"] + list(FIT_COLUMNS)
    assert len(df) == 8 and set(df["method"]) == {"ee", "fd"}
    row = df[(df.method == "ee") & (df.parameter == "Cm_q")].iloc[0]
    i = ee.table.index("Cm_q")
    assert row.value == ee.table.values[i] and row.stderr == ee.table.stderr[i]
    assert row.stderr_conventional == ee.table.stderr_conventional[i]
    assert row.ci_low < row.value < row.ci_high and row.r2 == pytest.approx(ee.fit["r2"])
    # the OLS fit behind the table recovers its truth: the table shows real numbers
    assert abs(row.value - -8.0) < 4 * row.stderr


def test_tables_are_deterministic_and_strict_json():
    a = [ols_result(seed=3), ols_result(method="fd", seed=3)]
    b = [ols_result(seed=3), ols_result(method="fd", seed=3)]
    assert derivatives_csv(a) == derivatives_csv(b)
    assert derivatives_json(a, "x") == derivatives_json(b, "x")
    d = json.loads(derivatives_json(a, "x", {"input_sha256": "f" * 64}))
    assert d["flight_id"] == "x" and d["provenance"]["input_sha256"] == "f" * 64
    assert {m["method"] for m in d["models"]} == {"ee", "fd"}
    assert d["models"][0]["fit"]["dof"] == 396
    # round trip of the CSV keeps full precision
    back = pd.read_csv(__import__("io").StringIO(derivatives_csv(a)))
    assert np.array_equal(back["value"].to_numpy(), derivatives_frame(a)["value"].to_numpy())


def test_markdown_states_interval_and_both_errors():
    md = derivatives_markdown([ols_result()], "Flight x")
    assert "| Cm_q |" in md and "σ conventional" in md and "95% intervals from the colored standard error" in md
    assert "warning: Cm_0 poorly determined" in md
    assert "No derivatives" in derivatives_markdown([])


def test_maneuvers_frame_from_dicts():
    df = maneuvers_frame(_outcome([]).segments)
    assert list(df["rating"]) == ["good", "poor"] and df["duration"].iloc[0] == pytest.approx(6.0)
    assert json.loads(df["predicted_stderr"].iloc[0]) == {"Cm_q": 0.2}


def test_figures_are_png():
    figs = make_figures(_outcome([ols_result(), ols_result(method="fd", seed=1)]),
                        truth={"derivatives": {"Cm_q": -8.0}}, dpi=40)
    names = {f.name for f in figs}
    assert {"timeline.png", "estimates_Cm.png", "fit_Cm_ee.png", "fit_Cm_fd.png"} <= names
    assert all(f.png.startswith(b"\x89PNG") for f in figs)
    # same inputs, same bytes (no timestamps in the PNGs)
    again = make_figures(_outcome([ols_result(), ols_result(method="fd", seed=1)]),
                         truth={"derivatives": {"Cm_q": -8.0}}, dpi=40)
    assert [f.png for f in figs] == [f.png for f in again]


def test_flight_outputs_and_valid_html(tmp_path: Path):
    html5lib = pytest.importorskip("html5lib")
    o = _outcome([ols_result(), ols_result(method="fd", seed=1)])
    settings = Settings.from_dict({"report": {"dpi": 40}})
    write_flight_outputs(o, tmp_path, settings, _aircraft(), truth={"derivatives": {"Cm_q": -8.0, "Cm_alpha": -0.4}})
    for f in FLIGHT_FILES:
        assert (tmp_path / f).exists(), f
    assert (tmp_path / "figures" / "timeline.png").exists()
    html = (tmp_path / "report.html").read_text()
    parser = html5lib.HTMLParser(strict=True)
    parser.parse(html)  # raises on any parse error
    assert "data:image/png;base64," in html and "<script" not in html and "http://" not in html
    assert "a &lt;b&gt;warning&lt;/b&gt;" in html  # autoescaped
    assert "Cm_0 poorly determined" in html and "Truth inside interval" in html
    compat_doc = json.loads((tmp_path / "compat.json").read_text())
    assert compat_doc["enabled"] is False and compat_doc["provenance"]["input_sha256"] == "0" * 64
    oc = json.loads((tmp_path / "outcome.json").read_text())
    assert oc["status"] == "ok" and oc["input_sha256"] == "0" * 64 and oc["warnings"]


@pytest.mark.skipif(not (shutil.which("chromium") or Path("/usr/bin/chromium").exists()),
                    reason="chromium not installed")
def test_report_renders_in_headless_chromium(tmp_path: Path):
    o = _outcome([ols_result()])
    write_flight_outputs(o, tmp_path, Settings.from_dict({"report": {"dpi": 40}}), _aircraft())
    shot = tmp_path / "shot.png"
    exe = shutil.which("chromium") or "/usr/bin/chromium"
    p = subprocess.run([exe, "--headless", "--disable-gpu", "--no-sandbox", f"--screenshot={shot}",
                        "--window-size=1200,3000", (tmp_path / "report.html").as_uri()],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    assert shot.exists() and shot.read_bytes().startswith(b"\x89PNG")


def _ink(png: Path, rows: slice) -> float:
    """Fraction of the pixels of a screenshot's rows that are not the page background."""
    import matplotlib.image as mpimg

    img = mpimg.imread(png)[rows, :, :3]
    background = img[-1, -1]  # a corner: the page colour
    return float(np.mean(np.any(np.abs(img - background) > 0.08, axis=-1)))


@pytest.mark.skipif(not (shutil.which("chromium") or Path("/usr/bin/chromium").exists()),
                    reason="chromium not installed")
def test_headless_chromium_renders_the_contents_and_first_table(tmp_path: Path):
    """The report opened in headless Chromium: its top region (title, contents, the verdict and the
    first table) is drawn, and a blank page of the same size is not (the check can fail)."""
    import dataclasses

    from fdtool.verdict import judge

    o = _outcome([ols_result(), ols_result(method="fd", seed=1)])
    segs = [__import__("fdtool.vocabulary", fromlist=["Segment"]).Segment.from_dict(s) for s in o.segments]
    o = dataclasses.replace(o, segments=tuple(segs),
                            verdict=judge(o.flight, _aircraft(), segs, segs[:1], o.results, o.warnings, Settings()))
    write_flight_outputs(o, tmp_path, Settings.from_dict({"report": {"dpi": 40}}), _aircraft())
    html = (tmp_path / "report.html").read_text()
    assert 'id="contents"' in html and 'href="#model-Cm"' in html and 'id="model-Cm"' in html
    (tmp_path / "blank.html").write_text("<!DOCTYPE html><html><body></body></html>")
    exe = shutil.which("chromium") or "/usr/bin/chromium"
    shots = {}
    for name in ("report", "blank"):
        shots[name] = tmp_path / f"{name}.png"
        p = subprocess.run([exe, "--headless", "--disable-gpu", "--no-sandbox", "--hide-scrollbars",
                            f"--screenshot={shots[name]}", "--window-size=1200,1400",
                            (tmp_path / f"{name}.html").as_uri()], capture_output=True, text=True, timeout=120)
        assert p.returncode == 0, p.stderr[-2000:]
    # header and contents (top 600 px), then the verdict boxes and the first (per-axis) table
    for rows in (slice(0, 150), slice(150, 600), slice(600, 1100)):
        assert _ink(shots["report"], rows) > 0.02, rows
        assert _ink(shots["blank"], rows) == 0.0


def test_many_per_maneuver_biases_are_summarised_for_people_and_kept_in_the_csv(tmp_path: Path):
    """A long flight fits one bias per maneuver: the tables for people fold them into one line (and a
    collapsed block in the HTML), the CSV keeps every one, and a near-zero bias is not 'poorly determined'."""
    from fdtool.report.html import flight_report_context
    from fdtool.report.tables import MAX_BIAS_ROWS

    k = MAX_BIAS_ROWS + 3
    names = ("Cm_alpha", "Cm_q", "Cm_de") + tuple(f"Cm_0_s{i + 1}" for i in range(k))
    r = ols_result(names=names, truth=(-0.4, -8.0, -0.6) + (1e-6,) * k)
    md = derivatives_markdown([r])
    assert "| Cm_q |" in md and "| Cm_0_s1 |" not in md
    assert f"Per-maneuver biases Cm_0_s1 … Cm_0_s{k}: {k} values" in md
    assert set(names) <= set(pd.read_csv(__import__("io").StringIO(derivatives_csv([r])))["parameter"])
    ctx = flight_report_context(_outcome([r]), Settings(), _aircraft(), [])
    m = ctx["models"][0]["methods"][0]
    assert [row["parameter"] for row in m["rows"]] == ["Cm_alpha", "Cm_q", "Cm_de"]
    assert len(m["biases"]) == k and ctx["n_parameters"] == 3
    assert not any(row["poor"] for row in m["biases"])


def test_timeline_envelope_keeps_every_peak():
    from fdtool.plotting.timeline import envelope

    t = np.arange(360_001) * 0.01  # one hour at 100 Hz
    v = np.sin(0.05 * t)
    v[123_457] = 7.0  # a one-sample spike
    v[300_001] = -6.0
    te, ve = envelope(t, v, max_points=2000)
    assert te.size <= 2002 and np.all(np.diff(te) >= 0)
    assert ve.max() == 7.0 and ve.min() == -6.0
    assert np.all(np.isin(te, t))  # points of the signal, not interpolations
    short_t, short_v = envelope(t[:100], v[:100])
    assert short_t.size == 100


def test_figures_are_the_same_bytes_drawn_here_or_in_forked_processes():
    from fdtool.report.figures import start_flight_figures

    o = _outcome([ols_result(), ols_result(method="fd")])
    here = make_figures(o, processes=1)
    forked = make_figures(o, processes=2)
    early = make_figures(o, processes=2, early=start_flight_figures(o.flight, o.segments, o.compat))
    assert [f.name for f in here] == [f.name for f in forked] == [f.name for f in early]
    assert [f.png for f in here] == [f.png for f in forked] == [f.png for f in early]


def test_history_figures_wait_for_their_histories_and_the_others_do_not():
    """With ``histories_ready`` the history figures start only after it returned (the pipeline
    computes the histories in a worker meanwhile); the images are those of one phase."""
    from fdtool.estimation.recursive import EstimateHistory
    from fdtool.report.figures import start_figures

    fd = ols_result(method="fd", seed=1)
    o = _outcome([ols_result(), fd])
    k = 12
    tile = lambda a: np.tile(np.asarray(a), (k, 1))  # noqa: E731
    hist = EstimateHistory(names=fd.table.names, times=np.linspace(0.0, 7.0, k), values=tile(fd.table.values),
                           stderr=tile(fd.table.stderr), stderr_conventional=tile(fd.table.stderr_conventional),
                           units=fd.table.units, model=fd.model, cov_type="colored", final=fd)
    one_phase = make_figures(o, processes=1, history=lambda r: hist)
    assert "history_Cm_fd.png" in [f.name for f in one_phase]
    for processes in (1, 2):
        ready: dict = {}
        calls: list[int] = []

        def histories_ready() -> None:
            calls.append(1)
            ready[(fd.model, fd.method)] = hist

        started = start_figures(o, processes=processes, history=lambda r: ready[(r.model, r.method)],
                                histories_ready=histories_ready)
        assert calls == []  # the other figures are being drawn; the histories are not needed yet
        figs = started.get()
        assert calls == [1]
        assert [f.name for f in figs] == [f.name for f in one_phase]
        assert [f.png for f in figs] == [f.png for f in one_phase]


def test_truth_folds_alphadot_through_the_whole_alphadot_equation():
    """Without an α̇ regressor a model estimates C_x + C_α̇ (c̄/2V) Z_x for every regressor x (and
    C_q + C_α̇ Z_q): with the chord the truth is folded that way, without it only into C_q."""
    from fdtool.report.truth import comparable_truth

    truth = {"derivatives": {"Cm_alpha": -0.4, "Cm_q": -2.7, "Cm_de": -0.58, "Cm_alphadot": -1.3},
             "dimensional": {"Z_alpha": -0.534, "Z_q": 0.9966, "Z_de": -0.0565},
             "flight_condition": {"V_mps": 267.0}}
    fitted = ["Cm_alpha", "Cm_q", "Cm_de", "Cm_0"]
    k = 4.877 / (2 * 267.0)
    full = comparable_truth(truth, fitted, chord_m=4.877)
    assert full["Cm_alpha"] == pytest.approx(-0.4 - 1.3 * k * -0.534)
    assert full["Cm_q"] == pytest.approx(-2.7 - 1.3 * 0.9966)
    assert full["Cm_de"] == pytest.approx(-0.58 - 1.3 * k * -0.0565)
    short = comparable_truth(truth, fitted)
    assert short["Cm_alpha"] == -0.4 and short["Cm_q"] == pytest.approx(-4.0)
    assert comparable_truth(truth, fitted + ["Cm_alphadot"], chord_m=4.877)["Cm_alpha"] == -0.4


def test_truth_notes_say_what_each_model_can_see():
    """Per fitted derivative, what of the simulator's truth its model can see (the report's column)."""
    from fdtool.report.truth import truth_notes

    truth = {"fidelity": "nonlinear", "turbulence": {"model": "Dryden", "intensity": "light"},
             "derivatives": {"Cm_alphadot": -1.3, "Cm_u": -0.117, "CL_alphadot": 0.0, "CL_u": 0.0}}
    fitted = ["Cm_alpha", "Cm_q", "Cm_0_s1", "CX_alpha", "CL_alpha", "Cl_beta", "Cl_p", "Cl_0", "CY_beta"]
    n = truth_notes(truth, fitted)
    assert "Cm_0_s1" not in n and "Cl_0" not in n  # intercepts carry no note
    assert "alphadot folded" in n["Cm_q"] and "airspeed not modelled" in n["Cm_q"]
    assert n["CX_alpha"].startswith("truth linearised at trim")
    assert n["CL_alpha"].startswith("visible")  # its alphadot and u derivatives are zero
    assert "gust roll rate" in n["Cl_beta"] and "gust roll rate" in n["Cl_p"]
    assert n["CY_beta"].startswith("visible")  # no p regressor in this CY model
    # the model with the alphadot and u terms sees them; no turbulence, no gust note
    calm = dict(truth, turbulence=None)
    n2 = truth_notes(calm, ["Cm_alpha", "Cm_alphadot", "Cm_u", "Cl_p"])
    assert n2["Cm_alpha"].startswith("visible") and n2["Cl_p"].startswith("visible")
    assert "post-failure" in truth_notes(dict(calm, failures=[{}]), ["Cl_p"])["Cl_p"]
    assert truth_notes(None, fitted) == {}
