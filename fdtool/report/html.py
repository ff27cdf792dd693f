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


def flight_report_context(outcome: Any, settings: Any, aircraft: Any, figures: Sequence[Any],
                          truth: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Everything ``report.html`` shows, as plain values."""
    from .tables import jsonable, maneuvers_frame

    from .truth import comparable_truth, truth_notes

    results = list(outcome.results)
    truth_d = comparable_truth(truth, (n for r in results for n in r.table.names), getattr(aircraft, "chord_m", None))
    models: list[dict[str, Any]] = []
    for r in results:
        all_rows = derivative_rows([r], truth_d, truth_notes(truth, r.table.names))
        biases = [row for row in all_rows if row["bias"]]
        rows = [row for row in all_rows if not (row["bias"] and len(biases) > MAX_BIAS_ROWS)]
        models.append({
            "model": r.model, "method": r.method, "cov_type": r.table.cov_type,
            "confidence": r.table.confidence, "dof": r.table.dof,
            "fit": {k: r.fit.get(k) for k in ("r2", "s", "pse", "condition_number", "n", "dof") if k in r.fit},
            "warnings": list(r.warnings),
            "rows": rows,
            "biases": biases if len(biases) > MAX_BIAS_ROWS else [],
            "conventions": dict((r.extra or {}).get("conventions") or {}),
            "segment_use": list((r.extra or {}).get("segment_use") or ()),
        })
    man = maneuvers_frame(outcome.segments).to_dict(orient="records")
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
    history = [s.to_dict() for s in flight.history] if flight is not None else []
    s = outcome.summary or {}
    n_poor = sum(1 for m in models for row in m["rows"] if row["poor"])
    covered = [row["covered"] for m in models for row in m["rows"] if row["covered"] is not None]
    return {
        "title": f"Flight identification report — {outcome.flight_id}",
        "outcome": outcome.to_dict(),
        "flight_id": outcome.flight_id,
        "aircraft": {
            "name": aircraft.name, "source": aircraft.source, "path": aircraft.path,
            "S": aircraft.wing_area_m2, "b": aircraft.span_m, "c": aircraft.chord_m, "m": aircraft.mass_kg,
            "Ixx": aircraft.Ixx_kgm2, "Iyy": aircraft.Iyy_kgm2, "Izz": aircraft.Izz_kgm2, "Ixz": aircraft.Ixz_kgm2,
            "controls": dict(aircraft.controls),
        },
        "summary": s,
        "condition": s.get("condition", {}),
        "start_time": _start_time(s.get("start_time_ns")),
        "settings": settings.to_dict(),
        "models": models,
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
        "has_truth": bool(truth_d),
        "n_parameters": sum(1 for m in models for row in m["rows"] if not row["bias"]),
        "n_poor": n_poor,
        "n_covered": sum(bool(c) for c in covered),
        "n_truth": len(covered),
        "fdtool_version": __version__,
    }


def figures_by_section(figures: Sequence[Any]) -> dict[str, list[Any]]:
    """The report's figures grouped by the section they belong to (the context's ``figures``)."""
    return {sec: [f for f in figures if f.section == sec] for sec in ("maneuvers", "compat", "derivatives", "history")}


def render_flight_report(context: Mapping[str, Any]) -> str:
    """``report.html`` text from :func:`flight_report_context`."""
    return jinja_environment().get_template("report.html").render(**context)


def render_campaign(context: Mapping[str, Any]) -> str:
    """``campaign.html`` text (see :func:`fdtool.report.campaign.write_campaign`)."""
    return jinja_environment().get_template("campaign.html").render(**context)
