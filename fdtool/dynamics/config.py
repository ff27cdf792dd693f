"""Models from TOML: the ``[dynamics.<name>]`` tables of an aircraft config or a model file.

Schema (every key checked; a misspelt one is a :class:`~fdtool.errors.ConfigError`)::

    [dynamics.hfb320]                      # or [model] for the one model of a model file
    kind = "longitudinal"                  # linear | longitudinal | lateral | six_dof | user | transfer_function
    description = "HFB-320, Jategaonkar (2015) test case 4"
    inputs = ["de", "thrust"]
    outputs = ["V", "alpha", "theta", "q", "qdot", "ax", "az"]
    integrator = "rk4"                     # or "ab3"
    interpolation = "linear"               # inputs between samples: linear or hold

    [dynamics.hfb320.constants]            # numbers, or expressions of the constants before them
    m = 7472.0
    S = "4.0280e-3 * m"

    [dynamics.hfb320.coefficients]         # rigid-body kinds: the aerodynamic model
    CD = "CD_0 + CD_u*V/V0 + CD_alpha*alpha"

    [dynamics.hfb320.parameters]           # start values; or tables with more
    CD_0 = 0.0057
    Cm_q = { value = -25.8, recipe_name = "Cmq", bounds = [-60.0, 0.0], unit = "1/rad" }
    ay_0 = { value = 0.0, bias = true }    # a nuisance bias: per maneuver unless the settings say shared

    [dynamics.hfb320.initial_states]       # optional defaults of x(0)
    V = 106.023

    [dynamics.hfb320.output_biases]        # output = parameter added to it
    ay = "ay_0"

A ``[dynamics.<name>.fit]`` table holds estimator settings that belong with the
model (``initial_states = "fixed"``, ``biases = "own"``, ``algorithm``...: the fields of
:class:`fdtool.estimation.output_error.OutputErrorSettings`).

Linear models give ``states`` and the matrices ``A B C D`` (lists of rows of
numbers or expressions; C defaults to the identity, B and D to zeros) and
``state_biases``; user models give ``states`` and ``function = "module:function"``;
transfer functions give ``input``, ``output`` and ``numerator``/``denominator``
(highest power first) or ``numerator_order``/``denominator_order``, and ``delay``.

Constants not given are taken from the aircraft config where it has them:
``S b c m Ixx Iyy Izz Ixz``, ``V0`` (flight_condition.V_mps), ``rho``
(flight_condition.rho_kgm3) and ``g`` = 9.80665 m/s².
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

from .._toml import load_toml
from ..errors import ConfigError
from .linear import LinearModel
from .model import DynamicModel, Parameter, evaluate_constants
from .rigid_body import STATES as RIGID_KINDS
from .rigid_body import RigidBodyModel
from .transfer import TransferFunctionModel, default_transfer_parameters
from .user import UserModel

KINDS = ("linear", *RIGID_KINDS, "user", "transfer_function")

_COMMON = {"kind", "description", "inputs", "outputs", "integrator", "interpolation", "constants", "parameters",
           "initial_states", "output_biases", "output_units", "fit"}
_KEYS = {
    "linear": _COMMON | {"states", "A", "B", "C", "D", "state_biases"},
    "user": _COMMON | {"states", "function"},
    "transfer_function": {"kind", "description", "input", "output", "numerator", "denominator", "delay",
                          "numerator_order", "denominator_order", "constants", "parameters", "input_unit",
                          "output_unit", "fit"},
    **{k: _COMMON | {"coefficients", "output_expressions"} for k in RIGID_KINDS},
}


def aircraft_constants(aircraft: Any) -> dict[str, float]:
    """Geometry, mass, inertia and flight condition of an aircraft config as model constants (SI)."""
    if aircraft is None:
        return {}
    out = {"S": aircraft.wing_area_m2, "b": aircraft.span_m, "c": aircraft.chord_m, "m": aircraft.mass_kg,
           "Ixx": aircraft.Ixx_kgm2, "Iyy": aircraft.Iyy_kgm2, "Izz": aircraft.Izz_kgm2, "Ixz": aircraft.Ixz_kgm2}
    fc = aircraft.flight_condition or {}
    if "V_mps" in fc:
        out["V0"] = float(fc["V_mps"])
    if "rho_kgm3" in fc:
        out["rho"] = float(fc["rho_kgm3"])
    return {k: float(v) for k, v in out.items()}


def _names(v: Any, key: str, where: str) -> tuple[str, ...]:
    if v is None:
        return ()
    if isinstance(v, str) or not all(isinstance(x, str) for x in v):
        raise ConfigError(f"{where}: {key} must be a list of names, got {v!r}")
    return tuple(v)


def _number(v: Any, what: str) -> float:
    if isinstance(v, bool):
        raise ConfigError(f"{what} must be a number, got {v!r}")
    try:
        return float(v)
    except (TypeError, ValueError):
        raise ConfigError(f"{what} must be a number, got {v!r}") from None


def parse_parameters(table: Any, where: str) -> list[Parameter]:
    """``[parameters]``: ``name = value`` or ``name = {value, free, bounds, unit, recipe_name, bias, note}``."""
    if table is None:
        return []
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where}: [parameters] must be a table of name = value")
    out = []
    for name, v in table.items():
        w = f"{where}: parameter {name}"
        if isinstance(v, Mapping):
            unknown = set(v) - {"value", "free", "bounds", "unit", "recipe_name", "bias", "note"}
            if unknown:
                raise ConfigError(f"{w}: unknown key(s) {', '.join(sorted(unknown))}")
            if "value" not in v:
                raise ConfigError(f"{w}: no value")
            lo, hi = -math.inf, math.inf
            if "bounds" in v:
                b = v["bounds"]
                if isinstance(b, str) or len(b) != 2:
                    raise ConfigError(f"{w}: bounds must be [low, high] (use \"-inf\"/\"inf\" strings for none)")
                lo, hi = (_number(x, f"{w}: bounds") for x in b)
            free = v.get("free", True)
            bias = v.get("bias", False)
            if not isinstance(free, bool) or not isinstance(bias, bool):
                raise ConfigError(f"{w}: free and bias must be true or false")
            out.append(Parameter(str(name), _number(v["value"], f"{w}: value"), free, lo, hi, str(v.get("unit", "")),
                                 str(v.get("recipe_name", "")), bias, str(v.get("note", ""))))
        else:
            out.append(Parameter(str(name), _number(v, w)))
    return out


def _table(d: Mapping[str, Any], key: str, where: str) -> dict[str, Any]:
    t = d.get(key, {})
    if not isinstance(t, Mapping):
        raise ConfigError(f"{where}: [{key}] must be a table")
    return dict(t)


def build_model(name: str, d: Mapping[str, Any], where: str = "", aircraft: Any = None,
                base_dir: str | Path | None = None) -> DynamicModel | TransferFunctionModel:
    """A model from its TOML table (see the module docstring); its ``[fit]`` table becomes ``model.fit_options``.

    Parameters
    ----------
    name : str
        Model name.
    d : mapping
        The ``[dynamics.<name>]`` table.
    where : str
        File (and table) named in errors.
    aircraft : AircraftConfig, optional
        Supplies default constants (:func:`aircraft_constants`).
    base_dir : str or Path, optional
        Folder of the config (for ``file.py:function`` references).
    """
    model = _build(name, d, where, aircraft, base_dir)
    fit = d.get("fit", {})
    if not isinstance(fit, Mapping):
        raise ConfigError(f"{where or name}: [fit] must be a table of estimator settings")
    model.fit_options = dict(fit)
    return model


def _build(name: str, d: Mapping[str, Any], where: str, aircraft: Any,
           base_dir: str | Path | None) -> DynamicModel | TransferFunctionModel:
    where = where or f"model {name!r}"
    if not isinstance(d, Mapping):
        raise ConfigError(f"{where}: must be a table")
    kind = d.get("kind")
    if kind not in KINDS:
        raise ConfigError(f"{where}: kind = {kind!r}: use one of {', '.join(KINDS)}")
    unknown = set(d) - _KEYS[kind]
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} for a {kind} model "
                          f"(known: {', '.join(sorted(_KEYS[kind]))})")
    consts = evaluate_constants(_table(d, "constants", where), f"{where} [constants]",
                                base={**aircraft_constants(aircraft)})
    params = parse_parameters(d.get("parameters"), where)
    desc = str(d.get("description", ""))
    if kind == "transfer_function":
        for k in ("input", "output"):
            if not isinstance(d.get(k), str):
                raise ConfigError(f"{where}: a transfer function needs {k} = \"<channel>\"")
        if "numerator" in d or "denominator" in d:
            if "numerator" not in d or "denominator" not in d:
                raise ConfigError(f"{where}: give both numerator and denominator (highest power first)")
            num, den, tau = list(d["numerator"]), list(d["denominator"]), d.get("delay", 0.0)
            if isinstance(tau, bool):
                raise ConfigError(f"{where}: delay must be a parameter name or a number (s) with explicit "
                                  f"numerator/denominator")
        else:
            if "numerator_order" not in d or "denominator_order" not in d:
                raise ConfigError(f"{where}: give numerator/denominator or numerator_order/denominator_order")
            delay = d.get("delay", False)
            if not isinstance(delay, bool):
                raise ConfigError(f"{where}: with orders, delay must be true or false")
            start = {p.name: p.value for p in params}
            defaults, num, den, tau = default_transfer_parameters(int(d["numerator_order"]),
                                                                  int(d["denominator_order"]), delay, start)
            given = {p.name: p for p in params}
            extra = set(given) - {p.name for p in defaults}
            if extra:
                raise ConfigError(f"{where}: parameters {', '.join(sorted(extra))} are not in the "
                                  f"{d['numerator_order']}/{d['denominator_order']} form")
            params = [given.get(p.name, p) for p in defaults]
        return TransferFunctionModel(name, d["input"], d["output"], params, num, den, tau, consts,
                                     str(d.get("input_unit", "")), str(d.get("output_unit", "")), desc)
    kw: dict[str, Any] = {
        "constants": consts, "initial_states": {k: _number(v, f"{where}: initial_states.{k}")
                                                for k, v in _table(d, "initial_states", where).items()},
        "integrator": d.get("integrator", "rk4"), "interpolation": d.get("interpolation", "linear"),
        "output_biases": {str(k): str(v) for k, v in _table(d, "output_biases", where).items()},
        "output_units": {str(k): str(v) for k, v in _table(d, "output_units", where).items()},
        "description": desc,
    }
    # a parameter named as an output bias is a bias whether or not the table says so
    bias_names = set(kw["output_biases"].values())
    params = [Parameter(p.name, p.value, p.free, p.lower, p.upper, p.unit, p.recipe_name, True, p.note)
              if p.name in bias_names and not p.bias else p for p in params]
    inputs = _names(d.get("inputs"), "inputs", where)
    outputs = _names(d.get("outputs"), "outputs", where)
    if kind == "linear":
        states = _names(d.get("states"), "states", where)
        return LinearModel(name, states, inputs, outputs or states, params, d.get("A"), d.get("B"), d.get("C"),
                           d.get("D"), d.get("state_biases"), **kw)
    if kind == "user":
        if "function" not in d:
            raise ConfigError(f"{where}: a user model needs function = \"module:function\"")
        return UserModel(name, _names(d.get("states"), "states", where), inputs, outputs, params, str(d["function"]),
                         base_dir=base_dir, **kw)
    return RigidBodyModel(name, kind, inputs, outputs or RIGID_KINDS[kind], params,
                          _table(d, "coefficients", where), output_expressions=_table(d, "output_expressions", where),
                          **kw)


def model_tables(doc: Mapping[str, Any], where: str) -> dict[str, Mapping[str, Any]]:
    """The model tables of a TOML document: ``[dynamics.<name>]`` and/or one ``[model]``."""
    out: dict[str, Mapping[str, Any]] = {}
    dyn = doc.get("dynamics", {})
    if not isinstance(dyn, Mapping):
        raise ConfigError(f"{where}: [dynamics] must be a table of [dynamics.<name>] tables")
    for k, v in dyn.items():
        if not isinstance(v, Mapping):
            raise ConfigError(f"{where}: [dynamics.{k}] must be a table")
        out[str(k)] = v
    single = doc.get("model")
    if single is not None:
        if not isinstance(single, Mapping):
            raise ConfigError(f"{where}: [model] must be a table")
        name = str(single.get("name", Path(where).stem if where else "model"))
        out[name] = {k: v for k, v in single.items() if k != "name"}
    return out


def load_model(source: Any, name: str | None = None, aircraft: Any = None) -> DynamicModel | TransferFunctionModel:
    """Load a model.

    Parameters
    ----------
    source : str, Path, mapping or AircraftConfig
        A TOML file with ``[dynamics.<name>]`` / ``[model]`` tables, such a document
        already read, or an aircraft config (its ``[dynamics]`` tables).
    name : str, optional
        Which model; may be omitted when there is only one.
    aircraft : AircraftConfig, optional
        Default constants (when ``source`` is not the aircraft itself).

    Raises
    ------
    ConfigError
        No such model, several and none named, or a bad table.
    """
    base_dir = None
    if hasattr(source, "extra") and hasattr(source, "wing_area_m2"):
        aircraft = source if aircraft is None else aircraft
        where = source.path or f"aircraft config {source.name!r}"
        doc: Mapping[str, Any] = source.extra or {}
        if source.path:
            base_dir = Path(source.path).parent
    elif isinstance(source, Mapping):
        where, doc = "model table", source
    else:
        p = Path(source)
        where = str(p)
        doc = load_toml(p, "model")
        base_dir = p.parent
    tables = model_tables(doc, where)
    if not tables:
        raise ConfigError(f"{where}: no model ([dynamics.<name>] or [model] table)")
    if name is None:
        if len(tables) > 1:
            raise ConfigError(f"{where}: several models ({', '.join(tables)}); name one")
        name = next(iter(tables))
    if name not in tables:
        raise ConfigError(f"{where}: no model {name!r} (models: {', '.join(tables)})")
    return build_model(name, tables[name], f"{where}: [dynamics.{name}]", aircraft, base_dir)


def resolve_model(reference: str, aircraft: Any = None) -> DynamicModel | TransferFunctionModel:
    """The model a setting names: ``"name"`` (in the aircraft config), ``"file.toml"`` or ``"file.toml:name"``.

    A relative file is looked for beside the aircraft config first, then from the
    working directory.
    """
    ref = str(reference).strip()
    if not ref:
        raise ConfigError("estimation.model is empty: name a [dynamics.<name>] table or a model file")
    path, sep, name = ref.rpartition(":") if ".toml" in ref else ("", "", ref)
    if not sep and ref.endswith(".toml"):
        path, name = ref, ""
    if path:
        p = Path(path)
        if not p.is_absolute() and aircraft is not None and getattr(aircraft, "path", ""):
            near = Path(aircraft.path).parent / p
            if near.exists():
                p = near
        return load_model(p, name or None, aircraft)
    if aircraft is None:
        raise ConfigError(f"estimation.model = {ref!r}: no aircraft config to look the model up in")
    return load_model(aircraft, name)
