"""Sliding-window features of a flight: pure, vectorised kernels on arrays.

Seed 002 §2.1.3 rates every batch (window) of data by three things: the
correlation of the regressors (eqs. 2.9–2.11, with the sum of one triangle of
the correlation matrix as an indicator and its rate of change to tell random
trim-noise correlations from real independence), the signal-to-noise ratio of
the response with the trim removed (≥ 3 usable, ≥ 10 good), and the Fourier
content around the aircraft's natural frequencies with a power threshold
(eqs. 2.12, 2.25–2.26).  HDSIdent adds the condition number of the information
matrix.  This module computes all of them for every window in one pass:

* the flight is cut into blocks of ``step`` samples; each window is ``m``
  consecutive blocks (the window length is rounded to a whole number of steps);
* per block, the means and the centred cross-product sums of all channels
  (one ``einsum``); per window, these combine exactly (parallel-variance
  formula) over ``m`` blocks, so nothing is computed ``window/step`` times and
  there is no cancellation between large cumulative sums;
* spectra are one batched real FFT (single precision) of the Hann-tapered
  windows, taken at 50 % overlap and held for the windows in between;
* the trim of each channel is a running median of block means over
  ``trim_s``, evaluated every eighth of its span.

Units: time s, frequency Hz, everything else in the channels' own units (SNR,
correlations and condition numbers are dimensionless).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

#: noise gain of the k-th order difference of white noise: sqrt(C(2k, k))
_DIFF_GAIN = {1: np.sqrt(2.0), 2: np.sqrt(6.0), 3: np.sqrt(20.0), 4: np.sqrt(70.0)}


def noise_std(x: np.ndarray, order: int = 3) -> float:
    """Standard deviation of the white measurement noise of a signal, from the data.

    The k-th difference of a smooth (band-limited, well-sampled) signal is
    nearly zero, while white noise of standard deviation σ passes with gain
    sqrt(C(2k, k)).  The median absolute difference (×1.4826, the normal-
    consistent MAD) ignores the few large differences at steps of a control
    input.  Quantised signals whose differences are mostly exactly zero fall
    back to the RMS of the differences below their 99th percentile.

    Parameters
    ----------
    x : numpy.ndarray
        Uniformly sampled signal (any unit).
    order : int
        Difference order, 1–4 (3 by default: at 10 samples per period of a
        sinusoid the signal leaks through with only 0.06 of the noise gain).

    Returns
    -------
    float
        σ in the unit of ``x``; 0 for a noise-free (or constant) signal.
    """
    if order not in _DIFF_GAIN:
        raise ValueError(f"noise_std: order must be 1..4, got {order}")
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    if x.size < order + 3:
        return 0.0
    if x.size > 200_000:
        # 100 blocks of 1000 samples spread over the flight give the same median
        # to well under 1 % and keep the whole-flight estimate cheap (hour-long flights)
        starts = np.linspace(0, x.size - 1000, 100).astype(int)
        d = np.abs(np.diff(x[starts[:, None] + np.arange(1000)], n=order, axis=1)).ravel()
    else:
        d = np.abs(np.diff(x, n=order))
    med = float(np.median(d))
    if med > 0:
        return 1.4826 * med / float(_DIFF_GAIN[order])
    nz = d[d > 0]
    if nz.size == 0:
        return 0.0
    cut = np.quantile(d, 0.99)
    inner = d[d <= cut]
    return float(np.sqrt(np.mean(inner**2)) / _DIFF_GAIN[order]) if inner.size else 0.0


def noise_floor(x: np.ndarray, sigma: float) -> float:
    """``sigma`` floored at 1e-6 of the signal's range, so noise-free signals give finite SNRs.

    Parameters
    ----------
    x : numpy.ndarray
        The signal.
    sigma : float
        Noise standard deviation from :func:`noise_std`, unit of ``x``.
    """
    x = np.asarray(x, dtype=np.float64)
    span = float(np.ptp(x)) if x.size else 0.0
    # the absolute floor keeps σ² representable (SI units: 1e-12 rad is nothing)
    return max(float(sigma), 1e-6 * span, 1e-12)


def window_layout(n: int, fs: float, window_s: float, step_s: float) -> tuple[int, int]:
    """Samples per step and steps per window for a flight of ``n`` samples at ``fs`` Hz.

    Returns
    -------
    step_n, m : int
        The window is ``m * step_n`` samples (``window_s`` rounded to a whole
        number of steps, at least 2 steps).
    """
    if fs <= 0 or not np.isfinite(fs):
        raise ValueError(f"sample rate must be positive, got {fs}")
    step_n = max(1, int(round(step_s * fs)))
    m = max(2, int(round(window_s * fs / step_n)))
    return step_n, m


def block_moments(X: np.ndarray, step_n: int) -> tuple[np.ndarray, np.ndarray]:
    """Means and centred cross-product sums of consecutive blocks of ``step_n`` rows.

    Parameters
    ----------
    X : numpy.ndarray, shape (n, k)
        Signals as columns (trailing rows that do not fill a block are dropped).
    step_n : int
        Rows per block.

    Returns
    -------
    mean : numpy.ndarray, shape (nb, k)
    css : numpy.ndarray, shape (nb, k, k)
        Σ (x_i − mean_i)(x_j − mean_j) within each block.
    """
    nb = X.shape[0] // step_n
    B = X[: nb * step_n].reshape(nb, step_n, X.shape[1])
    mean = B.mean(axis=1)
    C = B - mean[:, None, :]
    css = np.einsum("bsi,bsj->bij", C, C, optimize=True)
    return mean, css


def window_moments(mean_b: np.ndarray, css_b: np.ndarray, step_n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Combine block moments into window means and covariances (exact, no cancellation).

    Parameters
    ----------
    mean_b, css_b : numpy.ndarray
        From :func:`block_moments`.
    step_n, m : int
        Rows per block and blocks per window.

    Returns
    -------
    mean : numpy.ndarray, shape (nw, k)
    cov : numpy.ndarray, shape (nw, k, k)
        Population covariance (divided by the window's sample count).
    """
    nb, k = mean_b.shape
    nw = nb - m + 1
    if nw < 1:
        return np.empty((0, k)), np.empty((0, k, k))
    from numpy.lib.stride_tricks import sliding_window_view

    Mv = sliding_window_view(mean_b, m, axis=0)          # (nw, k, m)
    mean = Mv.mean(axis=2)
    D = Mv - mean[:, :, None]                              # block mean − window mean
    between = np.einsum("wim,wjm->wij", D, D, optimize=True) * step_n
    cs = np.cumsum(css_b, axis=0)
    # within-block sums over m consecutive blocks; css are non-negative on the
    # diagonal and small, so a cumulative difference is safe here
    within = cs[m - 1:].copy()
    within[1:] -= cs[: nw - 1]
    cov = (within + between) / float(step_n * m)
    return mean, cov


def trim_reference(mean_b: np.ndarray, B: np.ndarray, m: int, k: int) -> np.ndarray:
    """Trim value of every channel at every window: a running median of block medians.

    The median over ``k`` blocks centred on the window (``k`` well above the
    window's ``m`` blocks) follows slow trim changes but not the maneuvers,
    which occupy a minority of the span.

    Parameters
    ----------
    mean_b : numpy.ndarray, shape (nb, c)
        Block means (only the shape is used when ``B`` is given).
    B : numpy.ndarray, shape (nb, step, c)
        The samples in blocks.
    m, k : int
        Blocks per window and per trim span.

    Returns
    -------
    numpy.ndarray, shape (nw, c)
    """
    nb = B.shape[0]
    nw = nb - m + 1
    if nw < 1:
        return np.empty((0, B.shape[2]))
    med_b = mean_b                                         # block means: cheap, and the median over k of them is robust
    k = min(k, nb)
    from numpy.lib.stride_tricks import sliding_window_view

    # k blocks centred on each window, shifted inwards near the ends of the
    # flight so that every trim is the median of k real blocks
    first = np.clip(np.arange(nw) + m // 2 - k // 2, 0, nb - k)
    V = sliding_window_view(med_b, k, axis=0)              # (nb - k + 1, c, k)
    # the trim moves on the scale of k blocks: evaluate it every k/8 windows and
    # hold it in between (the medians are the scan's costliest reduction)
    hold = max(1, k // 8)
    at = np.arange(0, nw, hold)
    coarse = np.median(V[first[at]], axis=2)
    return coarse[np.minimum(np.arange(nw) // hold, at.size - 1)]


def correlation(cov: np.ndarray, excited: np.ndarray | None = None) -> np.ndarray:
    """Correlation matrices from covariance matrices (seed 002 eq. 2.9).

    Parameters
    ----------
    cov : numpy.ndarray, shape (..., k, k)
    excited : numpy.ndarray of bool, shape (..., k), optional
        Channels to keep; the others (and any with zero variance) get a unit
        diagonal and zero correlations, so they neither count as collinear nor
        make the matrix singular.

    Returns
    -------
    numpy.ndarray, shape (..., k, k)
    """
    var = np.diagonal(cov, axis1=-2, axis2=-1)
    ok = var > 0
    if excited is not None:
        ok = ok & excited
    sd = np.where(ok, np.sqrt(np.where(ok, var, 1.0)), 1.0)
    R = cov / (sd[..., :, None] * sd[..., None, :])
    mask = ok[..., :, None] & ok[..., None, :]
    R = np.where(mask, R, 0.0)
    k = cov.shape[-1]
    eye = np.broadcast_to(np.eye(k, dtype=bool), R.shape)
    R = np.where(eye, 1.0, np.clip(R, -1.0, 1.0))
    return R


def correlation_summary(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest |r| and the sum of |r| over one triangle (seed 002's indicator).

    Parameters
    ----------
    R : numpy.ndarray, shape (..., k, k)

    Returns
    -------
    max_corr, corr_sum : numpy.ndarray, shape (...)
    """
    k = R.shape[-1]
    if k < 2:
        z = np.zeros(R.shape[:-2])
        return z, z
    iu = np.triu_indices(k, 1)
    tri = np.abs(R[..., iu[0], iu[1]])
    return tri.max(axis=-1), tri.sum(axis=-1)


def condition_number(R: np.ndarray) -> np.ndarray:
    """Condition number λmax/λmin of symmetric positive semi-definite matrices.

    Parameters
    ----------
    R : numpy.ndarray, shape (..., k, k)
        Correlation (scaled information) matrices.

    Returns
    -------
    numpy.ndarray, shape (...)
        ``inf`` for singular matrices.
    """
    if R.shape[-1] == 0:
        return np.ones(R.shape[:-2])
    ev = np.linalg.eigvalsh(R)
    lo = ev[..., 0]
    hi = ev[..., -1]
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.where(lo > hi * 1e-13, hi / np.where(lo > 0, lo, 1.0), np.inf)
    return c


def excess_spectrum(Y: np.ndarray, starts: np.ndarray, win_n: int, fs: float,
                    sigma: np.ndarray, chunk: int = 4096) -> tuple[np.ndarray, np.ndarray]:
    """Power above the noise floor of every window, summed over channels.

    Each window of each channel is centred, Hann-tapered and transformed (seed
    002 eq. 2.12); the power ρ = Y·conj(Y)/n (eq. 2.26) is scaled so that white
    noise of the channel's σ has an expected power of 1 in every bin, and 1 is
    subtracted: what is left is the power the signal adds above the noise, in
    units of noise power, comparable between channels.

    Parameters
    ----------
    Y : numpy.ndarray, shape (n, c)
        Response channels as columns.
    starts : numpy.ndarray of int
        First sample of each window.
    win_n : int
        Window length, samples.
    fs : float
        Sample rate, Hz.
    sigma : numpy.ndarray, shape (c,)
        Noise standard deviation of each channel (floored, > 0).
    chunk : int
        Windows transformed per batch (memory bound).

    Returns
    -------
    freqs : numpy.ndarray, shape (win_n // 2 + 1,)
        Hz.
    excess : numpy.ndarray, shape (nw, nfreq)
        Excess power, noise-power units, ≥ 0 (DC set to 0).
    """
    from numpy.lib.stride_tricks import sliding_window_view
    from scipy import fft as sfft

    freqs = np.fft.rfftfreq(win_n, 1.0 / fs)
    nw = starts.size
    out = np.zeros((nw, freqs.size))
    if nw == 0:
        return freqs, out
    # single precision is ample for a power ratio and halves the memory traffic
    taper = np.hanning(win_n + 2)[1:-1].astype(np.float32)
    inv_norm = np.float32(1.0 / float(np.sum(taper.astype(np.float64) ** 2)))
    for c in range(Y.shape[1]):
        # scaled by 1/σ first, so that white noise has unit power in every bin
        y = (Y[:, c] * (1.0 / sigma[c])).astype(np.float32)
        V = sliding_window_view(y, win_n)
        for a in range(0, nw, chunk):
            W = V[starts[a:a + chunk]]
            W = (W - W.mean(axis=1, keepdims=True)) * taper
            F = sfft.rfft(W, axis=1, overwrite_x=True)
            P = F.real * F.real
            P += F.imag * F.imag
            P *= inv_norm
            P -= 1.0
            np.maximum(P, 0.0, out=P)
            out[a:a + chunk] += P
    out[:, 0] = 0.0
    return freqs, out


def band_content(freqs: np.ndarray, excess: np.ndarray, band_hz: tuple[float, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dominant frequency, in-band fraction and total of the excess power.

    Parameters
    ----------
    freqs : numpy.ndarray
        Hz.
    excess : numpy.ndarray, shape (..., nfreq)
        From :func:`excess_spectrum`.
    band_hz : (float, float)
        Band of the aircraft's modes, Hz.

    Returns
    -------
    dominant_hz : numpy.ndarray
        Frequency of the largest excess power, Hz; 0 where there is none.
    band_fraction : numpy.ndarray
        Σ excess in the band / Σ excess (0 where there is none).
    total : numpy.ndarray
        Σ excess, noise-power units.
    """
    total = excess.sum(axis=-1)
    inband = (freqs >= band_hz[0]) & (freqs <= band_hz[1])
    frac = np.where(total > 0, excess[..., inband].sum(axis=-1) / np.where(total > 0, total, 1.0), 0.0)
    dom = np.where(total > 0, freqs[np.argmax(excess, axis=-1)], 0.0)
    return dom, frac, total


@dataclass(frozen=True)
class WindowFeatures:
    """Features of every sliding window of one axis of a flight.

    Attributes
    ----------
    t_start : numpy.ndarray
        Start of each window, s.
    window_s, step_s : float
        Window length and step actually used (rounded to whole samples), s.
    responses, inputs, regressors : tuple of str
        Channel names of the response, input and regressor sets.
    noise : dict of str to float
        Noise standard deviation of each channel (floored), channel units.
    snr : dict of str to numpy.ndarray
        RMS signal-to-noise ratio per window: sqrt(max(ms/σ² − 1, 0)) with ms the
        mean square excursion from the trim (running median, ``trim_s``), i.e.
        the RMS of the signal above the noise over σ.
    snr_peak : dict of str to numpy.ndarray
        Seed 002's ratio: largest excursion from the trim over σ.
    trim : dict of str to numpy.ndarray
        Trim of each channel at each window (running median, ``trim_s``), channel units.
    response_snr, input_snr : numpy.ndarray
        Largest SNR over the responses / inputs per window.
    max_corr, corr_sum : numpy.ndarray
        Largest |r| and the triangle sum of |r| between the excited regressors.
    corr_rate : numpy.ndarray
        Mean |Δr| of the regressor correlations from the previous window, per s.
    condition_number : numpy.ndarray
        Of the excited regressors' correlation matrix.
    dominant_freq_hz, band_fraction, band_power : numpy.ndarray
        Spectral content of the responses (see :func:`band_content`).
    """

    t_start: np.ndarray
    window_s: float
    step_s: float
    responses: tuple[str, ...]
    inputs: tuple[str, ...]
    regressors: tuple[str, ...]
    noise: dict
    snr: dict
    snr_peak: dict
    trim: dict
    response_snr: np.ndarray
    input_snr: np.ndarray
    max_corr: np.ndarray
    corr_sum: np.ndarray
    corr_rate: np.ndarray
    condition_number: np.ndarray
    dominant_freq_hz: np.ndarray
    band_fraction: np.ndarray
    band_power: np.ndarray

    @property
    def t_end(self) -> np.ndarray:
        """End of each window, s."""
        return self.t_start + self.window_s

    @property
    def n_windows(self) -> int:
        """Number of windows."""
        return int(self.t_start.size)


def window_features(
    signals: Mapping[str, np.ndarray],
    fs: float,
    responses: Sequence[str],
    inputs: Sequence[str],
    regressors: Sequence[str],
    window_s: float,
    step_s: float,
    band_hz: tuple[float, float],
    t0: float = 0.0,
    snr_excited: float = 3.0,
    noise: Mapping[str, float] | None = None,
    trim_s: float = 20.0,
    spectral_stride: int | None = None,
) -> WindowFeatures:
    """All window features of one axis in one pass.

    Parameters
    ----------
    signals : mapping of str to numpy.ndarray
        Uniformly sampled channels (equal lengths), SI units.
    fs : float
        Sample rate, Hz.
    responses : sequence of str
        Response channels (SNR, spectrum): e.g. ``alpha, q`` or ``beta, p, r``.
    inputs : sequence of str
        Control channels (SNR).
    regressors : sequence of str
        Regressors of the axis's default models (correlation, condition number).
    window_s, step_s : float
        Window length and step, s.
    band_hz : (float, float)
        Band of the aircraft's modes, Hz.
    t0 : float
        Time of the first sample, s.
    snr_excited : float
        A regressor counts in the correlation matrix of a window only when its
        SNR there reaches this value (an unmoved control is not "uncorrelated",
        it is absent).
    noise : mapping of str to float, optional
        Noise σ per channel; estimated with :func:`noise_std` when missing.
    trim_s : float
        Span of the running median that gives the trim, s.
    spectral_stride : int, optional
        Spectra are computed every this many windows (default: half a window,
        i.e. 50 % overlap as in Welch's method) and each window takes the
        nearest one's.

    Returns
    -------
    WindowFeatures
    """
    names = list(dict.fromkeys([*responses, *inputs, *regressors]))
    missing = [n for n in names if n not in signals]
    if missing:
        raise KeyError(", ".join(missing))
    n = len(next(iter(signals.values()))) if names else 0
    step_n, m = window_layout(n, fs, window_s, step_s)
    win_n = step_n * m
    X = np.column_stack([np.asarray(signals[c], dtype=np.float64) for c in names]) if names else np.empty((n, 0))
    # centre so that block sums stay small relative to the excursions
    centre = X.mean(axis=0) if n else np.zeros(X.shape[1])
    X = X - centre
    sig = {}
    for i, c in enumerate(names):
        if noise and c in noise and noise[c] > 0:
            sig[c] = float(noise[c])  # the caller's (already floored) estimate
        else:
            col = np.ascontiguousarray(X[:, i])
            sig[c] = noise_floor(col, noise_std(col))
    mean_b, css_b = block_moments(X, step_n)
    mean_w, cov_w = window_moments(mean_b, css_b, step_n, m)
    nw = mean_w.shape[0]
    starts = np.arange(nw) * step_n
    var = np.diagonal(cov_w, axis1=1, axis2=2)
    # block extremes → window extremes over m blocks, for seed 002's peak SNR
    from numpy.lib.stride_tricks import sliding_window_view

    nb = mean_b.shape[0]
    B = X[: nb * step_n].reshape(nb, step_n, len(names))
    # channel-major copy: the block extremes then reduce over contiguous memory
    BT = np.ascontiguousarray(X[: nb * step_n].T).reshape(len(names), nb, step_n)
    bmax = sliding_window_view(BT.max(axis=2).T, m, axis=0).max(axis=2) if nw else np.empty((0, len(names)))
    bmin = sliding_window_view(BT.min(axis=2).T, m, axis=0).min(axis=2) if nw else np.empty((0, len(names)))
    trim = trim_reference(mean_b, B, m, max(m, int(round(trim_s * fs / step_n))))
    snr, snr_peak = {}, {}
    for i, c in enumerate(names):
        s2 = sig[c] ** 2
        # mean square excursion from trim = variance + (window mean − trim)²: a
        # control held deflected through a whole window still counts as moved
        ms = var[:, i] + (mean_w[:, i] - trim[:, i]) ** 2
        snr[c] = np.sqrt(np.maximum(ms / s2 - 1.0, 0.0))
        snr_peak[c] = np.maximum(bmax[:, i] - trim[:, i], trim[:, i] - bmin[:, i]) / sig[c]
    zeros = np.zeros(nw)
    response_snr = np.max([snr[c] for c in responses], axis=0) if responses else zeros
    input_snr = np.max([snr[c] for c in inputs], axis=0) if inputs else zeros
    ridx = [names.index(c) for c in regressors]
    if ridx:
        C = cov_w[:, ridx][:, :, ridx]
        excited = np.column_stack([snr[c] >= snr_excited for c in regressors])
        R = correlation(C, excited)
        max_corr, corr_sum = correlation_summary(R)
        cond = condition_number(R)
        if nw > 1 and len(ridx) > 1:
            iu = np.triu_indices(len(ridx), 1)
            tri = R[:, iu[0], iu[1]]
            dr = np.abs(np.diff(tri, axis=0)).mean(axis=1) / (step_n / fs)
            corr_rate = np.concatenate([[dr[0]], dr])
        else:
            corr_rate = zeros.copy()
    else:
        max_corr = corr_sum = corr_rate = zeros
        cond = np.ones(nw)
    yidx = [names.index(c) for c in responses]
    if yidx and nw:
        # spectra every `stride` windows (half a window: 50 % overlap, as Welch),
        # each window taking the nearest one's: the band content changes slowly
        # and the FFTs are most of the cost of the scan
        stride = max(1, m // 2) if spectral_stride is None else max(1, int(spectral_stride))
        at = np.arange(0, nw, stride)
        freqs, exc = excess_spectrum(X[:, yidx], starts[at], win_n, fs, np.array([sig[c] for c in responses]))
        dom_s, frac_s, tot_s = band_content(freqs, exc, band_hz)
        near = np.minimum(np.rint(np.arange(nw) / stride).astype(int), at.size - 1)
        dom, frac, tot = dom_s[near], frac_s[near], tot_s[near]
    else:
        dom = frac = tot = zeros
    return WindowFeatures(
        t_start=t0 + starts / fs, window_s=win_n / fs, step_s=step_n / fs,
        responses=tuple(responses), inputs=tuple(inputs), regressors=tuple(regressors),
        noise=sig, snr=snr, snr_peak=snr_peak, trim={c: trim[:, i] + centre[i] for i, c in enumerate(names)},
        response_snr=response_snr, input_snr=input_snr,
        max_corr=max_corr, corr_sum=corr_sum, corr_rate=corr_rate, condition_number=cond,
        dominant_freq_hz=dom, band_fraction=frac, band_power=tot,
    )
