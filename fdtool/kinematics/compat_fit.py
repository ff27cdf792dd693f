"""The output-error fit of the kinematic reconstruction and its identifiability check.

One job: Levenberg–Marquardt-damped Gauss–Newton with the noise covariance R
re-estimated each iteration, the information matrix and covariances
(Cramér–Rao, coloured-residual, input noise) at the solution, and the search for
parameters the data cannot determine.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from ..errors import ConvergenceWarning
from ..settings import CompatSettings
from .compat_model import _Model
from .compat_setup import _DEG, _OUT_UNIT, INPUTS
from .covariance import colored_middle, input_noise_cov

#: smallest noise standard deviation assumed for an output, by unit (SI)
_R_FLOOR = {"m/s": 0.01, "rad": 0.001 * _DEG, "m": 0.01}


def _fit(model: _Model, th: np.ndarray, free: list[int], mask: list[np.ndarray],
         settings: CompatSettings) -> dict[str, Any]:
    """Levenberg–Marquardt-damped Gauss–Newton with R re-estimated each iteration."""
    lam = 1e-3
    converged = False
    it = 0
    Y, S = model.jacobian(th, free)
    E = model.residuals(Y)

    floor = np.array([_R_FLOOR[_OUT_UNIT[c]] for c in model.outputs]) ** 2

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
        M = np.zeros((len(free), len(free)))
        gvec = np.zeros(len(free))
        for e, s, mk in zip(E, S, mask):
            A = s[:, :, free] * mk[:, :, None]
            Aw = A * rinv[None, :, None]
            M += np.einsum("nmi,nmj->ij", Aw, A, optimize=True)
            gvec += np.einsum("nmi,nm->i", Aw, np.where(mk, e, 0.0), optimize=True)
        J0 = cost(E, rinv)
        d = np.sqrt(np.maximum(np.diag(M), 1e-300))
        Mn = M / np.outer(d, d)
        gn = gvec / d
        accepted = False
        for _ in range(30):
            try:
                dn = np.linalg.solve(Mn + lam * np.eye(len(free)), gn)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            delta = dn / d
            tn = th.copy()
            tn[free] += delta
            Yn = model.predict(tn)
            En = model.residuals(Yn)
            J1 = cost(En, rinv)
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
            cov = np.linalg.inv(M)
            se = np.sqrt(np.maximum(np.diag(cov), 1e-300))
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
        if step_ratio < 1e-2 or (rel < settings.tol and dR < 0.05 and step_ratio < 0.25):
            converged = True
            break
    if not converged:
        warnings.warn(f"compat: the output-error fit stopped after {it} iteration(s) without converging "
                      f"(last step {step_ratio:.3g} standard errors); estimates may be unreliable",
                      ConvergenceWarning, stacklevel=3)
    # information matrix and covariances at the solution
    rinv = 1.0 / R
    M = np.zeros((len(free), len(free)))
    for s, mk in zip(S, mask):
        A = s[:, :, free] * mk[:, :, None]
        M += np.einsum("nmi,nmj->ij", A * rinv[None, :, None], A, optimize=True)
    d = np.sqrt(np.maximum(np.diag(M), 1e-300))
    Mn = M / np.outer(d, d)
    try:
        Minv = np.linalg.inv(Mn) / np.outer(d, d)
    except np.linalg.LinAlgError:
        Minv = np.linalg.pinv(Mn) / np.outer(d, d)
    Sm = [s * mk[:, :, None] for s, mk in zip(S, mask)]
    mid, lag = colored_middle(E, Sm, rinv, free, mask)
    cov_c = Minv @ mid @ Minv
    cov_in, sig_in = input_noise_cov(model, th, free, Sm, Y, rinv, Minv, mask)
    return {"theta": th, "M": M, "Mn": Mn, "d": d, "cov_crb": Minv, "cov_colored": cov_c, "cov_input": cov_in,
            "R": R,
            "info": {"iterations": it, "converged": converged, "lags": lag, "cost": float(np.sum(np.log(R))),
                     "noise_std": {c: float(math.sqrt(R[k])) for k, c in enumerate(model.outputs)},
                     "input_noise_std": {c: float(v) for c, v in zip(INPUTS, sig_in)}}}


def _undetermined(model: _Model, fit: dict[str, Any], free: list[int], cov_type: str) -> dict[int, str]:
    """Free parameters the data cannot determine: near-singular directions, huge σ, no sensitivity."""
    params = model.params
    Mn = fit["Mn"]
    out: dict[int, str] = {}
    # no sensitivity at all
    diag = np.diag(fit["M"])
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
    cov = (fit["cov_colored"] if cov_type == "colored" else fit["cov_crb"]) + fit["cov_input"]
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    for i, j in enumerate(free):
        p = params[j]
        if se[i] > p.limit:
            out[j] = f"standard error {se[i]:.3g} {p.unit} exceeds {p.limit:.3g} {p.unit}"
    if out:
        # drop one instrument parameter at a time (the worst), initial states stay
        worst = max(out, key=lambda j: se[free.index(j)] / params[j].limit)
        return {worst: out[worst]}
    return out
