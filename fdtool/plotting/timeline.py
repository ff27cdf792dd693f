"""Time histories of a flight with the maneuver segments marked (the report's first figure)."""

from __future__ import annotations

from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

#: rating -> face colour of the segment band
RATING_COLOURS = {"good": "#2ca02c", "usable": "#ff7f0e", "poor": "#d62728", "manual": "#1f77b4"}

#: panels: (title, channels, scale to display unit, display unit)
DEFAULT_PANELS: tuple[tuple[str, tuple[str, ...], float, str], ...] = (
    ("controls", ("de", "da", "dr", "de_left", "de_right"), 180.0 / np.pi, "deg"),
    ("air data", ("alpha", "beta"), 180.0 / np.pi, "deg"),
    ("rates", ("p", "q", "r"), 180.0 / np.pi, "deg/s"),
    ("attitude", ("phi", "theta"), 180.0 / np.pi, "deg"),
    ("airspeed", ("V",), 1.0, "m/s"),
    ("accelerations", ("ax", "ay", "az"), 1.0, "m/s²"),
)


def _seg(seg: Any) -> dict:
    return seg.to_dict() if hasattr(seg, "to_dict") else dict(seg)


def plot_timeline(flight: Any, segments: Sequence[Any] = (), ax: Any = None,
                  panels: Sequence[tuple[str, Sequence[str], float, str]] = DEFAULT_PANELS) -> Figure:
    """Stacked time histories with the maneuvers shaded by rating.

    Parameters
    ----------
    flight : FlightData
        Canonical flight (SI units; shown in degrees where angular).
    segments : sequence of Segment or dict
        Maneuvers (``t_start``, ``t_end`` in s, ``rating``, ``axis``, ``kind``).
    ax : matplotlib Axes, optional
        With one axes only the first panel that has data is drawn into it.
    panels : sequence
        ``(title, channel names, scale, unit)``; panels with no channel present are left out.

    Returns
    -------
    matplotlib.figure.Figure
    """
    shown = [(t, [c for c in chans if c in flight], k, u) for t, chans, k, u in panels]
    shown = [p for p in shown if p[1]]
    if not shown:
        shown = [("channels", flight.names[:4], 1.0, "SI")]
    if ax is not None:
        fig = ax.figure
        axes = [ax]
        shown = shown[:1]
    else:
        fig, axes = plt.subplots(len(shown), 1, sharex=True, figsize=(10, 1.7 * len(shown) + 0.8),
                                 squeeze=False)
        axes = list(axes[:, 0])
    segs = [_seg(s) for s in segments]
    for a, (title, chans, k, unit) in zip(axes, shown):
        for c in chans:
            ch = flight[c]
            a.plot(ch.time, ch.values * k, lw=0.8, label=c)
        for i, s in enumerate(segs):
            col = RATING_COLOURS.get(str(s.get("rating")), "#7f7f7f")
            a.axvspan(float(s["t_start"]), float(s["t_end"]), color=col, alpha=0.15, lw=0)
        a.set_ylabel(f"{title}\n[{unit}]", fontsize=8)
        a.legend(loc="upper right", fontsize=7, ncol=len(chans))
        a.grid(True, lw=0.3)
    # label the segments once, on the top panel, so the bands can be matched to maneuvers.csv
    top = axes[0]
    ylim = top.get_ylim()
    for i, s in enumerate(segs):
        top.text(0.5 * (float(s["t_start"]) + float(s["t_end"])), ylim[1], f"#{i} {s.get('kind', '')}",
                 ha="center", va="bottom", fontsize=7)
    axes[-1].set_xlabel("time from flight start [s]")
    fig.suptitle("Time histories (bands: maneuvers; green good, orange usable, red poor)", fontsize=10)
    # fixed margins: tight_layout costs more than drawing the figure on a busy machine
    fig.subplots_adjust(left=0.09, right=0.98, top=0.95, bottom=0.06 if ax is None else 0.15, hspace=0.12)
    return fig
