"""The identified model as a simulator: the aircraft config with its aerodynamics replaced by the estimates.

The plan predicts a candidate input's information from the *identified* model,
not from the config's a-priori (or, for a simulated flight, true) derivatives:

* a config with longitudinal aerodynamics (``[aero]``, the F-4) gets every
  determined ``CY_* Cl_* Cn_* Cm_*`` estimate in its ``[aero]``; the body-axis
  force models ``CZ``, ``CX`` become ``CL``, ``CD`` derivatives by the rotation at
  the config's trim (the inverse of :func:`fdtool.sim.models.body_axis_derivatives`);
  a model fitted without an α̇ regressor sets ``C*_alphadot = 0`` (its ``C*_q`` holds
  both);
* a lateral-only config (the B-747's printed ``[sim.lateral_state_space]``) gets
  that model rebuilt from the estimates (:func:`fdtool.accommodation.model.derivative_model`).

Derivatives no flight determined keep the config's values (listed in the plan).
The linear model is then the simulator's own (:func:`fdtool.sim.linear.build_state_space`),
so the design, the predicted regressors and the rehearsal of
:mod:`fdtool.planning.rehearsal` all see the same aircraft.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from .current import CurrentModel, FittedModel

#: controls a plan can move (perturbations about trim, rad)
DESIGN_INPUTS = ("de", "da", "dr", "dstab")
#: axis of each design input
INPUT_AXIS = {"de": "longitudinal", "da": "lateral", "dr": "lateral", "dstab": "lateral"}
#: states of fdtool's linear model (fdtool.sim.models.STATES)
_STATE_INDEX = {"alpha": 0, "V": 1, "q": 2, "theta": 3, "beta": 4, "p": 5, "r": 6, "phi": 7, "psi": 8}
#: axis of each coefficient
OUTPUT_AXIS = {"CX": "longitudinal", "CZ": "longitudinal", "CL": "longitudinal", "CD": "longitudinal",
               "Cm": "longitudinal", "CY": "lateral", "Cl": "lateral", "Cn": "lateral"}


def lift_drag_from_body(cx: Mapping[str, float], cz: Mapping[str, float], alpha0_rad: float, CL1: float,
                        CD1: float) -> dict[str, float]:
    """``CL_*``, ``CD_*`` derivatives from body-axis ``CX_*``, ``CZ_*`` ones at trim.

    The inverse of :func:`fdtool.sim.models.body_axis_derivatives`: with
    CX = −CD cos α + CL sin α and CZ = −CD sin α − CL cos α, a derivative with
    respect to a regressor other than α rotates as ``CL_x = CX_x sin α₀ − CZ_x cos α₀``,
    ``CD_x = −CX_x cos α₀ − CZ_x sin α₀``; the α derivatives also carry the rotation
    of the trim force: ``CL_α = sin α₀ (CX_α − CD1 sin α₀ − CL1 cos α₀) − cos α₀ (CZ_α + CD1 cos α₀ − CL1 sin α₀)``
    and the same form for ``CD_α``.

    Parameters
    ----------
    cx, cz : mapping
        Regressor → derivative of CX and CZ (per rad; rates nondimensional).  Only
        regressors present in both are converted.
    alpha0_rad : float
        Trim angle of attack, rad.
    CL1, CD1 : float
        Trim lift and drag coefficients.

    Returns
    -------
    dict
        ``CL_<x>`` and ``CD_<x>`` for every common regressor x.
    """
    sa, ca = math.sin(alpha0_rad), math.cos(alpha0_rad)
    out: dict[str, float] = {}
    for x in sorted(set(cx) & set(cz)):
        r1, r2 = float(cx[x]), float(cz[x])
        if x == "alpha":
            r1 -= CD1 * sa + CL1 * ca
            r2 += CD1 * ca - CL1 * sa
        # [[sin, −cos], [−cos, −sin]] is its own inverse
        out[f"CL_{x}"] = sa * r1 - ca * r2
        out[f"CD_{x}"] = -ca * r1 - sa * r2
    return out


@dataclass(frozen=True)
class DesignModel:
    """The identified linear model the plan designs with.

    Attributes
    ----------
    A : numpy.ndarray, shape (9, 9)
        State matrix on :data:`fdtool.sim.models.STATES` (α, V, q, θ, β, p, r, φ, ψ), 1/s.
    B : numpy.ndarray, shape (9, m)
        Input matrix for :attr:`inputs` (rad).
    inputs : tuple of str
        The design inputs the model has (``de`` moves both stabilator sides).
    V_mps : float
        Trim airspeed, m/s.
    span_m, chord_m : float
        b and c̄, m.
    trim_inputs : mapping
        Absolute trim deflection of each input, rad.
    aircraft : AircraftConfig
        The config with the identified aerodynamics (what :func:`fdtool.sim.simulate_flight` flies).
    identified : tuple of str
        Derivatives taken from the identify results.
    from_config : tuple of str
        Derivatives of the axes planned for that kept the config's values.
    longitudinal : bool
        The model has longitudinal dynamics.
    """

    A: np.ndarray
    B: np.ndarray
    inputs: tuple[str, ...]
    V_mps: float
    span_m: float
    chord_m: float
    trim_inputs: Mapping[str, float]
    aircraft: Any
    identified: tuple[str, ...] = ()
    from_config: tuple[str, ...] = ()
    longitudinal: bool = True

    def input_columns(self, inputs: Sequence[str]) -> np.ndarray:
        """B restricted to ``inputs`` (in that order)."""
        missing = [u for u in inputs if u not in self.inputs]
        if missing:
            raise ConfigError(f"the identified model has no input {missing[0]!r} (inputs: {', '.join(self.inputs)})")
        return self.B[:, [self.inputs.index(u) for u in inputs]]

    def regressor_rows(self, regressors: Sequence[str], inputs: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        """``C``, ``D`` with regressors ``y = C x + D u`` of a coefficient model.

        Angles and controls in rad, rates nondimensional (p̂ = p b/2V₀, q̂ = q c̄/2V₀,
        r̂ = r b/2V₀), ``u`` as V/V₀ (its constant part is the bias), ``alphadot``
        as α̇ c̄/2V₀; one stabilator side (``de_left``, ``de_right``) moves with ``de``.
        A regressor the design inputs cannot move (``df``, ``throttle``...) is a zero row.

        Parameters
        ----------
        regressors : sequence of str
            The model's regressors.
        inputs : sequence of str
            The design inputs (columns of D).
        """
        C = np.zeros((len(regressors), 9))
        D = np.zeros((len(regressors), len(inputs)))
        kb, kc = self.span_m / (2.0 * self.V_mps), self.chord_m / (2.0 * self.V_mps)
        Bi = self.input_columns(inputs)
        for i, r in enumerate(regressors):
            if r in ("alpha", "beta", "theta", "phi"):
                C[i, _STATE_INDEX[r]] = 1.0
            elif r in ("p", "r"):
                C[i, _STATE_INDEX[r]] = kb
            elif r == "q":
                C[i, _STATE_INDEX["q"]] = kc
            elif r == "u":
                C[i, _STATE_INDEX["V"]] = 1.0 / self.V_mps
            elif r == "alphadot":
                C[i] = self.A[0] * kc
                D[i] = Bi[0] * kc
            elif r in inputs:
                D[i, list(inputs).index(r)] = 1.0
            elif r in ("de_left", "de_right") and "de" in inputs:
                D[i, list(inputs).index("de")] = 1.0
        return C, D

    def modes(self, axis: str) -> np.ndarray:
        """Eigenvalues (1/s) of the ``"longitudinal"`` (α V q θ) or ``"lateral"`` (β p r φ) block."""
        sl = slice(0, 4) if axis == "longitudinal" else slice(4, 8)
        return np.linalg.eigvals(self.A[sl, sl])

    def natural_frequencies_hz(self, axis: str) -> list[float]:
        """Natural frequencies of the axis' modes, Hz (oscillatory modes once; real modes by their rate)."""
        out = []
        for lam in self.modes(axis):
            if abs(lam) < 1e-6 or (lam.imag < 0):
                continue
            out.append(abs(lam) / (2 * math.pi))
        return sorted(set(round(f, 6) for f in out))


def _determined(m: FittedModel) -> dict[str, float]:
    se = m.stderr
    return {r: float(v) for r, v, s in zip(m.regressors, m.values, se) if math.isfinite(s)}


def identified_aircraft(ac: Any, current: CurrentModel) -> tuple[Any, tuple[str, ...], list[str]]:
    """The aircraft config with its aerodynamic model replaced by the determined estimates.

    Returns
    -------
    (AircraftConfig, identified names, notes)
    """
    from ..sim.models import (SUPPORTED_DERIVATIVES, has_longitudinal_aero, state_space_lateral_from_config)

    notes: list[str] = []
    used: list[str] = []
    lat = state_space_lateral_from_config(ac)
    if has_longitudinal_aero(ac):
        from ..sim.nonlinear import trim

        aero = dict(ac.aero)
        body: dict[str, dict[str, float]] = {}
        for m in current.models.values():
            det = _determined(m)
            if m.output in ("CX", "CZ"):
                body[m.output] = det
                continue
            for r, v in det.items():
                name = f"{m.output}_{r}"
                if name in SUPPORTED_DERIVATIVES:
                    aero[name] = v
                    used.append(name)
            if m.output in ("Cm", "CL") and "alphadot" not in m.regressors and "q" in det:
                # the model's C*_q holds C*_q + C*_alphadot (no α̇ regressor): one term, not two
                aero[f"{m.output}_alphadot"] = 0.0
        if "CX" in body and "CZ" in body and not any(m.output == "CL" for m in current.models.values()):
            tr = trim(ac)
            conv = lift_drag_from_body(body["CX"], body["CZ"], tr.alpha_rad, tr.CL, tr.CD)
            for name, v in conv.items():
                if name in SUPPORTED_DERIVATIVES:
                    aero[name] = v
                    used.append(name)
            if "q" in body["CX"] and "q" in body["CZ"] and "alphadot" not in body["CZ"]:
                aero["CL_alphadot"] = 0.0
        return dataclasses.replace(ac, aero=aero), tuple(used), notes
    if lat is not None:
        from ..accommodation.model import LATERAL_STATES, ParameterSet, derivative_model

        A4, B4, names = lat
        pn, pv = [], []
        for m in current.models.values():
            if m.output not in ("CY", "Cl", "Cn"):
                continue
            for r, v in _determined(m).items():
                if r in ("beta", "p", "r") or r in names:
                    pn.append(f"{m.output}_{r}")
                    pv.append(v)
        if pn:
            lm = derivative_model(ac, LATERAL_STATES, names,
                                  parameters=ParameterSet(tuple(pn), np.array(pv), np.zeros((len(pn), len(pn)))))
            sim = dict(ac.extra.get("sim", {}))
            ss = dict(sim.get("lateral_state_space", {}))
            ss["A"] = np.asarray(lm.A).tolist()
            ss["B"] = np.asarray(lm.B).tolist()
            sim["lateral_state_space"] = ss
            extra = dict(ac.extra)
            extra["sim"] = sim
            ac = dataclasses.replace(ac, extra=extra)
            used = pn
        return ac, tuple(used), notes
    raise ConfigError(f"{ac.path or ac.name}: no aerodynamic model ([aero] CL_alpha/Cm_alpha or "
                      f"[sim.lateral_state_space]) to build the identified model on")


def design_model(ac: Any, current: CurrentModel) -> tuple[DesignModel, list[str]]:
    """The identified linear model of ``ac`` (see the module docstring).

    Returns
    -------
    (DesignModel, notes)
    """
    from ..sim.linear import build_state_space
    from ..sim.models import aero_derivatives, lateral_nondimensional_from_state_space, state_space_lateral_from_config

    ac_id, used, notes = identified_aircraft(ac, current)
    ss = build_state_space(ac_id)
    cols = {name: ss.B[:, j] for j, name in enumerate(ss.inputs)}
    inputs, B = [], []
    if ss.longitudinal and "de_left" in cols:
        inputs.append("de")
        B.append(cols["de_left"] + cols["de_right"])
    for u in ("da", "dr", "dstab"):
        if u in cols and np.any(cols[u] != 0):
            inputs.append(u)
            B.append(cols[u])
    trim_u = dict(ss.trim_controls)
    if "de_left" in trim_u:
        trim_u["de"] = 0.5 * (trim_u["de_left"] + trim_u.get("de_right", trim_u["de_left"]))
    # the planned axes' derivatives that no flight determined (the config's values are flown)
    axes = {OUTPUT_AXIS[m.output] for m in current.models.values()}
    if ss.longitudinal:
        nominal = aero_derivatives(ac)
    else:
        lat = state_space_lateral_from_config(ac)
        nominal = lateral_nondimensional_from_state_space(lat[0], lat[1], ac, lat[2]) if lat else {}
    prefixes = [p for p, a in OUTPUT_AXIS.items() if a in axes and p not in ("CX", "CZ")]
    kept = sorted(n for n, v in nominal.items() if v != 0.0 and n.split("_", 1)[0] in prefixes
                  and not n.endswith("_0") and n not in used and not n.endswith(("_de_left", "_de_right")))
    dm = DesignModel(np.asarray(ss.A, dtype=float), np.column_stack(B) if B else np.zeros((9, 0)), tuple(inputs),
                     float(ss.condition.V_mps), float(ac.span_m), float(ac.chord_m),
                     {u: float(trim_u.get(u, 0.0)) for u in inputs}, ac_id, tuple(used), tuple(kept),
                     bool(ss.longitudinal))
    return dm, notes
