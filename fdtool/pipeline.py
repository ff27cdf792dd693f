"""The pipeline: the one place where the stages are chained.

:func:`process_flight` runs, for one log, the stages in this order::

    read → map, check controls, choose the analysis rate, resample   (prepare_flight)
         → maneuvers (detected, or the manual ranges)                (find_maneuvers)
         → compat (kinematic reconstruction on the maneuvers)        (check_compatibility)
         → estimate (on the corrected flight)                        (fdtool.estimation.estimate)
         → report (tables, figures, report.html; outcome.json)       (fdtool.report)

and returns a frozen :class:`~fdtool.outcome.FlightOutcome`.  ``fdtool maneuvers``,
``fdtool compat`` and ``fdtool estimate`` run this same chain and stop after their
stage (``stop_after``); ``fdtool identify`` and ``fdtool batch`` run all of it, so the
same flight and settings give the same numbers from every command.  A stage that fails
gives a failed outcome with a one-line message naming the stage and the file, never a
made-up result.  Progress and diagnostics go to the ``fdtool`` loggers (the CLI shows
them through a :mod:`logging` handler).

Outputs of a flight go to ``OUT/<flight_id>/`` (or the exact folder ``dest``) through
:func:`fdtool.atomic.atomic_directory`: they are written into a temporary folder
and moved into place only when complete, so an interrupted or failed run leaves
nothing half-written.  Many flights: :func:`fdtool.batch.run_batch`.
"""

from __future__ import annotations

import contextlib
import logging
import os
import time
import traceback
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, Sequence

from .aircraft import AircraftConfig, load_aircraft
from .channels import apply_mapping
from .errors import (EstimationError, FdtoolError, MappingError, NoUsableManeuverError, OutputError,
                     OutputExistsError, ReaderError, os_error)
from .estimation import estimate
from .estimation.api import check_settings as check_estimation_settings
from .estimation.history import estimate_history  # noqa: F401 - fdtool.pipeline.estimate_history, as before
from .flight import FlightData
from .io import input_sha256, read, read_records
from .io.records import record_ranges
from .atomic import FolderLock, atomic_directory, check_writable
from .kinematics import reconstruct
from .maneuvers import detect_maneuvers, manual_segments
from .outcome import INPUT_ERRORS, FlightOutcome, aircraft_hash, flight_id_of, one_line, unique_warnings
from .outputs import flight_folder, safe_flight_id
from .settings import Settings
from .kinematics.reconstruct import INPUTS as COMPAT_INPUTS
from .requirements import derivation_groups, required_channels, wanted_channels
from .verdict import failure_verdict, judge
from .vocabulary import CONTROLS, REQUIRED_CHANNELS, Segment

log = logging.getLogger(__name__)

#: the stages a run can stop after, in order (``fdtool maneuvers``, ``compat``, ``estimate``, ``identify``)
STAGES: tuple[str, ...] = ("maneuvers", "compat", "estimate", "report")

#: most samples of a flight on the analysis time base (55 h at 100 Hz): more is a broken time
#: column (a 1e30 s stamp) or an absurd rate, and would not fit in memory anyway
MAX_ANALYSIS_SAMPLES = 2e7

#: scale factors outside this range are not instrument errors but a failed reconstruction
#: (an air-data scale error of more than about 20 % would be seen on the ground)
SCALE_PLAUSIBLE = (0.8, 1.25)

_RATING_ORDER = {"good": 0, "usable": 1, "poor": 2}

def stage_channels(stop_after: str, aircraft: AircraftConfig, settings: Settings) -> dict[str, tuple[str, ...]]:
    """The channels a run up to ``stop_after`` needs, each with what needs it
    (:func:`fdtool.requirements.required_channels`), except that

    * a run whose methods are all model-based (``oe``, ``fdoe``, ``tf``) needs only what its dynamic
      model reads, which the fit checks naming the channel (an HFB-320 longitudinal log has no ``p``);
    * an estimate whose named models are all state-space rows needs only the channels of those rows
      (a simulated short-period record of w, q, δe and a_z has no airspeed or lateral channels).
    """
    from .estimation.model_api import MODEL_METHODS

    if stop_after not in ("estimate", "report"):
        return required_channels(aircraft, settings, stop_after)
    if all(m in MODEL_METHODS for m in settings.estimation.methods):
        return {}
    from .estimation.models import resolve_models, state_row_channels

    try:
        specs = resolve_models(settings.estimation.models, aircraft.extra, (), aircraft.path or aircraft.name)
    except FdtoolError:
        specs = []  # the estimate stage reports the bad model with its own message
    explicit = bool(settings.estimation.models) or bool((aircraft.extra or {}).get("models"))
    if not explicit or not specs or any(sp.form != "state_space" for sp in specs):
        try:
            return required_channels(aircraft, settings, stop_after)
        except FdtoolError:
            return required_channels(aircraft, settings, "compat") if settings.compat.enabled else {}
    need: dict[str, tuple[str, ...]] = {}
    for sp in specs:
        for c in state_row_channels(sp):
            need.setdefault(c, (f"model {sp.name} (state-space row)",))
    return need


class PipelineError(FdtoolError):
    """A pipeline stage failed for a flight (the class :func:`identify` raises for an unknown error type)."""


# -- the stages' glue: what the pipeline adds between the stages' public functions --------------

def analysis_rate(flight: FlightData, settings: Settings) -> float:
    """The analysis rate, Hz, chosen here only: ``resample.rate_hz``, or the fastest rate of the
    :data:`~fdtool.vocabulary.REQUIRED_CHANNELS` (of every channel when the flight has none of them)
    capped at ``resample.max_rate_hz``, so that every command picks the same rate for a flight.

    Raises
    ------
    MappingError
        No channel has two samples or more.
    """
    rs = settings.resample
    if rs.rate_hz and rs.rate_hz > 0:
        return float(rs.rate_hz)
    names = [n for n in REQUIRED_CHANNELS if n in flight] or list(flight.names)
    rates = [flight[n].rate_hz for n in names if flight[n].samples > 1]
    rates = [r for r in rates if r and r == r]
    if not rates:
        raise MappingError(f"{flight.meta.get('path', flight.flight_id)}: cannot tell the sample rate of the channels")
    # round to 1e-6 Hz so jitter of logged stamps does not change the grid from run to run
    return float(round(min(max(rates), rs.max_rate_hz), 6))


def check_controls(flight: FlightData, where: str | Path) -> None:
    """The controls are checked here only: at least one of :data:`~fdtool.vocabulary.CONTROLS`.

    Raises
    ------
    MappingError
        No control channel after mapping (naming the file and how to map one).
    """
    if not any(c in flight for c in CONTROLS):
        raise MappingError(f"{where}: no control channel found (need one of {', '.join(CONTROLS)}; "
                           f"map it under [channels.<name>] in the aircraft config)")


def merge_ranges(segments: Sequence[Segment]) -> list[tuple[float, float]]:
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


def compat_segments(segments: Sequence[Segment], max_segments: int) -> list[Segment]:
    """The maneuvers the compatibility fit uses: at most ``max_segments`` (0 = all).

    The best rated first (then the higher signal-to-noise ratio), returned in time
    order; ties keep the earlier maneuver, so the choice is reproducible.
    """
    segs = list(segments)
    if max_segments <= 0 or len(segs) <= max_segments:
        return segs

    def key(i_s: tuple[int, Segment]) -> tuple[int, float, int]:
        i, s = i_s
        return (_RATING_ORDER.get(s.rating, 1), -float(s.snr or 0.0), i)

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


# -- one flight --------------------------------------------------------------------------

class _Record:
    """What a run collects while its stages run: the current stage, timings and warnings.

    Collected here and put into the :class:`FlightOutcome` once, at the end.
    """

    def __init__(self, flight_id: str) -> None:
        self.flight_id = flight_id
        self.stage = "setup"
        self.timings: dict[str, float] = {}
        self.warnings: list[str] = []
        self._seen: set[str] = set()

    @contextlib.contextmanager
    def step(self, name: str) -> Iterator[None]:
        """Run one stage: log it, time it, keep its warnings (prefixed with its name)."""
        self.stage = name
        log.info("%s: %s", self.flight_id, name)
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                yield
            finally:
                self.timings[name] = self.timings.get(name, 0.0) + time.perf_counter() - t0
                self.add(_prefixed(name, w.message) for w in caught)

    def note(self, stage: str, message: str) -> None:
        """A warning of ``stage`` that did not come through :mod:`warnings`."""
        self.add([_prefixed(stage, message)])

    def add(self, messages: Iterable[str]) -> None:
        """Keep warnings and log each new one as it occurs (the CLI shows them while the flight runs)."""
        for m in messages:
            # the same warning often arrives twice with different prefixes (warnings.warn and a
            # result's warnings): shown once, by the rule of unique_warnings
            body = m.split(": ", 1)[1] if ": " in m else m
            if body not in self._seen:
                self._seen.add(body)
                log.warning("%s: %s", self.flight_id, m)
            self.warnings.append(m)


@dataclass(frozen=True)
class _Logged:
    """What the summary needs of the log as read."""

    meta: dict[str, Any]
    n_channels: int


def process_flight(
    path: str | Path,
    aircraft: AircraftConfig | str | Path,
    settings: Settings | None = None,
    out_dir: str | Path | None = None,
    *,
    overwrite: bool = False,
    command_line: str = "",
    stop_after: str = "report",
    dest: str | Path | None = None,
) -> FlightOutcome:
    """Analyse one flight: every stage up to ``stop_after``, then (with ``out_dir`` or ``dest``) its outputs.

    Parameters
    ----------
    path : str or Path, or a list of them
        Log file (any format :func:`fdtool.read` knows), folder or glob of one flight; or
        several files analysed together, each its own record (:func:`fdtool.io.read_records`;
        each record is then one segment unless ``settings.maneuvers.segments`` says otherwise).
    aircraft : AircraftConfig or path
        Aircraft config (geometry, mass, channel map).
    settings : Settings, optional
        Analysis settings (defaults when None).  Manual maneuvers are
        ``settings.maneuvers.segments``; methods ``settings.estimation.methods``.
    out_dir : str or Path, optional
        Results root; the flight's outputs go to ``out_dir/<flight_id>/``.  Nothing is
        written when neither this nor ``dest`` is given (the Python API's default).
    overwrite : bool
        Replace an existing results folder; otherwise the flight fails with a message
        saying so before any analysis.
    command_line : str
        Recorded in ``outcome.json``.
    stop_after : {"maneuvers", "compat", "estimate", "report"}
        The last stage (:data:`STAGES`); the outputs are those of the stages run
        (:data:`fdtool.report.STAGE_FILES`).  ``"compat"`` runs the compatibility
        check even when ``compat.enabled`` is false.
    dest : str or Path, optional
        The exact results folder (the stage commands' ``--out``), instead of
        ``out_dir/<flight_id>/``.

    Returns
    -------
    FlightOutcome
        ``status`` ``"ok"`` or ``"failed"`` (with ``error``, ``error_type`` and
        ``stage``); a failure never raises, so a batch goes on with other flights.
    """
    if stop_after not in STAGES:
        raise ValueError(f"stop_after must be one of {STAGES}, got {stop_after!r}")
    # One BLAS thread: the flight's matrices are small (multithreading them gained nothing,
    # measured), and the other core is busy with this flight's forked workers or, in a
    # batch, another flight; OpenBLAS threads competing with those for the cores made the
    # least-squares fits three times slower.
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        if isinstance(path, (list, tuple)):
            paths = [Path(p) for p in path]
            if len(paths) == 1:
                path = paths[0]
            else:
                return _process_flight(paths[0], aircraft, settings or Settings(), out_dir, dest, overwrite,
                                       command_line, stop_after, records=paths)
        return _process_flight(Path(path), aircraft, settings or Settings(), out_dir, dest, overwrite,
                               command_line, stop_after)


def _process_flight(path: Path, aircraft: AircraftConfig | str | Path, settings: Settings,
                    out_dir: str | Path | None, dest: str | Path | None, overwrite: bool, command_line: str,
                    stop_after: str, records: Sequence[Path] = ()) -> FlightOutcome:
    """:func:`process_flight` (its BLAS thread limit set): the stages, one after the other."""
    from .report import write_flight_outputs, write_outcome
    from .report.schedule import FlightJobs
    from .report.truth import load_truth

    rec = _Record(flight_id_of(path))
    name = _input_name(list(records) if records else path)  # the input as the messages name it
    t_all = time.perf_counter()
    upto = STAGES.index(stop_after)
    prov: dict[str, Any] = {"settings_hash": settings.hash()}
    jobs: FlightJobs | None = None
    lock: FolderLock | None = None
    segments: list[Segment] = []
    try:
        settings.validate()
        if upto >= STAGES.index("estimate"):
            # a bad [estimation] choice (oe without its model...) is refused before the log is read
            # and before any stage's warnings
            check_estimation_settings(settings.estimation)
        with rec.step("aircraft"):
            ac = load_aircraft(aircraft)
        prov.update(aircraft=ac.name, aircraft_sha256=aircraft_hash(ac))
        # what the input is (file, folder of topic files, glob) is settled before it is hashed or
        # read: a named pipe or a device would hang both
        with rec.step("input"):
            if records:
                import hashlib

                digests = [input_sha256(p) for p in records]
                prov["input_sha256"] = hashlib.sha256("".join(digests).encode()).hexdigest()
            else:
                prov["input_sha256"] = input_sha256(path)
        with rec.step("read"):
            raw = read_records(records) if records else read(path, **settings.read.options())
        # the id may come from inside the file: it becomes a folder name only once made safe
        rec.flight_id = safe_flight_id(raw.flight_id or rec.flight_id)
        folder = None
        if dest is not None or out_dir is not None:
            rec.stage = "output"
            folder = Path(dest) if dest is not None else flight_folder(out_dir, rec.flight_id)
            check_writable(folder.parent if dest is not None else out_dir)  # a read-only or full disk: now
            # taken before the analysis, so that a second run of the same flight into the same
            # folder fails now (not after its analysis) and can never replace this one's results
            lock = FolderLock(folder).acquire()
            if os.path.lexists(folder) and not overwrite:
                raise OutputExistsError(f"{folder} exists; use --overwrite to replace it")

        # the controls are needed to find maneuvers and to estimate; a compatibility check alone can do
        # without them (on the ranges given, or the whole flight)
        required = stage_channels(stop_after, ac, settings)
        flight, rate = prepare_flight(raw, ac, settings, name, rec, required=required,
                                      need_controls=stop_after != "compat",
                                      wanted=wanted_channels(ac, settings, stop_after) if required else (),
                                      logged_only=COMPAT_INPUTS if stop_after == "compat" else ())
        # the log as read is not needed any more: free it (an hour at 100 Hz is gigabytes, and the
        # report's forked workers would carry it)
        logged = _Logged(meta=dict(raw.meta), n_channels=len(raw))
        del raw

        # maneuvers first, then data compatibility on them: the kinematic fit needs the excitation
        # the maneuvers give (instrument errors are not identifiable from trim), its cost grows with
        # the data fitted, and each maneuver gets its own initial state (no drift over trim periods)
        with rec.step("maneuvers"):
            segments, usable = find_maneuvers(flight, ac, settings, rec)
        compat = None
        if upto >= STAGES.index("compat"):
            if not usable:
                low = sum("not_wingborne" in (s.evidence or {}) for s in segments)
                why = f", {low} of them below the wing-borne airspeed" if low else ""
                raise NoUsableManeuverError(
                    f"{name}: no usable maneuver found ({len(segments)} segment(s), all rated poor{why}); "
                    f"give maneuvers with --segment START:END or check [maneuvers] settings")
            derived_inputs = [c for c in COMPAT_INPUTS if c in flight and flight[c].meta.get("derived")]
            if derived_inputs and stop_after != "compat" and settings.compat.enabled:
                # rates and accelerations made from the attitude and position cannot test their consistency
                rec.note("compat", f"skipped: its inputs {', '.join(derived_inputs)} are derived from the attitude and "
                                   f"position it would check against")
            elif settings.compat.enabled or stop_after == "compat":
                with rec.step("compat"):
                    compat, flight = check_compatibility(flight, ac, usable, settings, rec)

        results: list[Any] = []
        if upto >= STAGES.index("estimate"):
            if folder is not None and settings.report.figures:
                # the flight's figures and each fd result's estimate history are computed on the
                # other core while this one estimates (fdtool.report.schedule)
                jobs = FlightJobs(flight, segments, compat, ac, settings)
            with rec.step("estimation"):
                results = estimate(flight, ac, usable, settings.estimation,
                                   on_result=jobs.fitted if jobs is not None else None)
            if not results:
                raise EstimationError(f"{name}: the estimator returned no model for the {len(usable)} maneuver(s)")
            for r in results:
                rec.add(f"{r.model} ({r.method}): {w}" for w in r.warnings)

        truth = load_truth(path)  # a simulated flight's: its recorded departure, the report's truth columns
        verdict = judge(flight, ac, segments, usable, results, unique_warnings(rec.warnings), settings,
                        estimated=upto >= STAGES.index("estimate"), truth=truth)
        n = verdict.counts()
        log.info("%s: verdict %s (%d error(s), %d caution(s), %d note(s))", rec.flight_id, verdict.verdict,
                 n["error"], n["caution"], n["note"])

        def outcome(**kw: Any) -> FlightOutcome:
            return FlightOutcome(verdict=verdict,
                flight_id=rec.flight_id, input_path=name, status="ok", warnings=unique_warnings(rec.warnings),
                timings=dict(rec.timings), command_line=command_line, results=tuple(results),
                segments=tuple(segments), compat=compat, flight=flight, last_stage=stop_after,
                summary=_summary(logged, flight, segments, usable, results, rate), **prov, **kw)

        if folder is None:
            rec.timings["total"] = time.perf_counter() - t_all
            return outcome()
        rec.stage = "report"
        log.info("%s: writing %s", rec.flight_id, "report" if stop_after == "report" else "outputs")
        with atomic_directory(folder, overwrite=overwrite, lock=lock) as tmp:
            written = write_flight_outputs(outcome(out_dir=str(folder)), tmp, settings, ac, truth=truth,
                                           jobs=jobs)
            jobs = None
            rec.add(written.warnings)
            rec.timings["report"] = written.seconds
            rec.timings["total"] = time.perf_counter() - t_all
            final = outcome(out_dir=str(folder))
            write_outcome(final, tmp)
        return final
    except (FdtoolError, OSError) as e:
        if isinstance(e, OSError) and not isinstance(e, FdtoolError):
            # the disk, not the analysis: writing the results (full, read-only) or reading the log
            e = (OutputError if rec.stage in ("output", "report") else ReaderError)(os_error(e, name))
        error, error_type = one_line(e), type(e).__name__
    except Exception as e:  # a bug in a stage: isolate it to this flight, but say it is one
        tb = traceback.extract_tb(e.__traceback__)
        where = f" at {Path(tb[-1].filename).name}:{tb[-1].lineno}" if tb else ""
        error = one_line(f"internal error in stage {rec.stage!r}{where}: {type(e).__name__}: {e}")
        error_type = type(e).__name__
    finally:
        if jobs is not None:
            jobs.cancel()
        if lock is not None:
            lock.release()
    rec.timings["total"] = time.perf_counter() - t_all
    log.debug("%s: failed in %s: %s", rec.flight_id, rec.stage, error)
    return FlightOutcome(flight_id=rec.flight_id, input_path=name, status="failed", error=error,
                         error_type=error_type, stage=rec.stage, warnings=unique_warnings(rec.warnings),
                         timings=dict(rec.timings), command_line=command_line, segments=tuple(segments),
                         last_stage=stop_after, verdict=failure_verdict(error_type, error), **prov)


def prepare_flight(raw: FlightData, aircraft: AircraftConfig, settings: Settings, where: str | Path,
                   rec: _Record | None = None, required: Mapping[str, Sequence[str]] | Sequence[str] | None = None,
                   need_controls: bool = True, wanted: Sequence[str] | None = None,
                   logged_only: Sequence[str] = ()) -> tuple[FlightData, float]:
    """The flight as every later stage sees it: mapped to canonical SI channels (``required`` ones
    must be there or be derivable), its controls checked (:func:`check_controls`, unless
    ``need_controls`` is false), resampled at :func:`analysis_rate` onto one uniform time base, and
    the needed channels the log lacks derived (:func:`fdtool.derive.derive_kinematics`: rates from
    the attitude, specific forces from position or velocity, air data from the ground velocity).

    Parameters
    ----------
    required : mapping or sequence of str, optional
        Channels needed (with what needs them, :func:`fdtool.requirements.required_channels`);
        by default those of a whole ``identify`` run.
    wanted : sequence of str, optional
        Channels derived when missing and derivable, not an error when not
        (:func:`fdtool.requirements.wanted_channels`; by default those of an ``identify`` run).
    logged_only : sequence of str
        Required channels that must be logged, not derived (``fdtool compat``: rates derived from
        the attitude cannot test the attitude).

    Returns
    -------
    (FlightData, float)
        The uniform canonical flight and its rate, Hz.

    Raises
    ------
    MappingError
        A required channel can be neither mapped nor derived (the message names the map entry's
        missing source and the nearest names in the log), or every control is missing.
    ReaderError
        The flight would be more than :data:`MAX_ANALYSIS_SAMPLES` samples (a broken time column).
    """
    from .channels import check_required
    from .derive import DERIVATIONS, derivable, derive_kinematics

    rec = rec or _Record(raw.flight_id)
    if required is None:
        required = required_channels(aircraft, settings)
    if wanted is None:
        wanted = list(wanted_channels(aircraft, settings))
    reasons = dict(required) if isinstance(required, Mapping) else {r: () for r in required}
    with rec.step("mapping"):
        mapped = apply_mapping(raw, aircraft)
        check_required(mapped.names, raw, aircraft, reasons, derivable=derivable(mapped.names) - set(logged_only),
                       reasons=reasons,
                       derive_from={c: needs for made, needs in reversed(DERIVATIONS.values()) for c in made})
        if need_controls:
            check_controls(mapped, where)
        rate = analysis_rate(mapped, settings)
        n_samples = float(mapped.duration) * rate
        if not n_samples <= MAX_ANALYSIS_SAMPLES:
            raise ReaderError(f"{where}: {mapped.duration:.6g} s at {rate:g} Hz is {n_samples:.3g} samples, more "
                              f"than the {MAX_ANALYSIS_SAMPLES:.0e} an analysis takes; check the log's time column "
                              f"(a bad time stamp?) or lower resample.rate_hz")
    with rec.step("resample"):
        flight = mapped.resample(rate, method=settings.resample.method, band_hz=settings.resample.band_hz)
    groups = derivation_groups(flight.names, list(reasons) + list(wanted))
    if groups:
        # each derivation's bandwidth and noise is a DataQualityWarning (kept in the outcome) and
        # its provenance a ``derive`` step in the channel history
        with rec.step("derive"):
            flight, _ = derive_kinematics(flight, groups)
    if "V" in reasons and not any(c in flight for c in ("qbar", "rho")):
        flight = _nominal_density(flight, aircraft, where, rec)
    return flight, rate


def _nominal_density(flight: FlightData, aircraft: AircraftConfig, where: str | Path, rec: _Record) -> FlightData:
    """The flight with a constant air density from the config (``flight_condition.rho_kgm3``, else the ISA
    density at ``flight_condition.altitude_m``): the coefficients need q̄ = ρV²/2 and the log has no ρ, h or q̄.

    Raises
    ------
    MappingError
        The config gives neither (the message says which keys would do).
    """
    import numpy as np

    from .atmosphere import density
    from .flight import Channel, ProcessingStep

    fc = aircraft.flight_condition
    if "rho_kgm3" in fc:
        rho, how = float(fc["rho_kgm3"]), "flight_condition.rho_kgm3"
    elif "altitude_m" in fc:
        rho, how = float(density(np.array([float(fc["altitude_m"])]))[0]), "ISA at flight_condition.altitude_m"
    else:
        raise MappingError(f"{where}: the coefficients need the dynamic pressure, and the log has no qbar, rho or h "
                           f"channel: map one, or give flight_condition.rho_kgm3 (or altitude_m) in the aircraft config")
    rec.note("mapping", f"no qbar, rho or h logged: constant air density {rho:.4g} kg/m^3 from {how}")
    ch = Channel("rho", flight.time, np.full(flight.time.size, rho), "kg/m^3", source=f"config({how})",
                 source_unit="kg/m^3")
    return flight.with_channels([ch], ProcessingStep("nominal_density", {"rho_kgm3": rho, "from": how}))


def find_maneuvers(flight: FlightData, aircraft: AircraftConfig, settings: Settings,
                   rec: _Record | None = None) -> tuple[list[Segment], list[Segment]]:
    """The flight's maneuvers and those usable for estimation.

    The manual ranges of ``settings.maneuvers.segments`` (all used, rated as detected
    ones are) or, without them, :func:`~fdtool.maneuvers.detect_maneuvers` (those rated
    poor are shown but not used).  A flight without any control channel (allowed for a
    compatibility check alone, :func:`prepare_flight`) is one range, the whole flight.

    Returns
    -------
    (list of Segment, list of Segment)
        All segments, and the usable ones.
    """
    ranges = list(settings.maneuvers.segments)
    if not ranges and record_ranges(flight):
        # several files analysed together: each record is one segment (nothing fitted across a boundary)
        ranges = record_ranges(flight)
        (rec or _Record(flight.flight_id)).note("maneuvers", f"{len(ranges)} records: each is one segment")
    if not ranges and not any(c in flight for c in CONTROLS):
        ranges = [(flight.t_start, flight.t_end)]
        (rec or _Record(flight.flight_id)).note("maneuvers", "no control channel: the whole flight is one range")
    if ranges:
        segments = list(manual_segments(ranges, flight, aircraft, settings.maneuvers,
                                        axes=settings.maneuvers.segment_axes))
        return segments, segments
    segments = wingborne(list(detect_maneuvers(flight, aircraft, settings.maneuvers)), flight, aircraft, rec)
    return segments, [s for s in segments if s.rating != "poor"]


#: lift coefficient the wing-borne test allows (a generous upper bound of an unflapped wing's C_L,max)
CL_WINGBORNE = 2.0


def wingborne(segments: Sequence[Segment], flight: FlightData, aircraft: AircraftConfig,
              rec: _Record | None = None) -> list[Segment]:
    """The detected maneuvers, those flown below the wing-borne airspeed rated poor.

    Below ``V_wb = sqrt(2 m g / (ρ S C_L))`` with ``C_L`` = :data:`CL_WINGBORNE` the wing cannot
    carry the weight: the aircraft is on the ground, hovering on rotors (a multicopter, a VTOL in
    rotary-wing mode), or its airspeed is wrong.  Aerodynamic coefficients from such data are
    meaningless (q̄ near zero divides them), so the maneuver is not used.  Manual ranges are the
    user's and are not tested.
    """
    import dataclasses

    import numpy as np

    if "V" not in flight or not segments:
        return list(segments)
    t, V = flight.time, flight.values("V")
    rho = flight.values("rho") if "rho" in flight else np.full(t.size, 1.225)
    out: list[Segment] = []
    dropped = 0
    for seg in segments:
        i0, i1 = np.searchsorted(t, seg.t_start), np.searchsorted(t, seg.t_end, side="right")
        if i1 - i0 < 2:
            out.append(seg)
            continue
        v = float(np.mean(V[i0:i1]))
        v_wb = float(np.sqrt(2.0 * aircraft.mass_kg * 9.80665 / (np.mean(rho[i0:i1]) * aircraft.wing_area_m2
                                                                 * CL_WINGBORNE)))
        if v < v_wb and seg.rating != "poor":
            dropped += 1
            ev = dict(seg.evidence or {})
            ev["not_wingborne"] = f"mean V {v:.3g} m/s below the wing-borne {v_wb:.3g} m/s"
            seg = dataclasses.replace(seg, rating="poor", evidence=ev)
        out.append(seg)
    if dropped:
        (rec or _Record(flight.flight_id)).note(
            "maneuvers", f"{dropped} maneuver(s) rated poor: flown below the wing-borne airspeed sqrt(2 m g / "
                         f"(rho S CL)) with CL = {CL_WINGBORNE:g} (on the ground, hovering, or a wrong airspeed)")
    return out


def check_compatibility(flight: FlightData, aircraft: AircraftConfig, usable: Sequence[Segment], settings: Settings,
                        rec: _Record | None = None) -> tuple[Any, FlightData]:
    """Data compatibility on the best usable maneuvers, and the flight the later stages use.

    The kinematic reconstruction (:func:`fdtool.kinematics.reconstruct`) is fitted on at
    most ``compat.max_segments`` maneuvers (:func:`compat_segments`, overlaps merged).  Its
    corrections are applied (``compat.apply``) unless a scale factor is implausible
    (:func:`implausible_corrections`), which is a warning.

    Returns
    -------
    (CompatibilityResult, FlightData)
        The result and the corrected (or, corrections not applied, the same) flight.
    """
    rec = rec or _Record(flight.flight_id)
    fit_on = compat_segments(usable, settings.compat.max_segments)
    if len(fit_on) < len(usable):
        rec.note("compat", f"fitted on the {len(fit_on)} best of {len(usable)} usable maneuvers (compat.max_segments)")
    compat = reconstruct(flight, aircraft, settings.compat, segments=merge_ranges(fit_on))
    rec.add(_prefixed("compat", w) for w in compat.warnings)
    implausible = implausible_corrections(compat)
    if implausible:
        rec.note("compat", f"corrections not applied: {', '.join(implausible)} outside "
                           f"[{SCALE_PLAUSIBLE[0]:g}, {SCALE_PLAUSIBLE[1]:g}]; the kinematic model does not explain "
                           f"the air data (turbulence, wind, or a wrong sensor position?) - check compat.json")
    elif settings.compat.apply and compat.corrected is not None:
        flight = compat.corrected
    return compat, flight


def _input_name(path: Path | Sequence[Path]) -> str:
    """The input as one string: the path, or the record files joined by spaces."""
    return " ".join(map(str, path)) if isinstance(path, (list, tuple)) else str(path)


def _prefixed(stage: str, message: Any) -> str:
    """``"<stage>: <message>"``, without doubling a prefix the message already has."""
    m = " ".join(str(message).split())
    return m if m.startswith(f"{stage}:") else f"{stage}: {m}"


def _summary(raw: _Logged, flight: FlightData, segments: Sequence[Segment], usable: Sequence[Segment],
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
        # which segment each model used, and why (nothing dropped silently)
        "segment_use": {f"{r.model} ({r.method})": list((r.extra or {}).get("segment_use") or ()) for r in results},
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
        raise error_of(out)
    return out


def error_of(outcome: FlightOutcome) -> FdtoolError:
    """The error of a failed outcome, as its original :class:`FdtoolError` class (else :class:`PipelineError`)."""
    import fdtool.errors as errs

    cls = getattr(errs, outcome.error_type, None)
    if not (isinstance(cls, type) and issubclass(cls, FdtoolError)):
        cls = PipelineError
    return cls(outcome.error)


__all__ = ["FlightOutcome", "INPUT_ERRORS", "MAX_ANALYSIS_SAMPLES", "PipelineError", "SCALE_PLAUSIBLE", "STAGES",
           "CL_WINGBORNE", "aircraft_hash", "analysis_rate", "check_compatibility", "check_controls", "compat_segments",
           "error_of", "estimate_history", "find_maneuvers", "flight_id_of", "identify", "implausible_corrections",
           "merge_ranges", "prepare_flight", "process_flight", "stage_channels", "wingborne"]
