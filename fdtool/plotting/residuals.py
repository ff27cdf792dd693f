"""Residuals of a time-domain fit per maneuver, and their autocorrelation with the 95 % bounds."""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..estimation.diagnostics import WHITENESS_LAGS_S, residual_whiteness
from .estimation import worst_segments

#: most maneuvers drawn (the worst-fitted ones on a long flight)
MAX_MANEUVERS = 6


def plot_residual_whiteness(result: Any, max_maneuvers: int = MAX_MANEUVERS) -> Figure:
    """Residuals per maneuver (top row) and their autocorrelation ρ(τ) with ±1.96/√N bounds (bottom row).

    Parameters
    ----------
    result : EstimationResult
        A time-domain result (``time``, ``measured``, ``modelled``, ``segment_slices``).
    max_maneuvers : int
        At most this many maneuvers, the worst-fitted ones (:func:`~fdtool.plotting.estimation.worst_segments`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if result.time is None or result.measured is None or result.modelled is None:
        raise ValueError(f"{result.model} ({result.method}): no time-domain residuals to draw")
    t = np.asarray(result.time, dtype=float)
    e = np.asarray(result.measured, dtype=float) - np.asarray(result.modelled, dtype=float)
    slices = list(result.segment_slices) or [(0, e.size)]
    dt = float(np.median(np.diff(t)))
    w = residual_whiteness(e, slices, dt)
    keep = worst_segments(e, [slice(a, b) for a, b in slices], max_maneuvers)
    n = len(keep)
    fig, axs = plt.subplots(2, n, figsize=(max(4.0, 2.4 * n + 1.0), 4.4), squeeze=False)
    unit = result.output_unit or "1"
    for j, i in enumerate(keep):
        a, b = slices[i]
        top, bot = axs[0, j], axs[1, j]
        top.plot(t[a:b], e[a:b], lw=0.7, color="C3")
        top.axhline(0.0, color="0.3", lw=0.6)
        top.set_title(f"{t[a]:.1f}-{t[b - 1]:.1f} s", fontsize="small")
        top.set_xlabel("time [s]", fontsize="small")
        if i < len(w.acf):
            rho, bound = w.acf[i], w.bounds[i]
            bot.axhspan(-bound, bound, color="0.85", label="95 % bounds (white)")
            bot.axvspan(*WHITENESS_LAGS_S, color="C0", alpha=0.07, label="lags tested")
            bot.plot(w.lags_s, rho, lw=0.9, color="C0")
            bot.axhline(0.0, color="0.3", lw=0.6)
            bot.set_ylim(-1.0, 1.0)
        bot.set_xlabel("lag τ [s]", fontsize="small")
        for ax in (top, bot):
            ax.tick_params(labelsize="x-small")
            ax.grid(True, alpha=0.3)
    axs[0, 0].set_ylabel(f"residual [{unit}]", fontsize="small")
    axs[1, 0].set_ylabel("autocorrelation ρ", fontsize="small")
    axs[1, 0].legend(fontsize="x-small", loc="upper right")
    frac = w.fraction_outside
    fig.suptitle(f"{result.model} ({result.method}): residuals and their autocorrelation"
                 + (f", {frac:.0%} of lags {WHITENESS_LAGS_S[0]:g}-{WHITENESS_LAGS_S[1]:g} s outside the bounds"
                    if np.isfinite(frac) else "")
                 + (f" (worst {n} of {len(slices)} maneuvers)" if n < len(slices) else ""), fontsize="medium")
    fig.subplots_adjust(left=0.08, right=0.98, top=0.86, bottom=0.12, hspace=0.55, wspace=0.35)
    return fig


__all__ = ["MAX_MANEUVERS", "plot_residual_whiteness"]
