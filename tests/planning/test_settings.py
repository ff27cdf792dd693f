"""PlanSettings and the aircraft config's [planning] table."""

from __future__ import annotations

import dataclasses
import math

import pytest

from fdtool.errors import ConfigError
from fdtool.planning import PlanSettings, parse_goal
from fdtool.planning.settings import settings_from_config

from .flights import aircraft

D = math.pi / 180


def _with(table: object):  # noqa: ANN202
    return dataclasses.replace(aircraft(), extra={"planning": table})


def test_planning_table_in_si_and_the_settings_given_win() -> None:
    ac = _with({"amplitude_deg": {"da": 2.0, "dr": 3}, "response_deg": {"beta": 2.0}, "response_dps": {"p": 20.0},
                "f_max_hz": 1.5})
    s = settings_from_config(ac)
    assert s.amplitudes == pytest.approx({"da": 2 * D, "dr": 3 * D})
    assert s.response_limits == pytest.approx({"beta": 2 * D, "p": 20 * D})
    assert s.f_max_hz == 1.5 and s.band_top_hz == 1.5
    given = settings_from_config(ac, PlanSettings(amplitudes={"da": 0.01}, f_max_hz=1.0))
    assert given.amplitudes["da"] == 0.01 and given.amplitudes["dr"] == pytest.approx(3 * D) and given.f_max_hz == 1.0
    assert settings_from_config(aircraft()) == PlanSettings()


@pytest.mark.parametrize("table, words", [
    ({"amplitude": {"da": 1}}, "unknown key"),
    ({"amplitude_deg": 2.0}, "amplitude_deg must be a table"),
    ({"amplitude_deg": {"da": -1}}, "amplitude_deg.da"),
    ({"response_deg": {"p": 1}}, "response_deg.p: angles are"),
    ({"response_dps": {"beta": 1}}, "response_dps.beta: rates are"),
    ({"f_max_hz": "2"}, "f_max_hz must be a number"),
    ("x", "[planning] must be a table"),
])
def test_bad_planning_table_names_config_and_key(table: object, words: str) -> None:
    with pytest.raises(ConfigError) as e:
        settings_from_config(_with(table))
    assert words in str(e.value) and "f4" in str(e.value)


@pytest.mark.parametrize("kw", [{"spread": 1.5}, {"realizations": -1}, {"fidelity": "exact"}, {"dt_s": 0.0},
                                {"f_max_hz": 100.0}, {"record_lengths_s": (0.0,)}, {"amplitudes": {"da": 0.0}},
                                {"response_limits": {"V": 1.0}}])
def test_bad_plan_settings(kw: dict) -> None:
    with pytest.raises(ConfigError, match="planning"):
        PlanSettings(**kw)


def test_parse_goal() -> None:
    assert parse_goal("10%") == (pytest.approx(0.1), True, "10 % of each estimate")
    assert parse_goal(0.05)[:2] == (0.05, True)
    assert parse_goal("0.002")[:2] == (0.002, False)
    for bad in ("x", "0%", "-1", "nan"):
        with pytest.raises(ConfigError, match="--sigma-goal"):
            parse_goal(bad)
