"""Trim-holding autopilot of the simulator: LQR holds designed on the linear model.

Open loop, a reference aircraft drifts away from its flight condition between
maneuvers: the F-4 at Mach 0.9 has a divergent longitudinal mode (λ = +0.040 1/s,
time to double 17 s), and every aircraft's altitude and heading are neutrally
stable, so each maneuver leaves an offset that nothing removes.  A long flight
(more than :data:`LONG_FLIGHT_S`) therefore flies with an autopilot, as a
flight-test aircraft does between test points:

* **longitudinal** — elevator (both sides alike) and throttle hold airspeed,
  altitude and pitch attitude (feedback of α, V, q, θ, h and the integrals of the
  airspeed and altitude errors, so that a failure or the nonlinear model's
  difference from the linear one leaves no steady error);
* **lateral** — aileron and rudder hold the wings level and the heading (feedback
  of β, p, r, φ, ψ and the integrals of the bank and heading errors).

The gains are a linear-quadratic regulator (``scipy.linalg.solve_continuous_are``)
of the config's linear model about trim (:func:`fdtool.sim.linear.build_state_space`,
altitude added as ḣ = V₀ cos γ₀ (Δθ − Δα) + sin γ₀ ΔV), with Bryson's weights: the
inverse squares of the largest excursion from trim wanted (:data:`LON_MAX_EXCURSION`,
:data:`LAT_MAX_EXCURSION`).  They are deliberately gentle (closed-loop bandwidth
well below the short period and Dutch roll) so that the autopilot's corrections
between maneuvers are small, slow control motions that maneuver detection does not
take for inputs.  The feedback is the inertial (INS) state; the autopilot runs at
the internal integration rate with its command held over each step.

During each maneuver and its free response (:data:`FREE_RESPONSE_S`, the
estimation's default free-response window) the autopilot is **disengaged**: its
command is frozen at its value when the maneuver starts and its integrators stop,
so the identification data are open loop (the logged controls are the maneuver
input plus a constant).  It re-engages with a smooth fade over :data:`FADE_S` so
that no control step appears.  Mode ``"on"`` keeps it engaged through the
maneuvers (closed-loop identification data, to measure what that does to the
estimates: the feedback correlates the controls with the states).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError

#: a flight longer than this (s) flies with the autopilot by default (mode "auto")
LONG_FLIGHT_S = 120.0
#: the autopilot stays disengaged this long after each maneuver ends (s): its free response
FREE_RESPONSE_S = 3.0
#: re-engagement fade (s): the command blends from its frozen value to the autopilot's
FADE_S = 5.0
#: autopilot modes of :func:`fdtool.sim.simulate_flight`
MODES = ("auto", "off", "between", "on")

#: states fed back by each loop (deviations from trim; SI, rad)
LON_STATES = ("alpha", "V", "q", "theta", "h")
LAT_STATES = ("beta", "p", "r", "phi", "psi")

#: Bryson's rule: the largest excursion from trim wanted per state and control
#: (angles deg, rates deg/s, V as a fraction of trim airspeed, h m, throttle fraction)
LON_MAX_EXCURSION = {"alpha": 2.0, "V": 0.02, "q": 5.0, "theta": 2.0, "h": 30.0, "de": 0.25, "throttle": 0.05}
LAT_MAX_EXCURSION = {"beta": 2.0, "p": 10.0, "r": 5.0, "phi": 10.0, "psi": 10.0, "da": 0.25, "dr": 0.25}
#: the integral of a held error is weighted as its largest excursion held this long (s)
INTEGRATOR_TIME_S = 30.0


@dataclass(frozen=True)
class AutopilotLoop:
    """One axis of the autopilot: its controls, the states it feeds back and its gains.

    Attributes
    ----------
    axis : str
        ``"longitudinal"`` or ``"lateral"``.
    controls : tuple of str
        Controls it moves (``de`` moves both elevator sides alike).
    states : tuple of str
        States fed back (deviations from trim): :data:`LON_STATES` or :data:`LAT_STATES`.
    holds : tuple of str
        States whose error is also integrated (held to trim without steady error).
    gain : numpy.ndarray
        ``(len(controls), len(states) + len(holds))``: the command is
        ``Δu = −K [Δx; ∫Δx_hold dt]`` (SI: rad per rad, rad per m/s, rad per m, per s for the integrals).
    eigenvalues : tuple of complex
        Closed-loop eigenvalues of the linear design model, 1/s.
    """

    axis: str
    controls: tuple[str, ...]
    states: tuple[str, ...]
    holds: tuple[str, ...]
    gain: np.ndarray
    eigenvalues: tuple[complex, ...]

    @property
    def hold_index(self) -> np.ndarray:
        """Positions of :attr:`holds` in :attr:`states`."""
        return np.array([self.states.index(s) for s in self.holds], dtype=int)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the truth file's ``autopilot.loops`` entries)."""
        cols = list(self.states) + [f"int_{s}" for s in self.holds]
        return {
            "axis": self.axis, "controls": list(self.controls), "feedback": list(self.states),
            "integral_of": list(self.holds),
            "gain": {c: dict(zip(cols, (float(g) for g in row))) for c, row in zip(self.controls, self.gain)},
            "closed_loop_eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "units": "du = -K [dx; integral of dx dt]; SI (rad, m/s, m, s; throttle fraction)",
        }


def _lqr(A: np.ndarray, B: np.ndarray, q_max: np.ndarray, r_max: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray]:
    """LQR gain and closed-loop eigenvalues with Bryson's weights Q = diag(1/q_max²), R = diag(1/r_max²)."""
    from scipy.linalg import solve_continuous_are

    Q = np.diag(1.0 / q_max**2)
    R = np.diag(1.0 / r_max**2)
    try:
        P = solve_continuous_are(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as e:
        raise ConfigError(f"{where}: the autopilot cannot be designed (the linear model is not stabilisable "
                          f"by its controls: {e})") from None
    K = np.linalg.solve(R, B.T @ P)
    eig = np.linalg.eigvals(A - B @ K)
    if not np.all(eig.real < 0):
        raise ConfigError(f"{where}: the autopilot design is not stable (closed-loop eigenvalue "
                          f"{eig[np.argmax(eig.real)]:.3g} 1/s)")
    return K, eig


def _augment(A: np.ndarray, B: np.ndarray, hold_idx: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """The model with the integrals of the held states appended (ż = x[hold_idx])."""
    n, m, k = A.shape[0], B.shape[1], len(hold_idx)
    Aa = np.zeros((n + k, n + k))
    Aa[:n, :n] = A
    for i, j in enumerate(hold_idx):
        Aa[n + i, j] = 1.0
    Ba = np.vstack([B, np.zeros((k, m))])
    return Aa, Ba


def design_autopilot(ss: Any, where: str = "autopilot") -> tuple[AutopilotLoop, ...]:
    """The autopilot's loops for a linear model about trim (see the module docstring).

    Parameters
    ----------
    ss : fdtool.sim.linear.StateSpace
        The linear model (states :data:`fdtool.sim.models.STATES`, inputs
        ``de_left de_right da dr throttle``...).
    where : str
        Name of the aircraft config, for error messages.

    Returns
    -------
    tuple of AutopilotLoop
        The longitudinal loop (when the model has longitudinal dynamics; throttle and the
        airspeed integral only when the throttle moves the aircraft), then the lateral loop.

    Raises
    ------
    ConfigError
        When the model cannot be stabilised by its controls.
    """
    c = ss.condition
    V0, gam = c.V_mps, c.gamma_rad
    deg = math.pi / 180.0
    loops = []
    ins = list(ss.inputs)
    if ss.longitudinal:
        A = np.zeros((5, 5))
        A[:4, :4] = ss.A[:4, :4]
        # ḣ = V sin(θ − α) about trim
        A[4, 0], A[4, 1], A[4, 3] = -V0 * math.cos(gam), math.sin(gam), V0 * math.cos(gam)
        b_de = ss.B[:4, ins.index("de_left")] + ss.B[:4, ins.index("de_right")]
        b_thr = ss.B[:4, ins.index("throttle")]
        thr = bool(np.any(b_thr != 0.0))
        B = np.zeros((5, 2 if thr else 1))
        B[:4, 0] = b_de
        if thr:
            B[:4, 1] = b_thr
        controls = ("de", "throttle") if thr else ("de",)
        # airspeed can be held without steady error only with the throttle (drag balance)
        holds = ("V", "h") if thr else ("h",)
        mx = LON_MAX_EXCURSION
        x_max = np.array([mx["alpha"] * deg, mx["V"] * V0, mx["q"] * deg, mx["theta"] * deg, mx["h"]])
        hold_idx = [LON_STATES.index(s) for s in holds]
        Aa, Ba = _augment(A, B, hold_idx)
        q_max = np.concatenate([x_max, x_max[hold_idx] * INTEGRATOR_TIME_S])
        r_max = np.array([mx["de"] * deg] + ([mx["throttle"]] if thr else []))
        K, eig = _lqr(Aa, Ba, q_max, r_max, where)
        loops.append(AutopilotLoop("longitudinal", controls, LON_STATES, holds, K, tuple(complex(e) for e in eig)))
    A = ss.A[4:9, 4:9].copy()
    B = ss.B[4:9, [ins.index("da"), ins.index("dr")]]
    # heading only: the bank's integral is nearly the heading's (ψ̇ ≈ g φ / V in a coordinated
    # turn), so integrating both leaves an almost uncontrollable mode (a pole near -0.001 1/s)
    holds = ("psi",)
    mx = LAT_MAX_EXCURSION
    x_max = np.array([mx["beta"], mx["p"], mx["r"], mx["phi"], mx["psi"]]) * deg
    hold_idx = [LAT_STATES.index(s) for s in holds]
    Aa, Ba = _augment(A, B, hold_idx)
    q_max = np.concatenate([x_max, x_max[hold_idx] * INTEGRATOR_TIME_S])
    K, eig = _lqr(Aa, Ba, q_max, np.array([mx["da"], mx["dr"]]) * deg, where)
    loops.append(AutopilotLoop("lateral", ("da", "dr"), LAT_STATES, holds, K, tuple(complex(e) for e in eig)))
    return tuple(loops)


def maneuver_windows(
    t: np.ndarray,
    events: Sequence[Any] = (),
    perturbations: Mapping[str, np.ndarray] | None = None,
    free_response_s: float = FREE_RESPONSE_S,
) -> list[tuple[float, float]]:
    """Spans of the maneuvers and their free responses, merged, s.

    Parameters
    ----------
    t : numpy.ndarray
        Time base of ``perturbations``, s (its ends clip the windows).
    events : sequence of InputEvent
        Input events: each gives ``[t_start, t_end + free_response_s]``.
    perturbations : mapping of str to numpy.ndarray, optional
        Raw input perturbations (when there are no events): the spans where any is non-zero.
    free_response_s : float
        Free response appended to each maneuver, s.

    Returns
    -------
    list of (float, float)
        Sorted, non-overlapping windows within ``[t[0], t[-1]]``.
    """
    spans: list[tuple[float, float]] = [(float(e.t_start), float(e.t_end)) for e in events]
    if not spans and perturbations:
        active = np.zeros(t.size, dtype=bool)
        for u in perturbations.values():
            active |= np.asarray(u) != 0.0
        if np.any(active):
            edges = np.flatnonzero(np.diff(np.concatenate([[0], active.astype(np.int8), [0]])))
            dt = float(t[1] - t[0]) if t.size > 1 else 0.0
            spans = [(float(t[a]), float(t[b - 1]) + dt) for a, b in zip(edges[::2], edges[1::2])]
    out: list[tuple[float, float]] = []
    t0, t1 = float(t[0]), float(t[-1])
    for a, b in sorted((max(a, t0), min(b + free_response_s, t1)) for a, b in spans):
        if b <= a:
            continue
        if out and a <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


def engagement(t: np.ndarray, windows: Sequence[tuple[float, float]], fade_s: float = FADE_S) -> np.ndarray:
    """Autopilot authority over time: 0 disengaged (in a window), 1 engaged, a cosine fade after each window.

    Parameters
    ----------
    t : numpy.ndarray
        Time base, s.
    windows : sequence of (float, float)
        Disengaged spans ``[start, end)``, s.
    fade_s : float
        Re-engagement fade, s (0: at once).

    Returns
    -------
    numpy.ndarray
        Weight in [0, 1] per sample.
    """
    w = np.ones(t.size)
    for a, b in windows:
        w[(t >= a) & (t < b)] = 0.0
        if fade_s > 0:
            m = (t >= b) & (t < b + fade_s)
            w[m] = np.minimum(w[m], 0.5 - 0.5 * np.cos(np.pi * (t[m] - b) / fade_s))
    return w


class ClosedLoop:
    """The autopilot and the actuators in the integration loop (one call per internal step).

    Each step the autopilot's command is added to the open-loop command (trim plus
    maneuver input), the sum is limited to the surface travel, and stuck surfaces keep
    their position (:func:`fdtool.sim.failures.apply_to_controls` does the same for an
    open-loop flight).  The deflections taken are kept (:attr:`actual`): they are what
    the log records.

    Parameters
    ----------
    loops : sequence of AutopilotLoop
        From :func:`design_autopilot`.
    weight : numpy.ndarray
        Autopilot authority per internal step (:func:`engagement`).
    commanded : mapping of str to numpy.ndarray
        Open-loop absolute commands on the internal grid (``de_left de_right da dr``
        rad, ``throttle``, extra lateral controls), before limits.
    t : numpy.ndarray
        Internal grid, s (uniform).
    limits : mapping of str to (float, float)
        Travel of ``de`` (both sides), ``da``, ``dr``, ``throttle``.
    failures : sequence of SurfaceFailure
        Stuck surfaces hold their position from the failure on.
    """

    def __init__(self, loops: Sequence[AutopilotLoop], weight: np.ndarray, commanded: Mapping[str, np.ndarray],
                 t: np.ndarray, limits: Mapping[str, tuple[float, float]], failures: Sequence[Any] = ()) -> None:
        self.loops = tuple(loops)
        self.weight = np.asarray(weight, dtype=float)
        self.t = np.asarray(t, dtype=float)
        self.dt = float(t[1] - t[0])
        #: commanded channels, in the column order of the arrays below
        self.channels = tuple(commanded)
        self._cmd = np.column_stack([np.asarray(commanded[c], dtype=float) for c in self.channels])
        self._actual = np.empty_like(self._cmd)
        # one gain matrix over all loops: deviations (lon 5, lat 5) and every loop's integrators
        self.ap_controls = tuple(c for lp in self.loops for c in lp.controls)
        n_int = sum(len(lp.holds) for lp in self.loops)
        self._K = np.zeros((len(self.ap_controls), 10 + n_int))
        self._hold = np.zeros(n_int, dtype=int)
        r = zi = 0
        for lp in self.loops:
            off = 0 if lp.axis == "longitudinal" else 5
            nc, ns, nh = len(lp.controls), len(lp.states), len(lp.holds)
            self._K[r:r + nc, off:off + ns] = lp.gain[:, :ns]
            self._K[r:r + nc, 10 + zi:10 + zi + nh] = lp.gain[:, ns:]
            self._hold[zi:zi + nh] = off + lp.hold_index
            r, zi = r + nc, zi + nh
        # autopilot control → commanded channel (de moves both elevator sides alike)
        self._M = np.zeros((len(self.channels), len(self.ap_controls)))
        for i, ch in enumerate(self.channels):
            name = "de" if ch in ("de_left", "de_right") else ch
            if name in self.ap_controls:
                self._M[i, self.ap_controls.index(name)] = 1.0
        lim = [limits.get("de" if c.startswith("de") else c) or (-math.inf, math.inf) for c in self.channels]
        self._lo = np.array([a for a, _ in lim])
        self._hi = np.array([b for _, b in lim])
        self._stuck = [(int(np.argmax(self.t >= f.t_s)), self.channels.index(side), f.position_rad)
                       for f in failures if f.kind == "stuck" and np.any(self.t >= f.t_s)
                       for side in f.sides if side in self.channels]
        self._stuck_at: dict[int, float] = {}
        self._xz = np.zeros(10 + n_int)  # deviations, then the integrators: the gain's input
        self._psi_ref = 0.0
        self._frozen = np.zeros(len(self.ap_controls))
        self._last = np.zeros(len(self.ap_controls))
        #: the autopilot's own command per internal step (rad; throttle fraction), by control
        self.command = np.zeros((self.t.size, len(self.ap_controls)))

    @property
    def actual(self) -> dict[str, np.ndarray]:
        """The deflections taken per internal step, by channel (rad; throttle fraction)."""
        return {c: self._actual[:, i] for i, c in enumerate(self.channels)}

    def step(self, k: int, deviations: np.ndarray) -> np.ndarray:
        """The deflections at internal step ``k`` for the state deviations from trim.

        Parameters
        ----------
        k : int
            Internal step.
        deviations : numpy.ndarray
            Δα, ΔV, q, Δθ, Δh, β, p, r, φ, Δψ (rad, m/s, rad/s, m; Δψ from the trim heading);
            the heading is held at its value when the autopilot (re-)engages.

        Returns
        -------
        numpy.ndarray
            Absolute deflections (rad) and throttle, in the order of :attr:`channels`.
        """
        w = float(self.weight[k])
        if w > 0.0:
            if k == 0 or self.weight[k - 1] == 0.0:
                # (re-)engaging: hold the heading the aircraft has now, as an autopilot's heading
                # hold does when it is engaged (heading does not change the flight condition, and
                # turning back to the trim heading after every lateral maneuver would take large
                # aileron and rudder commands that look like inputs)
                self._psi_ref = float(deviations[9])
            xz = self._xz
            xz[:10] = deviations
            xz[9] = wrap_angle(xz[9] - self._psi_ref)
            u_ap = -(self._K @ xz)
            out = u_ap if w >= 1.0 else w * u_ap + (1.0 - w) * self._frozen
            # the integrators run only while the autopilot has authority (no wind-up when frozen)
            xz[10:] += (w * self.dt) * xz[self._hold]
            self._last = out
        else:
            if k > 0 and self.weight[k - 1] > 0.0:
                self._frozen = self._last  # disengaged: hold the command of the step before
            out = self._frozen
        self.command[k] = out
        u = np.minimum(np.maximum(self._cmd[k] + self._M @ out, self._lo), self._hi)
        for j, (k0, col, pos) in enumerate(self._stuck):
            if k >= k0:
                if j not in self._stuck_at:
                    self._stuck_at[j] = float(u[col]) if pos is None else float(pos)
                u[col] = self._stuck_at[j]
        self._actual[k] = u
        return u


def wrap_angle(a: float) -> float:
    """An angle wrapped to [−π, π), rad."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi
