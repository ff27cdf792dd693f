"""Spencer's 15-point smoother and the central-difference stencils: closed forms and the recipe's end rules."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from fdtool.dsp.stencils import CENTRAL17, central3, central5, central17, spencer15

DT = 0.04


def _recipe_spencer(x: list[float]) -> list[float]:
    """attas-regls.md step 3, written out sample by sample (1-based points as the recipe counts them)."""
    n = len(x)
    w15 = [74, 67, 46, 21, 3, -5, -6, -3]
    out = list(x)
    for p in range(1, n + 1):
        i = p - 1
        from_end = min(p, n + 1 - p)  # 1 = first or last point
        if from_end >= 8:
            out[i] = (w15[0] * x[i] + sum(w15[k] * (x[i + k] + x[i - k]) for k in range(1, 8))) / 320
        elif from_end >= 4:
            out[i] = (34 * x[i] + 24 * (x[i + 1] + x[i - 1]) + 7 * (x[i + 2] + x[i - 2])) / 96
    return out


def _recipe_central17(x: list[float], dt: float) -> list[float]:
    """attas-regls.md step 4, written out sample by sample."""
    n = len(x)
    c = [0.888888888876, -0.311111111099, 0.113131313125, -0.035353535351, 0.008702408702,
         -0.001554001554, 0.000177600178, -0.000009712510]
    out = [0.0] * n
    for p in range(3, n - 1):  # points 3 .. n-2
        i = p - 1
        if 10 <= p <= n - 9:
            out[i] = sum(c[k - 1] * (x[i + k] - x[i - k]) for k in range(1, 9)) / dt
        else:
            out[i] = (2 / 3 * (x[i + 1] - x[i - 1]) - 1 / 12 * (x[i + 2] - x[i - 2])) / dt
    out[0] = out[1] = out[2]
    out[n - 1] = out[n - 2] = out[n - 3]
    return out


@pytest.mark.parametrize("n", [9, 14, 15, 40])
def test_spencer_follows_the_recipe_sample_by_sample(n: int) -> None:
    x = np.random.default_rng(n).standard_normal(n)
    np.testing.assert_allclose(spencer15(x, DT), _recipe_spencer(list(x)), rtol=0, atol=1e-15)
    assert np.array_equal(spencer15(x)[:3], x[:3]) and np.array_equal(spencer15(x)[-3:], x[-3:])


def test_spencer_passes_cubics_and_lines() -> None:
    t = np.arange(60) * DT
    cubic = 0.3 - 1.2 * t + 0.7 * t**2 - 0.25 * t**3
    y = spencer15(cubic)
    np.testing.assert_allclose(y[7:-7], cubic[7:-7], rtol=0, atol=1e-13)  # the 15-point part
    line = 2.0 - 3.0 * t
    np.testing.assert_allclose(spencer15(line), line, rtol=0, atol=1e-13)  # every sample, end rules too
    # the 5-point end filter flattens curvature by exactly its second moment: 104/96 samples²
    quad = t**2
    np.testing.assert_allclose(spencer15(quad)[3:7] - quad[3:7], 104 / 96 * DT**2, rtol=1e-10)


def test_spencer_columns_and_short_segments() -> None:
    X = np.random.default_rng(1).standard_normal((30, 3))
    Y = spencer15(X)
    for j in range(3):
        np.testing.assert_array_equal(Y[:, j], spencer15(X[:, j]))
    short = np.random.default_rng(2).standard_normal(6)  # every sample within 2 of an end: all raw
    np.testing.assert_array_equal(spencer15(short), short)


def test_central17_coefficients_are_the_16th_order_stencil() -> None:
    exact = [Fraction(8, 9), Fraction(-14, 45), Fraction(56, 495), Fraction(-7, 198), Fraction(56, 6435),
             Fraction(-2, 1287), Fraction(8, 45045), Fraction(-1, 102960)]
    np.testing.assert_allclose(CENTRAL17, [float(f) for f in exact], rtol=2e-10, atol=5e-13)  # the printed 12 decimals
    # exactness on t^(2m+1), m = 0..7: Σ c_k k^(2m+1) = 1/2 for m = 0, 0 otherwise (in exact arithmetic)
    for m in range(8):
        s = sum(f * k ** (2 * m + 1) for k, f in enumerate(exact, start=1))
        assert s == (Fraction(1, 2) if m == 0 else 0)


@pytest.mark.parametrize("n", [12, 19, 50])
def test_central17_follows_the_recipe_sample_by_sample(n: int) -> None:
    x = np.random.default_rng(n).standard_normal(n)
    np.testing.assert_allclose(central17(x, DT), _recipe_central17(list(x), DT), rtol=1e-13, atol=1e-12)


def test_stencils_exact_on_polynomials_of_their_order() -> None:
    t = (np.arange(64) - 32) * DT  # centred so that the powers stay of order one
    rng = np.random.default_rng(3)
    c4 = rng.standard_normal(5)
    p4, d4 = np.polyval(c4, t), np.polyval(np.polyder(c4), t)
    np.testing.assert_allclose(central5(p4, DT)[2:-2], d4[2:-2], rtol=0, atol=1e-11)
    # the first and last two samples copy the third from their end
    assert central5(p4, DT)[0] == central5(p4, DT)[2] and central5(p4, DT)[-1] == central5(p4, DT)[-3]
    c16 = rng.standard_normal(17) / 10
    p16, d16 = np.polyval(c16, t), np.polyval(np.polyder(c16), t)
    # exact up to the last digits of the printed coefficients (|Σ 2k c_k − 1| ≈ 1e-11)
    np.testing.assert_allclose(central17(p16, DT)[9:-9], d16[9:-9], rtol=0, atol=1e-9 * np.abs(d16).max())
    # a degree-5 polynomial is not exact for the 5-point stencil: error −h⁴/30 x⁽⁵⁾
    p5 = t**5
    err = central5(p5, DT)[2:-2] - 5 * t[2:-2] ** 4
    np.testing.assert_allclose(err, -DT**4 / 30 * 120, rtol=1e-6)


@pytest.mark.parametrize("stencil,coef", [(central5, [2 / 3, -1 / 12]), (central17, list(CENTRAL17))])
def test_stencil_response_to_a_sinusoid(stencil, coef) -> None:
    """On sin(ωt) a central stencil gives (2/dt) Σ c_k sin(kωdt) cos(ωt): its frequency response."""
    t = np.arange(200) * DT
    for w in (2.0, 10.0, 30.0):  # rad/s; ω dt = 0.08 ... 1.2
        x = np.sin(w * t)
        gain = 2 / DT * sum(c * np.sin(k * w * DT) for k, c in enumerate(coef, start=1))
        d = stencil(x, DT)
        inner = slice(9, -9)
        np.testing.assert_allclose(d[inner], gain * np.cos(w * t[inner]), rtol=0, atol=1e-11 * w)
    # and the 17-point response is ω to 1e-8 up to ω dt = 0.5
    w = 0.5 / DT
    g17 = 2 / DT * sum(c * np.sin(k * 0.5) for k, c in enumerate(CENTRAL17, start=1))
    assert g17 == pytest.approx(w, rel=1e-8)


def test_central3_is_numpy_gradient() -> None:
    x = np.random.default_rng(4).standard_normal((20, 2))
    np.testing.assert_array_equal(central3(x, DT), np.gradient(x, DT, axis=0, edge_order=2))
