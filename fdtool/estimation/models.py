"""Model specifications: which output is explained by which regressors.

Two forms (docs/interfaces.md, "Derivative names"):

* ``coefficient`` — a nondimensional coefficient (``CZ CX CL CD Cm CY Cl Cn``) as a
  linear function of ``alpha beta p q r de da dr de_left de_right da_left da_right
  df u alphadot``; rates enter nondimensionally (p̂ = pb/2V, q̂ = qc̄/2V, r̂ = rb/2V),
  ``u`` as V/V̄ and ``alphadot`` as α̇c̄/2V.  Parameters are ``<coef>_<regressor>``
  (``Cm_alpha``) and ``<coef>_0`` for the bias.
* ``state_space`` — one row of the linear state equation (seed 000 eqs. 1–2),
  output ``alpha_dot u_dot q_dot theta_dot beta_dot p_dot r_dot phi_dot`` against
  dimensional states and controls (rad, rad/s, m/s).  Parameters are named by
  the row's letter: α̇ → ``Z_``, u̇ → ``X_``, q̇ → ``M_``, β̇ → ``Y_``, ṗ → ``L_``,
  ṙ → ``N_`` (``M_alpha``, ``Z_de``, ``L_p``...).

Models are configured in the aircraft config::

    [models.Cl_split]                 # name
    output = "Cl"
    regressors = ["beta", "p", "r", "da", "dr", "de_left", "de_right"]
    intercept = true                  # default
    bias = "shared"                   # per_segment | shared | none (default: estimation.bias)
    axis = "lateral"                  # default from the output

or inline in ``EstimationSettings.models`` as ``"Cl_split = Cl ~ beta + p + r +
de_left + de_right"`` (``- 0`` removes the intercept).  A bare name selects a
default or configured model.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from ..vocabulary import AXES, AXIS_COEFFICIENTS, AXIS_REGRESSORS
from ..vocabulary import DEFAULT_MODELS as DEFAULT_FITTED

#: how a model's intercept is shared among the segments fitted together
BIAS_MODES = ("per_segment", "shared", "none")
COEFFICIENT_OUTPUTS = ("CX", "CY", "CZ", "CL", "CD", "Cl", "Cm", "Cn")
COEFFICIENT_REGRESSORS = ("alpha", "beta", "p", "q", "r", "de", "da", "dr", "de_left", "de_right",
                          "da_left", "da_right", "df", "dstab", "u", "alphadot")
#: state-space output -> (parameter prefix, axis, unit of the output)
STATE_OUTPUTS: dict[str, tuple[str, str, str]] = {
    "alpha_dot": ("Z", "longitudinal", "rad/s"),
    "u_dot": ("X", "longitudinal", "m/s^2"),
    "q_dot": ("M", "longitudinal", "rad/s^2"),
    "beta_dot": ("Y", "lateral", "rad/s"),
    "p_dot": ("L", "lateral", "rad/s^2"),
    "r_dot": ("N", "lateral", "rad/s^2"),
    # the vertical specific force row of the short-period model, a_z = Z_w w + Z_q q + Z_de de
    "az": ("Z", "longitudinal", "m/s^2"),
}
#: dimensional regressors of the state-space form -> unit
STATE_REGRESSORS: dict[str, str] = {
    "alpha": "rad", "beta": "rad", "u": "m/s", "V": "m/s", "w": "m/s", "q": "rad/s", "p": "rad/s", "r": "rad/s",
    "theta": "rad", "phi": "rad", "de": "rad", "da": "rad", "dr": "rad", "de_left": "rad",
    "de_right": "rad", "da_left": "rad", "da_right": "rad", "df": "rad", "dstab": "rad", "throttle": "1",
}


@dataclass(frozen=True)
class ModelSpec:
    """One linear model: ``output = Σ θ_k regressor_k (+ bias)``.

    Attributes
    ----------
    name : str
        Model name (the result's ``model``).
    output : str
        Coefficient (``Cm``) or state-derivative (``q_dot``) explained.
    regressors : tuple of str
        Regressor names (see the module docstring), without the bias.
    intercept : bool
        Fit a bias (one per segment when several segments are fitted together).
    form : str
        ``coefficient`` or ``state_space``.
    axis : str
        ``longitudinal`` or ``lateral``: which maneuvers the model is fitted on.
    bias : str
        How the intercept is shared among segments: ``per_segment``, ``shared`` or ``none``;
        ``""`` (default) follows ``estimation.bias``.  Ignored without ``intercept``.
    """

    name: str
    output: str
    regressors: tuple[str, ...]
    intercept: bool = True
    form: str = "coefficient"
    axis: str = "longitudinal"
    bias: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "regressors", tuple(self.regressors))
        where = f"model {self.name!r}"
        if self.form not in ("coefficient", "state_space"):
            raise ConfigError(f"{where}: form must be 'coefficient' or 'state_space', got {self.form!r}")
        if self.axis not in ("longitudinal", "lateral"):
            raise ConfigError(f"{where}: axis must be 'longitudinal' or 'lateral', got {self.axis!r}")
        allowed = COEFFICIENT_REGRESSORS if self.form == "coefficient" else tuple(STATE_REGRESSORS)
        bad = [r for r in self.regressors if r not in allowed]
        if bad:
            raise ConfigError(f"{where}: unknown regressor(s) {', '.join(bad)} (known: {', '.join(allowed)})")
        if len(set(self.regressors)) != len(self.regressors):
            raise ConfigError(f"{where}: a regressor is listed twice in {list(self.regressors)}")
        if not self.regressors and not self.intercept:
            raise ConfigError(f"{where}: no regressors and no intercept")
        if self.bias not in BIAS_MODES + ("",):
            raise ConfigError(f"{where}: bias must be one of {', '.join(BIAS_MODES)}, got {self.bias!r}")

    def bias_mode(self, default: str = "per_segment") -> str:
        """The intercept in force: ``none`` without one, else the model's ``bias`` or ``default``."""
        if not self.intercept:
            return "none"
        return self.bias or default

    @property
    def prefix(self) -> str:
        """Parameter-name prefix: the coefficient (``Cm``) or the row letter (``M``)."""
        return self.output if self.form == "coefficient" else STATE_OUTPUTS[self.output][0]

    def parameter(self, regressor: str) -> str:
        """Parameter name of a regressor (``Cm_alpha``; ``"0"`` gives the bias ``Cm_0``)."""
        return f"{self.prefix}_{regressor}"

    def parameter_names(self) -> tuple[str, ...]:
        """Parameters of the regressors (without biases)."""
        return tuple(self.parameter(r) for r in self.regressors)

    @property
    def output_unit(self) -> str:
        """Unit of the output (``1`` for coefficients)."""
        return "1" if self.form == "coefficient" else STATE_OUTPUTS[self.output][2]

    def unit(self, regressor: str) -> str:
        """Unit of the parameter of ``regressor`` (``"0"``: the bias)."""
        if regressor == "0":
            return self.output_unit
        if self.form == "coefficient":
            return "1" if regressor == "u" else "1/rad"
        return _divide(self.output_unit, STATE_REGRESSORS[regressor])

    def with_regressors(self, regressors: Iterable[str]) -> "ModelSpec":
        """A copy with other regressors."""
        return ModelSpec(self.name, self.output, tuple(regressors), self.intercept, self.form, self.axis, self.bias)

    def to_dict(self) -> dict[str, Any]:
        """Plain form (goes to the JSON output)."""
        return {"name": self.name, "output": self.output, "regressors": list(self.regressors),
                "intercept": self.intercept, "form": self.form, "axis": self.axis, "bias": self.bias}


def _divide(num: str, den: str) -> str:
    """Unit of num/den for the handful of units the state-space rows use."""
    table = {
        ("rad/s", "rad"): "1/s", ("rad/s", "rad/s"): "1", ("rad/s", "m/s"): "rad/m", ("rad/s", "1"): "rad/s",
        ("rad/s^2", "rad"): "1/s^2", ("rad/s^2", "rad/s"): "1/s", ("rad/s^2", "m/s"): "rad/(m*s)",
        ("rad/s^2", "1"): "rad/s^2", ("m/s^2", "rad"): "m/s^2", ("m/s^2", "rad/s"): "m/s",
        ("m/s^2", "m/s"): "1/s", ("m/s^2", "1"): "m/s^2",
    }
    return table[(num, den)]


def _axis_of(output: str) -> str:
    if output in STATE_OUTPUTS:
        return STATE_OUTPUTS[output][1]
    return "lateral" if output in AXIS_COEFFICIENTS["lateral"] else "longitudinal"


def _make(name: str, output: str, regressors: Sequence[str], intercept: bool = True,
          axis: str | None = None, where: str = "", bias: str = "") -> ModelSpec:
    if output in COEFFICIENT_OUTPUTS:
        form = "coefficient"
    elif output in STATE_OUTPUTS:
        form = "state_space"
    else:
        raise ConfigError(f"{where or 'model ' + repr(name)}: unknown output {output!r} "
                          f"(known: {', '.join(COEFFICIENT_OUTPUTS + tuple(STATE_OUTPUTS))})")
    return ModelSpec(name, output, tuple(regressors), bool(intercept), form, axis or _axis_of(output), bias)


#: the built-in models by name (the coefficients of each axis on its default regressors, and the
#: state-space rows); :data:`fdtool.vocabulary.DEFAULT_MODELS` says which are fitted when none is named
BUILTIN_MODELS: dict[str, ModelSpec] = {
    **{c: _make(c, c, AXIS_REGRESSORS[ax]) for ax in AXES for c in AXIS_COEFFICIENTS[ax]},
    # state-space rows (seed 000 eqs. 1-2): alpha, u, q states and the controls
    "alpha_dot": _make("alpha_dot", "alpha_dot", ("alpha", "u", "q", "de")),
    "u_dot": _make("u_dot", "u_dot", ("alpha", "u", "q", "theta", "de")),
    "q_dot": _make("q_dot", "q_dot", ("alpha", "u", "q", "de")),
    "beta_dot": _make("beta_dot", "beta_dot", ("beta", "p", "r", "phi", "da", "dr")),
    "p_dot": _make("p_dot", "p_dot", ("beta", "p", "r", "da", "dr")),
    "r_dot": _make("r_dot", "r_dot", ("beta", "p", "r", "da", "dr")),
}
#: the name this table had before :data:`BUILTIN_MODELS` (kept for one release)
DEFAULT_MODELS = BUILTIN_MODELS


def parse_model(text: str, where: str = "estimation.models") -> ModelSpec:
    """Parse an inline model ``"name = output ~ reg + reg [- 0]"`` or ``"output ~ ..."``.

    Parameters
    ----------
    text : str
        The specification; ``- 0`` drops the intercept.
    where : str
        Setting named in error messages.
    """
    if "~" not in text:
        raise ConfigError(f"{where}: {text!r} is not a model formula 'output ~ reg + reg'")
    lhs, rhs = text.split("~", 1)
    name, _, out = lhs.partition("=")
    name, out = name.strip(), out.strip()
    if not out:
        out, name = name, name
    intercept = True
    rhs = rhs.replace("-", "+-")
    regs = []
    for term in (t.strip() for t in rhs.split("+")):
        if not term:
            continue
        if term.replace(" ", "") in ("-0", "-1"):
            intercept = False
        elif term in ("0", "1"):
            intercept = True
        else:
            regs.append(term)
    return _make(name, out, regs, intercept, where=where)


def configured_models(extra: Mapping[str, Any] | None, where: str = "aircraft config") -> dict[str, ModelSpec]:
    """Models in the ``[models]`` table of an aircraft config (``AircraftConfig.extra``)."""
    table = (extra or {}).get("models", {})
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where}: [models] must be a table of [models.<name>] tables")
    out: dict[str, ModelSpec] = {}
    for name, d in table.items():
        w = f"{where}: [models.{name}]"
        if not isinstance(d, Mapping):
            raise ConfigError(f"{w} must be a table with output and regressors")
        unknown = set(d) - {"output", "regressors", "intercept", "axis", "bias"}
        if unknown:
            raise ConfigError(f"{w}: unknown key(s) {', '.join(sorted(unknown))}")
        regs = d.get("regressors", ())
        if isinstance(regs, str) or not all(isinstance(r, str) for r in regs):
            raise ConfigError(f"{w}: regressors must be a list of names, got {regs!r}")
        intercept = d.get("intercept", True)
        if not isinstance(intercept, bool):
            raise ConfigError(f"{w}: intercept must be true or false, got {intercept!r}")
        bias = d.get("bias", "")
        if bias not in BIAS_MODES + ("",):
            raise ConfigError(f"{w}: bias must be one of {', '.join(BIAS_MODES)}, got {bias!r}")
        out[name] = _make(name, str(d.get("output", name)), list(regs), intercept and bias != "none", d.get("axis"),
                          where=w, bias=bias)
    return out


def resolve_models(names: Sequence[str], extra: Mapping[str, Any] | None = None,
                   axes: Iterable[str] = AXES,
                   where: str = "aircraft config") -> list[ModelSpec]:
    """The models to fit.

    Parameters
    ----------
    names : sequence of str
        ``EstimationSettings.models``: names of configured or default models, or inline
        formulas; empty selects all configured models, or the defaults of ``axes``.
    extra : mapping, optional
        ``AircraftConfig.extra`` (its ``[models]`` table).
    axes : iterable of str
        Excited axes, for the default selection.
    """
    conf = configured_models(extra, where)
    if not names:
        if conf:
            return list(conf.values())
        return [BUILTIN_MODELS[n] for ax in axes for n in DEFAULT_FITTED.get(ax, ())]
    out = []
    for n in names:
        if "~" in n:
            out.append(parse_model(n))
        elif n in conf:
            out.append(conf[n])
        elif n in BUILTIN_MODELS:
            out.append(BUILTIN_MODELS[n])
        else:
            raise ConfigError(f"estimation.models: unknown model {n!r} (built in: {', '.join(BUILTIN_MODELS)}"
                              f"{'; configured: ' + ', '.join(conf) if conf else ''})")
    return out


#: coefficient-form regressor -> signal of CoefficientData
_COEF_SIGNAL = {"p": "phat", "q": "qhat", "r": "rhat", "alphadot": "alphadothat"}
#: state-space output -> signal of CoefficientData
_STATE_SIGNAL = {"alpha_dot": "alphadot", "u_dot": "udot", "q_dot": "qdot", "beta_dot": "betadot",
                 "p_dot": "pdot", "r_dot": "rdot", "az": "az"}
#: state-space output -> the logged channel it comes from
_STATE_CHANNEL = {"alpha_dot": "alpha", "u_dot": "V", "q_dot": "q", "beta_dot": "beta", "p_dot": "p",
                  "r_dot": "r", "az": "az"}


def state_row_channels(spec: ModelSpec) -> tuple[str, ...]:
    """Canonical channels a state-space row needs: its output's and its regressors' (``u`` as ``V``)."""
    if spec.form != "state_space":
        raise ConfigError(f"model {spec.name!r} is not a state-space row")
    out = [_STATE_CHANNEL[spec.output]]
    for r in spec.regressors:
        c = "V" if r == "u" else r
        if c not in out:
            out.append(c)
    return tuple(out)
#: a combined control that may be logged as separate surfaces instead
_SPLIT = {"de": ("de_left", "de_right"), "da": ("da_left", "da_right")}


def output_signal(spec: ModelSpec, data: Any) -> np.ndarray:
    """The output of ``spec`` from a :class:`~fdtool.estimation.coefficients.CoefficientData`."""
    if spec.form == "coefficient":
        return np.asarray(data[spec.output])
    key = _STATE_SIGNAL[spec.output]
    if key == "udot" and "udot" not in data:
        key = "Vdot"  # u̇ ≈ V̇ at small α, β when body velocities are not logged
    return np.asarray(data[key])


def regressor_signal(spec: ModelSpec, regressor: str, data: Any) -> np.ndarray:
    """One regressor column of ``spec`` (units as in the module docstring)."""
    if spec.form == "coefficient":
        if regressor == "u":
            V = np.asarray(data["V"])
            return V / V.mean()  # Δu/V0 up to a constant that the bias takes
        return np.asarray(data[_COEF_SIGNAL.get(regressor, regressor)])
    if regressor == "u" and "u" not in data:
        return np.asarray(data["V"])
    return np.asarray(data[regressor])


def available_regressors(spec: ModelSpec, datas: Sequence[Any]) -> tuple[tuple[str, ...], list[str]]:
    """Regressors of ``spec`` that every segment can supply.

    A combined control missing from the data (``de``) is replaced by its two sides
    (``de_left``, ``de_right``) when those are logged; other missing regressors are
    dropped.

    Returns
    -------
    regressors : tuple of str
        The usable regressors.
    notes : list of str
        What was replaced or dropped (for the result's warnings).
    """
    def has(r: str) -> bool:
        try:
            for d in datas:
                regressor_signal(spec, r, d)
            return True
        except Exception:  # a missing signal raises EstimationError (KeyError inside)
            return False

    out: list[str] = []
    notes: list[str] = []
    for r in spec.regressors:
        if has(r):
            out.append(r)
        elif r in _SPLIT and all(has(x) for x in _SPLIT[r]):
            out.extend(x for x in _SPLIT[r] if x not in out and x not in spec.regressors)
            notes.append(f"{r} not logged: {' and '.join(_SPLIT[r])} used as separate regressors")
        else:
            notes.append(f"regressor {r!r} of model {spec.name!r} is not available in the data and was left out")
    return tuple(out), notes
