"""The maneuver timeline: one panel per axis, controls and responses, segments shaded by rating."""

from __future__ import annotations

from typing import Any, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..vocabulary import AXES, AXIS_ATTITUDE, AXIS_CONTROLS, AXIS_RESPONSES

#: rating -> colour of the segment band
RATING_COLOURS = {"good": "#2ca02c", "usable": "#ff7f0e", "poor": "#d62728"}

#: axis -> (controls, responses) drawn in its panel, in degrees / deg/s
AXIS_CHANNELS = {axis: (AXIS_CONTROLS[axis],
                         tuple(c for c in AXIS_RESPONSES[axis] if c not in ("ax", "ay", "az")) + AXIS_ATTITUDE[axis])
                 for axis in AXES}


def _seg(s: Any) -> dict:
    return s.to_dict() if hasattr(s, "to_dict") else dict(s)


def plot_maneuvers(segments: Sequence[Any], flight: Any, ax: Any = None) -> Figure:
    """Timeline of a flight with its maneuvers marked.

    Each axis gets a panel with its controls (solid, left scale, deg) and
    responses (thin, right scale, deg or deg/s), each trace with its trim
    removed; the segments of that axis are shaded green / orange / red for
    good / usable / poor and labelled with the input kind.

    Parameters
    ----------
    segments : sequence of Segment or dict
        Maneuvers (``t_start``, ``t_end`` s, ``axis``, ``kind``, ``rating``).
    flight : FlightData
        The uniform canonical flight they were found in.
    ax : matplotlib Axes, optional
        Draw everything (both axes' segments, the controls only) into this one.

    Returns
    -------
    matplotlib.figure.Figure
    """
    segs = [_seg(s) for s in segments]
    panels = [(name, [c for c in ctl if c in flight], [c for c in rsp if c in flight])
              for name, (ctl, rsp) in AXIS_CHANNELS.items()]
    panels = [p for p in panels if p[1] or p[2]]
    if ax is not None:
        fig, axes = ax.figure, [ax]
        panels = [("all", [c for p in panels for c in p[1]], [])]
    else:
        n = max(1, len(panels))
        fig, axes = plt.subplots(n, 1, sharex=True, figsize=(11, 2.6 * n + 0.6), squeeze=False)
        axes = list(axes[:, 0])
    deg = 180.0 / np.pi
    for a, (name, ctl, rsp) in zip(axes, panels):
        for c in ctl:
            ch = flight[c]
            v = (ch.values - np.median(ch.values)) * deg
            a.plot(ch.time, v, lw=1.2, label=f"{c} [deg]")
        a.set_ylabel("control [deg]")
        if rsp:
            a2 = a.twinx()
            for k, c in enumerate(rsp):
                ch = flight[c]
                v = (ch.values - np.median(ch.values)) * deg
                # colours after the controls' so a response never looks like a control
                a2.plot(ch.time, v, lw=0.6, alpha=0.7, ls="--", color=f"C{k + len(ctl)}", label=f"{c} [deg{'/s' if c in 'pqr' else ''}]")
            a2.set_ylabel("response [deg, deg/s]")
            a2.legend(loc="upper right", fontsize=7, ncol=len(rsp))
        for s in segs:
            if name != "all" and s["axis"] != name:
                continue
            colour = RATING_COLOURS.get(s["rating"], "#7f7f7f")
            a.axvspan(s["t_start"], s["t_end"], color=colour, alpha=0.18, lw=0)
            a.text(0.5 * (s["t_start"] + s["t_end"]), 1.0, f"{s['kind']}\n{s['rating']}", transform=a.get_xaxis_transform(),
                   ha="center", va="bottom", fontsize=7, color=colour)
        a.set_title(f"{name}: {sum(1 for s in segs if name == 'all' or s['axis'] == name)} maneuver(s)",
                    fontsize=9, loc="left", pad=18)
        if ctl:
            a.legend(loc="upper left", fontsize=7)
        a.grid(alpha=0.3)
    axes[-1].set_xlabel("time from flight start [s]")
    fig.suptitle(f"{flight.flight_id}: maneuvers (green good, orange usable, red poor)", fontsize=10)
    fig.tight_layout()
    return fig
