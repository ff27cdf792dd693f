"""Data compatibility: kinematic equations (pure) and instrument-error estimation.

``reconstruct(flight, aircraft, settings, segments) -> CompatibilityResult`` fits the
rigid-body kinematics to the measured air data and attitude and returns the
instrument errors with standard errors and the corrected flight.
"""

from .airdata import AirDataResult, airdata_from_inertial, estimate_wind
from .reconstruct import correct_flight, known_parameters, reconstruct
from .result import CompatibilityResult

__all__ = ["reconstruct", "correct_flight", "known_parameters", "CompatibilityResult", "airdata_from_inertial",
           "estimate_wind", "AirDataResult"]
