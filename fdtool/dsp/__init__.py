"""Pure numerical kernels on uniformly sampled arrays: finite Fourier transform,
smoothing with the noise estimated from the data, smoothed differentiation."""

from __future__ import annotations

from .differentiate import DERIVATIVE_METHODS, derivative
from .fourier import fourier_transform
from .smoothing import SMOOTHING_METHODS, smooth

__all__ = ["fourier_transform", "smooth", "derivative", "SMOOTHING_METHODS", "DERIVATIVE_METHODS"]
