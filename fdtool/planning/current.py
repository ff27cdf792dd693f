"""The current model and its uncertainty: the identify results of the flights already flown.

:func:`read_current` opens one or more identify results (result folders written by
``fdtool identify``, or :class:`~fdtool.pipeline.FlightOutcome` objects in memory)
and keeps, per model (``CY``, ``Cn``...) of the chosen method (equation error by
default), the derivatives, their covariance with the biases eliminated, the fit's
residual standard error ``s`` and its number of samples.

Flights already flown add up as information: per model,
``J = Σ_k (C_k)⁻¹`` over the flights, C_k the covariance of the derivatives of
flight k (its per-maneuver biases eliminated: the sub-matrix of the covariance is
the marginal covariance), and the combined estimate is ``J⁻¹ Σ_k C_k⁻¹ θ_k``.
A derivative that a flight did not determine (left out of its fit) adds nothing.
Only coefficient-form models (``Cm ~ alpha + q + de``...) can be planned for: the
design predicts their regressors from the linear model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError, ReaderError
from .information import covariance

#: outputs of coefficient-form models (fdtool.estimation.models.COEFFICIENT_OUTPUTS)
COEFFICIENT_PREFIXES = ("CX", "CY", "CZ", "CL", "CD", "Cl", "Cm", "Cn")


def split_name(name: str) -> tuple[str, str]:
    """``("Cn", "r")`` for ``"Cn_r"``; ``("", name)`` when the name is not ``<coefficient>_<regressor>``."""
    prefix, _, reg = name.partition("_")
    return (prefix, reg) if prefix in COEFFICIENT_PREFIXES and reg else ("", name)


@dataclass(frozen=True)
class FittedModel:
    """One model's derivatives as the flights already flown determine them.

    Attributes
    ----------
    model : str
        Model name (``"Cn"``).
    output : str
        The coefficient it explains (``"Cn"``).
    method : str
        ``"ee"`` or ``"fd"``.
    regressors : tuple of str
        Regressors in parameter order (``beta``, ``p``...).
    values : numpy.ndarray
        Combined estimates (per rad; rates nondimensional).
    information : numpy.ndarray
        ``Σ_k C_k⁻¹`` over the flights (biases eliminated), 1/(per rad)².
    stderr_conventional : numpy.ndarray
        Conventional standard errors of the (first) flight, NaN where unknown.
    s : float
        Residual standard error of the fits (pooled over the flights: sqrt(Σ n s² / Σ n)), unit of the output.
    n : int
        Samples fitted (all flights).
    units : tuple of str
        Unit of each derivative.
    flights : int
        How many flights contributed.
    """

    model: str
    output: str
    method: str
    regressors: tuple[str, ...]
    values: np.ndarray
    information: np.ndarray
    stderr_conventional: np.ndarray
    s: float
    n: int
    units: tuple[str, ...]
    flights: int = 1

    @property
    def names(self) -> tuple[str, ...]:
        """Parameter names (``Cn_beta``...)."""
        return tuple(f"{self.output}_{r}" for r in self.regressors)

    @property
    def cov(self) -> np.ndarray:
        """Covariance today (``inf`` for a derivative no flight determined)."""
        return covariance(self.information)

    @property
    def stderr(self) -> np.ndarray:
        """Standard errors today."""
        return np.sqrt(np.diag(self.cov))

    @property
    def colour_ratio(self) -> np.ndarray:
        """The fits' own coloured-residual correction, σ used / σ conventional (1 where unknown)."""
        se = self.stderr
        with np.errstate(invalid="ignore", divide="ignore"):
            k = se / self.stderr_conventional
        return np.where(np.isfinite(k) & (k > 0), k, 1.0)


@dataclass(frozen=True)
class CurrentModel:
    """The identified models of the flights already flown.

    Attributes
    ----------
    models : dict of str to FittedModel
        By model name.
    sources : tuple of str
        What was read (for the report).
    outcomes : tuple of dict
        Each flight's ``outcome.json`` content (may be empty).
    flights : tuple of object
        The analysed flights (``FlightData``) when in memory, else None per source.
    segments : tuple of dict
        Per source, per model, the time ranges (s) its fit used.
    notes : tuple of str
        Models left out and why.
    """

    models: Mapping[str, FittedModel]
    sources: tuple[str, ...]
    outcomes: tuple[Mapping[str, Any], ...] = ()
    flights: tuple[Any, ...] = ()
    segments: tuple[Mapping[str, tuple[tuple[float, float], ...]], ...] = ()
    notes: tuple[str, ...] = ()

    def parameter(self, name: str) -> tuple[FittedModel, int]:
        """The model holding derivative ``name`` and its index there.

        Raises
        ------
        ConfigError
            When no model has it (the message lists what there is).
        """
        for m in self.models.values():
            if name in m.names:
                return m, m.names.index(name)
        known = [n for m in self.models.values() for n in m.names]
        raise ConfigError(f"--target {name!r}: no identified model has this derivative "
                          f"(known: {', '.join(known) or 'none'})")

    @property
    def values(self) -> dict[str, float]:
        """Every derivative's combined estimate."""
        return {n: float(v) for m in self.models.values() for n, v in zip(m.names, m.values)}


def _read_source(src: Any) -> tuple[list[dict[str, Any]], dict[str, Any], Any, str]:
    """(model entries, outcome dict, analysed flight or None, description) of one source."""
    from ..accommodation.sources import read_result_folder, result_dict

    if isinstance(src, (str, Path)):
        p = Path(src)
        if not p.exists():
            raise ReaderError(f"{p}: no such result folder")
        if not p.is_dir():
            raise ReaderError(f"{p}: not a folder (give an fdtool identify result folder)")
        models, outcome = read_result_folder(p)
        folder = p if (p / "derivatives.json").exists() else next(iter(sorted(q.parent for q in p.glob("*/derivatives.json"))), p)
        outcome = dict(outcome)
        outcome.setdefault("out_dir", str(folder))
        outcome["_folder"] = str(folder)
        return models, outcome, None, f"identify result {folder}"
    results = getattr(src, "results", None)
    if results is None or not hasattr(src, "to_dict"):
        raise ConfigError(f"cannot plan from a {type(src).__name__}: give identify result folders or FlightOutcome objects")
    if not results:
        raise ConfigError(f"flight {getattr(src, 'flight_id', '')!r}: the outcome has no estimation results")
    return [result_dict(r) for r in results], dict(src.to_dict()), getattr(src, "flight", None), \
        f"identify outcome {getattr(src, 'flight_id', '')}"


def _entry_model(entry: Mapping[str, Any], where: str) -> tuple[str, list[str], np.ndarray, np.ndarray, np.ndarray,
                                                               float, int, list[str]] | None:
    """(output, regressors, values, marginal cov, conventional σ, s, n, units) of a coefficient model entry."""
    from ..estimation.results import is_bias_parameter

    rows = list(entry.get("parameters", ()))
    names = [str(r["parameter"]) for r in rows]
    keep = [i for i, n in enumerate(names) if not is_bias_parameter(n)]
    if not keep:
        return None
    prefixes = {split_name(names[i])[0] for i in keep}
    if len(prefixes) != 1 or "" in prefixes:
        return None
    cov = entry.get("cov")
    if cov is None:
        raise ReaderError(f"{where}: model {entry.get('model')!r} has no covariance (derivatives.json of an "
                          f"fdtool older than the plan: re-run fdtool identify)")
    C = np.asarray(cov, dtype=float)
    if C.shape != (len(rows), len(rows)):
        raise ReaderError(f"{where}: model {entry.get('model')!r}: cov is {C.shape}, expected {len(rows)}×{len(rows)}")
    fit = entry.get("fit", {}) or {}
    s = float(fit.get("s", math.nan))
    n = int(fit.get("n", 0) or 0)
    if not (math.isfinite(s) and s > 0 and n > 0):
        raise ReaderError(f"{where}: model {entry.get('model')!r} has no fit error s or sample count n")
    vals = np.array([float(rows[i]["value"]) for i in keep])
    conv = np.array([float(rows[i].get("stderr_conventional", math.nan)) for i in keep])
    units = [str(rows[i].get("unit", "1/rad")) for i in keep]
    return (prefixes.pop(), [split_name(names[i])[1] for i in keep], vals, C[np.ix_(keep, keep)], conv, s, n, units)


def read_current(sources: Sequence[Any] | Any, estimates: str = "ee") -> CurrentModel:
    """Read the identify results of the flights already flown and add up their information.

    Parameters
    ----------
    sources : path, FlightOutcome, or a sequence of them
        Result folders written by ``fdtool identify`` (the flight's folder, or the
        ``--out`` folder holding one flight), or outcomes in memory.
    estimates : {"ee", "fd"}
        Which method's estimates (a model fitted only by the other is used with a note).

    Returns
    -------
    CurrentModel

    Raises
    ------
    ReaderError, ConfigError
        Missing or unreadable results, no coefficient model, inconsistent units.
    """
    if estimates not in ("ee", "fd"):
        raise ConfigError(f"estimates = {estimates!r}: use 'ee' (equation error) or 'fd' (frequency domain)")
    items = list(sources) if isinstance(sources, (list, tuple)) else [sources]
    if not items:
        raise ConfigError("no identify result given to plan from")
    notes: list[str] = []
    parts: dict[str, list[tuple[Any, ...]]] = {}
    descs, outcomes, flights, segments = [], [], [], []
    for src in items:
        entries, outcome, flight, desc = _read_source(src)
        descs.append(desc)
        outcomes.append(outcome)
        flights.append(flight)
        segs: dict[str, tuple[tuple[float, float], ...]] = {}
        segments.append(segs)
        by_model: dict[str, dict[str, Mapping[str, Any]]] = {}
        for e in entries:
            by_model.setdefault(str(e.get("model", "")), {})[str(e.get("method", ""))] = e
        for model, methods in by_model.items():
            method = estimates if estimates in methods else sorted(methods)[0]
            if method != estimates:
                notes.append(f"{desc}: model {model} has no {estimates} estimates; the {method} ones are used")
            got = _entry_model(methods[method], desc)
            segs[model] = tuple((float(a), float(b)) for a, b in methods[method].get("segments", ()) or ())
            if got is None:
                notes.append(f"{desc}: model {model} is not a coefficient model (<coefficient>_<regressor> "
                             f"derivatives) and is left out of the plan")
                continue
            parts.setdefault(model, []).append((method,) + got)
    models: dict[str, FittedModel] = {}
    for model, fl in parts.items():
        outputs = {p[1] for p in fl}
        if len(outputs) != 1:
            raise ReaderError(f"model {model}: the flights explain different outputs ({', '.join(sorted(outputs))})")
        regs: list[str] = []
        for p in fl:
            regs += [r for r in p[2] if r not in regs]
        k = len(regs)
        J = np.zeros((k, k))
        Jtheta = np.zeros(k)
        conv = np.full(k, math.nan)
        units = ["1/rad"] * k
        for p in fl:
            idx = [regs.index(r) for r in p[2]]
            try:
                Ji = np.linalg.inv(p[4])
            except np.linalg.LinAlgError:
                raise ReaderError(f"model {model}: a flight's covariance is singular") from None
            Ji = 0.5 * (Ji + Ji.T)
            J[np.ix_(idx, idx)] += Ji
            Jtheta[idx] += Ji @ p[3]
            for j, i in enumerate(idx):
                if not math.isfinite(conv[i]):
                    conv[i] = p[5][j]
                units[i] = p[8][j]
        C = covariance(J)
        det = np.isfinite(np.diag(C))
        theta = np.zeros(k)
        theta[det] = C[np.ix_(det, det)] @ Jtheta[det]
        n_tot = sum(p[7] for p in fl)
        s = math.sqrt(sum(p[7] * p[6] ** 2 for p in fl) / n_tot)
        models[model] = FittedModel(model, fl[0][1], fl[0][0], tuple(regs), theta, J, conv, s, n_tot, tuple(units),
                                    len(fl))
    if not models:
        raise ConfigError(f"{', '.join(descs)}: no coefficient model to plan for")
    return CurrentModel(models, tuple(descs), tuple(outcomes), tuple(flights), tuple(segments), tuple(notes))


def resolve_aircraft(aircraft: Any, current: CurrentModel) -> Any:
    """The aircraft config: the one given, else the config in ``configs/`` the flights were identified with.

    Without ``aircraft``, the configs of the repository's ``configs/`` and of
    ``./configs`` are searched for the one whose hash is the outcomes'
    ``aircraft_sha256`` (the config the flight was identified with, unchanged).

    Raises
    ------
    ConfigError
        None given and none found.
    """
    from ..aircraft import CONFIG_DIR, AircraftConfig, load_aircraft

    if aircraft is not None:
        return load_aircraft(aircraft)
    want = {str(o.get("aircraft_sha256", "")) for o in current.outcomes if o.get("aircraft_sha256")}
    named = sorted({str(o.get("aircraft", "")) for o in current.outcomes if o.get("aircraft")})
    if want:
        from ..outcome import aircraft_hash

        for folder in (CONFIG_DIR, Path.cwd() / "configs"):
            if not folder.is_dir():
                continue
            for p in sorted(folder.glob("*.toml")):
                try:
                    ac = AircraftConfig.from_toml(p)
                except Exception:  # a settings file or a broken config is not the one
                    continue
                if aircraft_hash(ac) in want:
                    return ac
    raise ConfigError("give the aircraft config (--aircraft CFG)"
                      + (f": no config in configs/ is the one {', '.join(named)} was identified with" if named else ""))


def outcome_rate_hz(current: CurrentModel) -> float | None:
    """The analysis sample rate of the first flight that records one, Hz."""
    for o in current.outcomes:
        r = (o.get("summary") or {}).get("rate_hz")
        if r:
            return float(r)
    return None


__all__ = ["COEFFICIENT_PREFIXES", "CurrentModel", "FittedModel", "read_current", "resolve_aircraft",
           "outcome_rate_hz", "split_name"]
