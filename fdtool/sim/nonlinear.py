"""Nonlinear six-degree-of-freedom rigid-body simulation (flat earth, body axes).

States (12): inertial velocity in body axes u, v, w (m/s); body rates p, q, r
(rad/s); Euler angles φ, θ, ψ (rad); NED position n, e, d (m).  The rigid-body
dynamics and kinematics are fully nonlinear (full inertia tensor with Ixz,
gyroscopic coupling, gravity, Euler-angle kinematics); the aerodynamics are the
config's nondimensional derivatives, linear in the aerodynamic states:

    CL = CL_0 + CL_alpha α + CL_q q̂ + CL_alphadot α̇̂ + CL_u û + CL_de_left δe,L + CL_de_right δe,R
    CD = CD_0 + CD_alpha α + CD_q q̂ + CD_u û + CD_de_left δe,L + CD_de_right δe,R
    Cm = Cm_0 + Cm_alpha α + Cm_q q̂ + Cm_alphadot α̇̂ + Cm_u û + Cm_de_left δe,L + Cm_de_right δe,R
    CY, Cl, Cn = C_0 + C_beta β + C_p p̂ + C_r r̂ + C_da δa + C_dr δr (+ Cl, Cn of δe,L, δe,R)

with q̂ = q c̄/2V, p̂ = p b/2V, r̂ = r b/2V, α̇̂ = α̇ c̄/2V, û = (V − V₀)/V₀.  Lift
and drag act normal and parallel to the air-relative velocity in the body x-z
plane, side force along body y; moments and rates are body axes.  Wind and
turbulence enter through the air-relative velocity (u − u_g, ...) and the
gust roll rate (p − p_g).  The α̇ term is solved exactly each evaluation (the
forces are linear in α̇), which is where the (V − Z_α̇) denominators of the
linear model come from.  Thrust acts along body x through the CG:
T = T₀ + dT/dδt (δt − δt₀) + dT/dV (V − V₀).

Integration is classical RK4 at a fixed internal step (≥ 100 Hz) with the
controls and the wind held over each step (as a digital actuator command is);
outputs are taken every k-th step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..aircraft import AircraftConfig
from ..atmosphere import density, speed_of_sound
from ..errors import ConfigError
from ..kinematics.equations import dcm_body_to_ned
from .models import (
    FlightCondition,
    TrimPoint,
    aero_derivatives,
    flight_condition,
    has_longitudinal_aero,
    sim_table,
)

#: controls of the nonlinear model (de is split into its two sides)
CONTROLS = ("de_left", "de_right", "da", "dr", "throttle")


@dataclass(frozen=True)
class Airframe:
    """Numbers the equations of motion need, precomputed from a config (SI).

    Attributes
    ----------
    S, b, c, m : float
        Wing area m², span m, chord m, mass kg.
    inertia : numpy.ndarray
        3×3 inertia tensor, kg·m².
    V0, h0, rho0 : float
        Reference airspeed (m/s), altitude (m) and density (kg/m³) of the model.
    g : float
        Gravity, m/s².
    dT_dthrottle, dT_dV : float
        Thrust gains, N per unit throttle and N/(m/s).
    limits : mapping
        Control limits (rad; throttle 0..1) as (low, high).
    """

    S: float
    b: float
    c: float
    m: float
    inertia: np.ndarray
    V0: float
    h0: float
    rho0: float
    g: float
    dT_dthrottle: float
    dT_dV: float
    limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    inertia_inv: np.ndarray = field(default_factory=lambda: np.eye(3))


def airframe(ac: AircraftConfig) -> Airframe:
    """The :class:`Airframe` of a config (``[sim]``: ``thrust_per_throttle_N``,
    ``thrust_dV_Nspm``, ``<control>_limits_deg``, ``throttle_limits``)."""
    cond = flight_condition(ac)
    sim = sim_table(ac)
    where = ac.path or ac.name
    limits: dict[str, tuple[float, float]] = {}
    for ch in ("de", "da", "dr"):
        key = f"{ch}_limits_deg"
        if key in sim:
            lo, hi = (float(x) for x in sim[key])
            if not lo < hi:
                raise ConfigError(f"{where}: sim.{key} must be [low, high] with low < high")
            limits[ch] = (math.radians(lo), math.radians(hi))
    limits["throttle"] = tuple(float(x) for x in sim.get("throttle_limits", (0.0, 1.0)))  # type: ignore[assignment]
    return Airframe(
        S=ac.wing_area_m2, b=ac.span_m, c=ac.chord_m, m=ac.mass_kg, inertia=ac.inertia,
        inertia_inv=np.linalg.inv(ac.inertia),
        V0=cond.V_mps, h0=cond.altitude_m, rho0=cond.rho_kgm3, g=cond.g,
        dT_dthrottle=float(sim.get("thrust_per_throttle_N", 0.0)), dT_dV=float(sim.get("thrust_dV_Nspm", 0.0)),
        limits=limits,
    )


def _density(af: Airframe, h: float) -> float:
    # ISA density ratio about the model's reference density: the config's ρ at h0 holds exactly.
    return af.rho0 * float(density(h)) / float(density(af.h0))


def _aero_body(
    af: Airframe, a: Mapping[str, float], V: float, alpha: float, beta: float,
    p: float, q: float, r: float, alphadot: float, ctrl: Mapping[str, float], rho: float, T: float,
) -> tuple[float, float, float, float, float, float]:
    """Aerodynamic + thrust force (N) and moment (N·m) in body axes."""
    qbar = 0.5 * rho * V * V
    kc = af.c / (2.0 * V)
    kb = af.b / (2.0 * V)
    uh = (V - af.V0) / af.V0
    dl, dr_e = ctrl["de_left"], ctrl["de_right"]
    CL = (a["CL_0"] + a["CL_alpha"] * alpha + a["CL_q"] * q * kc + a["CL_alphadot"] * alphadot * kc
          + a["CL_u"] * uh + a["CL_de_left"] * dl + a["CL_de_right"] * dr_e)
    CD = (a["CD_0"] + a["CD_alpha"] * alpha + a["CD_q"] * q * kc + a["CD_u"] * uh
          + a["CD_de_left"] * dl + a["CD_de_right"] * dr_e)
    Cm = (a["Cm_0"] + a["Cm_alpha"] * alpha + a["Cm_q"] * q * kc + a["Cm_alphadot"] * alphadot * kc
          + a["Cm_u"] * uh + a["Cm_de_left"] * dl + a["Cm_de_right"] * dr_e)
    ph, rh = p * kb, r * kb
    da, drud = ctrl["da"], ctrl["dr"]
    CY = a["CY_0"] + a["CY_beta"] * beta + a["CY_p"] * ph + a["CY_r"] * rh + a["CY_da"] * da + a["CY_dr"] * drud
    Cl = (a["Cl_0"] + a["Cl_beta"] * beta + a["Cl_p"] * ph + a["Cl_r"] * rh + a["Cl_da"] * da + a["Cl_dr"] * drud
          + a["Cl_de_left"] * dl + a["Cl_de_right"] * dr_e)
    Cn = (a["Cn_0"] + a["Cn_beta"] * beta + a["Cn_p"] * ph + a["Cn_r"] * rh + a["Cn_da"] * da + a["Cn_dr"] * drud
          + a["Cn_de_left"] * dl + a["Cn_de_right"] * dr_e)
    qS = qbar * af.S
    ca, sa = math.cos(alpha), math.sin(alpha)
    X = qS * (-CD * ca + CL * sa) + T
    Z = qS * (-CD * sa - CL * ca)
    Y = qS * CY
    return X, Y, Z, qS * af.b * Cl, qS * af.c * Cm, qS * af.b * Cn


def thrust(af: Airframe, T0: float, throttle0: float, throttle: float, V: float) -> float:
    """Thrust along body x, N, for throttle setting ``throttle`` at airspeed ``V`` (m/s)."""
    return T0 + af.dT_dthrottle * (throttle - throttle0) + af.dT_dV * (V - af.V0)


@dataclass
class _Eval:
    xdot: np.ndarray
    aux: dict[str, float]


def evaluate(
    af: Airframe, a: Mapping[str, float], x: np.ndarray, ctrl: Mapping[str, float],
    T0: float, throttle0: float, wind_b: Sequence[float] = (0.0, 0.0, 0.0), p_gust: float = 0.0,
) -> _Eval:
    """State derivative and auxiliary outputs at state ``x`` (see the module docstring).

    Parameters
    ----------
    af : Airframe
    a : mapping
        Nondimensional derivatives (all names of :data:`fdtool.sim.models.SUPPORTED_DERIVATIVES`).
    x : numpy.ndarray
        The 12 states.
    ctrl : mapping
        ``de_left de_right da dr`` (rad) and ``throttle``.
    T0, throttle0 : float
        Trim thrust (N) and trim throttle.
    wind_b : sequence of float
        Wind (mean + gusts) in body axes, m/s.
    p_gust : float
        Gust roll rate, rad/s.
    """
    u, v, w, p, q, r, phi, th, psi = (float(x[i]) for i in range(9))
    h = af.h0 - float(x[11])
    rho = _density(af, h)
    ua, va, wa = u - wind_b[0], v - wind_b[1], w - wind_b[2]
    V = math.sqrt(ua * ua + va * va + wa * wa)
    if not V > 1e-3:
        raise ConfigError("simulation diverged: airspeed dropped to zero (inputs too large for this aircraft?)")
    alpha = math.atan2(wa, ua)
    beta = math.asin(max(-1.0, min(1.0, va / V)))
    T = thrust(af, T0, throttle0, ctrl["throttle"], V)
    g = af.g
    sphi, cphi = math.sin(phi), math.cos(phi)
    sth, cth = math.sin(th), math.cos(th)
    I = af.inertia
    Iinv = af.inertia_inv
    pa = p - p_gust

    X, Y, Z, L, M, N = _aero_body(af, a, V, alpha, beta, pa, q, r, 0.0, ctrl, rho, T)
    # α̇ enters the forces linearly (CL_alphadot, Cm_alphadot): solve
    # α̇ = (u_a ẇ − w_a u̇)/(u_a² + w_a²) exactly (wind held constant over the step).
    qS = 0.5 * rho * V * V * af.S
    kc = af.c / (2.0 * V)
    dX = qS * a["CL_alphadot"] * kc * math.sin(alpha)  # ∂X/∂α̇, N·s
    dZ = -qS * a["CL_alphadot"] * kc * math.cos(alpha)
    dM = qS * af.c * a["Cm_alphadot"] * kc
    udot0 = r * v - q * w + X / af.m - g * sth
    vdot = p * w - r * u + Y / af.m + g * cth * sphi
    wdot0 = q * u - p * v + Z / af.m + g * cth * cphi
    vxz2 = ua * ua + wa * wa
    alphadot = ((ua * wdot0 - wa * udot0) / vxz2) / (1.0 - (ua * dZ - wa * dX) / (af.m * vxz2))
    X, Z, M = X + dX * alphadot, Z + dZ * alphadot, M + dM * alphadot
    udot, wdot = udot0 + dX * alphadot / af.m, wdot0 + dZ * alphadot / af.m
    Ip = I[0, 0] * p - I[0, 2] * r
    Iq = I[1, 1] * q
    Ir = I[2, 2] * r - I[2, 0] * p
    # I ω̇ = M − ω × I ω
    m1 = L - (q * Ir - r * Iq)
    m2 = M - (r * Ip - p * Ir)
    m3 = N - (p * Iq - q * Ip)
    pdot = Iinv[0, 0] * m1 + Iinv[0, 1] * m2 + Iinv[0, 2] * m3
    qdot = Iinv[1, 0] * m1 + Iinv[1, 1] * m2 + Iinv[1, 2] * m3
    rdot = Iinv[2, 0] * m1 + Iinv[2, 1] * m2 + Iinv[2, 2] * m3
    tth = sth / cth
    phidot = p + tth * (q * sphi + r * cphi)
    thdot = q * cphi - r * sphi
    psidot = (q * sphi + r * cphi) / cth
    R = dcm_body_to_ned(phi, th, psi)
    ned = R @ np.array([u, v, w])
    xdot = np.array([udot, vdot, wdot, pdot, qdot, rdot, phidot, thdot, psidot, ned[0], ned[1], ned[2]])
    qbar = 0.5 * rho * V * V
    aux = {
        "V": V, "alpha": alpha, "beta": beta, "alphadot": alphadot, "rho": rho, "h": h, "qbar": qbar,
        "ax": X / af.m, "ay": Y / af.m, "az": Z / af.m, "thrust": T,
        "ua": ua, "va": va, "wa": wa, "vn": float(ned[0]), "ve": float(ned[1]), "vd": float(ned[2]),
    }
    return _Eval(xdot, aux)


@dataclass(frozen=True)
class TrimResult:
    """Steady level (or constant-γ) wings-level flight of the nonlinear model.

    Attributes
    ----------
    condition : FlightCondition
        The condition with the trim α₀ and θ₀.
    alpha_rad, theta_rad, de_rad : float
        Trim angle of attack, pitch attitude and elevator (both sides), rad.
    thrust_N, throttle : float
        Trim thrust (N) and throttle setting.
    CL, CD, Cm : float
        Trim coefficients.
    x0 : numpy.ndarray
        The 12 states at trim.
    controls : dict
        Trim controls (``de_left de_right da dr throttle``).
    residual : float
        Largest |ẋ| of u, v, w (m/s²) and p, q, r (rad/s²) at the trim: ≈ 0.
    """

    condition: FlightCondition
    alpha_rad: float
    theta_rad: float
    de_rad: float
    thrust_N: float
    throttle: float
    CL: float
    CD: float
    Cm: float
    x0: np.ndarray
    controls: Mapping[str, float]
    residual: float
    dT_dV: float = 0.0
    dT_dthrottle: float = 0.0

    def as_trim_point(self) -> TrimPoint:
        """The :class:`~fdtool.sim.models.TrimPoint` for the dimensional derivatives."""
        return TrimPoint(self.condition, self.CL, self.CD, self.thrust_N, dict(self.controls),
                         self.dT_dV, self.dT_dthrottle)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (angles in rad and deg)."""
        return {
            "alpha_rad": self.alpha_rad, "alpha_deg": math.degrees(self.alpha_rad),
            "theta_rad": self.theta_rad, "de_rad": self.de_rad, "de_deg": math.degrees(self.de_rad),
            "thrust_N": self.thrust_N, "throttle": self.throttle, "CL": self.CL, "CD": self.CD,
            "Cm": self.Cm, "residual": self.residual,
        }


def trim(ac: AircraftConfig, aero: Mapping[str, float] | None = None, gamma_rad: float | None = None) -> TrimResult:
    """Trim the nonlinear model: find α, δe and thrust for steady flight at the config's V and altitude.

    Solves u̇ = ẇ = q̇ = 0 with θ = α + γ, wings level, no sideslip, by
    ``scipy.optimize.least_squares`` from the config's α.

    Parameters
    ----------
    ac : AircraftConfig
        Aircraft with a longitudinal [aero] model and a [flight_condition].
    aero : mapping, optional
        Derivatives (default: :func:`~fdtool.sim.models.aero_derivatives`).
    gamma_rad : float, optional
        Flight-path angle, rad (default: the config's ``gamma_deg`` or 0).

    Raises
    ------
    ConfigError
        When the model has no longitudinal aerodynamics or no trim exists.
    """
    from scipy.optimize import least_squares

    where = ac.path or ac.name
    if not has_longitudinal_aero(ac):
        raise ConfigError(f"{where}: no longitudinal aerodynamics (aero.CL_alpha, aero.Cm_alpha): "
                          "the nonlinear model cannot be trimmed; use fidelity 'linear'")
    a = dict(aero_derivatives(ac) if aero is None else aero)
    cond = flight_condition(ac)
    af = airframe(ac)
    gam = cond.gamma_rad if gamma_rad is None else float(gamma_rad)
    throttle0 = float(sim_table(ac).get("throttle_trim", 0.5))
    V = cond.V_mps

    def state(alpha: float) -> np.ndarray:
        x = np.zeros(12)
        x[0], x[2] = V * math.cos(alpha), V * math.sin(alpha)
        x[7] = alpha + gam
        return x

    def ctrl_of(de: float) -> dict[str, float]:
        return {"de_left": de, "de_right": de, "da": 0.0, "dr": 0.0, "throttle": throttle0}

    def resid(z: np.ndarray) -> np.ndarray:
        alpha, de, T = z
        ev = evaluate(af, a, state(alpha), ctrl_of(de), T, throttle0)
        # scale: accelerations in g, pitch acceleration in rad/s²
        return np.array([ev.xdot[0] / af.g, ev.xdot[2] / af.g, ev.xdot[4]])

    qS = cond.qbar_Pa * af.S
    z0 = np.array([cond.alpha_rad, 0.0, qS * max(a["CD_0"], 0.01)])
    sol = least_squares(resid, z0, x_scale=np.array([0.05, 0.05, max(qS * 0.03, 1.0)]), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    alpha, de, T = (float(v) for v in sol.x)
    x0 = state(alpha)
    ctrl = ctrl_of(de)
    ev = evaluate(af, a, x0, ctrl, T, throttle0)
    res = float(np.max(np.abs(ev.xdot[:6])))
    if res > 1e-6 or abs(alpha) > math.radians(25):
        raise ConfigError(f"{where}: cannot trim the nonlinear model at V = {V:g} m/s "
                          f"(residual {res:.2e}, alpha {math.degrees(alpha):.1f} deg)")
    CL = (a["CL_0"] + a["CL_alpha"] * alpha + (a["CL_de_left"] + a["CL_de_right"]) * de)
    CD = (a["CD_0"] + a["CD_alpha"] * alpha + (a["CD_de_left"] + a["CD_de_right"]) * de)
    Cm = (a["Cm_0"] + a["Cm_alpha"] * alpha + (a["Cm_de_left"] + a["Cm_de_right"]) * de)
    c2 = FlightCondition(cond.V_mps, cond.altitude_m, cond.rho_kgm3, alpha, alpha + gam, gam, cond.mach, cond.g)
    for ch, val in (("de", de), ("throttle", throttle0)):
        lim = af.limits.get(ch)
        if lim and not lim[0] <= val <= lim[1]:
            raise ConfigError(f"{where}: trim {ch} = {val:.4g} is outside sim.{ch}_limits")
    return TrimResult(c2, alpha, alpha + gam, de, T, throttle0, CL, CD, Cm, x0, ctrl, res, af.dT_dV, af.dT_dthrottle)


@dataclass(frozen=True)
class AeroSchedule:
    """Aerodynamic derivatives that change at given times (failures).

    Attributes
    ----------
    times : tuple of float
        Start time of each set, s (first is -inf).
    sets : tuple of mapping
        Derivative set in force from the matching time on.
    """

    times: tuple[float, ...]
    sets: tuple[Mapping[str, float], ...]

    def at(self, t: float) -> Mapping[str, float]:
        """The derivatives in force at time ``t`` (s)."""
        i = int(np.searchsorted(np.asarray(self.times), t, side="right")) - 1
        return self.sets[max(i, 0)]


def simulate_nonlinear(
    ac: AircraftConfig,
    t_out: np.ndarray,
    controls: Mapping[str, np.ndarray],
    t_ctrl: np.ndarray,
    trim_result: TrimResult | None = None,
    aero: AeroSchedule | Mapping[str, float] | None = None,
    wind_b: Mapping[str, np.ndarray] | None = None,
    mass_changes: Sequence[tuple[float, AircraftConfig]] = (),
    closed_loop: Any = None,
) -> dict[str, np.ndarray]:
    """Integrate the 6-DOF model from trim and return the canonical channels on ``t_out``.

    Parameters
    ----------
    ac : AircraftConfig
        Aircraft.
    t_out : numpy.ndarray
        Output times, s, uniform, starting at 0; the internal step divides the
        output step (``t_ctrl``).
    controls : mapping of str to numpy.ndarray
        Absolute control histories on ``t_ctrl`` (``de_left de_right da dr`` rad,
        ``throttle``), held over each internal step.
    t_ctrl : numpy.ndarray
        The internal time grid, s (uniform, step ``dt``; ``t_out`` ⊂ ``t_ctrl``).
    trim_result : TrimResult, optional
        Initial trim (default :func:`trim`).
    aero : AeroSchedule or mapping, optional
        Derivatives (default: the trim's).
    wind_b : mapping, optional
        ``u_g v_g w_g`` (m/s, body axes) and ``p_g`` (rad/s) on ``t_ctrl``.
    mass_changes : sequence of (float, AircraftConfig)
        From each time on (s), the mass and inertia of that config (a payload drop).
    closed_loop : fdtool.sim.autopilot.ClosedLoop, optional
        Autopilot and actuators: each internal step's controls come from its
        :meth:`~fdtool.sim.autopilot.ClosedLoop.step` with the state at the start of the
        step (held over the step) instead of ``controls``.

    Returns
    -------
    dict of str to numpy.ndarray
        Canonical channels (SI) on ``t_out``: p q r pdot qdot rdot ax ay az phi theta psi
        V alpha beta u v w vn ve vd pos_n pos_e pos_d h rho qbar mach thrust
        (and wind_n wind_e wind_d when ``wind_b`` is given).
    """
    tr = trim_result or trim(ac)
    if aero is None:
        aero = aero_derivatives(ac)
    sched = aero if isinstance(aero, AeroSchedule) else AeroSchedule((-math.inf,), (dict(aero),))
    af = airframe(ac)
    frames = [(-math.inf, af)] + [(float(t), airframe(c)) for t, c in sorted(mass_changes, key=lambda x: x[0])]
    n = t_ctrl.size
    dt = float(t_ctrl[1] - t_ctrl[0])
    step = int(round((t_out[1] - t_out[0]) / dt)) if t_out.size > 1 else 1
    if step < 1 or abs(step * dt - (t_out[1] - t_out[0] if t_out.size > 1 else dt)) > 1e-9:
        raise ConfigError("internal step must divide the output step")
    x = tr.x0.copy()
    names = ("p", "q", "r", "pdot", "qdot", "rdot", "ax", "ay", "az", "phi", "theta", "psi", "V", "alpha",
             "beta", "u", "v", "w", "vn", "ve", "vd", "pos_n", "pos_e", "pos_d", "h", "rho", "qbar", "mach",
             "thrust")
    has_wind = wind_b is not None
    if has_wind:
        names = names + ("wind_n", "wind_e", "wind_d")
    out = {k: np.empty(t_out.size) for k in names}
    ctrl_arr = {k: np.asarray(controls[k], dtype=float) for k in CONTROLS}
    zero = np.zeros(n)
    wind = {k: np.asarray((wind_b or {}).get(k, zero), dtype=float) for k in ("u_g", "v_g", "w_g", "p_g")}
    T0, th0 = tr.thrust_N, tr.throttle
    j = 0
    for i in range(n):
        if closed_loop is not None:
            c = dict(zip(closed_loop.channels, closed_loop.step(i, _deviations(x, tr)).tolist()))
        else:
            c = {k: float(ctrl_arr[k][i]) for k in CONTROLS}
        wb = (float(wind["u_g"][i]), float(wind["v_g"][i]), float(wind["w_g"][i]))
        pg = float(wind["p_g"][i])
        a = sched.at(float(t_ctrl[i]))
        while len(frames) > 1 and t_ctrl[i] >= frames[1][0]:
            frames.pop(0)
        af = frames[0][1]
        ev = evaluate(af, a, x, c, T0, th0, wb, pg)
        if i % step == 0 and j < t_out.size:
            _record(out, j, x, ev, af, wb)
            j += 1
        if i == n - 1:
            break
        k1 = ev.xdot
        k2 = evaluate(af, a, x + 0.5 * dt * k1, c, T0, th0, wb, pg).xdot
        k3 = evaluate(af, a, x + 0.5 * dt * k2, c, T0, th0, wb, pg).xdot
        k4 = evaluate(af, a, x + dt * k3, c, T0, th0, wb, pg).xdot
        x = x + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        if not np.all(np.isfinite(x)):
            raise ConfigError(f"{ac.path or ac.name}: simulation diverged at t = {t_ctrl[i]:.2f} s")
    if j < t_out.size:
        raise ConfigError("internal grid shorter than the output grid")
    return out


def _deviations(x: np.ndarray, tr: TrimResult) -> np.ndarray:
    """The autopilot's feedback: inertial deviations from trim of the 12 states.

    Δα, ΔV (m/s), q, Δθ, Δh (m), β, p, r, φ, Δψ (rad, rad/s).
    """
    from .autopilot import wrap_angle

    u, v, w = float(x[0]), float(x[1]), float(x[2])
    V = math.sqrt(u * u + v * v + w * w)
    alpha = math.atan2(w, u)
    beta = math.asin(max(-1.0, min(1.0, v / V))) if V > 0 else 0.0
    return np.array([alpha - tr.alpha_rad, V - tr.condition.V_mps, x[4], x[7] - tr.theta_rad, -x[11],
                     beta, x[3], x[5], x[6], wrap_angle(float(x[8] - tr.x0[8]))])


def _record(out: dict[str, np.ndarray], j: int, x: np.ndarray, ev: _Eval, af: Airframe,
            wb: tuple[float, float, float]) -> None:
    aux = ev.aux
    out["p"][j], out["q"][j], out["r"][j] = x[3], x[4], x[5]
    out["pdot"][j], out["qdot"][j], out["rdot"][j] = ev.xdot[3], ev.xdot[4], ev.xdot[5]
    out["ax"][j], out["ay"][j], out["az"][j] = aux["ax"], aux["ay"], aux["az"]
    out["phi"][j], out["theta"][j], out["psi"][j] = x[6], x[7], x[8]
    out["V"][j], out["alpha"][j], out["beta"][j] = aux["V"], aux["alpha"], aux["beta"]
    out["u"][j], out["v"][j], out["w"][j] = aux["ua"], aux["va"], aux["wa"]
    out["vn"][j], out["ve"][j], out["vd"][j] = aux["vn"], aux["ve"], aux["vd"]
    out["pos_n"][j], out["pos_e"][j], out["pos_d"][j] = x[9], x[10], x[11]
    out["h"][j], out["rho"][j], out["qbar"][j] = aux["h"], aux["rho"], aux["qbar"]
    out["mach"][j] = aux["V"] / float(speed_of_sound(aux["h"]))
    out["thrust"][j] = aux["thrust"]
    if "wind_n" in out:
        wn = dcm_body_to_ned(x[6], x[7], x[8]) @ np.asarray(wb)
        out["wind_n"][j], out["wind_e"][j], out["wind_d"][j] = wn
