"""fdtool's global Fourier (Wiener) smoothing, with glitches at the segment ends taken out.

After Morelli (SIDPAC ``smoo``; Klein & Morelli 2006, §11.2):

1. remove a straight line from end value ``a`` to end value ``b``, so the residual
   starts and ends at zero and its odd periodic extension is continuous (its sine
   coefficients fall off like k⁻³ instead of k⁻¹);
2. expand the residual in a sine series (orthonormal DST-I);
3. estimate the noise variance from the high-frequency part of that spectrum, where
   the signal has died out (orthonormal coefficients of white noise each have the
   sample variance; the median is robust to the odd signal line there);
4. apply the Wiener filter ``G_k = max(0, 1 − σ²/P̄_k)`` (``P̄_k`` the coefficient power
   averaged over ~1 % of the band), cut off where ``P̄_k`` first sinks to twice the floor;
5. transform back and add the line.  The derivative is the cosine series of the
   same coefficients plus the line's slope (:func:`sine_series_derivative`).

**Segment ends.**  The line goes through the first and the last sample, so the
smoothed signal passes through them.  That is right for noisy samples (their
noise is that of any other sample, and the edge errors measured on simulated
flights equal the mid-segment ones: ``benchmarks/differentiation.py``), but not for
a glitch: at the ATTAS ``fAttasAil1`` start three bad samples of q (0.82, −0.36,
0.46 °/s before a steady 0.17 °/s) gave q̇ = −0.83 rad/s² against 0.02 logged.
With ``ends="robust"`` (default) a run of up to five samples at an end is a glitch
when leaving it out lowers the segment's noise floor (step 3) by more than a
factor of three: white noise is the same everywhere, a glitch is broadband energy
that the rest of the segment does not have.  Glitch samples are replaced by the
smoothed signal of the rest of the segment, extended by its slope, and the whole
segment is then smoothed as usual.  Clean segments are untouched (no run was cut
on the simulated flights of ``benchmarks/differentiation.py``), so their results
are those of ``ends="raw"``, which never looks.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["fourier_smoothing", "fourier_smoothing_columns", "sine_series_derivative", "end_glitches",
           "END_RULES"]

#: end treatments of the Fourier smoothing
END_RULES = ("robust", "raw")

#: shortest segment whose ends are searched for glitches
MIN_ROBUST_SAMPLES = 16
#: longest run of glitch samples looked for at a segment end
MAX_GLITCH = 5
#: how much leaving the glitches out must lower the noise floor (variance ratio)
GLITCH_RATIO = 3.0
#: floors within this factor count as equal (the clean samples cut with a glitch move it a little;
#: 1.3 left the smallest sample of 50-σ glitch runs in on simulated flights, 1.1 cuts a clean sample
#: more at the ATTAS Ail1 end)
_TRIM_TOL = 1.1


def _wiener_gains(B: np.ndarray, freqs: np.ndarray, noise_fraction: float,
                  cutoff_hz: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wiener gains ``G`` (M, p), noise variances (p,) and cut-offs, Hz (p,), of sine coefficients ``B`` (M, p)."""
    M, p = B.shape
    hi = freqs >= (1.0 - noise_fraction) * freqs[-1]
    # Local average of the coefficient power over ~1 % of the band (≥ 5 coefficients).
    w = max(5, int(0.01 * M) | 1)
    box = np.ones(w) / w
    G = np.zeros_like(B)
    noise_var = np.zeros(p)
    cut = np.zeros(p)
    for j in range(p):
        power = B[:, j] ** 2
        # Median / median of χ²₁ (0.4549) is robust to the odd signal line in the band.
        nv = float(np.median(power[hi]) / 0.454936) if np.any(hi) else 0.0
        avg = np.convolve(power, box, mode="same")
        if cutoff_hz is None:
            # The cut-off is where the averaged spectrum first sinks to the floor.
            first_low = np.flatnonzero(~(avg > 2.0 * nv))
            kc = int(first_low[0]) if first_low.size else M
            cut[j] = float(freqs[kc - 1]) if kc > 0 else 0.0
        else:
            cut[j] = float(cutoff_hz)
            kc = int(np.searchsorted(freqs, cut[j], side="right"))
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.where(avg > 0, np.clip(1.0 - nv / avg, 0.0, 1.0), 0.0)
        g[kc:] = 0.0
        G[:, j] = g
        noise_var[j] = nv
    return G, noise_var, cut


def _noise_floor(X: np.ndarray, noise_fraction: float) -> np.ndarray:
    """Noise variance per column of ``X`` (n, p) as the Wiener filter estimates it (raw end line), ``[x]²``."""
    from scipy.fft import dst

    n = X.shape[0]
    line = X[0] + (X[-1] - X[0]) * (np.arange(n) / (n - 1))[:, None]
    B = dst((X - line)[1:-1], type=1, norm="ortho", axis=0)
    k = np.arange(1, n - 1)
    hi = k >= (1.0 - noise_fraction) * k[-1]
    return np.median(B[hi] ** 2, axis=0) / 0.454936


def end_glitches(X: np.ndarray, dt: float, noise_fraction: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Number of glitch samples at the start and at the end of each column of ``X`` (n, p).

    A run of up to :data:`MAX_GLITCH` samples at an end is a glitch when leaving it out
    lowers the noise floor of the segment (:func:`_noise_floor`) by more than
    :data:`GLITCH_RATIO`: a glitch is broadband energy, and through the end line a
    jump, that the rest of the segment does not have.  The start is tried with the
    longest run cut from the end and the other way round, then the shortest runs whose
    floor is within 10 % of the lowest are kept, and a side is dropped when cutting it
    does not matter.  Segments shorter than 16 samples have none.

    Parameters
    ----------
    X : numpy.ndarray, shape (n, p)
        Signals of one segment, any unit.
    dt : float
        Sample interval, s (the test is on samples; kept for the kernels' common signature).
    noise_fraction : float
        Upper fraction of the spectrum whose median power is the noise floor.

    Returns
    -------
    g, h : numpy.ndarray of int, shape (p,)
        Glitch samples at the start and at the end.
    """
    n, p = X.shape
    g, h = np.zeros(p, dtype=int), np.zeros(p, dtype=int)
    if n < MIN_ROBUST_SAMPLES:
        return g, h
    K = min(MAX_GLITCH, n // 8)
    floor0 = _noise_floor(X, noise_fraction)
    # Screen first: a glitch shows when both ends are cut by K (the longest run), allowing
    # for the clean samples cut with it.  Most segments stop here.
    suspect = _noise_floor(X[K:n - K], noise_fraction) * GLITCH_RATIO < _TRIM_TOL * floor0
    if not np.any(suspect):
        return g, h
    fg = np.array([_noise_floor(X[i:n - K], noise_fraction) for i in range(K + 1)])  # (K+1, p)
    g = np.argmax(fg <= _TRIM_TOL * fg.min(0), axis=0)
    for gi in np.unique(g):
        cols = np.flatnonzero(g == gi)
        fh = np.array([_noise_floor(X[gi:n - j, cols], noise_fraction) for j in range(K + 1)])
        h[cols] = np.argmax(fh <= _TRIM_TOL * fh.min(0), axis=0)
    for j in range(p):
        if not suspect[j] or not (g[j] or h[j]):
            g[j] = h[j] = 0
            continue
        both = _noise_floor(X[g[j]:n - h[j], j:j + 1], noise_fraction)[0]
        if both * GLITCH_RATIO >= floor0[j]:
            g[j] = h[j] = 0
            continue
        # keep only the sides whose cut matters
        keep_g = g[j] and _noise_floor(X[:n - h[j], j:j + 1], noise_fraction)[0] > _TRIM_TOL * both
        keep_h = h[j] and _noise_floor(X[g[j]:, j:j + 1], noise_fraction)[0] > _TRIM_TOL * both
        g[j], h[j] = (g[j] if keep_g else 0), (h[j] if keep_h else 0)
    return g, h


def _replace_end_glitches(X: np.ndarray, dt: float, noise_fraction: float, cutoff_hz: float | None,
                          g: np.ndarray, h: np.ndarray) -> np.ndarray:
    """``X`` with its end glitches replaced by the smoothed signal of the rest, extended by its slope."""
    Y = X.copy()
    n = X.shape[0]
    for j in np.flatnonzero((g > 0) | (h > 0)):
        gj, hj = int(g[j]), int(h[j])
        xs, infos = fourier_smoothing_columns(X[gj:n - hj, j:j + 1], dt, noise_fraction, cutoff_hz, ends="raw")
        xd = sine_series_derivative(infos[0]["coef"][:, None], np.array([infos[0]["slope"]]), dt)[:, 0]
        if gj:
            Y[:gj, j] = xs[0, 0] + xd[0] * (np.arange(gj) - gj) * dt
        if hj:
            Y[n - hj:, j] = xs[-1, 0] + xd[-1] * np.arange(1, hj + 1) * dt
    return Y


def fourier_smoothing_columns(X: np.ndarray, dt: float, noise_fraction: float = 0.5,
                              cutoff_hz: float | None = None,
                              ends: str = "robust") -> tuple[np.ndarray, list[dict[str, Any]]]:
    """Global Fourier smoothing of each column of ``X`` (N, p), the transforms done for all columns at once.

    Each column gets its own noise estimate, cut-off, filter and end values, exactly
    as if smoothed alone; only the sine transforms are shared calls (most of the cost
    on short maneuvers is the call, not the arithmetic).

    Parameters
    ----------
    X : numpy.ndarray, shape (N, p)
        Signals of one segment, uniformly sampled, any unit ``[x]``.
    dt : float
        Sample interval, s.
    noise_fraction : float
        The upper fraction of the spectrum (by frequency) taken as noise only, for the
        noise-variance estimate (0.5: above half the Nyquist frequency).
    cutoff_hz : float, optional
        Impose the cut-off instead of choosing it from the data, Hz.
    ends : {"robust", "raw"}
        ``robust`` (default): glitch runs at the segment ends are replaced first (module
        notes); ``raw``: the samples as they are.

    Returns
    -------
    x_smooth : numpy.ndarray, shape (N, p)
        Smoothed signals, ``[x]``.
    infos : list of dict
        Per column: ``noise_std`` (per-sample σ, ``[x]``), ``cutoff_hz``, ``gain`` (the
        filter), ``coef`` (filtered sine coefficients), ``freqs_hz``, ``slope`` (of the
        end line, ``[x]/s``), ``end_values`` (``a, b``), ``replaced`` (indices of end
        samples replaced as glitches), ``n``.
    """
    from scipy.fft import dst, idst

    X = np.asarray(X, dtype=np.float64)
    n, p = X.shape
    k = np.arange(1, n - 1)
    freqs = k / (2.0 * (n - 1) * dt)  # sin(π k i/(N−1)) has frequency k/(2 (N−1) dt)
    Y = X
    replaced = [np.zeros(0, dtype=int)] * p
    if ends == "robust":
        g, h = end_glitches(X, dt, noise_fraction)
        if np.any(g) or np.any(h):
            Y = _replace_end_glitches(X, dt, noise_fraction, cutoff_hz, g, h)
            replaced = [np.r_[np.arange(g[j]), np.arange(n - h[j], n)].astype(int) for j in range(p)]
    a, b = Y[0], Y[-1]
    slope_per_sample = (b - a) / (n - 1)
    line = a + slope_per_sample * np.arange(n)[:, None]
    B = dst((Y - line)[1:-1], type=1, norm="ortho", axis=0)
    G, noise_var, cut = _wiener_gains(B, freqs, noise_fraction, cutoff_hz)
    coef = B * G
    xs = line.copy()
    xs[1:-1] += idst(coef, type=1, norm="ortho", axis=0)
    xs[0], xs[-1] = a, b  # the line's end, exactly (a + slope (n − 1) may differ from b in the last bit)
    slope = slope_per_sample / dt
    infos = [{"method": "fourier", "noise_std": float(np.sqrt(noise_var[j])), "cutoff_hz": float(cut[j]),
              "gain": G[:, j], "coef": coef[:, j], "freqs_hz": freqs, "slope": float(slope[j]),
              "end_values": (float(a[j]), float(b[j])), "replaced": replaced[j], "ends": ends, "n": n}
             for j in range(p)]
    return xs, infos


def fourier_smoothing(x: np.ndarray, dt: float, noise_fraction: float = 0.5,
                      cutoff_hz: float | None = None, ends: str = "robust") -> tuple[np.ndarray, dict[str, Any]]:
    """Global Fourier (Wiener) smoothing of one signal; see the module notes.

    Parameters
    ----------
    x : numpy.ndarray, shape (N,)
        Signal, uniformly sampled, any unit ``[x]``.
    dt : float
        Sample interval, s.
    noise_fraction, cutoff_hz, ends
        As in :func:`fourier_smoothing_columns`.

    Returns
    -------
    x_smooth : numpy.ndarray, shape (N,)
        Smoothed signal, ``[x]``.
    info : dict
        As one entry of :func:`fourier_smoothing_columns`.
    """
    xs, infos = fourier_smoothing_columns(np.asarray(x, dtype=np.float64)[:, None], dt, noise_fraction,
                                          cutoff_hz, ends)
    return xs[:, 0], infos[0]


def sine_series_derivative(coef: np.ndarray, slope: np.ndarray, dt: float) -> np.ndarray:
    """Time derivative of ``line + Σ_k coef_k φ_k`` at the samples (φ_k the orthonormal DST-I basis).

    Parameters
    ----------
    coef : numpy.ndarray, shape (N − 2, p)
        Sine coefficients (orthonormal DST-I of the interior samples), ``[x]``.
    slope : numpy.ndarray, shape (p,)
        Slope of the line, ``[x]/s``.
    dt : float
        Sample interval, s.

    Returns
    -------
    numpy.ndarray, shape (N, p)
        ``[x]/s``.

    Notes
    -----
    ``r_i = √(2/(N−1)) Σ b_k sin(πki/(N−1))`` (orthonormal DST-I), so
    ``r'(t_i) = √(2/(N−1)) Σ b_k ω_k cos(πki/(N−1))`` with ``ω_k = πk/((N−1) dt)``:
    a DCT-I of ``b_k ω_k`` (zero at k = 0 and N − 1), halved.
    """
    from scipy.fft import dct

    n = coef.shape[0] + 2
    k = np.arange(1, n - 1)
    v = np.zeros((n, coef.shape[1]))
    v[1:-1] = coef * (np.pi * k / ((n - 1) * dt))[:, None]
    return np.sqrt(2.0 / (n - 1)) * 0.5 * dct(v, type=1, axis=0) + np.asarray(slope)[None, :]
