"""One derivative across the flights of a campaign, with intervals (the campaign page's figure)."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from .estimation import METHOD_COLOURS  # (the flight report's colours per method)


def plot_campaign(rows: Sequence[Mapping[str, Any]], parameter: str, condition: str | None = None,
                  ax: Any = None) -> Figure:
    """One derivative across flights, with intervals, against a flight condition.

    Parameters
    ----------
    rows : sequence of mapping
        Rows of ``summary.csv`` for ``parameter``: ``flight_id``, ``method``, ``value``,
        ``ci_low``, ``ci_high`` and the condition column.
    parameter : str
        Derivative name (title).
    condition : str, optional
        Column to use as abscissa (``V_mps``, ``alpha_deg``); flights in order otherwise.
    """
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 3.2))
    else:
        fig = ax.figure
    flights = sorted({str(r["flight_id"]) for r in rows})
    methods = sorted({str(r["method"]) for r in rows})
    for j, m in enumerate(methods):
        sel = [r for r in rows if str(r["method"]) == m]
        if condition:
            x = np.array([float(r[condition]) for r in sel])
        else:
            x = np.array([flights.index(str(r["flight_id"])) for r in sel], dtype=float) + 0.15 * (j - 0.5)
        v = np.array([float(r["value"]) for r in sel])
        lo = np.array([float(r["ci_low"]) for r in sel])
        hi = np.array([float(r["ci_high"]) for r in sel])
        ax.errorbar(x, v, yerr=np.vstack([v - lo, hi - v]), fmt="o", ms=4, capsize=3,
                    color=METHOD_COLOURS.get(m, f"C{j}"), label=m)
    if not condition:
        ax.set_xticks(np.arange(len(flights)))
        ax.set_xticklabels(flights, rotation=40, ha="right", fontsize=7)
    else:
        ax.set_xlabel(condition)
    ax.set_title(f"{parameter} across flights (95 % intervals)", fontsize=9)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7)
    fig.subplots_adjust(left=0.09, right=0.98, top=0.9, bottom=0.3 if not condition else 0.16)
    return fig
