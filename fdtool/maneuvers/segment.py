"""The :class:`Segment` of maneuver detection: defined once in :mod:`fdtool.vocabulary`.

Detection (:func:`fdtool.maneuvers.detect_maneuvers`) and manual ranges
(:func:`fdtool.maneuvers.manual_segments`) both end in Segments; estimation and
data compatibility take them as the time ranges to fit.  This module keeps the
old import path ``fdtool.maneuvers.segment.Segment`` working.
"""

from __future__ import annotations

from ..vocabulary import AXES, KINDS, RATINGS, Segment, as_segment

__all__ = ["AXES", "KINDS", "RATINGS", "Segment", "as_segment"]
