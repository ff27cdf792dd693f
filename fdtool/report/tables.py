"""Result tables of one flight: derivatives (CSV, JSON, Markdown), maneuvers (CSV, JSON), compatibility
(JSON, CSV): the one writer of each, whichever command produced it.

The tables are the product an engineer signs, so they are written
deterministically: rows in the order the estimator returned them (model, then
method, then parameter), floats written with ``repr`` precision, JSON with sorted
keys.  Same inputs and settings therefore give byte-identical files, which is
what ``fdtool regress`` and batch resumption rely on.
"""

from __future__ import annotations

import json
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from .._json import dumps_json, jsonable  # noqa: F401 - re-exported: the report's JSON is fdtool's one helper
from ..estimation.results import TABLE_COLUMNS, EstimationResult, is_bias_parameter
from ..vocabulary import as_segment

#: fit statistics copied into every row of ``derivatives.csv`` (per model and method)
FIT_COLUMNS = ("r2", "s", "pse", "condition_number", "n", "dof")

#: most per-maneuver bias rows a table for people (derivatives.md, report.html) lists one by one;
#: more are summarised in one line (derivatives.csv and .json always hold every one)
MAX_BIAS_ROWS = 3

#: columns of ``maneuvers.csv`` (then ``predicted_stderr``, JSON); ``maneuvers.json`` holds every field
#: and the evidence
MANEUVER_COLUMNS = (
    "index", "t_start", "t_end", "duration", "axis", "kind", "controls", "rating", "snr", "max_corr",
    "dominant_freq_hz", "condition_number", "band_fraction",
)


def _num(v: Any) -> float:
    """A float for a table cell (NaN for anything missing or not numeric)."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        return float("nan")
    return f


def recipe_names(aircraft: Any) -> dict[str, str]:
    """fdtool parameter name -> the name a reproduced analysis gives it (``[recipe.names]`` of the
    aircraft config; empty when there is none).

    Raises
    ------
    ConfigError
        ``[recipe.names]`` is not a table of strings.
    """
    from ..errors import ConfigError

    recipe = (getattr(aircraft, "extra", None) or {}).get("recipe") or {}
    names = recipe.get("names", {}) if isinstance(recipe, Mapping) else None
    if not isinstance(names, Mapping) or not all(isinstance(v, str) for v in names.values()):
        raise ConfigError(f"{getattr(aircraft, 'path', '') or 'aircraft config'}: [recipe.names] must be a table "
                          f"of fdtool parameter = \"recipe name\"")
    return {str(k): v for k, v in names.items()}


def derivatives_frame(results: Sequence[EstimationResult],
                      names: Mapping[str, str] | None = None) -> pd.DataFrame:
    """All parameters of all models and methods, one row each, with the fit statistics.

    Parameters
    ----------
    results : sequence of EstimationResult
        The estimator's results (one per model and method).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`~fdtool.estimation.results.TABLE_COLUMNS`, then ``cov_type``
        (which standard error ``stderr`` is) and the fit statistics of the row's
        model and method (:data:`FIT_COLUMNS`: R², fit error s, PSE, condition
        number, data points n, residual degrees of freedom).  With ``names`` (:func:`recipe_names`),
        a ``recipe_name`` column: each parameter's name in the analysis reproduced ("" if it has none).
    """
    frames = []
    for r in results:
        f = r.table.to_frame()
        # the estimator's model/method are authoritative (a table may leave them blank)
        f["model"] = r.model or r.table.model
        f["method"] = r.method or r.table.method
        f["cov_type"] = r.table.cov_type
        for k in FIT_COLUMNS:
            f[k] = _num(r.fit.get(k)) if k in r.fit else float("nan")
        frames.append(f)
    cols = list(TABLE_COLUMNS) + ["cov_type"] + list(FIT_COLUMNS)
    if names or any("recipe_name" in f.columns for f in frames):
        # the reference analysis's own name of each parameter, beside fdtool's: from the config's
        # [recipe.names], or carried by the model-based fits
        cols.insert(cols.index("parameter") + 1, "recipe_name")
        for f in frames:
            given = [names.get(p, "") for p in f["parameter"]] if names else [""] * len(f)
            if "recipe_name" in f.columns:
                f["recipe_name"] = [g or (c if isinstance(c, str) else "") for g, c in zip(given, f["recipe_name"])]
            else:
                f["recipe_name"] = given
    if not frames:
        return pd.DataFrame(columns=cols)
    out = pd.concat(frames, ignore_index=True)
    if "recipe_name" in cols:
        out["recipe_name"] = out["recipe_name"].fillna("")
    return out[cols]


def derivatives_csv(results: Sequence[EstimationResult], names: Mapping[str, str] | None = None) -> str:
    """``derivatives.csv`` text (full float precision, ``\\n`` line ends; ``recipe_name`` with ``names``)."""
    return derivatives_frame(results, names).to_csv(index=False, lineterminator="\n")


def derivatives_json(results: Sequence[EstimationResult], flight_id: str = "",
                     provenance: Mapping[str, Any] | None = None, names: Mapping[str, str] | None = None) -> str:
    """``derivatives.json`` text: per model and method the parameters, their covariance and fit statistics.

    ``cov`` is the covariance matrix that ``stderr`` comes from, rows and columns in the
    order of ``parameters``: what uses the estimates (``fdtool accommodate``) propagates it,
    correlations included.

    Parameters
    ----------
    results : sequence of EstimationResult
        The estimator's results.
    flight_id : str
        Flight identifier recorded in the file.
    provenance : mapping, optional
        fdtool version, settings hash, input sha256... recorded under ``provenance``.
    names : mapping, optional
        Parameter -> name in the reproduced analysis (:func:`recipe_names`): each parameter
        row gets a ``recipe_name``.
    """
    models = []
    for r in results:
        d = r.to_dict()
        if names:
            for row in d["parameters"]:
                row["recipe_name"] = names.get(row["parameter"], "")
        d["model"] = r.model or r.table.model
        d["method"] = r.method or r.table.method
        d["confidence"] = r.table.confidence
        d["dof"] = r.table.dof
        d["cov"] = np.asarray(r.table.cov, dtype=float).tolist()
        if r.correlation is not None and len(r.regressors):
            d["regressor_correlation"] = {"regressors": list(r.regressors),
                                          "matrix": np.asarray(r.correlation).tolist()}
        d["parameter_correlation"] = {"parameters": list(r.table.names), "matrix": r.table.correlation.tolist()}
        for key in ("model_fit", "cifer"):  # the model-based methods' typed details (fdtool.estimation.model_results)
            if hasattr((r.extra or {}).get(key), "to_dict"):
                d[key] = r.extra[key].to_dict()
        if (r.extra or {}).get("predictions"):  # maneuvers held out of a model-based fit and predicted
            d["verification"] = [p.to_dict() for p in r.extra["predictions"]]
        models.append(d)
    return dumps_json({"flight_id": flight_id, "models": models, "provenance": dict(provenance or {})})


def _fmt(v: float, digits: int = 4) -> str:
    if v is None or not np.isfinite(v):
        return "—"
    return f"{v:.{digits}g}"


def derivatives_markdown(results: Sequence[EstimationResult], title: str = "") -> str:
    """``derivatives.md``: one table per model and method, for a person to read.

    Each table states its confidence level and which standard error the interval
    uses; the conventional one is printed beside it.
    """
    lines: list[str] = []
    if title:
        lines += [f"# {title}", ""]
    if not results:
        lines.append("No derivatives were estimated.")
        return "\n".join(lines) + "\n"
    for r in results:
        t = r.table
        ci = t.conf_int() if len(t) else np.zeros((0, 2))
        lines.append(f"## {r.model or t.model} — {r.method or t.method}")
        lines.append("")
        lines.append(f"{t.confidence:.0%} intervals from the {t.cov_type} standard error "
                     f"(Student t, {t.dof} dof).")
        lines.append("")
        lines.append("| parameter | value | σ (used) | σ conventional | CI low | CI high | unit |")
        lines.append("|---|---:|---:|---:|---:|---:|---|")
        biases = [i for i, name in enumerate(t.names) if is_bias_parameter(name)]
        # many per-maneuver biases (a long flight) are one summary line, not a page of rows
        folded = biases if len(biases) > MAX_BIAS_ROWS else []
        for i, name in enumerate(t.names):
            if i in folded:
                continue
            lines.append(f"| {name} | {_fmt(t.values[i], 5)} | {_fmt(t.stderr[i], 3)} | "
                         f"{_fmt(t.stderr_conventional[i], 3)} | {_fmt(ci[i, 0], 5)} | {_fmt(ci[i, 1], 5)} | "
                         f"{t.units[i] if t.units else ''} |")
        if folded:
            v, se = t.values[folded], t.stderr[folded]
            lines += ["", f"Per-maneuver biases {t.names[folded[0]]} … {t.names[folded[-1]]}: {len(folded)} values "
                          f"from {_fmt(v.min(), 5)} to {_fmt(v.max(), 5)} (σ {_fmt(se.min(), 3)} to "
                          f"{_fmt(se.max(), 3)}); every one is in derivatives.csv."]
        lines += conventions_lines(r)
        stats = [f"{k} = {_fmt(_num(r.fit[k]))}" for k in FIT_COLUMNS if k in r.fit]
        if stats:
            lines += ["", "Fit: " + ", ".join(stats) + "."]
        for p in (r.extra or {}).get("predictions", ()):
            lines += ["", f"Prediction of {p.maneuver} (not fitted), Theil's U: "
                          + ", ".join(f"{o} {_fmt(u, 3)}" for o, u in zip(p.outputs, p.theil)) + "."]
        for w in r.warnings:
            lines.append(f"- warning: {w}")
        lines.append("")
    return "\n".join(lines)


def conventions_lines(r: EstimationResult) -> list[str]:
    """Markdown lines of a result's conventions (normalisation, reference point, intercept) and the
    use or not of every segment, with the reason (:func:`fdtool.estimation.api.segment_use`)."""
    extra = r.extra or {}
    conv = extra.get("conventions") or {}
    lines: list[str] = []
    if conv:
        lines += ["", f"Conventions: {conv.get('rate_normalization', '')}; Cl, Cn on "
                      f"{conv.get('lateral_reference', 'span')} ({_fmt(_num(conv.get('lateral_length_m')))} m), "
                      f"Cm on c̄ ({_fmt(_num(conv.get('chord_m')))} m); moments about the "
                      f"{conv.get('moment_reference', 'CG')}; intercept {conv.get('bias', extra.get('bias', ''))}."]
    use = extra.get("segment_use") or ()
    if use:
        lines += ["", "| segment (s) | used | reason |", "|---|---|---|"]
        lines += [f"| {_num(u.get('t_start')):.2f}–{_num(u.get('t_end')):.2f} | {'yes' if u.get('used') else 'no'} | "
                  f"{u.get('reason', '')} |" for u in use]
    return lines


def maneuvers_frame(segments: Iterable[Any]) -> pd.DataFrame:
    """One row per maneuver segment (:class:`fdtool.maneuvers.Segment` or its dict).

    The columns are :data:`MANEUVER_COLUMNS`; ``controls`` is ``;``-joined and the
    per-parameter predicted standard errors are added as ``predicted_stderr`` (JSON).
    """
    rows = []
    for i, seg in enumerate(segments):
        d = seg.to_dict() if hasattr(seg, "to_dict") else dict(seg)
        t0, t1 = _num(d.get("t_start")), _num(d.get("t_end"))
        rows.append({
            "index": i,
            "t_start": t0,
            "t_end": t1,
            "duration": t1 - t0,
            "axis": d.get("axis", ""),
            "kind": d.get("kind", ""),
            "controls": ";".join(d.get("controls", ()) or ()),
            "rating": d.get("rating", ""),
            "snr": _num(d.get("snr")),
            "max_corr": _num(d.get("max_corr")),
            "dominant_freq_hz": _num(d.get("dominant_freq_hz")),
            "condition_number": _num(d.get("condition_number")),
            "band_fraction": _num((d.get("evidence") or {}).get("band_fraction")),
            "predicted_stderr": json.dumps(jsonable(d.get("predicted_stderr") or {}), sort_keys=True),
        })
    return pd.DataFrame(rows, columns=list(MANEUVER_COLUMNS) + ["predicted_stderr"])


def maneuvers_csv(segments: Iterable[Any]) -> str:
    """``maneuvers.csv`` text."""
    return maneuvers_frame(segments).to_csv(index=False, lineterminator="\n")


def maneuvers_json(segments: Iterable[Any], flight: Any, flight_id: str, provenance: Mapping[str, Any],
                   settings: Any) -> str:
    """``maneuvers.json``: every segment's :meth:`~fdtool.vocabulary.Segment.to_dict` (evidence included),
    the flight's time base and processing history, the ``[maneuvers]`` settings and the provenance."""
    doc = {
        "flight_id": flight_id,
        "provenance": dict(provenance),
        "settings": settings.to_dict()["maneuvers"],
        "rate_hz": 1.0 / flight.dt if flight is not None and flight.dt > 0 else None,
        "t_start": flight.t_start if flight is not None else None,
        "t_end": flight.t_end if flight is not None else None,
        "history": [h.to_dict() for h in flight.history] if flight is not None else [],
        "segments": [as_segment(s).to_dict() for s in segments],
    }
    return dumps_json(doc)


def compat_dict(compat: Any) -> dict[str, Any]:
    """JSON content of ``compat.json`` (``{"enabled": false}`` when the stage did not run)."""
    if compat is None:
        return {"enabled": False}
    return {"enabled": True, **compat.to_dict()}


#: columns of ``compat.csv`` when the stage did not run
COMPAT_COLUMNS = ("parameter", "value", "stderr", "ci_low", "ci_high", "significant", "determined")


def compat_csv(compat: Any) -> str:
    """``compat.csv``: the compatibility table, one row per instrument-error parameter (SI units)."""
    if compat is None:
        return ",".join(COMPAT_COLUMNS) + "\n"
    return compat.table.to_csv(index=False, lineterminator="\n")
