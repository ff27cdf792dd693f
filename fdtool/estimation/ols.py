"""Ordinary least squares with conventional and coloured-residual corrected covariance.

The kernel behind the time-domain equation-error method (Klein & Morelli 2006,
ch. 5; SIDPAC ``lesq`` and ``r_colores``).  For the model ``z = X θ + v``:

* estimate θ̂ = (XᵀX)⁻¹ Xᵀz, residuals v̂ = z − Xθ̂, fit error s² = v̂ᵀv̂ / (N − n);
* conventional covariance s² (XᵀX)⁻¹, which assumes white residuals;
* coloured-residual corrected covariance (Morelli & Klein 1997)::

      Cov(θ̂) = (XᵀX)⁻¹ [ Σ_i Σ_j x(i) R̂vv(i−j) x(j)ᵀ ] (XᵀX)⁻¹

  with R̂vv(k) = (1/N) Σ_t v̂(t) v̂(t+k) the residual autocorrelation estimate.
  Equation-error residuals of real flight data are strongly coloured (model
  structure error, turbulence, smoothed differentiation); the conventional
  standard errors are then too small, typically by a factor of 2 to 4.
* effective degrees of freedom of each corrected variance (Satterthwaite): the
  corrected variance of θ̂_i is a weighted sum of residual periodogram ordinates,
  Σ_f |A_i(f)|² |V̂(f)|² / N with a_i = X (XᵀX)⁻¹ e_i, so it is only as good as
  the number of independent ordinates it leans on.  A slowly varying regressor
  (β driven by low-frequency gusts, say) puts its information in a handful of
  low-frequency bins; its corrected variance then has ~10–20 degrees of freedom
  even when N − n is in the thousands, and normal (or N − n) quantiles give
  intervals that cover the truth too rarely (88 % for a 95 % interval in the
  calibration study of benchmarks/calibration.py).  ``dof_colored`` gives
  ν_i = (Σ_f w_f)² / Σ_f (w_f² / ν_f) with w_f = |A_i(f)|² Ŝ(f), Ŝ the residual
  periodogram smoothed over ±5 bins, ν_f = 2 (1 at zero and Nyquist frequency).

Several segments (maneuvers) can be fitted together, each with its own bias;
the residual autocorrelation is estimated and applied within each segment only
(samples of different maneuvers are not neighbours in time).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy import fft as sfft

from ..errors import EstimationError


@dataclass(frozen=True)
class OLSFit:
    """Result of :func:`ols` (arrays only; :mod:`fdtool.estimation.api` wraps it).

    Attributes
    ----------
    theta : numpy.ndarray
        Estimates, shape ``(n,)``, in the units of ``z`` per unit of each regressor.
    cov_conventional, cov_colored : numpy.ndarray
        ``(n, n)`` covariance matrices (see the module docstring).
    fitted, residuals : numpy.ndarray
        ``X θ̂`` and ``z − X θ̂``, shape ``(N,)``.
    s2 : float
        Fit error variance v̂ᵀv̂ / (N − n), units of z squared.
    r2 : float
        Coefficient of determination 1 − SSE / Σ(z − z̄)², z̄ the mean of all samples.
    pse : float
        Predicted squared error SSE/N + σ²_max n / N (Klein & Morelli eq. 5.93),
        σ²_max = Σ(z − z̄)²/N.
    condition_number : float
        2-norm condition number of X with columns scaled to unit length (so that
        units do not matter; > 1e3–1e4 means near collinearity).
    correlation : numpy.ndarray
        Correlation matrix of the columns of X (bias columns give NaN rows).
    n, dof : int
        Number of samples and residual degrees of freedom N − n.
    dof_colored : numpy.ndarray or None
        Effective (Satterthwaite) degrees of freedom of each parameter's corrected
        variance, shape ``(n,)`` (see the module docstring); bias columns, whose
        information sits at zero frequency, get about 1.
    """

    theta: np.ndarray
    cov_conventional: np.ndarray
    cov_colored: np.ndarray
    fitted: np.ndarray
    residuals: np.ndarray
    s2: float
    r2: float
    pse: float
    condition_number: float
    correlation: np.ndarray
    n: int
    dof: int
    dof_colored: np.ndarray | None = None

    @property
    def stderr_conventional(self) -> np.ndarray:
        """sqrt(diag(s² (XᵀX)⁻¹))."""
        return np.sqrt(np.clip(np.diag(self.cov_conventional), 0.0, None))

    @property
    def stderr_colored(self) -> np.ndarray:
        """sqrt(diag) of the coloured-residual corrected covariance."""
        return np.sqrt(np.clip(np.diag(self.cov_colored), 0.0, None))


def residual_autocorrelation(v: np.ndarray) -> np.ndarray:
    """Biased autocorrelation estimate R̂vv(k) = (1/N) Σ_t v(t) v(t+k), k = 0…N−1.

    Parameters
    ----------
    v : array_like, shape (N,)
        Residuals (units of the output).

    Returns
    -------
    numpy.ndarray, shape (N,)
        R̂vv at lags 0…N−1 (units of the output squared).  The biased (1/N) form is
        used, as in SIDPAC, because it gives a positive semi-definite Toeplitz matrix.
    """
    v = np.asarray(v, dtype=float)
    n = v.size
    # FFT correlation with zero padding to 2N avoids circular wrap-around.
    nfft = 1 << int(np.ceil(np.log2(max(2 * n, 2))))
    f = np.fft.rfft(v, nfft)
    r = np.fft.irfft(f * np.conj(f), nfft)[:n]
    return r / n


def colored_middle(X: np.ndarray, v: np.ndarray, max_lag: int | None = None) -> np.ndarray:
    """Σ_i Σ_j x(i) R̂vv(i−j) x(j)ᵀ for one contiguous record.

    Parameters
    ----------
    X : array_like, shape (N, n)
        Regressors.
    v : array_like, shape (N,)
        Residuals.

    Returns
    -------
    numpy.ndarray, shape (n, n)
        The middle matrix of the coloured-residual covariance.  Computed as
        Xᵀ (T X) with T the Toeplitz matrix of R̂vv; T X is a convolution, done by FFT
        (O(N log N) instead of the O(N²) double sum).
    """
    X = np.asarray(X, dtype=float)
    r = residual_autocorrelation(v)
    if max_lag is not None and max_lag < r.size:
        # Bartlett lag window: tapers the noisy far lags of R̂vv (keeps T positive semi-definite)
        w = np.clip(1.0 - np.arange(r.size) / (max_lag + 1.0), 0.0, None)
        r = r * w
    kernel = np.concatenate([r[:0:-1], r])  # lags −(N−1)…(N−1)
    n = X.shape[0]
    # Linear (not circular) convolution by zero-padded real FFTs; scipy.fft rather
    # than scipy.signal.fftconvolve because importing scipy.signal costs ~1.5 s, more
    # than every convolution of a one-hour flight.
    m = sfft.next_fast_len(X.shape[0] + kernel.size - 1, real=True)
    TX = sfft.irfft(sfft.rfft(X, m, axis=0) * sfft.rfft(kernel, m)[:, None], m, axis=0)[n - 1:2 * n - 1]
    M = X.T @ TX
    return 0.5 * (M + M.T)


def colored_dof(
    A: np.ndarray,
    v: np.ndarray,
    segments: Sequence[slice] | None = None,
    half_width: int = 5,
) -> np.ndarray:
    """Satterthwaite degrees of freedom of the coloured-residual corrected variances.

    Parameters
    ----------
    A : array_like, shape (N, n)
        ``X (XᵀX)⁻¹``: column i maps the output to θ̂_i (θ̂_i = a_iᵀ z).
    v : array_like, shape (N,)
        Residuals (units of the output).
    segments : sequence of slice, optional
        Contiguous records (the correction is per record); default one record.
    half_width : int
        The residual periodogram is smoothed over ±``half_width`` bins (at most a
        quarter of a record's bins) to estimate its spectrum.

    Returns
    -------
    numpy.ndarray, shape (n,)
        ν_i = (Σ w)² / Σ (w² / ν_f) with w_f = |A_i(f)|² Ŝ(f) over the
        independent Fourier frequencies of every record, ν_f = 2 (1 at zero and
        at the Nyquist frequency): a variance built from few periodogram
        ordinates is itself uncertain, and its intervals need Student t
        quantiles with this many degrees of freedom.
    """
    A = np.asarray(A, dtype=float)
    v = np.asarray(v, dtype=float)
    segs = list(segments) if segments else [slice(0, v.size)]
    num = np.zeros(A.shape[1])
    den = np.zeros(A.shape[1])
    for sl in segs:
        dn, dd = _dof_terms(v[sl], np.fft.rfft(A[sl], axis=0), half_width)
        num += dn
        den += dd
    return _satterthwaite(num, den)


def _dof_terms(vs: np.ndarray, FA: np.ndarray, half_width: int) -> tuple[np.ndarray, np.ndarray]:
    """One record's sums Σ w_f and Σ w_f²/ν_f of :func:`colored_dof`, from the transform ``FA`` of its A rows."""
    P = np.abs(np.fft.rfft(vs)) ** 2
    h = int(min(half_width, max(P.size // 4, 0)))
    if h > 0:
        # moving average with reflected ends: a local estimate of the residual spectrum
        S = np.convolve(np.pad(P, h, mode="reflect"), np.ones(2 * h + 1) / (2 * h + 1), mode="valid")
    else:
        S = P
    nu = np.full(P.size, 2.0)
    nu[0] = 1.0
    if vs.size % 2 == 0:
        nu[-1] = 1.0
    W = np.abs(FA) ** 2 * S[:, None]
    return W.sum(axis=0), (W**2 / nu[:, None]).sum(axis=0)


def _satterthwaite(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num**2 / den, np.nan)


def _checked_norms(X: np.ndarray, z: np.ndarray, n_params: int) -> np.ndarray:
    """Column norms of ``X`` after the checks every fit needs (enough samples, finite, no zero column)."""
    if z.size <= n_params:
        raise EstimationError(f"{z.size} samples are not enough to estimate {n_params} parameters")
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(z))):
        raise EstimationError("regressors or output contain NaN or inf")
    norms = np.linalg.norm(X, axis=0)
    if np.any(norms == 0):
        raise EstimationError(f"regressor column(s) {list(np.flatnonzero(norms == 0))} are identically zero")
    return norms


def segment_slices(lengths: Sequence[int]) -> list[slice]:
    """Rows of each segment in the stacked records (segments of ``lengths`` samples, in order)."""
    ends = np.cumsum(np.asarray(lengths, dtype=int))
    return [slice(int(e - k), int(e)) for e, k in zip(ends, lengths)]


def ols(
    X: np.ndarray,
    z: np.ndarray,
    segments: Sequence[slice] | None = None,
) -> OLSFit:
    """Least-squares fit with both covariance estimates and fit statistics.

    Parameters
    ----------
    X : array_like, shape (N, n)
        Regressor matrix (columns in any units; a bias column of ones when the model
        has an intercept).
    z : array_like, shape (N,)
        Measured output.
    segments : sequence of slice, optional
        Contiguous records making up the rows of X (several maneuvers stacked);
        the coloured-residual correction is applied within each.  Default: one record.

    Returns
    -------
    OLSFit

    Raises
    ------
    EstimationError
        Too few samples, non-finite data, or a rank-deficient regressor matrix.
    """
    X = np.asarray(X, dtype=float)
    z = np.asarray(z, dtype=float).ravel()
    if X.ndim != 2 or X.shape[0] != z.size:
        raise EstimationError(f"regressor matrix of shape {X.shape} does not match {z.size} output samples")
    N, n = X.shape
    norms = _checked_norms(X, z, n)
    Xs = X / norms
    # Solve on the column-scaled matrix via SVD: accurate, and gives the condition number.
    U, sv, Vt = np.linalg.svd(Xs, full_matrices=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    if not np.isfinite(cond) or cond > 1e12:
        raise EstimationError(f"regressors are linearly dependent (condition number {cond:.3g})")
    theta_s = Vt.T @ ((U.T @ z) / sv)
    theta = theta_s / norms
    # (XᵀX)⁻¹ = D⁻¹ V S⁻² Vᵀ D⁻¹ with D the column scaling.
    XtX_inv = (Vt.T / sv**2) @ Vt / np.outer(norms, norms)
    fitted = X @ theta
    res = z - fitted
    dof = N - n
    sse = float(res @ res)
    s2 = sse / dof
    cov_conv = s2 * XtX_inv
    segs = list(segments) if segments else [slice(0, N)]
    middle = np.zeros((n, n))
    for sl in segs:
        middle += colored_middle(X[sl], res[sl])
    cov_col = XtX_inv @ middle @ XtX_inv
    cov_col = 0.5 * (cov_col + cov_col.T)
    dof_col = colored_dof(X @ XtX_inv, res, segs)
    zc = z - z.mean()
    sst = float(zc @ zc)
    r2 = 1.0 - sse / sst if sst > 0 else 1.0
    pse = sse / N + (sst / N) * n / N
    with np.errstate(invalid="ignore", divide="ignore"):
        Xc = X - X.mean(axis=0)
        sd = np.linalg.norm(Xc, axis=0)
        corr = (Xc.T @ Xc) / np.outer(sd, sd)
    return OLSFit(theta, cov_conv, cov_col, fitted, res, s2, r2, pse, cond, corr, N, dof, dof_col)


def stack_segments(
    Xs: Sequence[np.ndarray], zs: Sequence[np.ndarray], intercept: bool = True
) -> tuple[np.ndarray, np.ndarray, list[slice]]:
    """Stack several maneuvers into one regression, each with its own bias column.

    Parameters
    ----------
    Xs : sequence of arrays, each (N_k, n)
        Regressors of each segment (without bias columns).
    zs : sequence of arrays, each (N_k,)
        Outputs of each segment.
    intercept : bool
        Add one bias column per segment (ones on that segment's rows, zeros elsewhere).

    Returns
    -------
    X : numpy.ndarray, shape (ΣN_k, n + K)
        Regressors followed by the K bias columns (when ``intercept``).
    z : numpy.ndarray
        Stacked outputs.
    slices : list of slice
        Rows of each segment.
    """
    if not Xs:
        raise EstimationError("no segments to fit")
    n = np.asarray(Xs[0]).shape[1] if np.asarray(Xs[0]).ndim == 2 else 0
    rows, out_z = [], []
    K = len(Xs)
    for k, (Xk, zk) in enumerate(zip(Xs, zs)):
        Xk = np.asarray(Xk, dtype=float).reshape(len(zk), n)
        if intercept:
            b = np.zeros((len(zk), K))
            b[:, k] = 1.0
            Xk = np.hstack([Xk, b])
        rows.append(Xk)
        out_z.append(np.asarray(zk, dtype=float))
    return np.vstack(rows), np.concatenate(out_z), segment_slices([len(zk) for zk in zs])


def ols_segments(Xs: Sequence[np.ndarray], zs: Sequence[np.ndarray], intercept: bool = True) -> OLSFit:
    """:func:`ols` of several maneuvers, each with its own bias, without forming the stacked matrix.

    The same fit as ``ols(*stack_segments(Xs, zs, intercept))`` (same parameter order:
    the regressors, then one bias per segment; same covariances, degrees of freedom,
    statistics), but the K bias columns are handled through their structure: θ̂ comes
    from the regressors with each segment's mean removed (Frisch–Waugh–Lovell), the
    biases from the segment means, and (ZᵀZ)⁻¹ of the stacked matrix Z = [X D] in
    closed form.  The stacked matrix of a long flight (hundreds of maneuvers) is
    N × (n + K) and mostly zeros; its SVD, coloured-residual products and transforms
    cost O(N K²) and took most of an hour-long flight's analysis.  Here they cost
    O(N n log N + K² n).

    Parameters
    ----------
    Xs : sequence of arrays, each (N_k, n)
        Regressors of each segment (without bias columns).
    zs : sequence of arrays, each (N_k,)
        Outputs of each segment.
    intercept : bool
        One bias per segment; without, this is ``ols`` of the stacked rows.

    Returns
    -------
    OLSFit

    Raises
    ------
    EstimationError
        As :func:`ols`.
    """
    if not Xs:
        raise EstimationError("no segments to fit")
    n = np.asarray(Xs[0]).shape[1] if np.asarray(Xs[0]).ndim == 2 else 0
    if not intercept or n == 0:
        return ols(*stack_segments(Xs, zs, intercept=intercept))
    Xl = [np.asarray(Xk, dtype=float).reshape(len(zk), n) for Xk, zk in zip(Xs, zs)]
    zl = [np.asarray(zk, dtype=float).ravel() for zk in zs]
    K = len(Xl)
    Nk = np.array([z.size for z in zl])
    N, P = int(Nk.sum()), n + K
    if np.any(Nk == 0):
        raise EstimationError("a segment without samples cannot be fitted")
    X = np.vstack(Xl)
    z = np.concatenate(zl)
    _checked_norms(X, z, P)
    slices = segment_slices(Nk)
    xbar = np.array([Xk.mean(axis=0) for Xk in Xl])  # (K, n)
    zbar = np.array([zk.mean() for zk in zl])
    Xw = X - np.repeat(xbar, Nk, axis=0)  # within-segment regressors
    zw = z - np.repeat(zbar, Nk)
    norms_w = np.linalg.norm(Xw, axis=0)
    if np.any(norms_w == 0):
        raise EstimationError(f"regressors are linearly dependent (column(s) {list(np.flatnonzero(norms_w == 0))} "
                              f"constant within every segment, like its biases)")
    U, sv, Vt = np.linalg.svd(Xw / norms_w, full_matrices=False)
    cond_w = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    if not np.isfinite(cond_w) or cond_w > 1e12:
        raise EstimationError(f"regressors are linearly dependent (condition number {cond_w:.3g})")
    theta_x = (Vt.T @ ((U.T @ zw) / sv)) / norms_w
    G = (Vt.T / sv**2) @ Vt / np.outer(norms_w, norms_w)  # (X̃ᵀX̃)⁻¹
    bias = zbar - xbar @ theta_x
    theta = np.concatenate([theta_x, bias])
    # (ZᵀZ)⁻¹ of Z = [X D] by blocks: [[G, −G X̄ᵀ], [−X̄ G, diag(1/N_k) + X̄ G X̄ᵀ]]
    H = np.empty((P, P))
    H[:n, :n] = G
    H[:n, n:] = -G @ xbar.T
    H[n:, :n] = H[:n, n:].T
    H[n:, n:] = xbar @ G @ xbar.T + np.diag(1.0 / Nk)
    H = 0.5 * (H + H.T)
    fitted = X @ theta_x + np.repeat(bias, Nk)
    res = z - fitted
    dof = N - P
    sse = float(res @ res)
    s2 = sse / dof
    cov_conv = s2 * H
    # coloured middle Σ_k Z_kᵀ T_k Z_k: a segment's rows of Z are [X_k, 1 in column n + k]
    middle = np.zeros((P, P))
    num = np.zeros(P)
    den = np.zeros(P)
    for k, sl in enumerate(slices):
        Xk1 = np.column_stack([X[sl], np.ones(Nk[k])])
        Mk = colored_middle(Xk1, res[sl])
        middle[:n, :n] += Mk[:n, :n]
        middle[:n, n + k] = Mk[:n, n]
        middle[n + k, :n] = Mk[n, :n]
        middle[n + k, n + k] = Mk[n, n]
        # rows of A = Z H on this segment are X_k H[:n] + H[n + k]; their transform follows by linearity
        F = np.fft.rfft(Xk1, axis=0)
        FA = F[:, :n] @ H[:n] + F[:, n:] * H[n + k][None, :]
        dn, dd = _dof_terms(res[sl], FA, 5)
        num += dn
        den += dd
    cov_col = H @ middle @ H
    cov_col = 0.5 * (cov_col + cov_col.T)
    dof_col = _satterthwaite(num, den)
    zc = z - z.mean()
    sst = float(zc @ zc)
    r2 = 1.0 - sse / sst if sst > 0 else 1.0
    pse = sse / N + (sst / N) * P / N
    # ZᵀZ by blocks, for the condition number and the correlation matrix of the stacked columns
    ZtZ = np.zeros((P, P))
    ZtZ[:n, :n] = X.T @ X
    ZtZ[:n, n:] = (xbar * Nk[:, None]).T
    ZtZ[n:, :n] = ZtZ[:n, n:].T
    ZtZ[n:, n:] = np.diag(Nk.astype(float))
    norms = np.sqrt(np.diag(ZtZ))
    ev = np.linalg.eigvalsh(ZtZ / np.outer(norms, norms))
    cond = float(np.sqrt(ev[-1] / ev[0])) if ev[0] > 0 else cond_w
    mean = np.concatenate([xbar.T @ Nk / N, Nk / N])
    C = ZtZ - N * np.outer(mean, mean)
    with np.errstate(invalid="ignore", divide="ignore"):
        sd = np.sqrt(np.clip(np.diag(C), 0.0, None))
        corr = C / np.outer(sd, sd)
    return OLSFit(theta, cov_conv, cov_col, fitted, res, s2, r2, pse, cond, corr, N, dof, dof_col)
