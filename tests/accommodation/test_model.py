"""Building the linear model: from a config, from derivatives (identified or nominal), from a model file."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from fdtool.accommodation import ParameterSet, open_source, read_model_file
from fdtool.accommodation.model import LATERAL_STATES, LONGITUDINAL_STATES, config_model, derivative_model
from fdtool.aircraft import load_aircraft
from fdtool.errors import ConfigError, ReaderError

from . import seed003 as s3


def test_b747_config_gives_the_printed_model() -> None:
    m = config_model(load_aircraft("b747"), LATERAL_STATES, ("da", "dr", "dstab"))
    assert np.array_equal(m.A, s3.A) and np.array_equal(m.B, s3.B)
    assert m.limits.get("dstab") == pytest.approx((math.radians(-10), math.radians(10)))
    assert m.limits.reserve_fraction == 0.1


def test_b747_from_its_derivatives_reproduces_the_printed_model() -> None:
    """The conversion (seed 000 Table 4, primed moments, v = V beta) inverts the config's derivatives.

    Aerodynamic entries are exact; the kinematic ones (V sin a0, -V cos a0, g cos theta0, tan theta0)
    are recomputed from the flight condition, which the printed model rounds to three digits.
    """
    m = derivative_model(load_aircraft("b747"), LATERAL_STATES, ("da", "dr", "dstab"))
    aero = np.ones_like(s3.A, dtype=bool)
    aero[0, 1:] = False
    aero[3, :] = False
    assert np.allclose(m.A[aero], s3.A[aero], rtol=1e-9, atol=1e-12)
    assert np.allclose(m.A[~aero], s3.A[~aero], rtol=3e-3, atol=1e-12)
    assert np.allclose(m.B[:3], s3.B[:3], rtol=1e-9, atol=1e-12)


def test_f4_model_is_the_simulators_linear_model() -> None:
    """Same conversion as fdtool.sim.linear.build_state_space (beta -> v = V beta)."""
    from fdtool.sim.linear import build_state_space

    ac = load_aircraft("f4")
    ss = build_state_space(ac)
    V = ss.condition.V_mps
    m = derivative_model(ac, LONGITUDINAL_STATES + LATERAL_STATES, ("de_left", "de_right", "da", "dr", "throttle"))
    S = np.diag([1, 1, 1, 1, V, 1, 1, 1.0])
    assert np.allclose(m.A, S @ ss.A[:8, :8] @ np.linalg.inv(S), rtol=1e-12, atol=1e-14)
    assert np.allclose(m.B, S @ ss.B[:8, :5], rtol=1e-12, atol=1e-14)
    assert m.trim_inputs["throttle"] == pytest.approx(ss.trim_controls["throttle"])


def test_identified_parameters_replace_the_nominal_ones() -> None:
    ac = load_aircraft("b747")
    p = ParameterSet(("Cl_p", "N_r"), [-0.4, -0.25], np.diag([1e-4, 1e-4]), ("test", "test"))
    m = derivative_model(ac, LATERAL_STATES, ("da", "dstab"), parameters=p)
    nom = derivative_model(ac, LATERAL_STATES, ("da", "dstab"))
    assert m.A[2, 2] == pytest.approx(-0.25)  # dimensional: replaces the converted N_r
    assert m.A[1, 1] < nom.A[1, 1]  # more roll damping
    A2, _ = m.at(np.array([-0.3235, -0.25]))
    assert A2[1, 1] == pytest.approx(nom.A[1, 1], rel=1e-3)
    assert "Cl_beta" in m.parameters.fixed and "Cl_p" not in m.parameters.fixed
    with pytest.raises(ConfigError, match="no place"):
        derivative_model(ac, LATERAL_STATES, ("da",), parameters=ParameterSet(("Cl_phi",), [1.0], [[1.0]]))


def _write_result(folder: Path, models: list[dict]) -> Path:
    folder.mkdir(parents=True)
    (folder / "derivatives.json").write_text(json.dumps({"flight_id": "x", "models": models}))
    (folder / "outcome.json").write_text(json.dumps({"status": "ok", "aircraft": "B-747-200", "summary": {}}))
    return folder


def _model(name: str, method: str, params: dict[str, tuple[float, float]], corr: float = 0.0,
           cov: bool = True) -> dict:
    names = list(params)
    se = np.array([params[n][1] for n in names])
    C = np.diag(se**2)
    if len(names) > 1:
        C[0, 1] = C[1, 0] = corr * se[0] * se[1]
    d = {"model": name, "method": method,
         "parameters": [{"parameter": n, "value": params[n][0], "stderr": params[n][1]} for n in names]}
    if cov:
        d["cov"] = C.tolist()
    return d


def test_result_folder(tmp_path: Path) -> None:
    models = [
        _model("Cl", "ee", {"Cl_p": (-0.30, 0.01), "Cl_dstab": (0.017, 0.001), "Cl_0": (0.001, 1e-5)}, corr=0.5),
        _model("Cl", "fd", {"Cl_p": (-0.31, 0.02)}),
        _model("Cn", "fd", {"Cn_r": (-0.2, 0.02)}),  # fd only: used with a note
        _model("CZ", "ee", {"CZ_alpha": (-4.0, 0.1)}),  # longitudinal: not built for a lateral failure
    ]
    folder = _write_result(tmp_path / "res" / "flight", models)
    with pytest.raises(ConfigError, match="give the aircraft config"):
        open_source(folder)
    src = open_source(tmp_path / "res", aircraft="b747")  # the --out folder of one flight is accepted
    m = src.model(LATERAL_STATES, ("dr", "dstab"))
    p = m.parameters
    assert p.names == ("Cl_p", "Cl_dstab", "Cn_r")  # the bias is left out
    assert p.values.tolist() == [-0.30, 0.017, -0.2]
    assert p.cov[0, 1] == pytest.approx(0.5 * 0.01 * 0.001)
    assert p.cov[0, 2] == 0.0  # separately fitted models are independent
    assert any("no ee estimates" in n for n in m.notes)
    assert src.model(LATERAL_STATES, ("dr", "dstab")).parameters.sources[2] == "Cn (fd)"
    assert open_source(folder, aircraft="b747", estimates="fd").model(LATERAL_STATES, ("dr",)).parameters.values[0] == -0.31


def test_result_folder_without_covariance_and_bad_ones(tmp_path: Path) -> None:
    folder = _write_result(tmp_path / "a", [_model("Cl", "ee", {"Cl_p": (-0.3, 0.01), "Cl_r": (0.1, 0.02)}, cov=False)])
    m = open_source(folder, aircraft="b747").model(LATERAL_STATES, ("dr",))
    assert np.allclose(m.parameters.cov, np.diag([1e-4, 4e-4]))
    assert any("no covariance" in n for n in m.notes)
    (tmp_path / "empty").mkdir()
    with pytest.raises(ReaderError, match="no derivatives.json"):
        open_source(tmp_path / "empty", aircraft="b747")
    bad = tmp_path / "b"
    bad.mkdir()
    (bad / "derivatives.json").write_text("{not json")
    with pytest.raises(ReaderError, match="cannot read the derivatives"):
        open_source(bad, aircraft="b747")
    failed = _write_result(tmp_path / "c", [])
    (failed / "outcome.json").write_text(json.dumps({"status": "failed", "error": "no maneuver"}))
    with pytest.raises(ReaderError, match="identification failed"):
        open_source(failed, aircraft="b747")
    with pytest.raises(ReaderError, match="no such file"):
        open_source(tmp_path / "nothing")


MODEL_FILE = """
[model]
name = "B-747 lateral"
source = "seed 003"
states = ["v", "p", "r", "phi"]
inputs = ["da", "dr", "dstab"]
A = [[-0.104, 8.94, -205.0, 9.79], [-0.0144, -0.804, 0.317, 0.0], [0.00450, -0.0531, -0.193, 0.0], [0.0, 1.0, 0.0437, 0.0]]
B = [[0.0, 2.91, 0.0], [0.210, 0.211, 0.279], [0.0199, -0.610, 0.0179], [0.0, 0.0, 0.0]]
B_stderr = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.01], [0.0, 0.0, 0.001], [0.0, 0.0, 0.0]]
V_mps = 205.0

[limits]
dstab_deg = [-10.0, 10.0]
"""


def test_model_file(tmp_path: Path) -> None:
    p = tmp_path / "m.toml"
    p.write_text(MODEL_FILE)
    m = read_model_file(p)
    assert np.array_equal(m.A, s3.A) and np.array_equal(m.B, s3.B)
    assert m.parameters.names == ("B[p,dstab]", "B[r,dstab]")
    assert m.parameters.stderr.tolist() == [0.01, 0.001]
    A2, B2 = m.at(np.array([0.3, 0.02]))
    assert B2[1, 2] == 0.3 and B2[2, 2] == 0.02 and np.array_equal(A2, s3.A)
    sub = open_source(p).model((), ("dr", "dstab"))
    assert sub.inputs == ("dr", "dstab") and sub.parameters.names == m.parameters.names
    assert sub.at(np.array([0.3, 0.02]))[1][1, 1] == 0.3
    assert open_source(p).model((), ("dr",)).parameters.names == ()


@pytest.mark.parametrize("edit, match", [
    (lambda t: t.replace('inputs = ["da", "dr", "dstab"]', 'inputs = ["da", "dr"]'), "must be 4×2"),
    (lambda t: t.replace("V_mps = 205.0", "V_mps = 205.0\ncolour = 1"), "unknown key"),
    (lambda t: t.replace("[0.0, 0.0, 0.01]", "[0.0, 0.0, -0.01]"), "negative standard error"),
    (lambda t: "\n".join(x for x in t.splitlines() if not x.startswith("B = ")), "needs B"),
    (lambda t: t.replace("dstab_deg = [-10.0, 10.0]", "dstab_deg = [10.0, -10.0]"), "low < high"),
    (lambda t: t.replace("[model]", "[other]"), "neither a model file"),
])
def test_bad_model_files(tmp_path: Path, edit, match: str) -> None:
    p = tmp_path / "m.toml"
    p.write_text(edit(MODEL_FILE))
    with pytest.raises(ConfigError, match=match):
        open_source(p)
