"""Built-in nonlinear rigid-body models whose aerodynamic coefficients are config expressions.

Three kinds (flat earth, still air, SI units, radians; body axes x forward, y right,
z down):

``longitudinal`` — point mass plus pitch, states V (m/s), α, θ (rad), q (rad/s),
in the stability-axis form of the HFB-320 output-error case (Jategaonkar 2015, test case 4)::

    V̇ = (−q̄ S C_D + F cos(α + σ_T))/m + g sin(α − θ)
    α̇ = (−q̄ S C_L − F sin(α + σ_T))/(m V) + q + g cos(α − θ)/V
    θ̇ = q
    q̇ = (q̄ S c̄ C_m + ℓ_T F)/I_yy

with thrust F (N, the input ``thrust`` when listed, else 0) inclined σ_T (rad) to
the body x axis; ℓ_T F is its pitching moment (ℓ_T in m, positive nose up).
C_L and C_D may be given as body-axis C_X and C_Z instead.

``lateral`` — states β, p, r, φ with the longitudinal variables V, α, θ, q taken
from measured signals (when they are inputs) or constants (trim)::

    β̇ = p sin α − r cos α + (q̄ S C_Y/m + g cos θ sin φ)/(V cos β)
    [I_x −I_xz; −I_xz I_z] [ṗ; ṙ] = [q̄ S b C_l + (I_y − I_z) q r + I_xz p q;
                                      q̄ S b C_n + (I_x − I_y) p q − I_xz q r]
    φ̇ = p + tan θ (q sin φ + r cos φ)

``six_dof`` — states u, v, w (m/s, body axes), p, q, r, φ, θ, ψ; the full rigid-body
equations with the inertia tensor and Euler-angle kinematics; lift and drag act in
the body x–z plane (X = q̄S(C_L sin α − C_D cos α), Z = −q̄S(C_L cos α + C_D sin α)),
or C_X, C_Z are given directly.

The coefficients (``[coefficients]`` of the config) are expressions of parameters,
states, inputs, constants, earlier coefficients and the derived variables
``qbar`` (½ρV², Pa), ``phat qhat rhat`` (p b/2V, q c̄/2V, r b/2V), ``alphadot``
(α̇, rad/s) and, in ``six_dof``, ``V alpha beta``.  A coefficient that uses
``alphadot`` makes the equations implicit in α̇; the coefficients must then be
affine in α̇ (they always are in the usual derivative models), and α̇ is solved
exactly from two evaluations.

Outputs are built-in names (below) or expressions of the same names
(``[output_expressions]``), e.g. an α vane ahead of the CG.

Built-in outputs — longitudinal: ``V alpha theta q Vdot alphadot qdot ax az gamma
qbar CL CD CX CZ Cm``; lateral: ``beta p r phi betadot pdot rdot phidot ay qbar CY Cl
Cn``; six_dof: ``u v w p q r phi theta psi V alpha beta udot vdot wdot pdot qdot rdot
alphadot ax ay az qbar`` and the coefficients.  ``ax ay az`` are the specific forces an
accelerometer at the CG reads (m/s², az ≈ −g in level flight).
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from .expressions import Expression
from .model import DynamicModel, ExpressionSet, Parameter

G0 = 9.80665

#: states of each kind, in order
STATES = {
    "longitudinal": ("V", "alpha", "theta", "q"),
    "lateral": ("beta", "p", "r", "phi"),
    "six_dof": ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi"),
}
#: coefficient sets each kind accepts (one of the alternatives must be complete)
_COEFFS = {
    "longitudinal": (("CL", "CD", "Cm"), ("CX", "CZ", "Cm")),
    "lateral": (("CY", "Cl", "Cn"),),
    "six_dof": (("CL", "CD", "CY", "Cl", "Cm", "Cn"), ("CX", "CZ", "CY", "Cl", "Cm", "Cn")),
}
#: derived variables every coefficient may use
_DERIVED = {
    "longitudinal": ("qbar", "qhat", "alphadot"),
    "lateral": ("qbar", "phat", "rhat", "V", "alpha", "theta", "q"),
    "six_dof": ("qbar", "phat", "qhat", "rhat", "V", "alpha", "beta", "alphadot"),
}
_BUILTIN_OUTPUTS = {
    "longitudinal": ("V", "alpha", "theta", "q", "Vdot", "alphadot", "qdot", "ax", "az", "gamma", "qbar",
                     "CL", "CD", "CX", "CZ", "Cm"),
    "lateral": ("beta", "p", "r", "phi", "betadot", "pdot", "rdot", "phidot", "ay", "qbar", "CY", "Cl", "Cn"),
    "six_dof": ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "V", "alpha", "beta", "udot", "vdot",
                "wdot", "pdot", "qdot", "rdot", "alphadot", "ax", "ay", "az", "qbar",
                "CL", "CD", "CX", "CZ", "CY", "Cl", "Cm", "Cn"),
}
#: constants each kind needs (defaults where a sensible one exists)
_NEEDED = {
    "longitudinal": ("S", "c", "m", "Iyy"),
    "lateral": ("S", "b", "m", "Ixx", "Izz"),
    "six_dof": ("S", "b", "c", "m", "Ixx", "Iyy", "Izz"),
}
_DEFAULTS = {"g": G0, "sigma_T": 0.0, "l_T": 0.0, "Ixz": 0.0}


class RigidBodyModel(DynamicModel):
    """A built-in rigid-body model (see the module docstring).

    Parameters
    ----------
    name : str
    kind : {"longitudinal", "lateral", "six_dof"}
    inputs : sequence of str
        Controls and measured signals (``de``, ``thrust``, ``beta``, ``rho``...).
    outputs : sequence of str
        Built-in outputs or names of ``output_expressions``.
    parameters : sequence of Parameter
    coefficients : mapping of str to str
        The aerodynamic coefficients (and auxiliary variables, evaluated in order).
    constants : mapping of str to float
        At least the geometry and mass of the kind (``S c m Iyy``; ``S b m Ixx Izz``;
        ``S b c m Ixx Iyy Izz``), and ``rho`` (kg/m³) unless it is an input; ``g``
        (9.80665), ``sigma_T`` (rad), ``l_T`` (m) and ``Ixz`` default to 9.80665, 0, 0, 0.
    output_expressions : mapping of str to str, optional
        Outputs defined as expressions of the built-in ones.
    **kw
        The rest of :class:`~fdtool.dynamics.model.DynamicModel`.
    """

    def __init__(self, name: str, kind: str, inputs: Sequence[str], outputs: Sequence[str],
                 parameters: Sequence[Parameter], coefficients: Mapping[str, Any],
                 constants: Mapping[str, float] | None = None,
                 output_expressions: Mapping[str, Any] | None = None, **kw: Any) -> None:
        where = f"model {name!r}"
        if kind not in STATES:
            raise ConfigError(f"{where}: kind = {kind!r}: built-in rigid-body kinds are {', '.join(STATES)}")
        self.kind = kind
        consts = {**_DEFAULTS, **dict(constants or {})}
        super().__init__(name, STATES[kind], inputs, outputs, parameters, constants=consts, **kw)
        missing = [c for c in _NEEDED[kind] if c not in self.constants]
        if "rho" not in self.constants and "rho" not in self.inputs:
            missing.append("rho")
        if kind == "lateral":
            for v in ("V", "alpha", "theta"):
                if v not in self.inputs and v not in self.constants:
                    missing.append(v)
            if ("q" in self.inputs or "q" in self.constants) and "Iyy" not in self.constants:
                missing.append("Iyy")
        if missing:
            raise ConfigError(f"{where}: missing constant(s) {', '.join(missing)} for a {kind} model "
                              f"(give them in [constants] or the aircraft config)")
        alts = _COEFFS[kind]
        coeffs = dict(coefficients)
        chosen = next((a for a in alts if all(c in coeffs for c in a)), None)
        if chosen is None:
            need = " or ".join("/".join(a) for a in alts)
            raise ConfigError(f"{where}: [coefficients] must define {need}")
        self._body_axes = "CX" in chosen
        names = list(coeffs)
        exprs = [Expression(coeffs[n], f"{where} coefficient {n}").bind(self.constants) for n in names]
        known = (set(self.states) | set(self.inputs) | set(self.parameter_names) | set(self.constants)
                 | set(_DERIVED[kind]))
        for n, e in zip(names, exprs):
            bad = sorted(e.symbols - known)
            if bad:
                raise ConfigError(f"{where}: coefficient {n} = {e.text!r} uses unknown name(s) {', '.join(bad)} "
                                  f"(known: parameters, states, inputs, constants, {', '.join(_DERIVED[kind])} "
                                  f"and the coefficients before it)")
            known.add(n)
        self.coefficients = ExpressionSet(tuple(names), tuple(exprs))
        self._implicit = any("alphadot" in e.symbols for e in exprs)
        if self._implicit and kind == "lateral":
            raise ConfigError(f"{where}: alphadot is not available in a lateral model")
        oe = dict(output_expressions or {})
        out_known = known | set(_BUILTIN_OUTPUTS[kind])
        onames = list(oe)
        oexprs = [Expression(oe[n], f"{where} output {n}").bind(self.constants) for n in onames]
        for n, e in zip(onames, oexprs):
            bad = sorted(e.symbols - out_known)
            if bad:
                raise ConfigError(f"{where}: output {n} = {e.text!r} uses unknown name(s) {', '.join(bad)}")
            out_known.add(n)
        self.output_expressions = ExpressionSet(tuple(onames), tuple(oexprs))
        builtin = set(_BUILTIN_OUTPUTS[kind]) | set(names)
        bad_out = [o for o in self.outputs if o not in builtin and o not in oe]
        if bad_out:
            raise ConfigError(f"{where}: unknown output(s) {', '.join(bad_out)} of a {kind} model "
                              f"(built in: {', '.join(_BUILTIN_OUTPUTS[kind])}; or define them in "
                              f"[output_expressions])")
        self._eq: Callable[..., tuple[np.ndarray, dict[str, Any]]] = {
            "longitudinal": self._longitudinal, "lateral": self._lateral, "six_dof": self._six_dof}[kind]

    # -- shared pieces --------------------------------------------------------------

    def _coefficients(self, ns: dict[str, Any]) -> dict[str, Any]:
        return self.coefficients.evaluate(ns)

    def _solve_alphadot(self, ns: dict[str, Any], alphadot_of: Callable[[dict[str, Any]], Any]) -> dict[str, Any]:
        """Coefficients with α̇ solved: α̇ = a₀ + s α̇ from two evaluations (coefficients affine in α̇)."""
        if not self._implicit:
            ns["alphadot"] = 0.0
            c = self._coefficients(ns)
            return c
        ns0 = dict(ns)
        ns0["alphadot"] = 0.0
        a0 = alphadot_of(self._coefficients(ns0))
        ns1 = dict(ns)
        ns1["alphadot"] = 1.0
        a1 = alphadot_of(self._coefficients(ns1))
        ns["alphadot"] = a0 / (1.0 - (a1 - a0))
        return self._coefficients(ns)

    def _lift_drag(self, ns: Mapping[str, Any], ca: Any, sa: Any) -> tuple[Any, Any, Any, Any]:
        """CL, CD, CX, CZ from whichever pair the config gives (``ca``, ``sa``: cos α, sin α)."""
        if self._body_axes:
            CX, CZ = ns["CX"], ns["CZ"]
            return CX * sa - CZ * ca, -CX * ca - CZ * sa, CX, CZ
        CL, CD = ns["CL"], ns["CD"]
        return CL, CD, CL * sa - CD * ca, -CL * ca - CD * sa

    def _evaluate(self, x: np.ndarray, u: np.ndarray, p: np.ndarray,
                  want_y: bool) -> tuple[np.ndarray, np.ndarray | None]:
        ns = self._namespace(x, u, p)
        xd, out = self._eq(ns, want_y)
        if not want_y:
            return xd, None
        ns.update(out)
        self.output_expressions.evaluate(ns)
        k = x.shape[0]
        y = np.empty((k, self.n_outputs))
        for j, o in enumerate(self.outputs):
            y[:, j] = ns[o]
        return xd, y

    # -- the three kinds -------------------------------------------------------------

    def _longitudinal(self, ns: dict[str, Any], want_out: bool = True) -> tuple[np.ndarray, dict[str, Any]]:
        V, alpha, theta, q = ns["V"], ns["alpha"], ns["theta"], ns["q"]
        c = self.constants
        S, cbar, m, Iy, g = c["S"], c["c"], c["m"], c["Iyy"], c["g"]
        sT, lT = c["sigma_T"], c["l_T"]
        F = ns["thrust"] if "thrust" in self.inputs else 0.0
        qbar = 0.5 * ns["rho"] * V * V
        ns["qbar"] = qbar
        ns["qhat"] = q * cbar / (2.0 * V)
        qS = qbar * S
        ca, sa = np.cos(alpha), np.sin(alpha)
        # thrust and gravity terms of α̇ do not depend on the coefficients
        a_rest = q - F * np.sin(alpha + sT) / (m * V) + g * np.cos(alpha - theta) / V
        kL = -qS / (m * V)

        def alphadot_of(cf: Mapping[str, Any]) -> Any:
            return kL * self._lift_drag(cf, ca, sa)[0] + a_rest

        cf = self._solve_alphadot(ns, alphadot_of)
        CL, CD, CX, CZ = self._lift_drag(cf, ca, sa)
        Cm = cf["Cm"]
        xd = np.empty((np.shape(V)[0], 4))
        xd[:, 0] = (-qS * CD + F * np.cos(alpha + sT)) / m + g * np.sin(alpha - theta)
        xd[:, 1] = kL * CL + a_rest
        xd[:, 2] = q
        xd[:, 3] = (qS * cbar * Cm + lT * F) / Iy
        if not want_out:
            return xd, {}
        out = {"Vdot": xd[:, 0], "alphadot": xd[:, 1], "qdot": xd[:, 3], "thetadot": q,
               "ax": (qS * CX + F * np.cos(sT)) / m, "az": (qS * CZ - F * np.sin(sT)) / m,
               "gamma": theta - alpha, "CL": CL, "CD": CD, "CX": CX, "CZ": CZ, "Cm": Cm}
        return xd, out

    def _lateral(self, ns: dict[str, Any], want_out: bool = True) -> tuple[np.ndarray, dict[str, Any]]:
        beta, p, r, phi = ns["beta"], ns["p"], ns["r"], ns["phi"]
        c = self.constants
        S, b, m, g = c["S"], c["b"], c["m"], c["g"]
        Ixx, Izz, Ixz = c["Ixx"], c["Izz"], c["Ixz"]
        V, alpha, theta = ns["V"], ns["alpha"], ns["theta"]
        has_q = "q" in self.inputs or "q" in self.constants
        q = ns["q"] if has_q else 0.0
        ns["q"] = q
        qbar = 0.5 * ns["rho"] * V * V
        ns["qbar"] = qbar
        ns["phat"] = p * b / (2.0 * V)
        ns["rhat"] = r * b / (2.0 * V)
        cf = self._coefficients(ns)
        qS = qbar * S
        Y = qS * cf["CY"]
        L = qS * b * cf["Cl"]
        N = qS * b * cf["Cn"]
        if has_q:
            Iyy = c["Iyy"]
            L = L + (Iyy - Izz) * q * r + Ixz * p * q
            N = N + (Ixx - Iyy) * p * q - Ixz * q * r
        det = Ixx * Izz - Ixz * Ixz
        pdot = (Izz * L + Ixz * N) / det
        rdot = (Ixz * L + Ixx * N) / det
        betadot = p * np.sin(alpha) - r * np.cos(alpha) + (Y / m + g * np.cos(theta) * np.sin(phi)) / (V * np.cos(beta))
        phidot = p + np.tan(theta) * (q * np.sin(phi) + r * np.cos(phi))
        xd = np.empty((np.shape(beta)[0], 4))
        xd[:, 0], xd[:, 1], xd[:, 2], xd[:, 3] = betadot, pdot, rdot, phidot
        out = {"betadot": betadot, "pdot": pdot, "rdot": rdot, "phidot": phidot, "ay": Y / m,
               "CY": cf["CY"], "Cl": cf["Cl"], "Cn": cf["Cn"]}
        return xd, out

    def _six_dof(self, ns: dict[str, Any], want_out: bool = True) -> tuple[np.ndarray, dict[str, Any]]:
        u, v, w, p, q, r = (ns[k] for k in ("u", "v", "w", "p", "q", "r"))
        phi, theta = ns["phi"], ns["theta"]
        c = self.constants
        S, b, cbar, m, g = c["S"], c["b"], c["c"], c["m"], c["g"]
        Ixx, Iyy, Izz, Ixz = c["Ixx"], c["Iyy"], c["Izz"], c["Ixz"]
        sT, lT = c["sigma_T"], c["l_T"]
        F = ns["thrust"] if "thrust" in self.inputs else 0.0
        V = np.sqrt(u * u + v * v + w * w)
        alpha = np.arctan2(w, u)
        beta = np.arcsin(np.clip(v / V, -1.0, 1.0))
        qbar = 0.5 * ns["rho"] * V * V
        ns.update({"V": V, "alpha": alpha, "beta": beta, "qbar": qbar, "phat": p * b / (2.0 * V),
                   "qhat": q * cbar / (2.0 * V), "rhat": r * b / (2.0 * V)})
        qS = qbar * S
        sth, cth, sph, cph = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)

        ca, sa = np.cos(alpha), np.sin(alpha)

        def translational(cf: Mapping[str, Any]) -> tuple[Any, Any, Any, Any, Any, Any, Any, Any]:
            CL, CD, CX, CZ = self._lift_drag(cf, ca, sa)
            X = qS * CX + F * np.cos(sT)
            Y = qS * cf["CY"]
            Z = qS * CZ - F * np.sin(sT)
            udot = r * v - q * w + X / m - g * sth
            vdot = p * w - r * u + Y / m + g * cth * sph
            wdot = q * u - p * v + Z / m + g * cth * cph
            return udot, vdot, wdot, X, Y, Z, CL, CD, CX, CZ

        def alphadot_of(cf: Mapping[str, Any]) -> Any:
            udot, _, wdot = translational(cf)[:3]
            return (u * wdot - w * udot) / (u * u + w * w)

        cf = self._solve_alphadot(ns, alphadot_of)
        udot, vdot, wdot, X, Y, Z, CL, CD, CX, CZ = translational(cf)
        L = qS * b * cf["Cl"]
        M = qS * cbar * cf["Cm"] + lT * F
        N = qS * b * cf["Cn"]
        # I ω̇ = M − ω × (I ω), with the xz product of inertia
        hx = Ixx * p - Ixz * r
        hy = Iyy * q
        hz = Izz * r - Ixz * p
        m1 = L - (q * hz - r * hy)
        m2 = M - (r * hx - p * hz)
        m3 = N - (p * hy - q * hx)
        det = Ixx * Izz - Ixz * Ixz
        pdot = (Izz * m1 + Ixz * m3) / det
        qdot = m2 / Iyy
        rdot = (Ixz * m1 + Ixx * m3) / det
        phidot = p + np.tan(theta) * (q * sph + r * cph)
        thetadot = q * cph - r * sph
        psidot = (q * sph + r * cph) / cth
        xd = np.empty((np.shape(u)[0], 9))
        for i, v_ in enumerate((udot, vdot, wdot, pdot, qdot, rdot, phidot, thetadot, psidot)):
            xd[:, i] = v_
        out = {"udot": udot, "vdot": vdot, "wdot": wdot, "pdot": pdot, "qdot": qdot, "rdot": rdot,
               "alphadot": (u * wdot - w * udot) / (u * u + w * w),
               "ax": X / m, "ay": Y / m, "az": Z / m, "CL": CL, "CD": CD,
               "CX": CX, "CZ": CZ,
               "CY": cf["CY"], "Cl": cf["Cl"], "Cm": cf["Cm"], "Cn": cf["Cn"]}
        return xd, out

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d["coefficients"] = {n: e.text for n, e in zip(self.coefficients.names, self.coefficients.expressions)}
        d["output_expressions"] = {n: e.text for n, e in zip(self.output_expressions.names,
                                                             self.output_expressions.expressions)}
        return d
