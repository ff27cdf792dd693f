"""Figures of a failure-accommodation analysis: time responses and commands against limits.

Drawn on :class:`matplotlib.figure.Figure` objects directly (no pyplot, no backend
chosen here): the caller saves them (``fig.savefig(buf, format="png")``).
Angles and rates are shown in degrees, side velocity in m/s.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..units import human_unit as _display  # the factor and unit a quantity is drawn in

#: colour of each case of the responses (fdtool.accommodation.response.CASES)
CASE_STYLES = {
    "failure": {"color": "0.45", "linestyle": ":"},
    "mixer": {"color": "tab:red", "linestyle": "-"},
    "pi": {"color": "tab:blue", "linestyle": "-"},
    "pi_loop": {"color": "tab:blue", "linestyle": "--"},
}
_METHOD_COLOURS = {"mixer": "tab:red", "pi": "tab:blue", "thrust": "tab:green"}


def plot_responses(result: Any, fig: Figure | None = None, clip_deg: float = 90.0) -> Figure:
    """States and slow-effector commands after the failure, for every case simulated.

    Parameters
    ----------
    result : AccommodationResult
    fig : Figure, optional
        Figure to draw on (a new one by default).
    clip_deg : float
        Angles beyond ± this are cut off (the linear model of an unaccommodated
        failure diverges; the text of the report gives the values), deg.
    """
    from ..vocabulary import unit_of

    resp = result.responses
    names = list(resp.states) + [f"{u} command" for u in resp.slow]
    n = len(names)
    fig = fig or Figure(figsize=(9.0, 1.7 * n + 0.8))
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    t = resp.time
    for i, name in enumerate(names):
        ax = axes[i]
        is_cmd = i >= len(resp.states)
        key = resp.slow[i - len(resp.states)] if is_cmd else name
        k, u = _display(unit_of(key))
        for case, r in resp.cases.items():
            if is_cmd and case == "failure":
                continue
            y = (r.u2[:, i - len(resp.states)] if is_cmd else r.x[:, i]) * k
            if u in ("deg", "deg/s"):
                y = np.where(np.abs(y) > clip_deg, np.nan, y)
            ax.plot(t, y, label=r.label, linewidth=1.2, **CASE_STYLES.get(case, {}))
        ax.set_ylabel(f"{name}\n[{u}]" if u else name, fontsize=9)
        ax.grid(True, linewidth=0.4, alpha=0.6)
        ax.axhline(0.0, color="0.7", linewidth=0.6)
    axes[-1].set_xlabel("time after the failure [s]")
    axes[0].legend(fontsize=8, loc="best", ncol=2)
    fails = ", ".join(f"{f.name} stuck" for f in result.failures)
    axes[0].set_title(f"Responses to the failure ({fails}); slow effectors {', '.join(resp.slow)}", fontsize=10)
    fig.subplots_adjust(left=0.12, right=0.97, top=0.95, bottom=0.07, hspace=0.15)
    return fig


def plot_commands(result: Any, fig: Figure | None = None) -> Figure:
    """Each method's absolute commands and trim states with their intervals, against the limits.

    One row per checked quantity: the limit range as a grey band (its reserve
    darker), the estimate as a dot and its interval (at the analysis' confidence)
    as a bar.
    """
    rows = []
    for m in result.methods.values():
        for c in m.checks:
            rows.append((m.method, c))
    if result.thrust is not None:
        rows.extend(("thrust", c) for c in result.thrust.checks)
    rows = [(m, c) for m, c in rows if math.isfinite(c.low)]
    fig = fig or Figure(figsize=(9.0, 0.45 * max(len(rows), 1) + 1.4))
    ax = fig.add_subplot(1, 1, 1)
    if not rows:
        ax.text(0.5, 0.5, "no command or state has a limit in the config", ha="center", va="center",
                transform=ax.transAxes)
        ax.set_axis_off()
        return fig
    from ..estimation.covariance import t_quantile
    from ..vocabulary import unit_of

    z = t_quantile(float(result.settings.get("confidence", 0.95)), 0)  # two-sided normal quantile
    labels = []
    for y, (meth, c) in enumerate(rows):
        k, u = _display(unit_of(c.name))
        lo, hi = c.low * k, c.high * k
        # each row on its own scale: the limit range spans [-1, 1]
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        ax.barh(y, 2.0, left=-1.0, height=0.7, color="0.9", edgecolor="0.6")
        res = c.required * k / half
        ax.barh(y, res, left=-1.0, height=0.7, color="0.75")
        ax.barh(y, res, left=1.0 - res, height=0.7, color="0.75")
        v = (c.value * k - mid) / half
        e = min(z * c.stderr * k / half, 3.0)
        # a value far beyond the limits is drawn at the edge of the axes, its label says where it is
        ax.errorbar([float(np.clip(v, -1.6, 1.6))], [y], xerr=[[e], [e]], fmt="o",
                    color=_METHOD_COLOURS.get(meth, "k"), capsize=3, markersize=4)
        labels.append(f"{meth}: {c.name} = {c.value * k:.3g} {u} (limits {lo:.3g} .. {hi:.3g})")
    ax.set_yticks(range(len(labels)))
    ax.set_yticklabels(labels, fontsize=8)
    ax.set_xlim(-1.7, 1.7)
    ax.set_xticks([-1, 0, 1])
    ax.set_xticklabels(["low limit", "mid", "high limit"], fontsize=8)
    ax.invert_yaxis()
    ax.set_title(f"Against the limits ({result.settings.get('confidence', 0.95):.0%} intervals; dark: reserve)",
                 fontsize=10)
    fig.subplots_adjust(left=0.48, right=0.98, top=0.9, bottom=0.12)
    return fig
