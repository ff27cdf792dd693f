"""Dimensional (state-space) derivatives of a reference aircraft from its nondimensional ones (seed 000).

Apart from :mod:`fdtool.sim.models` because the default trim point is the nonlinear
model's (:func:`fdtool.sim.nonlinear.trim`), which itself builds on the models: this
module sits above both, so that neither imports the other back.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..aircraft import AircraftConfig
from ..errors import ConfigError
from .models import EXTRA_LATERAL_CONTROLS, TrimPoint, aero_derivatives, published_trim
from .nonlinear import trim as _trim


def dimensional_derivatives(
    ac: AircraftConfig,
    trim: TrimPoint | None = None,
    aero: Mapping[str, float] | None = None,
    convention: str = "consistent",
) -> dict[str, float]:
    """State-space coefficients from nondimensional derivatives (seed 000, Table 4).

    Longitudinal states α (rad), V (m/s), q (rad/s), θ (rad); lateral states
    β (rad), p, r (rad/s, body axes), φ (rad); inputs in rad (throttle 0..1).
    Row ``α̇ = Z_alpha α + Z_u u + Z_q q + Z_theta θ + Z_de δe``, likewise X for
    V̇, M for q̇, Y for β̇, L for ṗ, N for ṙ (primed: inertia coupling included).

    Parameters
    ----------
    ac : AircraftConfig
        Aircraft (geometry, mass, inertia, [aero]).
    trim : TrimPoint, optional
        Trim point; default: the nonlinear model's trim (``"consistent"``) or
        the published one (``"seed000"``).
    aero : mapping, optional
        Nondimensional derivatives (default :func:`aero_derivatives` of ``ac``),
        e.g. post-failure values.  Derivatives of the controls in
        :data:`~fdtool.sim.models.EXTRA_LATERAL_CONTROLS` (``Cl_dstab``...) are converted too when present.
    convention : {"consistent", "seed000"}
        See the module docstring.

    Returns
    -------
    dict of str to float
        ``Z_alpha Z_u Z_q Z_theta Z_de Z_de_left Z_de_right Z_throttle X_... M_...
        Y_beta Y_p Y_r Y_phi Y_da Y_dr L_beta L_p L_r L_da L_dr L_de_left L_de_right
        N_...`` in SI (u in m/s, so Z_u in rad/s per m/s, X_alpha in m/s² per rad).
    """
    if convention not in ("consistent", "seed000"):
        raise ConfigError(f"unknown convention {convention!r} (use 'consistent' or 'seed000')")
    a = dict(aero_derivatives(ac) if aero is None else aero)
    if trim is None:
        if convention == "seed000":
            trim = published_trim(ac)
        else:
            trim = _trim(ac).as_trim_point()
    c = trim.condition
    V, g = c.V_mps, c.g
    a0 = c.alpha_rad if convention == "consistent" else 0.0  # seed 000 works in stability axes
    th0 = c.theta_rad if convention == "consistent" else c.gamma_rad
    gam = c.gamma_rad
    qS = c.qbar_Pa * ac.wing_area_m2
    m = ac.mass_kg
    cbar, b = ac.chord_m, ac.span_m
    T0 = trim.thrust_N
    kc = cbar / (2 * V)  # q̂ = q c̄/2V
    kb = b / (2 * V)  # p̂ = p b/2V

    # Dimensional derivatives (Roskam's definitions, per unit mass or inertia).
    Za = -(qS * a["CL_alpha"] + (T0 * np.cos(a0) if convention == "consistent" else qS * trim.CD1)) / m
    Zad = -qS * a["CL_alphadot"] * kc / m
    Zq = -qS * a["CL_q"] * kc / m
    Zu = -(qS * (2 * trim.CL1 + a["CL_u"]) / V + np.sin(a0) * trim.dT_dV) / m
    if convention == "consistent":
        Xa = -(qS * a["CD_alpha"] + T0 * np.sin(a0)) / m
    else:
        Xa = qS * (trim.CL1 - a["CD_alpha"]) / m
    Xu = (-qS * (2 * trim.CD1 + a["CD_u"]) / V + np.cos(a0) * trim.dT_dV) / m
    Xq = -qS * a["CD_q"] * kc / m
    Iyy = ac.Iyy_kgm2
    Ma = qS * cbar * a["Cm_alpha"] / Iyy
    Mad = qS * cbar * a["Cm_alphadot"] * kc / Iyy
    Mq = qS * cbar * a["Cm_q"] * kc / Iyy
    Mu = qS * cbar * a["Cm_u"] / (Iyy * V)  # Roskam's (C_mu + 2 C_m1) with C_m1 = 0 at trim

    den = V - Zad
    out: dict[str, float] = {}
    out["Z_alpha"] = (g * np.sin(gam) + Za) / den
    out["Z_u"] = Zu / den
    out["Z_q"] = (V + Zq) / den
    out["Z_theta"] = -g * np.sin(gam) / den
    out["X_alpha"] = g * np.cos(gam) + Xa
    out["X_u"] = Xu
    out["X_q"] = Xq
    out["X_theta"] = -g * np.cos(gam)
    out["M_alpha"] = Mad * out["Z_alpha"] + Ma
    out["M_u"] = Mad * out["Z_u"] + Mu
    out["M_q"] = Mad * out["Z_q"] + Mq
    out["M_theta"] = Mad * out["Z_theta"]
    for s in ("de", "de_left", "de_right"):
        Zs = -qS * a[f"CL_{s}"] / m
        out[f"Z_{s}"] = Zs / den
        out[f"X_{s}"] = -qS * a[f"CD_{s}"] / m
        out[f"M_{s}"] = Mad * out[f"Z_{s}"] + qS * cbar * a[f"Cm_{s}"] / Iyy
    Zt = -np.sin(a0) * trim.dT_dthrottle / m
    out["Z_throttle"] = Zt / den
    out["X_throttle"] = np.cos(a0) * trim.dT_dthrottle / m
    out["M_throttle"] = Mad * out["Z_throttle"]

    # Lateral: body axes (the seed's φ̇ = p + r tan θ₀); β̇ = v̇ / V.
    out["Y_beta"] = qS * a["CY_beta"] / (m * V)
    out["Y_p"] = qS * a["CY_p"] * kb / (m * V) + np.sin(a0)
    out["Y_r"] = qS * a["CY_r"] * kb / (m * V) - np.cos(a0)
    out["Y_phi"] = g * np.cos(th0) / V
    extra = tuple(s for s in EXTRA_LATERAL_CONTROLS if any(f"{c}_{s}" in a for c in ("CY", "Cl", "Cn")))
    # an extra control's missing coefficient is zero (a lateral model of it may give only Cl and Cn)
    a = {**{f"{c}_{s}": 0.0 for c in ("CY", "Cl", "Cn") for s in extra}, **a}
    for s in ("da", "dr") + extra:
        out[f"Y_{s}"] = qS * a[f"CY_{s}"] / (m * V)
    Ixx, Izz, Ixz = ac.Ixx_kgm2, ac.Izz_kgm2, ac.Ixz_kgm2
    A1, B1 = Ixz / Ixx, Ixz / Izz
    den_l = 1.0 - A1 * B1
    scale = {"beta": 1.0, "p": kb, "r": kb, "da": 1.0, "dr": 1.0, "de_left": 1.0, "de_right": 1.0}
    scale.update({s: 1.0 for s in extra})
    for x, k in scale.items():
        L = qS * b * a[f"Cl_{x}"] * k / Ixx
        N = qS * b * a[f"Cn_{x}"] * k / Izz
        out[f"L_{x}"] = (L + A1 * N) / den_l
        out[f"N_{x}"] = (N + B1 * L) / den_l
    return {k: float(v) for k, v in out.items()}


__all__ = ["dimensional_derivatives"]
