"""Simulator truth as the fitted models see it, for the report's truth columns."""

from __future__ import annotations

from typing import Any, Iterable, Mapping

#: coefficients whose q derivative absorbs the α̇ derivative when the model has no α̇ term
_ALPHADOT_COEFS = ("CX", "CZ", "CL", "CD", "Cm")


def comparable_truth(truth: Mapping[str, Any] | None, fitted: Iterable[str]) -> dict[str, float]:
    """Truth derivatives to set beside the estimates of ``results``.

    Parameters
    ----------
    truth : mapping or None
        Content of a simulator ``<log>.truth.json``.
    fitted : iterable of str
        Names of the fitted parameters (they decide the α̇ folding).

    Returns
    -------
    dict
        The nondimensional ``derivatives`` (CL, CD, Cm and the lateral ones) by fdtool
        name.  Body-axis CX and CZ are not given a truth: the simulator is linear in wind
        axes, so a linear body-axis model has none that holds at finite amplitude
        (``benchmarks/README.md``, calibration).  Without an α̇ regressor, ``X_q`` is compared with
        ``X_q + X_alphadot``: in the short period α̇ ≈ q (both nondimensionalised with
        c̄/2V), so such a model estimates their sum.  Empty for a flight with a failure:
        its derivatives change at the failure time and one truth does not apply.
    """
    if not truth or truth.get("failures"):
        return {}
    d = {k: float(v) for k, v in (truth.get("derivatives") or {}).items()}
    fitted = set(fitted)
    for coef in _ALPHADOT_COEFS:
        ad = d.get(f"{coef}_alphadot")
        if ad and f"{coef}_q" in d and f"{coef}_alphadot" not in fitted:
            d[f"{coef}_q"] += ad
    return d
