"""Many flights: ``run_batch`` runs :func:`fdtool.pipeline.process_flight` once per log, one isolated
job each, through an executor (:mod:`fdtool.executors`), resumable, then writes the campaign summary.

Before any flight the results root is created, checked writable and swept of what
killed runs left (:func:`fdtool.outputs.prepare_results_root`).  A flight whose
worker dies (killed, out of memory) or runs past ``timeout_s`` fails alone, with a
:class:`~fdtool.errors.WorkerError` saying so; the others go on in fresh workers.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from .aircraft import AircraftConfig, load_aircraft
from .errors import ConfigError, FdtoolError, WorkerError
from .executors import JobFailed
from .outcome import FlightOutcome, aircraft_hash, flight_id_of
from .pipeline import process_flight
from .settings import Settings
from .version import __version__


log = logging.getLogger(__name__)


@dataclass(frozen=True)
class BatchResult:
    """The outcome of a batch: one :class:`FlightOutcome` per input, in input order (frozen).

    Attributes
    ----------
    outcomes : list of FlightOutcome
    out_dir : str
        Results root.
    summary_csv : str
        ``summary.csv`` path ("" when not written).
    report_html : str
        Campaign report path ("" when not written).
    """

    outcomes: tuple[FlightOutcome, ...]
    out_dir: str = ""
    summary_csv: str = ""
    report_html: str = ""

    @property
    def n_ok(self) -> int:
        return sum(o.status == "ok" for o in self.outcomes)

    @property
    def n_skipped(self) -> int:
        return sum(o.status == "skipped" for o in self.outcomes)

    @property
    def n_failed(self) -> int:
        return sum(o.status == "failed" for o in self.outcomes)

    @property
    def exit_code(self) -> int:
        """0 all ok (accepted or review), 4 a flight rejected, 2 every flight failed on its input (or usage),
        1 some flight failed."""
        return exit_code(self.outcomes)


#: exit status of a run whose flights were all analysed, one of them ``rejected`` by its verdict
REJECTED_EXIT = 4


def exit_code(outcomes: Sequence[FlightOutcome]) -> int:
    """CLI exit status for a set of flights.

    0 when no flight failed and none was rejected (:mod:`fdtool.verdict`; ``review`` is 0);
    :data:`REJECTED_EXIT` (4) when none failed but one was rejected; 2 when every flight failed and every failure was an
    input error (unreadable file, missing channels, bad config, an output folder
    that cannot be written or already exists: nothing could be done); 1 otherwise
    (a flight failed in its analysis or its worker died, the others were processed
    and written).
    """
    failed = [o for o in outcomes if o.status == "failed"]
    if not failed:
        # the verdict: a flight whose results must not be used is not a success; one to review is
        # (its results are written and usable with care; the verdict is in outcome.json)
        return REJECTED_EXIT if any(o.verdict_name == "rejected" for o in outcomes) else 0
    if len(failed) == len(outcomes) and all(o.is_input_error for o in failed):
        return 2
    return 1


#: modules of the stages, imported before workers are forked
STAGE_MODULES = ("fdtool.io", "fdtool.kinematics", "fdtool.maneuvers", "fdtool.estimation", "fdtool.report",
                 "fdtool.report.figures", "fdtool.report.html")


def _preload() -> None:
    """Import the stages once in this process before a pool forks: the workers then share the
    parent's code (no per-worker import cost, and every flight of a batch runs the same code)."""
    import importlib

    for m in STAGE_MODULES:
        try:
            importlib.import_module(m)
        except ImportError:  # reported per flight by process_flight, with the stage's name
            pass


def _job(args: tuple) -> dict[str, Any]:
    """One flight in a worker process (top level so that it pickles)."""
    path, aircraft, settings, out_dir, overwrite, command_line = args
    o = process_flight(path, aircraft, settings, out_dir, overwrite=overwrite, command_line=command_line)
    return o.to_dict()


def _up_to_date(out_dir: Path, settings_hash: str, aircraft_sha: str) -> dict[str, FlightOutcome]:
    """Done flights under ``out_dir`` by input sha256 (same settings, aircraft and fdtool version)."""
    done: dict[str, FlightOutcome] = {}
    if not out_dir.is_dir():
        return done
    for p in sorted(out_dir.glob("*/outcome.json")):
        try:
            o = FlightOutcome.from_dict(json.loads(p.read_text()))
        except (OSError, ValueError, TypeError, AttributeError):  # unreadable or not an outcome: redo it
            continue
        if (o.status == "ok" and o.settings_hash == settings_hash and o.fdtool_version == __version__
                and o.aircraft_sha256 == aircraft_sha and (p.parent / "derivatives.csv").exists()):
            done[o.input_sha256] = dataclasses.replace(o, out_dir=str(p.parent))
    return done


def _input_hash(path: Path) -> str:
    """The input's sha256 for resuming ("" when it cannot be had: the flight's job says why)."""
    from .io import input_sha256

    try:
        return input_sha256(path)
    except FdtoolError:
        return ""


def _lost(path: Path, failure: JobFailed, settings_hash: str, ac: AircraftConfig, command_line: str) -> FlightOutcome:
    """The outcome of a flight whose job gave no result (its worker died or ran out of time)."""
    return FlightOutcome(flight_id=flight_id_of(path), input_path=str(path), status="failed",
                         error=f"{path}: {failure.reason}", error_type=WorkerError.__name__, stage="batch",
                         settings_hash=settings_hash, aircraft=ac.name, aircraft_sha256=aircraft_hash(ac),
                         command_line=command_line)


def run_batch(
    inputs: Sequence[str | Path],
    aircraft: AircraftConfig | str | Path,
    settings: Settings | None = None,
    out_dir: str | Path = "results",
    *,
    jobs: int = 1,
    executor: str = "local",
    scheduler: str | None = None,
    resume: bool = True,
    overwrite: bool = False,
    campaign: bool = True,
    timeout_s: float | None = None,
    command_line: str = "",
) -> BatchResult:
    """Identify many flights, one isolated job each, and write the campaign summary.

    Parameters
    ----------
    inputs : sequence of path
        Log files (or folders of topic files, each one flight).  Two inputs with the
        same flight id are a usage error.
    aircraft : AircraftConfig or path
        Aircraft config for all flights.
    settings : Settings, optional
    out_dir : path
        Results root: ``out_dir/<flight_id>/`` per flight, ``summary.csv``,
        ``campaign.html``, ``campaign.json`` and ``figures/`` for the campaign.
        Created, checked writable and swept of leftovers of killed runs before any flight.
    jobs : int
        Worker processes (0 = one per CPU).
    executor : {"local", "dask"}
        Local worker processes (default) or a Dask cluster.
    scheduler : str, optional
        Dask scheduler address (``tcp://host:8786``); a local cluster when None.
    resume : bool
        Skip flights whose ``outcome.json`` records the same input sha256, settings
        hash, aircraft config and fdtool version.
    overwrite : bool
        Replace out-of-date results of a flight (otherwise that flight fails, saying so).
    campaign : bool
        Write the campaign outputs (``fdtool identify`` with several logs does not); not
        written when every flight failed on its input (exit status 2).
    timeout_s : float, optional
        Time limit per flight, s: a flight still running then is stopped and fails
        (local executor; the flights then always run in worker processes).
    command_line : str
        Recorded in each ``outcome.json``.

    Progress goes to the ``fdtool.batch`` logger, one INFO line per finished flight
    ("[3/20] f4_003: ok (2.1 s)"); flights run in this process also log their stages
    (``fdtool.pipeline``).

    Returns
    -------
    BatchResult

    Raises
    ------
    ConfigError
        No inputs, two inputs of one flight id, bad executor options.
    OutputError
        ``out_dir`` cannot be created or written (read-only, full, permission denied).
    """
    from .executors import make_executor
    from .atomic import sweep_stale
    from .outputs import prepare_results_root

    settings = (settings or Settings()).validate()
    ac = load_aircraft(aircraft)
    out_root = Path(out_dir)
    paths = [Path(p) for p in inputs]
    if not paths:
        raise ConfigError("no input files given")
    ids: dict[str, Path] = {}
    for p in paths:
        fid = flight_id_of(p)
        if fid in ids:
            raise ConfigError(f"inputs {ids[fid]} and {p} would both write results to {out_root / fid}; "
                              f"rename one of them")
        ids[fid] = p
    ex = make_executor(executor, jobs=jobs, scheduler=scheduler, timeout_s=timeout_s)  # options checked first
    # the results folder must take results before hours of analysis are spent on them
    prepare_results_root(out_root)

    shash, ahash = settings.hash(), aircraft_hash(ac)
    done = _up_to_date(out_root, shash, ahash) if resume else {}
    outcomes: list[FlightOutcome | None] = [None] * len(paths)
    todo: list[int] = []
    for i, p in enumerate(paths):
        sha = _input_hash(p) if (resume and done) else ""
        if sha and sha in done:
            o = dataclasses.replace(done[sha], status="skipped", input_path=str(p))
            outcomes[i] = o
            log.info("[%d/%d] %s: up to date, skipped", i + 1, len(paths), o.flight_id)
        else:
            todo.append(i)

    n_done = len(paths) - len(todo)
    _preload()
    with ex:
        args = [(str(paths[i]), ac, settings, str(out_root), overwrite, command_line) for i in todo]
        for k, d in ex.map_unordered(_job, args):
            i = todo[k]
            if isinstance(d, JobFailed):
                o = _lost(paths[i], d, shash, ac, command_line)
                # its worker is gone, and with it the lock of its flight: what it was writing is
                # provably a leftover (sweep_stale takes the lock before removing anything)
                sweep_stale(out_root, min_age_s=0.0, names={o.flight_id})
            else:
                o = FlightOutcome.from_dict(d)
            outcomes[i] = o
            n_done += 1
            # the error itself is printed once, by the command, when the batch is done
            msg = o.verdict_name if o.status == "ok" else f"FAILED in {o.stage}"
            log.info("[%d/%d] %s: %s (%.1f s)", n_done, len(paths), o.flight_id, msg, o.timings.get("total", 0.0))
    result = BatchResult(tuple(o for o in outcomes if o is not None), out_dir=str(out_root))
    # when every flight failed on its input nothing was analysed: a campaign summary of only failures
    # would replace the summary of an earlier batch in this folder for nothing
    if campaign and result.exit_code != 2:
        from .report.campaign import write_campaign

        summary_csv, report_html = write_campaign(result, settings=settings, aircraft=ac)
        result = dataclasses.replace(result, summary_csv=summary_csv, report_html=report_html)
    return result


__all__ = ["BatchResult", "REJECTED_EXIT", "STAGE_MODULES", "exit_code", "run_batch"]
