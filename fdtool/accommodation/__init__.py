"""Failure accommodation from the identified model (seed 003: Ochi & Kanai, IFAC 1998).

After a control surface jams, can the aircraft be trimmed and controlled with what
still works, and where?  :func:`accommodate` answers it on a linear model built from
an ``fdtool identify`` result (or a model file, or an aircraft config):

* Method 1, the control mixer: u₂ = −B₂⁺B₁u₁ and its residual (:mod:`.mixer`);
* Method 2, the steady state of the PI-type optimal regulator: the slow effectors'
  commands and the new trim (:mod:`.pi`);
* the limits and margins of every command and trim state (:mod:`.limits`);
* a thrust-only (propulsion-controlled aircraft) check (:mod:`.thrust`);
* time responses (:mod:`.response`), a report (:mod:`.report`);

every number with the standard error propagated from the identified covariance
(:mod:`.uncertainty`).  See ``docs/accommodation.md``.
"""

from .analysis import accommodate
from .failures import StuckEffector, parse_failures
from .limits import LimitCheck, Limits, limits_from_config, parse_limits
from .mixer import MixerSolution, control_mixer
from .model import LinearModel, ParameterSet
from .pi import PIDesign, PISteadyState, pi_regulator, pi_steady_state
from .result import AccommodationResult, MethodAnswer, Quantity, ThrustAnswer
from .sources import open_source, read_model_file
from .thrust import ThrustCheck, thrust_only_check
from .uncertainty import Propagated, propagate

__all__ = [
    "AccommodationResult", "LimitCheck", "Limits", "LinearModel", "MethodAnswer", "MixerSolution", "PIDesign",
    "PISteadyState", "ParameterSet", "Propagated", "Quantity", "StuckEffector", "ThrustAnswer", "ThrustCheck",
    "accommodate", "control_mixer", "limits_from_config", "open_source", "parse_failures", "parse_limits",
    "pi_regulator", "pi_steady_state", "propagate", "read_model_file", "thrust_only_check",
]
