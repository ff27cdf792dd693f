"""Frequency responses from flight data: spectra, coherence, multi-input conditioning, random errors.

From inputs x (controls) and outputs y of a maneuver, sampled at ``dt``:

1. **Windowed spectra** (Welch): the record is cut into segments of ``window_s``
   seconds overlapping by ``overlap``; each is detrended (mean removed) and tapered
   by a Hann window, and its finite Fourier transform is evaluated *at the chosen
   frequencies* (chirp-z transform for even spacing, the direct sum otherwise:
   :func:`fdtool.dsp.fourier.fourier_transform`, no end correction since the taper
   ends at zero).  Averaged over segments: the one-sided auto- and cross-spectral
   densities G_xx (n_u × n_u), G_yy, G_xy (units²/Hz).
2. **Composite windows** (CIFER, Tischler & Remple 2012 §7.8): several window
   lengths are computed; a long window resolves low frequencies, a short one gives
   more averages (less random error) at high frequencies.  At each frequency the
   windows that hold at least two of its periods are combined, their spectra
   weighted by the inverse variance (1/ε²) of the response each gives there.  The
   windows share the data, so their errors are strongly correlated: the composite's
   random error is the same weighted mean of the windows' errors (exact for fully
   correlated errors), never smaller than the best window's.
3. **Frequency response and coherence**: H = G_xx⁻¹ G_xy (every output against all
   inputs together: the conditioned responses of Bendat & Piersol 2010 ch. 7, the
   ordinary ones with one input); the multiple coherence γ²_{y:x} = G_yxG_xx⁻¹G_xy/G_yy
   (the ordinary coherence for one input) and the partial coherence of each input with
   the others removed (conditioned spectra).
4. **Random errors** (Bendat & Piersol 2010 eqs. 9.52, 9.90): normalised random
   error of |H| and standard deviation of its phase (rad)

       ε ≈ sqrt((1 − γ²_{y:x}) / (2 γ²_{iy·r} (n_d − n_u + 1)))

   and of the coherence, ε[γ²] ≈ √2 (1 − γ²)/(|γ| √n_d), with n_d the effective
   number of averages: Welch's correction for overlapping tapered segments,
   n_d = K / (1 + 2 Σ_j (1 − j/K) ρ²(j)), ρ(j) the window's overlap correlation.
   The coherences in these formulas are corrected for their bias (1 − γ²)²/n_d, and
   :meth:`FrequencyResponse.bounds` uses Student t quantiles with 2 (n_d − n_u + 1)
   degrees of freedom: with the few averages of a long window the normal quantile and
   the raw coherence make the intervals too narrow (measured: 80 % instead of 95 %).
   The random errors do not include the bias error of a window too short for a lightly
   damped mode (leakage); long windows are what resolve such modes.

Units: frequencies Hz; H in output units per input unit (rad/s per rad...); phase
in degrees for display (:attr:`FrequencyResponse.phase_deg`, unwrapped).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..errors import ConfigError, EstimationError
from .fourier import fourier_transform

#: default window lengths as fractions of the record (CIFER's five-window practice)
DEFAULT_WINDOW_FRACTIONS = (0.5, 0.35, 0.25, 0.18, 0.125)


@dataclass(frozen=True)
class FrequencyResponse:
    """Frequency responses of outputs to inputs, with coherence and random errors.

    Attributes
    ----------
    frequency_hz : numpy.ndarray
        (M,), Hz.
    H : numpy.ndarray
        (M, n_y, n_u) complex, output units per input unit.
    coherence : numpy.ndarray
        (M, n_y) multiple coherence of each output with all inputs (ordinary coherence for one input).
    partial_coherence : numpy.ndarray
        (M, n_y, n_u) coherence of each input with the output, the other inputs removed.
    Gxx : numpy.ndarray
        (M, n_u, n_u) input spectral density matrix, [u]²/Hz.
    Gyy : numpy.ndarray
        (M, n_y) output autospectral densities, [y]²/Hz.
    Gxy : numpy.ndarray
        (M, n_u, n_y) cross-spectral densities, [u][y]/Hz.
    n_averages : numpy.ndarray
        (M,) effective number of averages behind each frequency.
    magnitude_error : numpy.ndarray
        (M, n_y, n_u) normalised random error of |H| (1σ, fraction).
    phase_error : numpy.ndarray
        (M, n_y, n_u) random error of the phase (1σ, rad).
    coherence_error : numpy.ndarray
        (M, n_y) random error of the coherence (1σ).
    window_s : tuple of float
        Window lengths used, s.
    inputs, outputs : tuple of str
    window_used : numpy.ndarray
        (M,) the windows' lengths behind each frequency, weighted as the spectra are, s.
    """

    frequency_hz: np.ndarray
    H: np.ndarray
    coherence: np.ndarray
    partial_coherence: np.ndarray
    Gxx: np.ndarray
    Gyy: np.ndarray
    Gxy: np.ndarray
    n_averages: np.ndarray
    magnitude_error: np.ndarray
    phase_error: np.ndarray
    coherence_error: np.ndarray
    window_s: tuple[float, ...]
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    window_used: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def dof(self) -> np.ndarray:
        """(M,) degrees of freedom of the random errors, 2 (n_d − n_u + 1) (the Student t intervals use them)."""
        nu = self.H.shape[2]
        return np.maximum(2.0 * (self.n_averages - nu + 1.0), 1.0)

    def bounds(self, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
        """Half-widths of the ``confidence`` intervals of |H| (fraction of |H|) and of the phase (rad).

        ``t·ε`` with the Student t quantile of :attr:`dof` degrees of freedom: the error of a
        component of Ĥ from n_d averages is t-distributed with 2 (n_d − n_u + 1) degrees of freedom,
        which matters for the long windows' few averages.
        """
        from scipy import special

        q = special.stdtrit(self.dof, 0.5 * (1.0 + confidence))[:, None, None]
        return q * self.magnitude_error, q * self.phase_error

    @property
    def magnitude_db(self) -> np.ndarray:
        """20 log₁₀|H|, dB."""
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(np.abs(self.H))

    @property
    def phase_deg(self) -> np.ndarray:
        """Phase of H, deg, unwrapped along frequency."""
        return np.degrees(np.unwrap(np.angle(self.H), axis=0))

    def index(self, output: str, input: str) -> tuple[int, int]:  # noqa: A002
        """(output index, input index) of a pair."""
        try:
            return self.outputs.index(output), self.inputs.index(input)
        except ValueError:
            raise EstimationError(f"frequency response: no pair {output}/{input} (outputs "
                                  f"{', '.join(self.outputs)}; inputs {', '.join(self.inputs)})") from None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (complex H as magnitude and phase)."""
        return {"frequency_hz": self.frequency_hz.tolist(), "inputs": list(self.inputs), "outputs": list(self.outputs),
                "magnitude": np.abs(self.H).tolist(), "phase_deg": self.phase_deg.tolist(),
                "coherence": self.coherence.tolist(), "partial_coherence": self.partial_coherence.tolist(),
                "n_averages": self.n_averages.tolist(), "magnitude_error": self.magnitude_error.tolist(),
                "phase_error_rad": self.phase_error.tolist(), "window_s": list(self.window_s)}


def effective_averages(window: np.ndarray, shift: int, k: int) -> float:
    """Welch's effective number of independent averages of ``k`` segments of ``window`` shifted by ``shift`` samples."""
    w = np.asarray(window, dtype=float)
    L = w.size
    s2 = float(np.sum(w * w))
    denom = 1.0
    for j in range(1, k):
        lag = j * shift
        if lag >= L:
            break
        rho = float(np.sum(w[:L - lag] * w[lag:])) / s2
        denom += 2.0 * (1.0 - j / k) * rho * rho
    return k / denom


def _segment_spectra(x: np.ndarray, y: np.ndarray, dt: float, freqs: np.ndarray, L: int,
                     overlap: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Averaged one-sided spectra of one window length: Gxx (M,nu,nu), Gyy (M,ny), Gxy (M,nu,ny), n_d."""
    n = x.shape[0]
    shift = max(1, int(round(L * (1.0 - overlap))))
    starts = list(range(0, n - L + 1, shift))
    if not starts:
        raise EstimationError(f"frequency response: window of {L} samples is longer than the record ({n})")
    w = np.hanning(L + 2)[1:-1]  # no zero end samples: every sample carries weight
    nu, ny = x.shape[1], y.shape[1]
    cols = []
    for s0 in starts:
        seg = np.column_stack([x[s0:s0 + L], y[s0:s0 + L]])
        seg = seg - seg.mean(axis=0)
        cols.append(seg * w[:, None])
    block = np.concatenate(cols, axis=1)  # (L, K (nu + ny))
    F = fourier_transform(block, dt, freqs, method="chirpz", end_correction="none") / dt  # Σ w x e^{−jωt}
    F = F.reshape(freqs.size, len(starts), nu + ny)
    X, Y = F[:, :, :nu], F[:, :, nu:]
    scale = 2.0 * dt / float(np.sum(w * w))  # one-sided density, units²/Hz
    Gxx = scale * np.einsum("mki,mkj->mij", X.conj(), X) / len(starts)
    Gxy = scale * np.einsum("mki,mkj->mij", X.conj(), Y) / len(starts)
    Gyy = scale * np.einsum("mkj,mkj->mj", Y.conj(), Y).real / len(starts)
    return Gxx, Gyy, Gxy, effective_averages(w, shift, len(starts))


def _responses(Gxx: np.ndarray, Gyy: np.ndarray, Gxy: np.ndarray, nd: np.ndarray) -> tuple[np.ndarray, ...]:
    """H, multiple and partial coherence, the random error of |H| (= that of the phase, rad) and of the coherence."""
    M, nu, ny = Gxy.shape
    H = np.full((M, ny, nu), np.nan + 0j)
    coh = np.zeros((M, ny))
    pcoh = np.zeros((M, ny, nu))
    for m in range(M):
        G = Gxx[m]
        try:
            Hm = np.linalg.solve(G, Gxy[m])  # (nu, ny)
        except np.linalg.LinAlgError:
            continue
        H[m] = Hm.T
        for j in range(ny):
            gyy = Gyy[m, j]
            coh[m, j] = float(np.real(np.conj(Gxy[m, :, j]) @ Hm[:, j]) / gyy) if gyy > 0 else 0.0
            for i in range(nu):
                r = [k for k in range(nu) if k != i]
                if r:
                    Grr = G[np.ix_(r, r)]
                    try:
                        Ki = np.linalg.solve(Grr, G[r, i])
                        Ky = np.linalg.solve(Grr, Gxy[m, r, j])
                    except np.linalg.LinAlgError:
                        continue
                    gii = np.real(G[i, i] - G[i, r] @ Ki)
                    giy = Gxy[m, i, j] - G[i, r] @ Ky
                    gyy_r = np.real(gyy - np.conj(Gxy[m, r, j]) @ Ky)
                else:
                    gii, giy, gyy_r = np.real(G[i, i]), Gxy[m, i, j], gyy
                pcoh[m, j, i] = float(abs(giy) ** 2 / (gii * gyy_r)) if gii > 0 and gyy_r > 0 else 0.0
    coh = np.clip(coh, 0.0, 1.0)
    pcoh = np.clip(pcoh, 0.0, 1.0)
    dof = np.maximum(nd - nu + 1.0, 1.0)
    # The errors use the coherences corrected for their bias, E[γ̂²] − γ² ≈ (1 − γ²)²/n_d
    # (Bendat & Piersol eq. 9.73): with few averages the raw estimate is too high and the
    # error it gives too small.
    cb = _debiased(coh, nd[:, None])
    pb = _debiased(pcoh, nd[:, None, None])
    with np.errstate(divide="ignore", invalid="ignore"):
        eps = np.sqrt((1.0 - cb)[:, :, None] / (2.0 * pb * dof[:, None, None]))
        ecoh = np.sqrt(2.0) * (1.0 - cb) / (np.sqrt(cb) * np.sqrt(nd)[:, None])
    eps = np.where(np.isfinite(eps), eps, np.inf)
    ecoh = np.where(np.isfinite(ecoh), ecoh, np.inf)
    return H, coh, pcoh, eps, ecoh


def _debiased(c: np.ndarray, nd: Any) -> np.ndarray:
    """Coherence with its first-order bias (1 − γ²)²/n_d removed (solved for γ², kept in [0, 1])."""
    n = np.maximum(np.asarray(nd, dtype=float), 1.0)
    # γ̂² = γ² + (1 − γ²)²/n  →  with s = 1 − γ²: s²/n − s + (1 − γ̂²) = 0, the root near 1 − γ̂²
    with np.errstate(invalid="ignore"):
        disc = np.clip(1.0 - 4.0 * (1.0 - c) / n, 0.0, None)
        s = (1.0 - np.sqrt(disc)) * n / 2.0
    return np.clip(1.0 - s, 0.0, 1.0)


def default_frequencies(duration_s: float, dt: float, n: int = 200, f_max_hz: float | None = None,
                        window_s: Sequence[float] | None = None) -> np.ndarray:
    """Log-spaced frequencies (Hz) from two periods of the longest window to ``f_max_hz``.

    ``f_max_hz`` defaults to 40 % of the sample rate (80 % of the Nyquist frequency).
    """
    longest = max(window_s) if window_s else DEFAULT_WINDOW_FRACTIONS[0] * duration_s
    f0 = 2.0 / longest
    f1 = f_max_hz if f_max_hz is not None else 0.4 / dt
    if not f1 > f0:
        raise EstimationError(f"frequency response: the record ({duration_s:.3g} s) is too short for "
                              f"frequencies up to {f1:.3g} Hz")
    return np.geomspace(f0, f1, n)


def frequency_response(
    inputs: Any,
    outputs: Any,
    dt: float,
    frequencies_hz: Sequence[float] | None = None,
    window_s: Sequence[float] | float | None = None,
    overlap: float = 0.8,
    input_names: Sequence[str] = (),
    output_names: Sequence[str] = (),
) -> FrequencyResponse:
    """Frequency responses of every output to the inputs (see the module docstring).

    Parameters
    ----------
    inputs : array_like, shape (N,) or (N, n_u)
        Input samples (several inputs: the responses are conditioned on all of them).
    outputs : array_like, shape (N,) or (N, n_y)
        Output samples.
    dt : float
        Sample interval, s.
    frequencies_hz : sequence of float, optional
        Frequencies, Hz (default :func:`default_frequencies`).
    window_s : float or sequence of float, optional
        Window length(s), s (default: 0.5, 0.35, 0.25, 0.18 and 0.125 of the record);
        several are combined into a composite.
    overlap : float
        Overlap of consecutive windows, 0 ≤ overlap < 1 (CIFER: 0.8).
    input_names, output_names : sequence of str
        Labels.

    Returns
    -------
    FrequencyResponse
        Frequencies a window cannot resolve (fewer than two periods in the longest
        window) are NaN.

    Raises
    ------
    EstimationError
        Mismatched lengths, non-finite samples, records or windows too short.
    ConfigError
        A bad overlap or window.
    """
    x = np.asarray(inputs, dtype=float)
    y = np.asarray(outputs, dtype=float)
    x = x[:, None] if x.ndim == 1 else x
    y = y[:, None] if y.ndim == 1 else y
    if x.ndim != 2 or y.ndim != 2 or x.shape[0] != y.shape[0]:
        raise EstimationError(f"frequency response: inputs {x.shape} and outputs {y.shape} must have the same samples")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise EstimationError("frequency response: the inputs or outputs contain NaN or infinite samples")
    if not (np.isfinite(dt) and dt > 0):
        raise ConfigError(f"frequency response: dt = {dt!r} must be a positive number of seconds")
    if not 0.0 <= overlap < 1.0:
        raise ConfigError(f"frequency response: overlap = {overlap!r} must lie in [0, 1)")
    n = x.shape[0]
    duration = n * dt
    if window_s is None:
        wins = [f * duration for f in DEFAULT_WINDOW_FRACTIONS]
    else:
        wins = [float(window_s)] if np.isscalar(window_s) else [float(w) for w in window_s]  # type: ignore[arg-type]
    if not wins or any(not (math.isfinite(w) and w > 0) for w in wins):
        raise ConfigError(f"frequency response: window lengths {wins} must be positive numbers of seconds")
    lengths = sorted({int(round(w / dt)) for w in wins}, reverse=True)
    if lengths[-1] < 8:
        raise EstimationError(f"frequency response: a window of {lengths[-1]} samples is too short (at least 8)")
    if lengths[0] > n:
        raise EstimationError(f"frequency response: window {lengths[0] * dt:.3g} s is longer than the record "
                              f"({duration:.3g} s)")
    f = np.asarray(default_frequencies(duration, dt, window_s=[L * dt for L in lengths])
                   if frequencies_hz is None else frequencies_hz, dtype=float).ravel()
    if f.size == 0 or np.any(~np.isfinite(f)) or np.any(f <= 0) or np.any(f >= 0.5 / dt):
        raise ConfigError(f"frequency response: frequencies must lie between 0 and the Nyquist frequency "
                          f"{0.5 / dt:g} Hz")
    nu, ny = x.shape[1], y.shape[1]
    M = f.size
    # per frequency, accumulated over the windows that resolve it (weights w = 1/ε², the
    # inverse variance of each window's worst response there)
    s_xx = np.zeros((M, nu, nu), complex)
    s_yy = np.zeros((M, ny))
    s_xy = np.zeros((M, nu, ny), complex)
    s_w = np.zeros(M)
    s_eps = np.zeros((M, ny, nu))
    s_nd = np.zeros(M)
    s_win = np.zeros(M)
    for L in lengths:
        ok = f >= 2.0 / (L * dt)
        if not np.any(ok):
            continue
        Gxx_k, Gyy_k, Gxy_k, nd = _segment_spectra(x, y, dt, f[ok], L, overlap)
        eps_k = _responses(Gxx_k, Gyy_k, Gxy_k, np.full(int(ok.sum()), nd))[3]
        worst = np.max(np.where(np.isfinite(eps_k), eps_k, 1e6), axis=(1, 2))
        wgt = 1.0 / np.maximum(worst, 1e-12) ** 2
        idx = np.flatnonzero(ok)
        s_xx[idx] += wgt[:, None, None] * Gxx_k
        s_yy[idx] += wgt[:, None] * Gyy_k
        s_xy[idx] += wgt[:, None, None] * Gxy_k
        s_eps[idx] += wgt[:, None, None] * np.where(np.isfinite(eps_k), eps_k, 1e6)
        s_nd[idx] += wgt * nd
        s_win[idx] += wgt * L * dt
        s_w[idx] += wgt
    have = s_w > 0
    Gxx = np.full((M, nu, nu), np.nan + 0j)
    Gyy = np.full((M, ny), np.nan)
    Gxy = np.full((M, nu, ny), np.nan + 0j)
    H = np.full((M, ny, nu), np.nan + 0j)
    coh = np.full((M, ny), np.nan)
    pcoh = np.full((M, ny, nu), np.nan)
    eps = np.full((M, ny, nu), np.nan)
    ecoh = np.full((M, ny), np.nan)
    nd_c = np.full(M, np.nan)
    used = np.full(M, np.nan)
    if np.any(have):
        w = s_w[have]
        Gxx[have] = s_xx[have] / w[:, None, None]
        Gyy[have] = s_yy[have] / w[:, None]
        Gxy[have] = s_xy[have] / w[:, None, None]
        nd_c[have] = s_nd[have] / w
        used[have] = s_win[have] / w
        H[have], coh[have], pcoh[have], _, ecoh[have] = _responses(Gxx[have], Gyy[have], Gxy[have], nd_c[have])
        # The windows share the data, so their errors are strongly correlated and averaging
        # them adds no independent information: the composite's random error is the weighted
        # mean of the windows' errors (the bound for fully correlated errors), never below the
        # best window's.
        eps[have] = s_eps[have] / w[:, None, None]
    return FrequencyResponse(f, H, coh, pcoh, Gxx, Gyy, Gxy, nd_c, eps, eps.copy(), ecoh,
                             tuple(L * dt for L in lengths), tuple(input_names) or tuple(f"u{i}" for i in range(nu)),
                             tuple(output_names) or tuple(f"y{j}" for j in range(ny)), used)
