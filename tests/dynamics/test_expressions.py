"""Safe expressions: parsing whitelist, evaluation on arrays, symbolic derivatives, pickling."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from fdtool.dynamics.expressions import Expression, check_names, parse_expression
from fdtool.errors import ConfigError


def test_evaluates_on_arrays_and_numbers():
    e = parse_expression("CL_0 + CL_alpha*alpha + 0.5*sin(alpha)**2 - -1", "t")
    a = np.array([0.1, 0.2])
    assert e.symbols == {"CL_0", "CL_alpha", "alpha"}
    np.testing.assert_allclose(e({"CL_0": 0.1, "CL_alpha": 4.0, "alpha": a}), 0.1 + 4 * a + 0.5 * np.sin(a) ** 2 + 1)
    assert Expression(2.5).value == 2.5 and Expression("pi/2").value == pytest.approx(math.pi / 2)


@pytest.mark.parametrize("text", [
    "__import__('os').system('x')", "a.b", "x[0]", "lambda: 1", "a if b else c", "a < b", "'s'",
    "f(x)", "sin(x=1)", "_private + 1", "a and b", "[1, 2]", "sin(1, 2)", "True", "a % b",
])
def test_rejects_everything_outside_the_whitelist(text):
    with pytest.raises(ConfigError) as e:
        parse_expression(text, "[dynamics.m.coefficients] CL")
    assert "[dynamics.m.coefficients] CL" in str(e.value) and "\n" not in str(e.value)


def test_syntax_error_and_empty():
    for bad in ("1 +", "", "   "):
        with pytest.raises(ConfigError):
            parse_expression(bad)


@pytest.mark.parametrize("text", [
    "a*b + b**3 - a/b", "sin(a)*cos(b) + tan(a*b)", "exp(a - b) + log(b) + sqrt(b)", "atan2(a, b) + atan(a)",
    "tanh(a) + sinh(b) - cosh(a)", "asin(a/2) + acos(a/3)", "abs(a - 2) + a**b", "max(a, b) + min(a*b, 1)",
])
def test_symbolic_derivatives_match_central_differences(text):
    e = parse_expression(text)
    ns = {"a": 0.7, "b": 1.3}
    for v in ("a", "b"):
        d = e.derivative(v)(ns)
        h = 1e-6
        num = (e({**ns, v: ns[v] + h}) - e({**ns, v: ns[v] - h})) / (2 * h)
        assert d == pytest.approx(num, rel=1e-6, abs=1e-8)
    assert e.derivative("c").value == 0.0


def test_bind_folds_constants_and_pickles():
    e = parse_expression("q*c/(2*V0) + k").bind({"c": 2.0, "V0": 100.0})
    assert e.symbols == {"q", "k"}
    assert e({"q": 3.0, "k": 1.0}) == pytest.approx(1.03)
    d = e.derivative("q")
    assert d.is_constant and d.value == pytest.approx(0.01)
    for x in (e, d):
        y = pickle.loads(pickle.dumps(x))
        assert y({"q": 2.0, "k": 0.0}) == x({"q": 2.0, "k": 0.0})


def test_missing_name_and_check_names():
    e = parse_expression("a + b", "entry")
    with pytest.raises(ConfigError, match="no value for 'b'"):
        e({"a": 1.0})
    check_names(e, ["a", "b"], "entry")
    with pytest.raises(ConfigError, match="unknown name"):
        check_names(e, ["a"], "entry")
