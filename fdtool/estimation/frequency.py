"""Frequency-domain equation-error regression (seed 000 eqs. 3–12; Morelli, JGCD 2000).

The model ``y(t) = Σ_j θ_j x_j(t) (+ bias)`` — or a row of the state equations,
``ż_k = A_k x + B_k u`` — is Fourier transformed over each maneuver at ``M``
chosen frequencies of the rigid-body band and fitted by complex least squares

    θ̂ = [Re(XᴴX)]⁻¹ Re(XᴴY)                                   (seed 000 eq. 10)

which is ordinary least squares on the ``2M`` real equations ``[Re; Im]``.

Bias / trim.  The zero frequency is excluded, so a constant (trim, ``Cm_0``,
sensor bias) is *not identifiable* here; the per-segment means of every signal
are removed before transforming, which eliminates a bias exactly (a constant
minus its mean is zero).  The time-domain method is the one that estimates
biases.

Derivatives.  A state derivative is never differentiated numerically: the
transform of ``ż`` is ``jω Z(ω) + z(T) e^{−jωT} − z(0)``.  The boundary terms are
handled per segment (``boundary="estimate"``: two real nuisance parameters, the
mean-removed end values, so that noisy end samples do not enter; ``"measured"``:
the measured end values; ``"ignore"``: dropped, as seed 000 does, which is only
right when the maneuver starts and ends at rest).

Standard errors.  Two covariances are reported:

* ``conventional``: ``s² [Re(XᴴX)]⁻¹`` with ``s² = Σ|ê|² / (2M − p)``, i.e. the
  residual variance *per real equation*.  Seed 000 eq. 12 divides the complex
  sum by ``M − p``, which makes ``s²`` about twice the per-real-equation
  variance (a complex residual has two real parts, each with half of E|e|²);
  that value is kept as ``extra["stderr_seed_eq12"]``.  Either way the formula
  assumes the ``2M`` real residuals are independent and equally scattered, which
  fails in two ways in practice: frequencies spaced closer than ``1/T`` have
  correlated transforms (the default 0.02 Hz spacing over a 20 s maneuver
  oversamples 2.5×, and the conventional σ comes out too small by about √2.5),
  and the equation error is coloured (the transform of ``ż`` carries ``jω``
  times the measurement noise, so the residual spectrum rises like ω² and the
  band-average ``s²`` overstates the noise where the information is).  The two
  errors can cancel by accident (seed 000's F-4 case) or not (short maneuvers:
  several times too small).
* ``colored`` (default): a sandwich ``G Aᵀ Σ_E A G`` with ``Σ_E`` the covariance
  of the transformed residuals of a stationary equation error with spectrum
  ``S(ω)``: ``E[E_k Ē_l] ≈ √(S_k S_l) D(ω_k − ω_l)`` and
  ``E[E_k E_l] ≈ √(S_k S_l) D(ω_k + ω_l)`` with the Dirichlet kernel
  ``D(Δω) = dt Σ_i e^{−jΔω t_i}``.  ``S`` is estimated from ``|ê_k|²/T`` smoothed
  over ``±3/T`` Hz, corrected for what the fit absorbs (the expected smoothed
  residual spectrum ``diag(R Σ_E(S) R)``, ``R = I − H``, is made to match the
  observed one) and scaled so that ``tr(R Σ_E) = Σ|ê|²``.  This is the
  frequency-domain counterpart of the coloured-residual correction of the
  time-domain method; the residual degrees of freedom are Satterthwaite's
  ``tr(RΣ)² / tr((RΣ)²)`` (the table's ``dof``).  Checked by Monte Carlo in
  ``benchmarks/accuracy_fd.py``: σ within 10 % of the scatter and 94–97 %
  coverage of the 95 % intervals with white and AR(1) residuals.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..channels import CANONICAL
from ..dsp.fourier import fourier_transform
from ..errors import ConfigError, EstimationError, IdentifiabilityWarning
from ..vocabulary import COLLINEAR_R, POOR_R2
from .covariance import COV_TYPES, apply_policy
from .results import DerivativeTable, EstimationResult

__all__ = ["fit_frequency_domain", "fit_state_space_row", "state_row_problem", "input_zoh_mask", "frequency_grid",
           "BOUNDARY", "STATE_ROW_PREFIX"]

BOUNDARY = ("estimate", "measured", "ignore")

#: Prefix of the dimensional derivatives of each state equation (docs/interfaces.md).
STATE_ROW_PREFIX: dict[str, str] = {
    "alpha": "Z", "w": "Z", "u": "X", "q": "M",
    "beta": "Y", "v": "Y", "p": "L", "r": "N",
}



def frequency_grid(freq_min_hz: float, freq_max_hz: float, freq_step_hz: float) -> np.ndarray:
    """Evenly spaced analysis frequencies ``f_min, f_min + df, ..., ≤ f_max``, Hz.

    Parameters
    ----------
    freq_min_hz, freq_max_hz, freq_step_hz : float
        Band and spacing, Hz (``EstimationSettings.freq_*``).

    Raises
    ------
    ConfigError
        A non-positive lower bound or step, or an empty band.
    """
    if not (freq_min_hz > 0 and freq_step_hz > 0 and freq_max_hz >= freq_min_hz):
        raise ConfigError(f"estimation.freq_min_hz/freq_max_hz/freq_step_hz must satisfy 0 < min <= max and "
                          f"step > 0, got {freq_min_hz}, {freq_max_hz}, {freq_step_hz}")
    n = int(np.floor((freq_max_hz - freq_min_hz) / freq_step_hz + 1e-9)) + 1
    return freq_min_hz + freq_step_hz * np.arange(n)


@dataclass(frozen=True)
class _SegmentFT:
    """One segment's transformed equations ``Y = X θ + G β + e``."""

    X: np.ndarray  # (M, p) complex
    Y: np.ndarray  # (M,) complex
    G: np.ndarray  # (M, q) complex nuisance regressors (boundary terms)
    n: int  # samples
    dt: float


def _as_segments(a: Any, what: str, ndim: int) -> list[np.ndarray]:
    """A single array or a sequence of per-segment arrays -> list of float arrays."""
    if isinstance(a, np.ndarray) or (isinstance(a, (list, tuple)) and len(a) and np.isscalar(a[0])):
        segs = [np.asarray(a, dtype=np.float64)]
    elif isinstance(a, (list, tuple)):
        segs = [np.asarray(s, dtype=np.float64) for s in a]
    else:
        segs = [np.asarray(a, dtype=np.float64)]
    out = []
    for i, s in enumerate(segs):
        if ndim == 2 and s.ndim == 1:
            s = s[:, None]
        if s.ndim != ndim:
            raise EstimationError(f"frequency-domain fit: {what} of segment {i} must be {ndim}-D, got shape {s.shape}")
        if not np.all(np.isfinite(s)):
            raise EstimationError(f"frequency-domain fit: {what} of segment {i} contains NaN or infinite values")
        out.append(s)
    return out


def _omega_dirichlet(d_omega: np.ndarray, n: int, dt: float) -> np.ndarray:
    """``D(Δω) = dt Σ_{i<n} e^{−jΔω i dt}`` (complex), the transform of a rectangular window."""
    x = d_omega * dt
    small = np.abs(np.sin(x / 2)) < 1e-12
    with np.errstate(invalid="ignore", divide="ignore"):
        # Σ_{i<n} e^{−jxi} = e^{−jx(n−1)/2} sin(nx/2)/sin(x/2)
        val = np.exp(-1j * x * (n - 1) / 2) * np.sin(n * x / 2) / np.sin(x / 2)
    # At x = 2πm the sum is n (times the phase, which is 1 there).
    val = np.where(small, n * np.exp(-1j * x * (n - 1) / 2), val)
    return dt * val


def _stacked(Z: np.ndarray) -> np.ndarray:
    """Complex (M, ...) -> real (2M, ...) ``[Re; Im]``."""
    return np.concatenate([Z.real, Z.imag], axis=0)


def _smoothing_weights(f: np.ndarray, half_width_hz: float) -> np.ndarray:
    """Row-normalised weights of a moving average over frequencies within ±half_width (any spacing)."""
    w = (np.abs(f[:, None] - f[None, :]) <= half_width_hz + 1e-12).astype(float)
    return w / w.sum(axis=1)[:, None]


def _dirichlet_matrices(omega: np.ndarray, n: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``D(ω_k − ω_l)`` and ``D(ω_k + ω_l)`` (M × M complex) for a segment of ``n`` samples.

    On a uniform frequency grid (the default) ``ω_k − ω_l`` and ``ω_k + ω_l`` take
    only 2M − 1 values each, so the kernel is evaluated on those and indexed
    (Toeplitz and Hankel matrices); any other grid is evaluated element by element.
    """
    m = omega.size
    step = np.diff(omega)
    if m > 2 and np.allclose(step, step[0], rtol=1e-9, atol=0.0):
        k = np.arange(m)
        lags = np.arange(-(m - 1), m) * step[0]
        d_diff = _omega_dirichlet(lags, n, dt)[k[:, None] - k[None, :] + m - 1]
        d_sum = _omega_dirichlet(2 * omega[0] + np.arange(2 * m - 1) * step[0], n, dt)[k[:, None] + k[None, :]]
        return d_diff, d_sum
    return (_omega_dirichlet(omega[:, None] - omega[None, :], n, dt),
            _omega_dirichlet(omega[:, None] + omega[None, :], n, dt))


def _covariance_kernel(omega: np.ndarray, n: int, dt: float) -> np.ndarray:
    """The spectrum-free part ``K`` (2M × 2M, real, ``[Re; Im]``) of a segment's error covariance.

    For a stationary error of two-sided spectrum ``S`` (``[y]²·s``),
    ``E[E_k Ē_l] ≈ √(S_k S_l) D(ω_k − ω_l)`` and ``E[E_k E_l] ≈ √(S_k S_l) D(ω_k + ω_l)``
    (:func:`_dirichlet_matrices`), so the covariance of ``[Re E; Im E]`` is
    ``diag(√S₂) K diag(√S₂)`` with ``S₂ = [S; S]`` and ``K`` built from the two ``D``
    matrices alone: computed once per segment length and fit, whatever ``S`` the
    fixed-point iteration tries.
    """
    d_diff, d_sum = _dirichlet_matrices(omega, n, dt)
    m = omega.size
    K = np.empty((2 * m, 2 * m))
    K[:m, :m] = 0.5 * (d_diff + d_sum).real
    K[m:, m:] = 0.5 * (d_diff - d_sum).real
    K[:m, m:] = 0.5 * (d_sum - d_diff).imag
    K[m:, :m] = K[:m, m:].T
    return K


def _sigma_blocks(S: np.ndarray, kernels: Sequence[np.ndarray]) -> list[np.ndarray]:
    """Covariance (2M × 2M, ``[Re; Im]``) of each segment's transformed equation error.

    ``kernels`` holds each segment's :func:`_covariance_kernel`; segments that share a
    kernel object (equal length) share their covariance matrix too.
    """
    r = np.sqrt(np.concatenate([S, S]))
    scale = np.outer(r, r)
    done: dict[int, np.ndarray] = {}
    out = []
    for K in kernels:
        if id(K) not in done:
            done[id(K)] = scale * K
        out.append(done[id(K)])
    return out


def _coloured_scale(rss: float, tr_RS: float, tr_RSRS: float, n_eq: int, P: int) -> tuple[float, float]:
    """Scale κ of the coloured covariance and its effective (Satterthwaite) degrees of freedom.

    ``rss`` is matched to its expectation κ tr(RΣ) (R the residual maker); the dof are
    tr(RΣ)² / tr(RΣRΣ).
    """
    if not tr_RS > 0:
        return 0.0, float(n_eq - P)
    return rss / tr_RS, (tr_RS ** 2 / tr_RSRS if tr_RSRS > 0 else float(n_eq - P))


def _fit_statistics(freqs_hz: np.ndarray, E: np.ndarray, T: np.ndarray, Y_c: np.ndarray, rss: float,
                    dof: float, P: int, Xp: np.ndarray) -> dict[str, Any]:
    """``r2``, ``s``, ``pse``, ``condition_number`` and ``corr`` of a frequency-domain fit.

    ``s`` is in time-domain units: the RMS of the residual in the band (Parseval over
    both signs of frequency: mean square = 2 Σ |E|²/T Δf); ``Xp`` holds the physical
    regressors' real equations.
    """
    m = freqs_hz.size
    df = np.gradient(freqs_hz) if m > 1 else np.array([1.0 / float(np.mean(T))])
    s_band2 = float(np.sum(2.0 * (np.abs(E) ** 2 / T[:, None]) * df[None, :]) / E.shape[0])
    yss = float(np.sum(np.abs(Y_c) ** 2))
    r2 = 1.0 - rss / yss if yss > 0 else float("nan")
    pse = s_band2 * (1.0 + 2.0 * P / (dof + P))
    Xn = Xp / np.sqrt(np.sum(Xp * Xp, axis=0))
    svp = np.linalg.svd(Xn, compute_uv=False)
    return {"r2": r2, "s": float(np.sqrt(s_band2)), "pse": pse, "condition_number": float(svp[0] / svp[-1]),
            "corr": Xn.T @ Xn}


def _solve(segs: Sequence[_SegmentFT], freqs_hz: np.ndarray, p: int,
           names: Sequence[str] = ()) -> dict[str, Any]:
    """Least squares over stacked segments with conventional and coloured covariances.

    Each segment's boundary (nuisance) terms act on that segment's equations only,
    so they are projected out segment by segment (Frisch–Waugh–Lovell): the physical
    parameters come from the projected regressors X̃, their covariance blocks from
    (X̃ᵀX̃)⁻¹, and the hat matrix of the full problem is blockdiag(Q_s Q_sᵀ) + X̃ (X̃ᵀX̃)⁻¹ X̃ᵀ
    (Q_s an orthonormal basis of segment s's boundary terms).  The numbers are those
    of the stacked problem, at a cost linear in the number of segments (the stacked
    matrix has two nuisance columns per segment, hundreds on a long flight).
    """
    omega = 2 * np.pi * freqs_hz
    m = freqs_hz.size
    K = len(segs)
    q_tot = sum(s.G.shape[1] for s in segs)
    P = p + q_tot
    Y_c = np.concatenate([s.Y for s in segs])
    n_eq = 2 * Y_c.size
    if n_eq <= P:
        raise EstimationError(f"frequency-domain fit: {n_eq} real equations for {P} parameters; "
                              f"use more frequencies or segments")
    Xr = [_stacked(s.X) for s in segs]  # (2m, p) real equations [Re; Im]
    br = [_stacked(s.Y) for s in segs]
    scale = np.sqrt(sum(np.sum(x * x, axis=0) for x in Xr))
    if np.any(scale == 0) or not np.all(np.isfinite(scale)):
        bad = int(np.flatnonzero(~(scale > 0))[0])
        what = repr(names[bad]) if bad < len(names) else str(bad)
        raise EstimationError(f"frequency-domain fit: regressor {what} has no content in the frequency band "
                              f"(constant or zero signal)")
    Qs, Rs = [], []
    for s in segs:
        Gr = _stacked(s.G)
        if Gr.shape[1] and not np.all(np.isfinite(Gr)):
            raise EstimationError("frequency-domain fit: boundary term has no content in the frequency band")
        Q, R = np.linalg.qr(Gr)
        d = np.abs(np.diag(R))
        if d.size and (d.min() <= 1e-13 * max(d.max(), 1e-300)):
            raise EstimationError("frequency-domain fit: the boundary terms are linearly dependent in the band")
        Qs.append(Q)
        Rs.append(R)
    # regressors and output with each segment's boundary terms projected out
    Xt = [x - Q @ (Q.T @ x) for x, Q in zip(Xr, Qs)]
    bt = [b - Q @ (Q.T @ b) for b, Q in zip(br, Qs)]
    Xt_all = np.vstack(Xt)
    sc = np.sqrt(np.sum(Xt_all * Xt_all, axis=0))
    if np.any(sc <= 1e-13 * scale):
        raise EstimationError("frequency-domain fit: the regressors are linearly dependent in the frequency band")
    # column scaling before the SVD keeps the result exact to rounding when regressors
    # differ by orders of magnitude (rad vs ft/s)
    U, sv, Vt = np.linalg.svd(Xt_all / sc, full_matrices=False)
    if sv[-1] <= sv[0] * 1e-13:
        raise EstimationError("frequency-domain fit: the regressors are linearly dependent in the frequency band")
    theta_x = (Vt.T @ ((U.T @ np.concatenate(bt)) / sv)) / sc
    Gt = (Vt.T / sv**2) @ Vt / np.outer(sc, sc)  # (X̃ᵀX̃)⁻¹ = the physical block of [Re(AᴴA)]⁻¹
    Gt = 0.5 * (Gt + Gt.T)
    betas = [np.linalg.solve(R, Q.T @ (b - x @ theta_x)) if R.size else np.zeros(0)
             for x, b, Q, R in zip(Xr, br, Qs, Rs)]
    theta = np.concatenate([theta_x] + betas)
    model_c = np.concatenate([s.X @ theta_x + s.G @ bb for s, bb in zip(segs, betas)])
    e_c = Y_c - model_c
    rss = float(np.sum(np.abs(e_c) ** 2))

    # Conventional: independent real equations with equal variance.
    s2 = rss / (n_eq - P)
    cov_conv = s2 * Gt
    cov_seed = rss / max(Y_c.size - P, 1) * Gt  # seed 000 eq. 12 (complex sum / (m − p))

    # Coloured: sandwich with a stationary equation error of spectrum S(ω).
    T = np.array([s.n * s.dt for s in segs])
    E = e_c.reshape(K, m)
    half = 3.0 / float(np.mean(T))
    raw = np.sum(np.abs(E) ** 2, axis=0) / np.sum(T)  # pooled |E|²/T
    smooth = _smoothing_weights(freqs_hz, half)
    raw_s = np.maximum(smooth @ raw, 1e-300)
    # segments of equal length share their kernels (one evaluation per distinct length)
    by_len: dict[tuple[int, float], np.ndarray] = {}
    for s in segs:
        if (s.n, s.dt) not in by_len:
            by_len[(s.n, s.dt)] = _covariance_kernel(omega, s.n, s.dt)
    kernels = [by_len[(s.n, s.dt)] for s in segs]
    Bs = [x @ Gt for x in Xt]  # rows of the physical part of the hat matrix: H = QQᵀ + B X̃ᵀ

    def moments(sigs: list[np.ndarray]) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray]]:
        SX = [Sig @ x for Sig, x in zip(sigs, Xt)]
        SQ = [Sig @ Q for Sig, Q in zip(sigs, Qs)]
        M = sum(x.T @ sx for x, sx in zip(Xt, SX))  # Σ_s X̃_sᵀ Σ_s X̃_s
        return M, SX, SQ

    # The fit absorbs residual power where the regressors have it (low
    # frequencies, where the information is): |ê|² underestimates S there.  Choose
    # S so that the *expected* smoothed residual spectrum E|ê_k|² = diag(R Σ(S) R)
    # matches the observed one (a local leverage correction; a few fixed-point steps).
    S = raw_s.copy()
    for _ in range(4):
        sigs = _sigma_blocks(S, kernels)
        M, SX, SQ = moments(sigs)
        expected = np.zeros(m)
        for Sig, Q, B, sx, sq in zip(sigs, Qs, Bs, SX, SQ):
            # diag(Σ) − 2 diag(HΣ) + diag(HΣH) on this segment's rows
            QtSX = Q.T @ sx
            d = (np.diag(Sig) - 2.0 * (np.sum(Q * sq, axis=1) + np.sum(B * sx, axis=1))
                 + np.sum((Q @ (Q.T @ sq)) * Q, axis=1) + 2.0 * np.sum((Q @ QtSX) * B, axis=1)
                 + np.sum((B @ M) * B, axis=1))
            expected += d[:m] + d[m:]
        expected /= np.sum(T)
        S = S * raw_s / np.maximum(smooth @ expected, 1e-300)
    sigs = _sigma_blocks(S, kernels)
    M, SX, SQ = moments(sigs)
    tr_S = sum(float(np.trace(Sig)) for Sig in sigs)
    tr_SS = sum(float(np.sum(Sig * Sig)) for Sig in sigs)
    GM = Gt @ M
    tr_HS = sum(float(np.sum(Q * sq)) for Q, sq in zip(Qs, SQ)) + float(np.trace(GM))
    tr_HSS = (sum(float(np.sum(sq * sq)) for sq in SQ)
              + float(np.sum(Gt * sum(sx.T @ sx for sx in SX))))
    QSQ = [Q.T @ sq for Q, sq in zip(Qs, SQ)]
    QSX = [Q.T @ sx for Q, sx in zip(Qs, SX)]
    tr_HSHS = (sum(float(np.sum(a * a.T)) for a in QSQ)
               + 2.0 * float(np.sum(Gt * sum(a.T @ a for a in QSX)))
               + float(np.sum(GM * GM.T)))
    tr_RS = tr_S - tr_HS
    tr_RSRS = tr_SS - 2.0 * tr_HSS + tr_HSHS
    kappa, dof = _coloured_scale(rss, tr_RS, tr_RSRS, n_eq, P)
    cov_col = kappa * (Gt @ M @ Gt)
    cov_col = 0.5 * (cov_col + cov_col.T)
    return {
        "theta": theta, "cov_conv": cov_conv, "cov_col": cov_col, "cov_seed": cov_seed, "s2": s2,
        "kappa": kappa, "dof": dof, **_fit_statistics(freqs_hz, E, T, Y_c, rss, dof, P, np.vstack(Xr)),
        "measured": Y_c, "modelled": model_c, "spectrum": kappa * S, "n_eq": n_eq, "P": P,
        "n_independent": independent_equations(freqs_hz, [s.n * s.dt for s in segs]),
    }


def independent_equations(freqs_hz: np.ndarray, durations_s: Sequence[float]) -> float:
    """Independent real equations of a frequency-domain fit: ``Σ 2 m min(1, Δf T)`` over the segments.

    Transforms at frequencies closer than ``1/T`` are correlated (the Dirichlet kernel
    of a record of length ``T`` s is ``1/T`` Hz wide), so ``m`` frequencies ``Δf`` Hz apart
    hold about ``m Δf T`` independent complex ordinates when ``Δf < 1/T``
    (:mod:`fdtool.estimation.covariance`, rule 1).
    """
    m = int(np.size(freqs_hz))
    if m == 0:
        return 0.0
    df = float(np.median(np.diff(freqs_hz))) if m > 1 else float("inf")
    return float(sum(2.0 * m * min(1.0, df * T) for T in durations_s))


def _transform_segments(X_segs: list[np.ndarray], y_segs: list[np.ndarray], z_segs: list[np.ndarray] | None,
                        dt: float, freqs_hz: np.ndarray, boundary: str, method: str,
                        end_correction: bool | str, zoh: np.ndarray | None = None,
                        bias: str = "per_segment") -> list[_SegmentFT]:
    omega = 2 * np.pi * freqs_hz
    # the level every segment's signals are taken about: its own means (a bias per segment, removed
    # exactly), the means over all segments (one shared bias) or zero (no bias)
    mz = None
    if z_segs is not None:
        mz = [(z[-1] - z[0]) / ((z.size - 1) * dt) if z.size > 1 else 0.0 for z in z_segs]  # mean of ż
    if bias == "shared":
        Nk = np.array([Xs.shape[0] for Xs in X_segs], dtype=float)
        cX = sum(n * Xs.mean(axis=0) for n, Xs in zip(Nk, X_segs)) / Nk.sum()
        my = [ys.mean() + (mz[i] if mz is not None else 0.0) for i, ys in enumerate(y_segs)]
        cY = float(np.dot(Nk, my) / Nk.sum())
    out = []
    for i, (Xs, ys) in enumerate(zip(X_segs, y_segs)):
        n = Xs.shape[0]
        if ys.shape[0] != n or (z_segs is not None and z_segs[i].shape[0] != n):
            raise EstimationError(f"frequency-domain fit: segment {i} has regressors of {n} samples but an "
                                  f"output of {ys.shape[0]}")
        if n < 8:
            raise EstimationError(f"frequency-domain fit: segment {i} has {n} samples; at least 8 are needed")
        # Removing the means eliminates a bias exactly (see the module notes).
        FX = fourier_transform(Xs - Xs.mean(axis=0), dt, freqs_hz, method, end_correction)
        if zoh is not None and np.any(zoh):
            Xh = Xs[:, zoh]
            FX[:, zoh] = fourier_transform(Xh - Xh.mean(axis=0), dt, freqs_hz, method, "zoh")
        FY = fourier_transform(ys - ys.mean(), dt, freqs_hz, method, end_correction)
        G = np.zeros((freqs_hz.size, 0), dtype=complex)
        F1 = fourier_transform(np.ones(n), dt, freqs_hz, method, end_correction)
        if z_segs is not None:
            z = z_segs[i]
            zc = z - z.mean()
            FY = FY + 1j * omega * fourier_transform(zc, dt, freqs_hz, method, end_correction)
            T = (n - 1) * dt
            e_end = np.exp(-1j * omega * T)
            # FT(ż − mean ż) = jω FT(z − z̄) + a e^{−jωT} − b − (a − b) FT(1)/T with a, b the
            # mean-removed end values; move the boundary part to the right-hand side.
            g_end = e_end - F1 / T
            g_start = 1.0 - F1 / T
            if boundary == "measured":
                FY = FY + zc[-1] * g_end - zc[0] * g_start
            elif boundary == "estimate":
                # Y = Xθ − a g_end + b g_start: the coefficients are the nuisance parameters.
                G = np.column_stack([g_end, g_start])
        if bias != "per_segment":
            # FT(s − c) = FT(s − s̄) + (s̄ − c) FT(1): the segment's level relative to the common one
            xoff = Xs.mean(axis=0) - (cX if bias == "shared" else 0.0)
            F1x = np.repeat(F1[:, None], Xs.shape[1], axis=1)
            if zoh is not None and np.any(zoh):
                F1x[:, zoh] = fourier_transform(np.ones(n), dt, freqs_hz, method, "zoh")[:, None]
            FX = FX + F1x * xoff[None, :]
            yoff = ys.mean() + (mz[i] if mz is not None else 0.0) - (cY if bias == "shared" else 0.0)
            FY = FY + yoff * F1
        out.append(_SegmentFT(X=FX, Y=FY, G=G, n=n, dt=dt))
    return out


def _check_common(freqs_hz: Any, dt: float, names: Sequence[str], p: int, boundary: str,
                  cov_type: str, confidence: float) -> np.ndarray:
    f = np.atleast_1d(np.asarray(freqs_hz, dtype=np.float64))
    if boundary not in BOUNDARY:
        raise ConfigError(f"frequency-domain fit: boundary must be one of {BOUNDARY}, got {boundary!r}")
    if cov_type not in COV_TYPES:
        raise ConfigError(f"estimation.cov_type must be one of {COV_TYPES}, got {cov_type!r}")
    if not 0 < confidence < 1:
        raise ConfigError(f"estimation.confidence must be in (0, 1), got {confidence!r}")
    if not (np.isfinite(dt) and dt > 0):
        raise EstimationError(f"frequency-domain fit: dt must be a positive number of seconds, got {dt!r}")
    if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ConfigError("estimation.freq_min_hz/freq_max_hz: frequencies must be positive and finite "
                          "(the zero frequency carries the bias, which is removed)")
    if np.any(f >= 0.5 / dt):
        raise ConfigError(f"estimation.freq_max_hz: {f.max():g} Hz is not below the Nyquist frequency "
                          f"{0.5 / dt:g} Hz")
    if np.unique(f).size != f.size:
        raise ConfigError("estimation: analysis frequencies must be distinct")
    if len(names) != p:
        raise EstimationError(f"frequency-domain fit: {len(names)} names for {p} regressors")
    return f


def _zoh_mask(zoh: Sequence[bool] | None, p: int) -> np.ndarray | None:
    if zoh is None:
        return None
    mask = np.asarray(zoh, dtype=bool)
    if mask.shape != (p,):
        raise EstimationError(f"frequency-domain fit: zoh must have one flag per regressor ({p}), got {mask.shape}")
    return mask


def fd_policy(sol: Mapping[str, Any], p: int, cov_type: str) -> Any:
    """:func:`fdtool.estimation.covariance.apply_policy` for the first ``p`` parameters of a solve: the
    independent equations as the data, the conventional variances scaled to them for the floor,
    and the coloured residual scale's Satterthwaite dof for every parameter."""
    n_ind = float(sol["n_independent"])
    return apply_policy(sol["cov_col"][:p, :p], sol["cov_conv"][:p, :p], n_ind, int(np.size(sol["theta"])),
                        cov_type, np.full(p, float(sol["dof"])), white_scale=float(sol["n_eq"]) / max(n_ind, 1.0))


def _build_result(sol: Mapping[str, Any], names: Sequence[str], units: Sequence[str] | None, model: str,
                  confidence: float, cov_type: str, freqs_hz: np.ndarray, n_seg: int,
                  segment_times: Sequence[tuple[float, float]], emit_warnings: bool,
                  extra: Mapping[str, Any] | None = None) -> EstimationResult:
    p = len(names)
    # the one covariance policy of every method (fdtool.estimation.covariance); the Satterthwaite
    # dof of the frequency domain are those of its coloured residual scale, one for all parameters
    pol = fd_policy(sol, p, cov_type)
    cov, se, se_conv, dof = pol.cov, pol.stderr, pol.stderr_conventional, pol.dof
    theta = sol["theta"][:p]
    table = DerivativeTable(names=tuple(names), values=theta, stderr=se, stderr_conventional=se_conv, cov=cov,
                            dof=dof, confidence=confidence, method="fd", cov_type=cov_type,
                            units=tuple(units) if units else (), model=model)
    warn: list[str] = []
    corr = sol["corr"]
    for i in range(p):
        for j in range(i + 1, p):
            if abs(corr[i, j]) > COLLINEAR_R:
                warn.append(f"{model or 'fd'}: regressors {names[i]} and {names[j]} are collinear in the frequency "
                            f"band (r = {corr[i, j]:.3f})")
    for i, n in enumerate(names):
        if se[i] > abs(theta[i]):
            warn.append(f"{model or 'fd'}: {n} is poorly determined (stderr {se[i]:.3g} > |value| {abs(theta[i]):.3g})")
    if np.isfinite(sol["r2"]) and sol["r2"] < POOR_R2:
        warn.append(f"{model or 'fd'}: poor frequency-domain fit (R² = {sol['r2']:.3f})")
    if emit_warnings:
        for w in warn:
            warnings.warn(w, IdentifiabilityWarning, stacklevel=3)
    fit = {
        "r2": float(sol["r2"]), "s": sol["s"], "pse": float(sol["pse"]),
        "condition_number": sol["condition_number"], "n": int(sol["n_eq"]), "dof": dof,
        "n_frequencies": int(freqs_hz.size), "n_segments": int(n_seg),
        "s2_real_equation": float(sol["s2"]), "kappa": float(sol["kappa"]),
    }
    seg_index = np.repeat(np.arange(n_seg), freqs_hz.size)
    ex = {
        "nuisance": sol["theta"][p:],
        "stderr_seed_eq12": np.sqrt(np.clip(np.diag(sol["cov_seed"][:p, :p]), 0, None)),
        "residual_spectrum": sol["spectrum"],
    }
    if extra:
        ex.update(extra)
    return EstimationResult(model=model, method="fd", table=table, fit=fit,
                            frequency_hz=np.tile(freqs_hz, n_seg), measured=sol["measured"],
                            modelled=sol["modelled"], regressors=tuple(names), correlation=corr,
                            segments=tuple((float(a), float(b)) for a, b in segment_times),
                            warnings=tuple(warn), extra=ex, stderr_colored=pol.stderr_colored,
                            segment_index=seg_index)


def fit_frequency_domain(X: np.ndarray | Sequence[np.ndarray], y: np.ndarray | Sequence[np.ndarray], dt: float,
                         freqs_hz: np.ndarray | Sequence[float], names: Sequence[str], model: str = "",
                         units: Sequence[str] | None = None, confidence: float = 0.95, *,
                         y_dot_of: np.ndarray | Sequence[np.ndarray] | None = None, boundary: str = "estimate",
                         cov_type: str = "colored", segment_times: Sequence[tuple[float, float]] = (),
                         method: str = "chirpz", end_correction: bool | str = True,
                         zoh: Sequence[bool] | None = None, emit_warnings: bool = True,
                         bias: str = "per_segment") -> EstimationResult:
    """Frequency-domain equation-error fit of ``y (+ ż) = X θ`` (bias removed).

    Parameters
    ----------
    X : array (N, p) or sequence of arrays (N_s, p), one per segment
        Time-domain regressors, uniformly sampled at ``dt``, any units.
    y : array (N,) or sequence of arrays (N_s,)
        Time-domain output (e.g. ``Cm``); pass zeros when the output is only the
        derivative ``ż`` of ``y_dot_of``.
    dt : float
        Sample interval, s.
    freqs_hz : array_like (M,)
        Analysis frequencies, Hz (positive, below Nyquist; see :func:`frequency_grid`).
    names : sequence of str
        Parameter names, one per column of ``X`` (``Cm_alpha``, ``M_q``...).
    model : str
        Model name (``"Cm"``, ``"q_dot"``...).
    units : sequence of str, optional
        Unit of each parameter.
    confidence : float
        Confidence level of the intervals.
    y_dot_of : array (N,) or sequence, optional
        A signal ``z`` whose time derivative is added to the output:
        ``y + ż = Xθ``.  Its transform is ``jω Z(ω)`` plus boundary terms, so no
        numerical differentiation is done.  Scale it beforehand (e.g.
        ``Iyy q / (q̄ S c̄)`` for the ``q̇`` part of ``Cm``).
    boundary : {"estimate", "measured", "ignore"}
        Treatment of the boundary terms ``z(T) e^{−jωT} − z(0)`` of ``ż`` (see the
        module notes); irrelevant without ``y_dot_of``.
    bias : {"per_segment", "shared", "none"}
        The model's intercept: one per segment (every signal is taken about its segment
        mean, which removes it exactly; default), one shared by all segments (signals taken
        about their means over all segments) or none (signals taken as they are, the
        transform of each segment's level included).  The mean of ``ż`` over a segment is
        (z(T) − z(0))/T.  The intercept itself is not estimated.
    cov_type : {"colored", "conventional"}
        Covariance that ``stderr`` and the intervals use (both are reported).
    segment_times : sequence of (float, float)
        Time ranges of the segments, s (recorded in the result).
    method, end_correction
        Passed to :func:`fdtool.dsp.fourier.fourier_transform`.
    zoh : sequence of bool, optional
        Per regressor: True where the signal is held constant between samples
        (a simulated or digitally commanded input with steps), transformed as
        such (``end_correction="zoh"``) instead of as a smooth signal.
    emit_warnings : bool
        Issue :class:`IdentifiabilityWarning` for the result's warnings.

    Returns
    -------
    EstimationResult
        ``method="fd"``; ``measured``/``modelled`` are the complex transforms of
        the output and the fitted model (``[y]·s``) at ``frequency_hz`` (tiled per
        segment, ``extra["segment_index"]``); ``fit`` has ``r2`` (of the
        transforms), ``s`` (RMS residual in the band, ``[y]``), ``pse``,
        ``condition_number`` (column-normalised regressors), ``n`` (real
        equations), ``dof`` (effective residual degrees of freedom).

    Raises
    ------
    EstimationError
        Inconsistent shapes, non-finite data, too few equations, regressors without
        content in the band or linearly dependent.
    ConfigError
        Bad frequencies, ``boundary``, ``cov_type`` or ``confidence``.
    """
    X_segs = _as_segments(X, "X", 2)
    y_segs = _as_segments(y, "y", 1)
    z_segs = _as_segments(y_dot_of, "y_dot_of", 1) if y_dot_of is not None else None
    if len(y_segs) != len(X_segs) or (z_segs is not None and len(z_segs) != len(X_segs)):
        raise EstimationError(f"frequency-domain fit: {len(X_segs)} regressor segments but {len(y_segs)} outputs")
    p = X_segs[0].shape[1]
    if any(s.shape[1] != p for s in X_segs):
        raise EstimationError("frequency-domain fit: segments have different numbers of regressors")
    f = _check_common(freqs_hz, dt, names, p, boundary, cov_type, confidence)
    if units is not None and len(units) != p:
        raise EstimationError(f"frequency-domain fit: {len(units)} units for {p} parameters")
    zoh_mask = _zoh_mask(zoh, p)
    if bias not in ("per_segment", "shared", "none"):
        raise EstimationError(f"frequency-domain fit: bias = {bias!r}: use 'per_segment', 'shared' or 'none'")
    segs = _transform_segments(X_segs, y_segs, z_segs, dt, f, boundary, method, end_correction, zoh_mask, bias)
    sol = _solve(segs, f, p, names)
    return _build_result(sol, names, units, model, confidence, cov_type, f, len(segs), segment_times,
                         emit_warnings, extra={"boundary": boundary if z_segs is not None else "none",
                                               "bias": bias})


def _split_unit(unit: str) -> tuple[str, int]:
    """``"rad/s"`` -> ``("rad", 1)``; ``"ft/s"`` -> ``("ft", 1)``; ``"rad"`` -> ``("rad", 0)``."""
    u = unit.strip()
    for suffix, k in (("/s^2", 2), ("/s2", 2), ("/s", 1)):
        if u.endswith(suffix):
            return u[: -len(suffix)] or "1", k
    return u or "1", 0


def _param_unit(row_unit: str, reg_unit: str) -> str:
    """Unit of a state-space coefficient ``d(row)/dt / regressor`` (rad counted dimensionless)."""
    num, k_row = _split_unit(row_unit)
    den, k_reg = _split_unit(reg_unit)
    k = 1 + k_row - k_reg
    dimless = ("rad", "1", "")
    if num == den or (num in dimless and den in dimless):
        num, den = "1", "1"
    top = "1" if num in dimless else num
    parts = ([] if den in dimless else [den]) + ([] if k == 0 else ["s" if k == 1 else f"s^{k}"])
    if not parts:
        return top
    return f"{top}/{parts[0]}" if len(parts) == 1 else f"{top}/({' '.join(parts)})"


def state_row_problem(x: np.ndarray | Sequence[np.ndarray], u: np.ndarray | Sequence[np.ndarray],
                      state_names: Sequence[str], input_names: Sequence[str], row: str,
                      regressors: Sequence[str] | None = None, prefix: str | None = None,
                      state_units: Sequence[str] | None = None, input_units: Sequence[str] | None = None
                      ) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray], list[str], list[str]]:
    """Regressors, zero outputs, differentiated state, names and units of one state-space row.

    Shared by :func:`fit_state_space_row` and the recursive estimator; see
    :func:`fit_state_space_row` for the parameters.  Returns per-segment lists
    ``(X_segs, y_segs, z_segs)`` and the parameter ``names`` and ``units``.
    """
    x_segs = _as_segments(x, "x", 2)
    u_segs = _as_segments(u, "u", 2)
    if len(x_segs) != len(u_segs):
        raise EstimationError(f"state-space row: {len(x_segs)} state segments but {len(u_segs)} input segments")
    state_names = list(state_names)
    input_names = list(input_names)
    for i, (xs, us) in enumerate(zip(x_segs, u_segs)):
        if xs.shape[1] != len(state_names) or us.shape[1] != len(input_names):
            raise EstimationError(f"state-space row: segment {i} has {xs.shape[1]} states and {us.shape[1]} inputs "
                                  f"but {len(state_names)} state names and {len(input_names)} input names")
    if row not in state_names:
        raise ConfigError(f"state-space row: row {row!r} is not one of the states {state_names}")
    all_names = state_names + input_names
    regs = list(regressors) if regressors is not None else all_names
    unknown = [r for r in regs if r not in all_names]
    if unknown:
        raise ConfigError(f"state-space row: regressors {unknown} are not among the states/inputs {all_names}")
    pre = prefix if prefix is not None else STATE_ROW_PREFIX.get(row)
    if not pre:
        raise ConfigError(f"state-space row: no derivative prefix known for the {row!r} equation; pass prefix=")
    # Default units are those of the canonical vocabulary (SI); unknown names count as rad.
    su = list(state_units) if state_units else [CANONICAL.get(n, ("rad",))[0] for n in state_names]
    iu = list(input_units) if input_units else [CANONICAL.get(n, ("rad",))[0] for n in input_names]
    all_units = su + iu
    idx = [all_names.index(r) for r in regs]
    X_segs = [np.hstack([xs, us])[:, idx] for xs, us in zip(x_segs, u_segs)]
    z_segs = [xs[:, state_names.index(row)] for xs in x_segs]
    y_segs = [np.zeros(xs.shape[0]) for xs in x_segs]
    names = [f"{pre}_{r}" for r in regs]
    row_unit = su[state_names.index(row)]
    units = [_param_unit(row_unit, all_units[i]) for i in idx]
    return X_segs, y_segs, z_segs, names, units


def input_zoh_mask(input_hold: str, regressors: Sequence[str], input_names: Sequence[str]) -> list[bool]:
    """Per-regressor ZOH flags: the inputs when ``input_hold == "zoh"``."""
    if input_hold not in ("smooth", "zoh"):
        raise ConfigError(f"state-space row: input_hold must be 'smooth' or 'zoh', got {input_hold!r}")
    return [input_hold == "zoh" and r in input_names for r in regressors]


def fit_state_space_row(x: np.ndarray | Sequence[np.ndarray], u: np.ndarray | Sequence[np.ndarray], dt: float,
                        freqs_hz: np.ndarray | Sequence[float], state_names: Sequence[str],
                        input_names: Sequence[str], row: str, *, regressors: Sequence[str] | None = None,
                        prefix: str | None = None, model: str | None = None,
                        state_units: Sequence[str] | None = None, input_units: Sequence[str] | None = None,
                        confidence: float = 0.95, boundary: str = "estimate", cov_type: str = "colored",
                        segment_times: Sequence[tuple[float, float]] = (), method: str = "chirpz",
                        end_correction: bool | str = True, input_hold: str = "smooth",
                        emit_warnings: bool = True) -> EstimationResult:
    """One row of ``ẋ = A x + B u`` in the frequency domain (seed 000 eqs. 1, 6, 8–12).

    ``jω X_k(ω) = Σ_j A_kj X_j(ω) + Σ_l B_kl U_l(ω)`` at the analysis frequencies;
    the left side is the transform of the measured state times ``jω`` (plus the
    boundary terms), never a numerically differentiated signal.

    Parameters
    ----------
    x : array (N, n_x) or sequence of per-segment arrays
        Measured states (SI or the model's units; radians for angles).
    u : array (N, n_u) or sequence of per-segment arrays
        Measured inputs (rad).
    dt : float
        Sample interval, s.
    freqs_hz : array_like
        Analysis frequencies, Hz.
    state_names, input_names : sequence of str
        Canonical names of the columns of ``x`` and ``u`` (``alpha``, ``u``, ``q``,
        ``theta``; ``de``...).
    row : str
        The state whose equation is fitted (one of ``state_names``).
    regressors : sequence of str, optional
        The states and inputs in the row (default: all of them).
    prefix : str, optional
        Derivative prefix; default from :data:`STATE_ROW_PREFIX` (``q`` → ``M``, so
        ``M_alpha, M_u, M_q, M_de``; ``alpha`` → ``Z``...).
    model : str, optional
        Model name, default ``"<row>_dot"``.
    state_units, input_units : sequence of str, optional
        Units of the columns (for the parameter units); default the canonical
        SI units of the names (``rad``, ``m/s``, ``rad/s``).
    input_hold : {"smooth", "zoh"}
        How the inputs behave between samples: ``smooth`` (measured surface
        positions) or ``zoh`` (held steps, as a zero-order-hold simulation
        produces; see ``zoh`` in :func:`fit_frequency_domain`).
    confidence, boundary, cov_type, segment_times, method, end_correction, emit_warnings
        As in :func:`fit_frequency_domain`.

    Returns
    -------
    EstimationResult
        Parameters ``<prefix>_<regressor>`` in the order of ``regressors``.

    Raises
    ------
    ConfigError
        Unknown ``row`` or regressor names, no prefix for the row.
    EstimationError
        As :func:`fit_frequency_domain`.
    """
    X_segs, y_segs, z_segs, names, units = state_row_problem(x, u, state_names, input_names, row, regressors,
                                                             prefix, state_units, input_units)
    zoh = input_zoh_mask(input_hold, regressors if regressors is not None else list(state_names) + list(input_names),
                         input_names)
    res = fit_frequency_domain(X_segs, y_segs, dt, freqs_hz, names, model=model or f"{row}_dot", units=units,
                               confidence=confidence, y_dot_of=z_segs, boundary=boundary, cov_type=cov_type,
                               segment_times=segment_times, method=method, end_correction=end_correction,
                               zoh=zoh, emit_warnings=emit_warnings)
    return res
