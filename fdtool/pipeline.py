"""The pipeline: the one place where the stages are chained.

``process_flight`` runs, for one log::

    read → apply_mapping → resample → maneuvers → compat (reconstruct, on the maneuvers)
         → estimate (on the corrected flight) → report

and returns a :class:`FlightOutcome`.  Every stage is called through its public
function (docs/interfaces.md); a stage that is not installed or fails gives a
failed outcome with a one-line message naming the stage and the file, never a
made-up result.  ``run_batch`` runs many flights through an executor
(:mod:`fdtool.executors`), one isolated job per flight, resumable.

Outputs of a flight go to ``OUT/<flight_id>/`` through
:func:`fdtool.io.atomic.atomic_directory`: they are written into a temporary
folder and moved into place only when complete, so an interrupted or failed run
leaves nothing half-written.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import time
import traceback
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Iterable, Mapping, Sequence

from .aircraft import AircraftConfig, load_aircraft
from .errors import (ConfigError, EstimationError, FdtoolError, MappingError, OutputError, OutputExistsError,
                     ReaderError, os_error)
from .io.atomic import FolderLock, check_writable
from .outputs import flight_folder, safe_flight_id
from .parallel import Worker
from .settings import Settings
from .version import __version__

if TYPE_CHECKING:
    import pandas as pd

#: canonical channels every analysis needs (rates, specific forces, air data);
#: the controls are checked separately (any of ``CONTROLS`` will do)
REQUIRED_CHANNELS: tuple[str, ...] = ("p", "q", "r", "ax", "ay", "az", "V", "alpha")
#: control channels, at least one of which must be present
CONTROLS: tuple[str, ...] = ("de", "da", "dr", "de_left", "de_right", "da_left", "da_right", "dstab")

ProgressFn = Callable[[str], None]


class PipelineError(FdtoolError):
    """A pipeline stage is unavailable or failed for a flight."""


#: errors that mean "this input, this command line or this output folder cannot be used"
#: (exit status 2 when every flight failed with one of them)
INPUT_ERRORS = (ReaderError, MappingError, ConfigError, OutputError, OutputExistsError)
#: most samples of a flight on the analysis time base (55 h at 100 Hz): more is a broken time
#: column (a 1e30 s stamp) or an absurd rate, and would not fit in memory anyway
MAX_ANALYSIS_SAMPLES = 2e7


@dataclass
class FlightOutcome:
    """What happened to one flight.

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

    @property
    def ok(self) -> bool:
        """True unless the flight failed."""
        return self.status != "failed"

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
        )

    @classmethod
    def load(cls, folder: str | Path) -> "FlightOutcome":
        """Read ``folder/outcome.json``."""
        p = Path(folder) / "outcome.json"
        try:
            d = json.loads(p.read_text())
        except (OSError, ValueError, RecursionError) as e:
            raise ReaderError(f"{p}: cannot read outcome ({_one_line(e)[:200]})") from None
        if not isinstance(d, dict):
            raise ReaderError(f"{p}: not a flight outcome (a JSON object expected)")
        try:
            return cls.from_dict(d)
        except (TypeError, ValueError, AttributeError) as e:
            raise ReaderError(f"{p}: not a flight outcome ({_one_line(e)[:200]})") from None


def aircraft_hash(aircraft: AircraftConfig) -> str:
    """sha256 (first 16 hex) of the aircraft config's canonical JSON form (not its file path)."""
    blob = json.dumps(aircraft.to_dict(), sort_keys=True, separators=(",", ":"), default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def file_sha256(path: str | Path) -> str:
    """sha256 of a file (``fdtool.io.sha256_file`` when the I/O package provides it)."""
    try:
        from .io import sha256_file

        return sha256_file(path)
    except ImportError:  # pragma: no cover - the I/O package is part of fdtool
        h = hashlib.sha256()
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
        return h.hexdigest()


def flight_id_of(path: str | Path) -> str:
    """Flight identifier a path gets before it is read (file name up to the first dot, made safe
    by :func:`fdtool.outputs.safe_flight_id`), the same rule as :attr:`FlightData.flight_id` for
    files without an id of their own."""
    return safe_flight_id(Path(str(path)).name.split(".")[0])


def _stage(name: str, module: str, attr: str) -> Callable[..., Any]:
    """The public function of a stage, or a clear error when the stage is not available."""
    import importlib

    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as e:
        raise PipelineError(f"stage {name!r} is not available ({module}.{attr}: {e})") from None


def _uniq(items: Iterable[str]) -> tuple[str, ...]:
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


def _analysis_rate(flight: Any, settings: Settings, names: Sequence[str]) -> float:
    """The analysis rate, Hz: the setting, or the fastest required channel's rate capped at ``max_rate_hz``."""
    rs = settings.resample
    if rs.rate_hz and rs.rate_hz > 0:
        return float(rs.rate_hz)
    rates = [flight[n].rate_hz for n in names if n in flight and flight[n].samples > 1]
    rates = [r for r in rates if r and r == r]
    if not rates:
        raise MappingError(f"{flight.meta.get('path', flight.flight_id)}: cannot tell the sample rate of the channels")
    # round to 1e-6 Hz so jitter of logged stamps does not change the grid from run to run
    return float(round(min(max(rates), rs.max_rate_hz), 6))


#: scale factors outside this range are not instrument errors but a failed reconstruction
#: (an air-data scale error of more than about 20 % would be seen on the ground)
SCALE_PLAUSIBLE = (0.8, 1.25)


def merge_ranges(segments: Sequence[Any]) -> list[tuple[float, float]]:
    """Time ranges (s) of the segments with overlaps merged, in time order.

    A multi-axis maneuver is found once per axis; fitting its time range twice
    would double-count the data in the compatibility fit.
    """
    ranges = sorted((float(s.t_start), float(s.t_end)) for s in segments)
    out: list[tuple[float, float]] = []
    for a, b in ranges:
        if out and a <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], b))
        else:
            out.append((a, b))
    return out


_RATING_ORDER = {"good": 0, "usable": 1, "poor": 2}


def compat_segments(segments: Sequence[Any], max_segments: int) -> list[Any]:
    """The maneuvers the compatibility fit uses: at most ``max_segments`` (0 = all).

    The best rated first (then the higher signal-to-noise ratio), returned in time
    order; ties keep the earlier maneuver, so the choice is reproducible.
    """
    segs = list(segments)
    if max_segments <= 0 or len(segs) <= max_segments:
        return segs

    def key(i_s: tuple[int, Any]) -> tuple[int, float, int]:
        i, s = i_s
        snr = float(getattr(s, "snr", 0.0) or 0.0)
        return (_RATING_ORDER.get(getattr(s, "rating", "usable"), 1), -snr, i)

    best = sorted(enumerate(segs), key=key)[:max_segments]
    return [s for _, s in sorted(best, key=lambda i_s: i_s[0])]


def implausible_corrections(compat: Any) -> list[str]:
    """Estimated scale factors of a compatibility result outside :data:`SCALE_PLAUSIBLE` ("alpha_scale = 0.33")."""
    tab = getattr(compat, "table", None)
    if tab is None or not hasattr(tab, "iterrows"):
        return []
    bad = []
    for _, row in tab.iterrows():
        name = str(row.get("parameter", ""))
        try:
            v = float(row.get("value"))
        except (TypeError, ValueError):
            continue
        if name.endswith("_scale") and v == v and not SCALE_PLAUSIBLE[0] <= v <= SCALE_PLAUSIBLE[1]:
            bad.append(f"{name} = {v:.3g}")
    return bad


def _load_truth(path: Path) -> dict | None:
    """The simulator's ``<log>.truth.json`` beside the log, when there is one."""
    p = Path(str(path) + ".truth.json")
    if not p.exists():
        return None
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return None


def process_flight(
    path: str | Path,
    aircraft: AircraftConfig | str | Path,
    settings: Settings | None = None,
    out_dir: str | Path | None = None,
    *,
    overwrite: bool = False,
    command_line: str = "",
    progress: ProgressFn | None = None,
) -> FlightOutcome:
    """Identify one flight: every stage, then (when ``out_dir`` is given) the outputs.

    Parameters
    ----------
    path : str or Path
        Log file (any format :func:`fdtool.read` knows).
    aircraft : AircraftConfig or path
        Aircraft config (geometry, mass, channel map).
    settings : Settings, optional
        Analysis settings (defaults when None).  Manual maneuvers are
        ``settings.maneuvers.segments``; methods ``settings.estimation.methods``.
    out_dir : str or Path, optional
        Results root; the flight's outputs go to ``out_dir/<flight_id>/``.  Nothing is
        written when None (the Python API's default).
    overwrite : bool
        Replace an existing ``out_dir/<flight_id>/``; otherwise the flight fails
        with a message saying so before any analysis.
    command_line : str
        Recorded in ``outcome.json``.
    progress : callable, optional
        Called with short messages ("f4_doublets: estimating") as stages start.

    Returns
    -------
    FlightOutcome
        ``status`` ``"ok"`` or ``"failed"`` (with ``error``, ``error_type`` and
        ``stage``); a failure never raises, so a batch goes on with other flights.
    """
    # One BLAS thread: the flight's matrices are small (multithreading them gained nothing,
    # measured), and the other core is busy with this flight's forked workers or, in a
    # batch, another flight; OpenBLAS threads competing with those for the cores made the
    # least-squares fits three times slower.
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _process_flight(path, aircraft, settings, out_dir, overwrite, command_line, progress)


def _process_flight(path: str | Path, aircraft: AircraftConfig | str | Path, settings: Settings | None,
                    out_dir: str | Path | None, overwrite: bool, command_line: str,
                    progress: ProgressFn | None) -> FlightOutcome:
    """:func:`process_flight` (its BLAS thread limit set)."""
    settings = settings or Settings()
    path = Path(path)
    fid = flight_id_of(path)
    out = FlightOutcome(flight_id=fid, input_path=str(path), status="failed",
                        settings_hash=settings.hash(), command_line=command_line)
    collected: list[str] = []
    stage = "setup"

    def say(msg: str) -> None:
        if progress is not None:
            progress(f"{out.flight_id}: {msg}")

    def timed(name: str, fn: Callable[..., Any], *a: Any, **kw: Any) -> Any:
        nonlocal stage
        stage = name
        say(name)
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                return fn(*a, **kw)
            finally:
                out.timings[name] = out.timings.get(name, 0.0) + time.perf_counter() - t0
                collected.extend(_prefixed(name, w.message) for w in caught)

    def need(name: str, module: str, attr: str) -> Callable[..., Any]:
        nonlocal stage
        stage = name
        return _stage(name, module, attr)

    t_all = time.perf_counter()
    early: Any = None  # the flight's figures, once started
    histories: Any = None  # the worker computing the estimate histories, once started
    history_keys: list[tuple[str, str]] = []
    lock: Any = None  # the lock of the flight's results folder, held from the read to the publication
    try:
        settings.validate()
        ac = timed("aircraft", load_aircraft, aircraft)
        out.aircraft = ac.name
        out.aircraft_sha256 = aircraft_hash(ac)
        from .io import input_sha256

        # what the input is (file, folder of topic files, glob) is settled before it is hashed or
        # read: a named pipe or a device would hang both
        out.input_sha256 = timed("input", input_sha256, path)
        read = need("read", "fdtool.io", "read")
        raw = timed("read", read, path)
        # the id may come from inside the file: it becomes a folder name only once made safe
        out.flight_id = safe_flight_id(raw.flight_id or fid)
        dest = None
        if out_dir is not None:
            stage = "output"
            check_writable(out_dir)  # a read-only or full disk is found now, not after the analysis
            dest = flight_folder(out_dir, out.flight_id)
            # taken before the analysis, so that a second run of the same flight into the same
            # folder fails now (not after its analysis) and can never replace this one's results
            lock = FolderLock(dest).acquire()
            if os.path.lexists(dest) and not overwrite:
                raise OutputExistsError(f"{dest} exists; use --overwrite to replace it")

        from .channels import apply_mapping

        mapped = timed("mapping", apply_mapping, raw, ac, required=REQUIRED_CHANNELS)
        if not any(c in mapped for c in CONTROLS):
            raise MappingError(f"{path}: no control channel found (need one of {', '.join(CONTROLS)}; "
                               f"map it under [channels.<name>] in the aircraft config)")
        rate = _analysis_rate(mapped, settings, REQUIRED_CHANNELS)
        n_samples = float(mapped.duration) * rate
        if not n_samples <= MAX_ANALYSIS_SAMPLES:
            raise ReaderError(f"{path}: {mapped.duration:.6g} s at {rate:g} Hz is {n_samples:.3g} samples, more than "
                              f"the {MAX_ANALYSIS_SAMPLES:.0e} an analysis takes; check the log's time column "
                              f"(a bad time stamp?) or lower resample.rate_hz")
        flight = timed("resample", mapped.resample, rate, method=settings.resample.method,
                       band_hz=settings.resample.band_hz)
        # the log as read and as mapped are not needed any more: free them (an hour at 100 Hz is
        # gigabytes, and the report's forked workers would carry them)
        logged = _Logged(meta=dict(raw.meta), n_channels=len(raw))
        del raw, mapped

        # maneuvers first, then data compatibility on them: the kinematic fit needs the excitation
        # the maneuvers give (instrument errors are not identifiable from trim), its cost grows with
        # the data fitted, and each maneuver gets its own initial state (no drift over trim periods)
        if settings.maneuvers.segments:
            manual = need("maneuvers", "fdtool.maneuvers", "manual_segments")
            segments = list(timed("maneuvers", manual, list(settings.maneuvers.segments), flight, ac,
                                  settings.maneuvers))
            usable = segments
        else:
            detect = need("maneuvers", "fdtool.maneuvers", "detect_maneuvers")
            segments = list(timed("maneuvers", detect, flight, ac, settings.maneuvers))
            usable = [s for s in segments if getattr(s, "rating", "usable") != "poor"]
        out.segments = tuple(segments)
        if not usable:
            raise EstimationError(
                f"{path}: no usable maneuver found ({len(segments)} segment(s), all rated poor); "
                f"give maneuvers with --segment START:END or check [maneuvers] settings")

        compat = None
        if settings.compat.enabled:
            reconstruct = need("compat", "fdtool.kinematics", "reconstruct")
            fit_on = compat_segments(usable, settings.compat.max_segments)
            if len(fit_on) < len(usable):
                collected.append(f"compat: fitted on the {len(fit_on)} best of {len(usable)} usable maneuvers "
                                 f"(compat.max_segments)")
            compat = timed("compat", reconstruct, flight, ac, settings.compat, segments=merge_ranges(fit_on))
            collected.extend(_prefixed("compat", w) for w in getattr(compat, "warnings", ()))
            implausible = implausible_corrections(compat)
            if implausible:
                collected.append(
                    f"compat: corrections not applied: {', '.join(implausible)} outside "
                    f"[{SCALE_PLAUSIBLE[0]:g}, {SCALE_PLAUSIBLE[1]:g}]; the kinematic model does not explain "
                    f"the air data (turbulence, wind, or a wrong sensor position?) - check compat.json")
            elif settings.compat.apply and getattr(compat, "corrected", None) is not None:
                flight = compat.corrected

        if dest is not None and settings.report.figures:
            # the flight's own figures need no estimate: a forked worker draws them on the other core
            # while this one estimates (fdtool.parallel; drawn later, here, where forking is not safe)
            from .report.figures import start_flight_figures

            early = start_flight_figures(flight, segments, compat, settings.report.dpi)
            # and each fd fit's estimate history starts on the other core as soon as the fit
            # is done, while the next model is fitted (a forked worker that has the flight)
            histories = Worker(functools.partial(_history_job, flight, ac, settings))

        def fitted(r: Any) -> None:
            if histories is not None and r.has_history:
                histories.submit(r)
                history_keys.append((r.model, r.method))

        estimate = need("estimation", "fdtool.estimation", "estimate")
        results = list(timed("estimation", estimate, flight, ac, usable, settings.estimation, on_result=fitted))
        if not results:
            raise EstimationError(f"{path}: the estimator returned no model for the {len(usable)} maneuver(s)")
        out.results = tuple(results)
        for r in results:
            collected.extend(f"{r.model} ({r.method}): {w}" for w in r.warnings)
        out.compat = compat
        out.flight = flight
        out.summary = _summary(logged, flight, ac, segments, usable, results, rate)
        out.status = "ok"
        out.warnings = _uniq(collected)

        if dest is not None:
            stage = "report"
            say("writing report")
            t0 = time.perf_counter()
            from .io.atomic import atomic_directory
            from .report import write_flight_outputs

            with atomic_directory(dest, overwrite=overwrite, lock=lock) as tmp:
                out.out_dir = str(dest)
                out.timings["total"] = time.perf_counter() - t_all
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    # the estimate histories, computed during estimation, are drawn once they are
                    # all done; the other figures start at once
                    done: dict[tuple[str, str], tuple[Any, Any]] = {}

                    def histories_ready() -> None:
                        nonlocal histories
                        if histories is not None:
                            done.update(zip(history_keys, histories.results()))
                            histories = None

                    write_flight_outputs(out, tmp, settings=settings, aircraft=ac, truth=_load_truth(path),
                                         report_started=t0,
                                         history=functools.partial(_history_of, done, flight, ac, settings),
                                         early=early, histories_ready=histories_ready)
                early = None
                extra = [f"report: {w.message}" for w in caught]
                if extra:
                    # figure-level problems are recorded but do not fail the flight
                    out.warnings = _uniq(list(out.warnings) + extra)
                    from .report import write_outcome

                    write_outcome(out, tmp)
    except (FdtoolError, OSError) as e:
        if early is not None:
            early.cancel()
        if histories is not None:
            histories.cancel()
        if isinstance(e, OSError) and not isinstance(e, FdtoolError):
            # the disk, not the analysis: writing the results (full, read-only) or reading the log
            e = (OutputError if stage in ("output", "report") else ReaderError)(os_error(e, str(path)))
        out.status, out.error, out.error_type, out.stage = "failed", _one_line(e), type(e).__name__, stage
        out.warnings = _uniq(collected)
        out.out_dir, out.results = "", ()
    except Exception as e:  # a bug in a stage: isolate it to this flight, but say it is one
        if early is not None:
            early.cancel()
        if histories is not None:
            histories.cancel()
        tb = traceback.extract_tb(e.__traceback__)
        where = f" at {Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else ""
        out.status, out.error_type, out.stage = "failed", type(e).__name__, stage
        out.error = _one_line(f"internal error in stage {stage!r}{where}: {type(e).__name__}: {e}")
        out.warnings = _uniq(collected)
        out.out_dir, out.results = "", ()
    finally:
        if lock is not None:
            lock.release()
    out.timings["total"] = time.perf_counter() - t_all
    return out


#: samples between updates of the recursive estimate histories (0.25 s at 100 Hz), at least
HISTORY_UPDATE_EVERY = 25
#: most updates of one history (a plot shows no more; each update is one small least-squares solve)
HISTORY_MAX_UPDATES = 60
#: longest span of a history, s from the first maneuver: on long flights the estimates have long
#: settled by then, and the cost of every update grows with the record
HISTORY_MAX_SPAN_S = 300.0


def history_span(result: Any) -> tuple[float, float]:
    """Span (s) of a result's estimate history: from its first maneuver to its last, at most
    :data:`HISTORY_MAX_SPAN_S`."""
    t0 = min(float(s[0]) for s in result.segments)
    return t0, min(max(float(s[1]) for s in result.segments), t0 + HISTORY_MAX_SPAN_S)


def estimate_history(flight: Any, aircraft: AircraftConfig, result: Any, settings: Settings) -> Any:
    """Recursive frequency-domain estimate history (seed 000 eqs. 13-14) of one ``fd`` result.

    The recursive Fourier transform runs over :func:`history_span` (one continuous
    record: each maneuver adds its information as it comes, as in the seed) with
    the result's regressors and frequencies, updated at most :data:`HISTORY_MAX_UPDATES`
    times.

    Returns
    -------
    fdtool.estimation.recursive.EstimateHistory

    Raises
    ------
    FdtoolError
        The result is not a frequency-domain fit, or the record cannot be transformed.
    """
    import numpy as np

    from .estimation import api as est_api
    from .estimation.coefficients import preprocessing_options, segment_coefficients
    from .estimation.models import regressor_signal, resolve_models
    from .estimation.recursive import recursive_fd

    if not result.has_history:
        raise EstimationError(f"{result.model} ({result.method}): no frequency-domain fit to follow")
    es = settings.estimation
    spec = resolve_models((result.model,), aircraft.extra)[0]
    data = segment_coefficients(flight, aircraft, [history_span(result)], **preprocessing_options(es))[0]
    X = np.column_stack([regressor_signal(spec, g, data) for g in result.regressors])
    y, ydot = est_api._fd_output(spec, data)
    freqs = np.arange(es.freq_min_hz, es.freq_max_hz + 0.5 * es.freq_step_hz, es.freq_step_hz)
    freqs = freqs[(freqs > 0) & (freqs < 0.5 / data.dt)]
    every = max(HISTORY_UPDATE_EVERY, int(np.ceil(X.shape[0] / HISTORY_MAX_UPDATES)))
    return recursive_fd(X, y, data.dt, freqs, list(result.table.names), update_every=every, y_dot_of=ydot,
                        model=result.model, units=list(result.table.units), confidence=es.confidence,
                        cov_type=es.cov_type, t0=float(data.time[0]))


def _history_job(flight: Any, aircraft: AircraftConfig, settings: Settings, result: Any) -> tuple[Any, Any]:
    """:func:`estimate_history` for the report, as ``(history, None)`` or ``(None, error)``.

    Its warnings are not the flight's (the batch fits already gave theirs), as for every
    figure job; an error becomes the history figure's "could not be drawn" warning.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return estimate_history(flight, aircraft, result, settings), None
        except FdtoolError as e:  # reported with the figure, never a failed flight
            return None, e
        except Exception as e:  # the same, as an error that surely crosses the process boundary
            return None, FdtoolError(f"{type(e).__name__}: {e}")


def _history_of(done: Mapping[tuple[str, str], tuple[Any, Any]], flight: Any, aircraft: AircraftConfig,
                settings: Settings, result: Any) -> Any:
    """The history of ``result`` computed during estimation (``done``), else computed now."""
    hist, err = done.get((result.model, result.method)) or _history_job(flight, aircraft, settings, result)
    if err is not None:
        raise err
    return hist


def estimate_histories(flight: Any, aircraft: AircraftConfig, results: Sequence[Any],
                       settings: Settings) -> tuple[list[Any], list[str]]:
    """:func:`estimate_history` of every ``fd`` result, put in its ``extra["history"]`` (for notebooks;
    the report computes them while drawing their figures).

    A history that cannot be computed is a note, never an error (the batch estimates
    stand on their own).

    Returns
    -------
    (list of EstimationResult, list of str)
        The results (copies with histories) and the notes.
    """
    out, notes = [], []
    for r in results:
        if not r.has_history:
            out.append(r)
            continue
        try:
            hist = estimate_history(flight, aircraft, r, settings)
            out.append(dataclasses.replace(r, extra={**dict(r.extra), "history": hist,
                                                     "history_segment": history_span(r)}))
        except Exception as e:  # a missing piece of the estimation package or a too-short maneuver
            notes.append(f"{r.model} (fd): estimate history not computed ({type(e).__name__}: {_one_line(e)})")
            out.append(r)
    return out, notes


def _prefixed(stage: str, message: Any) -> str:
    """``"<stage>: <message>"``, without doubling a prefix the message already has."""
    m = " ".join(str(message).split())
    return m if m.startswith(f"{stage}:") else f"{stage}: {m}"


def _one_line(e: Any) -> str:
    return " ".join(str(e).split())


@dataclass(frozen=True)
class _Logged:
    """What the summary needs of the log as read."""

    meta: dict[str, Any]
    n_channels: int


def _summary(raw: _Logged, flight: Any, ac: AircraftConfig, segments: Sequence[Any], usable: Sequence[Any],
             results: Sequence[Any], rate: float) -> dict[str, Any]:
    """Short facts about the flight for the report and the campaign summary."""
    import numpy as np

    s: dict[str, Any] = {
        "format": raw.meta.get("format", ""),
        "duration_s": float(flight.duration),
        "rate_hz": float(rate),
        "samples": int(flight.time.size),
        "channels_logged": raw.n_channels,
        "channels": sorted(flight.names),
        "maneuvers": len(segments),
        "maneuvers_used": len(usable),
        "models": [f"{r.model} ({r.method})" for r in results],
        "start_time_ns": raw.meta.get("start_time_ns"),
    }
    # mean flight condition over the maneuvers used: what campaign plots put on the x axis
    t = flight.time  # once: the property checks the time base on every access
    mask = np.zeros(t.size, dtype=bool)
    for seg in usable:
        mask[np.searchsorted(t, seg.t_start, side="left"):np.searchsorted(t, seg.t_end, side="right")] = True
    if not mask.any():
        mask[:] = True
    cond = {}
    for name, key, k in (("V", "V_mps", 1.0), ("alpha", "alpha_deg", 180.0 / np.pi), ("h", "altitude_m", 1.0),
                         ("mach", "mach", 1.0), ("qbar", "qbar_pa", 1.0)):
        if name in flight:
            cond[key] = float(np.mean(flight.values(name)[mask]) * k)
    s["condition"] = cond
    return s


def identify(
    path: str | Path,
    aircraft: AircraftConfig | str | Path,
    settings: Settings | str | Path | None = None,
    out_dir: str | Path | None = None,
    *,
    overwrite: bool = False,
    **overrides: Any,
) -> FlightOutcome:
    """Identify one flight from Python (notebooks): the ``fdtool identify`` pipeline.

    Parameters
    ----------
    path : str or Path
        Log file.
    aircraft : AircraftConfig or path
        Aircraft config.
    settings : Settings or path to a TOML file, optional
        Analysis settings (defaults when None).
    out_dir : str or Path, optional
        Write the outputs to ``out_dir/<flight_id>/`` as the CLI does.
    overwrite : bool
        Replace existing outputs.
    **overrides
        Settings overrides with ``__`` for the dot: ``estimation__methods=("ee",)``.

    Returns
    -------
    FlightOutcome
        With ``results`` (EstimationResult per model and method), ``segments``,
        ``compat`` and the analysed ``flight``.

    Raises
    ------
    FdtoolError
        The flight failed (the outcome's one-line error, with its original class).
    """
    ov = {k.replace("__", "."): v for k, v in overrides.items()}
    if not isinstance(settings, Settings):
        settings = Settings.from_toml(settings, ov)
    elif ov:
        settings = Settings.from_dict(settings.to_dict(), overrides=ov)
    out = process_flight(path, aircraft, settings, out_dir, overwrite=overwrite,
                         command_line=f"fdtool.identify({str(path)!r})")
    if not out.ok:
        import fdtool.errors as errs

        cls = getattr(errs, out.error_type, None)
        if not (isinstance(cls, type) and issubclass(cls, FdtoolError)):
            cls = PipelineError
        raise cls(out.error)
    return out


#: names that live in :mod:`fdtool.batch` (many flights), importable from here as before
_BATCH_NAMES = ("BatchResult", "exit_code", "run_batch", "STAGE_MODULES")


def __getattr__(name: str) -> Any:
    if name in _BATCH_NAMES:  # imported on use: fdtool.batch imports this module
        from . import batch

        return getattr(batch, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
