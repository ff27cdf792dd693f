"""The outcome of one flight (:class:`FlightOutcome`) and the provenance it records.

A :class:`FlightOutcome` is frozen and built once, by :func:`fdtool.pipeline.process_flight`,
when the flight is done (or has failed): its timings and warnings are collected during the
run, never patched into it afterwards.  ``outcome.json`` is its :meth:`FlightOutcome.to_dict`.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Iterable, Mapping

from .aircraft import AircraftConfig
from .errors import ConfigError, MappingError, OutputError, OutputExistsError, ReaderError
from .outputs import safe_flight_id
from .verdict import Verdict
from .version import __version__

if TYPE_CHECKING:
    import pandas as pd

#: errors that mean "this input, this command line or this output folder cannot be used"
#: (exit status 2 when every flight failed with one of them)
INPUT_ERRORS = (ReaderError, MappingError, ConfigError, OutputError, OutputExistsError)


def one_line(e: Any) -> str:
    """``str(e)`` on one line (runs of white space, newlines included, become one blank)."""
    return " ".join(str(e).split())


def unique_warnings(items: Iterable[str]) -> tuple[str, ...]:
    """Warnings without repeats, in order.

    A stage's warning usually arrives twice (through ``warnings.warn`` and in its
    result's ``warnings``) with different prefixes; the message after the
    ``"<where>: "`` prefix decides what is a repeat, and the first one is kept.
    """
    seen: dict[str, str] = {}
    for s in items:
        s = " ".join(str(s).split())
        if not s:
            continue
        body = s.split(": ", 1)[1] if ": " in s else s
        if body not in seen:
            seen[body] = s
    return tuple(seen.values())


@dataclass(frozen=True)
class FlightOutcome:
    """What happened to one flight (frozen: built once, when the flight is done).

    Attributes
    ----------
    flight_id : str
        Identifier (the name of the flight's results folder).
    input_path : str
        The log file.
    status : str
        ``"ok"``, ``"failed"`` or ``"skipped"`` (up-to-date results found by a batch).
    error : str
        One-line reason of a failure ("" when ok).
    error_type : str
        Class name of the error (``ReaderError``, ``EstimationError``, ...).
    stage : str
        Stage that failed ("" when ok).
    warnings : tuple of str
        Every "this result may be wrong" message of every stage, in order, without repeats.
    timings : dict
        Wall time per stage, s.
    fdtool_version, settings_hash, input_sha256, aircraft, aircraft_sha256 : str
        Provenance; a batch skips a flight whose previous outcome has the same ones.
    command_line : str
        How the run was started.
    out_dir : str
        The flight's results folder ("" when nothing was written).
    results : tuple of EstimationResult
        Estimates (empty for failed flights and for outcomes read back from disk).
    segments : tuple
        The maneuvers used (and rated).
    compat : object
        :class:`~fdtool.kinematics.CompatibilityResult` or None.
    flight : FlightData
        The analysed (uniform, canonical, corrected) flight, or None.
    summary : dict
        Short facts for reports: duration, rate, channels, maneuver counts...
    last_stage : str
        The last stage the run was asked for (:data:`fdtool.pipeline.STAGES`: ``"maneuvers"``,
        ``"compat"``, ``"estimate"`` or ``"report"``, the whole of ``fdtool identify``).
    verdict : Verdict or None
        ``accepted`` / ``review`` / ``rejected`` for the flight and each model, with the findings
        behind it (:func:`fdtool.verdict.judge`); None for a failed flight.
    """

    flight_id: str
    input_path: str
    status: str
    error: str = ""
    error_type: str = ""
    stage: str = ""
    warnings: tuple[str, ...] = ()
    timings: dict[str, float] = field(default_factory=dict)
    fdtool_version: str = __version__
    settings_hash: str = ""
    input_sha256: str = ""
    aircraft: str = ""
    aircraft_sha256: str = ""
    command_line: str = ""
    out_dir: str = ""
    results: tuple[Any, ...] = ()
    segments: tuple[Any, ...] = ()
    compat: Any = None
    flight: Any = None
    summary: dict[str, Any] = field(default_factory=dict)
    last_stage: str = "report"
    verdict: Any = None

    @property
    def ok(self) -> bool:
        """True unless the flight failed."""
        return self.status != "failed"

    @property
    def verdict_name(self) -> str:
        """The flight's verdict (``accepted``, ``review``, ``rejected``), or its status when it has none."""
        return self.verdict.verdict if self.verdict is not None else self.status

    @property
    def is_input_error(self) -> bool:
        """The failure was the input's fault (unreadable, missing channels, bad config)."""
        return self.status == "failed" and self.error_type in {e.__name__ for e in INPUT_ERRORS}

    def table(self) -> "pd.DataFrame":
        """All estimates as one frame (see :func:`fdtool.report.tables.derivatives_frame`); read back
        from ``derivatives.csv`` for outcomes loaded from disk."""
        from .report.tables import derivatives_frame

        if self.results:
            return derivatives_frame(self.results)
        if self.out_dir and (Path(self.out_dir) / "derivatives.csv").exists():
            import pandas as pd

            return pd.read_csv(Path(self.out_dir) / "derivatives.csv")
        return derivatives_frame(())

    def to_dict(self) -> dict[str, Any]:
        """The content of ``outcome.json`` (JSON-ready; no arrays)."""
        return {
            "flight_id": self.flight_id,
            "input_path": self.input_path,
            "status": self.status,
            "error": self.error,
            "error_type": self.error_type,
            "stage": self.stage,
            "warnings": list(self.warnings),
            "timings_s": {k: round(float(v), 6) for k, v in self.timings.items()},
            "fdtool_version": self.fdtool_version,
            "settings_hash": self.settings_hash,
            "input_sha256": self.input_sha256,
            "aircraft": self.aircraft,
            "aircraft_sha256": self.aircraft_sha256,
            "command_line": self.command_line,
            "out_dir": self.out_dir,
            "summary": self.summary,
            "last_stage": self.last_stage,
            "verdict": self.verdict.to_dict() if self.verdict is not None else None,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "FlightOutcome":
        """Rebuild from ``outcome.json`` (without the in-memory results)."""
        return cls(
            flight_id=str(d.get("flight_id", "")), input_path=str(d.get("input_path", "")),
            status=str(d.get("status", "failed")), error=str(d.get("error", "")),
            error_type=str(d.get("error_type", "")), stage=str(d.get("stage", "")),
            warnings=tuple(d.get("warnings", ())), timings=dict(d.get("timings_s", {})),
            fdtool_version=str(d.get("fdtool_version", "")), settings_hash=str(d.get("settings_hash", "")),
            input_sha256=str(d.get("input_sha256", "")), aircraft=str(d.get("aircraft", "")),
            aircraft_sha256=str(d.get("aircraft_sha256", "")), command_line=str(d.get("command_line", "")),
            out_dir=str(d.get("out_dir", "")), summary=dict(d.get("summary", {})),
            last_stage=str(d.get("last_stage", "report")), verdict=Verdict.from_dict(d.get("verdict")),
        )

    @classmethod
    def load(cls, folder: str | Path) -> "FlightOutcome":
        """Read ``folder/outcome.json``."""
        p = Path(folder) / "outcome.json"
        try:
            d = json.loads(p.read_text())
        except (OSError, ValueError, RecursionError) as e:
            raise ReaderError(f"{p}: cannot read outcome ({one_line(e)[:200]})") from None
        if not isinstance(d, dict):
            raise ReaderError(f"{p}: not a flight outcome (a JSON object expected)")
        try:
            return cls.from_dict(d)
        except (TypeError, ValueError, AttributeError) as e:
            raise ReaderError(f"{p}: not a flight outcome ({one_line(e)[:200]})") from None


def aircraft_hash(aircraft: AircraftConfig) -> str:
    """sha256 (first 16 hex) of the aircraft config's canonical JSON form (not its file path)."""
    blob = json.dumps(aircraft.to_dict(), sort_keys=True, separators=(",", ":"), default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def flight_id_of(path: str | Path | list[Path]) -> str:
    """Flight identifier a path gets before it is read (file name up to the first dot, made safe
    by :func:`fdtool.outputs.safe_flight_id`), the same rule as :attr:`FlightData.flight_id` for
    files without an id of their own; several record files give their ids joined by ``+``."""
    if isinstance(path, (list, tuple)):
        return safe_flight_id("+".join(Path(str(p)).name.split(".")[0] for p in path))
    return safe_flight_id(Path(str(path)).name.split(".")[0])


__all__ = ["FlightOutcome", "INPUT_ERRORS", "aircraft_hash", "flight_id_of", "one_line",
           "unique_warnings"]
