"""Reference models: configs load, F-4 dimensional coefficients (seed 000 Table 5), B-747 (seed 003)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fdtool.aircraft import AircraftConfig
from fdtool.errors import ConfigError
from fdtool.sim.dimensional import dimensional_derivatives
from fdtool.sim.models import (
    aero_derivatives,
    flight_condition,
    lateral_nondimensional_from_state_space,
    reference_config,
    state_space_lateral_from_config,
)

FT = 0.3048

# seed 000 Table 5 "true values" as printed (ft, s, rad), and the precision they were printed with
SEED_TABLE5 = {
    "Z_alpha": (-0.534, 1e-3), "Z_u": (-1.27e-4 / FT, 0.01e-4 / FT), "Z_q": (0.99, 0.01), "Z_de": (-0.056, 1e-3),
    "X_alpha": (27.24 * FT, 0.01 * FT), "X_u": (-0.012, 1e-3), "M_alpha": (-7.74, 0.01), "M_u": (-2.6e-3 / FT, 0.1e-3 / FT),
    "M_q": (-0.7173, 1e-4), "M_de": (-11.3853, 1e-4),
}
# reference-models.md "recomputed from the table above" (4 significant digits)
RECOMPUTED = {
    "Z_alpha": -0.5337, "Z_u": -1.273e-4 / FT, "Z_q": 0.9966, "Z_de": -0.0565, "X_alpha": 27.22 * FT,
    "X_u": -0.0123, "M_alpha": -7.736, "M_u": -2.60e-3 / FT, "M_q": -0.7171, "M_de": -11.3853,
}


@pytest.mark.parametrize("name", ["f4", "b747", "aerosonde"])
def test_reference_configs_load_and_name_their_source(name: str, configs_dir) -> None:
    ac = AircraftConfig.from_toml(configs_dir / f"{name}.toml")
    assert ac.source, "every reference aircraft names its source"
    # the map reads the simulator's autopilot-style MCAP logs; every entry is optional so that
    # canonical CSV/Parquet columns map without it
    from fdtool.sim.logger import CHANNEL_MAP

    assert ac.channels == CHANNEL_MAP
    assert reference_config(name).name == ac.name
    fc = flight_condition(ac)
    assert fc.V_mps > 0 and fc.qbar_Pa > 0
    aero_derivatives(ac)  # every [aero] key is one the simulator uses


def test_f4_flight_condition_matches_seed_table1() -> None:
    fc = flight_condition(reference_config("f4"))
    assert fc.V_mps / FT == pytest.approx(876.0, rel=1e-6)
    assert fc.qbar_Pa / 47.880259 == pytest.approx(283.2, rel=1e-4)
    assert fc.mach == pytest.approx(0.9, abs=0.005)


@pytest.mark.parametrize("key", sorted(SEED_TABLE5))
def test_f4_dimensional_coefficients_match_seed000(key: str) -> None:
    d = dimensional_derivatives(reference_config("f4"), convention="seed000")
    # within 0.5 % of the values recomputed from the nondimensional table
    assert d[key] == pytest.approx(RECOMPUTED[key], rel=5e-3)
    # and within 0.5 % or one unit of the last printed digit of the printed value (the paper
    # truncates: Z_q = 0.9966 is printed 0.99, Z_de = -0.0565 as -0.056, X_u = -0.0123 as -0.012)
    value, digit = SEED_TABLE5[key]
    assert abs(d[key] - value) <= max(5e-3 * abs(value), digit) + 1e-12


def test_consistent_convention_differs_only_where_seed_double_counts_gravity() -> None:
    ac = reference_config("f4")
    seed = dimensional_derivatives(ac, convention="seed000")
    cons = dimensional_derivatives(ac)
    for key in ("Z_alpha", "Z_q", "Z_de", "M_alpha", "M_q", "M_de", "M_u"):
        assert cons[key] == pytest.approx(seed[key], rel=3e-3), key
    # X'_alpha = g + X_alpha: seed 000 used the stability-axis X_alpha = qS(CL1 - CD_alpha)/m, which
    # already holds CL1 qS/m ≈ g; the wind-axes value is about -5 ft/s² instead of +27.2
    assert seed["X_alpha"] / FT == pytest.approx(27.22, abs=0.01)
    assert -6.0 < cons["X_alpha"] / FT < -4.5


def test_f4_post_failure_matches_seed000_table6() -> None:
    from fdtool.sim.failures import SurfaceFailure, failed_derivatives
    from fdtool.sim.models import sim_table

    ac = reference_config("f4")
    post = failed_derivatives(aero_derivatives(ac), [SurfaceFailure("de_left", 15.0, "stuck", None, 1 / 3)],
                              sim_table(ac)["tail_model"])
    d = dimensional_derivatives(ac, aero=post, convention="seed000")
    table6 = {"Z_alpha": -0.524, "Z_de_right": -2.83e-2, "Z_de_left": -9.4e-3, "M_alpha": -4.72, "M_q": -0.38,
              "M_de_right": -5.70, "M_de_left": -1.899, "L_de_right": -1.07, "L_de_left": 0.357}
    for key, value in table6.items():
        assert d[key] == pytest.approx(value, rel=0.02), key
    assert d["Z_q"] == pytest.approx(0.99, abs=0.01)


def test_b747_eigenvalues_seed003() -> None:
    ac = reference_config("b747")
    A, B, names = state_space_lateral_from_config(ac)
    ev = np.sort_complex(np.linalg.eigvals(A))
    want = np.sort_complex(np.array([-0.0885 + 1.0703j, -0.0885 - 1.0703j, -0.9131, -0.0108]))
    assert np.max(np.abs(ev - want)) < 1e-3
    assert names == ("da", "dr", "dstab")


def test_b747_config_aero_is_the_inverse_of_its_state_space() -> None:
    ac = reference_config("b747")
    A, B, names = state_space_lateral_from_config(ac)
    back = lateral_nondimensional_from_state_space(A, B, ac, names)
    for k, v in ac.aero.items():
        assert back[k] == pytest.approx(v, rel=2e-3, abs=1e-6), k
    # and forward again: the dimensional formulas give back the printed L', N' entries
    from fdtool.sim.models import TrimPoint

    cond = flight_condition(ac)
    d = dimensional_derivatives(ac, trim=TrimPoint(cond, 0.0, 0.0, 0.0), aero=aero_derivatives(ac))
    assert d["L_p"] == pytest.approx(A[1, 1], rel=2e-3)
    assert d["N_r"] == pytest.approx(A[2, 2], rel=2e-3)
    assert d["L_beta"] == pytest.approx(A[1, 0] * cond.V_mps, rel=2e-3)
    assert d["N_dr"] == pytest.approx(B[2, 1], rel=2e-3)


def test_aerosonde_matches_beard_mclain_table() -> None:
    a = reference_config("aerosonde").aero
    assert (a["CL_alpha"], a["Cm_alpha"], a["Cm_q"], a["Cl_p"], a["Cn_r"]) == (3.45, -0.38, -3.6, -0.26, -0.35)


def test_split_surface_terms_are_filled_in() -> None:
    a = aero_derivatives(reference_config("f4"))
    assert a["Cm_de_left"] == a["Cm_de_right"] == pytest.approx(-0.29)
    assert a["Cl_de_left"] == -a["Cl_de_right"] > 0


def test_unknown_aero_key_is_an_error(tmp_path) -> None:
    p = tmp_path / "bad.toml"
    p.write_text('[aircraft]\nname="x"\n[geometry]\nwing_area_m2=1\nspan_m=1\nchord_m=1\n'
                 '[mass]\nmass_kg=1\nIxx_kgm2=1\nIyy_kgm2=1\nIzz_kgm2=1\n[aero]\nCm_alfa=-0.4\n')
    with pytest.raises(ConfigError, match="aero.Cm_alfa"):
        aero_derivatives(AircraftConfig.from_toml(p))


def test_missing_flight_condition_is_an_error(tmp_path) -> None:
    p = tmp_path / "nofc.toml"
    p.write_text('[aircraft]\nname="x"\n[geometry]\nwing_area_m2=1\nspan_m=1\nchord_m=1\n'
                 '[mass]\nmass_kg=1\nIxx_kgm2=1\nIyy_kgm2=1\nIzz_kgm2=1\n')
    with pytest.raises(ConfigError, match="flight_condition.V_mps"):
        flight_condition(AircraftConfig.from_toml(p))
    with pytest.raises(ConfigError, match="no aircraft config 'concorde'.*f4"):
        reference_config("concorde")


def test_bare_names_are_found_in_the_working_directory(tmp_path, monkeypatch, configs_dir) -> None:
    import fdtool.aircraft as aircraft

    monkeypatch.setattr(aircraft, "CONFIG_DIR", tmp_path / "nowhere")  # as in a non-editable install
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "f4.toml").write_text((configs_dir / "f4.toml").read_text())
    monkeypatch.chdir(tmp_path)
    assert reference_config("f4").name == "F-4"


def test_unknown_convention() -> None:
    with pytest.raises(ConfigError, match="convention"):
        dimensional_derivatives(reference_config("f4"), convention="roskam")
    assert math.isfinite(dimensional_derivatives(reference_config("aerosonde"))["M_q"])


def test_body_axis_derivatives_are_recovered_from_noise_free_data() -> None:
    """OLS on the simulated CZ, CX (true states) recovers the body-axis truth of the truth file."""
    from fdtool.sim.simulate import simulate_flight

    ac = reference_config("f4")
    r = simulate_flight(ac, "de:doublet@1,width=1,amp=0.5;de:3211@6,dt=0.5,amp=0.5", 14.0, fidelity="linear")
    f, body = r.true_flight, r.truth["derivatives_body"]
    V = f.values("V")
    qS = f.values("qbar") * ac.wing_area_m2
    # the linear model's aerodynamics use the trim density: undo the altitude density change in qbar
    qS = qS * (ac.flight_condition["rho_kgm3"] / f.values("rho"))
    cz = f.values("az") * ac.mass_kg / qS
    al = f.values("alpha")
    X = np.column_stack([al, f.values("q") * ac.chord_m / (2 * V), f.values("de"), np.ones_like(al)])
    theta = np.linalg.lstsq(X, cz, rcond=None)[0]
    assert theta[0] == pytest.approx(body["CZ_alpha"], rel=0.01)
    assert theta[2] == pytest.approx(body["CZ_de"], rel=0.02)
    # α̇ ≈ q + Z_alpha α in the short period: CZ_q absorbs CZ_alphadot
    assert theta[1] == pytest.approx(body["CZ_q"] + body["CZ_alphadot"], rel=0.1)


@pytest.mark.parametrize("table,match", [
    ('A = [[1.0, 2.0], [3.0, 4.0]]\nB = [[0.0], [0.0], [0.0], [0.0]]\ninputs = ["da"]', "4×4"),
    ('A = [[0.0, 0.0, 0.0, 0.0]]\ninputs = ["da"]', "needs A"),
    ('A = "x"\nB = [[0.0]]\ninputs = ["da"]', "needs A"),
])
def test_bad_lateral_state_space(table: str, match: str, tmp_path) -> None:
    p = tmp_path / "lat.toml"
    p.write_text('[aircraft]\nname="x"\n[geometry]\nwing_area_m2=1\nspan_m=1\nchord_m=1\n'
                 '[mass]\nmass_kg=1\nIxx_kgm2=1\nIyy_kgm2=1\nIzz_kgm2=1\n'
                 '[flight_condition]\nV_mps=10\naltitude_m=0\n[sim.lateral_state_space]\n' + table + "\n")
    with pytest.raises(ConfigError, match=match):
        state_space_lateral_from_config(AircraftConfig.from_toml(p))
