"""Dryden atmospheric turbulence (MIL-F-8785C, MIL-HDBK-1797).

Gust velocities ``u_g, v_g, w_g`` (m/s, body axes; the turbulence axes are
taken aligned with the body, as for straight flight at small α and β) and the
roll gust ``p_g`` (rad/s) are realised by filtering white noise through the
Dryden shaping filters (time-frequency ω = Ω V, Taylor's frozen field)::

    H_u(s) = σ_u √(2 L_u / (π V)) / (1 + (L_u/V) s)
    H_v(s) = σ_v √(L_v / (π V)) (1 + √3 (L_v/V) s) / (1 + (L_v/V) s)²     (H_w alike)
    H_p(s) = σ_w √(0.8 / V) (π / (4 b))^(1/6) / (L_w^(1/3) (1 + (4 b / (π V)) s))

so that the one-sided power spectral densities (per rad/s) are
``Φ_u(ω) = σ_u² (2 L_u / (π V)) / (1 + (L_u ω / V)²)`` and so on, each
integrating to its variance.  The filters are discretised exactly (the
covariance of the state increment over a step is the stationary covariance
minus its propagated part) and started from their stationary distribution, so the samples have
the stated variance and spectrum from the first sample on.

Scale lengths and intensities (altitude h in ft in the formulas):

* low altitude, h < 1000 ft: ``L_w = h``, ``L_u = L_v = h / (0.177 + 0.000823 h)^1.2``;
  ``σ_w = 0.1 W20``, ``σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4`` with the
  wind at 20 ft ``W20`` = 15, 30, 45 kt for light, moderate, severe;
* medium/high altitude, h >= 2000 ft: ``L_u = L_v = L_w = 1750 ft``, isotropic σ
  from the probability-of-exceedance table of MIL-F-8785C (Fig. 7) for
  10⁻² (light), 10⁻³ (moderate) and 10⁻⁵ (severe);
* in between, σ and L are interpolated linearly in altitude.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..units import FT, KT

# MIL-F-8785C Fig. 7 (also MIL-HDBK-1797): σ (ft/s) of medium/high-altitude turbulence
# against altitude (ft) for the probabilities of exceedance used by "light" (1e-2),
# "moderate" (1e-3) and "severe" (1e-5).
_POE_ALT_FT = np.array([500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0,
                        75000.0, 80000.0])
_POE_SIGMA_FTPS = {
    "light": np.array([6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0]),
    "moderate": np.array([8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0]),
    "severe": np.array([15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1]),
}
_W20_KT = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
_LOW_FT, _HIGH_FT = 1000.0, 2000.0
_MIN_ALT_FT = 10.0  # the low-altitude forms are not defined at the ground


@dataclass(frozen=True)
class DrydenParameters:
    """Intensities and scale lengths at one altitude.

    Attributes
    ----------
    sigma_u, sigma_v, sigma_w : float
        Gust standard deviations, m/s.
    L_u, L_v, L_w : float
        Scale lengths, m.
    regime : str
        ``"low"``, ``"transition"`` or ``"medium/high"``.
    """

    sigma_u: float
    sigma_v: float
    sigma_w: float
    L_u: float
    L_v: float
    L_w: float
    regime: str


def _low(h_ft: float, sigma_w_ftps: float) -> tuple[float, float, float, float]:
    h = max(h_ft, _MIN_ALT_FT)
    d = 0.177 + 0.000823 * h
    L_u = h / d**1.2
    return sigma_w_ftps / d**0.4, sigma_w_ftps, L_u, h


def dryden_parameters(altitude_m: float, intensity: str | float) -> DrydenParameters:
    """Dryden intensities and scale lengths (MIL-F-8785C).

    Parameters
    ----------
    altitude_m : float
        Altitude above ground, m.
    intensity : {"light", "moderate", "severe"} or float
        Severity, or a vertical gust σ_w in m/s (σ_u, σ_v then follow from the
        low-altitude ratios; they are equal to σ_w at medium/high altitude).

    Returns
    -------
    DrydenParameters

    Raises
    ------
    ConfigError
        For an unknown intensity or a negative or non-finite altitude.
    """
    h_m = float(altitude_m)
    if not np.isfinite(h_m) or h_m < 0:
        raise ConfigError(f"turbulence: altitude must be a finite number >= 0 m, got {altitude_m!r}")
    h_ft = h_m / FT
    if isinstance(intensity, str):
        key = intensity.strip().lower()
        if key not in _W20_KT:
            raise ConfigError(f"turbulence: intensity must be light, moderate, severe or a sigma in m/s, got {intensity!r}")
        sw_low = 0.1 * _W20_KT[key] * KT / FT  # ft/s
        sw_high = float(np.interp(max(h_ft, _HIGH_FT), _POE_ALT_FT, _POE_SIGMA_FTPS[key]))
    else:
        try:
            s = float(intensity)
        except (TypeError, ValueError):
            raise ConfigError(f"turbulence: intensity must be light, moderate, severe or a sigma in m/s, got {intensity!r}") from None
        if not np.isfinite(s) or s < 0:
            raise ConfigError(f"turbulence: sigma must be a finite number >= 0 m/s, got {intensity!r}")
        sw_low = sw_high = s / FT
    if h_ft <= _LOW_FT:
        su, sw, Lu, Lw = _low(h_ft, sw_low)
        out = (su, su, sw, Lu, Lu, Lw, "low")
    elif h_ft >= _HIGH_FT:
        out = (sw_high, sw_high, sw_high, 1750.0, 1750.0, 1750.0, "medium/high")
    else:
        su0, sw0, Lu0, Lw0 = _low(_LOW_FT, sw_low)
        f = (h_ft - _LOW_FT) / (_HIGH_FT - _LOW_FT)
        su = su0 + f * (sw_high - su0)
        sw = sw0 + f * (sw_high - sw0)
        Lu = Lu0 + f * (1750.0 - Lu0)
        Lw = Lw0 + f * (1750.0 - Lw0)
        out = (su, su, sw, Lu, Lu, Lw, "transition")
    su, sv, sw, Lu, Lv, Lw, regime = out
    return DrydenParameters(su * FT, sv * FT, sw * FT, Lu * FT, Lv * FT, Lw * FT, regime)


def dryden_filters(V_mps: float, params: DrydenParameters, span_m: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Continuous Dryden shaping filters ``(num, den)`` in s, for unit-PSD white noise.

    Driven by white noise of one-sided PSD 1 per rad/s, each filter output has
    the one-sided Dryden PSD ``|H(jω)|²`` and the stated variance.

    Parameters
    ----------
    V_mps : float
        True airspeed, m/s.
    params : DrydenParameters
        Intensities and scale lengths.
    span_m : float
        Wing span, m (for ``p_g``).

    Returns
    -------
    dict
        ``{"u_g", "v_g", "w_g", "p_g"}`` → (numerator, denominator) coefficients,
        highest power first.
    """
    V = float(V_mps)
    p = params
    out = {
        "u_g": (np.array([p.sigma_u * math.sqrt(2 * p.L_u / (math.pi * V))]), np.array([p.L_u / V, 1.0])),
    }
    for name, s, L in (("v_g", p.sigma_v, p.L_v), ("w_g", p.sigma_w, p.L_w)):
        k = s * math.sqrt(L / (math.pi * V))
        T = L / V
        out[name] = (np.array([k * math.sqrt(3.0) * T, k]), np.array([T * T, 2 * T, 1.0]))
    kp = p.sigma_w * math.sqrt(0.8 / V) * (math.pi / (4 * span_m)) ** (1 / 6) / p.L_w ** (1 / 3)
    out["p_g"] = (np.array([kp]), np.array([4 * span_m / (math.pi * V), 1.0]))
    return out


def dryden_psd(omega: np.ndarray, V_mps: float, params: DrydenParameters, span_m: float) -> dict[str, np.ndarray]:
    """Analytic one-sided Dryden PSDs (per rad/s) at angular frequencies ``omega`` (rad/s).

    Returns
    -------
    dict
        ``u_g, v_g, w_g`` in (m/s)²/(rad/s), ``p_g`` in (rad/s)²/(rad/s).
    """
    w = np.asarray(omega, dtype=np.float64)
    V, p, b = float(V_mps), params, float(span_m)
    out = {"u_g": p.sigma_u**2 * 2 * p.L_u / (math.pi * V) / (1 + (p.L_u * w / V) ** 2)}
    for name, s, L in (("v_g", p.sigma_v, p.L_v), ("w_g", p.sigma_w, p.L_w)):
        x = (L * w / V) ** 2
        out[name] = s**2 * L / (math.pi * V) * (1 + 3 * x) / (1 + x) ** 2
    out["p_g"] = (p.sigma_w**2 / (V * p.L_w) * 0.8 * (math.pi * p.L_w / (4 * b)) ** (1 / 3)
                  / (1 + (4 * b * w / (math.pi * V)) ** 2))
    return out


@functools.lru_cache(maxsize=64)
def _discretise(num: tuple[float, ...], den: tuple[float, ...], dt: float) -> tuple[Any, ...]:
    """Exact discrete form of a shaping filter (cached: a simulation calls it with the same filters).

    Returns ``(ns, sqrt_P, Phi, C, filters, a)``: state count, a square root of
    the stationary covariance, the transition matrix, the output row, the
    ``(b_j, a)`` of the response to each independent increment component, and
    the characteristic polynomial of Φ.
    """
    from scipy.linalg import expm, solve_continuous_lyapunov
    from scipy.signal import ss2tf, tf2ss

    A, B, C, _ = tf2ss(np.array(num), np.array(den))
    ns = A.shape[0]
    Qc = math.pi * (B @ B.T)
    Phi = expm(A * dt)
    P = solve_continuous_lyapunov(A, -Qc)
    P = 0.5 * (P + P.T)
    # Increment covariance Q_d = ∫_0^dt e^{Aτ} Qc e^{Aᵀτ} dτ.  For a stationary process it is
    # exactly P − Φ P Φᵀ; this form avoids Van Loan's e^{−A dt}, which overflows when a filter
    # is much faster than the step (the roll gust of a small aircraft at high speed).
    Qd = P - Phi @ P @ Phi.T
    Qd = 0.5 * (Qd + Qd.T)

    def sqrtm_psd(S: np.ndarray) -> np.ndarray:
        w, V = np.linalg.eigh(S)
        return V * np.sqrt(np.clip(w, 0.0, None))

    Lq = sqrtm_psd(Qd)
    filters = []
    for j in range(ns):
        b, a = ss2tf(Phi, Lq[:, j:j + 1], C, np.zeros((1, 1)))
        filters.append((b[0], a))
    return ns, sqrtm_psd(P), Phi, C, tuple(filters), filters[0][1]


def _realise(num: np.ndarray, den: np.ndarray, dt: float, n: int, rng: np.random.Generator) -> np.ndarray:
    """Stationary samples of the output of ``num/den`` driven by white noise of one-sided PSD 1 per rad/s.

    The white noise then has intensity ``π`` (E[w(t) w(s)] = π δ(t − s)), the
    continuous state-space form is discretised exactly (transition
    ``Φ = e^{A dt}``, increment covariance ``Q_d = ∫ e^{Aτ} B π Bᵀ e^{Aᵀτ} dτ
    = P − Φ P Φᵀ``) and the initial state is drawn from the stationary
    covariance ``P`` (``A P + P Aᵀ + π B Bᵀ = 0``).  The state recursion is evaluated by
    ``lfilter`` as the sum of the responses to each independent noise component
    plus the free response from the initial state.
    """
    from scipy.signal import lfilter, lfiltic

    ns, sqrt_P, Phi, C, filters, a = _discretise(tuple(map(float, num)), tuple(map(float, den)), float(dt))
    e = rng.standard_normal((ns, n))
    x0 = sqrt_P @ rng.standard_normal(ns)
    y = np.zeros(n)
    for j, (b, a_j) in enumerate(filters):
        y += lfilter(b, a_j, e[j])
    # free response y_k = C Φ^k x0: follows the characteristic recursion of Φ (Cayley–Hamilton);
    # lfiltic sets it up from the "past" outputs C Φ^-1 x0, C Φ^-2 x0, ...
    if np.linalg.cond(Phi) < 1e10:
        Phi_inv = np.linalg.inv(Phi)
        past, xk = [], x0.copy()
        for _ in range(ns):
            xk = Phi_inv @ xk
            past.append(float((C @ xk)[0]))
        zi = lfiltic([1.0], a, past)
        y += lfilter([1.0], a, np.zeros(n), zi=zi)[0]
    else:
        # a filter much faster than the step: the initial state is gone after a few samples
        xk = x0.copy()
        for k in range(n):
            y[k] += float((C @ xk)[0])
            xk = Phi @ xk
            if not np.any(np.abs(xk) > 1e-300):
                break
    return y


def dryden(
    t: np.ndarray,
    V_mps: float,
    altitude_m: float,
    intensity: str | float,
    span_m: float,
    rng: np.random.Generator | int,
) -> dict[str, np.ndarray]:
    """Dryden turbulence time histories.

    Parameters
    ----------
    t : numpy.ndarray
        Uniform time base, s.
    V_mps : float
        True airspeed, m/s (> 0).
    altitude_m : float
        Altitude above ground, m.
    intensity : {"light", "moderate", "severe"} or float
        Severity or vertical gust σ_w, m/s (see :func:`dryden_parameters`).
    span_m : float
        Wing span, m.
    rng : numpy.random.Generator or int
        Random source; the same generator state (or seed) gives the same gusts.

    Returns
    -------
    dict of str to numpy.ndarray
        ``u_g, v_g, w_g`` (m/s, body axes) and ``p_g`` (rad/s), stationary from the first sample.

    Raises
    ------
    ConfigError
        For a non-uniform time base, a non-positive speed or span, or a bad intensity.
    """
    tt = np.asarray(t, dtype=np.float64)
    if tt.ndim != 1 or tt.size < 2:
        raise ConfigError("turbulence: time base must be 1-D with at least 2 samples")
    d = np.diff(tt)
    dt = float((tt[-1] - tt[0]) / (tt.size - 1))
    if dt <= 0 or not np.allclose(d, dt, rtol=1e-6, atol=1e-9):
        raise ConfigError("turbulence: time base must be uniform and increasing")
    V = float(V_mps)
    if not np.isfinite(V) or V <= 0:
        raise ConfigError(f"turbulence: airspeed must be positive, got {V_mps!r} m/s")
    b = float(span_m)
    if not np.isfinite(b) or b <= 0:
        raise ConfigError(f"turbulence: span must be positive, got {span_m!r} m")
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        gen = np.random.default_rng(int(rng))
    elif isinstance(rng, np.random.Generator):
        gen = rng
    else:
        raise ConfigError(f"turbulence: rng must be a numpy Generator or an int seed, got {type(rng).__name__}")
    params = dryden_parameters(altitude_m, intensity)
    filters = dryden_filters(V, params, b)
    out = {}
    for name in ("u_g", "v_g", "w_g", "p_g"):
        num, den = filters[name]
        out[name] = _realise(num, den, dt, tt.size, gen)
    return out
