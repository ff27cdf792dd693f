"""The output-error model of the kinematic reconstruction.

One job: integrate the kinematic equations per segment, driven by the measured
rates and specific forces corrected by the parameter vector (some states optionally
taken from the measurements), and evaluate the model outputs, residuals and
finite-difference sensitivities (batched over parameter columns).

Output equations (k a scale factor, b a bias, x the kinematic value at the sensor):

* ``absolute``:      y = k·x + b
* ``first_sample``:  y = k·(x − x₀) + x₀ + b, x₀ the model's value at the segment's first sample
* ``trim``:          y = k·(x − x̄) + x̄ + b, x̄ the mean of the measured output over the segment

Inputs: ``true = (measured − bias) / scale`` for the rates and specific forces.
"""

from __future__ import annotations

import numpy as np

from ..aircraft import AircraftConfig
from ..flight import FlightData
from . import equations as eq
from .parameters import AIR, ATT, STATES, VEL, Parameter
from .sensors import accelerometer_position, sensor_position, smoothed_derivative
from .setup import Problem

#: state index of each measurable state in the state vector (u v w φ θ ψ h)
STATE_INDEX = {s: i for i, s in enumerate(STATES)}


class KinematicModel:
    """Measured data of one flight plus the output-error model; evaluates outputs for parameter vectors.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (SI).
    aircraft : AircraftConfig or None
        Sensor positions.
    problem : Problem
        Outputs, parameters, segments and measured states.
    integrator : str
        ``"quaternion"`` (:func:`fdtool.kinematics.equations.integrate`) or ``"ab3"``
        (:func:`fdtool.kinematics.equations.integrate_euler`).
    scale_convention : str
        ``"absolute"``, ``"first_sample"`` or ``"trim"`` (module docstring).
    """

    def __init__(self, flight: FlightData, aircraft: AircraftConfig | None, problem: Problem,
                 integrator: str = "quaternion", scale_convention: str = "absolute") -> None:
        self.t = flight.time
        self.dt = flight.dt
        self.outputs = list(problem.outputs)
        self.params: list[Parameter] = list(problem.params)
        self.segs = [(sg.i0, sg.i1) for sg in problem.segments]
        self.integrator = integrator
        self.scale_convention = scale_convention
        self.pqr = np.stack([flight.values(c) for c in ("p", "q", "r")])
        self.acc = np.stack([flight.values(c) for c in ("ax", "ay", "az")])
        if all(c in flight for c in ("pdot", "qdot", "rdot")):
            self.pqr_dot = np.stack([flight.values(c) for c in ("pdot", "qdot", "rdot")])
        else:
            self.pqr_dot = np.stack([smoothed_derivative(x, self.dt) for x in self.pqr])
        self.r_alpha, self.r_beta, self.r_pitot = (sensor_position(aircraft, n)
                                                   for n in ("alpha_vane", "beta_vane", "pitot"))
        self.r_acc = accelerometer_position(aircraft)
        Z = []
        for c in self.outputs:
            z = np.array(flight.values(c), dtype=float)
            if c == "psi":
                good = np.isfinite(z)
                z[good] = np.unwrap(z[good])
            Z.append(z)
        Z = np.stack(Z, axis=1)  # (n, m)
        #: per segment, (n_s, m) booleans: finite measured samples (NaN dropouts are left out of the fit)
        self.mask = [np.isfinite(Z[i0:i1]) for i0, i1 in self.segs]
        # measured means over each segment, the reference of the "trim" scale convention
        self.trim = [np.nanmean(Z[i0:i1], axis=0) for i0, i1 in self.segs]
        self.Z = np.where(np.isfinite(Z), Z, 0.0)
        self.measured = self._measured_states(flight, problem.measured_states)
        # per segment: parameter name without segment suffix -> index (a segment's own value
        # wins over a shared one of the same name)
        self.index: list[dict[str, int]] = []
        for s in range(len(self.segs)):
            idx: dict[str, int] = {}
            for j, p in enumerate(self.params):
                if p.kind != "x0" and p.applies_to(s) and (p.segment == s or p.base not in idx):
                    idx[p.base or p.name] = j
            for j, p in enumerate(self.params):
                if p.kind == "x0" and p.segment == s:
                    idx[p.channel + "0"] = j
            self.index.append(idx)

    @staticmethod
    def _measured_states(flight: FlightData, states: tuple[str, ...]) -> dict[int, np.ndarray]:
        """Measured state histories by state index: u, v, w from V, α, β; φ, θ, ψ from the attitude."""
        out: dict[int, np.ndarray] = {}
        if any(s in states for s in ("u", "v", "w")):
            uvw = eq.body_velocity(flight.values("V"), flight.values("alpha"), flight.values("beta"))
            for k, s in enumerate(("u", "v", "w")):
                if s in states:
                    out[k] = np.asarray(uvw[k], dtype=float)
        for s in ("phi", "theta", "psi"):
            if s in states:
                x = np.array(flight.values(s), dtype=float)
                out[STATE_INDEX[s]] = np.unwrap(x) if s == "psi" else x
        return out

    # -- model ---------------------------------------------------------------
    def _value(self, th: np.ndarray, s: int, name: str, default: float) -> np.ndarray | float:
        j = self.index[s].get(name)
        return th[j] if j is not None else default

    def _corrected_inputs(self, th: np.ndarray, s: int) -> tuple[np.ndarray, np.ndarray]:
        """Rates and CG specific force (3, n_s, B) of segment ``s`` for parameter columns ``th`` (P, B)."""
        i0, i1 = self.segs[s]
        B = th.shape[1]

        def col(name: str, default: float) -> np.ndarray:
            v = self._value(th, s, name, default)
            return v if isinstance(v, np.ndarray) else np.full(B, v)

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
            j = self.index[s].get(st + "0")
            if j is not None:
                x0[k] = th[j]
        return x0

    def states(self, th: np.ndarray, s: int, dw: np.ndarray | None = None,
               da: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """States (7, n_s, B) and corrected rates (3, n_s, B) of segment ``s`` for columns ``th`` (P, B).

        ``dw``, ``da`` (3, n_s, B) are optional perturbations of the rates and specific forces
        (used to propagate input noise).  Measured states are returned as measured.
        """
        i0, i1 = self.segs[s]
        w, a = self._corrected_inputs(th, s)
        if dw is not None:
            w = w + dw
        if da is not None:
            a = a + da
        x0 = self._x0(th, s)
        if self.integrator == "ab3":
            meas = {k: v[i0:i1] for k, v in self.measured.items()}
            for k, v in meas.items():
                x0[k] = v[0]
            return eq.integrate_euler(self.dt, w, a, x0, meas), w
        return eq.integrate(self.dt, w, a, x0), w

    def _scaled(self, raw: np.ndarray, c: str, k: int, th: np.ndarray, s: int) -> np.ndarray:
        """Output ``c`` (column ``k``) from its kinematic value by the scale convention, plus the bias."""
        scale = self._value(th, s, f"{c}_scale", 1.0)
        bias = self._value(th, s, f"{c}_bias", 0.0)
        if self.scale_convention == "first_sample":
            ref = raw[:1]
        elif self.scale_convention == "trim":
            ref = self.trim[s][k]
        else:
            ref = 0.0
        return scale * (raw - ref) + ref + bias

    def outputs_of(self, X: np.ndarray, w: np.ndarray, th: np.ndarray, s: int) -> np.ndarray:
        """Model outputs of segment ``s`` from states X (7, n_s[, B]), rates w (3, n_s[, B]), params th (P,).

        Returns an array (n_s, m) or, for batched columns, (n_s, m, B).
        """
        i0, i1 = self.segs[s]
        t = self.t[i0:i1] - self.t[i0]
        if X.ndim == 3:
            t = t[:, None]
        cols = []
        air = None
        C = None
        for k, c in enumerate(self.outputs):
            if c in AIR:
                if air is None:
                    air = eq.vane_angles(X[:3], w, self.r_alpha, self.r_beta, self.r_pitot)
                y = air[AIR.index(c)]
                tau = self._value(th, s, f"{c}_delay", 0.0)
                if tau != 0.0:
                    # the sensor reports the value of tau seconds ago
                    tt = t.ravel()
                    y = (np.interp(tt - tau, tt, y) if y.ndim == 1 else
                         np.stack([np.interp(tt - tau, tt, y[:, b]) for b in range(y.shape[1])], axis=1))
                y = self._scaled(y, c, k, th, s)
            elif c in ATT:
                y = self._scaled(X[3 + ATT.index(c)], c, k, th, s)
            elif c == "h":
                y = X[6] - self._value(th, s, "wind_d", 0.0) * t
            else:  # inertial velocity
                if C is None:
                    C = eq.dcm_body_to_ned(X[3], X[4], X[5])
                kk = VEL.index(c)
                y = C[kk, 0] * X[0] + C[kk, 1] * X[1] + C[kk, 2] * X[2] + self._value(th, s, f"wind_{'ned'[kk]}", 0.0)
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
        """Measured minus model outputs per segment (ψ residuals wrapped to ±π)."""
        E = []
        for s, (i0, i1) in enumerate(self.segs):
            e = self.Z[i0:i1] - Y[s]
            if "psi" in self.outputs:
                k = self.outputs.index("psi")
                e[:, k] = (e[:, k] + np.pi) % (2 * np.pi) - np.pi
            E.append(e)
        return E

    def jacobian(self, th: np.ndarray, free: list[int]) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Model outputs and sensitivities dY/dθ (n_s, m, P) per segment by forward differences.

        Parameters that enter the integration (input errors, initial states) are perturbed
        in one batched integration; output-equation parameters reuse the nominal states.
        """
        P = len(self.params)
        Ys, Ss = [], []
        for s, (i0, i1) in enumerate(self.segs):
            dyn = [j for j in free if self.params[j].applies_to(s)
                   and self.params[j].kind in ("in_bias", "x0")]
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
                p = self.params[j]
                if p.applies_to(s) and p.kind in ("out_scale", "out_bias", "delay", "wind"):
                    tp = th.copy()
                    tp[j] += p.step
                    S[:, :, j] = (self.outputs_of(X[:, :, 0], w[:, :, 0], tp, s) - y0) / p.step
            Ys.append(y0)
            Ss.append(S)
        return Ys, Ss


__all__ = ["KinematicModel", "STATE_INDEX"]
