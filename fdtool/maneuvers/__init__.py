"""Maneuver detection and rating over whole flights (seed 002 §2.1.3).

``detect_maneuvers(flight, aircraft, settings)`` scans a uniform canonical
flight with sliding windows (:mod:`fdtool.maneuvers.features`), merges the
windows that pass into maneuvers, recognises the input type and rates each
maneuver with its evidence (:mod:`fdtool.maneuvers.detect`).
``manual_segments(ranges, flight)`` rates user-given time ranges instead.

Modules: ``features`` (window features, pure), ``view`` (the flight as detection
reads it, trims), ``axes`` (channels of each axis), ``inputs`` (input-type
recognition), ``rating`` (a segment's rating and predicted standard errors),
``detect`` (boundaries, detection, manual ranges), ``windows`` (estimation windows).
The :class:`Segment` type is :class:`fdtool.vocabulary.Segment`.
"""

from ..vocabulary import Segment
from .detect import detect_maneuvers, manual_segments, parse_ranges
from .features import WindowFeatures, noise_std, window_features
from .inputs import classify_input
from .rating import predicted_stderr

__all__ = [
    "Segment", "detect_maneuvers", "manual_segments", "classify_input", "parse_ranges", "predicted_stderr",
    "WindowFeatures", "window_features", "noise_std",
]
