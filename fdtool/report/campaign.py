"""Campaign outputs of a batch: ``summary.csv``, ``campaign.json``, figures across flights, ``campaign.html``.

Everything is rebuilt from the flights' own result folders (``derivatives.csv``,
``outcome.json``), so flights skipped as up to date and flights run in other
processes or on a Dask cluster enter the summary the same way.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..atomic import atomic_write_bytes, atomic_write_text
from ..estimation.results import is_bias_parameter
from .tables import dumps_json

SUMMARY_COLUMNS = (
    "flight_id", "status", "verdict", "model_verdict", "model", "method", "parameter", "value", "stderr", "stderr_conventional",
    "ci_low", "ci_high", "confidence", "unit", "V_mps", "alpha_deg", "altitude_m", "mach",
    "settings_hash", "input_sha256", "input_path", "error",
)


def summary_frame(outcomes: list[Any]) -> pd.DataFrame:
    """One row per flight and parameter (a failed flight gets one row with its error)."""
    rows: list[dict[str, Any]] = []
    for o in outcomes:
        cond = (o.summary or {}).get("condition", {})
        v = o.verdict
        base = {"flight_id": o.flight_id, "status": o.status, "verdict": o.verdict_name,
                "settings_hash": o.settings_hash,
                "input_sha256": o.input_sha256, "input_path": o.input_path, "error": o.error,
                **{k: cond.get(k, np.nan) for k in ("V_mps", "alpha_deg", "altitude_m", "mach")}}
        csv = Path(o.out_dir) / "derivatives.csv" if o.out_dir else None
        if o.status == "failed" or csv is None or not csv.exists():
            rows.append(base)
            continue
        d = pd.read_csv(csv)
        for rec in d.to_dict(orient="records"):
            mv = v.models.get(f"{rec.get('model')} ({rec.get('method')})", "") if v is not None else ""
            rows.append({**base, "model_verdict": mv,
                         **{k: rec.get(k) for k in ("model", "method", "parameter", "value", "stderr",
                                                    "stderr_conventional", "ci_low", "ci_high", "confidence", "unit")}})
    return pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))


def _condition_column(df: pd.DataFrame) -> str | None:
    """The flight condition that varies across the flights (airspeed first), or None."""
    for c in ("V_mps", "alpha_deg", "mach", "altitude_m"):
        v = pd.to_numeric(df[c], errors="coerce").dropna()
        if v.size and v.groupby(df.loc[v.index, "flight_id"]).first().std() > 1e-6 * max(1.0, v.abs().max()):
            return c
    return None


def write_campaign(batch: Any, settings: Any = None, aircraft: Any = None) -> tuple[str, str]:
    """Write the campaign outputs of a batch into its ``out_dir``.

    Returns
    -------
    (str, str)
        Paths of ``summary.csv`` and ``campaign.html``.
    """
    from ..plotting.campaign import plot_campaign
    from .figures import ReportFigure, _png, _safe
    from .html import render_campaign
    from ..version import __version__

    root = Path(batch.out_dir)
    df = summary_frame(batch.outcomes)
    summary_csv = atomic_write_text(root / "summary.csv", df.to_csv(index=False, lineterminator="\n"))
    atomic_write_text(root / "campaign.json", dumps_json({
        "fdtool_version": __version__,
        "settings_hash": settings.hash() if settings is not None else "",
        "aircraft": getattr(aircraft, "name", ""),
        "flights": [o.to_dict() for o in batch.outcomes],
    }))
    ok = df[df["status"] != "failed"].dropna(subset=["parameter"])
    # a per-maneuver bias (CZ_0_s3) belongs to one maneuver of one flight: across flights it is not
    # the same quantity, so it is neither plotted nor summarised; a model's bias (CZ_0) is summarised
    ok = ok[~ok["parameter"].astype(str).str.contains(r"_0_s\d+$", regex=True)]
    cond = _condition_column(ok) if len(ok) else None
    figures: list[ReportFigure] = []
    plotted = ok[~ok["parameter"].astype(str).map(is_bias_parameter)]
    for (model, param), g in plotted.groupby(["model", "parameter"], sort=True):
        fig = plot_campaign(g.to_dict(orient="records"), f"{param} ({model})", condition=cond)
        name = _safe(f"{model}_{param}.png")
        png = _png(fig, getattr(getattr(settings, "report", None), "dpi", 100))
        atomic_write_bytes(root / "figures" / name, png)
        figures.append(ReportFigure(name, f"{param} ({model})", "", png, "campaign"))
    flights = []
    for o in batch.outcomes:
        rel = f"{o.flight_id}/report.html" if o.out_dir and (Path(o.out_dir) / "report.html").exists() else ""
        n = o.verdict.counts() if o.verdict is not None else {}
        flights.append({"flight_id": o.flight_id, "status": o.status, "verdict": o.verdict_name, "error": o.error,
                        "link": rel, "errors": n.get("error", 0), "cautions": n.get("caution", 0),
                        "input_path": o.input_path, "warnings": len(o.warnings),
                        "condition": (o.summary or {}).get("condition", {})})
    spread = []
    for (model, method, param), g in ok.groupby(["model", "method", "parameter"], sort=True):
        v = pd.to_numeric(g["value"], errors="coerce")
        se = pd.to_numeric(g["stderr"], errors="coerce")
        spread.append({"model": model, "method": method, "parameter": param, "n": int(v.count()),
                       "mean": float(v.mean()), "std": float(v.std()) if v.count() > 1 else float("nan"),
                       "mean_stderr": float(se.mean())})
    ctx = {
        "title": f"Campaign report — {getattr(aircraft, 'name', '')} ({len(batch.outcomes)} flights)",
        "fdtool_version": __version__,
        "flights": flights,
        "n_ok": sum(o.status == "ok" for o in batch.outcomes),
        "verdicts": {k: sum(o.verdict_name == k for o in batch.outcomes) for k in ("accepted", "review", "rejected")},
        "n_skipped": sum(o.status == "skipped" for o in batch.outcomes),
        "n_failed": sum(o.status == "failed" for o in batch.outcomes),
        "condition": cond or "flight",
        "spread": spread,
        "figures": figures,
        "settings_hash": settings.hash() if settings is not None else "",
    }
    html = atomic_write_text(root / "campaign.html", render_campaign(ctx))
    return str(summary_csv), str(html)
