"""The linear model the accommodation analysis works on, and how it is built.

``ẋ = A x + B u`` about trim, with states and inputs named in fdtool's vocabulary
and SI units (rad, rad/s, m/s; throttle as a fraction, thrust in N).  The state sets
are the seeds' own:

* lateral-directional ``v p r phi`` (side velocity m/s, body rates rad/s, bank rad),
  seed 003's B-747 model;
* longitudinal ``alpha u q theta`` (rad, m/s, rad/s, rad), seed 000's set.

A model built from nondimensional derivatives (an identified result, or an aircraft
config's ``[aero]``) goes through :func:`fdtool.sim.dimensional.dimensional_derivatives`
(seed 000 Table 4, primed lateral moments) and :func:`fdtool.sim.linear.from_coefficients`
and is then written on ``v = V β`` instead of β.  It keeps the function that rebuilds
A and B from its uncertain parameters (:attr:`LinearModel.build`), so that the
parameters' covariance can be propagated to everything computed from the model.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..vocabulary import QUANTITY_UNITS, unit_of  # noqa: F401 - unit_of re-exported
from ..errors import ConfigError
from .limits import Limits

LATERAL_STATES = ("v", "p", "r", "phi")
LONGITUDINAL_STATES = ("alpha", "u", "q", "theta")
#: inputs a derivative-based model offers, by the axis they act on (de_left/de_right act on both)
LATERAL_INPUTS = ("da", "dr", "dstab")
LONGITUDINAL_INPUTS = ("de", "throttle")
SPLIT_INPUTS = ("de_left", "de_right")
#: inputs that are engines (the thrust-only check): throttle (fraction), thrust and
#: differential thrust (N; ``thrust_diff`` = (left − right)/2, positive gives a nose-right yaw)
THRUST_INPUTS = ("throttle", "thrust", "thrust_diff")

UNITS = QUANTITY_UNITS  # fdtool.vocabulary: the plots use them too




def axis_of_input(name: str) -> str:
    """``"lateral"``, ``"longitudinal"`` or ``"both"`` for an input of a derivative-based model."""
    if name in LATERAL_INPUTS or name == "thrust_diff":
        return "lateral"
    if name in LONGITUDINAL_INPUTS or name == "thrust":
        return "longitudinal"
    if name in SPLIT_INPUTS:
        return "both"
    raise ConfigError(f"input {name!r} is not one a derivative-based model has "
                      f"(known: {', '.join(LATERAL_INPUTS + LONGITUDINAL_INPUTS + SPLIT_INPUTS)})")


@dataclass(frozen=True)
class ParameterSet:
    """The uncertain parameters a model is built from.

    Attributes
    ----------
    names : tuple of str
        Parameter names (``Cl_p``, ``L_beta``, or ``A[1,2]`` for a model file).
    values : numpy.ndarray
        Estimates.
    cov : numpy.ndarray
        Their covariance (block-diagonal across separately fitted models).
    sources : tuple of str
        Where each came from (``"Cl (ee)"``, ``"model file"``).
    fixed : mapping
        Parameters taken as known (from the aircraft config, σ = 0), name → value.
    """

    names: tuple[str, ...] = ()
    values: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cov: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    sources: tuple[str, ...] = ()
    fixed: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.names)
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "values", np.array(self.values, dtype=float).reshape(n))
        object.__setattr__(self, "cov", np.array(self.cov, dtype=float).reshape(n, n))
        object.__setattr__(self, "sources", tuple(self.sources) if self.sources else ("",) * n)
        if len(self.sources) != n:
            raise ValueError("ParameterSet.sources must match names")

    def __len__(self) -> int:
        return len(self.names)

    @property
    def stderr(self) -> np.ndarray:
        """Standard errors, sqrt(diag(cov))."""
        return np.sqrt(np.clip(np.diag(self.cov), 0.0, None))


@dataclass(frozen=True)
class LinearModel:
    """ẋ = A x + B u about trim, SI units.

    Attributes
    ----------
    A, B : numpy.ndarray
        State (n×n) and input (n×m) matrices at the parameters' estimates.
    states, inputs : tuple of str
        Names of the rows / columns (units: :func:`unit_of`).
    source : str
        What the model was built from (for the report).
    parameters : ParameterSet
        The uncertain parameters (empty: the model is taken as exact).
    trim_inputs : mapping
        Absolute trim value of each input (rad; throttle fraction; N), 0 when absent.
    trim_states : mapping
        Absolute trim value of states that have one (α₀, θ₀ rad; ``u``: V₀ m/s).
    V_mps : float or None
        Trim airspeed, m/s (turns ``v`` into β for outputs and figures).
    limits : Limits
        Control and state limits (from the config or the model file).
    notes : tuple of str
        What the builder did that a reader should know (parameters left out...).
    build : callable or None
        ``build(theta) -> (A, B)`` at parameter values ``theta`` (same order as
        ``parameters.names``); None when the model has no parameters.
    """

    A: np.ndarray
    B: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    source: str = ""
    parameters: ParameterSet = field(default_factory=ParameterSet)
    trim_inputs: Mapping[str, float] = field(default_factory=dict)
    trim_states: Mapping[str, float] = field(default_factory=dict)
    V_mps: float | None = None
    limits: Limits = field(default_factory=Limits)
    notes: tuple[str, ...] = ()
    build: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = field(default=None, compare=False,
                                                                                  repr=False)

    def __post_init__(self) -> None:
        A = np.array(self.A, dtype=float)
        B = np.array(self.B, dtype=float)
        n, m = len(self.states), len(self.inputs)
        where = self.source or "model"
        if A.shape != (n, n):
            raise ConfigError(f"{where}: A must be {n}×{n} for states {list(self.states)}, got {A.shape}")
        if B.ndim != 2 or B.shape != (n, m):
            raise ConfigError(f"{where}: B must be {n}×{m} for inputs {list(self.inputs)}, got {B.shape}")
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
            raise ConfigError(f"{where}: A and B must be finite numbers")
        for what, names in (("state", self.states), ("input", self.inputs)):
            if len(set(names)) != len(names):
                raise ConfigError(f"{where}: a {what} name is repeated in {list(names)}")
        A.setflags(write=False)
        B.setflags(write=False)
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "states", tuple(self.states))
        object.__setattr__(self, "inputs", tuple(self.inputs))

    def at(self, theta: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """A and B at parameter values ``theta`` (the estimates when None or without parameters)."""
        if theta is None or self.build is None or not len(self.parameters):
            return self.A, self.B
        return self.build(np.asarray(theta, dtype=float))

    def input_index(self, name: str) -> int:
        """Column of input ``name``; ConfigError naming the inputs the model has."""
        try:
            return self.inputs.index(name)
        except ValueError:
            raise ConfigError(f"{self.source or 'model'}: no input {name!r} (inputs: {', '.join(self.inputs)})") from None

    def output_row(self, name: str) -> np.ndarray:
        """Row c of an output y = c x: a state, ``beta`` (v / V₀) or ``gamma`` (θ − α).

        Raises
        ------
        ConfigError
            For an output the model's states cannot form.
        """
        n = len(self.states)
        c = np.zeros(n)
        if name in self.states:
            c[self.states.index(name)] = 1.0
        elif name == "beta" and "v" in self.states and self.V_mps:
            c[self.states.index("v")] = 1.0 / self.V_mps
        elif name == "gamma" and "theta" in self.states and "alpha" in self.states:
            c[self.states.index("theta")] = 1.0
            c[self.states.index("alpha")] = -1.0
        else:
            raise ConfigError(f"{self.source or 'model'}: output {name!r} cannot be formed from the states "
                              f"{', '.join(self.states)} (use a state, beta with v and V, or gamma with alpha and theta)")
        return c


# -- derivative-based models -------------------------------------------------------------

#: fdtool's 9-state order (fdtool.sim.models.STATES) -> the index of each of our states
_NINE = {"alpha": 0, "u": 1, "q": 2, "theta": 3, "v": 4, "p": 5, "r": 6, "phi": 7}


def states_for(axes: str) -> tuple[str, ...]:
    """State names of ``"lateral"``, ``"longitudinal"`` or ``"both"``."""
    return {"lateral": LATERAL_STATES, "longitudinal": LONGITUDINAL_STATES,
            "both": LONGITUDINAL_STATES + LATERAL_STATES}[axes]


def assemble(d: Mapping[str, float], condition: Any, states: Sequence[str],
             inputs: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """A and B on ``states`` / ``inputs`` from named dimensional coefficients.

    Parameters
    ----------
    d : mapping
        :func:`fdtool.sim.dimensional.dimensional_derivatives` output (β-form lateral
        coefficients: ``Y_beta`` 1/s, ``L_beta`` 1/s²...; ``Y_dstab`` etc. when present).
    condition : FlightCondition
        Trim condition (V₀, θ₀ for the kinematic rows).
    states : sequence of str
        A subset of ``alpha u q theta v p r phi`` (blocks of whole axes).
    inputs : sequence of str
        Inputs (``de`` is both stabilator sides together, ``de_left``/``de_right`` one each).

    Returns
    -------
    (A, B) : numpy.ndarray
        On ``v = V₀ β`` instead of β: rows and columns scaled by V₀.
    """
    from ..sim.linear import from_coefficients

    A9, B9 = from_coefficients(d, condition)
    V = condition.V_mps
    idx = [_NINE[s] for s in states]
    # x_ours = S x_9 with S = V for v = V β, 1 otherwise
    s = np.array([V if st == "v" else 1.0 for st in states])
    A = A9[np.ix_(idx, idx)] * s[:, None] / s[None, :]
    cols = {"de_left": B9[:, 0], "de_right": B9[:, 1], "da": B9[:, 2], "dr": B9[:, 3], "throttle": B9[:, 4]}
    cols["de"] = B9[:, 0] + B9[:, 1]
    B = np.zeros((len(states), len(inputs)))
    for j, name in enumerate(inputs):
        if name in cols:
            col = cols[name][idx]
        else:
            # an extra lateral control (dstab): β̇, ṗ, ṙ rows from Y_, L_, N_
            full = np.zeros(9)
            full[4], full[5], full[6] = d.get(f"Y_{name}", 0.0), d.get(f"L_{name}", 0.0), d.get(f"N_{name}", 0.0)
            col = full[idx]
        B[:, j] = col * s
    return A, B


def derivative_model(ac: Any, states: Sequence[str], inputs: Sequence[str], *,
                     parameters: ParameterSet | None = None, source: str = "",
                     notes: Sequence[str] = (), limits: Limits | None = None) -> LinearModel:
    """The model of aircraft config ``ac`` with some derivatives replaced by (uncertain) parameters.

    Nondimensional parameters (``Cl_p``, ``Cn_dstab``...) replace the config's nominal
    derivatives before the conversion; dimensional ones (``L_beta``, ``M_throttle``: from
    state-space fits) replace the converted coefficients.  Derivatives that are not
    parameters keep the config's nominal values (listed in ``parameters.fixed``).

    Parameters
    ----------
    ac : AircraftConfig
        Geometry, mass, inertia, flight condition and nominal derivatives
        (``[aero]``, or the dimensional ``[sim.lateral_state_space]`` of a lateral-only config).
    states, inputs : sequence of str
        The model's states (:func:`states_for`) and inputs.
    parameters : ParameterSet, optional
        Identified parameters (names as above).
    source : str
        Description for the report.
    notes : sequence of str
        Carried into the model's notes.
    limits : Limits, optional
        Default: the config's (:func:`fdtool.accommodation.limits.limits_from_config`).
    """
    from ..sim.dimensional import dimensional_derivatives
    from .limits import limits_from_config

    nominal, trim_point, trim_u, trim_x = nominal_derivatives(ac, states)
    params = parameters or ParameterSet()
    dim_keys = set(dimensional_derivatives(ac, trim=trim_point, aero=nominal))
    unknown = [n for n in params.names if n not in nominal and n not in dim_keys]
    if unknown:
        raise ConfigError(f"{ac.path or ac.name}: parameter {unknown[0]!r} has no place in the linear model")
    names = params.names

    def build(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        aero = dict(nominal)
        dim: dict[str, float] = {}
        for n, v in zip(names, theta):
            (aero if n in nominal else dim)[n] = float(v)
        d = dimensional_derivatives(ac, trim=trim_point, aero=aero)
        d.update(dim)
        return assemble(d, trim_point.condition, states, inputs)

    A, B = build(params.values)
    prefixes = (("CY", "Cl", "Cn") if any(s in LATERAL_STATES for s in states) else ()) + \
        (("CL", "CD", "Cm") if any(s in LONGITUDINAL_STATES for s in states) else ())
    used = {n for n in nominal if n.split("_", 1)[1] in _REGRESSORS_USED and n.split("_", 1)[0] in prefixes}
    fixed = {n: nominal[n] for n in sorted(used) if n not in names and nominal[n] != 0.0}
    params = ParameterSet(params.names, params.values, params.cov, params.sources, fixed)
    return LinearModel(A, B, tuple(states), tuple(inputs), source, params, trim_u, trim_x,
                       trim_point.condition.V_mps, limits if limits is not None else limits_from_config(ac),
                       tuple(notes), build if len(params) else None)


#: regressors whose derivatives enter the linear model (for the "taken from the config" list)
_REGRESSORS_USED = ("alpha", "beta", "p", "q", "r", "u", "alphadot", "de", "de_left", "de_right", "da", "dr",
                    "dstab")


def nominal_derivatives(ac: Any, states: Sequence[str]) -> tuple[dict[str, float], Any, dict[str, float],
                                                                 dict[str, float]]:
    """The config's nominal derivatives, the trim point they hold about, trim inputs and states.

    A config with longitudinal aerodynamics is trimmed by the simulator's nonlinear
    model (:func:`fdtool.sim.nonlinear.trim`), as its linear model is; a lateral-only
    config (the B-747) gives its derivatives through its printed dimensional model
    (:func:`fdtool.sim.models.lateral_nondimensional_from_state_space`, the simulator's truth)
    and trims at its ``[flight_condition]`` with zero lateral controls.

    Returns
    -------
    nominal : dict
        Nondimensional derivatives (every key the conversion reads).
    trim_point : TrimPoint
    trim_inputs : dict
        Absolute trim inputs (rad; throttle).
    trim_states : dict
        ``alpha``, ``theta`` (rad) and ``u`` (V₀, m/s).
    """
    from ..sim.models import (SUPPORTED_DERIVATIVES, TrimPoint, aero_derivatives, flight_condition,
                              has_longitudinal_aero, lateral_nondimensional_from_state_space,
                              state_space_lateral_from_config)

    where = ac.path or ac.name
    lat = state_space_lateral_from_config(ac)
    if has_longitudinal_aero(ac):
        from ..sim.nonlinear import trim

        tr = trim(ac)
        nominal = dict(aero_derivatives(ac))
        tp = tr.as_trim_point()
        c = tr.controls
        trim_u = {"de": 0.5 * (c["de_left"] + c["de_right"]), "de_left": c["de_left"], "de_right": c["de_right"],
                  "da": c["da"], "dr": c["dr"], "throttle": c["throttle"]}
        if lat is not None:  # a config may carry both: its extra lateral controls come from the printed model
            A4, B4, names = lat
            extra = lateral_nondimensional_from_state_space(A4, B4, ac, names)
            nominal.update({k: v for k, v in extra.items() if k.split("_", 1)[1] not in ("beta", "p", "r", "da", "dr")})
    elif lat is not None:
        if any(s in LONGITUDINAL_STATES for s in states):
            raise ConfigError(f"{where}: the config has a lateral model only (no [aero] CL_alpha, Cm_alpha): "
                              "no longitudinal states can be built")
        A4, B4, names = lat
        nominal = {k: 0.0 for k in SUPPORTED_DERIVATIVES}
        nominal.update(lateral_nondimensional_from_state_space(A4, B4, ac, names))
        tp = TrimPoint(flight_condition(ac), 0.0, 0.0, 0.0)
        trim_u = {n: 0.0 for n in names}
    else:
        raise ConfigError(f"{where}: no aerodynamic model ([aero] derivatives or [sim.lateral_state_space])")
    cond = tp.condition
    trim_x = {"alpha": cond.alpha_rad, "theta": cond.theta_rad, "u": cond.V_mps}
    return nominal, tp, trim_u, trim_x


def config_model(ac: Any, states: Sequence[str], inputs: Sequence[str]) -> LinearModel:
    """The nominal (exact) model of an aircraft config.

    A lateral model printed in the config (``[sim.lateral_state_space]``, seed 003's
    B-747) is used as printed, as the simulator does; otherwise the model is
    :func:`derivative_model` with the config's derivatives.
    """
    from ..sim.models import has_longitudinal_aero, state_space_lateral_from_config
    from .limits import limits_from_config

    where = ac.path or ac.name
    lat = state_space_lateral_from_config(ac)
    if lat is not None and not has_longitudinal_aero(ac):
        A4, B4, names = lat
        if tuple(states) != LATERAL_STATES:
            raise ConfigError(f"{where}: the config has a lateral model only; it cannot give states {list(states)}")
        missing = [u for u in inputs if u not in names]
        if missing:
            raise ConfigError(f"{where}: the printed lateral model has no input {missing[0]!r} "
                              f"(inputs: {', '.join(names)})")
        cols = [names.index(u) for u in inputs]
        from ..sim.models import flight_condition

        cond = flight_condition(ac)
        return LinearModel(A4, B4[:, cols], LATERAL_STATES, tuple(inputs),
                           f"aircraft config {where} ([sim.lateral_state_space], as printed)",
                           trim_inputs={u: 0.0 for u in inputs},
                           trim_states={"alpha": cond.alpha_rad, "theta": cond.theta_rad, "u": cond.V_mps},
                           V_mps=cond.V_mps, limits=limits_from_config(ac))
    return derivative_model(ac, states, inputs, source=f"aircraft config {where} ([aero], nominal)")


def inputs_available(ac: Any) -> tuple[str, ...]:
    """Inputs a derivative-based model of ``ac`` can have."""
    from ..sim.models import has_longitudinal_aero, state_space_lateral_from_config

    lat = state_space_lateral_from_config(ac)
    out: list[str] = []
    if has_longitudinal_aero(ac):
        out += list(LONGITUDINAL_INPUTS + SPLIT_INPUTS) + ["da", "dr"]
    if lat is not None:
        out += [n for n in lat[2] if n not in out]
    return tuple(out)

