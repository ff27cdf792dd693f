"""Calibration of the corrected intervals (issue 6): degrees of freedom and a small-sample study.

benchmarks/calibration.py runs the 200-flight studies (figures in benchmarks/README.md,
``## calibration``); here the closed-form behaviour of the Satterthwaite degrees of
freedom of :func:`fdtool.estimation.ols.colored_dof`, a kernel Monte Carlo showing
why they are needed, and a 30-flight version of the longitudinal ``fdtool.sim`` study.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from fdtool.estimation.ols import colored_dof, ols

REPO = Path(__file__).resolve().parents[2]


def _ar1(rng: np.random.Generator, n: int, a: float) -> np.ndarray:
    """Stationary AR(1) with unit variance and coefficient ``a``."""
    w = rng.standard_normal(n) * np.sqrt(1 - a * a)
    out = np.empty(n)
    out[0] = rng.standard_normal()
    for k in range(1, n):
        out[k] = a * out[k - 1] + w[k]
    return out


def test_colored_dof_closed_form() -> None:
    """White residuals and a white regressor: ν ≈ N/2; a single Fourier-bin sinusoid: ν = 2."""
    rng = np.random.default_rng(1)
    N = 2000
    v = rng.standard_normal(N)
    x = rng.standard_normal(N)
    A = x[:, None] / (x @ x)
    nu = colored_dof(A, v)
    # N/2 ordinates of 2 dof each, weighted by the regressor's own periodogram |A(f)|²,
    # which for white x is exponentially distributed (E w² = 2 (E w)²): ν = 2 (Σw)²/Σw² ≈ N/2
    assert 0.42 * N < nu[0] < 0.58 * N
    t = np.arange(N)
    s = np.sin(2 * np.pi * 7 * t / N)  # exactly on bin 7: all its weight in one ordinate
    nu_s = colored_dof(s[:, None] / (s @ s), v)
    assert nu_s[0] == pytest.approx(2.0, rel=1e-6)
    # two records: the ordinates of both count
    nu_2 = colored_dof(np.vstack([s[:, None], s[:, None]]) / (2 * s @ s), np.concatenate([v, v[::-1]]),
                       [slice(0, N), slice(N, 2 * N)])
    assert nu_2[0] == pytest.approx(4.0, rel=0.05)
    # the bias column of a fit sits at zero frequency (one ordinate of 1 dof)
    fit = ols(np.column_stack([x, np.ones(N)]), 0.5 * x + v)
    assert fit.dof_colored.shape == (2,) and fit.dof_colored[1] < 1.5 and fit.dof_colored[0] > 0.42 * N


def test_slow_regressor_needs_few_dof() -> None:
    """A slowly varying regressor and coloured residuals: t(ν) intervals cover, t(N − n) ones do not.

    This is the ``Cl_beta`` case of the calibration study (β driven by low-frequency
    gusts): the corrected variance leans on a few low-frequency periodogram ordinates.
    """
    rng = np.random.default_rng(7)
    N, reps = 600, 300
    hit_nu, hit_n, nus = 0, 0, []
    for _ in range(reps):
        x = _ar1(rng, N, 0.99)  # correlation time 100 samples: its power in a handful of bins
        v = _ar1(rng, N, 0.9)  # coloured residuals
        fit = ols(np.column_stack([x, np.ones(N)]), 2.0 * x + v)
        se = fit.stderr_colored[0]
        err = abs(fit.theta[0] - 2.0)
        nu = fit.dof_colored[0]
        nus.append(nu)
        hit_nu += err <= stats.t.ppf(0.975, nu) * se
        hit_n += err <= stats.t.ppf(0.975, fit.dof) * se
    assert np.median(nus) < 20  # far fewer than N − n = 598 (median about 6)
    # seed 7: 93 % against 85 % (seeds 1-3: 93-94 % against 85-88 %); the rest of the
    # gap is the sandwich's own small-sample bias
    assert hit_nu / reps > hit_n / reps + 0.03
    assert hit_nu / reps >= 0.89


def _bench():
    spec = importlib.util.spec_from_file_location("calibration_bench", REPO / "benchmarks" / "calibration.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_calibration_sim_longitudinal_small() -> None:
    """30 flights of the longitudinal ``fdtool.sim`` study (exact-structure F-4, turbulence).

    The 200-flight run gives 90–97.5 % per parameter in both methods; at 30 flights
    the binomial σ of a 95 % coverage is 4 %, so the tolerance is loose (seeds from
    20 000, 30 000, 40 000, 50 000 give means 92–98 % and minima 80–93 %).
    """
    bench = _bench()
    acc = bench.run("sim_lon", 30, seed0=20_000)
    rows = bench.rows("sim_lon", acc)
    assert {(r["model"], r["method"]) for r in rows} == {(m, k) for m in ("CL", "CD", "Cm") for k in ("ee", "fd")}
    for method in ("ee", "fd"):
        sel = [r for r in rows if r["method"] == method]
        assert len(sel) == 9 and all(r["n"] == 30 for r in sel)
        cov = [r["coverage"] for r in sel]
        conv = [r["coverage_conventional"] for r in sel]
        assert np.mean(cov) >= 0.88 and min(cov) >= 0.7, (method, cov)
        # conventional: about 37 % (ee) and 75 % (fd) over 200 flights
        assert np.mean(conv) < np.mean(cov) - (0.3 if method == "ee" else 0.05), (method, conv)
        # the truth is recovered: no mean is off by more than 3.5 standard errors of a mean
        for r in sel:
            assert abs(r["mean"] - r["truth"]) < 3.5 * r["sd"] / np.sqrt(30) + 1e-12, r
    text = bench.table(rows)
    assert "sim_lon ee: corrected coverage" in text and "Cm_q" in text


def test_bench_bad_study() -> None:
    with pytest.raises(ValueError, match="unknown study 'lon'"):
        _bench().flight("lon", 1)
