"""Modal characteristics of an identified model (closed forms) and the residual whiteness kernel."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdtool.estimation.diagnostics import autocorrelation, residual_whiteness
from fdtool.estimation.modes import (FlightCondition, dimensional_derivatives, lateral_modes, modal_characteristics,
                                     short_period)

AC = dict(wing_area_m2=49.2, span_m=11.8, chord_m=4.9, mass_kg=17000.0, Ixx_kgm2=3.0e4, Iyy_kgm2=1.6e5,
          Izz_kgm2=1.9e5, Ixz_kgm2=0.0)
COND = FlightCondition(V_mps=200.0, qbar_pa=0.5 * 0.9 * 200.0 ** 2)


def test_dimensional_derivatives_closed_form():
    d = dimensional_derivatives({"CZ_alpha": -4.0, "CZ_q": -2.0, "Cm_alpha": -0.4, "Cm_q": -8.0, "Cm_de": -0.6,
                                 "Cm_0": 0.02}, COND, **AC)
    qS = COND.qbar_pa * AC["wing_area_m2"]
    k = AC["chord_m"] / (2 * COND.V_mps)
    assert d["Z_alpha"] == pytest.approx(qS * -4.0 / (AC["mass_kg"] * 200.0), rel=1e-12)
    assert d["Z_q"] == pytest.approx(qS * -2.0 * k / (AC["mass_kg"] * 200.0), rel=1e-12)
    assert d["M_alpha"] == pytest.approx(qS * AC["chord_m"] * -0.4 / AC["Iyy_kgm2"], rel=1e-12)
    assert d["M_q"] == pytest.approx(qS * AC["chord_m"] * -8.0 * k / AC["Iyy_kgm2"], rel=1e-12)
    assert "M_0" not in d  # the bias is not a derivative
    # without CZ, -CL stands for it
    assert dimensional_derivatives({"CL_alpha": 4.0}, COND, **AC)["Z_alpha"] == pytest.approx(d["Z_alpha"])


def test_short_period_frequency_and_damping_closed_form():
    dim = {"Z_alpha": -1.2, "Z_q": -0.01, "M_alpha": -9.0, "M_q": -1.5}
    m = short_period(dim)
    wn2 = dim["Z_alpha"] * dim["M_q"] - dim["M_alpha"] * (1 + dim["Z_q"])
    assert m.frequency_radps == pytest.approx(math.sqrt(wn2), rel=1e-12)
    assert m.damping == pytest.approx(-(dim["Z_alpha"] + dim["M_q"]) / (2 * math.sqrt(wn2)), rel=1e-12)
    assert m.stable and m.period_s == pytest.approx(2 * math.pi / (m.frequency_radps * math.sqrt(1 - m.damping ** 2)))
    assert short_period({"M_alpha": -1.0}) is None


def test_lateral_modes_decoupled_closed_form():
    # roll decoupled (L_beta = L_r = 0): the roll root is L_p exactly; Dutch roll from the β-r block
    dim = {"Y_beta": -0.2, "L_beta": 0.0, "L_p": -2.5, "L_r": 0.0, "N_beta": 4.0, "N_p": 0.0, "N_r": -0.3}
    cond = FlightCondition(V_mps=1e9, qbar_pa=1.0)  # g/V -> 0: φ decouples, the spiral root is 0
    modes = {m.name: m for m in lateral_modes(dim, cond)}
    assert modes["roll"].time_constant_s == pytest.approx(1 / 2.5, rel=1e-9)
    wn2 = dim["Y_beta"] * dim["N_r"] + dim["N_beta"]  # det of [[Yb, -1], [Nb, Nr]]
    assert modes["Dutch roll"].frequency_radps == pytest.approx(math.sqrt(wn2), rel=1e-9)
    assert modes["Dutch roll"].damping == pytest.approx(-(dim["Y_beta"] + dim["N_r"]) / (2 * math.sqrt(wn2)), rel=1e-9)
    assert abs(modes["spiral"].eigenvalues[0]) < 1e-6


def test_f4_sample_truth_modes_are_those_of_its_dimensional_model():
    """The F-4 truth's nondimensional derivatives through modal_characteristics give the short period of
    the truth file's own dimensional α̇/q̇ rows, to the α̇ terms (left out of both here)."""
    import json
    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    truth = json.loads((repo / "sample_data/f4_doublets.mcap.truth.json").read_text())
    fc = truth["flight_condition"]
    from fdtool.aircraft import AircraftConfig

    ac = AircraftConfig.from_toml(repo / "configs/f4.toml")
    kw = dict(wing_area_m2=ac.wing_area_m2, span_m=ac.span_m, chord_m=ac.chord_m, mass_kg=ac.mass_kg,
              Ixx_kgm2=ac.Ixx_kgm2, Iyy_kgm2=ac.Iyy_kgm2, Izz_kgm2=ac.Izz_kgm2, Ixz_kgm2=ac.Ixz_kgm2)
    cond = FlightCondition(fc["V_mps"], fc["qbar_Pa"], math.radians(fc["alpha_deg"]), math.radians(fc["theta_deg"]))
    d = truth["derivatives"]
    mine = dimensional_derivatives({k: d[k] for k in ("Cm_alpha", "Cm_q", "Cm_de")}, cond, **kw)
    # the truth's M_q includes M_alphadot * (1 + Z_q)... compare the pure stiffness and control power
    md = truth["dimensional"]
    z = md["Z_alpha"]
    m_ad = d["Cm_alphadot"] * fc["qbar_Pa"] * ac.wing_area_m2 * ac.chord_m * ac.chord_m / (2 * fc["V_mps"]) / ac.Iyy_kgm2
    assert mine["M_alpha"] + m_ad * z == pytest.approx(md["M_alpha"], rel=0.02)
    assert mine["M_de"] + m_ad * md["Z_de"] == pytest.approx(md["M_de"], rel=0.02)
    modes = modal_characteristics({k: v for k, v in d.items() if k.split("_")[0] in ("Cm", "CL", "CY", "Cl", "Cn")},
                                  cond, **kw)
    names = [m.name for m in modes]
    assert names[:2] == ["short period", "Dutch roll"] and "roll" in names and all(
        math.isfinite(m.frequency_radps) for m in modes)


def test_white_residuals_pass_and_structured_ones_do_not():
    rng = np.random.default_rng(3)
    dt = 0.02
    e = rng.standard_normal(3000)
    w = residual_whiteness(e, [(0, 1000), (1000, 3000)], dt)
    assert w.fraction_outside < 0.15  # about 5 % for white noise
    assert w.bounds[0] == pytest.approx(1.959963984540054 / math.sqrt(1000))
    t = np.arange(3000) * dt
    s = residual_whiteness(e + 3 * np.sin(2 * np.pi * 0.3 * t), [(0, 3000)], dt)
    assert s.fraction_outside > 0.9
    rho = autocorrelation(np.sin(np.arange(400) * 0.1), 20)
    assert rho[0] == 1.0 and rho[1] == pytest.approx(math.cos(0.1), abs=0.02)
    assert np.all(autocorrelation(np.ones(50), 5)[1:] == 0.0)
