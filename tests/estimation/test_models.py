"""Model specifications: defaults, configuration, inline formulas, bad input."""

from __future__ import annotations

import pytest

from fdtool.errors import ConfigError
from fdtool.estimation.models import DEFAULT_MODELS, configured_models, parse_model, resolve_models


def test_defaults() -> None:
    names = [m.name for m in resolve_models((), None, ("longitudinal", "lateral"))]
    assert names == ["CZ", "CX", "Cm", "CY", "Cl", "Cn"]
    cm = DEFAULT_MODELS["Cm"]
    assert cm.parameter_names() == ("Cm_alpha", "Cm_q", "Cm_de") and cm.parameter("0") == "Cm_0"
    assert cm.unit("alpha") == "1/rad"
    qd = DEFAULT_MODELS["q_dot"]
    assert qd.form == "state_space" and qd.parameter_names() == ("M_alpha", "M_u", "M_q", "M_de")
    assert qd.unit("alpha") == "1/s^2" and qd.unit("q") == "1/s" and DEFAULT_MODELS["alpha_dot"].unit("q") == "1"
    assert [m.name for m in resolve_models((), None, ("lateral",))] == ["CY", "Cl", "Cn"]


def test_inline_and_configured() -> None:
    m = parse_model("Cl_split = Cl ~ beta + p + r + de_left + de_right")
    assert (m.name, m.output, m.regressors, m.intercept, m.axis) == (
        "Cl_split", "Cl", ("beta", "p", "r", "de_left", "de_right"), True, "lateral")
    assert parse_model("Cm ~ alpha + q - 0").intercept is False
    conf = configured_models({"models": {"pitch": {"output": "Cm", "regressors": ["alpha", "q", "de"],
                                                    "intercept": False}}})
    assert conf["pitch"].intercept is False
    got = resolve_models(("pitch", "Cn", "q_dot ~ alpha + q + de"), {"models": {"pitch": {"output": "Cm",
                                                                                          "regressors": ["alpha"]}}})
    assert [g.name for g in got] == ["pitch", "Cn", "q_dot"]


@pytest.mark.parametrize("names, extra, match", [
    (("Cq",), None, "unknown model 'Cq'"),
    (("Cm ~ alpha + zeta",), None, "unknown regressor"),
    (("Cm ~ alpha + alpha",), None, "twice"),
    (("Cw ~ alpha",), None, "unknown output 'Cw'"),
    ((), {"models": {"x": {"output": "Cm", "regressors": "alpha"}}}, r"\[models.x\]: regressors"),
    ((), {"models": {"x": {"output": "Cm", "regresors": ["alpha"]}}}, "unknown key"),
    ((), {"models": ["Cm"]}, r"\[models\] must be a table"),
])
def test_bad_specs(names: tuple, extra: dict | None, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        resolve_models(names, extra)
