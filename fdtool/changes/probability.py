"""Probability that a control surface has failed (seed 002 §2.2, eqs. 2.19-2.22).

Three models, each a pure function of numbers:

* **theoretical** (eq. 2.20): the servo's time to failure in service is normally
  distributed with mean ``mean_h`` and standard deviation ``sigma_h``; the
  probability that it has failed after ``t`` hours of this flight, for a servo
  that had ``service_h`` hours before it, is the normal CDF
  ``P_T = ½ [1 + erf((t + T_s − μ_s) / (σ_s √2))]``;
* **empirical** (eq. 2.33): the control power identified in flight (the blended
  estimate) is compared with its nominal value: ``P_E = 0`` inside the tolerance,
  ``1`` outside;
* **combined** (eqs. 2.21-2.22): ``P = P_T + K_S (P_E − P_T)``, with
  ``K_S = clip(1 − k_s P_KF, 0, 1)`` trusting the measurement when its blended
  variance ``P_KF`` is small.  fdtool makes ``P_KF`` dimensionless by the
  tolerance (``P_KF = σ² / tol²``), so that one ``k_s`` serves every surface: with
  ``k_s = 1`` the measurement is ignored once its σ reaches the tolerance.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import erfc


def servo_failure_cdf(t_h: float | np.ndarray, mean_h: float, sigma_h: float,
                      service_h: float = 0.0) -> float | np.ndarray:
    """Theoretical probability that a servo has failed by time ``t_h`` (seed 002 eq. 2.20).

    Parameters
    ----------
    t_h : float or numpy.ndarray
        Time in this flight (or campaign), hours.
    mean_h : float
        Mean time to failure of the servo type in service, hours (μ_s).
    sigma_h : float
        Standard deviation of the time to failure, hours (σ_s); > 0.
    service_h : float
        Hours the servo had in service before ``t_h = 0`` (T_s).

    Returns
    -------
    float or numpy.ndarray
        Probability, 0..1.

    Raises
    ------
    ValueError
        ``sigma_h`` not positive.
    """
    if not sigma_h > 0:
        raise ValueError(f"servo failure sigma must be > 0 h, got {sigma_h}")
    z = (np.asarray(t_h, dtype=float) + service_h - mean_h) / (sigma_h * math.sqrt(2.0))
    p = 0.5 * erfc(-z)  # = ½(1 + erf z), without cancellation in the lower tail
    return float(p) if np.ndim(p) == 0 else p


def empirical_failure_probability(value: float, nominal: float, tolerance: float) -> float:
    """Empirical probability of a failure (seed 002 eq. 2.33): 0 within tolerance, else 1.

    Parameters
    ----------
    value : float
        Identified (blended) control power, e.g. ``Cm_de`` (1/rad).
    nominal : float
        Its nominal value, same unit.
    tolerance : float
        Allowed absolute deviation, same unit (> 0).
    """
    return 0.0 if abs(value - nominal) <= tolerance else 1.0


def trust_gain(variance: float, tolerance: float, k_s: float) -> float:
    """Weight of the measurement in the combined model (seed 002 eq. 2.22).

    ``K_S = clip(1 − k_s · variance / tolerance², 0, 1)``.

    Parameters
    ----------
    variance : float
        Blended (Kalman filter) variance of the control power, unit².
    tolerance : float
        Tolerance of the empirical model, unit (normalises the variance).
    k_s : float
        Measurement correction gain (dimensionless, >= 0).
    """
    if not math.isfinite(variance):
        return 0.0
    return float(min(1.0, max(0.0, 1.0 - k_s * variance / tolerance ** 2)))


def combined_failure_probability(p_theoretical: float, p_empirical: float, k_gain: float) -> float:
    """Combined probability ``P = P_T + K_S (P_E − P_T)`` (seed 002 eq. 2.21)."""
    return float(p_theoretical + k_gain * (p_empirical - p_theoretical))
