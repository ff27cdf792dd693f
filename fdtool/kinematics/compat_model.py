"""The output-error model of the kinematic reconstruction.

One job: integrate the kinematic equations per segment, driven by the measured
rates and specific forces corrected by the parameter vector, and evaluate the
model outputs, residuals and finite-difference sensitivities (batched).
"""

from __future__ import annotations

import numpy as np

from ..aircraft import AircraftConfig
from ..flight import FlightData
from . import equations as eq
from .compat_setup import AIR, ATT, STATES, VEL, _Param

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


def _sensor_pos(aircraft: AircraftConfig | None, name: str) -> np.ndarray:
    """Position of sensor ``name`` relative to the CG, m (body axes); zeros (at the CG) when not configured."""
    if aircraft is None or name not in aircraft.sensors:
        return np.zeros(3)
    return aircraft.sensor_position(name)


def _accel_pos(aircraft: AircraftConfig | None) -> np.ndarray:
    """Accelerometer position, m: the ``accelerometer`` sensor, else the ``imu``, else the CG."""
    has_acc = aircraft is not None and "accelerometer" in aircraft.sensors
    return _sensor_pos(aircraft, "accelerometer" if has_acc else "imu")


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

        self.r_alpha, self.r_beta, self.r_pitot = (_sensor_pos(aircraft, n)
                                                   for n in ("alpha_vane", "beta_vane", "pitot"))
        self.r_acc = _accel_pos(aircraft)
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
