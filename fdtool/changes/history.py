"""Blending over a flight's maneuvers, and the failure probability of each surface over it."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..aircraft import AircraftConfig
from ..errors import FdtoolError
from .blending import BlendState, frequency_covariance_factor, predict, prior_state, update
from .maneuver_fits import ManeuverEstimate
from .probability import (
    combined_failure_probability,
    empirical_failure_probability,
    servo_failure_cdf,
    trust_gain,
)
from .settings import ChangeSettings

#: control power of each surface: the parameter that says how well it works
CONTROL_POWER = {"de": ("Cm_de", "Cm_de_right", "Cm_de_left"), "da": ("Cl_da",), "dr": ("Cn_dr",)}


def natural_frequencies(aircraft: AircraftConfig) -> dict[str, float]:
    """Natural frequency of the short period and of the Dutch roll, Hz (seed 002's μ_f).

    From the linear model of the config's a-priori ``[aero]`` derivatives about its trim:
    the oscillatory pair of each block with the highest frequency.  Empty when the
    config has no aerodynamic model.
    """
    from ..sim.linear import build_state_space

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ss = build_state_space(aircraft)
    except (FdtoolError, KeyError, ValueError, np.linalg.LinAlgError):
        return {}
    out = {}
    for axis in ("longitudinal", "lateral"):
        if axis == "longitudinal" and not ss.longitudinal:
            continue
        lam = ss.eigenvalues(axis)
        osc = lam[np.abs(lam.imag) > 1e-6]
        if osc.size:
            out[axis] = float(np.max(np.abs(osc)) / (2.0 * math.pi))
    return out


@dataclass(frozen=True)
class BlendStep:
    """The blended state after one maneuver.

    Attributes
    ----------
    t : float
        End of the maneuver's window, s.
    model : str
        Model of the estimate blended in.
    r_factor : float
        Its measurement-covariance factor ``1 + g(f)`` (seed 002 eq. 2.18).
    state : BlendState
        The state after the update.
    """

    t: float
    model: str
    r_factor: float
    state: BlendState


@dataclass(frozen=True)
class BlendHistory:
    """Blended values over a flight.

    Attributes
    ----------
    prior : BlendState
        Before the first maneuver.
    steps : tuple of BlendStep
        After each maneuver, in time order.
    resets : tuple of float
        Times of the changes at which the changed models' knowledge was restarted, s.
    natural_freq_hz : dict
        μ_f used per axis, Hz.
    """

    prior: BlendState
    steps: tuple[BlendStep, ...]
    resets: tuple[float, ...] = ()
    natural_freq_hz: Mapping[str, float] = None  # type: ignore[assignment]

    @property
    def final(self) -> BlendState:
        """The state after the last maneuver."""
        return self.steps[-1].state if self.steps else self.prior

    def series(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(t, value, σ)`` of one parameter over the flight (steps where it is known)."""
        t, v, s = [], [], []
        for st in self.steps:
            val, sd = st.state.value(name)
            if math.isfinite(val):
                t.append(st.t)
                v.append(val)
                s.append(sd)
        return np.array(t), np.array(v), np.array(s)


def aero_prior(aircraft: AircraftConfig, names: Sequence[str], settings: ChangeSettings) -> BlendState:
    """The config's ``[aero]`` values of ``names`` as a diagonal prior."""
    vals = {n: float(aircraft.aero[n]) for n in names if n in (aircraft.aero or {})}
    return prior_state(vals, settings.prior_rel_sigma, settings.prior_abs_sigma)


def blend_flight(estimates: Sequence[ManeuverEstimate], aircraft: AircraftConfig,
                 settings: ChangeSettings | None = None, prior: BlendState | None = None,
                 resets: Sequence[tuple[float, Sequence[str]]] = ()) -> BlendHistory:
    """Blend the maneuvers' estimates in time order (Kalman filter, seed 002 §2.1.4).

    Parameters
    ----------
    estimates : sequence of ManeuverEstimate
        Per-maneuver estimates.
    aircraft : AircraftConfig
        Its ``[aero]`` is the prior when ``prior`` is not given; its linear model gives μ_f.
    settings : ChangeSettings, optional
        ``k_r``, ``sigma_f_rel``, ``q_rel``, ``q_floor``, prior σ.
    prior : BlendState, optional
        Knowledge before the flight (a fleet history's state).
    resets : sequence of (float, sequence of str)
        Detected changes: at each time the named parameters are forgotten, so that the
        first estimate after the change is taken as it is (a failed surface's old value is
        no prior for its new one).
    """
    settings = settings or ChangeSettings()
    ests = sorted(estimates, key=lambda e: (e.t_end, e.model))
    all_names = sorted({n for e in ests for n in e.names})
    state = prior if prior is not None else aero_prior(aircraft, all_names, settings)
    first = state
    t0 = state.time_s
    mu = natural_frequencies(aircraft)
    pending = sorted(resets, key=lambda r: r[0])
    steps = []
    for e in ests:
        while pending and pending[0][0] <= e.t_start:
            _, names = pending.pop(0)
            keep = [i for i, n in enumerate(state.names) if n not in set(names)]
            state = BlendState(tuple(state.names[i] for i in keep), state.values[keep],
                               state.cov[np.ix_(keep, keep)], state.time_s, state.n_updates)
        state = predict(state, t0 + e.t_end, settings.q_rel, settings.q_floor)
        f_mu = mu.get(e.axis)
        r = 1.0
        if f_mu and math.isfinite(e.dominant_freq_hz):
            r = 1.0 + float(frequency_covariance_factor(e.dominant_freq_hz, f_mu, settings.sigma_f_rel * f_mu,
                                                        settings.k_r))
        state = update(state, e.names, e.values, e.cov, r)
        steps.append(BlendStep(float(e.t_end), e.model, r, state))
    return BlendHistory(prior=first, steps=tuple(steps), resets=tuple(t for t, _ in resets),
                        natural_freq_hz=dict(mu))


@dataclass(frozen=True)
class FailureProbability:
    """Probability that a surface has failed, over a flight (seed 002 §2.2).

    Attributes
    ----------
    surface : str
        ``de``, ``da`` or ``dr``.
    parameter : str
        Its control power (``Cm_de``...).
    nominal, tolerance : float
        Nominal control power and the empirical model's tolerance, 1/rad.
    t : numpy.ndarray
        Times, s of flight.
    value, stderr : numpy.ndarray
        Blended control power and σ, 1/rad.
    p_theoretical, p_empirical, k_s, p : numpy.ndarray
        Eq. 2.20, eq. 2.33, eq. 2.22 and the combined eq. 2.21 at each time.
    """

    surface: str
    parameter: str
    nominal: float
    tolerance: float
    t: np.ndarray
    value: np.ndarray
    stderr: np.ndarray
    p_theoretical: np.ndarray
    p_empirical: np.ndarray
    k_s: np.ndarray
    p: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"surface": self.surface, "parameter": self.parameter, "nominal": self.nominal,
                "tolerance": self.tolerance,
                **{k: [float(x) for x in getattr(self, k)]
                   for k in ("t", "value", "stderr", "p_theoretical", "p_empirical", "k_s", "p")}}


def failure_probabilities(history: BlendHistory, aircraft: AircraftConfig,
                          settings: ChangeSettings | None = None,
                          flight_start_h: float = 0.0,
                          stuck: Mapping[str, float] | None = None) -> list[FailureProbability]:
    """Theoretical, empirical and combined failure probability of each surface over the flight.

    Parameters
    ----------
    history : BlendHistory
        The flight's blended values.
    aircraft : AircraftConfig
        Nominal control powers from its ``[aero]`` (else the first blended value).
    settings : ChangeSettings, optional
        Servo model, tolerance, ``k_s``.
    flight_start_h : float
        Hours the servos had flown before this flight (added to ``servo_service_h``).
    stuck : mapping, optional
        ``{surface: t}``: a side of the surface found stuck from ``t`` (s; a split-surface
        asymmetry).  A stuck side has no control power, whatever the blended value of the
        sides' mean says: the empirical probability is 1 from then on.
    """
    settings = settings or ChangeSettings()
    out = []
    for surf, candidates in CONTROL_POWER.items():
        for name in candidates:
            t, v, s = history.series(name)
            if t.size:
                break
        else:
            continue
        nominal = float(aircraft.aero[name]) if name in (aircraft.aero or {}) else float(v[0])
        if name.endswith(("_left", "_right")) and "Cm_de" in (aircraft.aero or {}) and name not in aircraft.aero:
            nominal = 0.5 * float(aircraft.aero["Cm_de"])
        tol = settings.tolerance_rel * abs(nominal) if nominal else settings.prior_abs_sigma
        pt = np.asarray(servo_failure_cdf(t / 3600.0 + flight_start_h, settings.servo_mean_h,
                                          settings.servo_sigma_h, settings.servo_service_h), dtype=float)
        pe = np.array([empirical_failure_probability(x, nominal, tol) for x in v])
        if stuck and surf in stuck:
            pe = np.where(t >= stuck[surf], 1.0, pe)
        ks = np.array([trust_gain(x ** 2, tol, settings.k_s) for x in s])
        p = np.array([combined_failure_probability(a, b, c) for a, b, c in zip(pt, pe, ks)])
        out.append(FailureProbability(surf, name, nominal, tol, t, v, s, pt, pe, ks, p))
    return out
