"""Residual statistics of the kinematic reconstruction, and why a corrected σ exceeds the Cramér–Rao bound.

One job: describe the output residuals (level, colour, structure) and, for every
parameter whose reported standard error is more than :data:`RATIO_LIMIT` times its
Cramér–Rao bound, say why with the evidence:

* **residual colour** — the residuals the parameter's information comes from are
  correlated over many samples (lag-1 autocorrelation, correlation time, and the
  variance inflation ``N/N_eff`` of a mean of such residuals), so the white-residual
  bound is optimistic;
* **model error** — a large part of those residuals follows known signals (the
  measured rates and accelerations, the output's own rate, a time trend): the
  kinematic model or the sensor model lacks a term;
* **input noise** — the noise of the measured rates and accelerations, which output
  error treats as exact, integrated by the model.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .covariance import correlation_lag, first_crossing
from .parameters import INPUTS

#: a reported σ this many times the Cramér–Rao bound gets an explanation
RATIO_LIMIT = 3.0
#: share of residual variance explained by known signals above which the residual is called model error
MODEL_ERROR_R2 = 0.3


def colour(e: np.ndarray, dt: float) -> dict[str, float]:
    """Colour of one residual series.

    Parameters
    ----------
    e : array, shape (n,)
        Residuals (finite samples of one segment, in time order).
    dt : float
        Sample interval, s.

    Returns
    -------
    dict
        ``lag1_autocorrelation``; ``correlation_time_s`` (first lag inside ±2/√n);
        ``n_over_neff``: the Bartlett-tapered sum Σ ρ(τ)(1 − |τ|/(L+1)) over
        |τ| ≤ L (:func:`~fdtool.kinematics.covariance.correlation_lag`), by which the
        variance of a mean of these residuals exceeds the white-noise value.
    """
    e = np.asarray(e, dtype=float)
    n = e.size
    if n < 4 or not np.any(e != e[0]):
        return {"lag1_autocorrelation": 0.0, "correlation_time_s": 0.0, "n_over_neff": 1.0}
    ec = e - e.mean()
    c0 = float(np.dot(ec, ec)) / n
    L = correlation_lag(ec[:, None])
    rho = np.array([float(np.dot(ec[: n - k], ec[k:])) / n / c0 for k in range(L + 1)])
    taper = 1.0 - np.arange(L + 1) / (L + 1)
    infl = float(rho[0] + 2.0 * np.sum(rho[1:] * taper[1:]))
    return {"lag1_autocorrelation": float(rho[1]) if L >= 1 else 0.0,
            "correlation_time_s": float(first_crossing(ec) * dt),
            "n_over_neff": max(infl, 1.0 / n)}


def explained_share(e: np.ndarray, signals: dict[str, np.ndarray]) -> tuple[float, list[str]]:
    """Share of the residual variance a least-squares fit on known signals explains.

    Parameters
    ----------
    e : array, shape (n,)
        Residuals.
    signals : dict of str to array (n,)
        Candidate signals (a constant is always included).

    Returns
    -------
    r2 : float
        Coefficient of determination of the joint fit (0..1).
    names : list of str
        Signals whose standardised coefficients carry most of the fit (those above a
        third of the largest), largest first.
    """
    names = [k for k, v in signals.items() if np.std(v) > 0]
    if not names or e.size < len(names) + 5:
        return 0.0, []
    X = np.column_stack([(signals[k] - np.mean(signals[k])) / np.std(signals[k]) for k in names])
    ec = e - e.mean()
    tot = float(np.dot(ec, ec))
    if tot <= 0:
        return 0.0, []
    coef, *_ = np.linalg.lstsq(X, ec, rcond=None)
    r2 = max(0.0, 1.0 - float(np.sum((ec - X @ coef) ** 2)) / tot)
    mag = np.abs(coef)
    order = [names[i] for i in np.argsort(-mag) if mag[i] >= mag.max() / 3.0]
    return r2, order


def residual_statistics(model: Any, E: list[np.ndarray], mask: list[np.ndarray],
                        units: dict[str, str]) -> dict[str, dict[str, Any]]:
    """Per output: rms, mean, std, count, unit, colour (:func:`colour`, averaged over segments) and structure.

    ``explained_r2`` / ``explained_by`` come from :func:`explained_share` on the measured
    rates and specific forces, the output's own rate and a time trend.
    """
    out: dict[str, dict[str, Any]] = {}
    for k, c in enumerate(model.outputs):
        e_all = np.concatenate([ee[mk[:, k], k] for ee, mk in zip(E, mask)])
        cols, r2s, weights, expl = [], [], [], []
        for s, (ee, mk) in enumerate(zip(E, mask)):
            good = mk[:, k]
            if good.sum() < 10:
                continue
            i0, i1 = model.segs[s]
            e = ee[good, k]
            cols.append(colour(e, model.dt))
            sig = {name: model.pqr[j, i0:i1][good] for j, name in enumerate(("p", "q", "r"))}
            sig.update({name: model.acc[j, i0:i1][good] for j, name in enumerate(("ax", "ay", "az"))})
            sig["t"] = model.t[i0:i1][good]
            z = model.Z[i0:i1, k]
            sig[f"d{c}/dt"] = np.gradient(z, model.dt)[good]
            r2, names = explained_share(e, sig)
            r2s.append(r2)
            expl.append(names)
            weights.append(e.size)
        w = np.asarray(weights, dtype=float) / max(sum(weights), 1)
        avg = {key: float(np.sum(w * np.array([cc[key] for cc in cols]))) if cols else 0.0
               for key in ("lag1_autocorrelation", "correlation_time_s", "n_over_neff")}
        best = int(np.argmax(r2s)) if r2s else -1
        out[c] = {"rms": float(np.sqrt(np.mean(e_all ** 2))), "mean": float(np.mean(e_all)),
                  "std": float(np.std(e_all)), "n": int(e_all.size), "unit": units[c], **avg,
                  "explained_r2": float(np.sum(w * np.array(r2s))) if r2s else 0.0,
                  "explained_by": expl[best] if best >= 0 else []}
    return out


def information_shares(S: list[np.ndarray], mask: list[np.ndarray], R: np.ndarray, j: int) -> np.ndarray:
    """Share of parameter j's Fisher information that each output contributes (sums to 1)."""
    tot = np.zeros(R.size)
    for s, mk in zip(S, mask):
        tot += np.sum((s[:, :, j] * mk) ** 2, axis=0) / R
    return tot / max(float(tot.sum()), 1e-300)


def explain_ratio(name: str, se: float, se_crb: float, var_colored: float, var_input: float,
                  cov_type: str, shares: np.ndarray, outputs: list[str], stats: dict[str, dict[str, Any]],
                  input_sigma: dict[str, float]) -> str:
    """Why the reported σ of ``name`` is ``se / se_crb`` times its Cramér–Rao bound (one sentence).

    Parameters
    ----------
    name : str
        Parameter.
    se, se_crb : float
        Reported standard error and Cramér–Rao bound.
    var_colored, var_input : float
        Variance from the residuals (coloured-corrected, or the CRB with
        ``cov_type = "conventional"``) and from input noise.
    cov_type : str
        ``colored`` or ``conventional``.
    shares : array
        :func:`information_shares` of the parameter, per output.
    outputs : list of str
        Output names.
    stats : dict
        :func:`residual_statistics`.
    input_sigma : dict
        White-noise σ of each input (SI).

    Returns
    -------
    str
    """
    ratio = se / se_crb if se_crb > 0 else math.inf
    head = f"{name}: stderr is {ratio:.3g}x the Cramer-Rao bound"
    if var_input >= var_colored or cov_type == "conventional":
        noisy = ", ".join(f"{c} {input_sigma[c]:.2g}" for c in INPUTS if input_sigma.get(c, 0.0) > 0)
        return (f"{head} because of noise on the measured inputs ({noisy}, SI), which output error treats "
                f"as exact and the model integrates (input-noise sigma {math.sqrt(var_input):.3g})")
    k = int(np.argmax(shares))
    c = outputs[k]
    st = stats[c]
    evidence = (f"residuals of {c} ({100 * shares[k]:.0f} % of its information) have lag-1 autocorrelation "
                f"{st['lag1_autocorrelation']:.2f}, stay correlated for {st['correlation_time_s']:.2g} s and "
                f"inflate the variance of a mean {st['n_over_neff']:.3g}-fold")
    if st["explained_r2"] >= MODEL_ERROR_R2:
        by = ", ".join(st["explained_by"]) or "known signals"
        return (f"{head}: model error - {100 * st['explained_r2']:.0f} % of the {c} residual follows {by} "
                f"(a term the kinematic or sensor model lacks); {evidence}")
    return (f"{head}: residual colour (turbulence, sensor dynamics or small unmodelled terms; "
            f"only {100 * st['explained_r2']:.0f} % follows the inputs or a trend); {evidence}")
