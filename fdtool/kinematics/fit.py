"""The output-error fit of the kinematic reconstruction and its identifiability check.

One job: Levenberg–Marquardt-damped Gauss–Newton with the noise covariance R
re-estimated each iteration (the maximum-likelihood estimator with unknown R,
Klein & Morelli 2006 §6.2), the information matrix and the covariances at the
solution (Cramér–Rao, coloured-residual, input noise), and the search for
parameters the data cannot determine.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ConvergenceWarning
from ..settings import CompatSettings
from .covariance import colored_middle, input_noise_cov
from .model import KinematicModel
from .parameters import DEG, INPUTS, OUTPUT_UNIT

#: smallest noise standard deviation assumed for an output, by unit (SI)
R_FLOOR = {"m/s": 0.01, "rad": 0.001 * DEG, "m": 0.01}


@dataclass(frozen=True)
class FitResult:
    """The output-error solution and its covariances (over the free parameters).

    Attributes
    ----------
    theta : numpy.ndarray
        All parameters (free and fixed), SI.
    M : numpy.ndarray
        Information matrix ``Σ Sᵀ R⁻¹ S`` (free × free).
    Mn : numpy.ndarray
        ``M`` normalised to unit diagonal.
    cov_crb, cov_colored, cov_input : numpy.ndarray
        Cramér–Rao bound ``M⁻¹``, coloured-residual covariance ``M⁻¹ Ω M⁻¹`` and the
        covariance caused by noise on the measured inputs.
    R : numpy.ndarray
        Output noise variances, SI².
    sensitivities : list of numpy.ndarray
        Per segment, dY/dθ (n_s, m, P) at the solution.
    info : dict
        ``iterations``, ``converged``, ``lags``, ``cost`` (log det R), ``noise_std``,
        ``input_noise_std``.
    """

    theta: np.ndarray
    M: np.ndarray
    Mn: np.ndarray
    cov_crb: np.ndarray
    cov_colored: np.ndarray
    cov_input: np.ndarray
    R: np.ndarray
    sensitivities: list[np.ndarray] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    def cov(self, cov_type: str) -> np.ndarray:
        """The covariance the intervals use: the CRB or the coloured one (``cov_type``), plus input noise."""
        return (self.cov_colored if cov_type == "colored" else self.cov_crb) + self.cov_input


def _information(model: KinematicModel, S: list[np.ndarray], E: list[np.ndarray], mask: list[np.ndarray],
                 rinv: np.ndarray, free: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Information matrix Σ Sᵀ R⁻¹ S and gradient Σ Sᵀ R⁻¹ e over the free parameters."""
    M = np.zeros((len(free), len(free)))
    gvec = np.zeros(len(free))
    for e, s, mk in zip(E, S, mask):
        A = s[:, :, free] * mk[:, :, None]
        Aw = A * rinv[None, :, None]
        M += np.einsum("nmi,nmj->ij", Aw, A, optimize=True)
        gvec += np.einsum("nmi,nm->i", Aw, np.where(mk, e, 0.0), optimize=True)
    return M, gvec


def _solve(M: np.ndarray, g: np.ndarray, lam: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Damped normal-equation step on the unit-diagonal scaling; returns (step, scaling d, normalised M)."""
    d = np.sqrt(np.maximum(np.diag(M), 1e-300))
    Mn = M / np.outer(d, d)
    return np.linalg.solve(Mn + lam * np.eye(len(g)), g / d) / d, d, Mn


def output_error_fit(model: KinematicModel, th: np.ndarray, free: list[int], mask: list[np.ndarray],
                     settings: CompatSettings) -> FitResult:
    """Levenberg–Marquardt-damped Gauss–Newton with R re-estimated each iteration.

    Parameters
    ----------
    model : KinematicModel
        The model and the measured outputs.
    th : numpy.ndarray
        Start values of all parameters (fixed ones keep theirs), SI.
    free : list of int
        Indices of the estimated parameters.
    mask : list of numpy.ndarray
        Per segment, (n_s, m) booleans: finite measured samples.
    settings : CompatSettings
        ``max_iter``, ``tol``, ``step_tol``.

    Returns
    -------
    FitResult
    """
    lam = 1e-3
    converged = False
    it = 0
    Y, S = model.jacobian(th, free)
    E = model.residuals(Y)
    floor = np.array([R_FLOOR[OUTPUT_UNIT[c]] for c in model.outputs]) ** 2

    def rhat(E: list[np.ndarray]) -> np.ndarray:
        num = sum(np.sum(np.where(mk, e, 0.0) ** 2, axis=0) for e, mk in zip(E, mask))
        den = sum(mk.sum(axis=0) for mk in mask)
        # a floor at the resolution of flight instrumentation: smoothed or derived channels can
        # be fitted almost exactly, and an R near zero would let one output dominate the fit
        return np.maximum(num / np.maximum(den, 1), floor)

    def cost(E: list[np.ndarray], rinv: np.ndarray) -> float:
        return float(sum(np.sum(np.where(mk, e, 0.0) ** 2 * rinv[None, :]) for e, mk in zip(E, mask)))

    R = rhat(E)
    ml_prev = float(np.sum(np.log(R)))
    step_ratio = float("inf")
    for it in range(1, settings.max_iter + 1):
        rinv = 1.0 / R
        M, gvec = _information(model, S, E, mask, rinv, free)
        try:
            gn, _, _ = _solve(M, gvec)
            se = np.sqrt(np.maximum(np.diag(np.linalg.inv(M)), 1e-300))
            if it > 1 and float(np.max(np.abs(gn) / se)) < settings.step_tol:
                # the undamped step from here (with R re-estimated at this point) is negligible
                step_ratio = float(np.max(np.abs(gn) / se))
                converged = True
                break
        except np.linalg.LinAlgError:
            pass
        J0 = cost(E, rinv)
        accepted = False
        for _ in range(30):
            try:
                delta, _, _ = _solve(M, gvec, lam)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            tn = th.copy()
            tn[free] += delta
            J1 = cost(model.residuals(model.predict(tn)), rinv)
            if np.isfinite(J1) and J1 <= J0:
                accepted = True
                lam = max(lam / 10, 1e-9)
                break
            lam *= 10
        if not accepted:
            break
        th = tn
        # step size relative to the current standard errors (CRB)
        try:
            se = np.sqrt(np.maximum(np.diag(np.linalg.inv(M)), 1e-300))
            step_ratio = float(np.max(np.abs(delta) / se))
        except np.linalg.LinAlgError:
            step_ratio = float("inf")
        Y, S = model.jacobian(th, free)
        E = model.residuals(Y)
        R_old = R
        R = rhat(E)
        ml = float(np.sum(np.log(R)))
        # Δ log det R is the relative change of the maximum-likelihood cost det R
        rel = abs(ml - ml_prev)
        ml_prev = ml
        dR = float(np.max(np.abs(R / R_old - 1.0)))
        # Klein & Morelli (2006) §6.2 / SIDPAC oe: small cost change, small R change, small steps;
        # a step far below the standard errors changes nothing that matters statistically
        if step_ratio < settings.step_tol or (rel < settings.tol and dR < 0.05
                                              and step_ratio < 25.0 * settings.step_tol):
            converged = True
            break
    if not converged:
        warnings.warn(f"compat: the output-error fit stopped after {it} iteration(s) without converging "
                      f"(last step {step_ratio:.3g} standard errors); estimates may be unreliable",
                      ConvergenceWarning, stacklevel=3)
    # information matrix and covariances at the solution
    rinv = 1.0 / R
    M, _ = _information(model, S, E, mask, rinv, free)
    d = np.sqrt(np.maximum(np.diag(M), 1e-300))
    Mn = M / np.outer(d, d)
    try:
        Minv = np.linalg.inv(Mn) / np.outer(d, d)
    except np.linalg.LinAlgError:
        Minv = np.linalg.pinv(Mn) / np.outer(d, d)
    Sm = [s * mk[:, :, None] for s, mk in zip(S, mask)]
    mid, lag = colored_middle(E, Sm, rinv, free, mask)
    cov_in, sig_in = input_noise_cov(model, th, free, Sm, Y, rinv, Minv, mask)
    info = {"iterations": it, "converged": converged, "lags": lag, "cost": float(np.sum(np.log(R))),
            "last_step_stderr": step_ratio,
            "noise_std": {c: float(math.sqrt(R[k])) for k, c in enumerate(model.outputs)},
            "input_noise_std": {c: float(v) for c, v in zip(INPUTS, sig_in)}}
    return FitResult(th, M, Mn, Minv, Minv @ mid @ Minv, cov_in, R, S, info)


def undetermined_parameters(model: KinematicModel, fit: FitResult, free: list[int], cov_type: str) -> dict[int, str]:
    """Free parameters the data cannot determine: no sensitivity, near-singular directions, huge σ.

    Returns
    -------
    dict of int to str
        Parameter index → reason.  Only the worst offender of the standard-error test is
        returned at a time (the fit is repeated without it).
    """
    params = model.params
    Mn = fit.Mn
    out: dict[int, str] = {}
    # no sensitivity at all
    diag = np.diag(fit.M)
    for i, j in enumerate(free):
        if not np.isfinite(diag[i]) or diag[i] <= 1e-20 * max(float(np.max(diag)), 1e-300):
            out[j] = "no output is sensitive to it"
    if out:
        return out
    lam, vec = np.linalg.eigh(Mn)
    if lam[0] < 1e-8 * lam[-1]:
        v = np.abs(vec[:, 0])
        big = [i for i in np.argsort(-v) if v[i] >= 0.3 * v.max()]
        inst = [i for i in big if params[free[i]].kind != "x0"]
        pick = inst[0] if inst else big[0]
        others = [params[free[i]].name for i in big if i != pick]
        out[free[pick]] = ("near-singular information matrix" +
                           (f", confounded with {', '.join(others)}" if others else ""))
        return out
    # the standard error that will be reported (output noise plus input noise) decides
    se = np.sqrt(np.maximum(np.diag(fit.cov(cov_type)), 0.0))
    for i, j in enumerate(free):
        p = params[j]
        if se[i] > p.limit:
            out[j] = f"standard error {se[i]:.3g} {p.unit} exceeds {p.limit:.3g} {p.unit}"
    if out:
        # drop one instrument parameter at a time (the worst), initial states stay
        worst = max(out, key=lambda j: se[free.index(j)] / params[j].limit)
        return {worst: out[worst]}
    return out
