"""Estimation windows: a maneuver's time range plus the free response after its input.

Maneuver detection ends a segment where the control activity ends
(``ManeuverSettings.pad_s`` = 0), but the aircraft keeps responding after the
input: the decaying motion (Dutch roll, roll subsidence, short period) carries
information on the damping and stiffness derivatives with the controls at trim,
which decorrelates the state regressors from the control regressors.  The
estimator therefore fits each detected maneuver over an *estimation window*
that runs up to ``free_response_s`` past the end of its input.

Rules (:func:`estimation_windows`):

* only ranges marked ``extend`` grow (the estimator marks detected
  :class:`~fdtool.maneuvers.Segment` objects; ranges the user gave —
  ``--segment``, ``[maneuvers] segments``, ``kind = "manual"`` or plain
  ``(t_start, t_end)`` pairs — are kept as given: the user said what to fit);
* a window ends at most ``free_response_s`` after the maneuver's end, at the
  flight's end, and ``guard_s`` before the start of any other maneuver that ends
  later (so no sample is fitted twice and the next input is not in the window);
  a maneuver that another one overlaps past its end is not extended at all;
* a window never ends before its maneuver ends, and its start never moves.

Pure function on numbers; no flight data needed.
"""

from __future__ import annotations

import math
from typing import Sequence

#: time (s) kept free before the start of the next maneuver
GUARD_S = 0.5


def estimation_windows(
    ranges: Sequence[tuple[float, float]],
    free_response_s: float,
    t_end: float,
    extend: Sequence[bool] | bool = True,
    guard_s: float = GUARD_S,
) -> list[tuple[float, float]]:
    """Estimation windows of maneuvers: each range extended by the free response after it.

    Parameters
    ----------
    ranges : sequence of (float, float)
        Maneuver time ranges ``(t_start, t_end)``, s from the flight start, in any order
        (they may overlap).
    free_response_s : float
        Largest extension past each range's end, s (0 returns the ranges unchanged).
    t_end : float
        End of the flight (last sample time), s: no window reaches past it.
    extend : sequence of bool or bool
        Which ranges may be extended (one flag per range, or one for all); the others
        are returned unchanged but still bound the extension of their neighbours.
    guard_s : float
        Gap kept before the start of any other maneuver, s (default :data:`GUARD_S`).

    Returns
    -------
    list of (float, float)
        One window per range, in the order of ``ranges``: ``(t_start, t_stop)`` with
        ``t_stop = max(t_end_i, min(t_end_i + free_response_s, t_end, s_j − guard_s))``
        over the other maneuvers ``j`` that end after maneuver ``i`` (``s_j`` their start).

    Raises
    ------
    ValueError
        A negative or non-finite ``free_response_s`` or ``guard_s``, a range that is
        not ``t_start < t_end``, or ``extend`` of the wrong length.
    """
    f = float(free_response_s)
    g = float(guard_s)
    if not math.isfinite(f) or f < 0:
        raise ValueError(f"free_response_s must be a finite number >= 0 s, got {free_response_s!r}")
    if not math.isfinite(g) or g < 0:
        raise ValueError(f"guard_s must be a finite number >= 0 s, got {guard_s!r}")
    rs = [(float(a), float(b)) for a, b in ranges]
    for a, b in rs:
        if not b > a:
            raise ValueError(f"maneuver range {a:g}:{b:g} s is empty (end must be after start)")
    flags = [bool(extend)] * len(rs) if isinstance(extend, bool) else [bool(x) for x in extend]
    if len(flags) != len(rs):
        raise ValueError(f"extend has {len(flags)} flags for {len(rs)} ranges")
    out = []
    for i, (a, b) in enumerate(rs):
        stop = b
        if flags[i] and f > 0:
            stop = min(b + f, float(t_end))
            for j, (aj, bj) in enumerate(rs):
                if j != i and bj > b:
                    stop = min(stop, aj - g)
            stop = max(stop, b)
        out.append((a, stop))
    return out
