"""Limits from configs and model files, and the margins of a value against them."""

from __future__ import annotations

import math

import pytest

from fdtool.accommodation import Limits, limits_from_config, parse_limits
from fdtool.accommodation.limits import check_limit
from fdtool.aircraft import load_aircraft
from fdtool.errors import ConfigError


def test_parse_units_and_reserve() -> None:
    lim = parse_limits({"da_deg": [-20, 20], "p_dps": [-5, 5], "v_mps": [-10, 10], "throttle": [0, 1],
                        "thrust_diff_N": [-2e5, 2e5], "dr_rad": [-0.4, 0.4], "reserve_fraction": 0.1}, "x")
    assert lim.get("da") == pytest.approx((math.radians(-20), math.radians(20)))
    assert lim.get("p") == pytest.approx((math.radians(-5), math.radians(5)))
    assert lim.get("v") == (-10.0, 10.0) and lim.get("throttle") == (0.0, 1.0)
    assert lim.get("thrust_diff") == (-2e5, 2e5) and lim.get("dr") == (-0.4, 0.4)
    assert lim.reserve_fraction == 0.1 and lim.get("de") is None


@pytest.mark.parametrize("table, match", [
    ({"da_deg": 20}, "pair"), ({"da_deg": [20, -20]}, "low < high"), ({"reserve_fraction": 0.7}, r"\[0, 0.5\)"),
    ({"da_deg": [-1, 1], "da_rad": [-1, 1]}, "twice"), ({"da_deg": ["a", 1]}, "pair"),
])
def test_bad_limits(table: dict, match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        parse_limits(table, "cfg.toml")


def test_config_limits_fall_back_to_the_simulators() -> None:
    f4 = limits_from_config(load_aircraft("f4"))  # [sim] de/da/dr_limits_deg, throttle 0..1
    assert f4.get("de") == pytest.approx((math.radians(-21), math.radians(7)))
    assert f4.get("de_left") == f4.get("de") and f4.get("throttle") == (0.0, 1.0)
    assert "[sim]" in f4.source
    b747 = limits_from_config(load_aircraft("b747"))
    assert b747.get("phi") == pytest.approx((math.radians(-30), math.radians(30)))


def test_margins_closed_form() -> None:
    lim = Limits({"x": (-1.0, 3.0)}, 0.1)
    c = check_limit("x", 2.0, 0.25, lim, 1.96)
    assert c.margin == pytest.approx(1.0) and c.margin_fraction == pytest.approx(0.25)
    assert c.margin_sigma == pytest.approx(4.0) and c.required == pytest.approx(0.4)
    assert c.feasible and c.feasible_confident  # 1.0 - 1.96*0.25 = 0.51 >= 0.4
    c = check_limit("x", 2.5, 0.25, lim, 1.96)
    assert c.feasible and not c.feasible_confident  # 0.5 >= 0.4 but 0.5 - 0.49 < 0.4
    c = check_limit("x", 3.5, 0.0, lim, 1.96)
    assert c.margin == pytest.approx(-0.5) and not c.feasible and c.margin_sigma == -math.inf
    c = check_limit("y", 3.5, 0.1, lim, 1.96)
    assert c.feasible is None and math.isnan(c.margin)
