"""Time histories of a flight with the maneuver segments marked (the report's first figure)."""

from __future__ import annotations

from typing import Any, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

#: rating -> face colour of the segment band
RATING_COLOURS = {"good": "#2ca02c", "usable": "#ff7f0e", "poor": "#d62728", "manual": "#1f77b4"}

#: panels: (title, channels, scale to display unit, display unit)
DEFAULT_PANELS: tuple[tuple[str, tuple[str, ...], float, str], ...] = (
    ("controls", ("de", "da", "dr", "de_left", "de_right", "dstab"), 180.0 / np.pi, "deg"),
    ("air data", ("alpha", "beta"), 180.0 / np.pi, "deg"),
    ("rates", ("p", "q", "r"), 180.0 / np.pi, "deg/s"),
    ("attitude", ("phi", "theta"), 180.0 / np.pi, "deg"),
    ("airspeed", ("V",), 1.0, "m/s"),
    ("accelerations", ("ax", "ay", "az"), 1.0, "m/s²"),
)


#: most points drawn per line: a 10-inch panel at 100 dpi has 1000 pixel columns, and a
#: min/max envelope of 2 points per column draws the same picture as every sample
MAX_POINTS = 4000


#: most maneuver labels on the top panel
MAX_LABELS = 20


def envelope(t: np.ndarray, v: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """``(t, v)`` reduced to at most about ``max_points`` points that draw the same line.

    The samples are split into ``max_points // 2`` consecutive bins and each bin
    keeps its minimum and its maximum, in time order, so every peak of the signal
    (a doublet's edge, a spike) is still drawn at full height.  Short signals are
    returned as they are.
    """
    n = v.size
    bins = max(1, max_points // 2)
    if n <= max_points:
        return t, v
    per = int(np.ceil(n / bins))
    m = (n // per) * per
    tv, vv = t[:m].reshape(-1, per), v[:m].reshape(-1, per)
    i_lo, i_hi = np.argmin(vv, axis=1), np.argmax(vv, axis=1)
    first = np.minimum(i_lo, i_hi)
    second = np.maximum(i_lo, i_hi)
    rows = np.arange(tv.shape[0])
    t_out = np.column_stack([tv[rows, first], tv[rows, second]]).ravel()
    v_out = np.column_stack([vv[rows, first], vv[rows, second]]).ravel()
    if m < n:  # the partial last bin: its minimum and maximum too, in time order
        rest_t, rest_v = t[m:], v[m:]
        ends = sorted({int(np.argmin(rest_v)), int(np.argmax(rest_v))})
        t_out, v_out = np.concatenate([t_out, rest_t[ends]]), np.concatenate([v_out, rest_v[ends]])
    return t_out, v_out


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
            a.plot(*envelope(ch.time, ch.values * k), lw=0.8, label=c)
        # one collection of bands per rating colour (x in s, y over the whole panel): a long
        # flight's hundreds of maneuvers as separate patches took seconds to draw
        bands: dict[str, list[list[tuple[float, float]]]] = {}
        for s in segs:
            col = RATING_COLOURS.get(str(s.get("rating")), "#7f7f7f")
            t0, t1 = float(s["t_start"]), float(s["t_end"])
            bands.setdefault(col, []).append([(t0, 0.0), (t1, 0.0), (t1, 1.0), (t0, 1.0)])
        for col, verts in bands.items():
            a.add_collection(PolyCollection(verts, facecolors=col, alpha=0.15, linewidths=0,
                                            transform=a.get_xaxis_transform()), autolim=False)
        a.set_ylabel(f"{title}\n[{unit}]", fontsize=8)
        a.legend(loc="upper right", fontsize=7, ncol=len(chans))
        a.grid(True, lw=0.3)
    # label the segments once, on the top panel, so the bands can be matched to maneuvers.csv
    top = axes[0]
    ylim = top.get_ylim()
    # at most MAX_LABELS labels (every k-th maneuver on long flights), or they overlap into a smear
    every = max(1, int(np.ceil(len(segs) / MAX_LABELS)))
    for i, s in enumerate(segs):
        if i % every:
            continue
        text = f"#{i}" if len(segs) > MAX_LABELS else f"#{i} {s.get('kind', '')}"  # long flights: numbers only
        top.text(0.5 * (float(s["t_start"]) + float(s["t_end"])), ylim[1], text,
                 ha="center", va="bottom", fontsize=7)
    axes[-1].set_xlabel("time from flight start [s]")
    fig.suptitle("Time histories (bands: maneuvers; green good, orange usable, red poor)", fontsize=10)
    # fixed margins: tight_layout costs more than drawing the figure on a busy machine
    fig.subplots_adjust(left=0.09, right=0.98, top=0.95, bottom=0.06 if ax is None else 0.15, hspace=0.12)
    return fig
