"""The Fourier smoothing's segment ends: clean segments untouched, glitch runs at the ends taken out."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.dsp.differentiate import derivative
from fdtool.dsp.wiener import end_glitches, fourier_smoothing, fourier_smoothing_columns

DT = 0.04
T = np.arange(751) * DT


def _q() -> tuple[np.ndarray, np.ndarray]:
    """A short-period-like pitch rate (rad/s) and its exact derivative (rad/s²)."""
    w = 2 * np.pi * 0.4
    q = 0.02 * np.sin(w * T) * np.exp(-0.05 * T) + 0.003 * np.cos(0.9 * T + 0.3)
    qd = 0.02 * np.exp(-0.05 * T) * (w * np.cos(w * T) - 0.05 * np.sin(w * T)) - 0.0027 * np.sin(0.9 * T + 0.3)
    return q, qd


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(a**2)))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("sigma", [1e-5, 3e-4, 2e-3])
def test_clean_segments_are_untouched(seed: int, sigma: float) -> None:
    q, _ = _q()
    n = 40 + 150 * seed  # short and long segments
    x = (q + sigma * np.random.default_rng(seed).standard_normal(T.size))[:n]
    xs_r, info_r = fourier_smoothing(x, DT, ends="robust")
    xs_w, _ = fourier_smoothing(x, DT, ends="raw")
    np.testing.assert_array_equal(xs_r, xs_w)
    assert info_r["replaced"].size == 0
    assert xs_r[0] == x[0] and xs_r[-1] == x[-1]


def _glitched(seed: int, sigma: float = 5e-5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q, qd = _q()
    x = q + sigma * np.random.default_rng(seed).standard_normal(T.size)
    clean = x.copy()
    # as at the ATTAS fAttasAil1 start and end: alternating jumps of ~0.5 °/s on a signal
    # whose noise is ~0.003 °/s
    x[:3] += np.radians([0.65, -0.53, 0.29])
    x[-2:] += np.radians([-0.62, 0.57])
    return x, clean, qd


@pytest.mark.parametrize("seed", range(4))
def test_end_glitches_are_found_and_replaced(seed: int) -> None:
    x, clean, qd = _glitched(seed)
    g, h = end_glitches(x[:, None], DT)
    # the run found is the glitch, or the glitch and a clean sample next to it
    assert g[0] in (3, 4) and h[0] in (2, 3, 4)
    xs, info = fourier_smoothing(x, DT)
    assert info["replaced"].tolist() == list(range(g[0])) + list(range(x.size - h[0], x.size))
    edge = np.r_[np.arange(13), np.arange(x.size - 13, x.size)]  # the first and last 0.5 s
    e_rob = _rms((derivative(x, DT) - qd)[edge])
    e_raw = _rms((derivative(x, DT, ends="raw") - qd)[edge])
    e_clean = _rms((derivative(clean, DT) - qd)[edge])
    # measured over 8 seeds: robust/clean 2.4-7.1 (the replaced samples are extrapolated from
    # the rest, whose smoothed slope at its end carries the smoother's own end error),
    # raw/robust 97-280
    assert e_rob < 8.0 * e_clean
    assert e_raw > 50.0 * e_rob
    assert _rms((xs - clean)[edge]) < 8 * 5e-5  # the smoothed rate is back within a few σ of the signal
    # the middle is about as accurate as without the glitches (the filter's cut-off may move a little:
    # 0.7-2.3 times the clean error, which is 0.1 % of the signal's peak derivative)
    mid = slice(60, -60)
    e_mid = _rms((derivative(x, DT) - qd)[mid])
    assert e_mid < 3.0 * _rms((derivative(clean, DT) - qd)[mid]) and e_mid < 0.003 * np.abs(qd).max()


def test_glitch_columns_independent() -> None:
    x, clean, _ = _glitched(0)
    X = np.column_stack([clean, x, 2 * clean])
    xs, infos = fourier_smoothing_columns(X, DT)
    g, h = end_glitches(x[:, None], DT)
    assert [i["replaced"].size for i in infos] == [0, g[0] + h[0], 0]
    np.testing.assert_array_equal(xs[:, 0], fourier_smoothing(clean, DT)[0])
    np.testing.assert_array_equal(xs[:, 1], fourier_smoothing(x, DT)[0])


def test_short_segments_are_not_searched() -> None:
    x, _, _ = _glitched(1)
    g, h = end_glitches(x[:15, None], DT)
    assert g[0] == 0 and h[0] == 0
