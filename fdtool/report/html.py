"""The HTML reports: one self-contained ``report.html`` per flight, and a campaign page.

Jinja2 templates in ``fdtool/report/templates/`` with autoescaping; figures are
embedded as base64 PNGs and the style sheet is inline, so the file opens in any
browser offline and can be mailed as one attachment.
"""

from __future__ import annotations

import datetime as _dt
import math
from typing import Any, Mapping, Sequence

import numpy as np

from ..estimation.results import is_bias_parameter
from ..version import __version__
from .tables import MAX_BIAS_ROWS


def jinja_environment():  # -> jinja2.Environment
    """The Jinja2 environment of fdtool's report templates (autoescaping, strict undefined, the number filters)."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("fdtool.report", "templates"),
        autoescape=jinja2.select_autoescape(["html"]),
        undefined=jinja2.StrictUndefined,  # a missing context key is a bug, not an empty cell
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["num"] = fmt_num
    env.filters["yesno"] = fmt_yesno
    return env


def fmt_num(v: Any, digits: int = 4) -> str:
    """A number for a table cell: ``digits`` significant figures, '—' for missing/NaN."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        return "—" if v in (None, "") else str(v)
    if not math.isfinite(f):
        return "—"
    return f"{f:.{digits}g}"


def fmt_yesno(v: Any) -> str:
    """``yes`` / ``no`` for a flag (numpy booleans included), '—' when unknown."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return "yes" if bool(v) else "no"


def _start_time(ns: Any) -> str:
    try:
        return _dt.datetime.fromtimestamp(int(ns) / 1e9, tz=_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    except (TypeError, ValueError, OverflowError, OSError):
        return "not recorded"


def derivative_rows(results: Sequence[Any], truth: Mapping[str, float] | None = None,
                    notes: Mapping[str, str] | None = None) -> list[dict[str, Any]]:
    """Rows of the report's derivative tables (one per model, method and parameter).

    Adds the relative standard error and, when a truth is known (simulated flights),
    the truth, whether the interval covers it and ``truth_note``: what the model can and
    cannot see of that truth (:func:`fdtool.report.truth.truth_notes`, given as ``notes``).
    """
    rows = []
    for r in results:
        t = r.table
        ci = t.conf_int() if len(t) else np.zeros((0, 2))
        for i, n in enumerate(t.names):
            v, se = float(t.values[i]), float(t.stderr[i])
            tv = (truth or {}).get(n)
            row = {
                "model": r.model, "method": r.method, "parameter": n, "value": v, "stderr": se,
                "stderr_conventional": float(t.stderr_conventional[i]), "ci_low": float(ci[i, 0]),
                "ci_high": float(ci[i, 1]), "unit": t.units[i] if t.units else "",
                "rel": abs(se / v) if v else float("inf"),
                "truth": tv,
                "truth_note": (notes or {}).get(n, ""),
                "covered": (None if tv is None else bool(ci[i, 0] <= float(tv) <= ci[i, 1])),
            }
            row["bias"] = is_bias_parameter(n)
            # a bias near zero has a large relative σ without being poorly determined
            row["poor"] = row["rel"] > 0.3 and not row["bias"]
            rows.append(row)
    return rows


def _model_sections(outcome: Any, aircraft: Any, reference: Mapping[str, float], ref_kind: str,
                    figures: Sequence[Any], notes: Mapping[str, str] | None = None) -> list[dict[str, Any]]:
    """One section per model: each method's table, fit, correlations, whiteness, findings; the
    agreement table, dimensional derivatives and the model's own figures.  ``notes``: what each
    model can see of the simulated truth (:func:`fdtool.report.truth.truth_notes`)."""
    from .evidence import (FIT_LABELS, agreement_rows, correlation_matrix, derivative_evidence, dimensional_rows,
                           flight_condition, whiteness_evidence)

    verdict = outcome.verdict
    results = list(outcome.results)
    cond = flight_condition(outcome.summary or {}, aircraft)
    sections: list[dict[str, Any]] = []
    for model in dict.fromkeys(r.model for r in results):
        rs = [r for r in results if r.model == model]
        methods = []
        for r in rs:
            key = f"{r.model} ({r.method})"
            all_rows = derivative_evidence(r, reference)
            for row in all_rows:
                row["truth_note"] = (notes or {}).get(row["parameter"], "")
            biases = [row for row in all_rows if row["bias"]]
            fit = {k: r.fit.get(k) for k in ("r2", "s", "pse", "condition_number", "n", "dof") if k in r.fit}
            methods.append({
                "method": r.method, "key": key, "cov_type": r.table.cov_type, "confidence": r.table.confidence,
                "dof": r.table.dof, "output_unit": r.output_unit,
                "verdict": (verdict.models.get(key, "") if verdict is not None else ""),
                "findings": [f.to_dict() for f in (verdict.of(key) if verdict is not None else [])],
                "fit": [{"key": k, "label": FIT_LABELS.get(k, k) + (f" [{r.output_unit}]" if k == "s" and
                                                                     r.output_unit else ""), "value": v}
                        for k, v in fit.items()],
                "rows": [row for row in all_rows if not (row["bias"] and len(biases) > MAX_BIAS_ROWS)],
                "biases": biases if len(biases) > MAX_BIAS_ROWS else [],
                "warnings": list(r.warnings),
                "conventions": dict((r.extra or {}).get("conventions") or {}),
                "segment_use": list((r.extra or {}).get("segment_use") or ()),
                "correlation": correlation_matrix(r),
                "whiteness": whiteness_evidence(r),
            })
        agreement = next((agreement_rows(r) for r in rs if r.agreement), [])
        sections.append({
            "model": model, "anchor": f"model-{model}", "methods": methods, "agreement": agreement,
            "agreement_with": " / ".join(m["method"] for m in methods),
            "dimensional": dimensional_rows(results, model, cond, aircraft),
            "figures": [f for f in figures if f.section == f"model:{model}"],
        })
    return sections


def flight_report_context(outcome: Any, settings: Any, aircraft: Any, figures: Sequence[Any],
                          truth: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Everything ``report.html`` shows, as plain values."""
    from ..verdict import NONWHITE_FRACTION, poor_reason
    from .evidence import CONDITION_LABELS, flight_condition, mode_rows, reference_values
    from .tables import jsonable, maneuvers_frame
    from .truth import comparable_truth, truth_notes

    results = list(outcome.results)
    truth_d = comparable_truth(truth, (n for r in results for n in r.table.names), getattr(aircraft, "chord_m", None),
                               body=True)
    reference, ref_kind = reference_values(truth_d, aircraft)
    notes = truth_notes(truth, (n for r in results for n in r.table.names)) if ref_kind == "truth" else {}
    models = _model_sections(outcome, aircraft, reference, ref_kind, figures, notes)
    man = maneuvers_frame(outcome.segments).to_dict(orient="records")
    for m, seg in zip(man, outcome.segments):
        m["reason"], m["remedy"] = poor_reason(seg, settings) if getattr(seg, "rating", "") == "poor" else ("", "")
    compat_rows: list[dict[str, Any]] = []
    compat_skipped: list[str] = []
    compat_resid: list[dict[str, Any]] = []
    if outcome.compat is not None:
        tab = getattr(outcome.compat, "table", None)
        if tab is not None and hasattr(tab, "to_dict"):
            compat_rows = jsonable(tab.to_dict(orient="records"))  # plain bools, NaN -> None
        for s in getattr(outcome.compat, "skipped", ()) or ():
            compat_skipped.append(": ".join(str(x) for x in s) if isinstance(s, (tuple, list)) else str(s))
        res = getattr(outcome.compat, "residuals", None)
        if hasattr(res, "to_dict") and not isinstance(res, Mapping):
            res = res.to_dict(orient="index")
        if isinstance(res, Mapping):
            for k, v in res.items():
                if isinstance(v, Mapping):
                    compat_resid.append({"output": k, **{kk: v.get(kk) for kk in ("rms", "mean", "std")}})
    flight = outcome.flight
    history = [{"name": h.name, "fdtool_version": h.fdtool_version,
                "params": [(k, _readable(v)) for k, v in (h.params or {}).items()]}
               for h in flight.history] if flight is not None else []
    s = outcome.summary or {}
    rows = [row for m in models for meth in m["methods"] for row in meth["rows"]]
    covered = [row["covered"] for row in rows if row["covered"] is not None]
    verdict = outcome.verdict.to_dict() if outcome.verdict is not None else None
    out = outcome.to_dict()
    return {
        "title": f"Flight identification report — {outcome.flight_id}",
        "outcome": out,
        "flight_id": outcome.flight_id,
        "verdict": verdict,
        "aircraft": {
            "name": aircraft.name, "source": aircraft.source, "path": aircraft.path,
            "S": aircraft.wing_area_m2, "b": aircraft.span_m, "c": aircraft.chord_m, "m": aircraft.mass_kg,
            "Ixx": aircraft.Ixx_kgm2, "Iyy": aircraft.Iyy_kgm2, "Izz": aircraft.Izz_kgm2, "Ixz": aircraft.Ixz_kgm2,
            "controls": dict(aircraft.controls),
        },
        "summary": s,
        "condition": [(CONDITION_LABELS.get(k, k), v) for k, v in s.get("condition", {}).items()],
        "start_time": _start_time(s.get("start_time_ns")),
        "settings": [(sec, [(k, _readable(v)) for k, v in vals.items()]) for sec, vals in settings.to_dict().items()],
        "compat_apply": bool(settings.compat.apply),
        "maneuver_settings": settings.maneuvers,
        "models": models,
        "modes": mode_rows(results, reference, ref_kind, flight_condition(s, aircraft), aircraft),
        "maneuvers": man,
        "compat_rows": compat_rows,
        "compat_skipped": compat_skipped,
        "compat_resid": compat_resid,
        "compat_enabled": outcome.compat is not None,
        # which standard error the intervals use (both are in the table: sigma and the Cramer-Rao bound)
        "compat_intervals": str((getattr(outcome.compat, "info", None) or {}).get("intervals", "")),
        "warnings": list(outcome.warnings),
        "figures": figures_by_section(figures),
        "history": history,
        "reference_kind": ref_kind,
        "nonwhite_fraction": NONWHITE_FRACTION,
        "has_truth": ref_kind == "truth",
        "n_parameters": sum(1 for row in rows if not row["bias"]),
        "n_poor": sum(1 for row in rows if row["poor"]),
        "n_covered": sum(bool(c) for c in covered),
        "n_truth": len(covered),
        "timings": [(k, v) for k, v in out["timings_s"].items()],
        "fdtool_version": __version__,
    }


def _readable(v: Any) -> str:
    """A setting or processing parameter as an engineer reads it: lists joined, floats short, no dict braces."""
    if isinstance(v, Mapping):
        return "; ".join(f"{k} = {_readable(x)}" for k, x in v.items()) or "—"
    if isinstance(v, (list, tuple)):
        return ", ".join(_readable(x) for x in v) if v else "—"
    if isinstance(v, float):
        return fmt_num(v, 6)
    if v is None or v == "":
        return "—"
    return str(v)


def figures_by_section(figures: Sequence[Any]) -> dict[str, list[Any]]:
    """The report's figures grouped by the section they belong to (the context's ``figures``): ``maneuvers``,
    ``compat`` and, by model name, those of each model (``models``)."""
    out: dict[str, Any] = {sec: [f for f in figures if f.section == sec] for sec in ("maneuvers", "compat")}
    out["models"] = {}
    for f in figures:
        if f.section.startswith("model:"):
            out["models"].setdefault(f.section[len("model:"):], []).append(f)
    return out


def render_flight_report(context: Mapping[str, Any]) -> str:
    """``report.html`` text from :func:`flight_report_context`."""
    return jinja_environment().get_template("report.html").render(**context)


def render_campaign(context: Mapping[str, Any]) -> str:
    """``campaign.html`` text (see :func:`fdtool.report.campaign.write_campaign`)."""
    return jinja_environment().get_template("campaign.html").render(**context)
