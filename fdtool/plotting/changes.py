"""Figures of change analysis: blended derivatives with σ over a flight, failure probabilities.

Built on :class:`matplotlib.figure.Figure` directly (no pyplot, so no backend is chosen here).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure


def _axes(ax: Any, n: int, height: float = 1.9) -> tuple[Figure, list[Any]]:
    if ax is not None:
        axes = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
        return axes[0].figure, axes
    fig = Figure(figsize=(8.0, 0.8 + height * n), layout="constrained")
    axes = [fig.add_subplot(n, 1, i + 1) for i in range(n)]
    return fig, axes


def plot_blend(history: Any, names: Sequence[str] | None = None, changes: Sequence[float] = (),
               ax: Any = None) -> Figure:
    """Blended values with their ±2σ band over a flight, one panel per parameter.

    Parameters
    ----------
    history : fdtool.changes.BlendHistory
    names : sequence of str, optional
        Parameters to show (default: the control powers and ``Cm_alpha`` that were blended).
    changes : sequence of float
        Change times to mark, s.
    ax : matplotlib axes or sequence of them, optional
    """
    if names is None:
        final = history.final.names
        names = [n for n in ("Cm_alpha", "Cm_de", "Cm_de_right", "Cl_da", "Cn_dr") if n in final] or list(final[:4])
    names = list(names)
    fig, axes = _axes(ax, max(len(names), 1))
    for a, name in zip(axes, names):
        t, v, s = history.series(name)
        if t.size:
            a.step(t, v, where="post", color="C0", lw=1.5, label="blended")
            a.fill_between(t, v - 2 * s, v + 2 * s, step="post", color="C0", alpha=0.25, lw=0, label="±2σ")
        for tc in changes:
            a.axvline(tc, color="C3", ls="--", lw=1)
        a.set_ylabel(name)
        a.grid(True, alpha=0.3)
    if names:
        axes[0].legend(loc="best", fontsize="small")
        axes[-1].set_xlabel("time (s)")
        axes[0].set_title("Blended derivatives (Kalman filter over maneuvers)")
    return fig


def plot_failure_probability(probabilities: Sequence[Any], changes: Sequence[float] = (), ax: Any = None) -> Figure:
    """Theoretical, empirical and combined failure probability of each surface over the flight.

    Parameters
    ----------
    probabilities : sequence of fdtool.changes.FailureProbability
    changes : sequence of float
        Change times to mark, s.
    ax : matplotlib axes or sequence of them, optional
    """
    probabilities = list(probabilities)
    fig, axes = _axes(ax, max(len(probabilities), 1), height=1.6)
    for a, fp in zip(axes, probabilities):
        a.step(fp.t, fp.p_theoretical, where="post", color="C7", label="theoretical")
        a.step(fp.t, fp.p_empirical, where="post", color="C1", ls=":", label="empirical")
        a.step(fp.t, fp.p, where="post", color="C3", lw=1.8, label="combined")
        for tc in changes:
            a.axvline(tc, color="C3", ls="--", lw=1)
        a.set_ylim(-0.05, 1.05)
        a.set_ylabel(f"P({fp.surface} failed)")
        a.grid(True, alpha=0.3)
    if probabilities:
        axes[0].legend(loc="best", fontsize="small")
        axes[-1].set_xlabel("time (s)")
    return fig
