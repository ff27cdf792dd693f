"""Maneuver detection and rating over whole flights (seed 002 §2.1.3).

``detect_maneuvers(flight, aircraft, settings)`` scans a uniform canonical
flight with sliding windows (:mod:`fdtool.maneuvers.features`), merges the
windows that pass into maneuvers, recognises the input type and rates each
maneuver with its evidence (:mod:`fdtool.maneuvers.detect`).
``manual_segments(ranges, flight)`` rates user-given time ranges instead.
"""

from .detect import classify_input, detect_maneuvers, manual_segments, parse_ranges, predicted_stderr
from .features import WindowFeatures, noise_std, window_features
from .segment import Segment

__all__ = [
    "Segment", "detect_maneuvers", "manual_segments", "classify_input", "parse_ranges", "predicted_stderr",
    "WindowFeatures", "window_features", "noise_std",
]
