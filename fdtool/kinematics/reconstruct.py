"""Output-error estimation of instrument errors by kinematic reconstruction.

The kinematic equations (:mod:`fdtool.kinematics.equations`) are integrated per
segment, driven by the measured specific forces and body rates corrected by bias
parameters; the reconstructed V, α, β (at the pitot and the vanes, i.e. with the
lever arms of the aircraft config), φ, θ, ψ, h and inertial velocity are compared
with the measured ones through scale-factor / bias (and optional delay and wind)
parameters.  The parameters and the per-segment initial states are found by
Levenberg–Marquardt–damped Gauss–Newton on the output-error cost with the
measurement-noise covariance R (diagonal) re-estimated every iteration, the
maximum-likelihood estimator with unknown R (Klein & Morelli 2006 §6.2;
Jategaonkar 2015 Ch. 4 and 10; SIDPAC ``dcmp`` / ``oe``).

Standard errors: the Cramér–Rao bound ``M⁻¹`` (``stderr_conventional``) and the
coloured-residual correction ``M⁻¹ [Σᵢ Σⱼ Sᵢᵀ R⁻¹ R̂ᵥᵥ(i−j) R⁻¹ Sⱼ] M⁻¹`` (Morelli &
Klein 1997) with the residual auto- and cross-correlations estimated per segment,
truncated where they die out and tapered (Bartlett) so that the estimate stays
positive.  With white residuals the two agree; real flight residuals are
coloured (turbulence, unmodelled sensor dynamics), where the CRB is optimistic
by factors of 2–5, so ``cov_type = "colored"`` (the default) reports the
corrected one.  Output error also treats the measured rates and accelerations as
exact; their noise integrates into random walks of the reconstructed attitude and
velocity that the fit absorbs into the biases (where no residual-based correction
can see it), so the covariance of that effect, found by propagating white noise of
the level measured on each input (:mod:`fdtool.kinematics.covariance`), is added to
``stderr`` (not to ``stderr_conventional``).  On simulated flights this brings the
95 % intervals from about 65 % to 95 % coverage.

Parameters the data cannot determine are found from the eigen-decomposition of
the normalised information matrix (near-singular directions) and from standard
errors too large to mean anything; they are fixed at their nominal value, the fit
is repeated, and they are reported with ``determined = False`` and ``value = NaN``.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import pandas as pd

from ..aircraft import AircraftConfig
from ..errors import ConfigError, ConvergenceWarning, DataQualityWarning, EstimationError, IdentifiabilityWarning
from ..flight import FlightData, ProcessingStep
from ..settings import CompatSettings
from . import equations as eq
from .covariance import colored_middle, input_noise_cov
from .result import TABLE_COLUMNS, CompatibilityResult

INPUTS = ("p", "q", "r", "ax", "ay", "az")
AIR = ("V", "alpha", "beta")
ATT = ("phi", "theta", "psi")
VEL = ("vn", "ve", "vd")
STATES = ("u", "v", "w", "phi", "theta", "psi", "h")
_STATE_UNIT = {"u": "m/s", "v": "m/s", "w": "m/s", "phi": "rad", "theta": "rad", "psi": "rad", "h": "m"}
_OUT_UNIT = {"V": "m/s", "alpha": "rad", "beta": "rad", "phi": "rad", "theta": "rad", "psi": "rad", "h": "m",
             "vn": "m/s", "ve": "m/s", "vd": "m/s"}
_DEG = math.pi / 180.0
#: smallest noise standard deviation assumed for an output, by unit (SI)
_R_FLOOR = {"m/s": 0.01, "rad": 0.001 * _DEG, "m": 0.01}


@dataclass(frozen=True)
class _Param:
    name: str
    kind: str          # "in_bias" (any input parameter), "out_scale", "out_bias", "delay", "wind", "x0"
    channel: str       # input/output channel or state name
    nominal: float
    step: float        # finite-difference step, SI
    limit: float       # a standard error above this means "not determined", SI
    unit: str
    segment: int = -1


def known_parameters() -> tuple[str, ...]:
    """Names of the selectable instrument-error parameters (``CompatSettings.estimate``)."""
    names = [f"{c}_bias" for c in INPUTS] + [f"{c}_scale" for c in INPUTS]
    for c in AIR + ATT:
        names += [f"{c}_scale", f"{c}_bias"]
    names += [f"{c}_delay" for c in AIR]
    names += ["wind_n", "wind_e", "wind_d"]
    return tuple(names)


def _spec(name: str, V_ref: float) -> _Param:
    """Kind, nominal, finite-difference step and 'undetermined' limit of a parameter."""
    if name.startswith("wind_"):
        return _Param(name, "wind", name, 0.0, 1e-4, 0.5 * V_ref, "m/s")
    chan, _, what = name.rpartition("_")
    if chan in INPUTS and what == "bias":
        if chan in ("p", "q", "r"):
            return _Param(name, "in_bias", chan, 0.0, 1e-6, 5.0 * _DEG, "rad/s")
        return _Param(name, "in_bias", chan, 0.0, 1e-4, 2.0, "m/s^2")
    if chan in INPUTS and what == "scale":
        # gyro / accelerometer scale factors enter the integration like the biases
        return _Param(name, "in_bias", chan, 1.0, 1e-6, 0.3, "1")
    if chan in AIR + ATT and what == "scale":
        return _Param(name, "out_scale", chan, 1.0, 1e-6, 0.3, "1")
    if chan in AIR + ATT and what == "bias":
        if chan == "V":
            return _Param(name, "out_bias", chan, 0.0, 1e-4, 0.2 * V_ref, "m/s")
        return _Param(name, "out_bias", chan, 0.0, 1e-6, 10.0 * _DEG, "rad")
    if what == "delay" and chan in AIR:
        return _Param(name, "delay", chan, 0.0, 1e-4, 0.5, "s")
    raise ConfigError(f"compat.estimate: unknown parameter {name!r} (known: {', '.join(known_parameters())})")


def _segments(flight: FlightData, segments: Any) -> list[tuple[int, int, float, float]]:
    t = flight.time
    if segments is None or (hasattr(segments, "__len__") and len(segments) == 0):
        ranges = [(float(t[0]), float(t[-1]))]
    else:
        ranges = []
        for s in segments:
            if hasattr(s, "t_start"):
                ranges.append((float(s.t_start), float(s.t_end)))
            else:
                a, b = s
                ranges.append((float(a), float(b)))
    out = []
    for a, b in ranges:
        i0 = int(np.searchsorted(t, a - 1e-9))
        i1 = int(np.searchsorted(t, b + 1e-9))
        if i1 - i0 < 20:
            raise EstimationError(
                f"compat: segment {a:g}:{b:g} s of flight {flight.flight_id!r} holds {i1 - i0} samples "
                f"(flight spans {t[0]:g}..{t[-1]:g} s); need at least 20")
        out.append((i0, i1, float(t[i0]), float(t[i1 - 1])))
    return out


def _deriv(x: np.ndarray, dt: float) -> np.ndarray:
    """Smoothed time derivative over a 0.2 s window, for angular accelerations (rad/s² from rad/s).

    The slope of a least-squares line (equivalently a quadratic Savitzky–Golay fit) over
    the window, ``Σ k x[i+k] / (dt Σ k²)``; central differences within half a window of
    the ends.
    """
    h = max(2, int(round(0.1 / dt)))
    out = np.gradient(x, dt)
    if x.size > 2 * h + 1:
        k = np.arange(-h, h + 1, dtype=float)
        # np.convolve flips the kernel, so pass it reversed to correlate with k
        out[h:-h] = np.convolve(x, k[::-1] / (dt * np.sum(k * k)), mode="valid")
    return out


class _Model:
    """Measured data of one flight plus the output-error model; evaluates outputs for parameter vectors."""

    def __init__(self, flight: FlightData, aircraft: AircraftConfig | None, outputs: list[str],
                 params: list[_Param], segs: list[tuple[int, int, float, float]]) -> None:
        self.t = flight.time
        self.dt = flight.dt
        self.outputs = outputs
        self.params = params
        self.segs = segs
        self.pqr = np.stack([flight.values(c) for c in ("p", "q", "r")])
        self.acc = np.stack([flight.values(c) for c in ("ax", "ay", "az")])
        if all(c in flight for c in ("pdot", "qdot", "rdot")):
            self.pqr_dot = np.stack([flight.values(c) for c in ("pdot", "qdot", "rdot")])
        else:
            self.pqr_dot = np.stack([_deriv(x, self.dt) for x in self.pqr])

        def pos(name: str) -> np.ndarray:
            if aircraft is None or name not in aircraft.sensors:
                return np.zeros(3)
            return aircraft.sensor_position(name)

        self.r_alpha, self.r_beta, self.r_pitot = pos("alpha_vane"), pos("beta_vane"), pos("pitot")
        self.r_acc = pos("accelerometer") if (aircraft is not None and "accelerometer" in aircraft.sensors) \
            else pos("imu")
        Z = []
        for c in outputs:
            z = np.array(flight.values(c), dtype=float)
            if c == "psi":
                good = np.isfinite(z)
                z[good] = np.unwrap(z[good])
            Z.append(z)
        self.Z = np.stack(Z, axis=1)  # (n, m)
        self.idx = {p.name: i for i, p in enumerate(params)}

    # -- model ---------------------------------------------------------------
    def _corrected_inputs(self, th: np.ndarray, i0: int, i1: int) -> tuple[np.ndarray, np.ndarray]:
        """Rates and CG specific force (3, n_s, B) for parameter columns ``th`` (P, B)."""
        B = th.shape[1]

        def col(name: str, default: float) -> np.ndarray:
            j = self.idx.get(name)
            return th[j] if j is not None else np.full(B, default)

        # measured = scale * true + bias  →  true = (measured − bias) / scale
        bw = np.stack([col(f"{c}_bias", 0.0) for c in ("p", "q", "r")])
        kw = np.stack([col(f"{c}_scale", 1.0) for c in ("p", "q", "r")])
        ba = np.stack([col(f"{c}_bias", 0.0) for c in ("ax", "ay", "az")])
        ka = np.stack([col(f"{c}_scale", 1.0) for c in ("ax", "ay", "az")])
        w = (self.pqr[:, i0:i1, None] - bw[:, None, :]) / kw[:, None, :]
        a = (self.acc[:, i0:i1, None] - ba[:, None, :]) / ka[:, None, :]
        if np.any(self.r_acc):
            # the accelerometer reads the CG specific force plus the lever-arm terms
            a = eq.accel_to_cg(a, w, np.broadcast_to(self.pqr_dot[:, i0:i1, None], w.shape), self.r_acc)
        return w, a

    def _x0(self, th: np.ndarray, s: int) -> np.ndarray:
        x0 = np.zeros((7, th.shape[1]))
        for k, st in enumerate(STATES):
            j = self.idx.get(f"{st}0[{s}]")
            if j is not None:
                x0[k] = th[j]
        return x0

    def states(self, th: np.ndarray, s: int, dw: np.ndarray | None = None,
               da: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """States (7, n_s, B) and corrected rates (3, n_s, B) of segment ``s`` for columns ``th`` (P, B).

        ``dw``, ``da`` (3, n_s, B) are optional perturbations of the rates and specific forces
        (used to propagate input noise).
        """
        i0, i1 = self.segs[s][:2]
        w, a = self._corrected_inputs(th, i0, i1)
        if dw is not None:
            w = w + dw
        if da is not None:
            a = a + da
        return eq.integrate(self.dt, w, a, self._x0(th, s)), w

    def outputs_of(self, X: np.ndarray, w: np.ndarray, th: np.ndarray, s: int) -> np.ndarray:
        """Model outputs of segment ``s`` from states X (7, n_s[, B]), rates w (3, n_s[, B]), params th (P,).

        Returns an array (n_s, m) or, for batched columns, (n_s, m, B).
        """
        i0, i1 = self.segs[s][:2]
        t = self.t[i0:i1] - self.t[i0]
        if X.ndim == 3:
            t = t[:, None]
        gp = lambda name, default: th[self.idx[name]] if name in self.idx else default  # noqa: E731
        cols = []
        air = None
        C = None
        for c in self.outputs:
            if c in AIR:
                if air is None:
                    air = eq.vane_angles(X[:3], w, self.r_alpha, self.r_beta, self.r_pitot)
                y = air[AIR.index(c)]
                tau = gp(f"{c}_delay", 0.0)
                if tau != 0.0:
                    # the sensor reports the value of tau seconds ago
                    tt = t.ravel()
                    y = (np.interp(tt - tau, tt, y) if y.ndim == 1 else
                         np.stack([np.interp(tt - tau, tt, y[:, b]) for b in range(y.shape[1])], axis=1))
                y = gp(f"{c}_scale", 1.0) * y + gp(f"{c}_bias", 0.0)
            elif c in ATT:
                y = gp(f"{c}_scale", 1.0) * X[3 + ATT.index(c)] + gp(f"{c}_bias", 0.0)
            elif c == "h":
                y = X[6] - gp("wind_d", 0.0) * t
            else:  # inertial velocity
                if C is None:
                    C = eq.dcm_body_to_ned(X[3], X[4], X[5])
                k = VEL.index(c)
                y = C[k, 0] * X[0] + C[k, 1] * X[1] + C[k, 2] * X[2] + gp(f"wind_{'ned'[k]}", 0.0)
            cols.append(y)
        return np.stack(cols, axis=1)

    def predict(self, th: np.ndarray) -> list[np.ndarray]:
        """Model outputs per segment for the parameter vector ``th`` (P,)."""
        out = []
        for s in range(len(self.segs)):
            X, w = self.states(th[:, None], s)
            out.append(self.outputs_of(X[:, :, 0], w[:, :, 0], th, s))
        return out

    def residuals(self, Y: list[np.ndarray]) -> list[np.ndarray]:
        E = []
        for s, (i0, i1, _, _) in enumerate(self.segs):
            e = self.Z[i0:i1] - Y[s]
            if "psi" in self.outputs:
                k = self.outputs.index("psi")
                e[:, k] = (e[:, k] + np.pi) % (2 * np.pi) - np.pi
            E.append(e)
        return E

    def jacobian(self, th: np.ndarray, free: list[int]) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Model outputs and sensitivities dY/dθ (n_s, m, P) per segment by forward differences.

        Parameters that enter the integration (input biases, initial states) are perturbed
        in one batched integration; output-equation parameters reuse the nominal states.
        """
        P = len(self.params)
        Ys, Ss = [], []
        for s in range(len(self.segs)):
            i0, i1 = self.segs[s][:2]
            dyn = [j for j in free if self.params[j].kind == "in_bias"
                   or (self.params[j].kind == "x0" and self.params[j].segment == s)]
            cols = np.repeat(th[:, None], 1 + len(dyn), axis=1)
            for c, j in enumerate(dyn):
                cols[j, c + 1] += self.params[j].step
            X, w = self.states(cols, s)
            Yb = self.outputs_of(X, w, th, s)  # (n_s, m, 1 + len(dyn))
            y0 = Yb[:, :, 0]
            S = np.zeros((i1 - i0, len(self.outputs), P))
            for c, j in enumerate(dyn):
                S[:, :, j] = (Yb[:, :, c + 1] - y0) / self.params[j].step
            for j in free:
                if self.params[j].kind in ("out_scale", "out_bias", "delay", "wind"):
                    tp = th.copy()
                    tp[j] += self.params[j].step
                    S[:, :, j] = (self.outputs_of(X[:, :, 0], w[:, :, 0], tp, s) - y0) / self.params[j].step
            Ys.append(y0)
            Ss.append(S)
        return Ys, Ss


def _choose_outputs(flight: FlightData, settings: CompatSettings,
                    skipped: list[tuple[str, str]]) -> tuple[list[str], str]:
    air = [c for c in AIR if c in flight]
    outs = air + [c for c in ATT + ("h",) if c in flight]
    mode = "air data"
    if not air:
        if all(c in flight for c in VEL):
            mode = "inertial"
            outs = outs + list(VEL)
        else:
            raise EstimationError(
                f"compat: flight {flight.flight_id!r} has neither air data (V, alpha, beta) nor inertial "
                f"velocity (vn, ve, vd); nothing to reconstruct")
    elif all(c in flight for c in VEL):
        # inertial velocity differs from the air-relative one by the wind: fit it only with the
        # wind, which is estimated when asked for or when a vane is missing (the no-vane case
        # needs it: V, α, β then come from the inertial velocity)
        if settings.wind or any(c not in flight for c in AIR):
            outs = outs + list(VEL)
        else:
            skipped.append(("inertial velocity (vn, ve, vd) fit", "compat.wind = false; with air data the "
                            "inertial velocity is fitted only together with a constant wind"))
    return outs, mode


#: smallest excursion (5th to 95th percentile, SI) for which a scale factor is part of the default set
SCALE_MIN_RANGE = {"alpha": 2.0 * _DEG, "beta": 2.0 * _DEG, "phi": 5.0 * _DEG, "theta": 3.0 * _DEG}


def _default_set(outputs: list[str], mode: str, settings: CompatSettings, flight: FlightData,
                 skipped: list[tuple[str, str]]) -> list[str]:
    names = [f"{c}_bias" for c in INPUTS]
    if "V" in outputs:
        names += ["V_bias"]

    def excited(c: str) -> bool:
        # a scale factor is told apart from a bias and the initial state only by the signal's
        # excursions; without them it is nearly confounded and its estimate is meaningless
        x = flight.values(c)
        x = x[np.isfinite(x)]
        rng = float(np.percentile(x, 95) - np.percentile(x, 5)) if x.size else 0.0
        if rng < SCALE_MIN_RANGE[c]:
            skipped.append((f"{c}_scale", f"{c} varies by {np.degrees(rng):.2g} deg (5-95 %), less than "
                                          f"{np.degrees(SCALE_MIN_RANGE[c]):.2g} deg needed for a scale factor"))
            return False
        return True

    for c in ("alpha", "beta"):
        if c in outputs:
            names += ([f"{c}_scale"] if excited(c) else []) + [f"{c}_bias"]
    # attitude biases are confounded with the initial attitude; scale factors are not (SIDPAC's choice)
    names += [f"{c}_scale" for c in ("phi", "theta") if c in outputs and excited(c)]
    if settings.delays:
        names += [f"{c}_delay" for c in AIR if c in outputs]
    if mode == "air data" and all(c in outputs for c in VEL):
        # the vertical wind is separable from the vertical air velocity only with an α vane
        names += ["wind_n", "wind_e"] + (["wind_d"] if "alpha" in outputs else [])
    return names


def _requested(outputs: list[str], mode: str, settings: CompatSettings,
               skipped: list[tuple[str, str]], flight: FlightData) -> list[str]:
    if settings.estimate:
        wanted = list(dict.fromkeys(settings.estimate))
        for n in wanted:
            _spec(n, 100.0)  # validates the name
        if settings.delays:
            wanted += [f"{c}_delay" for c in AIR if f"{c}_delay" not in wanted]
        if settings.wind:
            wanted += [w for w in ("wind_n", "wind_e", "wind_d") if w not in wanted]
    else:
        wanted = _default_set(outputs, mode, settings, flight, skipped)
        # say what the defaults could not include
        for c in AIR + ("phi", "theta"):
            if c not in outputs:
                skipped.append((f"{c} scale/bias", f"no channel {c!r} in the flight"))
        if settings.delays:
            for c in AIR:
                if c not in outputs:
                    skipped.append((f"{c}_delay", f"no channel {c!r} in the flight"))
        if settings.wind and "wind_n" not in wanted:
            skipped.append(("wind", "constant wind needs both air data (V, alpha, beta) and inertial velocity "
                                    "(vn, ve, vd) in the output-error fit" if mode == "air data"
                            else "estimated from inertial velocity by fdtool.kinematics.airdata instead"))
        return wanted
    out = []
    for n in wanted:
        sp = _spec(n, 100.0)
        if sp.kind in ("out_scale", "out_bias", "delay") and sp.channel not in outputs:
            skipped.append((n, f"no channel {sp.channel!r} in the flight"))
        elif sp.kind == "delay" and sp.channel not in AIR:
            skipped.append((n, "delays are estimated for air-data channels only"))
        elif sp.kind == "wind" and not (mode == "air data" and all(c in outputs for c in VEL)):
            skipped.append((n, "constant wind needs both air data (V, alpha, beta) and inertial velocity "
                               "(vn, ve, vd) in the output-error fit"))
        else:
            out.append(n)
    return out


def _initial_state(flight: FlightData, i0: int, mode: str) -> dict[str, float]:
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


def reconstruct(
    flight: FlightData,
    aircraft: AircraftConfig | None,
    settings: CompatSettings | None = None,
    segments: Sequence[Any] | None = None,
) -> CompatibilityResult:
    """Estimate instrument errors by kinematic reconstruction and correct the flight.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (SI): inputs ``p q r`` (rad/s) and ``ax ay az`` (m/s², specific
        force); outputs any of ``V`` (m/s), ``alpha beta phi theta psi`` (rad), ``h`` (m),
        ``vn ve vd`` (m/s).  Optional ``pdot qdot rdot`` (rad/s²) for the accelerometer lever arm.
        Without ``V alpha beta`` but with ``vn ve vd`` the fit uses the inertial velocity and
        :func:`fdtool.kinematics.airdata.airdata_from_inertial` supplies V, α, β.
    aircraft : AircraftConfig or None
        Sensor positions (``sensors.alpha_vane``, ``beta_vane``, ``pitot``, ``accelerometer``)
        relative to the CG, m; None takes every sensor at the CG.
    settings : CompatSettings, optional
        Parameters to estimate, iteration limits, wind, delays, confidence, covariance type.
    segments : sequence of (t_start, t_end) or objects with ``t_start``/``t_end``, optional
        Time ranges (s) fitted with their own initial states; the whole flight by default.

    Returns
    -------
    CompatibilityResult
        Instrument errors with σ and intervals, residual statistics, the corrected flight.

    Raises
    ------
    EstimationError
        Missing input channels, no outputs, too-short segments, non-finite inputs.
    ConfigError
        Unknown parameter names in ``settings.estimate`` or a bad setting value.
    """
    from statistics import NormalDist

    settings = settings or CompatSettings()
    if settings.cov_type not in ("colored", "conventional"):
        raise ConfigError(f"compat.cov_type = {settings.cov_type!r}: use 'colored' or 'conventional'")
    if not 0.5 <= settings.confidence < 1.0:
        raise ConfigError(f"compat.confidence = {settings.confidence!r}: must be in [0.5, 1)")
    if not flight.is_uniform:
        raise EstimationError(f"compat: flight {flight.flight_id!r} is not on one uniform time base; resample it first")
    missing = [c for c in INPUTS if c not in flight]
    if missing:
        raise EstimationError(
            f"compat: flight {flight.flight_id!r} lacks input channel(s) {', '.join(missing)}; the kinematic "
            f"reconstruction needs p, q, r and ax, ay, az")
    for c in INPUTS:
        if not np.all(np.isfinite(flight.values(c))):
            raise EstimationError(f"compat: input channel {c!r} of flight {flight.flight_id!r} has NaN/inf samples")
    caught: list[str] = []
    g_read = float(np.linalg.norm([np.median(flight.values(c)) for c in ("ax", "ay", "az")]))
    if not 4.0 < g_read < 20.0:
        # in steady flight the accelerometers read about 1 g; far from it the unit or sign is wrong
        msg = (f"compat: accelerometers of flight {flight.flight_id!r} read a median |a| of {g_read:.3g} m/s^2, "
               f"expected about 9.8 (is ax/ay/az specific force in m/s^2, not g?)")
        warnings.warn(msg, DataQualityWarning, stacklevel=2)
        caught.append(msg)
    skipped: list[tuple[str, str]] = []
    outputs, mode = _choose_outputs(flight, settings, skipped)
    for c in ("phi", "theta", "psi", "h"):
        if c not in flight:
            skipped.append((f"{c} reconstruction", f"no channel {c!r} in the flight"))
    if mode == "inertial":
        skipped.append(("air-data calibration (V, alpha, beta scale/bias)",
                        "no air-data channels; V, alpha, beta reconstructed from inertial velocity and wind"))
    for c in outputs:
        x = flight.values(c)
        x = x[np.isfinite(x)]
        held = float(np.mean(np.diff(x) == 0.0)) if x.size > 2 else 0.0
        if held > 0.5:
            # a channel logged slower than the analysis rate (or frozen) is sample-and-hold
            # stairs after resampling: its residuals are coloured and its weight small
            msg = (f"compat: channel {c!r} of flight {flight.flight_id!r} repeats the previous sample "
                   f"{100 * held:.0f} % of the time (logged slower than {1 / flight.dt:.3g} Hz, or frozen)")
            warnings.warn(msg, DataQualityWarning, stacklevel=2)
            caught.append(msg)
    segs = _segments(flight, segments)
    V_ref = float(np.nanmedian(flight.values("V"))) if "V" in flight else 50.0
    if aircraft is not None:
        for sname, what in (("alpha_vane", "alpha"), ("beta_vane", "beta"), ("pitot", "V")):
            if what in outputs and sname not in aircraft.sensors:
                skipped.append((f"{sname} lever arm", f"no [sensors.{sname}] position in aircraft config "
                                                      f"{aircraft.name!r}; sensor taken at the CG"))
    else:
        skipped.append(("sensor lever arms", "no aircraft config; all sensors taken at the CG"))

    wanted = _requested(outputs, mode, settings, skipped, flight)
    params = [_spec(n, V_ref) for n in wanted]
    x0_guess = []
    for s, (i0, i1, _, _) in enumerate(segs):
        g = _initial_state(flight, i0, mode)
        x0_guess.append(g)
        for st in STATES:
            if st == "h" and "h" not in outputs:
                continue
            if st == "psi" and not ("psi" in outputs or mode == "inertial" or "vn" in outputs):
                continue  # heading does not affect any output
            stp = {"m/s": 1e-4, "rad": 1e-6, "m": 1e-3}[_STATE_UNIT[st]]
            lim = {"m/s": 0.5 * V_ref, "rad": 30 * _DEG, "m": 1e4}[_STATE_UNIT[st]]
            params.append(_Param(f"{st}0[{s}]", "x0", st, g[st], stp, lim, _STATE_UNIT[st], s))

    model = _Model(flight, aircraft, outputs, params, segs)
    th = np.array([p.nominal for p in params], dtype=float)
    for s, g in enumerate(x0_guess):  # x0 params that are fixed still need their guess
        for k, st in enumerate(STATES):
            j = model.idx.get(f"{st}0[{s}]")
            if j is not None:
                th[j] = g[st]
    mask = [np.isfinite(model.Z[i0:i1]) for (i0, i1, _, _) in segs]
    model.Z = np.where(np.isfinite(model.Z), model.Z, 0.0)
    nobs = np.array([sum(int(mk[:, k].sum()) for mk in mask) for k in range(len(outputs))])
    if np.any(nobs < 10):
        bad = [outputs[k] for k in np.flatnonzero(nobs < 10)]
        raise EstimationError(f"compat: output channel(s) {', '.join(bad)} of flight {flight.flight_id!r} "
                              f"have fewer than 10 finite samples in the segments")

    undetermined: dict[int, str] = {}
    free = list(range(len(params)))
    result = None
    for _round in range(len(params) + 1):
        with warnings.catch_warnings(record=True) as wlist:
            warnings.simplefilter("always")
            fit = _fit(model, th.copy(), free, mask, settings)
        th = fit["theta"]
        new = _undetermined(model, fit, free, settings.cov_type)
        result = fit
        if not new or len(free) <= 1:
            break
        for j, why in new.items():
            undetermined[j] = why
            if params[j].kind != "x0":
                th[j] = params[j].nominal
        free = [j for j in free if j not in undetermined]
    for w in wlist:  # only the final fit's warnings matter
        caught.append(str(w.message))
        warnings.warn(w.message, w.category, stacklevel=2)
    th, info = result["theta"], result["info"]
    cov_c, cov_w = result["cov_colored"], result["cov_crb"]
    cov = (cov_c if settings.cov_type == "colored" else cov_w) + result["cov_input"]
    z = NormalDist().inv_cdf(0.5 + settings.confidence / 2.0)

    rows = []
    x0_rows = []
    fpos = {j: i for i, j in enumerate(free)}
    for j, p in enumerate(params):
        if j in undetermined:
            val = se = se_w = float("nan")
            det = False
            note = undetermined[j]
        else:
            val = float(th[j])
            se = float(math.sqrt(max(cov[fpos[j], fpos[j]], 0.0)))
            se_w = float(math.sqrt(max(cov_w[fpos[j], fpos[j]], 0.0)))
            det = True
            note = ""
        if p.kind == "x0":
            x0_rows.append({"segment": p.segment, "state": p.channel, "value": val, "stderr": se,
                            "determined": det, "unit": p.unit})
            continue
        sig = bool(det and abs(val - p.nominal) > z * se)
        rows.append({"parameter": p.name, "value": val, "stderr": se,
                     "ci_low": val - z * se if det else float("nan"), "ci_high": val + z * se if det else float("nan"),
                     "significant": sig, "determined": det, "nominal": p.nominal, "stderr_conventional": se_w,
                     "unit": p.unit, "note": note})
        if not det:
            warnings.warn(f"compat: parameter {p.name} is not determined by flight {flight.flight_id!r} ({note})",
                          IdentifiabilityWarning, stacklevel=2)
            caught.append(f"compat: parameter {p.name} is not determined by flight {flight.flight_id!r} ({note})")
    table = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    x0_table = pd.DataFrame(x0_rows, columns=["segment", "state", "value", "stderr", "determined", "unit"])

    # residuals and signals for plots
    Y = model.predict(th)
    E = model.residuals(Y)
    resid = {}
    meas, recon = {}, {}
    for k, c in enumerate(outputs):
        e = np.concatenate([ee[mk[:, k], k] for ee, mk in zip(E, mask)])
        resid[c] = {"rms": float(np.sqrt(np.mean(e ** 2))), "mean": float(np.mean(e)), "std": float(np.std(e)),
                    "n": int(e.size), "unit": _OUT_UNIT[c]}
        meas[c] = np.concatenate([np.where(mk[:, k], model.Z[i0:i1, k], np.nan)
                                  for mk, (i0, i1, _, _) in zip(mask, segs)])
        recon[c] = np.concatenate([y[:, k] for y in Y])
    time = np.concatenate([model.t[i0:i1] for (i0, i1, _, _) in segs])

    est = {p.name: float(th[j]) for j, p in enumerate(params) if j not in undetermined and p.kind != "x0"}
    need_air = any(c not in flight for c in AIR) and all(c in flight for c in VEL + ATT)
    corrected = correct_flight(flight, est, aircraft, model.pqr_dot, step_params={
        "mode": mode, "segments": [[a, b] for (_, _, a, b) in segs],
        "airdata_from_inertial": [c for c in AIR if c not in flight] if need_air else []})
    info.update({"mode": mode, "outputs": outputs, "inputs": list(INPUTS), "cov_type": settings.cov_type,
                 "confidence": settings.confidence, "lever_arms_m": {
                     "alpha_vane": model.r_alpha.tolist(), "beta_vane": model.r_beta.tolist(),
                     "pitot": model.r_pitot.tolist(), "accelerometer": model.r_acc.tolist()}})
    if need_air:
        # no vanes (or no pitot): the missing air data come from inertial velocity, attitude and wind
        from .airdata import airdata_from_inertial

        if "wind_n" in est:  # the output-error fit estimated the wind already
            ad = airdata_from_inertial(corrected, confidence=settings.confidence,
                                       wind=(est["wind_n"], est["wind_e"], est.get("wind_d", 0.0)),
                                       wind_source="output-error fit")
        else:
            # the direct wind-triangle / zero-sideslip estimate (no integration) replaces an
            # output-error wind the data could not determine
            ad = airdata_from_inertial(corrected, confidence=settings.confidence)
            new_rows = ad.rows()
            names = {r["parameter"] for r in new_rows}
            rows = [r for r in rows if r["parameter"] not in names] + new_rows
            table = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
        corrected = ad.flight
        info["wind"] = ad.to_dict()
        caught.extend(ad.warnings)
    return CompatibilityResult(
        table=table, residuals=resid, corrected=corrected, initial_states=x0_table,
        segments=[(a, b) for (_, _, a, b) in segs], time=time, measured=meas, reconstructed=recon,
        warnings=tuple(dict.fromkeys(caught)), skipped=skipped, info=info)


def _fit(model: _Model, th: np.ndarray, free: list[int], mask: list[np.ndarray],
         settings: CompatSettings) -> dict[str, Any]:
    """Levenberg–Marquardt-damped Gauss–Newton with R re-estimated each iteration."""
    lam = 1e-3
    converged = False
    it = 0
    Y, S = model.jacobian(th, free)
    E = model.residuals(Y)

    floor = np.array([_R_FLOOR[_OUT_UNIT[c]] for c in model.outputs]) ** 2

    def rhat(E: list[np.ndarray]) -> np.ndarray:
        num = sum(np.sum(np.where(mk, e, 0.0) ** 2, axis=0) for e, mk in zip(E, mask))
        den = sum(mk.sum(axis=0) for mk in mask)
        # a floor at the resolution of flight instrumentation: smoothed or derived channels can
        # be fitted almost exactly, and an R near zero would let one output dominate the fit
        return np.maximum(num / np.maximum(den, 1), floor)

    def cost(E: list[np.ndarray], rinv: np.ndarray) -> float:
        return float(sum(np.sum(np.where(mk, e, 0.0) ** 2 * rinv[None, :]) for e, mk in zip(E, mask)))

    R = rhat(E)
    ml_prev = float(np.sum(np.log(R)))
    step_ratio = float("inf")
    for it in range(1, settings.max_iter + 1):
        rinv = 1.0 / R
        M = np.zeros((len(free), len(free)))
        gvec = np.zeros(len(free))
        for e, s, mk in zip(E, S, mask):
            A = s[:, :, free] * mk[:, :, None]
            Aw = A * rinv[None, :, None]
            M += np.einsum("nmi,nmj->ij", Aw, A, optimize=True)
            gvec += np.einsum("nmi,nm->i", Aw, np.where(mk, e, 0.0), optimize=True)
        J0 = cost(E, rinv)
        d = np.sqrt(np.maximum(np.diag(M), 1e-300))
        Mn = M / np.outer(d, d)
        gn = gvec / d
        accepted = False
        for _ in range(30):
            try:
                dn = np.linalg.solve(Mn + lam * np.eye(len(free)), gn)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            delta = dn / d
            tn = th.copy()
            tn[free] += delta
            Yn = model.predict(tn)
            En = model.residuals(Yn)
            J1 = cost(En, rinv)
            if np.isfinite(J1) and J1 <= J0:
                accepted = True
                lam = max(lam / 10, 1e-9)
                break
            lam *= 10
        if not accepted:
            break
        th = tn
        # step size relative to the current standard errors (CRB)
        try:
            cov = np.linalg.inv(M)
            se = np.sqrt(np.maximum(np.diag(cov), 1e-300))
            step_ratio = float(np.max(np.abs(delta) / se))
        except np.linalg.LinAlgError:
            step_ratio = float("inf")
        Y, S = model.jacobian(th, free)
        E = model.residuals(Y)
        R_old = R
        R = rhat(E)
        ml = float(np.sum(np.log(R)))
        # Δ log det R is the relative change of the maximum-likelihood cost det R
        rel = abs(ml - ml_prev)
        ml_prev = ml
        dR = float(np.max(np.abs(R / R_old - 1.0)))
        # Klein & Morelli (2006) §6.2 / SIDPAC oe: small cost change, small R change, small steps;
        # a step far below the standard errors changes nothing that matters statistically
        if step_ratio < 1e-2 or (rel < settings.tol and dR < 0.05 and step_ratio < 0.25):
            converged = True
            break
    if not converged:
        warnings.warn(f"compat: the output-error fit stopped after {it} iteration(s) without converging "
                      f"(last step {step_ratio:.3g} standard errors); estimates may be unreliable",
                      ConvergenceWarning, stacklevel=3)
    # information matrix and covariances at the solution
    rinv = 1.0 / R
    M = np.zeros((len(free), len(free)))
    for s, mk in zip(S, mask):
        A = s[:, :, free] * mk[:, :, None]
        M += np.einsum("nmi,nmj->ij", A * rinv[None, :, None], A, optimize=True)
    d = np.sqrt(np.maximum(np.diag(M), 1e-300))
    Mn = M / np.outer(d, d)
    try:
        Minv = np.linalg.inv(Mn) / np.outer(d, d)
    except np.linalg.LinAlgError:
        Minv = np.linalg.pinv(Mn) / np.outer(d, d)
    Sm = [s * mk[:, :, None] for s, mk in zip(S, mask)]
    mid, lag = colored_middle(E, Sm, rinv, free, mask)
    cov_c = Minv @ mid @ Minv
    cov_in, sig_in = input_noise_cov(model, th, free, Sm, Y, rinv, Minv, mask)
    return {"theta": th, "M": M, "Mn": Mn, "d": d, "cov_crb": Minv, "cov_colored": cov_c, "cov_input": cov_in,
            "R": R,
            "info": {"iterations": it, "converged": converged, "lags": lag, "cost": float(np.sum(np.log(R))),
                     "noise_std": {c: float(math.sqrt(R[k])) for k, c in enumerate(model.outputs)},
                     "input_noise_std": {c: float(v) for c, v in zip(INPUTS, sig_in)}}}


def _undetermined(model: _Model, fit: dict[str, Any], free: list[int], cov_type: str) -> dict[int, str]:
    """Free parameters the data cannot determine: near-singular directions, huge σ, no sensitivity."""
    params = model.params
    Mn = fit["Mn"]
    out: dict[int, str] = {}
    # no sensitivity at all
    diag = np.diag(fit["M"])
    for i, j in enumerate(free):
        if not np.isfinite(diag[i]) or diag[i] <= 1e-20 * max(float(np.max(diag)), 1e-300):
            out[j] = "no output is sensitive to it"
    if out:
        return out
    lam, vec = np.linalg.eigh(Mn)
    if lam[0] < 1e-8 * lam[-1]:
        v = np.abs(vec[:, 0])
        big = [i for i in np.argsort(-v) if v[i] >= 0.3 * v.max()]
        inst = [i for i in big if params[free[i]].kind != "x0"]
        pick = inst[0] if inst else big[0]
        others = [params[free[i]].name for i in big if i != pick]
        out[free[pick]] = ("near-singular information matrix" +
                           (f", confounded with {', '.join(others)}" if others else ""))
        return out
    # the standard error that will be reported (output noise plus input noise) decides
    cov = (fit["cov_colored"] if cov_type == "colored" else fit["cov_crb"]) + fit["cov_input"]
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    for i, j in enumerate(free):
        p = params[j]
        if se[i] > p.limit:
            out[j] = f"standard error {se[i]:.3g} {p.unit} exceeds {p.limit:.3g} {p.unit}"
    if out:
        # drop one instrument parameter at a time (the worst), initial states stay
        worst = max(out, key=lambda j: se[free.index(j)] / params[j].limit)
        return {worst: out[worst]}
    return out


def correct_flight(flight: FlightData, est: dict[str, float], aircraft: AircraftConfig | None,
                   pqr_dot: np.ndarray | None = None, step_params: dict[str, Any] | None = None) -> FlightData:
    """Remove estimated instrument errors from a flight.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (SI).
    est : dict of str to float
        Parameter values (SI) by name (``q_bias``, ``alpha_scale``...); absent ones are nominal.
    aircraft : AircraftConfig or None
        Sensor positions; V, α, β are moved from the pitot / vanes to the CG, and
        ``ax ay az`` from the accelerometer to the CG, when positions are configured.
    pqr_dot : array (3, n), optional
        Angular accelerations, rad/s² (smoothed derivative of the rates by default).
    step_params : dict, optional
        Extra entries of the ``compat`` processing step.

    Returns
    -------
    FlightData
        Same channel names, errors removed: ``(x − bias) / scale`` (scale 1 unless estimated),
        delayed air data advanced by their delay.  A ``compat`` processing step records the
        values applied and whether ``accelerometer_to_cg`` / ``vanes_to_cg`` were done.
    """
    t = flight.time
    dt = flight.dt
    new: dict[str, np.ndarray] = {}
    for c in ("p", "q", "r", "ax", "ay", "az"):
        if c in flight:
            new[c] = (flight.values(c) - est.get(f"{c}_bias", 0.0)) / est.get(f"{c}_scale", 1.0)
    for c in AIR + ATT:
        if c in flight:
            x = (flight.values(c) - est.get(f"{c}_bias", 0.0)) / est.get(f"{c}_scale", 1.0)
            tau = est.get(f"{c}_delay", 0.0)
            if tau:
                x = np.interp(t + tau, t, x)
            new[c] = x

    def pos(name: str) -> np.ndarray:
        if aircraft is None or name not in aircraft.sensors:
            return np.zeros(3)
        return aircraft.sensor_position(name)

    vanes_done = acc_done = False
    if all(c in new for c in ("p", "q", "r")):
        w = np.stack([new["p"], new["q"], new["r"]])
        ra, rb, rp = pos("alpha_vane"), pos("beta_vane"), pos("pitot")
        have = [c for c in ("alpha", "beta") if c in new]
        if "V" in new and have and (np.any(ra) or np.any(rb) or np.any(rp)):
            # the CG air data that the pitot and vanes would read as measured: fixed-point
            # iteration in air-data space (the lever-arm terms are small, it converges in a few
            # steps); a missing angle is taken as zero for the velocity and not written back
            V = new["V"]
            a = new.get("alpha", np.zeros_like(V))
            b = new.get("beta", np.zeros_like(V))
            Vc, ac, bc = V.copy(), a.copy(), b.copy()
            for _ in range(5):
                Vs, As, Bs = eq.vane_angles(eq.body_velocity(Vc, ac, bc), w, ra, rb, rp)
                Vc, ac, bc = Vc + (V - Vs), ac + (a - As), bc + (b - Bs)
            new["V"] = Vc
            if "alpha" in new:
                new["alpha"] = ac
            if "beta" in new:
                new["beta"] = bc
            vanes_done = True
        ra_acc = pos("accelerometer") if (aircraft is not None and "accelerometer" in aircraft.sensors) else pos("imu")
        if all(c in new for c in ("ax", "ay", "az")) and np.any(ra_acc):
            wd = pqr_dot if pqr_dot is not None else np.stack([_deriv(x, dt) for x in w])
            a = eq.accel_to_cg(np.stack([new["ax"], new["ay"], new["az"]]), w, wd, ra_acc)
            new["ax"], new["ay"], new["az"] = a
            acc_done = True
    chans = [flight[c].replace(values=v) for c, v in new.items()]
    # later stages read these flags so that lever arms are not corrected twice
    params = {"applied": dict(est), "accelerometer_to_cg": acc_done, "vanes_to_cg": vanes_done}
    params.update(step_params or {})
    return flight.with_channels(chans, ProcessingStep("compat", params))


__all__ = ["reconstruct", "correct_flight", "known_parameters"]
