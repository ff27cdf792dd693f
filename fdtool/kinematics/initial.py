"""Initial states of the kinematic reconstruction from the measurements.

One job: the value of each state at the start of a segment, taken from the data in
one of three ways (``CompatSettings.initial_values``):

* ``mean`` — the mean of the first 0.1 s (fdtool's default; ψ from the first sample);
* ``first`` — the first sample;
* ``smoothed`` — SIDPAC's end-point estimate (``xsmep``): the samples next to the
  start are low-pass filtered at ``smooth_hz`` with a one-sided kernel that never
  uses the (noisiest) end sample itself, a least-squares line through the three
  filtered samples next to the end is extrapolated to it.

Body velocity comes from the air data (``u, v, w`` from ``V, α, β``) or, without
air data, from the inertial velocity rotated into body axes.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from ..flight import FlightData
from . import equations as eq
from .parameters import VEL

#: ways of taking the initial states from the data
INITIAL_VALUES = ("mean", "first", "smoothed")

#: filtered samples next to the end through which the line is extrapolated
_N_EXTRAPOLATED = 3


def endpoint_kernel(n: int, cutoff_hz: float, dt: float) -> tuple[float, np.ndarray]:
    """Weights of the one-sided low-pass filter of :func:`endpoint_estimate`.

    An ideal low-pass at ``cutoff_hz`` whose transition band is a half cosine up to
    ``cutoff_hz + π/(m dt)`` (m = the half-length, about n/2 samples); in the time
    domain ``h_k = π/(2 k dt) · (sin ω₂kdt + sin ω₁kdt) / (π² − ((ω₂ − ω₁) k dt)²)``,
    normalised so that ``h₀ + 2 Σ h_k = 1``.

    Parameters
    ----------
    n : int
        Samples in the record.
    cutoff_hz : float
        Cut-off frequency, Hz.
    dt : float
        Sample interval, s.

    Returns
    -------
    h0 : float
        Weight of the sample itself.
    h : array, shape (m,)
        Weights of the samples 1..m away (each used twice: the filter is folded onto one side).
    """
    m = int(round(n / 2.0 - 0.1))
    w1 = 2.0 * math.pi * cutoff_hz
    w2 = 2.0 * math.pi * (cutoff_hz + math.pi / (m * dt))
    k = np.arange(1, m + 1) * dt
    h = (math.pi / (2.0 * k)) * (np.sin(w2 * k) + np.sin(w1 * k)) / (math.pi ** 2 - ((w2 - w1) * k) ** 2)
    h0 = cutoff_hz + w2 / (2.0 * math.pi)
    total = h0 + 2.0 * float(np.sum(h))
    return h0 / total, h / total


def endpoint_estimate(x: np.ndarray, cutoff_hz: float, dt: float) -> np.ndarray:
    """Smoothed value at the first sample of a noisy record (SIDPAC's ``xsmep``, start only).

    Parameters
    ----------
    x : array, shape (n,) or (n, k)
        Samples (any unit), n ≥ 10.
    cutoff_hz : float
        Low-pass cut-off, Hz.
    dt : float
        Sample interval, s.

    Returns
    -------
    array, shape () or (k,)
        Estimate of the signal at the first sample, in the unit of ``x``.
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    h0, h = endpoint_kernel(n, cutoff_hz, dt)
    m = h.size
    # filtered samples 1..3: the sample itself plus both halves of the kernel folded forward
    pts = np.stack([h0 * x[i] + 2.0 * np.tensordot(h, x[i + 1:i + 1 + m], axes=(0, 0))
                    for i in range(1, 1 + _N_EXTRAPOLATED)])
    design = np.column_stack([np.ones(_N_EXTRAPOLATED), dt * np.arange(1, 1 + _N_EXTRAPOLATED)])
    coef, *_ = np.linalg.lstsq(design, pts.reshape(_N_EXTRAPOLATED, -1), rcond=None)
    return coef[0].reshape(x.shape[1:])


def initial_state(flight: FlightData, i0: int, i1: int, mode: str, how: str = "mean",
                  smooth_hz: float = 2.0) -> dict[str, float]:
    """Initial states of the segment ``[i0, i1)`` from the measurements.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (SI).
    i0, i1 : int
        Sample range of the segment.
    mode : str
        ``"air data"`` (body velocity from V, α, β) or ``"inertial"`` (from vn, ve, vd).
    how : str
        One of :data:`INITIAL_VALUES`.
    smooth_hz : float
        Cut-off of the ``smoothed`` estimate, Hz.

    Returns
    -------
    dict
        ``u v w`` (m/s), ``phi theta psi`` (rad), ``h`` (m).
    """
    if how not in INITIAL_VALUES:
        raise ConfigError(f"compat.initial_values = {how!r}: use one of {', '.join(INITIAL_VALUES)}")
    if how == "mean":
        return _mean_state(flight, i0, mode)
    sl = slice(i0, i1)

    def series(c: str, default: float = 0.0) -> np.ndarray:
        if c not in flight:
            return np.full(i1 - i0, default)
        x = np.array(flight.values(c)[sl], dtype=float)
        good = np.isfinite(x)
        if not good.any():
            return np.full(i1 - i0, default)
        if not good.all():  # dropouts: bridge them so that the filter sees a continuous record
            x = np.interp(np.arange(x.size), np.flatnonzero(good), x[good])
        return x

    phi, theta, psi = series("phi"), series("theta"), series("psi")
    if "psi" in flight:
        psi = np.unwrap(psi)
    if mode == "air data" and "V" in flight:
        uvw = eq.body_velocity(series("V"), series("alpha"), series("beta"))
    elif all(c in flight for c in VEL):
        C = eq.dcm_body_to_ned(phi, theta, psi)
        uvw = np.einsum("jin,jn->in", C, np.stack([series(c) for c in VEL]))
    else:
        uvw = eq.body_velocity(np.full(i1 - i0, 50.0), series("alpha"), series("beta"))
    cols = np.column_stack([uvw[0], uvw[1], uvw[2], phi, theta, psi, series("h")])
    vals = cols[0] if how == "first" else endpoint_estimate(cols, smooth_hz, flight.dt)
    return dict(zip(("u", "v", "w", "phi", "theta", "psi", "h"), (float(v) for v in vals)))


def _mean_state(flight: FlightData, i0: int, mode: str) -> dict[str, float]:
    """Initial states from the measurements averaged over the first 0.1 s of a segment."""
    k = max(1, int(round(0.1 / flight.dt)))
    sl = slice(i0, i0 + k)

    def m(c: str, default: float = 0.0) -> float:
        if c not in flight:
            return default
        x = flight.values(c)[sl]
        x = x[np.isfinite(x)]
        return float(np.mean(x)) if x.size else default

    phi, theta, psi = m("phi"), m("theta"), m("psi")
    if "psi" in flight:
        psi = float(flight.values("psi")[i0])
    if mode == "air data":
        V = m("V", float("nan"))
        if not np.isfinite(V):
            if all(c in flight for c in VEL):
                vb = eq.dcm_body_to_ned(phi, theta, psi).T @ np.array([m(c) for c in VEL])
                V = float(np.linalg.norm(vb))
            else:
                V = 50.0
        uvw = eq.body_velocity(V, m("alpha"), m("beta"))
    else:
        uvw = eq.dcm_body_to_ned(phi, theta, psi).T @ np.array([m(c) for c in VEL])
    return {"u": float(uvw[0]), "v": float(uvw[1]), "w": float(uvw[2]), "phi": phi, "theta": theta,
            "psi": psi, "h": m("h")}
