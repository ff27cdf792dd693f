"""Simulator truth as the fitted models see it, for the report's truth columns."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable, Mapping

#: coefficients whose q derivative absorbs the α̇ derivative when the model has no α̇ term
_ALPHADOT_COEFS = ("CX", "CZ", "CL", "CD", "Cm")


def comparable_truth(truth: Mapping[str, Any] | None, fitted: Iterable[str],
                     chord_m: float | None = None) -> dict[str, float]:
    """Truth derivatives to set beside the estimates of ``results``.

    Parameters
    ----------
    truth : mapping or None
        Content of a simulator ``<log>.truth.json``.
    fitted : iterable of str
        Names of the fitted parameters (they decide the α̇ folding).
    chord_m : float, optional
        Mean aerodynamic chord of the aircraft config, m: with it (and the truth's
        dimensional α̇ row and airspeed) the α̇ derivative is folded through the whole
        α̇ equation, not only into the q derivative.

    Returns
    -------
    dict
        The nondimensional ``derivatives`` (CL, CD, Cm and the lateral ones) by fdtool
        name.  Body-axis CX and CZ are not given a truth: the simulator is linear in wind
        axes, so a linear body-axis model has none that holds at finite amplitude
        (``benchmarks/README.md``, calibration).  A model without an α̇ regressor
        estimates C_α̇ folded into its other derivatives: α̇ = Z_α α + Z_q q + Z_δ δ + …
        (the truth's ``dimensional`` Z row, 1/s), so C_x gains C_α̇ (c̄/2V) Z_x for each
        fitted regressor x and C_q gains C_α̇ Z_q (q̂ is q c̄/2V).  Without ``chord_m`` or
        the Z row, only C_q + C_α̇ (α̇ ≈ q, the short-period approximation).  Empty for a
        flight with a failure: its derivatives change at the failure time and one truth
        does not apply.
    """
    if not truth or truth.get("failures"):
        return {}
    d = {k: float(v) for k, v in (truth.get("derivatives") or {}).items()}
    fitted = set(fitted)
    dim = truth.get("dimensional") or {}
    v = (truth.get("flight_condition") or {}).get("V_mps")
    full = bool(chord_m and v and "Z_alpha" in dim and "Z_q" in dim)
    for coef in _ALPHADOT_COEFS:
        ad = d.get(f"{coef}_alphadot")
        if not ad or f"{coef}_alphadot" in fitted:
            continue
        if not full:
            if f"{coef}_q" in d:
                d[f"{coef}_q"] += ad
            continue
        k = float(chord_m) / (2.0 * float(v))  # type: ignore[arg-type]
        for name in fitted:
            if not name.startswith(coef + "_") or name not in d:
                continue
            reg = name[len(coef) + 1:]
            if reg == "q":
                d[name] += ad * float(dim["Z_q"])
            elif f"Z_{reg}" in dim:
                d[name] += ad * k * float(dim[f"Z_{reg}"])
    return d


def load_truth(log_path: str | Path) -> dict | None:
    """The simulator's ``<log>.truth.json`` beside a log, when there is one (None otherwise, or unreadable)."""
    p = Path(str(log_path) + ".truth.json")
    if not p.exists():
        return None
    try:
        d = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    return d if isinstance(d, dict) else None
