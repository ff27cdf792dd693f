"""Knowledge blending: a Kalman filter over maneuvers and flights (seed 002 §2.1.4).

The derivatives are the filter's state, assumed constant (Φ = I, seed 002 eq. 2.28)
but with process noise so that their confidence decays while no good maneuver comes
(eq. 2.17).  Each new estimate (one maneuver's, or one flight's) is a measurement of
some of the states (H selects them, eq. 2.13) with covariance

    R = C_est · (1 + g(f)),   g(f) = K_R (1 − exp(−(f − μ_f)² / 2σ_f²))   (eq. 2.18)

``C_est`` the estimate's own covariance (its σ, corrected for coloured residuals) and
``g`` seed 002's frequency-content term: a maneuver whose dominant frequency ``f``
sits on the aircraft's natural frequency ``μ_f`` is trusted as its σ says; one far
from it gets up to ``1 + K_R`` times that variance.  Seed 002 uses ``R = g(f) I``
alone (absolute units of its one parameter); the multiplicative form keeps R in each
parameter's own unit and lets the estimator's σ carry the noise and excitation.

Process noise grows each variance by ``(q_rel · s_j)² · Δt / 3600`` over ``Δt`` s of
flight without measurements, ``s_j`` the parameter's scale (the larger of its |value|
and ``q_floor``): ``q_rel`` is the relative σ gained in one hour.

Pure numbers in, frozen results out; no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

import numpy as np


def frequency_covariance_factor(f_hz: float | np.ndarray, mu_f_hz: float, sigma_f_hz: float,
                                k_r: float) -> float | np.ndarray:
    """Seed 002 eq. 2.18: ``K_R (1 − exp(−(f − μ_f)² / (2 σ_f²)))``.

    Parameters
    ----------
    f_hz : float or numpy.ndarray
        Dominant frequency of the maneuver, Hz.
    mu_f_hz : float
        Natural frequency of the mode the maneuver should excite, Hz.
    sigma_f_hz : float
        Tolerance around it, Hz (> 0).
    k_r : float
        Largest value (f far from μ_f); dimensionless here (a variance factor).

    Returns
    -------
    float or numpy.ndarray
        0 at ``f = μ_f``, rising to ``k_r``.
    """
    if not sigma_f_hz > 0:
        raise ValueError(f"sigma_f must be > 0 Hz, got {sigma_f_hz}")
    f = np.asarray(f_hz, dtype=float)
    g = k_r * (1.0 - np.exp(-((f - mu_f_hz) ** 2) / (2.0 * sigma_f_hz ** 2)))
    return float(g) if g.ndim == 0 else g


@dataclass(frozen=True)
class BlendState:
    """Blended knowledge of a set of parameters.

    Attributes
    ----------
    names : tuple of str
        Parameter names (``Cm_alpha``, ``Cm_de``...).
    values : numpy.ndarray
        Blended values, each in its own unit (1/rad for derivatives).
    cov : numpy.ndarray
        Their covariance, unit².
    time_s : float
        Flight time the state refers to, s (accumulated over flights for a fleet history).
    n_updates : int
        Measurements blended in so far.
    """

    names: tuple[str, ...] = ()
    values: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cov: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    time_s: float = 0.0
    n_updates: int = 0

    def stderr(self) -> np.ndarray:
        """σ of each parameter, its unit."""
        return np.sqrt(np.clip(np.diag(self.cov), 0.0, None))

    def value(self, name: str) -> tuple[float, float]:
        """``(value, σ)`` of ``name``; ``(nan, inf)`` when it is not known."""
        if name not in self.names:
            return math.nan, math.inf
        i = self.names.index(name)
        return float(self.values[i]), float(math.sqrt(max(self.cov[i, i], 0.0)))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (lists)."""
        return {"names": list(self.names), "values": [float(v) for v in self.values],
                "cov": [[float(c) for c in row] for row in self.cov], "time_s": float(self.time_s),
                "n_updates": int(self.n_updates)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "BlendState":
        """Inverse of :meth:`to_dict`."""
        names = tuple(str(n) for n in d["names"])
        values = np.asarray(d["values"], dtype=float).reshape(len(names))
        cov = np.asarray(d["cov"], dtype=float).reshape(len(names), len(names))
        return cls(names, values, cov, float(d.get("time_s", 0.0)), int(d.get("n_updates", 0)))


def prior_state(values: Mapping[str, float], rel_sigma: float, abs_sigma: float = 0.0,
                time_s: float = 0.0) -> BlendState:
    """A diagonal prior from a-priori values (the config's ``[aero]``).

    Parameters
    ----------
    values : mapping
        ``{name: value}``.
    rel_sigma : float
        Prior σ as a fraction of |value|.
    abs_sigma : float
        Smallest prior σ (for values near zero), same unit as the values.
    time_s : float
        Time the prior refers to, s.
    """
    names = tuple(values)
    v = np.array([float(values[n]) for n in names])
    s = np.maximum(rel_sigma * np.abs(v), abs_sigma)
    return BlendState(names, v, np.diag(s ** 2), time_s, 0)


def predict(state: BlendState, to_time_s: float, q_rel: float, q_floor: float) -> BlendState:
    """Propagate to ``to_time_s``: values unchanged (Φ = I), variances grown by process noise.

    Parameters
    ----------
    state : BlendState
    to_time_s : float
        New time, s (earlier times leave the state as it is).
    q_rel : float
        Relative σ gained per hour of flight without measurements.
    q_floor : float
        Smallest parameter scale for the process noise (absolute, the parameters' unit).
    """
    dt = float(to_time_s) - state.time_s
    if dt <= 0 or not state.names:
        return replace(state, time_s=max(state.time_s, float(to_time_s)))
    scale = np.maximum(np.abs(state.values), q_floor)
    Q = np.diag((q_rel * scale) ** 2 * dt / 3600.0)
    return replace(state, cov=state.cov + Q, time_s=float(to_time_s))


def update(state: BlendState, names: Sequence[str], values: np.ndarray, cov: np.ndarray,
           r_factor: float = 1.0) -> BlendState:
    """Blend one estimate into the state (Kalman measurement update, seed 002 eq. 2.15).

    Parameters not yet in the state are added with the estimate's value and variance
    (a diffuse prior: the first measurement of a parameter is taken as it is).

    Parameters
    ----------
    state : BlendState
    names : sequence of str
        Names of the estimated parameters.
    values : numpy.ndarray
        Estimated values, their units.
    cov : numpy.ndarray
        Their covariance, unit².
    r_factor : float
        Measurement-covariance factor ``1 + g(f)`` (:func:`frequency_covariance_factor`).

    Returns
    -------
    BlendState
    """
    names = list(names)
    z = np.asarray(values, dtype=float)
    R = np.asarray(cov, dtype=float) * float(r_factor)
    ok = np.isfinite(z) & np.isfinite(np.diag(R)) & (np.diag(R) > 0)
    names = [n for n, k in zip(names, ok) if k]
    z, R = z[ok], R[np.ix_(ok, ok)]
    if not names:
        return state
    new = [n for n in names if n not in state.names]
    all_names = tuple(state.names) + tuple(new)
    x = np.concatenate([state.values, np.zeros(len(new))])
    P = np.zeros((len(all_names),) * 2)
    P[: len(state.names), : len(state.names)] = state.cov
    idx_z = [names.index(n) for n in new]
    if new:
        sl = slice(len(state.names), len(all_names))
        x[sl] = z[idx_z]
        P[sl, sl] = R[np.ix_(idx_z, idx_z)]
    old = [i for i, n in enumerate(names) if n not in new]  # measurements of known states
    if old:
        H = np.zeros((len(old), len(all_names)))
        for r, i in enumerate(old):
            H[r, all_names.index(names[i])] = 1.0
        Ro = R[np.ix_(old, old)]
        S = H @ P @ H.T + Ro
        K = np.linalg.solve(S, H @ P).T  # P Hᵀ S⁻¹ (S, P symmetric)
        x = x + K @ (z[old] - H @ x)
        A = np.eye(len(all_names)) - K @ H
        P = A @ P @ A.T + K @ Ro @ K.T  # Joseph form: stays symmetric positive
        P = 0.5 * (P + P.T)
    return BlendState(all_names, x, P, state.time_s, state.n_updates + 1)


def innovation(state: BlendState, names: Sequence[str], values: np.ndarray,
               cov: np.ndarray) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Innovation of an estimate against the state: ``(names, ν, S)`` over the shared names.

    ``ν = z − x`` and ``S = C_est + P`` (the prediction error covariance); empty when
    no name is shared.
    """
    names = list(names)
    shared = [n for n in names if n in state.names]
    iz = [names.index(n) for n in shared]
    ix = [state.names.index(n) for n in shared]
    z = np.asarray(values, dtype=float)[iz]
    nu = z - state.values[ix]
    S = np.asarray(cov, dtype=float)[np.ix_(iz, iz)] + state.cov[np.ix_(ix, ix)]
    return shared, nu, S
