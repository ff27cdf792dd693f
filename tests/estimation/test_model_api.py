"""estimate() with the model-based methods, and the commands: fdtool estimate --method oe, fdtool freqresp."""

from __future__ import annotations

import json
import shutil
import warnings

import numpy as np
import pandas as pd
import pytest

from fdtool.aircraft import load_aircraft
from fdtool.cli.main import main
from fdtool.errors import ConfigError
from fdtool.estimation import estimate
from fdtool.io import write
from fdtool.settings import EstimationSettings
from fdtool.sim import simulate_flight
from fdtool.sim.sensors import SensorSpec

INPUTS = "de:3211@2,dt=0.5,amp=1.5;de:doublet@12,width=0.5,amp=-1.5"


@pytest.fixture(scope="module")
def f4_linear(configs_dir, tmp_path_factory):
    """A linear F-4 flight, its aircraft config and, beside it, the model file."""
    d = tmp_path_factory.mktemp("oe")
    shutil.copy(configs_dir / "f4.toml", d / "f4.toml")
    shutil.copy(configs_dir / "f4_models.toml", d / "f4_models.toml")
    ac = load_aircraft(d / "f4.toml")
    sim = simulate_flight(ac, INPUTS, 20.0, dt=0.05, fidelity="linear",
                          noise=SensorSpec(noise_level=0.05, lever_arms=False), seed=3)
    return sim, ac, d


def _quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **k)


def test_estimate_dispatches_oe_and_fdoe(f4_linear):
    sim, ac, _ = f4_linear
    st = EstimationSettings(methods=("oe", "fdoe"), model="f4_models.toml:f4_lon_linear", freq_max_hz=1.5)
    oe, fdoe = _quiet(estimate, sim.flight, ac, [(0.0, 20.0)], st)
    assert (oe.method, fdoe.method) == ("oe", "fdoe") and oe.model == fdoe.model == "f4_lon_linear"
    truth = sim.truth["dimensional"]
    for r in (oe, fdoe):
        for n in ("M_alpha", "M_q", "M_de"):
            assert abs(r.table.value(n) - truth[n]) < 4 * r.table.se(n), (r.method, n)


def test_output_error_starts_from_the_equation_error_estimates(f4_linear):
    sim, ac, _ = f4_linear
    st = EstimationSettings(methods=("ee", "oe"), models=("q_dot",), model="f4_models.toml:f4_lon_linear")
    ee, oe = _quiet(estimate, sim.flight, ac, [(0.0, 20.0)], st)
    assert (ee.method, oe.method) == ("ee", "oe")
    start = oe.extra["model_fit"].history[0]["theta"]
    names = oe.table.names
    assert start[names.index("M_q")] == pytest.approx(ee.table.value("M_q"))


def test_model_settings_are_checked(f4_linear):
    sim, ac, _ = f4_linear
    with pytest.raises(ConfigError, match="need estimation.model"):
        estimate(sim.flight, ac, [(0.0, 20.0)], EstimationSettings(methods=("oe",)))
    with pytest.raises(ConfigError, match="transfer-function model"):
        estimate(sim.flight, ac, [(0.0, 20.0)], EstimationSettings(methods=("tf",), model="f4_models.toml:f4_lon_linear"))
    with pytest.raises(ConfigError, match="'ee', 'fd', 'oe'"):
        estimate(sim.flight, ac, [(0.0, 20.0)], EstimationSettings(methods=("fem",)))


def _run(capsys, *args: str) -> tuple[int, str, str]:
    with pytest.raises(SystemExit) as e:
        main(list(args))
        raise SystemExit(0)
    out = capsys.readouterr()
    return int(e.value.code or 0), out.out, out.err


def test_cli_estimate_method_oe(f4_linear, tmp_path, capsys):
    sim, _, d = f4_linear
    log = write(sim.flight, tmp_path / "flight.csv")
    code, out, err = _run(capsys, "estimate", str(log), "--aircraft", str(d / "f4.toml"), "--method", "oe",
                          "--set", "estimation.model=f4_models.toml:f4_lon_linear", "--segment", "0:20",
                          "--out", str(tmp_path / "res"))
    assert code == 0, err
    df = pd.read_csv(tmp_path / "res" / "derivatives.csv")
    assert list(df.columns[:3]) == ["model", "parameter", "recipe_name"] and set(df.method) == {"oe"}
    doc = json.loads((tmp_path / "res" / "derivatives.json").read_text())
    assert doc["models"][0]["model_fit"]["converged"] is True
    for kind in ("fit", "whiteness", "convergence"):  # the model-based figures (fdtool.report.figures)
        assert (tmp_path / "res" / "figures" / f"{kind}_f4_lon_linear_oe.png").exists(), kind
    code, out, err = _run(capsys, "estimate", str(log), "--aircraft", str(d / "f4.toml"), "--method", "oe",
                          "--segment", "0:20", "--out", str(tmp_path / "res2"))
    assert code == 2 and err.count("\n") == 1 and "estimation.model" in err and not (tmp_path / "res2").exists()


def test_cli_freqresp(f4_linear, tmp_path, capsys):
    sim, _, _ = f4_linear
    log = write(sim.flight, tmp_path / "flight.csv")
    code, out, err = _run(capsys, "freqresp", str(log), "--input", "de", "--output", "q", "--output", "alpha",
                          "--fmax", "2", "--out", str(tmp_path / "fr"))
    assert code == 0, err
    assert "q/de: coherence >= 0.6" in out
    df = pd.read_csv(tmp_path / "fr" / "freqresp.csv")
    assert set(df.output) == {"q", "alpha"} and df.frequency_hz.max() == pytest.approx(2.0)
    assert (tmp_path / "fr" / "bode_q_de.png").exists()
    code, out, err = _run(capsys, "freqresp", str(log), "--input", "dx", "--output", "q", "--out", str(tmp_path / "f2"))
    assert code == 2 and "dx" in err and err.count("\n") == 1
    code, out, err = _run(capsys, "freqresp", str(log), "--input", "de", "--output", "q", "--out", str(tmp_path / "fr"))
    assert code == 2 and "exists" in err


def test_cli_identify_method_oe(f4_linear, tmp_path, capsys):
    """The whole pipeline (compat, maneuvers, estimation, report) with output error."""
    sim, _, d = f4_linear
    log = write(sim.flight, tmp_path / "flight.csv")
    code, out, err = _run(capsys, "identify", str(log), "--aircraft", str(d / "f4.toml"), "--method", "oe",
                          "--set", "estimation.model=f4_models.toml:f4_lon_linear", "--segment", "0:20",
                          "--out", str(tmp_path / "id"), "-q")
    assert code == 0, err
    df = pd.read_csv(tmp_path / "id" / "flight" / "derivatives.csv")
    assert set(df.method) == {"oe"} and "recipe_name" in df.columns
    assert (tmp_path / "id" / "flight" / "report.html").exists()


def test_estimate_transfer_function_of_a_flight(f4_linear, tmp_path):
    """``tf``: a short-period low-order equivalent system q/de of the flight (model in the aircraft config)."""
    sim, _, d = f4_linear
    cfg = tmp_path / "f4.toml"
    cfg.write_text((d / "f4.toml").read_text() + "\n".join([
        "", "[dynamics.q_de]", 'kind = "transfer_function"', 'input = "de"', 'output = "q"',
        "numerator_order = 1", "denominator_order = 2", "[dynamics.q_de.parameters]",
        "b_1 = -10.0", "b_0 = -5.0", "a_1 = 1.0", "a_0 = 8.0", "[dynamics.q_de.fit]", "inputs_held = true", ""]))
    ac = load_aircraft(cfg)
    (r,) = _quiet(estimate, sim.flight, ac, [(0.0, 20.0)],
                  EstimationSettings(methods=("tf",), model="q_de", freq_min_hz=0.1, freq_max_hz=1.5))
    assert r.method == "tf" and r.table.names == ("b_1", "b_0", "a_1", "a_0")
    # the short-period roots of the fitted denominator are those of the simulator's linear model
    A = sim.truth["dimensional"]
    sp = np.array([[A["Z_alpha"], A["Z_q"]], [A["M_alpha"], A["M_q"]]])
    wn2, two_zeta_wn = np.linalg.det(sp), -np.trace(sp)
    assert abs(r.table.value("a_0") - wn2) < 0.1 * wn2 and abs(r.table.value("a_1") - two_zeta_wn) < 0.2 * two_zeta_wn


def test_verify_holds_a_maneuver_out_and_predicts_it(f4_linear, tmp_path, capsys):
    """``verify = [2]`` in the model's [fit] table: fitted on the 3211, the doublet predicted (Theil's U)."""
    sim, ac, d = f4_linear
    models = tmp_path / "f4_models.toml"
    models.write_text((d / "f4_models.toml").read_text() + "\n[dynamics.f4_lon_linear.fit]\nverify = [2]\n")
    st = EstimationSettings(methods=("oe",), model=f"{models}:f4_lon_linear")
    (r,) = _quiet(estimate, sim.flight, ac, [(0.0, 10.0), (10.0, 20.0)], st)
    assert r.fit["n_segments"] == 1 and r.segments[0][1] <= 10.0  # fitted on the first maneuver only
    (pred,) = r.extra["predictions"]
    assert pred.maneuver == "10.00-20.00 s" and pred.outputs == ("alpha", "V", "q", "theta")
    # an exact model with 5 % noise predicts the other maneuver well
    assert pred.good and max(pred.theil) < 0.3
    log = write(sim.flight, tmp_path / "flight.csv")
    code, out, err = _run(capsys, "estimate", str(log), "--aircraft", str(d / "f4.toml"), "--method", "oe",
                          "--set", f"estimation.model={models}:f4_lon_linear", "--segment", "0:10",
                          "--segment", "10:20", "--set", "compat.enabled=false", "--out", str(tmp_path / "res"))
    assert code == 0, err
    doc = json.loads((tmp_path / "res" / "derivatives.json").read_text())
    assert [v["maneuver"] for v in doc["models"][0]["verification"]] == ["10.00-20.00 s"]
    assert (tmp_path / "res" / "figures" / "prediction_f4_lon_linear_oe_1.png").exists()
    assert "Prediction of 10.00-20.00 s (not fitted)" in (tmp_path / "res" / "derivatives.md").read_text()
    for bad, msg in (("[3]", "maneuver 3 does not exist"), ("[1, 2]", "every maneuver"), ('"2"', "list of")):
        models.write_text((d / "f4_models.toml").read_text() + f"\n[dynamics.f4_lon_linear.fit]\nverify = {bad}\n")
        with pytest.raises(ConfigError, match=msg):
            _quiet(estimate, sim.flight, ac, [(0.0, 10.0), (10.0, 20.0)], st)
