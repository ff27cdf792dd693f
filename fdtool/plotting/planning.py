"""Figures of a maneuver plan: today's standard errors beside the predicted ones.

Built on :class:`matplotlib.figure.Figure` directly (no pyplot, no backend
choice): the figure saves to PNG with matplotlib's own renderer wherever it is
drawn.
"""

from __future__ import annotations

import io
import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure


def plot_sigma(plan: Any, ax: Any = None, targets_only: bool = False) -> Figure:
    """Relative standard errors σ/|value| today, after the plan, after the default doublets, and the goal.

    Parameters
    ----------
    plan : Plan
        From :func:`fdtool.planning.plan`.
    ax : matplotlib Axes, optional
        Axes to draw into (a new figure otherwise).
    targets_only : bool
        Only the targets (default: every derivative of the planned axes, targets first).

    Returns
    -------
    matplotlib.figure.Figure
    """
    preds = [p for p in plan.predictions if p.target] + ([] if targets_only else
                                                          [p for p in plan.predictions if not p.target])
    n = len(preds)
    if ax is None:
        fig = Figure(figsize=(9.0, max(2.6, 0.36 * n + 1.4)))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure

    def rel(s: float, v: float) -> float:
        return s / abs(v) if v and math.isfinite(s) else math.nan

    y = np.arange(n)[::-1]
    h = 0.26
    series = (("today", "#8a939c", [rel(p.today, p.value) for p in preds]),
              (f"after the plan ({plan.duration_s:.0f} s)", "#0b3d63", [rel(p.planned, p.value) for p in preds]),
              (f"after default doublets ({plan.reference.duration_s:.0f} s)", "#c98b2b",
               [rel(p.reference, p.value) for p in preds]))
    for k, (label, colour, vals) in enumerate(series):
        v = np.array(vals, dtype=float)
        ax.barh(y + (1 - k) * h, np.where(np.isfinite(v), v, 0.0), height=h, color=colour, label=label)
    goals = [rel(p.goal, p.value) for p in preds]
    gy = [yy for yy, g in zip(y, goals) if math.isfinite(g)]
    if gy:
        ax.scatter([g for g in goals if math.isfinite(g)], gy, marker="|", s=260, color="#b3261e", zorder=3,
                   label="goal")
    ax.set_yticks(y)
    ax.set_yticklabels([p.name + (" *" if p.target else "") for p in preds])
    ax.set_xscale("log")
    ax.set_xlabel("relative standard error σ / |estimate|  (log scale)")
    ax.grid(True, axis="x", which="both", alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"{plan.criterion}-optimal plan for {', '.join(plan.targets)} (* targets)", fontsize=10)
    fig.tight_layout()
    return fig


def _png(fig: Figure, dpi: int) -> bytes:
    buf = io.BytesIO()
    # no metadata: the same plan gives the same bytes
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()


def plan_pngs(plan: Any, dpi: int = 100) -> dict[str, bytes]:
    """The plan's figures as PNG bytes: ``"sigma"`` (:func:`plot_sigma`) and ``"maneuver"`` (one maneuver's inputs).

    Parameters
    ----------
    plan : Plan
        From :func:`fdtool.planning.plan`.
    dpi : int
        Resolution, dots per inch.
    """
    import matplotlib.pyplot as plt

    from .inputs import plot_inputs

    out = {"sigma": _png(plot_sigma(plan), dpi)}
    fig = plot_inputs(plan.maneuver.input_design())
    try:
        out["maneuver"] = _png(fig, dpi)
    finally:
        plt.close(fig)  # plot_inputs draws through pyplot: its figure is registered there
    return out
