"""Reference aircraft models: aerodynamic data, flight condition, dimensional derivatives.

The simulator's aircraft are ordinary :class:`~fdtool.aircraft.AircraftConfig`
files in ``configs/`` (``f4.toml``, ``b747.toml``, ``aerosonde.toml``); their
sources:

* **F-4 Phantom**, Mach 0.9 / 35,000 ft: Napolitano, Song & Seanor, "On-line
  parameter estimation for restructurable flight control systems", *Aircraft
  Design* 4 (2001) 19-50 (seed 000), Tables 1-3; the data are Roskam's F-4 case.
* **B-747-200**, cruise (low), 6,096 m / 205 m/s: the lateral-directional
  state-space model of seed 003 (A, B as printed); geometry and mass from
  Roskam, *Airplane Flight Dynamics and Automatic Flight Controls*, Part I (2001),
  App. B, B-747-200 cruise (low) (the same flight condition).
* **Aerosonde UAV**: Beard & McLain, *Small Unmanned Aircraft: Theory and
  Practice*, Princeton 2012, App. E, Table E.2 (``aerosonde`` parameter file of
  the book's software).

This module turns the nondimensional derivatives of a config into the
dimensional state-space coefficients with the formulas of seed 000, Table 4
(Roskam's dimensional derivatives, primed lateral coefficients).  All numbers
are SI (m, s, kg, rad) unless a name says otherwise.

Two conventions are offered because seed 000 mixes two frames for one term:

``"consistent"`` (default, what the simulator's data obey)
    The α̇ and V̇ rows are the wind-axes linearisation of the equations of motion
    (states α, V, q, θ) with X_α = −(q̄S C_Dα + T₀ sin α₀)/m, so that
    X'_α = g cos γ₀ + X_α.  The linear simulation uses these, and they equal the
    numerical Jacobian of :mod:`fdtool.sim.nonlinear` at trim.
``"seed000"``
    Table 4 with Roskam's stability-axes X_α = q̄S(C_L1 − C_Dα)/m, as the paper
    evaluated it (X'_α = 27.24 ft/s² for the F-4).  That value counts gravity
    twice (C_L1 q̄S/m ≈ g already); it reproduces the published Table 5 "true
    values" and is kept for comparison with the paper only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..aircraft import AircraftConfig, load_aircraft
from ..atmosphere import G0, density, speed_of_sound
from ..errors import ConfigError

#: the configs shipped with the repository

#: nondimensional derivatives the simulator's aerodynamic model uses (fdtool names)
LONGITUDINAL_TERMS = {
    "CL": ("0", "alpha", "q", "alphadot", "u", "de", "de_left", "de_right"),
    "CD": ("0", "alpha", "q", "u", "de", "de_left", "de_right"),
    "Cm": ("0", "alpha", "q", "alphadot", "u", "de", "de_left", "de_right"),
}
LATERAL_TERMS = {
    "CY": ("0", "beta", "p", "r", "da", "dr"),
    "Cl": ("0", "beta", "p", "r", "da", "dr", "de_left", "de_right"),
    "Cn": ("0", "beta", "p", "r", "da", "dr", "de_left", "de_right"),
}
SUPPORTED_DERIVATIVES = tuple(
    f"{c}_{r}" for terms in (LONGITUDINAL_TERMS, LATERAL_TERMS) for c, regs in terms.items() for r in regs
)

#: state and input order of the full linear model (see :mod:`fdtool.sim.linear`)
STATES = ("alpha", "V", "q", "theta", "beta", "p", "r", "phi", "psi")
INPUTS = ("de_left", "de_right", "da", "dr", "throttle")
#: lateral controls beyond da and dr that a dimensional lateral model may carry (seed 003's
#: differential stabilizer); :func:`dimensional_derivatives` converts their CY/Cl/Cn when given
EXTRA_LATERAL_CONTROLS = ("dstab",)


def reference_config(name: "str | Path | AircraftConfig") -> AircraftConfig:
    """An aircraft config by path, or one of the reference aircraft by name (``"f4"``, ``"b747"``, ``"aerosonde"``).

    A bare name is looked up in the repository's ``configs/`` (source checkout or
    editable install) and then in ``./configs`` of the working directory (an
    installed fdtool run from a checkout).

    Parameters
    ----------
    name : str, Path or AircraftConfig
        Config stem, or a path to any aircraft config.
    """
    return load_aircraft(name)


def sim_table(ac: AircraftConfig) -> Mapping[str, Any]:
    """The config's ``[sim]`` table (empty mapping when absent)."""
    t = ac.extra.get("sim", {})
    if not isinstance(t, Mapping):
        raise ConfigError(f"{ac.path or ac.name}: [sim] must be a table")
    return t


@dataclass(frozen=True)
class FlightCondition:
    """The nominal (trim) flight condition of a model, SI.

    Attributes
    ----------
    V_mps : float
        True airspeed, m/s.
    altitude_m : float
        Altitude, m.
    rho_kgm3 : float
        Air density at the condition, kg/m³ (the config's value, else ISA).
    alpha_rad, theta_rad : float
        Trim angle of attack and pitch attitude, rad (level flight: equal).
    gamma_rad : float
        Flight-path angle, rad (0: level flight).
    mach : float
        Mach number (ISA speed of sound).
    g : float
        Gravity, m/s².
    """

    V_mps: float
    altitude_m: float
    rho_kgm3: float
    alpha_rad: float
    theta_rad: float
    gamma_rad: float = 0.0
    mach: float = 0.0
    g: float = G0

    @property
    def qbar_Pa(self) -> float:
        """Dynamic pressure ½ρV², Pa."""
        return 0.5 * self.rho_kgm3 * self.V_mps**2

    def to_dict(self) -> dict[str, float]:
        """JSON-ready form (SI, degrees only where the key says so)."""
        return {
            "V_mps": self.V_mps, "altitude_m": self.altitude_m, "rho_kgm3": self.rho_kgm3,
            "qbar_Pa": self.qbar_Pa, "mach": self.mach, "alpha_deg": float(np.degrees(self.alpha_rad)),
            "theta_deg": float(np.degrees(self.theta_rad)), "gamma_deg": float(np.degrees(self.gamma_rad)),
        }


def flight_condition(ac: AircraftConfig) -> FlightCondition:
    """The nominal condition from ``[flight_condition]`` (``V_mps`` and ``altitude_m`` required).

    Raises
    ------
    ConfigError
        When ``V_mps`` or ``altitude_m`` is missing or not positive.
    """
    fc = ac.flight_condition
    where = ac.path or ac.name
    for key in ("V_mps", "altitude_m"):
        if key not in fc:
            raise ConfigError(f"{where}: missing flight_condition.{key} (needed by the simulator)")
    V = float(fc["V_mps"])
    if not V > 0:
        raise ConfigError(f"{where}: flight_condition.V_mps must be positive, got {V}")
    h = float(fc["altitude_m"])
    rho = float(fc.get("rho_kgm3", float(density(h))))
    if not rho > 0:
        raise ConfigError(f"{where}: flight_condition.rho_kgm3 must be positive, got {rho}")
    alpha = np.radians(float(fc.get("alpha_deg", 0.0)))
    gamma = np.radians(float(fc.get("gamma_deg", 0.0)))
    theta = np.radians(float(fc["theta_deg"])) if "theta_deg" in fc else alpha + gamma
    return FlightCondition(V, h, rho, float(alpha), float(theta), float(gamma), float(V / speed_of_sound(h)))


def aero_derivatives(ac: AircraftConfig) -> dict[str, float]:
    """The config's nondimensional derivatives as the simulator uses them.

    Split-surface terms are filled in: when only ``C*_de`` is given, each side
    gets half (``CL_de_left = CL_de_right = CL_de / 2``); a given ``Cl_de_left``
    without ``Cl_de_right`` (or the reverse) is mirrored with the opposite sign,
    since symmetric deflection makes no rolling moment.

    Raises
    ------
    ConfigError
        For an ``[aero]`` key the simulator does not know (so that a typo is not ignored).
    """
    where = ac.path or ac.name
    unknown = sorted(set(ac.aero) - set(SUPPORTED_DERIVATIVES))
    if unknown:
        raise ConfigError(
            f"{where}: aero.{unknown[0]} is not a derivative the simulator uses "
            f"(known: CL/CD/Cm of 0 alpha q alphadot u de; CY/Cl/Cn of 0 beta p r da dr)"
        )
    d = {k: float(ac.aero.get(k, 0.0)) for k in SUPPORTED_DERIVATIVES}
    for c in ("CL", "CD", "Cm"):
        total = d[f"{c}_de"]
        left, right = f"{c}_de_left", f"{c}_de_right"
        if left not in ac.aero and right not in ac.aero:
            d[left] = d[right] = 0.5 * total
        elif left not in ac.aero:
            d[left] = total - d[right]
        elif right not in ac.aero:
            d[right] = total - d[left]
        d[f"{c}_de"] = d[left] + d[right]
    for c in ("Cl", "Cn"):
        left, right = f"{c}_de_left", f"{c}_de_right"
        if left in ac.aero and right not in ac.aero:
            d[right] = -d[left]
        elif right in ac.aero and left not in ac.aero:
            d[left] = -d[right]
    return d


def has_longitudinal_aero(ac: AircraftConfig) -> bool:
    """True when the config carries a longitudinal aerodynamic model (``CL_alpha``, ``Cm_alpha``)."""
    return "CL_alpha" in ac.aero and "Cm_alpha" in ac.aero


@dataclass(frozen=True)
class TrimPoint:
    """What the linearisation needs from the trim: coefficients, thrust, controls.

    Attributes
    ----------
    condition : FlightCondition
        The flight condition (α₀, θ₀ of the trim).
    CL1, CD1 : float
        Trim lift and drag coefficients.
    thrust_N : float
        Trim thrust along body x, N.
    controls : mapping
        Trim deflections (rad) and throttle.
    dT_dV : float
        Thrust change with airspeed at fixed throttle, N/(m/s).
    dT_dthrottle : float
        Thrust per unit throttle, N.
    """

    condition: FlightCondition
    CL1: float
    CD1: float
    thrust_N: float
    controls: Mapping[str, float] = field(default_factory=dict)
    dT_dV: float = 0.0
    dT_dthrottle: float = 0.0


def published_trim(ac: AircraftConfig) -> TrimPoint:
    """The trim point as published in the config (``CL_trim``, ``CD_trim`` in [flight_condition]).

    Used by the ``"seed000"`` convention, which evaluates Table 4 with the
    paper's own steady-state coefficients.
    """
    fc = ac.flight_condition
    cond = flight_condition(ac)
    where = ac.path or ac.name
    for key in ("CL_trim", "CD_trim"):
        if key not in fc:
            raise ConfigError(f"{where}: missing flight_condition.{key} (needed by convention 'seed000')")
    qS = cond.qbar_Pa * ac.wing_area_m2
    return TrimPoint(cond, float(fc["CL_trim"]), float(fc["CD_trim"]), float(fc.get("CTx_trim", fc["CD_trim"])) * qS)


def body_axis_derivatives(aero: Mapping[str, float], alpha0_rad: float, CL1: float, CD1: float) -> dict[str, float]:
    """Body-axis force derivatives CX_*, CZ_* at trim, implied by the lift/drag model.

    CX = −CD cos α + CL sin α and CZ = −CD sin α − CL cos α (aerodynamic force only,
    thrust excluded), differentiated at α₀ with the trim CL1, CD1 (no intercepts: they
    depend on the trim deflections and are per-maneuver biases in a fit).  Equation-error
    fits of the measured CX, CZ should recover these (``CZ_alpha`` includes the
    rotation of lift and drag with α: −CL_α cos α₀ − CD_α sin α₀ + CL1 sin α₀ − CD1 cos α₀).

    Parameters
    ----------
    aero : mapping
        Nondimensional derivatives (fdtool names).
    alpha0_rad : float
        Trim angle of attack, rad.
    CL1, CD1 : float
        Trim lift and drag coefficients.
    """
    ca, sa = math.cos(alpha0_rad), math.sin(alpha0_rad)
    out = {
        "CX_alpha": -aero["CD_alpha"] * ca + CD1 * sa + aero["CL_alpha"] * sa + CL1 * ca,
        "CZ_alpha": -aero["CD_alpha"] * sa - CD1 * ca - aero["CL_alpha"] * ca + CL1 * sa,
    }
    for x in ("q", "alphadot", "u", "de", "de_left", "de_right"):
        cl, cd = aero.get(f"CL_{x}", 0.0), aero.get(f"CD_{x}", 0.0)
        out[f"CX_{x}"] = -cd * ca + cl * sa
        out[f"CZ_{x}"] = -cd * sa - cl * ca
    return {k: float(v) for k, v in out.items()}


def lateral_nondimensional_from_state_space(
    A: np.ndarray, B: np.ndarray, ac: AircraftConfig, inputs: tuple[str, ...] = ("da", "dr")
) -> dict[str, float]:
    """Nondimensional lateral derivatives implied by a dimensional model x = [v, p, r, φ].

    Inverts the formulas of :func:`dimensional_derivatives` (body axes; v in m/s):
    ``A[0,0] = q̄S C_Yβ/(mV)``, rows 2-3 primed L', N' unprimed with Ixz.  Used for
    the B-747, whose source gives only the dimensional A, B (seed 003).

    Parameters
    ----------
    A : (4, 4) array
        State matrix, states v (m/s), p, r (rad/s), φ (rad).
    B : (4, k) array
        Input matrix, columns named by ``inputs`` (rad).
    ac : AircraftConfig
        Geometry, mass, inertia and flight condition.
    inputs : tuple of str
        Canonical names of the first columns of ``B``.
    """
    c = flight_condition(ac)
    V = c.V_mps
    qS = c.qbar_Pa * ac.wing_area_m2
    m, b = ac.mass_kg, ac.span_m
    kb = b / (2 * V)
    Ixx, Izz, Ixz = ac.Ixx_kgm2, ac.Izz_kgm2, ac.Ixz_kgm2
    A1, B1 = Ixz / Ixx, Ixz / Izz
    out: dict[str, float] = {"CY_beta": 0.0}
    # v̇ = Y_v v + (Y_p + W0) p + (Y_r − U0) r + g cos θ0 φ; β = v/V, so Y_v = Y_β/V.
    out["CY_beta"] = A[0, 0] * m * V / qS
    # The printed v̇ row's p and r entries are the kinematic W0 and -U0 (to the
    # printed digits); the aerodynamic CY_p and CY_r are zero (as in Roskam's data).
    out["CY_p"] = 0.0
    out["CY_r"] = 0.0

    def unprime(Lp: float, Np: float) -> tuple[float, float]:
        # L' = (L + A1 N)/(1 − A1 B1), N' = (N + B1 L)/(1 − A1 B1)  →  L = L' − A1 N', N = N' − B1 L'
        return Lp - A1 * Np, Np - B1 * Lp

    for j, (x, k) in enumerate((("beta", V), ("p", 1 / kb), ("r", 1 / kb))):
        # per v (m/s) → per β (rad): × V; per p (rad/s) → per p̂: × 2V/b
        L, N = unprime(A[1, j], A[2, j])
        out[f"Cl_{x}"] = L * k * Ixx / (qS * b)
        out[f"Cn_{x}"] = N * k * Izz / (qS * b)
    for j, name in enumerate(inputs):
        L, N = unprime(B[1, j], B[2, j])
        out[f"CY_{name}"] = B[0, j] * m / qS
        out[f"Cl_{name}"] = L * Ixx / (qS * b)
        out[f"Cn_{name}"] = N * Izz / (qS * b)
    return {k: float(v) for k, v in out.items()}


def state_space_lateral_from_config(ac: AircraftConfig) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]] | None:
    """The dimensional lateral model ``[sim.lateral_state_space]`` of a config, if it has one.

    Returns
    -------
    (A, B, inputs) or None
        A (4×4) on states v (m/s), p, r (rad/s), φ (rad); B (4×k) with column names ``inputs``.
    """
    t = sim_table(ac).get("lateral_state_space")
    if t is None:
        return None
    where = ac.path or ac.name
    try:
        A = np.asarray(t["A"], dtype=float)
        B = np.asarray(t["B"], dtype=float)
        inputs = tuple(str(x) for x in t["inputs"])
    except (KeyError, TypeError, ValueError) as e:
        raise ConfigError(f"{where}: [sim.lateral_state_space] needs A (4×4), B (4×k) and inputs: {e}") from None
    if A.shape != (4, 4) or B.ndim != 2 or B.shape[0] != 4 or B.shape[1] != len(inputs):
        raise ConfigError(f"{where}: [sim.lateral_state_space] A must be 4×4 and B 4×{len(inputs)} (got {A.shape}, {B.shape})")
    states = tuple(t.get("states", ("v", "p", "r", "phi")))
    if states != ("v", "p", "r", "phi"):
        raise ConfigError(f"{where}: [sim.lateral_state_space] states must be [v, p, r, phi], got {list(states)}")
    return A, B, inputs
