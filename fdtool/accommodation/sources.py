"""Where the model comes from: an ``fdtool identify`` result, a model file, or an aircraft config.

``open_source(source, aircraft=None, estimates="ee")`` accepts

* an **identify result folder** (``derivatives.json``, ``outcome.json``), or the
  in-memory :class:`~fdtool.pipeline.FlightOutcome` / list of
  :class:`~fdtool.estimation.results.EstimationResult`; the aircraft config (required)
  gives geometry, mass, inertia, the flight condition, the limits and the nominal
  derivatives that were not identified;
* a **model file** (TOML, see :func:`read_model_file`) with A, B and their names;
* an **aircraft config** (TOML with ``[aircraft]``): its nominal model (the B-747's
  printed lateral model, or its ``[aero]`` derivatives).

Identified derivatives enter the model with their covariance (``cov`` of each
model in ``derivatives.json``; models fitted separately are independent).  Biases
(``Cl_0``...) are left out: they hold the trim of each maneuver, not the model.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import ConfigError, ReaderError
from .limits import Limits, parse_limits
from .model import (
    LATERAL_STATES,
    LONGITUDINAL_STATES,
    LinearModel,
    ParameterSet,
    config_model,
    derivative_model,
    inputs_available,
    nominal_derivatives,
)

#: coefficient / state-space row prefixes of each axis
_LATERAL_PREFIXES = ("CY", "Cl", "Cn", "Y", "L", "N")
_LONGITUDINAL_PREFIXES = ("CL", "CD", "Cm", "Z", "X", "M")
#: relative difference between the identified flight's mean condition and the config's that is reported
CONDITION_TOLERANCE = 0.05
#: models the linear model cannot use (body-axis force coefficients: the conversion works on CL and CD)
_UNUSED_OUTPUTS = ("CX", "CZ")


@dataclass(frozen=True)
class Source:
    """An opened model source.

    Attributes
    ----------
    kind : str
        ``"result"``, ``"model file"``, ``"config"`` or ``"model"``.
    description : str
        For the report.
    inputs : tuple of str
        Inputs a model from it can have.
    derivative_based : bool
        True when its states are chosen by axis (results and configs); a model file's
        states are fixed.
    make : callable
        ``make(states, inputs) -> LinearModel``.
    info : mapping
        Extra facts (the outcome's flight condition, which estimates were used...).
    """

    kind: str
    description: str
    inputs: tuple[str, ...]
    derivative_based: bool
    make: Callable[[Sequence[str], Sequence[str]], LinearModel]
    info: Mapping[str, Any] = field(default_factory=dict)
    states: tuple[str, ...] = ()

    def model(self, states: Sequence[str], inputs: Sequence[str]) -> LinearModel:
        """The linear model on ``states`` with ``inputs``."""
        missing = [u for u in inputs if u not in self.inputs]
        if missing:
            raise ConfigError(f"{self.description}: no input {missing[0]!r} (inputs: {', '.join(self.inputs)})")
        return self.make(states, inputs)


def open_source(source: Any, aircraft: Any = None, estimates: str = "ee") -> Source:
    """Open a model source (see the module docstring).

    Parameters
    ----------
    source : path, FlightOutcome, sequence of EstimationResult, AircraftConfig or LinearModel
    aircraft : AircraftConfig or path, optional
        Required for identified results.
    estimates : {"ee", "fd"}
        Which estimates of an identify result to use (equation error or frequency domain).

    Raises
    ------
    ReaderError, ConfigError
        Naming the file or setting at fault.
    """
    from ..aircraft import AircraftConfig, load_aircraft

    if estimates not in ("ee", "fd"):
        raise ConfigError(f"estimates = {estimates!r}: use 'ee' (equation error) or 'fd' (frequency domain)")
    if isinstance(source, LinearModel):
        return _fixed_source(source, "model", source.source or "linear model")
    if isinstance(source, AircraftConfig):
        return _config_source(source)
    if isinstance(source, (str, Path)):
        p = Path(source)
        if p.is_dir():
            models, outcome = read_result_folder(p)
            return _result_source(models, outcome, aircraft, estimates, f"identify result {p}")
        if not p.exists():
            if p.name == str(source) and not p.suffix:  # a reference aircraft by name ("b747")
                try:
                    return _config_source(load_aircraft(str(source)))
                except ConfigError:
                    pass
            raise ReaderError(f"{p}: no such file or folder (give an identify result folder, a model file "
                              f"or an aircraft config)")
        from .._toml import load_toml

        doc = load_toml(p, "model file")
        if "model" in doc:
            return _fixed_source(read_model_file(p, doc), "model file", f"model file {p}")
        if "aircraft" in doc or "geometry" in doc:
            return _config_source(load_aircraft(p))
        raise ConfigError(f"{p}: neither a model file ([model]) nor an aircraft config ([aircraft], [geometry])")
    # in memory: an outcome or its results
    results = getattr(source, "results", source)
    try:
        results = list(results)
    except TypeError:
        raise ConfigError(f"cannot build a model from a {type(source).__name__}") from None
    if not results or not all(hasattr(r, "table") for r in results):
        raise ConfigError("an identify outcome with estimation results is needed (got none)")
    models = [result_dict(r) for r in results]
    outcome = source.to_dict() if hasattr(source, "to_dict") and hasattr(source, "results") else {}
    return _result_source(models, outcome, aircraft, estimates, f"identify result {outcome.get('flight_id', '')}".strip())


def result_dict(r: Any) -> dict[str, Any]:
    """An EstimationResult as a ``derivatives.json`` model entry (with ``cov``)."""
    d = r.to_dict()
    d["cov"] = np.asarray(r.table.cov, dtype=float).tolist()
    return d


def read_result_folder(folder: Path) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """``derivatives.json`` models and ``outcome.json`` of an identify result folder.

    A folder holding one flight's folder (``fdtool identify --out DIR`` writes
    ``DIR/<flight id>/``) is accepted too.

    Raises
    ------
    ReaderError
        When the files are missing or unreadable, or the flight failed.
    """
    der = folder / "derivatives.json"
    if not der.exists():
        subs = sorted(p.parent for p in folder.glob("*/derivatives.json"))
        if len(subs) == 1:
            folder, der = subs[0], subs[0] / "derivatives.json"
        elif len(subs) > 1:
            raise ReaderError(f"{folder}: holds {len(subs)} flights' results; give one of "
                              f"{', '.join(str(s) for s in subs[:3])}")
        else:
            raise ReaderError(f"{folder}: no derivatives.json (not an fdtool identify result folder)")
    try:
        doc = json.loads(der.read_text(encoding="utf-8"))
        models = list(doc["models"])
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise ReaderError(f"{der}: cannot read the derivatives ({e})") from None
    outcome: dict[str, Any] = {}
    oc = folder / "outcome.json"
    if oc.exists():
        try:
            outcome = json.loads(oc.read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise ReaderError(f"{oc}: cannot read the outcome ({e})") from None
        if outcome.get("status") == "failed":
            raise ReaderError(f"{oc}: the identification failed ({outcome.get('error', '')})")
    return models, outcome


def _axis_of_parameter(name: str) -> str | None:
    prefix = name.split("_", 1)[0]
    if prefix in _LATERAL_PREFIXES:
        return "lateral"
    if prefix in _LONGITUDINAL_PREFIXES:
        return "longitudinal"
    return None


def identified_parameters(models: Sequence[Mapping[str, Any]], estimates: str, usable: Callable[[str], bool],
                          axes: Sequence[str]) -> tuple[ParameterSet, list[str], dict[str, str]]:
    """The identified parameters the model can use, with their covariance.

    Parameters
    ----------
    models : sequence of mapping
        ``derivatives.json`` model entries.
    estimates : {"ee", "fd"}
        Preferred method; a model fitted only by the other is used with a note.
    usable : callable
        ``usable(name)``: the linear model has a place for the parameter.
    axes : sequence of str
        ``"lateral"`` and/or ``"longitudinal"``: rows being built.

    Returns
    -------
    (ParameterSet, notes, used)
        ``used`` maps each model name to the method taken.
    """
    from ..estimation.results import is_bias_parameter

    by_model: dict[str, dict[str, Mapping[str, Any]]] = {}
    for m in models:
        by_model.setdefault(str(m.get("model", "")), {})[str(m.get("method", ""))] = m
    names: list[str] = []
    values: list[float] = []
    sources: list[str] = []
    blocks: list[np.ndarray] = []
    notes: list[str] = []
    used: dict[str, str] = {}
    for model, methods in by_model.items():
        method = estimates if estimates in methods else sorted(methods)[0]
        if method != estimates:
            notes.append(f"model {model}: no {estimates} estimates, the {method} ones are used")
        m = methods[method]
        rows = list(m.get("parameters", ()))
        pnames = [str(r["parameter"]) for r in rows]
        if str(m.get("model", "")).split(" ")[0] in _UNUSED_OUTPUTS or (pnames and pnames[0].split("_")[0] in _UNUSED_OUTPUTS):
            notes.append(f"model {model}: body-axis force coefficients are not used (the linear model is built "
                         f"from CL, CD, Cm and CY, Cl, Cn)")
            continue
        cov = m.get("cov")
        if cov is None:
            se = np.array([float(r.get("stderr", 0.0)) for r in rows])
            C = np.diag(se ** 2)
            notes.append(f"model {model}: derivatives.json has no covariance (older fdtool): parameters taken "
                         f"as uncorrelated")
        else:
            C = np.asarray(cov, dtype=float)
            if C.shape != (len(rows), len(rows)):
                raise ReaderError(f"model {model}: cov is {C.shape}, expected {len(rows)}×{len(rows)}")
        keep = []
        for i, n in enumerate(pnames):
            if is_bias_parameter(n):
                continue
            ax = _axis_of_parameter(n)
            if ax is None or ax not in axes:
                continue
            if not usable(n):
                notes.append(f"{n} ({model}) has no place in the linear model and is left out")
                continue
            if n in names:
                notes.append(f"{n} is estimated by more than one model; the first ({sources[names.index(n)]}) is used")
                continue
            v = float(rows[i]["value"])
            if not math.isfinite(v) or not math.isfinite(C[i, i]):
                notes.append(f"{n} ({model}) is not a finite estimate and is left out")
                continue
            keep.append(i)
            names.append(n)
            values.append(v)
            sources.append(f"{model} ({method})")
        if keep:
            used[model] = method
            blocks.append(C[np.ix_(keep, keep)])
    p = len(names)
    cov_all = np.zeros((p, p))
    k = 0
    for b in blocks:
        cov_all[k:k + b.shape[0], k:k + b.shape[0]] = b
        k += b.shape[0]
    return ParameterSet(tuple(names), np.array(values), cov_all, tuple(sources)), notes, used


def _config_source(ac: Any) -> Source:
    where = ac.path or ac.name

    def make(states: Sequence[str], inputs: Sequence[str]) -> LinearModel:
        return config_model(ac, states, inputs)

    return Source("config", f"aircraft config {where}", inputs_available(ac), True, make, {"aircraft": ac.name})


def _result_source(models: list[dict[str, Any]], outcome: Mapping[str, Any], aircraft: Any, estimates: str,
                   description: str) -> Source:
    from ..aircraft import load_aircraft
    from ..sim.dimensional import dimensional_derivatives

    if aircraft is None:
        named = outcome.get("aircraft", "")
        raise ConfigError(f"{description}: give the aircraft config (--aircraft CFG)"
                          + (f"; the result was identified for {named!r}" if named else ""))
    ac = load_aircraft(aircraft)
    info: dict[str, Any] = {"aircraft": ac.name, "outcome_condition": dict(outcome.get("summary", {}).get("condition", {})),
                            "flight_id": outcome.get("flight_id", "")}
    warnings: list[str] = []
    if outcome.get("aircraft_sha256"):
        from ..pipeline import aircraft_hash

        if outcome["aircraft_sha256"] != aircraft_hash(ac):
            warnings.append(f"the aircraft config {ac.path or ac.name} differs from the one the flight was "
                            f"identified with (outcome.json aircraft_sha256)")
    cond = info["outcome_condition"]
    fc = ac.flight_condition
    for key, cfg_key, what in (("V_mps", "V_mps", "airspeed"), ("altitude_m", "altitude_m", "altitude")):
        # the derivatives hold at the flight's condition; the dimensional model is built at the config's
        if key in cond and cfg_key in fc and float(fc[cfg_key]) > 0:
            rel = abs(float(cond[key]) - float(fc[cfg_key])) / float(fc[cfg_key])
            if rel > CONDITION_TOLERANCE:
                warnings.append(f"the flight's mean {what} ({float(cond[key]):.5g}) differs by {rel:.0%} from the "
                                f"config's flight condition ({float(fc[cfg_key]):.5g}) at which the model is built")
    info["warnings"] = warnings

    def make(states: Sequence[str], inputs: Sequence[str]) -> LinearModel:
        nominal, trim_point, _, _ = nominal_derivatives(ac, states)
        dim_keys = set(dimensional_derivatives(ac, trim=trim_point, aero=nominal))
        axes = [ax for ax, st in (("lateral", LATERAL_STATES), ("longitudinal", LONGITUDINAL_STATES))
                if all(s in states for s in st)]
        params, notes, used = identified_parameters(models, estimates, lambda n: n in nominal or n in dim_keys, axes)
        if not len(params):
            raise ConfigError(f"{description}: no identified derivative of the {' and '.join(axes)} axis is usable "
                              f"(models: {', '.join(sorted({str(m.get('model')) for m in models}))})")
        info["estimates_used"] = used
        return derivative_model(ac, states, inputs, parameters=params,
                                source=f"{description} ({', '.join(f'{k} {v}' for k, v in used.items())}), "
                                       f"aircraft config {ac.path or ac.name}",
                                notes=notes)

    return Source("result", description, inputs_available(ac), True, make, info)


def _fixed_source(model: LinearModel, kind: str, description: str) -> Source:
    def make(states: Sequence[str], inputs: Sequence[str]) -> LinearModel:
        return select_inputs(model, inputs)

    return Source(kind, description, model.inputs, False, make, {}, model.states)


def select_inputs(model: LinearModel, inputs: Sequence[str]) -> LinearModel:
    """The model with only ``inputs`` (its parameters in dropped columns go too)."""
    cols = [model.input_index(u) for u in inputs]
    if list(cols) == list(range(len(model.inputs))):
        return model
    params = model.parameters
    keep = [i for i, n in enumerate(params.names)
            if not n.startswith("B[") or n[2:-1].split(",")[1] in inputs]
    sub = ParameterSet(tuple(params.names[i] for i in keep), params.values[keep],
                       params.cov[np.ix_(keep, keep)], tuple(params.sources[i] for i in keep), params.fixed)
    build = None
    if model.build is not None and keep:
        full = params.values.copy()

        def build(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            th = full.copy()
            th[keep] = theta
            A, B = model.build(th)
            return A, B[:, cols]

    return LinearModel(model.A, model.B[:, cols], model.states, tuple(inputs), model.source, sub,
                       {u: model.trim_inputs.get(u, 0.0) for u in inputs}, model.trim_states, model.V_mps,
                       model.limits, model.notes, build)


def read_model_file(path: Path, doc: Mapping[str, Any] | None = None) -> LinearModel:
    """A linear model from a TOML model file::

        [model]
        name = "B-747 lateral, 6,080 m, 205 m/s"      # optional
        source = "seed 003, Sec. 3"                    # optional
        states = ["v", "p", "r", "phi"]               # fdtool names where they apply (units: SI)
        inputs = ["da", "dr", "dstab"]
        A = [[-0.104, 8.94, -205.0, 9.79], ...]       # n x n
        B = [[0.0, 2.91, 0.0], ...]                    # n x m
        A_stderr = [[...]]                             # optional, n x n: independent sigma of each entry
        B_stderr = [[...]]                             # optional, n x m
        V_mps = 205.0                                  # optional: trim airspeed (beta = v / V)
        trim_inputs = { throttle = 0.6 }               # optional absolute trim inputs (default 0)
        trim_states = { alpha = 0.04 }                 # optional absolute trim states

        [limits]                                       # optional, as in an aircraft config
        dstab_deg = [-10.0, 10.0]

    Raises
    ------
    ConfigError
        Naming the file and the key at fault.
    """
    from .._toml import load_toml

    d = load_toml(path, "model file") if doc is None else doc
    where = str(path)
    t = d.get("model")
    if not isinstance(t, Mapping):
        raise ConfigError(f"{where}: no [model] table")
    known = {"name", "source", "states", "inputs", "A", "B", "A_stderr", "B_stderr", "V_mps", "trim_inputs",
             "trim_states"}
    unknown = sorted(set(t) - known)
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) in [model]: {', '.join(unknown)}")
    for key in ("states", "inputs", "A", "B"):
        if key not in t:
            raise ConfigError(f"{where}: [model] needs {key}")
    states = tuple(str(s) for s in t["states"])
    inputs = tuple(str(s) for s in t["inputs"])

    def matrix(key: str, shape: tuple[int, int]) -> np.ndarray:
        try:
            M = np.array(t[key], dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: model.{key} must be a matrix of numbers (list of rows)") from None
        if M.shape != shape:
            raise ConfigError(f"{where}: model.{key} must be {shape[0]}×{shape[1]} (states × "
                              f"{'states' if key.startswith('A') else 'inputs'}), got {M.shape}")
        if not np.all(np.isfinite(M)):
            raise ConfigError(f"{where}: model.{key} has a value that is not finite")
        if key.endswith("stderr") and np.any(M < 0):
            raise ConfigError(f"{where}: model.{key} has a negative standard error")
        return M

    n, m = len(states), len(inputs)
    A, B = matrix("A", (n, n)), matrix("B", (n, m))
    SA = matrix("A_stderr", (n, n)) if "A_stderr" in t else np.zeros((n, n))
    SB = matrix("B_stderr", (n, m)) if "B_stderr" in t else np.zeros((n, m))
    names: list[str] = []
    values: list[float] = []
    sig: list[float] = []
    where_ij: list[tuple[str, int, int]] = []
    for which, M, S, cols in (("A", A, SA, states), ("B", B, SB, inputs)):
        for i, j in zip(*np.nonzero(S)):
            names.append(f"{which}[{states[i]},{cols[j]}]")
            values.append(float(M[i, j]))
            sig.append(float(S[i, j]))
            where_ij.append((which, int(i), int(j)))
    params = ParameterSet(tuple(names), np.array(values), np.diag(np.array(sig) ** 2), ("model file",) * len(names))

    def build(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        A2, B2 = A.copy(), B.copy()
        for (which, i, j), v in zip(where_ij, theta):
            (A2 if which == "A" else B2)[i, j] = v
        return A2, B2

    def table(key: str) -> dict[str, float]:
        v = t.get(key, {})
        if not isinstance(v, Mapping):
            raise ConfigError(f"{where}: model.{key} must be a table of name = value")
        try:
            return {str(k): float(x) for k, x in v.items()}
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: model.{key} values must be numbers") from None

    trim_u = table("trim_inputs")
    bad = [k for k in trim_u if k not in inputs]
    if bad:
        raise ConfigError(f"{where}: model.trim_inputs names {bad[0]!r}, not one of the inputs")
    V = t.get("V_mps")
    if V is not None and not (isinstance(V, (int, float)) and V > 0):
        raise ConfigError(f"{where}: model.V_mps must be a positive number")
    limits = parse_limits(d["limits"], where) if "limits" in d else Limits()
    src = str(t.get("name", "") or Path(path).name)
    if t.get("source"):
        src += f" ({t['source']})"
    return LinearModel(A, B, states, inputs, f"model file {where}: {src}", params,
                       {u: trim_u.get(u, 0.0) for u in inputs}, table("trim_states"),
                       float(V) if V is not None else None, limits, (), build if names else None)
