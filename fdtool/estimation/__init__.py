"""Parameter estimation: aerodynamic coefficients, equation error, frequency domain, model structure.

The entry point is :func:`estimate` (one :class:`EstimationResult` per model and
method); the pieces are usable on their own: :func:`compute_coefficients`,
:func:`ols`, :func:`stepwise`, :func:`fit_equation_error`, the model
specifications of :mod:`fdtool.estimation.models`.
"""

from __future__ import annotations

from .api import compare_methods, estimate, fit_equation_error, fit_frequency
from .coefficients import CoefficientData, compute_coefficients, segment_coefficients
from .models import BUILTIN_MODELS, DEFAULT_MODELS, ModelSpec, parse_model, resolve_models
from .ols import OLSFit, ols, stack_segments
from .covariance import Covariance, apply_policy, t_quantile
from .results import DerivativeTable, EstimationResult, compat_table, results_frame
from .stepwise import StepwiseResult, stepwise

__all__ = [
    "estimate", "fit_equation_error", "fit_frequency", "compare_methods",
    "CoefficientData", "compute_coefficients", "segment_coefficients",
    "ModelSpec", "BUILTIN_MODELS", "DEFAULT_MODELS", "parse_model", "resolve_models",
    "OLSFit", "ols", "stack_segments", "StepwiseResult", "stepwise",
    "DerivativeTable", "EstimationResult", "compat_table", "results_frame", "Covariance", "apply_policy", "t_quantile",
]
