"""SIDPAC's optimal Fourier smoothing (Morelli's ``smoo``; Klein & Morelli 2006, §11.2).

The method as SIDPAC runs it, for reproducing analyses made with it:

1. **End points.**  Each end value is re-estimated without using the end sample
   itself: the three samples next to it are low-pass filtered one-sidedly (a
   zero-phase FIR low-pass of cut-off ``endpoint_cutoff_hz``, default 1 Hz, with a
   raised-cosine transition of width π/(M dt) Hz and M = round(N/2 − 0.1) taps to
   one side, its weights normalised to unit DC gain and doubled off-centre because
   only one side is used), a least-squares line through the three filtered values is
   extrapolated one sample to the end, and only the end sample is replaced.
2. **Detrending.**  The straight line through the two new end values is removed and
   the residual, reflected about the origin to an odd function, is expanded in a
   sine series (coefficients fall off like k⁻³ for a smooth signal).
3. **Wiener filter from the spectrum's shape.**  The signal's coefficient magnitudes
   are modelled as ``c/k³``, the noise's as a constant: walking up the spectrum, the
   local maxima of |b_k| that exceed every later maximum found so far form a falling
   envelope (at most 15 points); when two successive envelope steps each add no more
   than 10 % of the area under it, the envelope has reached the noise floor.  ``c``
   is the least-squares fit of ``c/k³`` to the four envelope points around that
   place, the noise amplitude the RMS of the local maxima of |b_k| over the next
   N/10 coefficients beyond the envelope's last point.  The filter is
   ``W_k = S_k²/(S_k² + N²)`` with ``S_k = c/k³``; the cut-off is where W falls
   through ½, ``k_c = (c/N)^{1/3}``; coefficients with W < 10⁻⁴ are dropped.
4. **Reconstruction**: the filtered sine series plus the line; its derivative is
   the cosine series plus the line's slope (SIDPAC ``compzsd``).

Where SIDPAC's peak search would run off the end of the spectrum (short or
nearly noise-free records, where it stops with an index error) the envelope found
so far is used, and with no local maximum beyond it the noise amplitude is the RMS
of the coefficients beyond the envelope.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["sidpac_smoothing_columns", "sidpac_endpoints", "sidpac_wiener_filter"]

#: SIDPAC constants: envelope points, area fraction, successive small steps, W threshold
_MAX_PEAKS = 15
_AREA_LIMIT = 0.10
_SMALL_STEPS = 2
_W_MIN = 1e-4


def _endpoint_lowpass(n: int, dt: float, f_hz: float) -> tuple[float, np.ndarray]:
    """Centre weight and one-sided weights h_1..h_M of SIDPAC's endpoint low-pass (unit DC gain)."""
    m = int(round(n / 2.0 - 0.1))
    ft = f_hz + np.pi / (m * dt)  # end of the raised-cosine transition, Hz
    w, wt = 2 * np.pi * f_hz, 2 * np.pi * ft
    dw = wt - w
    t = np.arange(1, m + 1) * dt
    # (sin ω_t t + sin ω t)/(2π t) · π²/(π² − (Δω t)²): the raised-cosine low-pass response;
    # written with the product form so that Δω t = π (a removable 0/0) stays finite.
    x = dw * t
    taper = np.where(np.abs(np.abs(x) - np.pi) < 1e-9, np.pi / 4.0,
                     np.cos(x / 2.0) * np.pi ** 2 / np.where(np.abs(np.abs(x) - np.pi) < 1e-9, 1.0,
                                                              np.pi ** 2 - x * x))
    h = np.sin((w + wt) * t / 2.0) / (np.pi * t) * taper * dt
    h0 = (f_hz + ft) * dt
    norm = h0 + 2.0 * h.sum()
    return h0 / norm, h / norm


def sidpac_endpoints(X: np.ndarray, dt: float, endpoint_cutoff_hz: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """SIDPAC's end values (``xsmep``): the first and last sample estimated from their neighbours.

    Parameters
    ----------
    X : numpy.ndarray, shape (N, p)
        Signals of one segment, ``[x]``; N ≥ 8.
    dt : float
        Sample interval, s.
    endpoint_cutoff_hz : float
        Cut-off of the low-pass applied to the samples next to the ends, Hz.

    Returns
    -------
    first, last : numpy.ndarray, shape (p,)
        Estimated values at the first and the last sample, ``[x]``.
    """
    n = X.shape[0]
    h0, h = _endpoint_lowpass(n, dt, endpoint_cutoff_hz)
    m = h.size
    out = []
    for Z in (X, X[::-1]):
        # one-sided filtering of samples 1..3 (0-based) from this end, away from the end
        sm = np.array([h0 * Z[i] + 2.0 * (h[:, None] * Z[i + 1:i + 1 + m]).sum(0) for i in (1, 2, 3)])
        # least-squares line through (i, sm_i), i = 1..3, evaluated at i = 0
        # (the fit of value = c0 + c1 i at i = 1, 2, 3 gives c0 = (4 s1 + s2 − 2 s3)/3)
        out.append((4.0 * sm[0] + sm[1] - 2.0 * sm[2]) / 3.0)
    return out[0], out[1]


def sidpac_wiener_filter(b: np.ndarray) -> tuple[np.ndarray, float, float]:
    """SIDPAC's Wiener filter (``wnfilt``) of one column of sine coefficients ``b`` (k = 1..M).

    Returns
    -------
    W : numpy.ndarray, shape (M,)
        Filter weights.
    signal_c : float
        ``c`` of the signal model ``c/k³`` (the unit of ``b``).
    noise_amp : float
        Constant noise amplitude of the coefficients.
    """
    ab = np.abs(b)
    M = ab.size
    env_k, env_a = [1], [float(ab[0])]  # envelope: wave number (1-based) and magnitude
    n_max, settle = _MAX_PEAKS, 0
    for i in range(2, M):  # 1-based wave number of a candidate maximum; needs ab[i] (k = i + 1)
        a_i = ab[i - 1]
        if not (a_i >= ab[i - 2] and ab[i] < a_i):
            continue
        pos = next((q for q, v in enumerate(env_a) if v <= a_i), len(env_a))
        if pos >= n_max:
            continue
        del env_k[pos:], env_a[pos:]
        env_k.append(i)
        env_a.append(float(a_i))
        if len(env_k) > 1 and settle == 0:
            steps = np.diff(env_k) * (np.array(env_a[1:]) + np.array(env_a[:-1])) / 2.0
            frac = steps / steps.sum() if steps.sum() > 0 else np.ones_like(steps)
            run = 0
            for q, fq in enumerate(frac, start=2):  # envelope position q (1-based) of the step into it
                run = run + 1 if fq <= _AREA_LIMIT else 0
                if run >= _SMALL_STEPS:
                    settle, n_max = q, q + 1
                    break
        if len(env_k) >= n_max:
            break
    del env_k[n_max:], env_a[n_max:]  # a settled envelope ends one point past the settling step
    if settle == 0:
        settle = max(len(env_k) - 1, 1)
    # c/k³ through the four envelope points settle−2 .. settle+1 (1-based), as available
    lo, hi = max(settle - 3, 0), min(settle + 1, len(env_k))
    kk = np.array(env_k[lo:hi], dtype=float)
    aa = np.array(env_a[lo:hi])
    xc = kk ** -3.0
    c = float(xc @ aa / (xc @ xc))
    # noise: RMS of the local maxima of |b| over the N/10 coefficients past the envelope
    start = env_k[-1]  # 1-based wave number of the last envelope point
    span = int(round((M + 2) / 10.0))
    idx = [i for i in range(start + 1, min(start + span, M - 1) + 1)
           if ab[i - 1] - ab[i - 2] > 0 and ab[i] - ab[i - 1] < 0]
    tail = b[start:] if start < M else b[-1:]
    noise = float(np.sqrt(np.mean(b[np.array(idx) - 1] ** 2))) if idx else float(np.sqrt(np.mean(tail ** 2)))
    k = np.arange(1, M + 1, dtype=float)
    S = c / k ** 3
    with np.errstate(invalid="ignore"):
        W = np.where(S * S + noise * noise > 0, S * S / (S * S + noise * noise), 1.0)
    return W, c, noise


def sidpac_smoothing_columns(X: np.ndarray, dt: float,
                             endpoint_cutoff_hz: float = 1.0) -> tuple[np.ndarray, list[dict[str, Any]]]:
    """SIDPAC optimal Fourier smoothing of each column of ``X`` (N, p); see the module notes.

    Parameters
    ----------
    X : numpy.ndarray, shape (N, p)
        Signals of one segment, uniformly sampled, any unit ``[x]``; N ≥ 8.
    dt : float
        Sample interval, s.
    endpoint_cutoff_hz : float
        Low-pass cut-off for the end-value estimate, Hz (SIDPAC's ``fcep``, default 1).

    Returns
    -------
    x_smooth : numpy.ndarray, shape (N, p)
        Smoothed signals, ``[x]``.
    infos : list of dict
        Per column: ``noise_std`` (RMS of x − x_smooth, ``[x]``), ``cutoff_hz`` (where W
        falls through ½), ``gain`` (W), ``coef`` (filtered sine coefficients, orthonormal
        DST-I), ``slope`` (of the end line, ``[x]/s``), ``end_values``, ``n``.
    """
    from scipy.fft import dst, idst

    X = np.asarray(X, dtype=np.float64)
    n, p = X.shape
    a, b_end = sidpac_endpoints(X, dt, endpoint_cutoff_hz)
    tt = np.arange(n) / (n - 1)
    line = a * (1.0 - tt)[:, None] + b_end * tt[:, None]
    B = dst((X - line)[1:-1], type=1, norm="ortho", axis=0)
    freqs = np.arange(1, n - 1) / (2.0 * (n - 1) * dt)
    coef = np.empty_like(B)
    infos = []
    for j in range(p):
        W, c, noise = sidpac_wiener_filter(B[:, j])
        W = np.where(W >= _W_MIN, W, 0.0)
        coef[:, j] = W * B[:, j]
        above = np.flatnonzero(W >= 0.5)
        cutoff = float(freqs[above[-1]]) if above.size else 0.0
        infos.append({"method": "sidpac", "cutoff_hz": cutoff, "gain": W, "coef": coef[:, j],
                      "freqs_hz": freqs, "slope": float((b_end[j] - a[j]) / ((n - 1) * dt)),
                      "end_values": (float(a[j]), float(b_end[j])), "signal_c": c, "noise_amplitude": noise,
                      "n": n})
    xs = line.copy()
    xs[1:-1] += idst(coef, type=1, norm="ortho", axis=0)
    for j in range(p):
        infos[j]["noise_std"] = float(np.sqrt(np.mean((X[:, j] - xs[:, j]) ** 2)))
    return xs, infos
