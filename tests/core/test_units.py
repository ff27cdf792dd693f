import numpy as np
import pytest

from fdtool.errors import ConfigError
from fdtool.units import G0, convert, parse_unit, to_si


@pytest.mark.parametrize(
    "unit,value,expected,si",
    [
        ("deg", 180.0, np.pi, "rad"),
        ("deg/s", 90.0, np.pi / 2, "rad/s"),
        ("ft", 1.0, 0.3048, "m"),
        ("ft/s", 10.0, 3.048, "m/s"),
        ("kt", 1.0, 1852.0 / 3600.0, "m/s"),
        ("g", 1.0, G0, "m/s^2"),
        ("psf", 1.0, 47.880258980335, "Pa"),
        ("hPa", 1013.25, 101325.0, "Pa"),
        ("degC", 15.0, 288.15, "K"),
        ("%", 50.0, 0.5, "1"),
        ("slug/ft^3", 1.0, 515.3788184, "kg/m^3"),
        ("slug*ft^2", 1.0, 1.3558179483, "kg*m^2"),
        ("M/S**2", 2.0, 2.0, "m/s^2"),
        ("DEG/S2", 1.0, np.pi / 180, "rad/s^2"),
    ],
)
def test_to_si(unit, value, expected, si):
    v, s = to_si(np.array([value]), unit)
    assert s == si
    assert v[0] == pytest.approx(expected, rel=1e-9)


def test_round_trip_and_dimension_check():
    assert convert(np.array([1.0]), "kt", "km/h")[0] == pytest.approx(1.852)
    with pytest.raises(ConfigError, match="cannot convert"):
        convert(np.array([1.0]), "deg", "m")


def test_unknown_unit_is_named():
    with pytest.raises(ConfigError, match="'furlong'"):
        parse_unit("furlong")
