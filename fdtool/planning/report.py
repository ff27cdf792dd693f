"""The files of a plan: the inputs as ``fdtool design-input`` CSVs, and a one-page summary.

:func:`write_plan` writes, into one new folder (atomically; an existing folder is
replaced only when asked)::

    plan.json        every number (SI, rad), the candidates, the settings
    plan.md          the one-page summary for people
    plan.html        the same, self-contained, with the figures embedded
    maneuver.csv     the best maneuver, once (time [s], <control> [deg]): fdtool simulate --input
    plan.csv         the planned sequence (the maneuver repeated), for the flight computer or pilot card
    reference.csv    the default doublet set repeated to at least the plan's length, it is compared with
    maneuver.png, plan.png, reference.png   their signals and spectra (fdtool design-input's figure)
    figures/sigma.png                       today's σ beside the predicted ones

The HTML uses the flight report's style (``fdtool/report/templates/_base.html``)
and its own template, ``plan.html``.
"""

from __future__ import annotations

import base64
import math
from pathlib import Path
from typing import Any, Mapping

from .._json import dumps_json
from ..report.html import jinja_environment
from ..version import __version__
from .result import Plan

FILES = ("plan.json", "plan.md", "plan.html", "maneuver.csv", "plan.csv", "reference.csv")
_DEG = 180.0 / math.pi


def fmt(v: Any, digits: int = 3) -> str:
    """``digits`` significant figures; '—' for missing, NaN or infinite (not determined)."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        return "—"
    if not math.isfinite(f):
        return "—"
    return f"{f:.{digits}g}"


def _pct(s: float, v: float) -> str:
    return fmt(100.0 * s / abs(v), 3) + " %" if v and math.isfinite(s) else "—"


def _state_text(name: str, value: float) -> str:
    unit = "deg/s" if name in ("p", "q", "r") else "deg"
    return f"{name} {fmt(value * _DEG, 3)} {unit}"


def summary_facts(plan: Plan) -> dict[str, Any]:
    """The plan's headline numbers and sentences (shared by the Markdown and the HTML)."""
    m, b = plan.maneuver, plan.best
    if plan.goal_repeats is None:
        goal = "not reachable by repeating this maneuver (a target gets no information from it)"
    elif plan.goal_repeats == 0:
        goal = "already met by the flights flown"
    else:
        goal = (f"{plan.goal_repeats} × this maneuver, {plan.goal_time_s:.0f} s of flight"
                + (f" (more than the {plan.repeats} planned)" if plan.goal_repeats > plan.repeats else ""))
    inputs = "; ".join(f"{', '.join(c)} {a:.1f}–{e:.1f} s" for a, e, c in m.inputs)
    freqs = "; ".join(f"{c}: {len(f)} harmonics {min(f):.3g}–{max(f):.3g} Hz" if m.kind == "multisine" and len(f)
                      else f"{c}: 90 % of power in {f[0]:.3g}–{f[2]:.3g} Hz" if len(f) == 3 else f"{c}: —"
                      for c, f in m.frequencies_hz.items())
    return {
        "headline": f"Fly {plan.repeats} × {b.label} on {', '.join(m.controls)} "
                    f"({m.duration_s:.1f} s each from trim to trim, {plan.duration_s:.0f} s in all)",
        "goal": goal,
        "inputs": inputs,
        "frequencies": freqs,
        "peaks": ", ".join(f"{c} ±{fmt(v * _DEG, 3)} deg ({plan.amplitude_sources.get(c, '')})"
                           for c, v in plan.amplitudes.items()),
        "responses": ", ".join(_state_text(k, v) for k, v in b.response_peaks.items()),
        "limits": (", ".join(_state_text(k, v) for k, v in plan.response_limits.items())
                   + f" ({plan.response_source})") if plan.response_limits else "none set",
        "reference": f"{plan.reference.repeats} × {plan.reference.label} ({plan.reference.duration_s:.0f} s)",
    }


def prediction_rows(plan: Plan) -> list[dict[str, str]]:
    """One row per derivative (targets first) as display strings."""
    rows = []
    for p in sorted(plan.predictions, key=lambda p: (not p.target, plan.predictions.index(p))):
        rows.append({"name": p.name, "target": p.target, "value": fmt(p.value, 4), "today": fmt(p.today),
                     "today_pct": _pct(p.today, p.value), "planned": fmt(p.planned),
                     "planned_pct": _pct(p.planned, p.value), "reference": fmt(p.reference),
                     "reference_pct": _pct(p.reference, p.value), "goal": fmt(p.goal), "unit": p.unit,
                     "met": (p.target and math.isfinite(p.planned) and p.planned <= p.goal)})
    return rows


def candidate_rows(plan: Plan, most: int = 12) -> list[dict[str, str]]:
    """The best candidates (and the default doublets) as display strings."""
    rows = []
    for c in list(plan.candidates[:most]) + [plan.reference]:
        rows.append({"label": c.label, "controls": ", ".join(c.controls), "repeats": str(c.repeats),
                     "duration": f"{c.duration_s:.0f}", "criterion": fmt(c.criterion, 4),
                     "final": fmt(c.criterion_final, 4),
                     "targets": ", ".join(f"{k} {fmt(v)}" for k, v in c.target_stderr.items()),
                     "scale": fmt(c.scale, 2), "reference": c.reference, "best": c is plan.best})
    return rows


def plan_markdown(plan: Plan) -> str:
    """``plan.md``: the one-page summary."""
    f = summary_facts(plan)
    lines = [f"# What to fly next: {', '.join(plan.targets)}", "",
             f"{plan.criterion}-optimal plan from {', '.join(plan.sources)} (aircraft {plan.aircraft}), "
             f"fdtool {__version__}.", "",
             f"**{f['headline']}.**", "",
             f"- Goal ({plan.goal_text}): {f['goal']}.",
             f"- Inputs: {f['inputs']}; {f['frequencies']}.",
             f"- Amplitudes: {f['peaks']}.",
             f"- Predicted largest response: {f['responses']} (limits: {f['limits']}).",
             f"- Compared with the default doublet set repeated to at least the same length: {f['reference']}.",
             "- Files: `plan.csv` (the sequence), `maneuver.csv` (one maneuver), `reference.csv` (the doublets); "
             "`fdtool simulate --input plan.csv` flies them in the simulator.", "",
             "## Standard errors", "",
             "Predicted after the new maneuvers are identified together with the flights already flown "
             f"(σ used: coloured-residual corrected; {plan.colour}).", "",
             "| parameter | value | σ today | σ planned | σ default doublets | goal | unit |",
             "|---|---:|---:|---:|---:|---:|---|"]
    for r in prediction_rows(plan):
        lines.append(f"| {r['name']}{' *' if r['target'] else ''} | {r['value']} | {r['today']} ({r['today_pct']}) | "
                     f"{r['planned']} ({r['planned_pct']}) | {r['reference']} ({r['reference_pct']}) | {r['goal']} | "
                     f"{r['unit']} |")
    lines += ["", "\\* target.", "", "## Candidates", "",
              f"Criterion ({plan.criterion}, smaller is better) with the flights' own correction, and after the "
              "simulated analysis (final).", "",
              "| maneuver | controls | repeats | s | criterion | final | targets' σ |", "|---|---|---:|---:|---:|---:|---|"]
    for r in candidate_rows(plan):
        mark = " (plan)" if r["best"] else (" (reference)" if r["reference"] else "")
        lines.append(f"| {r['label']}{mark} | {r['controls']} | {r['repeats']} | {r['duration']} | {r['criterion']} | "
                     f"{r['final']} | {r['targets']} |")
    if plan.identified or plan.from_config:
        lines += ["", "## Model", "", f"Identified: {', '.join(plan.identified) or 'none'}.",
                  f"From the aircraft config: {', '.join(plan.from_config) or 'none'}."]
    if plan.warnings or plan.notes:
        lines += ["", "## Notes", ""]
        lines += [f"- warning: {w}" for w in plan.warnings] + [f"- {n}" for n in plan.notes]
    return "\n".join(lines) + "\n"


def plan_html(plan: Plan, figures: Mapping[str, bytes] | None = None) -> str:
    """``plan.html``: the summary with the figures (``name -> PNG bytes``) embedded."""
    figs = [{"title": t, "caption": c, "data": base64.b64encode(figures[n]).decode("ascii")}
            for n, t, c in (("sigma", "Relative standard errors",
                             "Today's, and predicted after the plan and after the default doublets repeated to at "
                             "least the same length (each fitted together with the flights flown); the red mark is "
                             "the goal."),
                            ("maneuver", "The maneuver", "Control perturbations from trim and their amplitude spectra "
                                                         "(one maneuver)."))
            if figures and n in figures]
    ctx = {"title": f"Plan: {', '.join(plan.targets)}", "fdtool_version": __version__, "plan": plan,
           "facts": summary_facts(plan), "rows": prediction_rows(plan), "candidates": candidate_rows(plan),
           "figures": figs}
    return jinja_environment().get_template("plan.html").render(**ctx)


def write_plan(plan: Plan, out_dir: str | Path, overwrite: bool = False, figures: bool = True,
               dpi: int = 100) -> list[Path]:
    """Write the plan into the new folder ``out_dir`` (see the module docstring).

    Parameters
    ----------
    plan : Plan
    out_dir : path
        Folder to create; an existing one is an error unless ``overwrite``.
    overwrite : bool
        Replace an existing folder.
    figures : bool
        Draw the figures (PNG files, and embedded in the HTML).
    dpi : int
        Figure resolution.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    OutputExistsError
        ``out_dir`` exists and ``overwrite`` is false (nothing is written).
    """
    from ..errors import OutputExistsError
    from ..atomic import atomic_directory, atomic_write_bytes, atomic_write_text

    dest = Path(out_dir)
    if dest.exists() and not overwrite:
        raise OutputExistsError(f"{dest} exists; use --overwrite to replace it")
    if dest.exists() and not dest.is_dir():
        raise OutputExistsError(f"{dest} is a file, not a folder")
    pngs: dict[str, bytes] = {}
    if figures:
        from ..plotting.planning import plan_pngs

        pngs = plan_pngs(plan, dpi)
    written: list[Path] = []
    with atomic_directory(dest, overwrite=overwrite) as tmp:
        atomic_write_text(tmp / "plan.json", dumps_json(plan.to_dict()))
        atomic_write_text(tmp / "plan.md", plan_markdown(plan))
        atomic_write_text(tmp / "plan.html", plan_html(plan, pngs))
        for name, man, reps in (("maneuver", plan.maneuver, 1), ("plan", plan.maneuver, plan.repeats),
                                ("reference", plan.reference_maneuver, plan.reference.repeats)):
            _, png = man.input_design(reps).write(tmp / f"{name}.csv", overwrite=True, plot=figures)
            if png is not None:
                written.append(dest / png.name)
        if "sigma" in pngs:
            atomic_write_bytes(tmp / "figures" / "sigma.png", pngs["sigma"])
            written.append(dest / "figures" / "sigma.png")
    return [dest / n for n in FILES] + written


def plan_to_folder(out_dir: str | Path, sources: Any, *, overwrite: bool = False, figures: bool = True,
                   **options: Any) -> tuple[Plan, list[Path]]:
    """:func:`fdtool.planning.plan` and :func:`write_plan` (what ``fdtool plan`` does).

    ``out_dir`` is checked before the design runs, so nothing is computed in vain and
    nothing is overwritten without ``overwrite=True``.
    """
    from ..errors import OutputExistsError
    from .planner import plan as _plan

    dest = Path(out_dir)
    if dest.exists() and not overwrite:
        raise OutputExistsError(f"{dest} exists; use --overwrite to replace it")
    if dest.exists() and not dest.is_dir():
        raise OutputExistsError(f"{dest} is a file, not a folder")
    p = _plan(sources, **options)
    return p, write_plan(p, dest, overwrite=overwrite, figures=figures)
