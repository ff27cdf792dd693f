"""The outputs of an accommodation analysis: JSON, a short Markdown report, a self-contained HTML report.

:func:`write_accommodation` writes, into one new folder (atomically; an existing
folder is replaced only when asked)::

    accommodation.json   every number, SI, with σ (linearised and sampled)
    accommodation.md     the short report for people
    accommodation.html   the same with the figures embedded (opens offline)
    figures/responses.png  figures/limits.png

The HTML uses the flight report's style (``fdtool/report/templates/_base.html``)
and its own template, ``accommodation.html``.
"""

from __future__ import annotations

import io
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .._json import dumps_json, jsonable
from ..units import human_unit
from ..version import __version__
from .result import AccommodationResult, MethodAnswer, Quantity, fmt_eigenvalue
from .limits import LimitCheck
from .model import unit_of

FILES = ("accommodation.json", "accommodation.md", "accommodation.html")
_TITLES = {"mixer": "Method 1 — control mixer", "pi": "Method 2 — PI-type optimal regulator"}


# -- numbers for people -------------------------------------------------------------------

def shown(value: float, unit: str) -> tuple[float, str]:
    """A value in the unit a report shows: degrees (and deg/s) for angles, SI otherwise."""
    k, u = human_unit(unit)
    return value * k, u


def fmt(value: float, digits: int = 4) -> str:
    """``digits`` significant figures; '—' for NaN; 0 for round-off of a structural zero."""
    if value is None or not math.isfinite(value):
        return "—" if value is None or math.isnan(value) else ("inf" if value > 0 else "-inf")
    if abs(value) < 1e-12:
        return "0"
    return f"{value:.{digits}g}"


def quantity_row(qt: Quantity, si: bool = False) -> dict[str, str]:
    """A Quantity as display strings (value, σ, interval, sampled σ and interval, unit; SI when ``si``)."""
    k = 1.0 if si else (180.0 / math.pi if qt.unit in ("rad", "rad/s") else 1.0)
    v, u = (qt.value, qt.unit) if si else shown(qt.value, qt.unit)
    return {"name": qt.name, "value": fmt(v), "stderr": fmt(qt.stderr * k, 2), "low": fmt(qt.low * k),
            "high": fmt(qt.high * k), "sample_std": fmt(qt.sample_std * k, 2),
            "sample_low": fmt(qt.sample_low * k), "sample_high": fmt(qt.sample_high * k), "unit": u}


def check_row(c: LimitCheck) -> dict[str, str]:
    """A LimitCheck as display strings."""
    k = 180.0 / math.pi if unit_of(c.name) in ("rad", "rad/s") else 1.0
    _, u = shown(1.0, unit_of(c.name))
    state = ("—" if c.feasible is None else "yes" if c.feasible_confident else
             "estimate only" if c.feasible else "no")
    return {"name": c.name, "value": fmt(c.value * k), "stderr": fmt(c.stderr * k, 2),
            "limits": "none" if not math.isfinite(c.low) else f"{fmt(c.low * k)} .. {fmt(c.high * k)}",
            "margin": fmt(c.margin * k, 3), "margin_pct": fmt(100 * c.margin_fraction, 3),
            "margin_sigma": fmt(c.margin_sigma, 3), "reserve": fmt(c.required * k, 3), "feasible": state,
            "unit": u or "1"}


# -- JSON ---------------------------------------------------------------------------------

def _method_dict(m: MethodAnswer) -> dict[str, Any]:
    d: dict[str, Any] = {"method": m.method, "accepted": m.accepted, "verdict": m.verdict,
                         "feasible": m.feasible, "feasible_confident": m.feasible_confident,
                         "commands": [q.to_dict() for q in m.commands], "trim": [q.to_dict() for q in m.trim],
                         "limit_checks": [c.to_dict() for c in m.checks]}
    for k, v in m.extra.items():
        if isinstance(v, Quantity):
            d[k] = v.to_dict()
        elif k == "eigenvalues":
            d[k] = [{"re": float(e.real), "im": float(e.imag)} for e in np.asarray(v)]
        else:
            d[k] = jsonable(np.asarray(v).tolist() if isinstance(v, np.ndarray) else v)
    return d


def accommodation_dict(result: AccommodationResult) -> dict[str, Any]:
    """``accommodation.json``: every number of the analysis, SI (angles also in degrees), with σ."""
    model = result.model
    p = model.parameters
    th = result.thrust
    thrust: dict[str, Any] | None = None
    if th is not None:
        thrust = {"inputs": list(th.inputs), "outputs": list(th.outputs), "verdict": th.verdict,
                  "controllable": th.controllable, "steerable": th.steerable, "can_trim": th.can_trim,
                  "can_steer": th.can_steer, "margin": th.margin.to_dict(),
                  "mode_margins": [{"re": e.real, "im": e.imag, "margin": m} for e, m in th.mode_margins],
                  "gains": [q.to_dict() for q in th.gains], "trim": [q.to_dict() for q in th.trim],
                  "limit_checks": [c.to_dict() for c in th.checks],
                  "ranges": {o: {"low": lo.to_dict(), "high": hi.to_dict()} for o, (lo, hi) in th.ranges.items()}}
    doc = {
        "fdtool_version": __version__,
        "model": {"source": model.source, "states": list(model.states), "inputs": list(model.inputs),
                  "units": {n: unit_of(n) for n in model.states + model.inputs},
                  "A": model.A.tolist(), "B": model.B.tolist(),
                  "A_stderr": _matrix_se(result, "A", model.states).tolist(),
                  "B_stderr": _matrix_se(result, "B", model.inputs).tolist(),
                  "trim_inputs": dict(model.trim_inputs), "trim_states": dict(model.trim_states),
                  "V_mps": model.V_mps,
                  "parameters": [{"name": n, "value": float(v), "stderr": float(s), "source": src}
                                 for n, v, s, src in zip(p.names, p.values, p.stderr, p.sources)],
                  "parameters_cov": p.cov.tolist(), "fixed_parameters": dict(p.fixed),
                  "limits": {k: list(v) for k, v in model.limits.ranges.items()},
                  "limits_reserve_fraction": model.limits.reserve_fraction, "limits_source": model.limits.source},
        "failures": [f.to_dict() for f in result.failures],
        "slow_effectors": list(result.slow),
        "tracked_outputs": list(result.tracked),
        "Q": result.Q.tolist(), "R": result.R.tolist(),
        "disturbance": [q.to_dict() for q in result.disturbance],
        "methods": {k: _method_dict(m) for k, m in result.methods.items()},
        "thrust_only": thrust, "thrust_only_note": result.thrust_note,
        "uncertainty": result.propagated.to_dict(),
        "responses": {"duration_s": float(result.responses.time[-1]), "dt_s": float(result.responses.time[1]),
                      "final_states": {k: dict(zip(result.responses.states, map(float, r.x[-1])))
                                       for k, r in result.responses.cases.items()}},
        "settings": dict(result.settings),
        "warnings": list(result.warnings), "notes": list(result.notes),
    }
    return jsonable(doc)


def _matrix_se(result: AccommodationResult, which: str, cols: Sequence[str]) -> np.ndarray:
    prop = result.propagated
    states = result.model.states
    out = np.zeros((len(states), len(cols)))
    for i, s in enumerate(states):
        for j, c in enumerate(cols):
            key = f"model.{which}.{s}.{c}"
            if key in prop.names:
                out[i, j] = prop.estimate(key)[1]
    return out


# -- Markdown -----------------------------------------------------------------------------

def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def accommodation_markdown(result: AccommodationResult) -> str:
    """``accommodation.md``: the short report."""
    ctx = report_context(result, figures=())
    L: list[str] = [f"# {ctx['title']}", "",
                    f"Model: {ctx['model']['source']}.  ", f"Failure: {ctx['failure_text']}.  ",
                    f"Slow effectors: {', '.join(result.slow)}.  ",
                    f"Intervals: {ctx['confidence_pct']}; {ctx['uncertainty_text']}.", ""]
    L += ["## Verdict", ""]
    L += [f"- {v['title']}: **{v['state']}** — {v['text']}" for v in ctx["verdicts"]]
    if result.warnings:
        L += ["", "Warnings:", ""] + [f"- {w}" for w in result.warnings]
    L += ["", "## Failure", "", "Force and moment of the stuck effectors, B₁u₁ (per state derivative):", ""]
    L += _md_table(["state derivative", "value", "σ", "unit"],
                   [[r["name"] + "̇", r["value"], r["stderr"], r["unit"]] for r in ctx["disturbance"]])
    for m in ctx["methods"]:
        L += ["", f"## {m['title']}", "", m["verdict"], ""]
        L += _md_table(["command (change from trim)", "value", "σ", f"{ctx['confidence_pct']} interval",
                        "sampled σ", "unit"],
                       [[r["name"], r["value"], r["stderr"], f"{r['low']} .. {r['high']}", r["sample_std"], r["unit"]]
                        for r in m["commands"]])
        if m["trim"]:
            L += ["", m["trim_title"], ""]
            L += _md_table(["state", "change", "σ", "sampled σ", "unit"],
                           [[r["name"], r["value"], r["stderr"], r["sample_std"], r["unit"]] for r in m["trim"]])
        if m["checks"]:
            L += ["", "Limits (absolute values):", ""]
            L += _md_table(["", "value", "σ", "limits", "margin", "margin / range %", "margin / σ", "inside"],
                           [[r["name"], r["value"], r["stderr"], r["limits"], r["margin"], r["margin_pct"],
                             r["margin_sigma"], r["feasible"]] for r in m["checks"]])
        L.append("")
        for line in m["lines"]:
            L.append(f"- {line}")
    L += ["", "## Thrust only", ""]
    t = ctx["thrust"]
    if t is None:
        L.append(result.thrust_note or "Not computed.")
    else:
        L += [t["verdict"], ""]
        L += _md_table(["steady gain", "value", "σ"], [[r["name"], r["value"], r["stderr"]] for r in t["gains"]])
        if t["trim"]:
            L += ["", "Thrust commands that hold the steering outputs against the failure:", ""]
            L += _md_table(["input", "value", "σ", "unit"], [[r["name"], r["value"], r["stderr"], r["unit"]]
                                                             for r in t["trim"]])
        if t["ranges"]:
            L += ["", "Steady range reachable within the thrust limits:", ""]
            L += _md_table(["output", "low", "high", "unit"], [[r["name"], r["low"], r["high"], r["unit"]]
                                                               for r in t["ranges"]])
    L += ["", "## Model", "", f"States {', '.join(result.model.states)}; inputs {', '.join(result.model.inputs)} "
          f"(SI: m/s, rad/s, rad).", ""]
    if ctx["parameters"]:
        L += _md_table(["parameter", "value", "σ", "from"], [[r["name"], r["value"], r["stderr"], r["source"]]
                                                             for r in ctx["parameters"]])
    if ctx["fixed"]:
        L += ["", "Taken from the aircraft config (σ = 0): " + ", ".join(f"{k} = {v}" for k, v in ctx["fixed"]) + "."]
    for n in result.notes:
        L.append(f"- note: {n}")
    L += ["", f"fdtool {__version__}."]
    return "\n".join(L) + "\n"


# -- HTML ---------------------------------------------------------------------------------

def report_context(result: AccommodationResult, figures: Sequence[Any]) -> dict[str, Any]:
    """Everything the reports show, as display strings."""
    model = result.model
    conf = float(result.settings.get("confidence", 0.95))
    methods = []
    for key, m in result.methods.items():
        lines = []
        if key == "mixer":
            r = m.extra["residual_ratio"]
            res = ", ".join(f"{s}̇ {fmt(v, 3)}" for s, v in zip(model.states, m.extra["residual"]))
            lines.append(f"residual (I − B₂B₂⁺)B₁u₁ = [{res}]; ratio to ‖B₁u₁‖ {fmt(r.value, 3)} ± {fmt(r.stderr, 2)} "
                         f"(tolerance {result.settings.get('mixer_tolerance')})")
        else:
            ev = ", ".join(fmt_eigenvalue(e) for e in m.extra["eigenvalues"])
            lines.append(f"holds {', '.join(m.extra['tracked'])}; Q = {_fmt_matrix(result.Q)}, R = {_fmt_matrix(result.R)}; "
                         f"closed-loop eigenvalues {ev} 1/s")
            lines.append("K₁ = " + _fmt_matrix(m.extra["K1"]) + ", K₂ = " + _fmt_matrix(m.extra["K2"])
                         + f" (states {', '.join(model.states)}; SI)")
        methods.append({"key": key, "title": _TITLES[key], "verdict": m.verdict,
                        "accepted": m.accepted, "commands": [quantity_row(q) for q in m.commands],
                        "trim": [quantity_row(q) for q in m.trim],
                        "trim_title": ("New trim: steady-state change of the states" if key == "pi" else
                                       "Steady state the held commands leave (linear model)"),
                        "checks": [check_row(c) for c in m.checks if math.isfinite(c.low)],
                        "unchecked": [c.name for c in m.checks if not math.isfinite(c.low)],
                        "lines": lines})
    verdicts = [{"title": _TITLES[k], "state": "accommodates" if m.accepted else "does not accommodate",
                 "ok": m.accepted, "text": m.verdict} for k, m in result.methods.items()]
    thrust = None
    if result.thrust is not None:
        t = result.thrust
        verdicts.append({"title": "Thrust only", "ok": bool(t.can_trim and t.can_steer),
                         "state": "can trim and steer" if (t.can_trim and t.can_steer) else
                         "cannot trim and steer", "text": t.verdict})
        ranges = []
        for o, (lo, hi) in t.ranges.items():
            a, u = shown(lo.value, unit_of(o))
            b, _ = shown(hi.value, unit_of(o))
            ranges.append({"name": o, "low": fmt(a), "high": fmt(b), "unit": u})
        thrust = {"verdict": t.verdict, "gains": [quantity_row(q) for q in t.gains],
                  "trim": [quantity_row(q) for q in t.trim], "checks": [check_row(c) for c in t.checks
                                                                       if math.isfinite(c.low)],
                  "ranges": ranges,
                  "modes": [{"eig": fmt_eigenvalue(e), "margin": fmt(mm, 3)} for e, mm in t.mode_margins]}
    p = model.parameters
    params = [{"name": n, "value": fmt(v, 5), "stderr": fmt(s, 3), "source": src}
              for n, v, s, src in zip(p.names, p.values, p.stderr, p.sources)]
    prop = result.propagated
    agree = prop.agreement()
    unc = []
    for i, n in enumerate(prop.names):
        if n.startswith(("model.", "mixer.residual.", "disturbance.")):
            continue
        unc.append({"name": n, "value": fmt(prop.values[i]), "stderr": fmt(prop.stderr[i], 3),
                    "sample_std": fmt(prop.sample_std[i], 3) if prop.sample_std is not None else "—",
                    "ratio": fmt(agree[i], 3)})
    A_se = _matrix_se(result, "A", model.states)
    B_se = _matrix_se(result, "B", model.inputs)
    return {
        "title": "Failure accommodation — " + ", ".join(f.name for f in result.failures) + " stuck",
        "fdtool_version": __version__,
        "confidence_pct": f"{conf:.0%}",
        "samples": result.propagated.n_samples,
        "uncertainty_text": _uncertainty_text(result),
        "n_failed": result.propagated.n_failed,
        "failure_text": "; ".join(_fail_text(f, model) for f in result.failures),
        "slow": list(result.slow),
        "verdicts": verdicts,
        "warnings": list(result.warnings),
        "notes": list(result.notes),
        "disturbance": [quantity_row(q, si=True) for q in result.disturbance],
        "methods": methods,
        "thrust": thrust,
        "thrust_note": result.thrust_note,
        "model": {"source": model.source, "states": list(model.states), "inputs": list(model.inputs),
                  "A": [[_pm(model.A[i, j], A_se[i, j]) for j in range(len(model.states))] for i in
                        range(len(model.states))],
                  "B": [[_pm(model.B[i, j], B_se[i, j]) for j in range(len(model.inputs))] for i in
                        range(len(model.states))],
                  "limits_source": model.limits.source or "none given"},
        "parameters": params,
        "fixed": [(k, fmt(v, 4)) for k, v in p.fixed.items()],
        "uncertainty": unc,
        "settings": dict(result.settings),
        "figures": list(figures),
    }


def _uncertainty_text(result: AccommodationResult) -> str:
    p, prop = result.model.parameters, result.propagated
    if not len(p):
        return "the model is taken as exact (no parameter has a standard error): every σ is 0"
    text = f"σ propagated from {len(p)} uncertain parameters (linearised)"
    if prop.n_samples:
        text += f", checked by sampling {prop.n_samples} parameter draws"
        if prop.n_failed:
            text += f" ({prop.n_failed} gave no answer)"
    return text


def _fail_text(f: Any, model: Any) -> str:
    v, u = shown(f.position, unit_of(f.name))
    trim = float(model.trim_inputs.get(f.name, 0.0))
    t, _ = shown(trim, unit_of(f.name))
    return f"{f.name} stuck at {fmt(v)} {u}".rstrip() + (f" (trim {fmt(t)})" if trim else "")


def _pm(v: float, s: float) -> str:
    return fmt(v) + (f" ± {fmt(s, 2)}" if s > 0 else "")


def _fmt_matrix(M: Any) -> str:
    M = np.atleast_2d(np.asarray(M, dtype=float))
    return "[" + "; ".join(" ".join(fmt(v, 3) for v in row) for row in M) + "]"


def render_html(context: Mapping[str, Any]) -> str:
    """``accommodation.html`` from :func:`report_context`."""
    from ..report.html import jinja_environment

    return jinja_environment().get_template("accommodation.html").render(**context)


def figure_pngs(result: AccommodationResult, dpi: int = 100) -> list[Any]:
    """The report's figures as :class:`fdtool.report.figures.ReportFigure` (PNG bytes)."""
    from ..plotting.accommodation import plot_commands, plot_responses
    from ..report.figures import ReportFigure

    out = []
    for name, title, caption, draw in (
        ("responses.png", "Time responses",
         "Linear model, steps at t = 0 from the old trim (seed 003 §4.2, no actuator dynamics); dashed: the PI "
         "regulator in the loop. Angles beyond ±90° are cut off.", plot_responses),
        ("limits.png", "Commands and trim states against the limits",
         "Absolute values; bars are the intervals of the propagated uncertainty.", plot_commands),
    ):
        fig = draw(result)
        buf = io.BytesIO()
        # no metadata: the same analysis gives the same bytes
        fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
        out.append(ReportFigure(name, title, caption, buf.getvalue(), "accommodation"))
    return out


def write_accommodation(result: AccommodationResult, out_dir: str | Path, overwrite: bool = False,
                        figures: bool = True, dpi: int = 100) -> list[Path]:
    """Write the analysis into the new folder ``out_dir`` (see the module docstring).

    Parameters
    ----------
    result : AccommodationResult
    out_dir : path
        Folder to create; an existing one is an error unless ``overwrite``.
    overwrite : bool
        Replace an existing ``out_dir``.
    figures : bool
        Draw the figures (PNG files and embedded in the HTML).
    dpi : int
        Figure resolution.

    Raises
    ------
    OutputExistsError
        When ``out_dir`` exists and ``overwrite`` is false (before anything is computed or written).
    """
    from ..errors import OutputExistsError
    from ..io.atomic import atomic_directory, atomic_write_bytes, atomic_write_text

    dest = Path(out_dir)
    if dest.exists() and not overwrite:
        raise OutputExistsError(f"{dest} exists; use --overwrite to replace it")
    figs = figure_pngs(result, dpi) if figures else []
    written: list[Path] = []
    with atomic_directory(dest, overwrite=overwrite) as tmp:
        atomic_write_text(tmp / "accommodation.json", dumps_json(accommodation_dict(result)))
        atomic_write_text(tmp / "accommodation.md", accommodation_markdown(result))
        atomic_write_text(tmp / "accommodation.html", render_html(report_context(result, figs)))
        for f in figs:
            atomic_write_bytes(tmp / "figures" / f.name, f.png)
    written += [dest / n for n in FILES] + [dest / "figures" / f.name for f in figs]
    return written


def accommodate_to_folder(out_dir: str | Path, source: Any, failure: Any, *, overwrite: bool = False,
                          figures: bool = True, dpi: int = 100, **options: Any) -> tuple[AccommodationResult,
                                                                                         list[Path]]:
    """Run :func:`fdtool.accommodation.accommodate` and write its outputs (what ``fdtool accommodate`` does).

    ``out_dir`` is checked before the analysis runs, so nothing is computed in vain
    and nothing is overwritten without ``overwrite=True``.

    Parameters
    ----------
    out_dir : path
        Folder to create.
    source, failure, **options
        As for :func:`~fdtool.accommodation.accommodate`.
    overwrite, figures, dpi
        As for :func:`write_accommodation`.
    """
    from ..errors import OutputExistsError
    from .analysis import accommodate

    dest = Path(out_dir)
    if dest.exists() and not overwrite:
        raise OutputExistsError(f"{dest} exists; use --overwrite to replace it")
    if dest.exists() and not dest.is_dir():
        raise OutputExistsError(f"{dest} is a file, not a folder")
    result = accommodate(source, failure, **options)
    return result, write_accommodation(result, dest, overwrite=overwrite, figures=figures, dpi=dpi)
