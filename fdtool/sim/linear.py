"""Linear state-space model of the aircraft about trim, and its simulation.

States (:data:`~fdtool.sim.models.STATES`) are perturbations from trim:
α (rad), V (m/s), q (rad/s), θ (rad) — seed 000's longitudinal set — and
β (rad), p, r (rad/s, body axes), φ, ψ (rad); inputs
(:data:`~fdtool.sim.models.INPUTS`) δe,L, δe,R, δa, δr (rad) and throttle.  The
coefficients are :func:`~fdtool.sim.dimensional.dimensional_derivatives` (seed 000,
Table 4).  A config that gives a dimensional lateral model instead
(``[sim.lateral_state_space]``, the B-747 of seed 003) uses it as printed; its
longitudinal states then stay at trim.

The simulation is exact for inputs held over each internal step (zero-order
hold: x_{k+1} = Φ x_k + Γ u_k with Φ = e^{AΔt}), the same hold the nonlinear
model uses, so that the two agree for small inputs.  Turbulence enters through
:func:`gust_matrix` (the states stay inertial; the logged air data are
air-relative), failures through a model change with a constant term (the force
and moment change of a surface at its trim deflection).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np
from scipy.linalg import expm

from ..aircraft import AircraftConfig
from ..atmosphere import speed_of_sound
from ..errors import ConfigError
from ..kinematics.equations import dcm_body_to_ned
from .dimensional import dimensional_derivatives
from .models import (
    INPUTS,
    STATES,
    FlightCondition,
    aero_derivatives,
    flight_condition,
    has_longitudinal_aero,
    state_space_lateral_from_config,
)


@dataclass(frozen=True)
class StateSpace:
    """ẋ = A x + B u about a trim point.

    Attributes
    ----------
    A : numpy.ndarray
        9×9 state matrix (states :data:`STATES`).
    B : numpy.ndarray
        9×k input matrix (inputs ``inputs``: :data:`INPUTS`, then any extra lateral
        control of a dimensional lateral model, e.g. seed 003's ``dstab``).
    condition : FlightCondition
        Trim condition (V₀, α₀, θ₀...).
    trim_controls : mapping
        Absolute trim controls (rad; throttle).
    coefficients : mapping
        The named dimensional coefficients (``Z_alpha``...), SI.
    states, inputs : tuple of str
        Names of the rows and columns.
    longitudinal : bool
        False when the model has no longitudinal dynamics (lateral-only source).
    """

    A: np.ndarray
    B: np.ndarray
    condition: FlightCondition
    trim_controls: Mapping[str, float] = field(default_factory=dict)
    coefficients: Mapping[str, float] = field(default_factory=dict)
    states: tuple[str, ...] = STATES
    inputs: tuple[str, ...] = INPUTS
    longitudinal: bool = True

    def eigenvalues(self, block: str = "all") -> np.ndarray:
        """Eigenvalues (1/s) of the whole model, or of its ``"longitudinal"`` / ``"lateral"`` block."""
        idx = {"all": slice(0, 9), "longitudinal": slice(0, 4), "lateral": slice(4, 8)}[block]
        return np.linalg.eigvals(self.A[idx, idx])

    def longitudinal_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """A (4×4) and B (4×1, δe on both sides) on states [α, u, q, θ], seed 000's form."""
        B = self.B[:4, 0:1] + self.B[:4, 1:2]
        return self.A[:4, :4].copy(), B


def from_coefficients(d: Mapping[str, float], condition: FlightCondition) -> tuple[np.ndarray, np.ndarray]:
    """Assemble A (9×9) and B (9×5) from named dimensional coefficients.

    Parameters
    ----------
    d : mapping
        Output of :func:`~fdtool.sim.dimensional.dimensional_derivatives`.
    condition : FlightCondition
        For the kinematic rows φ̇ = p + r tan θ₀ and ψ̇ = r / cos θ₀.
    """
    A = np.zeros((9, 9))
    B = np.zeros((9, 5))
    for row, letter in ((0, "Z"), (1, "X"), (2, "M")):
        A[row, 0:4] = [d[f"{letter}_alpha"], d[f"{letter}_u"], d[f"{letter}_q"], d[f"{letter}_theta"]]
        B[row, [0, 1, 4]] = [d[f"{letter}_de_left"], d[f"{letter}_de_right"], d[f"{letter}_throttle"]]
    A[3, 2] = 1.0  # θ̇ = q (wings level)
    A[4, 4:8] = [d["Y_beta"], d["Y_p"], d["Y_r"], d["Y_phi"]]
    B[4, 2:4] = [d["Y_da"], d["Y_dr"]]
    for row, letter in ((5, "L"), (6, "N")):
        A[row, 4:7] = [d[f"{letter}_beta"], d[f"{letter}_p"], d[f"{letter}_r"]]
        B[row, :4] = [d[f"{letter}_de_left"], d[f"{letter}_de_right"], d[f"{letter}_da"], d[f"{letter}_dr"]]
    th0 = condition.theta_rad
    A[7, 5] = 1.0
    A[7, 6] = math.tan(th0)
    A[8, 6] = 1.0 / math.cos(th0)
    return A, B


def lateral_coefficients(A: np.ndarray, B: np.ndarray, inputs: tuple[str, ...], V: float) -> dict[str, float]:
    """Named coefficients (β form) of a dimensional lateral model on [v, p, r, φ].

    β = v/V, so ``Y_beta = A[0,0]``, ``Y_p = A[0,1]/V``..., ``L_beta = A[1,0] V``...
    """
    d: dict[str, float] = {
        "Y_beta": A[0, 0], "Y_p": A[0, 1] / V, "Y_r": A[0, 2] / V, "Y_phi": A[0, 3] / V,
        "L_beta": A[1, 0] * V, "L_p": A[1, 1], "L_r": A[1, 2],
        "N_beta": A[2, 0] * V, "N_p": A[2, 1], "N_r": A[2, 2],
    }
    for j, name in enumerate(inputs):
        d[f"Y_{name}"] = B[0, j] / V
        d[f"L_{name}"] = B[1, j]
        d[f"N_{name}"] = B[2, j]
    return {k: float(v) for k, v in d.items()}


def build_state_space(
    ac: AircraftConfig, aero: Mapping[str, float] | None = None, trim_result: object | None = None
) -> StateSpace:
    """The linear model of ``ac`` about its trim.

    Parameters
    ----------
    ac : AircraftConfig
        Aircraft with [aero] derivatives, or a ``[sim.lateral_state_space]`` (B-747).
    aero : mapping, optional
        Derivatives to use (e.g. post-failure); default the config's.
    trim_result : TrimResult, optional
        Trim of the nonlinear model (computed when omitted).
    """
    lat = state_space_lateral_from_config(ac)
    if lat is not None and not has_longitudinal_aero(ac):
        A4, B4, names = lat
        cond = flight_condition(ac)
        V = cond.V_mps
        # the printed model's controls beyond INPUTS (the B-747's differential stabilizer) are
        # extra columns of B, so that a flight can drive them
        inputs = INPUTS + tuple(n for n in names if n not in INPUTS)
        A = np.zeros((9, 9))
        B = np.zeros((9, len(inputs)))
        # v = V β: scale the v row and column to β
        A[4:8, 4:8] = A4
        A[4, 5:8] /= V
        A[5:8, 4] *= V
        A[3, 2] = 0.0
        A[8, 6] = 1.0 / math.cos(cond.theta_rad)
        for j, name in enumerate(names):
            col = inputs.index(name)
            B[4:8, col] = B4[:, j]
            B[4, col] /= V
        coefs = lateral_coefficients(A4, B4, names, V)
        return StateSpace(A, B, cond, {"da": 0.0, "dr": 0.0}, coefs, inputs=inputs, longitudinal=False)
    from .nonlinear import trim as _trim

    tr = trim_result if trim_result is not None else _trim(ac)
    coefs = dimensional_derivatives(ac, trim=tr.as_trim_point(), aero=aero)
    A, B = from_coefficients(coefs, tr.condition)
    return StateSpace(A, B, tr.condition, dict(tr.controls), coefs)


GUSTS = ("u_g", "v_g", "w_g", "p_g")


def gust_matrix(ac: AircraftConfig, ss: StateSpace, aero: Mapping[str, float] | None = None,
                trim_result: object | None = None) -> np.ndarray:
    """Input matrix (9×4) of the body-axis gusts ``u_g v_g w_g`` (m/s) and ``p_g`` (rad/s).

    The linear states stay inertial (α, V, β of the velocity over the ground, as in
    still air); the gusts enter the aerodynamics through the air-relative velocity
    and the gust roll rate.  With a full aerodynamic model the matrix is the
    derivative of the 6-DOF equations at trim with respect to the wind (central
    differences of :func:`fdtool.sim.nonlinear.evaluate`: lift and drag turn
    with the air-relative velocity, which no single derivative of the table
    describes).  For a lateral-only model (B-747) it is −A[:, β]/V for ``v_g``
    and the aerodynamic part of −A[:, p] for ``p_g``.
    """
    G = np.zeros((9, 4))
    c = ss.condition
    if not ss.longitudinal:
        G[:7, 1] = -ss.A[:7, 4] / c.V_mps
        G[:7, 3] = -ss.A[:7, 5]
        G[4, 3] += math.sin(c.alpha_rad)  # the kinematic W0 p term of β̇ is not aerodynamic
        return G
    from .nonlinear import airframe, evaluate

    tr = trim_result
    af = airframe(ac)
    a = dict(aero_derivatives(ac) if aero is None else aero)

    def f(wind: np.ndarray) -> np.ndarray:
        ev = evaluate(af, a, tr.x0, tr.controls, tr.thrust_N, tr.throttle, wind_b=tuple(wind[:3]), p_gust=wind[3])
        x, xd = tr.x0, ev.xdot
        V = math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
        Vd = (x[0] * xd[0] + x[1] * xd[1] + x[2] * xd[2]) / V
        ad = (x[0] * xd[2] - x[2] * xd[0]) / (x[0] ** 2 + x[2] ** 2)  # inertial α
        bd = (xd[1] * V - x[1] * Vd) / V**2
        return np.array([ad, Vd, xd[4], xd[7], bd, xd[3], xd[5], xd[6], xd[8]])

    for j, h in enumerate((1e-3, 1e-3, 1e-3, 1e-5)):
        e = np.zeros(4)
        e[j] = h
        G[:, j] = (f(e) - f(-e)) / (2 * h)
    return G


def _is_control_term(name: str) -> bool:
    """True for a control derivative (``Cm_de_left``, ``Cl_da``...), not an intercept or stability term."""
    reg = name.split("_", 1)[1]
    return reg in ("de", "de_left", "de_right", "da", "dr")


def discretize(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation: Φ = e^{AΔt}, Γ = ∫₀^Δt e^{As} ds B (``dt`` in s)."""
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = expm(M * dt)
    return E[:n, :n], E[:n, n:]


def simulate_linear_states(
    A: np.ndarray | list, B: np.ndarray, du: np.ndarray, dt: float, x0: np.ndarray | None = None,
    schedule: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] | None = None,
    feedback: Callable[[int, np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Propagate ẋ = A x + B u (+ c after a model change) with ZOH inputs.

    Parameters
    ----------
    A, B : numpy.ndarray
        Continuous model.
    du : numpy.ndarray
        Inputs (n_steps × m), held over each step of ``dt`` s.
    dt : float
        Step, s.
    x0 : numpy.ndarray, optional
        Initial perturbation (default 0: trim).
    schedule : list of (step index, A, B, c), optional
        Model changes (failures) from a step index on; ``c`` is a constant
        state-derivative term (the force and moment change at the trim controls).
    feedback : callable, optional
        ``feedback(k, x_k)`` gives the input of step ``k`` from the state at its start
        (a closed loop), in place of ``du[k]``.

    Returns
    -------
    x, xdot : numpy.ndarray
        States and state derivatives (n_steps × n) at each step.
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    N = du.shape[0]
    x = np.zeros((N, n))
    xd = np.zeros((N, n))
    cur = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).copy()
    changes = sorted(schedule or [], key=lambda s: s[0])
    Ac, Bc, cc = A, B, np.zeros(n)
    Phi, Gam = discretize(Ac, Bc, dt)
    Gc = np.zeros(n)
    ci = 0
    if feedback is not None:
        U = np.zeros((N, B.shape[1]))
        models = [(0, Ac, Bc, cc)]
    for k in range(N):
        while ci < len(changes) and changes[ci][0] <= k:
            Ac, Bc, cc = changes[ci][1], changes[ci][2], np.asarray(changes[ci][3], dtype=float)
            Phi, Gam = discretize(Ac, Bc, dt)
            # the constant term is a held input too: Γ_c = ∫ e^{As} ds c
            Gc = discretize(Ac, cc.reshape(-1, 1), dt)[1].ravel()
            ci += 1
            if feedback is not None:
                models.append((k, Ac, Bc, cc))
        x[k] = cur
        if feedback is None:
            xd[k] = Ac @ cur + Bc @ du[k] + cc
            cur = Phi @ cur + Gam @ du[k] + Gc
        else:
            U[k] = u_k = feedback(k, cur)
            cur = Phi @ cur + Gam @ u_k + Gc
    if feedback is not None:
        # state derivatives of the closed loop, model by model (one product per model, not per step)
        ends = [m[0] for m in models[1:]] + [N]
        for (k0, Am, Bm, cm), k1 in zip(models, ends):
            xd[k0:k1] = x[k0:k1] @ Am.T + U[k0:k1] @ Bm.T + cm
    return x, xd


def _feedback(closed_loop: Any, ss: StateSpace, trim_u: Mapping[str, float], du: np.ndarray,
              gust: np.ndarray | None, dt: float) -> Callable[[int, np.ndarray], np.ndarray]:
    """The closed loop as a :func:`simulate_linear_states` feedback; it writes each step's inputs into ``du``."""
    c = ss.condition
    al0, V0, th0 = c.alpha_rad, c.V_mps, c.theta_rad
    # commanded channel → input column of the model (channels the model has no column for drop out)
    P = np.zeros((len(ss.inputs), len(closed_loop.channels)))
    for i, name in enumerate(closed_loop.channels):
        if name in ss.inputs:
            P[ss.inputs.index(name), i] = 1.0
    u_trim = np.array([float(trim_u.get(name, 0.0)) for name in ss.inputs])
    vd0 = -V0 * math.sin(th0 - al0)
    dev = np.zeros(10)
    dh = 0.0

    def feedback(k: int, x: np.ndarray) -> np.ndarray:
        nonlocal dh
        dev[:4] = x[:4]
        dev[4] = dh
        dev[5:] = x[4:9]
        dev[9] = (dev[9] + math.pi) % (2.0 * math.pi) - math.pi
        du[k] = P @ closed_loop.step(k, dev) - u_trim
        # altitude: ḣ = −v_d of the inertial velocity, with the output equations' kinematics
        al, V, be, th, ph = al0 + x[0], V0 + x[1], x[4], th0 + x[3], x[7]
        cb, ct = math.cos(be), math.cos(th)
        vd = V * (-math.sin(th) * math.cos(al) * cb + math.sin(ph) * ct * math.sin(be)
                  + math.cos(ph) * ct * math.sin(al) * cb)
        dh -= (vd - vd0) * dt
        return du[k] if gust is None else np.concatenate([du[k], gust[k]])

    return feedback


def simulate_linear(
    ac: AircraftConfig,
    t_out: np.ndarray,
    controls: Mapping[str, np.ndarray],
    t_ctrl: np.ndarray,
    ss: StateSpace | None = None,
    aero_schedule: object | None = None,
    trim_result: object | None = None,
    wind_b: Mapping[str, np.ndarray] | None = None,
    closed_loop: Any = None,
) -> dict[str, np.ndarray]:
    """Simulate the linear model and return the canonical channels on ``t_out``.

    Parameters
    ----------
    ac : AircraftConfig
        Aircraft.
    t_out : numpy.ndarray
        Output times, s (a subset of ``t_ctrl``, uniform).
    controls : mapping
        Absolute controls on ``t_ctrl`` (``de_left de_right da dr`` rad, ``throttle``; the
        model's extra inputs such as ``dstab``, rad).
    t_ctrl : numpy.ndarray
        Internal grid, s.
    ss : StateSpace, optional
        Model (default :func:`build_state_space`).
    aero_schedule : AeroSchedule, optional
        Derivative changes in time (failures): the model is rebuilt for each set.
    trim_result : TrimResult, optional
        Trim (for the output equations and rebuilt models).
    wind_b : mapping, optional
        Gusts ``u_g v_g w_g`` (m/s, body axes) and ``p_g`` (rad/s) on ``t_ctrl``
        (:func:`gust_matrix`); the air-data outputs are then air-relative.
    closed_loop : fdtool.sim.autopilot.ClosedLoop, optional
        Autopilot and actuators: each internal step's controls come from it, with the
        state at the start of the step (the altitude deviation integrated from the
        exact kinematics of the linear states), instead of ``controls``.

    Returns
    -------
    dict of str to numpy.ndarray
        The same channels as :func:`fdtool.sim.nonlinear.simulate_nonlinear`
        (without ``thrust`` for a lateral-only model).  Output equations
        (specific force, air-relative velocity, NED velocity) are evaluated
        exactly on the linear states.
    """
    from .nonlinear import _aero_body, _density, airframe, thrust
    from .nonlinear import trim as _trim

    lon = has_longitudinal_aero(ac)
    tr = trim_result if trim_result is not None else (_trim(ac) if lon else None)
    ss = ss or build_state_space(ac, trim_result=tr)
    dt = float(t_ctrl[1] - t_ctrl[0])
    step = int(round((t_out[1] - t_out[0]) / dt)) if t_out.size > 1 else 1
    trim_u = {k: float(ss.trim_controls.get(k, 0.0)) for k in ss.inputs}
    du = np.column_stack([np.asarray(controls[k], dtype=float) - trim_u[k] if k in controls else np.zeros(t_ctrl.size)
                          for k in ss.inputs])
    has_wind = wind_b is not None
    zero = np.zeros(t_ctrl.size)
    gust = np.column_stack([np.asarray((wind_b or {}).get(k, zero), dtype=float) for k in GUSTS])
    sched = []
    if aero_schedule is not None and lon:
        a_nom = aero_derivatives(ac)
        u0 = np.array([trim_u[k] for k in INPUTS])
        for t0, aset in zip(aero_schedule.times[1:], aero_schedule.sets[1:]):
            k0 = int(np.searchsorted(t_ctrl, t0 - 1e-12))
            s2 = build_state_space(ac, aero=aset, trim_result=tr)
            # A changed control effectiveness changes the force and moment of the surfaces at
            # their trim deflection: c = (B_post − B_mixed) u₀, with B_mixed the post-failure
            # model but nominal control derivatives (the stability changes are about trim).
            mixed = {k: (a_nom[k] if _is_control_term(k) else v) for k, v in aset.items()}
            s_mixed = build_state_space(ac, aero=mixed, trim_result=tr)
            B2 = np.hstack([s2.B, gust_matrix(ac, s2, aset, tr)]) if has_wind else s2.B
            sched.append((k0, s2.A, B2, (s2.B - s_mixed.B) @ u0))
    feedback = None if closed_loop is None else _feedback(closed_loop, ss, trim_u, du, gust if has_wind else None, dt)
    if has_wind:
        x, xd = simulate_linear_states(ss.A, np.hstack([ss.B, gust_matrix(ac, ss, None, tr)]),
                                       np.hstack([du, gust]), dt, schedule=sched, feedback=feedback)
    else:
        x, xd = simulate_linear_states(ss.A, ss.B, du, dt, schedule=sched, feedback=feedback)
    idx = np.arange(0, t_ctrl.size, step)[: t_out.size]
    if idx.size < t_out.size:
        raise ConfigError("internal grid shorter than the output grid")
    x, xd, du_o, gust_o = x[idx], xd[idx], du[idx], gust[idx]
    c = ss.condition
    out: dict[str, np.ndarray] = {}
    alpha_i = c.alpha_rad + x[:, 0]  # inertial (still-air) angles and speed
    V_i = c.V_mps + x[:, 1]
    beta_i = x[:, 4]
    out["p"], out["q"], out["r"] = x[:, 5], x[:, 2], x[:, 6]
    out["pdot"], out["qdot"], out["rdot"] = xd[:, 5], xd[:, 2], xd[:, 6]
    out["phi"], out["theta"], out["psi"] = x[:, 7], c.theta_rad + x[:, 3], x[:, 8]
    ui = V_i * np.cos(alpha_i) * np.cos(beta_i)
    vi = V_i * np.sin(beta_i)
    wi = V_i * np.sin(alpha_i) * np.cos(beta_i)
    # air-relative velocity: inertial minus wind (the logged air data)
    u, v, w = ui - gust_o[:, 0], vi - gust_o[:, 1], wi - gust_o[:, 2]
    V = np.sqrt(u**2 + v**2 + w**2)
    alpha = np.arctan2(w, u)
    beta = np.arcsin(np.clip(v / V, -1.0, 1.0))
    out["V"], out["alpha"], out["beta"] = V, alpha, beta
    out["u"], out["v"], out["w"] = u, v, w
    ned = np.empty((t_out.size, 3))
    wind_ned = np.empty((t_out.size, 3))
    for j in range(t_out.size):
        # the frame kernel of the data-compatibility check, sample by sample: scalar sines are the
        # C library's, so the logged flights stay bit-identical (numpy's vectorised ones differ in the
        # last bit)
        R = dcm_body_to_ned(float(out["phi"][j]), float(out["theta"][j]), float(out["psi"][j]))
        ned[j] = R @ np.array([ui[j], vi[j], wi[j]])
        wind_ned[j] = R @ gust_o[j, :3]
    out["vn"], out["ve"], out["vd"] = ned[:, 0], ned[:, 1], ned[:, 2]
    if has_wind:
        out["wind_n"], out["wind_e"], out["wind_d"] = wind_ned[:, 0], wind_ned[:, 1], wind_ned[:, 2]
    h_dt = float(t_out[1] - t_out[0]) if t_out.size > 1 else 0.0
    pos = np.vstack([np.zeros(3), np.cumsum(0.5 * (ned[1:] + ned[:-1]) * h_dt, axis=0)])
    out["pos_n"], out["pos_e"], out["pos_d"] = pos[:, 0], pos[:, 1], pos[:, 2]
    h = c.altitude_m - pos[:, 2]
    out["h"] = h
    g = c.g
    if lon:
        af = airframe(ac)
        a_nom = aero_derivatives(ac)
        rho = np.array([_density(af, float(hh)) for hh in h])
        ax = np.empty(t_out.size)
        ay = np.empty(t_out.size)
        az = np.empty(t_out.size)
        T = np.empty(t_out.size)
        for j in range(t_out.size):
            ctrl = {k: trim_u[k] + du_o[j, i] for i, k in enumerate(INPUTS)}
            a = aero_schedule.at(float(t_out[j])) if aero_schedule is not None else a_nom
            T[j] = thrust(af, tr.thrust_N, tr.throttle, ctrl["throttle"], float(V[j]))
            # the linear model holds ρ at its trim value: so do its output equations
            X, Y, Z, _, _, _ = _aero_body(af, a, float(V[j]), float(alpha[j]), float(beta[j]),
                                          float(x[j, 5] - gust_o[j, 3]), float(x[j, 2]), float(x[j, 6]),
                                          float(xd[j, 0]), ctrl, af.rho0, T[j])
            ax[j], ay[j], az[j] = X / af.m, Y / af.m, Z / af.m
        out["ax"], out["ay"], out["az"] = ax, ay, az
        out["thrust"] = T
        out["rho"] = rho
    else:
        # Lateral-only source: longitudinal specific force stays at its trim value;
        # ay is the aerodynamic side force per unit mass, Y_v v_air + Y_δ δ (the printed
        # A's v̇ row is that plus the kinematic W₀ p − U₀ r + g cos θ₀ φ; CY_p = CY_r = 0).
        lat = state_space_lateral_from_config(ac)
        assert lat is not None
        A4, B4, names = lat
        ay = A4[0, 0] * c.V_mps * beta
        for j, name in enumerate(names):
            ay = ay + B4[0, j] * du_o[:, ss.inputs.index(name)]
        out["ax"] = np.full(t_out.size, g * math.sin(c.theta_rad))
        out["ay"] = ay
        out["az"] = np.full(t_out.size, -g * math.cos(c.theta_rad))
        out["rho"] = np.full(t_out.size, c.rho_kgm3)
    out["qbar"] = 0.5 * out["rho"] * V**2
    out["mach"] = V / speed_of_sound(h)
    return out
