"""SIDPAC's optimal Fourier smoothing: each step against its written-out definition, and the whole on a maneuver."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.dsp.differentiate import smooth_differentiate
from fdtool.dsp.sidpac import _endpoint_lowpass, sidpac_endpoints, sidpac_smoothing_columns, sidpac_wiener_filter

DT = 0.02


def test_endpoint_lowpass_is_smoos_raised_cosine_filter() -> None:
    n = 301
    h0, h = _endpoint_lowpass(n, DT, 1.0)
    # written out as SIDPAC's xsmep defines it (in Hz and rad/s, before normalising)
    m = round(n / 2 - 0.1)
    f, ft = 1.0, 1.0 + np.pi / (m * DT)
    w, wt = 2 * np.pi * f, 2 * np.pi * ft
    i = np.arange(1, m + 1)
    raw = (np.pi / (2 * i * DT)) * (np.sin(wt * i * DT) + np.sin(w * i * DT)) / (np.pi**2 - ((wt - w) * i * DT) ** 2)
    norm = (f + ft) + 2 * raw.sum()
    np.testing.assert_allclose(h, raw / norm, rtol=1e-12, atol=1e-15)
    assert h0 == pytest.approx((f + ft) / norm, rel=1e-12)
    assert h0 + 2 * h.sum() == pytest.approx(1.0, abs=1e-14)  # unit DC gain


def test_endpoints_from_the_neighbours() -> None:
    x = np.random.default_rng(0).standard_normal((200, 2))
    a, b = sidpac_endpoints(x, DT)
    h0, h = _endpoint_lowpass(200, DT, 1.0)
    m = h.size
    for j in range(2):
        for z, got in ((x[:, j], a[j]), (x[::-1, j], b[j])):
            s = [h0 * z[i] + 2 * sum(h[k - 1] * z[i + k] for k in range(1, m + 1)) for i in (1, 2, 3)]
            slope, icpt = np.polyfit([1.0, 2.0, 3.0], s, 1)
            assert got == pytest.approx(icpt, rel=1e-10, abs=1e-13)
    c = np.full((100, 1), 3.5)  # a constant has its own end values, whatever the end samples say
    c[0] = c[-1] = 100.0
    a, b = sidpac_endpoints(c, DT)
    assert a[0] == pytest.approx(3.5, rel=1e-12) and b[0] == pytest.approx(3.5, rel=1e-12)


def test_wiener_filter_recovers_the_spectrum_models() -> None:
    rng = np.random.default_rng(1)
    M = 998
    k = np.arange(1, M + 1)
    c_true, noise_true = 2.0, 1e-4
    signs = np.where(rng.random(M) < 0.5, -1.0, 1.0)
    b = c_true / k**3 * signs + noise_true * rng.standard_normal(M)
    W, c, noise = sidpac_wiener_filter(b)
    # c/k³ is fitted to envelope points where signal and noise meet, so c comes out high by about
    # what the noise adds there, and the noise model is the RMS of the local maxima of |b|
    # (above the RMS of the noise); the cut-off where the two models cross is where the
    # signal sinks into the noise
    assert c_true < c < 2.5 * c_true
    assert noise_true < noise < 2.5 * noise_true
    assert (c / noise) ** (1 / 3) == pytest.approx((c_true / noise_true) ** (1 / 3), rel=0.2)
    np.testing.assert_allclose(W, (c / k**3) ** 2 / ((c / k**3) ** 2 + noise**2), rtol=1e-12)
    # W falls through 1/2 at k = (c / noise)^(1/3)
    kc = (c / noise) ** (1 / 3)
    assert W[int(np.floor(kc)) - 1] >= 0.5 > W[int(np.ceil(kc)) - 1]


def _maneuver(sigma: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A doublet-like pitch-rate response that starts and ends in trim (SIDPAC's case), rad/s and rad/s²."""
    t = np.arange(600) * DT
    w = 2 * np.pi * 0.6
    env = np.exp(-((t - 6.0) / 2.0) ** 2)
    q = 0.05 * env * np.sin(w * (t - 6.0))
    qd = 0.05 * env * (w * np.cos(w * (t - 6.0)) - (t - 6.0) / 2.0 * np.sin(w * (t - 6.0)))
    return q + sigma * np.random.default_rng(seed).standard_normal(t.size), q, qd


@pytest.mark.parametrize("seed", range(3))
def test_sidpac_smoothing_of_a_maneuver(seed: int) -> None:
    sigma = 1e-3
    x, q, qd = _maneuver(sigma, seed)
    xs, infos = sidpac_smoothing_columns(x[:, None], DT)
    info = infos[0]
    assert info["noise_std"] == pytest.approx(sigma, rel=0.15)
    assert np.sqrt(np.mean((xs[:, 0] - q) ** 2)) < 0.4 * sigma
    assert 0.6 < info["cutoff_hz"] < 5.0  # the signal is at 0.6 Hz, the noise white to 25 Hz
    # the derivative is the cosine series of the same coefficients (SIDPAC compzsd)
    _, xd, _ = smooth_differentiate(x, DT, "sidpac", "fourier")
    inner = slice(25, -25)
    assert np.sqrt(np.mean((xd - qd)[inner] ** 2)) < 0.05 * np.abs(qd).max()
    # and it is the derivative of the smoothed signal: integrated it gives the signal back
    integral = np.concatenate([[0.0], np.cumsum((xd[1:] + xd[:-1]) / 2 * DT)])
    np.testing.assert_allclose(integral, xs[:, 0] - xs[0, 0], rtol=0, atol=2e-3 * np.abs(q).max())
