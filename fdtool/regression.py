"""Baselines of identified flights and regression comparisons for CI.

A **baseline** (JSON) stores, per flight, the derivative tables (value and
standard error of every model, method and parameter) with the provenance that
says what they were made from: input file sha256, aircraft, settings hash,
fdtool version.

``compare`` checks current results against a baseline parameter by parameter.
With ``Δ = current − baseline`` and the combined standard error
``σ_c = sqrt(σ_baseline² + σ_current²)``, a parameter **regresses** when

* only a σ tolerance K is given:        |Δ| > K σ_c;
* only a relative tolerance R is given: |Δ| > R |baseline|;
* both are given:                       |Δ| > K σ_c **and** |Δ| > R |baseline|
  (the change is both statistically and practically significant).

Per-parameter tolerances come from a TOML file::

    [default]
    sigma = 1.0          # K
    rel = 0.02           # R
    [parameters]
    Cm_q = { sigma = 3.0 }            # by parameter name,
    "Cm.fd.Cm_de" = { rel = 0.05 }    # or model.method.parameter (most specific wins)

A parameter missing from the current results, or a new one, is a regression
(the model structure changed).  Results of a different input file or aircraft
than the baseline are a usage error (:class:`BaselineMismatchError`, exit 2):
comparing them would be meaningless.
"""

from __future__ import annotations

import json
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import pandas as pd

from .errors import ConfigError, FdtoolError, ReaderError
from .atomic import atomic_write_text
from .version import __version__

BASELINE_FORMAT = "fdtool-baseline"
BASELINE_VERSION = 1
DEFAULT_SIGMA = 1.0


class BaselineMismatchError(FdtoolError):
    """Results and baseline are for different inputs or aircraft (or a flight has no baseline)."""


# -- reading results -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class FlightRecord:
    """Derivative table and provenance of one identified flight (from its results folder)."""

    flight_id: str
    outcome: Mapping[str, Any]
    table: pd.DataFrame
    folder: str = ""

    def parameters(self) -> list[dict[str, Any]]:
        """Rows ``model, method, parameter, value, stderr, unit`` in table order."""
        cols = ["model", "method", "parameter", "value", "stderr", "unit"]
        t = self.table.reindex(columns=cols)
        out = []
        for rec in t.to_dict(orient="records"):
            out.append({"model": str(rec["model"]), "method": str(rec["method"]), "parameter": str(rec["parameter"]),
                        "value": float(rec["value"]), "stderr": float(rec["stderr"]),
                        "unit": "" if pd.isna(rec["unit"]) else str(rec["unit"])})
        return out


def _read_flight(folder: Path) -> FlightRecord:
    oc = folder / "outcome.json"
    try:
        outcome = json.loads(oc.read_text())
    except (OSError, ValueError, RecursionError) as e:
        raise ReaderError(f"{oc}: cannot read the flight's outcome ({' '.join(str(e).split())[:200]})") from None
    if not isinstance(outcome, dict):
        raise ReaderError(f"{oc}: not a flight outcome (a JSON object expected)")
    if outcome.get("status") == "failed":
        return FlightRecord(str(outcome.get("flight_id", folder.name)), outcome, pd.DataFrame(), str(folder))
    csv = folder / "derivatives.csv"
    try:
        table = pd.read_csv(csv)
    except (OSError, ValueError) as e:
        raise ReaderError(f"{csv}: cannot read the derivative table ({e})") from None
    missing = {"model", "method", "parameter", "value", "stderr"} - set(table.columns)
    if missing:
        raise ReaderError(f"{csv}: not a derivative table (missing columns {', '.join(sorted(missing))})")
    for col in ("value", "stderr"):
        try:
            table[col] = pd.to_numeric(table[col], errors="raise").astype(float)
        except (TypeError, ValueError):
            raise ReaderError(f"{csv}: column {col!r} holds something that is not a number") from None
    return FlightRecord(str(outcome.get("flight_id", folder.name)), outcome, table, str(folder))


def is_results_dir(path: str | Path) -> bool:
    """True for a flight results folder or a folder of them (as written by ``identify``/``batch``)."""
    p = Path(path)
    return p.is_dir() and ((p / "outcome.json").exists() or any(p.glob("*/outcome.json")))


def load_results(paths: Iterable[str | Path]) -> list[FlightRecord]:
    """Flight records from results folders (a flight's folder, or a root holding several).

    Raises
    ------
    ReaderError
        A path that is not a results folder, or unreadable tables.
    """
    out: list[FlightRecord] = []
    for p in map(Path, paths):
        if not p.exists():
            raise ReaderError(f"{p}: no such results folder")
        if (p / "outcome.json").exists():
            out.append(_read_flight(p))
        elif p.is_dir() and any(p.glob("*/outcome.json")):
            out.extend(_read_flight(q.parent) for q in sorted(p.glob("*/outcome.json")))
        else:
            raise ReaderError(f"{p}: not a results folder (no outcome.json in it or its subfolders)")
    seen: dict[str, str] = {}
    for r in out:
        if r.flight_id in seen:
            raise ConfigError(f"flight {r.flight_id!r} appears twice: {seen[r.flight_id]} and {r.folder}")
        seen[r.flight_id] = r.folder
    return out


# -- baselines -----------------------------------------------------------------------------------------


def make_baseline(records: Sequence[FlightRecord]) -> dict[str, Any]:
    """A baseline from identified flights (failed flights are refused: a baseline must hold numbers)."""
    flights: dict[str, Any] = {}
    for r in records:
        o = r.outcome
        if o.get("status") == "failed":
            raise FdtoolError(f"{r.folder}: flight {r.flight_id} failed ({o.get('error', '')}); "
                              f"a baseline needs identified flights")
        flights[r.flight_id] = {
            "input_sha256": o.get("input_sha256", ""),
            "input_name": Path(str(o.get("input_path", ""))).name,
            "aircraft": o.get("aircraft", ""),
            "aircraft_sha256": o.get("aircraft_sha256", ""),
            "settings_hash": o.get("settings_hash", ""),
            "fdtool_version": o.get("fdtool_version", ""),
            "parameters": r.parameters(),
        }
    return {"format": BASELINE_FORMAT, "version": BASELINE_VERSION, "created_by": f"fdtool {__version__}",
            "flights": flights}


#: largest baseline file read, bytes (a baseline of 1,000 flights of 100 parameters is about 20 MB)
MAX_BASELINE_BYTES = 256 << 20
#: string fields of a baseline's flight entry
_FLIGHT_TEXT = ("input_sha256", "input_name", "aircraft", "aircraft_sha256", "settings_hash", "fdtool_version")


def load_baseline(path: str | Path) -> dict[str, Any]:
    """Read and check a baseline file (:func:`check_baseline`).

    Raises
    ------
    ReaderError
        Missing, not a regular file, too large, not JSON, or not a well-formed baseline;
        one line naming the file and the first problem.
    """
    from .io import check_input_file

    p = Path(path)
    if not os.path.lexists(p):
        raise ReaderError(f"{p}: no such baseline file")
    try:
        check_input_file(p)
        size = p.stat().st_size
    except ReaderError as e:
        raise ReaderError(f"baseline {e}") from None
    if size > MAX_BASELINE_BYTES:
        raise ReaderError(f"{p}: {size} bytes, larger than any baseline ({MAX_BASELINE_BYTES >> 20} MiB at most)")
    try:
        d = json.loads(p.read_bytes().decode("utf-8"))
    except (OSError, ValueError, RecursionError) as e:
        raise ReaderError(f"{p}: not a readable baseline ({' '.join(str(e).split())[:200]})") from None
    check_baseline(d, str(p))
    return d


def check_baseline(d: Any, where: str = "baseline") -> None:
    """Check the structure and types of a baseline (as written by :func:`make_baseline`).

    A JSON object with ``"format": "fdtool-baseline"``, an integer ``version`` this
    fdtool reads, and ``flights``: an object of flight id to an object with string
    provenance fields and ``parameters``, a list of objects with string ``model``,
    ``method``, ``parameter`` (unique together), numbers ``value`` and ``stderr``,
    and an optional string ``unit``.

    Raises
    ------
    ReaderError
        The first problem, naming the flight and the entry.
    """
    if not isinstance(d, dict) or d.get("format") != BASELINE_FORMAT:
        raise ReaderError(f"{where}: not an fdtool baseline (expected \"format\": \"{BASELINE_FORMAT}\")")
    v = d.get("version", 0)
    if isinstance(v, bool) or not isinstance(v, int):
        raise ReaderError(f"{where}: baseline \"version\" must be an integer, got {str(v)[:40]!r}")
    if v > BASELINE_VERSION:
        raise ReaderError(f"{where}: baseline format version {v} is newer than this fdtool reads ({BASELINE_VERSION})")
    flights = d.get("flights")
    if not isinstance(flights, dict):
        raise ReaderError(f"{where}: baseline \"flights\" must be an object of flight id to its parameters")
    for fid, f in flights.items():
        if not isinstance(f, dict):
            raise ReaderError(f"{where}: flight {fid!r} must be an object, got {type(f).__name__}")
        for k in _FLIGHT_TEXT:
            if k in f and not isinstance(f[k], str):
                raise ReaderError(f"{where}: flight {fid!r}: {k} must be a string, got {type(f[k]).__name__}")
        params = f.get("parameters")
        if not isinstance(params, list):
            raise ReaderError(f"{where}: flight {fid!r}: \"parameters\" must be a list")
        seen: set[tuple[str, str, str]] = set()
        for i, r in enumerate(params):
            what = f"{where}: flight {fid!r}: parameter {i}"
            if not isinstance(r, dict):
                raise ReaderError(f"{what} must be an object, got {type(r).__name__}")
            for k in ("model", "method", "parameter"):
                if not isinstance(r.get(k), str):
                    raise ReaderError(f"{what}: {k} must be a string, got {r.get(k)!r:.40}")
            for k in ("value", "stderr"):
                x = r.get(k)
                if isinstance(x, bool) or not isinstance(x, (int, float)):
                    raise ReaderError(f"{what} ({r['parameter']}): {k} must be a number, got {x!r:.40}")
            if "unit" in r and not isinstance(r["unit"], str):
                raise ReaderError(f"{what} ({r['parameter']}): unit must be a string")
            key = _key(r)
            if key in seen:
                raise ReaderError(f"{what}: {'.'.join(key)} appears twice")
            seen.add(key)


def _key(row: Mapping[str, Any]) -> tuple[str, str, str]:
    return (str(row["model"]), str(row["method"]), str(row["parameter"]))


def baseline_changes(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[str]:
    """What an update of a baseline changes, one line each ("f4_doublets Cm.ee.Cm_q: -8.1 -> -8.3")."""
    lines: list[str] = []
    of, nf = old.get("flights", {}), new.get("flights", {})
    for fid in sorted(set(of) | set(nf)):
        if fid not in nf:
            lines.append(f"{fid}: removed")
            continue
        if fid not in of:
            lines.append(f"{fid}: added ({len(nf[fid]['parameters'])} parameters)")
            continue
        for k in ("input_sha256", "aircraft", "settings_hash", "fdtool_version"):
            if of[fid].get(k) != nf[fid].get(k):
                lines.append(f"{fid}: {k} {of[fid].get(k)} -> {nf[fid].get(k)}")
        op = {_key(r): r for r in of[fid]["parameters"]}
        np_ = {_key(r): r for r in nf[fid]["parameters"]}
        for k in sorted(set(op) | set(np_)):
            name = ".".join(k)
            if k not in np_:
                lines.append(f"{fid} {name}: removed")
            elif k not in op:
                lines.append(f"{fid} {name}: added ({np_[k]['value']:.6g})")
            elif op[k]["value"] != np_[k]["value"] or op[k]["stderr"] != np_[k]["stderr"]:
                lines.append(f"{fid} {name}: {op[k]['value']:.6g} ± {op[k]['stderr']:.3g} -> "
                             f"{np_[k]['value']:.6g} ± {np_[k]['stderr']:.3g}")
    return lines


def write_baseline(results: Sequence[str | Path], out: str | Path, update: bool = False) -> tuple[Path, list[str]]:
    """Make a baseline from results folders and write it.

    Parameters
    ----------
    results : sequence of path
        Flight results folders, or roots holding them.
    out : path
        Baseline file (JSON).
    update : bool
        Replace an existing baseline (required when ``out`` exists); the flights
        of the old baseline that are not among ``results`` are kept.

    Returns
    -------
    (Path, list of str)
        The file and the list of changes against the old baseline (empty for a new one).
    """
    out = Path(out)
    new = make_baseline(load_results(results))
    changes: list[str] = []
    if out.exists():
        if not update:
            raise FdtoolError(f"{out} exists; use --update to change the baseline")
        old = load_baseline(out)
        merged = dict(old)
        merged["flights"] = {**old["flights"], **new["flights"]}
        merged["created_by"] = new["created_by"]
        changes = baseline_changes(old, merged)
        new = merged
    atomic_write_text(out, json.dumps(new, indent=2, sort_keys=True) + "\n")
    return out, changes


def _finite(v: float) -> bool:
    try:
        return math.isfinite(v)
    except OverflowError:  # an integer beyond any float
        return False


# -- tolerances and comparison ------------------------------------------------------------------------


@dataclass(frozen=True)
class Tolerances:
    """Regression tolerances: defaults and per-parameter overrides.

    Attributes
    ----------
    sigma : float or None
        K, in combined standard errors.
    rel : float or None
        R, relative to |baseline|.
    overrides : mapping
        ``name`` or ``model.parameter`` or ``model.method.parameter`` →
        ``{"sigma": K, "rel": R}``.
    """

    sigma: float | None = DEFAULT_SIGMA
    rel: float | None = None
    overrides: Mapping[str, Mapping[str, float]] = field(default_factory=dict)

    @classmethod
    def from_toml(cls, path: str | Path | None, sigma: float | None = None, rel: float | None = None) -> "Tolerances":
        """Tolerances from a TOML file; command-line values replace its ``[default]``."""
        d: Mapping[str, Any] = {}
        if path:
            from ._toml import load_toml

            d = load_toml(path, "tolerances")
        unknown = set(d) - {"default", "parameters"}
        if unknown:
            raise ConfigError(f"{path}: unknown table(s) {', '.join(sorted(unknown))} (known: default, parameters)")
        for name in ("default", "parameters"):
            if not isinstance(d.get(name, {}), Mapping):
                raise ConfigError(f"{path}: [{name}] must be a table")
        bad = [k for k, v in d.get("parameters", {}).items() if not isinstance(v, Mapping)]
        if bad:
            raise ConfigError(f"{path}: parameters.{bad[0]} must be a table such as {{ sigma = 2.0 }}")
        default = dict(d.get("default", {}))
        over = {str(k): dict(v) for k, v in dict(d.get("parameters", {})).items()}
        for where, t in [("default", default)] + [(f"parameters.{k}", v) for k, v in over.items()]:
            bad = set(t) - {"sigma", "rel"}
            if bad:
                raise ConfigError(f"{path}: [{where}] unknown key(s) {', '.join(sorted(bad))} (known: sigma, rel)")
            for k, v in t.items():
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not _finite(v) or v < 0:
                    raise ConfigError(f"{path}: {where}.{k} = {v!r} must be a non-negative number")
        s = sigma if sigma is not None else default.get("sigma")
        r = rel if rel is not None else default.get("rel")
        if s is None and r is None:
            s = DEFAULT_SIGMA
        for name, v in (("--tolerance-sigma", s), ("--tolerance-rel", r)):
            if v is not None and (not math.isfinite(float(v)) or float(v) < 0):
                raise ConfigError(f"{name} {v!r}: must be a non-negative number")
        return cls(None if s is None else float(s), None if r is None else float(r), over)

    def for_param(self, model: str, method: str, parameter: str) -> tuple[float | None, float | None]:
        """(K, R) for one parameter: the most specific override, else the defaults."""
        for key in (f"{model}.{method}.{parameter}", f"{model}.{parameter}", parameter):
            if key in self.overrides:
                o = self.overrides[key]
                return (float(o["sigma"]) if "sigma" in o else self.sigma,
                        float(o["rel"]) if "rel" in o else self.rel)
        return self.sigma, self.rel


@dataclass
class RegressionReport:
    """The comparison of current results with a baseline.

    Attributes
    ----------
    rows : list of dict
        One per flight, model, method and parameter: ``flight_id, model, method,
        parameter, baseline, stderr_baseline, current, stderr_current, delta,
        n_sigma, rel, tol_sigma, tol_rel, status`` (``pass``, ``fail``,
        ``missing``, ``new``, ``flight failed``).
    notes : list of str
        Provenance differences (settings, fdtool version, aircraft config) and
        baseline flights not compared.
    """

    rows: list[dict[str, Any]]
    notes: list[str] = field(default_factory=list)

    @property
    def failures(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r["status"] != "pass"]

    @property
    def passed(self) -> bool:
        return not self.failures

    @property
    def exit_code(self) -> int:
        """0 within tolerance, 1 regressed."""
        return 0 if self.passed else 1

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame(self.rows)

    def to_dict(self) -> dict[str, Any]:
        from .report.tables import jsonable

        return jsonable({"passed": self.passed, "n_compared": len(self.rows), "n_failed": len(self.failures),
                         "notes": self.notes, "rows": self.rows})

    def format_table(self, only_failures: bool = False) -> str:
        """A fixed-width table: what moved, by how much, against which tolerance."""
        rows = self.failures if only_failures else self.rows
        head = (f"{'flight':<18}{'parameter':<24}{'method':<7}{'baseline':>12}{'current':>12}{'delta':>11}"
                f"{'n_sigma':>9}{'rel':>9}  status")
        lines = [head, "-" * len(head)]

        def f(v: Any, w: int, spec: str) -> str:
            return f"{'—':>{w}}" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:>{w}{spec}}"

        for r in rows:
            lines.append(f"{r['flight_id'][:17]:<18}{(r['model'] + ':' + r['parameter'])[:23]:<24}{r['method']:<7}"
                         f"{f(r['baseline'], 12, '.5g')}{f(r['current'], 12, '.5g')}{f(r['delta'], 11, '.3g')}"
                         f"{f(r['n_sigma'], 9, '.2f')}{f(r['rel'], 9, '.2%')}  {r['status'].upper()}")
        n, nf = len(self.rows), len(self.failures)
        lines.append(f"{n - nf} of {n} parameter(s) within tolerance, {nf} regressed")
        lines.extend(f"note: {x}" for x in self.notes)
        return "\n".join(lines)


def _row(fid: str, key: tuple[str, str, str], b: Mapping[str, Any] | None, c: Mapping[str, Any] | None,
         tol: Tolerances) -> dict[str, Any]:
    model, method, param = key
    K, R = tol.for_param(model, method, param)
    row: dict[str, Any] = {"flight_id": fid, "model": model, "method": method, "parameter": param,
                           "baseline": None, "stderr_baseline": None, "current": None, "stderr_current": None,
                           "delta": None, "n_sigma": None, "rel": None, "tol_sigma": K, "tol_rel": R}
    if b is not None:
        row["baseline"], row["stderr_baseline"] = float(b["value"]), float(b["stderr"])
    if c is not None:
        row["current"], row["stderr_current"] = float(c["value"]), float(c["stderr"])
    if b is None:
        row["status"] = "new"
        return row
    if c is None:
        row["status"] = "missing"
        return row
    d = row["current"] - row["baseline"]
    sc = math.hypot(row["stderr_baseline"], row["stderr_current"])
    row["delta"] = d
    row["n_sigma"] = abs(d) / sc if sc > 0 else (0.0 if d == 0 else math.inf)
    row["rel"] = abs(d) / abs(row["baseline"]) if row["baseline"] else (0.0 if d == 0 else math.inf)
    nonfinite = not (math.isfinite(row["current"]) and math.isfinite(row["baseline"]))
    over_s = K is not None and row["n_sigma"] > K
    over_r = R is not None and row["rel"] > R
    if K is not None and R is not None:
        failed = over_s and over_r
    else:
        failed = over_s or over_r
    row["status"] = "fail" if (failed or (nonfinite and row["current"] != row["baseline"])) else "pass"
    return row


def compare(baseline: Mapping[str, Any], records: Sequence[FlightRecord], tolerances: Tolerances | None = None,
            where: str = "baseline") -> RegressionReport:
    """Compare current flight results with a baseline.

    Parameters
    ----------
    baseline : mapping
        From :func:`load_baseline`.
    records : sequence of FlightRecord
        Current results (:func:`load_results`).
    tolerances : Tolerances, optional
        Default: K = 1 combined standard error, no relative tolerance.
    where : str
        Name of the baseline in messages (its path).

    Raises
    ------
    BaselineMismatchError
        A flight has no baseline, or was made from a different input file or
        aircraft than its baseline.
    """
    tol = tolerances or Tolerances()
    bflights = baseline["flights"]
    rows: list[dict[str, Any]] = []
    notes: list[str] = []
    for rec in records:
        fid, o = rec.flight_id, rec.outcome
        if fid not in bflights:
            raise BaselineMismatchError(f"{where}: no baseline for flight {fid!r} "
                                        f"(it has {', '.join(sorted(bflights)) or 'no flights'})")
        b = bflights[fid]
        if b.get("input_sha256") and o.get("input_sha256") and b["input_sha256"] != o["input_sha256"]:
            raise BaselineMismatchError(
                f"{where}: the baseline of {fid!r} is for input {b.get('input_name', '')} sha256 "
                f"{b['input_sha256'][:12]}…, the results are of sha256 {str(o['input_sha256'])[:12]}… "
                f"({o.get('input_path', '')}): a different input file")
        if b.get("aircraft") and o.get("aircraft") and b["aircraft"] != o["aircraft"]:
            raise BaselineMismatchError(f"{where}: the baseline of {fid!r} is for aircraft {b['aircraft']!r}, "
                                        f"the results are for {o['aircraft']!r}")
        for k, label in (("settings_hash", "settings"), ("fdtool_version", "fdtool version"),
                         ("aircraft_sha256", "aircraft config")):
            if b.get(k) and o.get(k) and b[k] != o[k]:
                notes.append(f"{fid}: {label} differ from the baseline's ({b[k]} -> {o[k]})")
        if o.get("status") == "failed":
            rows.append({"flight_id": fid, "model": "", "method": "", "parameter": "(flight)", "baseline": None,
                         "stderr_baseline": None, "current": None, "stderr_current": None, "delta": None,
                         "n_sigma": None, "rel": None, "tol_sigma": tol.sigma, "tol_rel": tol.rel,
                         "status": "flight failed", "error": o.get("error", "")})
            continue
        bp = {_key(r): r for r in b["parameters"]}
        cp = {_key(r): r for r in rec.parameters()}
        order = [k for k in (_key(r) for r in b["parameters"])] + [k for k in cp if k not in bp]
        for k in order:
            rows.append(_row(fid, k, bp.get(k), cp.get(k), tol))
    compared = {r.flight_id for r in records}
    rest = sorted(set(bflights) - compared)
    if rest:
        notes.append(f"baseline flight(s) not compared: {', '.join(rest)}")
    return RegressionReport(rows, notes)


def junit_xml(report: RegressionReport, name: str = "fdtool regress") -> str:
    """JUnit XML: one test suite per flight, one test case per parameter."""
    root = ET.Element("testsuites", name=name, tests=str(len(report.rows)), failures=str(len(report.failures)))
    by_flight: dict[str, list[dict[str, Any]]] = {}
    for r in report.rows:
        by_flight.setdefault(r["flight_id"], []).append(r)
    for fid, rows in by_flight.items():
        fails = [r for r in rows if r["status"] != "pass"]
        suite = ET.SubElement(root, "testsuite", name=f"{name}: {fid}", tests=str(len(rows)),
                              failures=str(len(fails)), errors="0", skipped="0")
        notes = [n for n in report.notes if n.startswith(f"{fid}:")]
        if notes:
            props = ET.SubElement(suite, "properties")
            for n in notes:
                ET.SubElement(props, "property", name="note", value=n)
        for r in rows:
            case = ET.SubElement(suite, "testcase", classname=f"{fid}.{r['model']}.{r['method']}".rstrip("."),
                                 name=r["parameter"], time="0")
            if r["status"] != "pass":
                if r["status"] == "flight failed":
                    msg = f"flight failed: {r.get('error', '')}"
                elif r["status"] in ("missing", "new"):
                    msg = f"parameter {r['status']} (model structure changed)"
                else:
                    msg = (f"moved {r['delta']:.4g} ({r['n_sigma']:.2f} combined σ, {r['rel']:.2%}) from "
                           f"{r['baseline']:.6g} to {r['current']:.6g}; tolerance K={r['tol_sigma']}, R={r['tol_rel']}")
                fl = ET.SubElement(case, "failure", message=msg, type="regression")
                fl.text = json.dumps({k: v for k, v in r.items()}, default=str)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def regress(
    baseline_path: str | Path,
    inputs: Sequence[str | Path],
    tolerances: Tolerances | None = None,
    aircraft: Any = None,
    settings: Any = None,
    out_dir: str | Path | None = None,
    jobs: int = 1,
    command_line: str = "",
) -> RegressionReport:
    """Compare results (or logs, identified first) with a baseline.

    Parameters
    ----------
    baseline_path : path
        Baseline file.
    inputs : sequence of path
        Results folders, or log files (identified with ``aircraft`` and ``settings``
        into ``out_dir``, a temporary folder when None).
    tolerances : Tolerances, optional
    aircraft : AircraftConfig or path, optional
        Needed when logs are given.
    settings : Settings, optional
    out_dir : path, optional
        Where identified logs' results go (kept); a temporary folder otherwise.
    jobs : int
        Worker processes for identifying logs (progress on the ``fdtool.batch`` logger).

    Raises
    ------
    BaselineMismatchError, ReaderError, ConfigError
        Usage and input errors (exit 2).
    """
    import tempfile

    baseline = load_baseline(baseline_path)
    result_dirs = [Path(p) for p in inputs if is_results_dir(p)]
    logs = [Path(p) for p in inputs if not is_results_dir(p)]
    records = load_results(result_dirs) if result_dirs else []
    if logs:
        if aircraft is None:
            raise ConfigError(f"{logs[0]}: a log needs --aircraft CFG to be identified before the comparison")
        from .io import classify_input

        for p in logs:  # before any of them is identified: a link loop, a pipe, a missing file
            classify_input(p)
        from .batch import run_batch
        from .pipeline import error_of

        tmp = None
        if out_dir is None:
            tmp = tempfile.TemporaryDirectory(prefix="fdtool-regress-")
            root = Path(tmp.name)
        else:
            root = Path(out_dir)
        try:
            batch = run_batch(logs, aircraft, settings, root, jobs=jobs, resume=out_dir is not None,
                              campaign=False, command_line=command_line)
            for o in batch.outcomes:
                if o.status == "failed":
                    if o.is_input_error:
                        raise error_of(o)
                    records.append(FlightRecord(o.flight_id, o.to_dict(), pd.DataFrame(), ""))
                else:
                    records.append(_read_flight(Path(o.out_dir)))
        finally:
            if tmp is not None:
                tmp.cleanup()
    return compare(baseline, records, tolerances, where=str(baseline_path))


def write_junit(report: RegressionReport, path: str | Path, overwrite: bool = False) -> Path:
    """Write the JUnit XML of a report atomically (an existing file needs ``overwrite``)."""
    p = Path(path)
    if p.exists() and not overwrite:
        raise FdtoolError(f"{p} exists; use --overwrite to replace it")
    return atomic_write_text(p, junit_xml(report))
