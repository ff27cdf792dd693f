"""Dimensional derivatives and modal characteristics of an identified model.

From the nondimensional derivatives a fit gives (``Cm_alpha``, ``Cl_p``, ...) and the flight
condition they were flown at, the dimensional stability derivatives (per unit mass or
inertia, SI) and the small-perturbation modes:

- short period, from the α̇ and q̇ rows (states α rad, q rad/s)::

      α̇ = Z_α α + (1 + Z_q) q        q̇ = M_α α + M_q q

- Dutch roll, roll subsidence and spiral, from the lateral rows (states β rad, p, r rad/s,
  φ rad; body axes, L′ and N′ with the product of inertia folded in)::

      β̇ = Y_β β + (Y_p + sin α₀) p + (Y_r − cos α₀) r + (g cos θ₀ / V) φ
      ṗ = L′_β β + L′_p p + L′_r r        ṙ = N′_β β + N′_p p + N′_r r        φ̇ = p + tan θ₀ r

Z_x = q̄S C_Zx/(mV), M_x = q̄Sc̄ C_mx/I_yy, Y_x = q̄S C_Yx/(mV), L_x = q̄Sb C_lx/I_xx, N_x = q̄Sb C_nx/I_zz
(rate derivatives times c̄/2V or b/2V: the rates are nondimensional in fdtool's names).  A model
that was not fitted contributes nothing: without a ``CZ`` (or ``CL``) fit Z_α = 0 and the short
period is that of the pitch equation alone; a mode whose rows are missing is not given.
Pure numerics: no I/O, no plotting.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

G0 = 9.80665  # m/s²


@dataclass(frozen=True)
class FlightCondition:
    """The condition a model was identified at.

    Attributes
    ----------
    V_mps : float
        True airspeed, m/s.
    qbar_pa : float
        Dynamic pressure, Pa.
    alpha_rad, theta_rad : float
        Trim angle of attack and pitch attitude, rad.
    """

    V_mps: float
    qbar_pa: float
    alpha_rad: float = 0.0
    theta_rad: float = 0.0


@dataclass(frozen=True)
class Mode:
    """One mode of motion.

    Attributes
    ----------
    name : str
        ``"short period"``, ``"Dutch roll"``, ``"roll"``, ``"spiral"`` (or ``"roll-spiral"`` when the
        two couple into an oscillation).
    eigenvalues : tuple of complex
        1/s.
    frequency_radps : float
        Undamped natural frequency ω_n, rad/s (|λ| of a real root).
    damping : float
        Damping ratio ζ (1 for a real root; > 1 for two real roots of a second-order mode).
    time_constant_s : float
        −1/Re λ of a real root, s (negative: divergent); NaN for an oscillation.
    period_s : float
        2π/ω_d of an oscillation, s; NaN for a real root.
    """

    name: str
    eigenvalues: tuple[complex, ...]
    frequency_radps: float
    damping: float
    time_constant_s: float = float("nan")
    period_s: float = float("nan")

    @property
    def stable(self) -> bool:
        """Every eigenvalue in the left half plane."""
        return all(complex(e).real < 0 for e in self.eigenvalues)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready (eigenvalues as [re, im] pairs)."""
        return {"name": self.name, "eigenvalues": [[float(complex(e).real), float(complex(e).imag)]
                                                   for e in self.eigenvalues],
                "frequency_radps": self.frequency_radps, "damping": self.damping,
                "time_constant_s": self.time_constant_s, "period_s": self.period_s, "stable": self.stable}


def dimensional_derivatives(values: Mapping[str, float], condition: FlightCondition, *, wing_area_m2: float,
                            span_m: float, chord_m: float, mass_kg: float, Ixx_kgm2: float, Iyy_kgm2: float,
                            Izz_kgm2: float, Ixz_kgm2: float = 0.0) -> dict[str, float]:
    """Dimensional derivatives (SI) of the nondimensional ``values`` at ``condition``.

    Parameters
    ----------
    values : mapping
        Nondimensional derivatives by fdtool name (``CZ_alpha``, ``Cm_q``, ``Cl_p``, ...); rate
        derivatives per nondimensional rate (q̂ = q c̄/2V, p̂ = p b/2V, r̂ = r b/2V).  Without
        ``CZ_x``, ``−CL_x`` stands for it (drag neglected).
    condition : FlightCondition
    wing_area_m2, span_m, chord_m : float
        S m², b m, c̄ m.
    mass_kg, Ixx_kgm2, Iyy_kgm2, Izz_kgm2, Ixz_kgm2 : float
        Mass, kg, and body-axis inertia, kg·m².

    Returns
    -------
    dict of str to float
        ``Z_<x>`` (α̇ row: 1/s per rad of x; Z_q dimensionless), ``M_<x>`` (q̇ row: 1/s² per rad,
        M_q 1/s), ``Y_<x>`` (β̇ row), ``L_<x>``, ``N_<x>`` (ṗ, ṙ rows, primed: the product of inertia
        folded in), for every x the values have.
    """
    V, qS = float(condition.V_mps), float(condition.qbar_pa) * float(wing_area_m2)
    if not (V > 0 and qS > 0):
        raise ValueError(f"airspeed {V!r} m/s and dynamic pressure {condition.qbar_pa!r} Pa must be positive")
    kc, kb = chord_m / (2 * V), span_m / (2 * V)
    out: dict[str, float] = {}

    def rate_k(reg: str, k: float) -> float:
        return k if reg in ("p", "q", "r") else 1.0

    def coefs(prefix: str) -> dict[str, float]:
        return {n[len(prefix) + 1:]: float(v) for n, v in values.items() if n.startswith(prefix + "_")
                and not n[len(prefix) + 1:].startswith("0") and math.isfinite(float(v))}

    cz = coefs("CZ") or {k: -v for k, v in coefs("CL").items()}
    for reg, v in cz.items():
        out[f"Z_{reg}"] = qS * v * rate_k(reg, kc) / (mass_kg * V)
    for reg, v in coefs("Cm").items():
        out[f"M_{reg}"] = qS * chord_m * v * rate_k(reg, kc) / Iyy_kgm2
    for reg, v in coefs("CY").items():
        out[f"Y_{reg}"] = qS * v * rate_k(reg, kb) / (mass_kg * V)
    L = {reg: qS * span_m * v * rate_k(reg, kb) / Ixx_kgm2 for reg, v in coefs("Cl").items()}
    N = {reg: qS * span_m * v * rate_k(reg, kb) / Izz_kgm2 for reg, v in coefs("Cn").items()}
    # primed derivatives: ṗ and ṙ with the product of inertia solved out
    d = 1.0 - Ixz_kgm2 ** 2 / (Ixx_kgm2 * Izz_kgm2)
    for reg in sorted(set(L) | set(N)):
        l, n = L.get(reg, 0.0), N.get(reg, 0.0)
        if reg in L or Ixz_kgm2:
            out[f"L_{reg}"] = (l + Ixz_kgm2 / Ixx_kgm2 * n) / d
        if reg in N or Ixz_kgm2:
            out[f"N_{reg}"] = (n + Ixz_kgm2 / Izz_kgm2 * l) / d
    return out


def _second_order(name: str, lam: np.ndarray) -> Mode:
    """A mode of two roots (complex pair or two real ones): ω_n = √(λ₁λ₂), ζ = −(λ₁+λ₂)/(2ω_n)."""
    prod = float(np.real(lam[0] * lam[1]))
    s = float(np.real(lam[0] + lam[1]))
    wn = math.sqrt(abs(prod))
    zeta = -s / (2 * wn) if wn > 0 else float("nan")
    wd = float(abs(np.imag(lam[0])))
    return Mode(name, tuple(complex(x) for x in lam), wn, zeta, period_s=2 * math.pi / wd if wd > 0 else float("nan"))


def _first_order(name: str, lam: complex) -> Mode:
    re = float(np.real(lam))
    return Mode(name, (complex(lam),), abs(re), 1.0, time_constant_s=-1.0 / re if re != 0 else float("inf"))


def short_period(dim: Mapping[str, float]) -> Mode | None:
    """The short-period mode of the α̇/q̇ rows (None without ``M_alpha`` and ``M_q``)."""
    if "M_alpha" not in dim or "M_q" not in dim:
        return None
    A = np.array([[dim.get("Z_alpha", 0.0), 1.0 + dim.get("Z_q", 0.0)], [dim["M_alpha"], dim["M_q"]]])
    return _second_order("short period", np.linalg.eigvals(A))


def lateral_modes(dim: Mapping[str, float], condition: FlightCondition) -> list[Mode]:
    """Dutch roll, roll and spiral of the lateral rows ([] without the L and N rows of β, p, r)."""
    need = ("L_beta", "L_p", "L_r", "N_beta", "N_p", "N_r")
    if any(k not in dim for k in need):
        return []
    a0, th0, V = condition.alpha_rad, condition.theta_rad, condition.V_mps
    A = np.array([
        [dim.get("Y_beta", 0.0), dim.get("Y_p", 0.0) + math.sin(a0), dim.get("Y_r", 0.0) - math.cos(a0),
         G0 * math.cos(th0) / V],
        [dim["L_beta"], dim["L_p"], dim["L_r"], 0.0],
        [dim["N_beta"], dim["N_p"], dim["N_r"], 0.0],
        [0.0, 1.0, math.tan(th0), 0.0]])
    lam = np.linalg.eigvals(A)
    cplx = sorted([x for x in lam if abs(x.imag) > 1e-9 * max(1.0, abs(x))], key=lambda x: -abs(x.imag))
    real = sorted([complex(x.real, 0.0) for x in lam if abs(x.imag) <= 1e-9 * max(1.0, abs(x))],
                  key=lambda x: x.real)
    modes: list[Mode] = []
    if len(cplx) >= 2:
        pair = np.array([cplx[0], np.conj(cplx[0])])
        modes.append(_second_order("Dutch roll", pair))
    if len(real) >= 2:
        modes.append(_first_order("roll", real[0]))  # the fastest (most negative) real root
        modes.append(_first_order("spiral", min(real[1:], key=lambda x: abs(x.real))))
    elif len(cplx) >= 4:  # roll and spiral coupled into the lateral oscillation
        modes.append(_second_order("roll-spiral", np.array([cplx[2], np.conj(cplx[2])])))
    return modes


def modal_characteristics(values: Mapping[str, float], condition: FlightCondition, **aircraft: float) -> list[Mode]:
    """Every mode the values allow (:func:`short_period`, :func:`lateral_modes`); ``aircraft`` as in
    :func:`dimensional_derivatives`."""
    dim = dimensional_derivatives(values, condition, **aircraft)
    out = [m for m in (short_period(dim),) if m is not None]
    return out + lateral_modes(dim, condition)


__all__ = ["FlightCondition", "Mode", "dimensional_derivatives", "lateral_modes", "modal_characteristics",
           "short_period"]
