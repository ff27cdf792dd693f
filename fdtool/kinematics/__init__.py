"""Data compatibility: kinematic equations (pure), instrument-error estimation, no-vane air data.

``reconstruct(flight, aircraft, settings, segments) -> CompatibilityResult`` fits the
rigid-body kinematics to the measured air data and attitude and returns the
instrument errors with standard errors and the corrected flight;
``no_vane_air_data(flight, aircraft, settings) -> AirDataResult`` gives V, α, β from
inertial velocity, attitude and an estimated wind for an aircraft without vanes.

Modules, one job each: :mod:`~.equations` (kinematics, integrators), :mod:`~.parameters`
(channel groups, parameter catalogue), :mod:`~.presets` (model presets, settings
check), :mod:`~.initial` (initial states from the data), :mod:`~.setup` (the problem),
:mod:`~.model` (the output-error model), :mod:`~.fit` (the search), :mod:`~.covariance`
(coloured residuals, input noise), :mod:`~.residuals` (residual colour and why σ exceeds
the CRB), :mod:`~.airdata` (no-vane air data), :mod:`~.correct` (the corrected flight),
:mod:`~.sensors` (sensor geometry), :mod:`~.result` (the result), :mod:`~.reconstruct`
(the driver).  ``fdtool compat`` is the pipeline up to its compat stage
(:func:`fdtool.pipeline.process_flight` with ``stop_after="compat"``).
"""

from .airdata import (AirDataResult, air_data_required, airdata_from_inertial, estimate_wind, fit_wind, needs_air_data,
                      no_vane_air_data)
from .parameters import known_parameters
from .presets import PRESETS, resolve_settings
from .reconstruct import correct_flight, reconstruct
from .result import CompatibilityResult

__all__ = ["reconstruct", "correct_flight", "known_parameters", "CompatibilityResult", "airdata_from_inertial",
           "estimate_wind", "fit_wind", "AirDataResult", "no_vane_air_data", "needs_air_data", "air_data_required", "PRESETS",
           "resolve_settings"]
