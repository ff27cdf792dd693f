"""The evidence behind each model of a flight report, as plain values for the templates.

Per model and method: the derivatives against a reference (simulator truth, else the aircraft
config's prior ``[aero]``) with z = (estimate − reference)/σ and the error in %, the correlation
matrix of the estimates, the residual whiteness, the two methods' agreement, the dimensional
derivatives; per method the modal characteristics of the identified model (short period, Dutch
roll, roll, spiral) beside those of the reference.  Human labels with units for the keys the
tables show.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from ..estimation.diagnostics import residual_whiteness
from ..estimation.modes import FlightCondition, dimensional_derivatives, modal_characteristics
from ..estimation.results import is_bias_parameter

#: Greek and subscript forms of the regressor names
_SYMBOLS = {"alpha": "α", "beta": "β", "de": "δe", "da": "δa", "dr": "δr", "dstab": "δstab", "alphadot": "α̇",
            "de_left": "δe,left", "de_right": "δe,right", "p": "p̂", "q": "q̂", "r": "r̂", "0": "0"}

#: labels of the summary's flight-condition keys
CONDITION_LABELS = {"V_mps": "Mean airspeed V over the maneuvers [m/s]",
                    "alpha_deg": "Mean angle of attack α over the maneuvers [deg]",
                    "altitude_m": "Mean altitude h over the maneuvers [m]",
                    "mach": "Mean Mach number over the maneuvers", "qbar_pa": "Mean dynamic pressure q̄ over the maneuvers [Pa]"}

#: labels of the fit statistics
FIT_LABELS = {"r2": "R²", "s": "fit error s", "pse": "predicted squared error (PSE)",
              "condition_number": "condition number of the regressors", "n": "data points N",
              "dof": "N − n (data points less parameters)"}

#: units of the dimensional derivatives by row and regressor kind (angle, rate, control)
_DIM_UNITS = {("Z", "angle"): "1/s", ("Z", "rate"): "—", ("Z", "control"): "1/s",
              ("Y", "angle"): "1/s", ("Y", "rate"): "—", ("Y", "control"): "1/s",
              ("M", "angle"): "1/s²", ("M", "rate"): "1/s", ("M", "control"): "1/s²",
              ("L", "angle"): "1/s²", ("L", "rate"): "1/s", ("L", "control"): "1/s²",
              ("N", "angle"): "1/s²", ("N", "rate"): "1/s", ("N", "control"): "1/s²"}
#: the row of the dimensional derivatives each coefficient model gives
MODEL_ROWS = {"CZ": "Z", "CL": "Z", "Cm": "M", "CY": "Y", "Cl": "L", "Cn": "N"}


def label(name: str, unit: str = "") -> str:
    """``Cm_alpha`` -> ``Cm_α [1/rad]``: the symbol form with its unit."""
    coef, _, reg = name.partition("_")
    sym = _SYMBOLS.get(reg, reg)
    text = f"{coef}_{sym}" if reg else coef
    return f"{text} [{unit}]" if unit else text


def reference_values(truth: Mapping[str, float] | None, aircraft: Any) -> tuple[dict[str, float], str]:
    """The values the estimates are compared with: the simulator's truth, else the config's prior
    ``[aero]`` (``"truth"``, ``"prior"`` or ``""`` for none)."""
    if truth:
        return dict(truth), "truth"
    aero = {k: float(v) for k, v in (getattr(aircraft, "aero", None) or {}).items()
            if isinstance(v, (int, float)) and math.isfinite(float(v))}
    return aero, ("prior" if aero else "")


def derivative_evidence(result: Any, reference: Mapping[str, float]) -> list[dict[str, Any]]:
    """Per parameter: label, value, σ, interval, relative σ, reference, z and error %."""
    t = result.table
    ci = t.conf_int() if len(t) else np.zeros((0, 2))
    rows = []
    for i, n in enumerate(t.names):
        v, se = float(t.values[i]), float(t.stderr[i])
        ref = reference.get(n)
        unit = t.units[i] if t.units else ""
        row = {"parameter": n, "label": label(n, unit), "value": v, "stderr": se,
               "stderr_conventional": float(t.stderr_conventional[i]), "ci_low": float(ci[i, 0]),
               "ci_high": float(ci[i, 1]), "unit": unit, "rel": abs(se / v) if v else float("inf"),
               "bias": is_bias_parameter(n), "reference": ref,
               "z": (v - ref) / se if ref is not None and se > 0 else None,
               "error_pct": 100.0 * (v - ref) / abs(ref) if ref else None,
               "covered": None if ref is None else bool(ci[i, 0] <= float(ref) <= ci[i, 1])}
        row["poor"] = row["rel"] > 0.3 and not row["bias"]
        rows.append(row)
    return rows


def correlation_matrix(result: Any) -> dict[str, Any]:
    """The correlation matrix of the estimates (biases left out), with labels."""
    t = result.table
    keep = [i for i, n in enumerate(t.names) if not is_bias_parameter(n)]
    if not keep:
        return {"labels": [], "rows": []}
    c = np.asarray(t.correlation)[np.ix_(keep, keep)]
    labels = [label(t.names[i]) for i in keep]
    return {"labels": labels, "rows": [{"label": labels[a], "values": [float(x) for x in c[a]]}
                                       for a in range(len(keep))]}


def whiteness_evidence(result: Any) -> dict[str, Any] | None:
    """Residual whiteness of a time-domain fit: per maneuver N, bound, largest |ρ| at 0.2-1 s; the fraction outside."""
    if result.method != "ee" or result.residuals is None or result.time is None or len(result.time) < 2:
        return None
    t = np.asarray(result.time, dtype=float)
    w = residual_whiteness(result.residuals, list(result.segment_slices), float(np.median(np.diff(t))))
    sel = (w.lags_s >= 0.2 - 1e-12) & (w.lags_s <= 1.0 + 1e-12)
    slices = list(result.segment_slices) or [(0, len(t))]
    per = [{"t_start": float(t[a]), "t_end": float(t[b - 1]), "n": int(b - a), "bound": bd,
            "max_rho": float(np.nanmax(np.abs(rho[sel]))) if sel.any() else float("nan"),
            "outside": float(np.mean(np.abs(rho[sel]) > bd)) if sel.any() else float("nan")}
           for (a, b), rho, bd in zip(slices, w.acf, w.bounds)]
    return {"fraction_outside": w.fraction_outside, "maneuvers": per}


def agreement_rows(result: Any) -> list[dict[str, Any]]:
    """The ee/fd agreement of a result's parameters (empty with one method)."""
    ag = result.agreement or {}
    rows = []
    for n, a in (ag.get("parameters") or {}).items():
        sig = float(a.get("combined_stderr", float("nan")))
        d = float(a.get("difference", float("nan")))
        rows.append({"parameter": n, "label": label(n), "difference": d, "combined_stderr": sig,
                     "ratio": abs(d) / sig if sig > 0 else float("nan"), "agrees": bool(a.get("agrees", True))})
    return rows


def flight_condition(summary: Mapping[str, Any], aircraft: Any) -> FlightCondition | None:
    """The condition the maneuvers were flown at (mean airspeed, dynamic pressure, α) for the modes."""
    from ..atmosphere import density

    cond = summary.get("condition") or {}
    V = cond.get("V_mps")
    if not V or not V > 0:
        return None
    qbar = cond.get("qbar_pa")
    if not qbar or not qbar > 0:
        fc = getattr(aircraft, "flight_condition", None) or {}
        rho = fc.get("rho_kgm3") or float(density(float(cond.get("altitude_m", fc.get("altitude_m", 0.0)) or 0.0)))
        qbar = 0.5 * float(rho) * float(V) ** 2
    a = math.radians(float(cond.get("alpha_deg", 0.0) or 0.0))
    return FlightCondition(float(V), float(qbar), a, a)  # θ₀ = α₀: level flight


def _aircraft_kw(aircraft: Any) -> dict[str, float]:
    return {"wing_area_m2": aircraft.wing_area_m2, "span_m": aircraft.span_m, "chord_m": aircraft.chord_m,
            "mass_kg": aircraft.mass_kg, "Ixx_kgm2": aircraft.Ixx_kgm2, "Iyy_kgm2": aircraft.Iyy_kgm2,
            "Izz_kgm2": aircraft.Izz_kgm2, "Ixz_kgm2": aircraft.Ixz_kgm2 or 0.0}


def _dim_unit(name: str) -> str:
    row, _, reg = name.partition("_")
    kind = "rate" if reg in ("p", "q", "r") else "angle" if reg in ("alpha", "beta") else "control"
    return _DIM_UNITS.get((row, kind), "")


def dimensional_rows(results: Sequence[Any], model: str, cond: FlightCondition | None,
                     aircraft: Any) -> list[dict[str, Any]]:
    """The dimensional derivatives of ``model`` (its row: Z, M, Y, L′ or N′) per method, with σ.

    σ: each nondimensional σ through the (linear) conversion, in quadrature; L′ and N′ mix the
    Cl and Cn fits, taken as independent.
    """
    row = MODEL_ROWS.get(model)
    if row is None or cond is None:
        return []
    out = []
    for method in sorted({r.method for r in results}):
        same = [r for r in results if r.method == method]
        vals = {n: float(r.table.values[i]) for r in same for i, n in enumerate(r.table.names)
                if not is_bias_parameter(n)}
        ses = {n: float(r.table.stderr[i]) for r in same for i, n in enumerate(r.table.names)
               if not is_bias_parameter(n)}
        kw = _aircraft_kw(aircraft)
        try:
            base = dimensional_derivatives(vals, cond, **kw)
        except ValueError:
            return []
        var = {k: 0.0 for k in base}
        for n, se in ses.items():
            if not (se > 0 and math.isfinite(se)):
                continue
            bumped = dimensional_derivatives({**vals, n: vals[n] + se}, cond, **kw)
            for k in var:
                var[k] += (bumped.get(k, base[k]) - base[k]) ** 2
        own = [r for r in same if r.model == model]
        if not own:
            continue
        regs = [n.partition("_")[2] for n in own[0].table.names if not is_bias_parameter(n)]
        for reg in regs:
            k = f"{row}_{reg}"
            if k in base:
                prime = "′" if row in ("L", "N") else ""
                out.append({"method": method, "name": k, "label": f"{row}{prime}_{_SYMBOLS.get(reg, reg).rstrip('̂')}",
                            "value": base[k], "stderr": math.sqrt(var[k]), "unit": _dim_unit(k)})
    return out


def mode_rows(results: Sequence[Any], reference: Mapping[str, float], ref_kind: str, cond: FlightCondition | None,
              aircraft: Any) -> list[dict[str, Any]]:
    """Modal characteristics per method (and of the reference): mode, ω_n, ζ, period, time constant."""
    if cond is None:
        return []
    kw = _aircraft_kw(aircraft)
    sources: list[tuple[str, dict[str, float]]] = []
    for method in sorted({r.method for r in results}):
        vals = {n: float(r.table.values[i]) for r in results if r.method == method
                for i, n in enumerate(r.table.names) if not is_bias_parameter(n)}
        sources.append((f"identified ({method})", vals))
    fitted = {n for r in results for n in r.table.names}
    if reference:
        # the reference's modes from the same terms the models have (a fair comparison)
        sources.append((ref_kind, {n: v for n, v in reference.items() if n in fitted}))
    out = []
    for source, vals in sources:
        try:
            modes = modal_characteristics(vals, cond, **kw)
        except (ValueError, np.linalg.LinAlgError):
            continue
        for m in modes:
            out.append({"source": source, "mode": m.name, "frequency_radps": m.frequency_radps,
                        "damping": m.damping, "period_s": m.period_s, "time_constant_s": m.time_constant_s,
                        "stable": m.stable})
    return out


__all__ = ["CONDITION_LABELS", "FIT_LABELS", "MODEL_ROWS", "agreement_rows", "correlation_matrix",
           "derivative_evidence", "dimensional_rows", "flight_condition", "label", "mode_rows", "reference_values",
           "whiteness_evidence"]
