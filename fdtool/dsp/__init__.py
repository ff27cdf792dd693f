"""Pure numerical kernels on uniformly sampled arrays: finite Fourier transform, smoothing
(global Fourier / Wiener, SIDPAC's optimal Fourier smoothing, Spencer, Savitzky–Golay) and
numerical differentiation (smoothed Fourier, local polynomial, central-difference stencils)."""

from __future__ import annotations

from .differentiate import DERIVATIVE_METHODS, derivative, smooth_differentiate
from .fourier import fourier_transform
from .smoothing import SMOOTHING_METHODS, smooth

__all__ = ["fourier_transform", "smooth", "derivative", "smooth_differentiate", "SMOOTHING_METHODS",
           "DERIVATIVE_METHODS"]
