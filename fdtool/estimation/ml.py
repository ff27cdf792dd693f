"""Maximum-likelihood engine: Gauss–Newton / Levenberg–Marquardt with the noise covariance relaxed.

The output-error method (time domain, :mod:`fdtool.estimation.output_error`), the
frequency-domain output error (:mod:`fdtool.estimation.fdoe`, transfer functions
and state-space models) and, later, the filter-error method differ only in how the
model's *prediction* of the measured outputs is formed:

* output error — the outputs of the simulated model;
* frequency-domain output error — the model's response times the input transforms;
* filter error — the one-step predictions of a Kalman filter (the innovations).

That step is the pluggable :class:`Predictor`: it returns the predictions of
every record (maneuver) and their derivatives with respect to the free
parameters.  Everything else is here (Jategaonkar 2015 §4.5; Klein & Morelli 2006
§6.2, §6.3):

1. relaxation: with the parameters held, the residual covariance R is estimated in
   closed form, R = (1/N) Σ v vᵀ (diagonal or full; or held fixed);
2. with R held, a Gauss–Newton step Δθ = F⁻¹ G, F = Σ Jᴴ R⁻¹ J, G = Σ Jᴴ R⁻¹ v
   (real parts); Levenberg–Marquardt adds λ diag(F) to F;
3. the step is accepted when the likelihood cost ½ N log det R (R re-estimated at
   the trial point) does not increase; otherwise it is halved (Gauss–Newton, at most
   ``max_halvings`` times) or λ is raised tenfold (Levenberg–Marquardt);
4. bounded parameters: a parameter on a bound whose step points outward is held
   there for that step (the step is recomputed without it); trial points are clipped
   into the bounds;
5. the search ends when the largest step is below ``step_tol`` standard errors, or
   the relative change of det R stays below ``tol`` for two iterations.

Standard errors: the Cramér–Rao bound F⁻¹ at the optimum, and the coloured-residual
correction (Morelli's; Klein & Morelli 2006 eqs. 5.74 and 6.53)

    Cov = F⁻¹ [Σ_i Σ_j J(i)ᵀ R⁻¹ R̂_vv(i − j) R⁻¹ J(j)] F⁻¹

with the biased residual autocorrelation R̂_vv over every lag, computed per record
by FFT as (1/N) Σ_τ g(τ) g(τ)ᵀ with g(τ) = Σ_i J(i)ᵀ R⁻¹ v(i + τ) (identical to the
double sum, O(N log N)).  Complex residuals (frequency domain) are treated as
circular Gaussian: cost N log det R and information 2 Re Σ Jᴴ R⁻¹ J.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, Sequence

import numpy as np
from scipy import fft as sfft

from ..errors import ConfigError, ConvergenceWarning, EstimationError, IdentifiabilityWarning

ALGORITHMS = ("gauss-newton", "levenberg-marquardt")
NOISE_MODELS = ("diagonal", "full", "fixed")


class Predictor(Protocol):
    """The prediction step of a maximum-likelihood estimator (see the module docstring)."""

    n_free: int

    def predict(self, theta: np.ndarray) -> list[np.ndarray]:
        """Predicted outputs of every record, each ``(N_s, n_y)`` (real or complex)."""
        ...

    def predict_with_jacobian(self, theta: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Predictions and their derivatives ``(N_s, n_y, n_free)`` with respect to ``theta``."""
        ...


@dataclass(frozen=True)
class MLSettings:
    """Settings of :func:`maximum_likelihood`.

    Attributes
    ----------
    algorithm : {"gauss-newton", "levenberg-marquardt"}
    max_iter : int
        Iteration limit.
    tol : float
        Relative change of det R below which (twice in a row) the search ends.
    step_tol : float
        Largest parameter step, in standard errors, below which the search ends.
    max_halvings : int
        Step halvings (Gauss–Newton) or λ increases (Levenberg–Marquardt) per iteration.
    noise : {"diagonal", "full", "fixed"}
        Residual covariance: re-estimated diagonal (FVSysID's choice), re-estimated
        full, or held at the ``R`` given to :func:`maximum_likelihood`.
    lm_lambda : float
        Starting Levenberg–Marquardt λ (relative to diag F).
    """

    algorithm: str = "gauss-newton"
    max_iter: int = 50
    tol: float = 1e-8
    step_tol: float = 1e-4
    max_halvings: int = 10
    noise: str = "diagonal"
    lm_lambda: float = 1e-3

    def __post_init__(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ConfigError(f"algorithm = {self.algorithm!r}: use {' or '.join(ALGORITHMS)}")
        if self.noise not in NOISE_MODELS:
            raise ConfigError(f"noise = {self.noise!r}: use one of {', '.join(NOISE_MODELS)}")
        if not (isinstance(self.max_iter, int) and self.max_iter >= 0):
            raise ConfigError(f"max_iter = {self.max_iter!r} must be an integer >= 0")
        for k in ("tol", "step_tol", "lm_lambda"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"{k} = {v!r} must be a positive number")


@dataclass(frozen=True)
class MLFit:
    """Outcome of :func:`maximum_likelihood`.

    Attributes
    ----------
    theta : numpy.ndarray
        Estimates of the free parameters.
    cov_crb : numpy.ndarray
        Cramér–Rao bound F⁻¹ (NaN rows/columns for parameters held on a bound).
    cov_colored : numpy.ndarray or None
        Coloured-residual corrected covariance (None for complex residuals).
    information : numpy.ndarray
        F at the optimum.
    R : numpy.ndarray
        Residual covariance at the optimum.
    predictions, residuals : list of numpy.ndarray
        Per record, ``(N_s, n_y)``.
    cost : float
        ½ N log det R (N log det R for complex residuals), or the weighted sum of squares for fixed R.
    history : tuple of dict
        Per iteration: ``iteration, cost, det_R, max_step_sigma, halvings, lambda, theta``.
    converged : bool
    n_iter : int
    message : str
    at_bounds : tuple of bool
        Free parameters left on a bound.
    n_data : int
        Number of residual vectors (samples or frequencies).
    """

    theta: np.ndarray
    cov_crb: np.ndarray
    cov_colored: np.ndarray | None
    information: np.ndarray
    R: np.ndarray
    predictions: list[np.ndarray]
    residuals: list[np.ndarray]
    cost: float
    history: tuple[dict[str, Any], ...]
    converged: bool
    n_iter: int
    message: str
    at_bounds: tuple[bool, ...]
    n_data: int
    warnings: tuple[str, ...] = field(default_factory=tuple)


def _covariance(V: Sequence[np.ndarray], noise: str, n_y: int) -> np.ndarray:
    n = sum(v.shape[0] for v in V)
    S = sum(v.T @ v.conj() for v in V) / max(n, 1)  # Σ v vᴴ / N (v as rows)
    S = 0.5 * (S + S.conj().T)
    if noise == "diagonal":
        S = np.diag(np.real(np.diag(S)))
    return np.real(S) if not np.iscomplexobj(S) or np.allclose(S.imag, 0) else S


def _cost(V: Sequence[np.ndarray], R: np.ndarray, noise: str, Rinv: np.ndarray | None = None) -> float:
    n = sum(v.shape[0] for v in V)
    cplx = any(np.iscomplexobj(v) for v in V)
    k = 1.0 if cplx else 0.5
    if noise == "fixed":
        Ri = Rinv if Rinv is not None else np.linalg.inv(R)
        return float(k * sum(np.real(np.einsum("ni,ij,nj->", v.conj(), Ri, v)) for v in V))
    sign, logdet = np.linalg.slogdet(R)
    if not (np.real(sign) > 0) or not np.isfinite(logdet):
        return math.inf
    return float(k * n * np.real(logdet))


def _information(J: Sequence[np.ndarray], V: Sequence[np.ndarray], Rinv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = J[0].shape[2]
    F = np.zeros((n, n))
    G = np.zeros(n)
    cplx = any(np.iscomplexobj(j) for j in J)
    for Jk, vk in zip(J, V):
        W = np.einsum("ij,njp->nip", Rinv, Jk)  # R⁻¹ J(i)
        F += np.real(np.einsum("nip,niq->pq", Jk.conj(), W))
        G += np.real(np.einsum("nip,ni->p", W.conj(), vk))
    if cplx:
        F *= 2.0
        G *= 2.0
    return 0.5 * (F + F.T), G


def _solve(F: np.ndarray, G: np.ndarray, lam: float = 0.0) -> np.ndarray:
    d = np.sqrt(np.clip(np.diag(F), 0.0, None))
    d = np.where(d > 0, d, 1.0)
    Fs = F / np.outer(d, d) + lam * np.eye(F.shape[0])
    try:
        x = np.linalg.solve(Fs, G / d)
        if not np.all(np.isfinite(x)):
            raise np.linalg.LinAlgError
    except np.linalg.LinAlgError:
        x = np.linalg.lstsq(Fs, G / d, rcond=1e-12)[0]
    return x / d


def invert_information(F: np.ndarray, names: Sequence[str] = ()) -> tuple[np.ndarray, list[str]]:
    """F⁻¹ by a scaled eigen-decomposition; directions with no information give a warning.

    Returns
    -------
    (numpy.ndarray, list of str)
        The inverse (pseudo-inverse on the null space) and the warnings.
    """
    n = F.shape[0]
    if n == 0:
        return np.zeros((0, 0)), []
    d = np.sqrt(np.clip(np.diag(F), 0.0, None))
    notes = []
    zero = d <= 0
    if np.any(zero):
        bad = [names[i] if i < len(names) else str(i) for i in np.flatnonzero(zero)]
        notes.append(f"no information about {', '.join(bad)} (the outputs do not depend on them)")
    d = np.where(zero, 1.0, d)
    Fs = F / np.outer(d, d)
    w, Q = np.linalg.eigh(0.5 * (Fs + Fs.T))
    wmax = max(float(w.max()), 1e-300)
    small = w < 1e-12 * wmax
    if np.any(small):
        for k in np.flatnonzero(small):
            big = np.argsort(-np.abs(Q[:, k]))[:3]
            combo = " and ".join(names[i] if i < len(names) else str(i) for i in big if abs(Q[i, k]) > 0.1)
            notes.append(f"parameters {combo} are not separately identifiable (information matrix singular)")
    winv = np.where(small, 0.0, 1.0 / np.where(small, 1.0, w))
    inv = (Q * winv) @ Q.T
    out = inv / np.outer(d, d)
    out[zero, :] = np.nan
    out[:, zero] = np.nan
    return 0.5 * (out + out.T), notes


def colored_middle(J: Sequence[np.ndarray], V: Sequence[np.ndarray], Rinv: np.ndarray) -> np.ndarray:
    """Σ_records Σ_i Σ_j J(i)ᵀ R⁻¹ R̂_vv(i − j) R⁻¹ J(j) (see the module docstring).

    Parameters
    ----------
    J : sequence of numpy.ndarray
        Sensitivities per record, ``(N_s, n_y, n)``.
    V : sequence of numpy.ndarray
        Residuals per record, ``(N_s, n_y)``.
    Rinv : numpy.ndarray
        R⁻¹, ``(n_y, n_y)``.

    Returns
    -------
    numpy.ndarray, shape (n, n)
        With R̂_vv(k) = (1/N) Σ_t v(t + k) v(t)ᵀ over every lag (the biased estimate,
        which keeps the result positive semi-definite).
    """
    n = J[0].shape[2]
    M = np.zeros((n, n))
    for Jk, vk in zip(J, V):
        N = vk.shape[0]
        if N == 0:
            continue
        W = np.einsum("ij,njp->nip", Rinv, Jk)  # (N, n_y, n)
        L = sfft.next_fast_len(2 * N - 1)
        FW = sfft.rfft(W, L, axis=0)  # (L/2+1, n_y, n)
        Fv = sfft.rfft(vk, L, axis=0)  # (L/2+1, n_y)
        # g(τ) = Σ_i W(i)ᵀ v(i + τ), a cross-correlation: its transform is conj(FW)·Fv summed over outputs
        Gf = np.einsum("lip,li->lp", FW.conj(), Fv)
        # Parseval over the full circle of L ≥ 2N − 1 bins (no wrap-around): Σ_τ g gᵀ = (1/L) Σ_f G Gᴴ;
        # the one-sided transform counts every bin but 0 (and L/2 for even L) twice
        wgt = np.full(Gf.shape[0], 2.0)
        wgt[0] = 1.0
        if L % 2 == 0:
            wgt[-1] = 1.0
        M += np.real((Gf * wgt[:, None]).T @ Gf.conj()) / (L * N)
    return 0.5 * (M + M.T)


def maximum_likelihood(
    predictor: Predictor,
    measured: Sequence[np.ndarray],
    theta0: np.ndarray,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
    settings: MLSettings | None = None,
    R: np.ndarray | None = None,
    names: Sequence[str] = (),
    covariance_update: Callable[[Sequence[np.ndarray]], np.ndarray] | None = None,
    colored: bool = True,
) -> MLFit:
    """Maximum-likelihood estimate of the free parameters (see the module docstring).

    Parameters
    ----------
    predictor : Predictor
        The prediction step.
    measured : sequence of numpy.ndarray
        Measured outputs of every record, ``(N_s, n_y)`` (same units as the predictions).
    theta0 : numpy.ndarray
        Start values, ``(n_free,)``.
    lower, upper : numpy.ndarray, optional
        Bounds (``±inf``: none).
    settings : MLSettings, optional
    R : numpy.ndarray, optional
        Noise covariance for ``settings.noise = "fixed"``.
    names : sequence of str
        Parameter names for messages.
    covariance_update : callable, optional
        Replaces the closed-form R update (records' residuals → R): the filter-error
        method's measurement/innovation covariance step plugs in here.
    colored : bool
        Compute the coloured-residual corrected covariance (real residuals only).

    Returns
    -------
    MLFit

    Raises
    ------
    EstimationError
        The start point cannot be simulated, or the records and predictions disagree in shape.
    """
    st = settings or MLSettings()
    Z = [np.asarray(z) for z in measured]
    th = np.asarray(theta0, dtype=float).copy()
    n = th.size
    lo = np.full(n, -np.inf) if lower is None else np.asarray(lower, dtype=float)
    hi = np.full(n, np.inf) if upper is None else np.asarray(upper, dtype=float)
    th = np.clip(th, lo, hi)
    names = list(names) or [f"p{i}" for i in range(n)]
    n_y = Z[0].shape[1] if Z else 0
    if st.noise == "fixed":
        if R is None:
            raise EstimationError("noise = 'fixed' needs the measurement-noise covariance R")
        R_fixed = np.asarray(R, dtype=float)
        if R_fixed.shape != (n_y, n_y):
            raise EstimationError(f"R must be {n_y} x {n_y}, got {R_fixed.shape}")
    update = covariance_update or (lambda V: _covariance(V, st.noise, n_y))

    def residuals(Y: list[np.ndarray]) -> list[np.ndarray]:
        if len(Y) != len(Z) or any(y.shape != z.shape for y, z in zip(Y, Z)):
            raise EstimationError("predictions and measurements differ in shape: "
                                  f"{[y.shape for y in Y]} vs {[z.shape for z in Z]}")
        return [z - y for z, y in zip(Z, Y)]

    def cov_of(V: list[np.ndarray]) -> np.ndarray:
        return R_fixed if st.noise == "fixed" else update(V)

    def inv(Rm: np.ndarray) -> np.ndarray:
        try:
            return np.linalg.inv(Rm)
        except np.linalg.LinAlgError:
            raise EstimationError("the residual covariance is singular (an output fitted exactly?)") from None

    try:
        Y, J = predictor.predict_with_jacobian(th)
    except EstimationError as e:
        raise EstimationError(f"the start values cannot be simulated: {e}") from None
    V = residuals(Y)
    Rm = cov_of(V)
    if np.any(np.real(np.diag(Rm)) <= 0):
        raise EstimationError("an output is fitted exactly at the start (zero residual variance): "
                              "leave it out of the outputs or give it noise")
    cost = _cost(V, Rm, st.noise, inv(Rm))
    n_data = sum(v.shape[0] for v in V)
    history: list[dict[str, Any]] = [{"iteration": 0, "cost": cost, "det_R": float(np.real(np.linalg.det(Rm))),
                                      "max_step_sigma": math.nan, "halvings": 0, "lambda": math.nan,
                                      "theta": th.tolist()}]
    lam = st.lm_lambda
    converged = False
    message = "iteration limit reached"
    small_change = 0
    notes: list[str] = []
    it = 0
    for it in range(1, st.max_iter + 1):
        Rinv = inv(Rm)
        F, G = _information(J, V, Rinv)
        # active bounds: held when the unconstrained step points outward
        active = np.zeros(n, dtype=bool)
        step = np.zeros(n)
        for _ in range(n + 1):
            free = ~active
            step = np.zeros(n)
            if np.any(free):
                step[free] = _solve(F[np.ix_(free, free)], G[free],
                                    lam if st.algorithm == "levenberg-marquardt" else 0.0)
            out = ((th <= lo) & (step < 0)) | ((th >= hi) & (step > 0))
            if not np.any(out & ~active):
                break
            active |= out
        accepted = False
        halvings = 0
        trial = th
        Vt, Rt, cost_t = V, Rm, cost
        Yt, Jt = None, None
        for h in range(st.max_halvings + 1):
            trial = np.clip(th + step, lo, hi)
            try:
                # the first trial of an iteration is usually accepted: predict it with its Jacobian
                # (one batched simulation) rather than simulate it twice
                if h == 0:
                    Yt, Jt = predictor.predict_with_jacobian(trial)
                else:
                    Yt, Jt = predictor.predict(trial), None
                Vt = residuals(Yt)
                Rt = cov_of(Vt)
                cost_t = _cost(Vt, Rt, st.noise, inv(Rt) if st.noise == "fixed" else None)
            except EstimationError:
                cost_t = math.inf
            if np.isfinite(cost_t) and cost_t <= cost + 1e-12 * abs(cost):
                accepted = True
                break
            halvings += 1
            if st.algorithm == "levenberg-marquardt":
                lam *= 10.0
                free = ~active
                step = np.zeros(n)
                step[free] = _solve(F[np.ix_(free, free)], G[free], lam)
            else:
                step = 0.5 * step
        sig = np.sqrt(np.clip(np.diag(invert_information(F)[0]), 0.0, None))
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(sig > 0, np.abs(trial - th) / sig, 0.0)
        max_step = float(np.nanmax(rel)) if rel.size else 0.0
        if not accepted:
            history.append({"iteration": it, "cost": cost, "det_R": float(np.real(np.linalg.det(Rm))),
                            "max_step_sigma": 0.0, "halvings": halvings,
                            "lambda": lam if st.algorithm == "levenberg-marquardt" else math.nan,
                            "theta": th.tolist()})
            # no decrease along the Gauss–Newton direction: at a minimum to numerical precision
            converged = True
            message = f"no decrease of the cost after {st.max_halvings} step reductions: at the minimum"
            break
        if st.algorithm == "levenberg-marquardt" and halvings == 0:
            lam = max(lam / 10.0, 1e-12)
        if st.noise == "fixed":
            rel_change = abs(cost - cost_t) / max(abs(cost), 1e-300)
        else:  # cost = k N log det R (k = ½ real, 1 complex): det ratio = exp(Δcost / (k N))
            k_c = 1.0 if any(np.iscomplexobj(v) for v in Vt) else 0.5
            rel_change = abs(math.expm1((cost_t - cost) / (k_c * max(n_data, 1))))
        th = trial
        if Jt is None:
            Yt, Jt = predictor.predict_with_jacobian(th)
        Y, J, V, Rm, cost = Yt, Jt, Vt, Rt, cost_t
        history.append({"iteration": it, "cost": cost, "det_R": float(np.real(np.linalg.det(Rm))),
                        "max_step_sigma": max_step, "halvings": halvings,
                        "lambda": lam if st.algorithm == "levenberg-marquardt" else math.nan,
                        "theta": th.tolist()})
        small_change = small_change + 1 if rel_change < st.tol else 0
        if max_step < st.step_tol or small_change >= 2:
            converged = True
            message = (f"largest step {max_step:.2g} standard errors" if max_step < st.step_tol
                       else f"relative change of det R below {st.tol:g} twice")
            break
    Rinv = inv(Rm)
    F, _ = _information(J, V, Rinv)
    at_bounds = (th <= lo) | (th >= hi)
    cov = np.full((n, n), np.nan)
    keep = ~at_bounds
    if np.any(keep):
        sub, inv_notes = invert_information(F[np.ix_(keep, keep)], [nm for nm, k in zip(names, keep) if k])
        cov[np.ix_(keep, keep)] = sub
        notes += inv_notes
    cov_col = None
    if colored and not any(np.iscomplexobj(v) for v in V) and np.any(keep):
        Mmid = colored_middle([j[:, :, keep] for j in J], V, Rinv)
        sub = cov[np.ix_(keep, keep)]
        cov_col = np.full((n, n), np.nan)
        cov_col[np.ix_(keep, keep)] = sub @ Mmid @ sub
    if np.any(at_bounds):
        notes.append("on a bound (no standard error): " + ", ".join(nm for nm, b in zip(names, at_bounds) if b))
    if not converged:
        notes.append(f"the search did not converge in {st.max_iter} iterations")
        warnings.warn(notes[-1], ConvergenceWarning, stacklevel=2)
    for m in notes:
        if "identifiable" in m or "no information" in m:
            warnings.warn(m, IdentifiabilityWarning, stacklevel=2)
    return MLFit(th, cov, cov_col, F, Rm, Y, V, cost, tuple(history), converged, it, message,
                 tuple(bool(b) for b in at_bounds), n_data, tuple(notes))
