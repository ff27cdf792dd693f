"""Failures and changes in flight (issue 21; seeds 000, 001, 002).

* :func:`analyse_changes` — per-maneuver estimates, a sequential GLR test over them with a
  stated false-alarm rate, the change time and the surface involved, split-surface
  asymmetry, and the aircraft's models before and after the change;
* :func:`blend_flight` / :mod:`fdtool.changes.blending` — knowledge blending by a Kalman
  filter over maneuvers and flights (seed 002 §2.1.4, eq. 2.18);
* :func:`failure_probabilities` / :mod:`fdtool.changes.probability` — theoretical,
  empirical and combined failure probability (seed 002 §2.2, eqs. 2.20-2.22);
* :func:`blend_results` — the blended state carried from flight to flight in a file.
"""

from .analysis import ChangeAnalysis, DetectedChange, analyse_changes
from .blending import BlendState
from .fleet import blend_results, load_fleet_state
from .history import BlendHistory, FailureProbability, blend_flight, failure_probabilities
from .maneuver_fits import ManeuverEstimate, fit_maneuvers
from .settings import ChangeSettings

__all__ = [
    "BlendHistory", "BlendState", "ChangeAnalysis", "ChangeSettings", "DetectedChange", "FailureProbability",
    "ManeuverEstimate", "analyse_changes", "blend_flight", "blend_results", "failure_probabilities",
    "fit_maneuvers", "load_fleet_state",
]
