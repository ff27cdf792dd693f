"""Simulator truth as the fitted models see it, for the report's truth columns."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterable, Mapping

#: coefficients whose q derivative absorbs the α̇ derivative when the model has no α̇ term
_ALPHADOT_COEFS = ("CX", "CZ", "CL", "CD", "Cm")

#: longitudinal and lateral-directional coefficients (for the model-structure notes)
_LON_COEFS = ("CX", "CZ", "CL", "CD", "Cm")
_LAT_COEFS = ("CY", "Cl", "Cn")


def comparable_truth(truth: Mapping[str, Any] | None, fitted: Iterable[str],
                     chord_m: float | None = None, body: bool = False) -> dict[str, float]:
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
        the Z row, only C_q + C_α̇ (α̇ ≈ q, the short-period approximation).  With ``body``, the
        truth file's ``derivatives_body`` (CX, CZ: the simulator linearised at trim, small
        perturbations) are added, folded the same way: the report shows them, marked as a
        small-perturbation reference; the accuracy tests leave them out.  Empty for a
        flight with a failure: its derivatives change at the failure time and one truth
        does not apply.
    """
    if not truth or truth.get("failures"):
        return {}
    d = {k: float(v) for k, v in (truth.get("derivatives") or {}).items()}
    if body:
        d.update({k: float(v) for k, v in (truth.get("derivatives_body") or {}).items()})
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


def truth_notes(truth: Mapping[str, Any] | None, fitted: Iterable[str]) -> dict[str, str]:
    """What each fitted derivative's model can and cannot see of the simulator's truth.

    One line per fitted nondimensional derivative (``C*_x``; intercepts get none), for the
    report's truth column: ``visible`` when the simulated aerodynamics of that coefficient are
    linear in the model's regressors, otherwise what the truth beside it contains or why it
    has none.  The reasons, measured on the bundled sample designs
    (``benchmarks/coverage.py``, ``docs/truth.md``):

    * **α̇ folded**: the model has no α̇ term but the simulator has C_α̇; the truth given is
      :func:`comparable_truth`'s, the α̇ derivative folded through the α̇ equation.
    * **truth linearised at trim (body axes)**: CX, CZ of the nonlinear simulator, which is
      linear in wind axes (CL, CD): the truth beside them is the body-axis linearisation at trim
      (``derivatives_body``), and the coefficients also carry ΔCL·Δα products.
    * **airspeed not modelled**: the simulator has C_u ≠ 0 and the model no ``u`` regressor;
      the C_u û term is unmodelled (small on short maneuvers, not on long segments).
    * **gust roll rate not measured**: with turbulence the aerodynamics see p − p_g and the
      log only p; every derivative of a model with a ``p`` regressor is biased by that
      unmeasured process noise (a filter-error method would be needed).
    * **post-failure**: a failure flight; its truth is the post-failure derivatives.

    Parameters
    ----------
    truth : mapping or None
        Content of a simulator ``<log>.truth.json``.
    fitted : iterable of str
        Names of the fitted parameters.

    Returns
    -------
    dict
        Parameter name -> note (empty without a truth).
    """
    if not truth:
        return {}
    d = truth.get("derivatives") or {}
    fitted = [str(n) for n in fitted]
    names = set(fitted)
    nonlinear = truth.get("fidelity") == "nonlinear"
    turbulent = bool(truth.get("turbulence"))
    failed = bool(truth.get("failures"))
    out: dict[str, str] = {}
    for name in fitted:
        coef, _, reg = name.partition("_")
        if not reg or reg == "0" or reg.startswith("0_") or coef not in _LON_COEFS + _LAT_COEFS:
            continue
        regs = {n.partition("_")[2] for n in names if n.startswith(coef + "_")}
        notes = []
        if coef in ("CX", "CZ") and nonlinear:
            notes.append("truth linearised at trim: the simulator is linear in wind axes (CL, CD), so its "
                         "body-axis CX, CZ also carry dCL*dalpha products the model cannot see")
        if coef in _LON_COEFS and float(d.get(f"{coef}_alphadot", 0.0) or 0.0) and "alphadot" not in regs \
                and coef not in ("CX", "CZ"):
            notes.append(f"alphadot folded: truth includes {coef}_alphadot through the alphadot equation")
        if coef in _LON_COEFS and float(d.get(f"{coef}_u", 0.0) or 0.0) and "u" not in regs:
            notes.append(f"airspeed not modelled: {coef}_u = {float(d[f'{coef}_u']):.3g} with no u regressor")
        if coef in _LAT_COEFS and turbulent and "p" in regs:
            notes.append("gust roll rate not measured: the aerodynamics see p - p_g, the log p "
                         "(process noise a regression cannot see)")
        if failed:
            notes.append("post-failure derivatives")
        out[name] = "; ".join(notes) if notes else "visible: linear in the model's regressors"
    return out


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
