"""``fdtool identify``: the whole pipeline per flight (read → compat → maneuvers → estimate → report).

Exit status: 0 every flight identified; 1 a flight failed (the others are still
written); 2 usage or input error (bad options, settings or aircraft config; every
flight unreadable).  Progress goes to stderr (``-q`` silences it); ``--json``
prints nothing but one JSON document on stdout.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Sequence

import click

from ..errors import ConfigError
from ..outcome import flight_id_of
from .options import (aircraft_option, build_settings, check_log, check_outputs, command_line, flight_per_file_option,
                      json_option, method_option, no_figures_option, out_option, overwrite_option, quiet_option,
                      segment_option, set_option, settings_option, verdict_lines)


def echo_err(msg: str, quiet: bool = False) -> None:
    if not quiet:
        click.echo(msg, err=True)


def flight_summary(o: Any) -> str:
    """A few lines per flight for the console: status, where, the estimates."""
    if o.status == "failed":
        return f"{o.flight_id}: FAILED in {o.stage}: {o.error}"
    lines = [f"{o.flight_id}: {o.verdict_name}, {len(o.warnings)} warning(s) -> {Path(o.out_dir) / 'report.html'}"]
    try:
        t = o.table()
    except Exception:  # the summary is a courtesy; the files are the result
        return lines[0]
    for rec in t.to_dict(orient="records"):
        lines.append(f"  {rec['model']:<6} {rec['method']:<3} {rec['parameter']:<14} {rec['value']:>11.5g} "
                     f"± {rec['stderr']:.3g}  [{rec['ci_low']:.5g}, {rec['ci_high']:.5g}] {rec.get('unit', '') or ''}")
    return "\n".join(lines)


def _refused(logs: Sequence[Path], out: str, overwrite: bool) -> list[Any]:
    """Failed outcomes of the logs that cannot be read or whose results folder exists (or cannot be
    written), found before any flight is analysed (stage ``input`` or ``output``)."""
    from ..outcome import FlightOutcome

    refused = []
    for log in logs:
        stage, kind = "input", "ReaderError"
        try:
            check_log(str(log))
            stage, kind = "output", "OutputExistsError"
            check_outputs([Path(out) / flight_id_of(log)], overwrite)
        except click.ClickException as e:
            if stage == "output" and "exist" not in e.message:
                kind = "OutputError"
            refused.append(FlightOutcome(flight_id=flight_id_of(log), input_path=str(log), status="failed",
                                         error=e.message, error_type=kind, stage=stage))
    return refused


def _flights(logs: Sequence[Path], flight_per_file: bool | None) -> list[Path]:
    """The flights the LOGS stand for (globs expanded, folders split by the folder rule of
    :func:`fdtool.io.inputs.flight_inputs`), for the checks before any work; the LOGS as given
    when they cannot be expanded (then the checks name each missing one)."""
    from ..errors import FdtoolError
    from ..io.inputs import flight_inputs

    try:
        return flight_inputs(list(logs), flight_per_file)
    except FdtoolError:
        return list(logs)


def _derivatives(o: Any) -> list[dict[str, Any]]:
    """The flight's derivative table (``derivatives.csv``) as records, for ``--json``."""
    if o.status == "failed":
        return []
    from ..report.tables import jsonable

    return jsonable(o.table().to_dict(orient="records"))


@click.command("identify")
@click.argument("logs", nargs=-1, required=True, type=click.Path(dir_okay=True, path_type=Path))
@aircraft_option()
@out_option("Results folder; each flight goes to OUT/<flight_id>/.")
@settings_option
@method_option
@segment_option
@set_option
@click.option("--jobs", type=int, default=1, show_default=True, help="Flights in parallel (0 = one per CPU).")
@overwrite_option
@no_figures_option
@flight_per_file_option
@json_option
@quiet_option
def identify_cmd(logs: tuple[Path, ...], aircraft: str, out: str, settings_file: str | None, method: str | None,
                 segment: tuple[tuple[float, float], ...], sets: tuple[str, ...], jobs: int, overwrite: bool,
                 no_figures: bool, flight_per_file: bool | None, as_json: bool, quiet: bool) -> None:
    """Identify the derivatives of one or more flights and write tables, figures and report.html."""
    from ..aircraft import load_aircraft
    from ..batch import run_batch
    from ..report.tables import dumps_json
    from .progress import install

    settings = build_settings(settings_file, method, segment, sets,
                              report__figures=False if no_figures else None)
    ac = load_aircraft(aircraft)
    if jobs < 0:
        raise ConfigError(f"--jobs {jobs}: must be 0 (one per CPU) or positive")
    # every log and results folder is checked before any flight is read: a typo in the last of ten
    # logs must not cost the nine analyses before it
    refused = _refused(_flights(logs, flight_per_file), out, overwrite)
    if refused:
        if as_json:
            click.echo(dumps_json({"exit_code": 2, "flights": [o.to_dict() for o in refused]}), nl=False)
        else:
            for o in refused:
                click.echo(f"fdtool: error: {o.error}", err=True)
        sys.exit(2)
    install(quiet=quiet or as_json)
    batch = run_batch(list(logs), ac, settings, out, jobs=jobs, resume=False, overwrite=overwrite, campaign=False,
                      command_line=command_line("identify", logs), flight_per_file=flight_per_file)
    if as_json:
        click.echo(dumps_json({"exit_code": batch.exit_code,
                               "flights": [{**o.to_dict(), "derivatives": _derivatives(o)} for o in batch.outcomes]}),
                   nl=False)
    else:
        # the warnings were shown as they occurred (fdtool.cli.progress); each error once, here
        for o in batch.outcomes:
            if o.status == "failed":
                click.echo(f"fdtool: error: {flight_summary(o)}", err=True)
                if o.verdict is not None:  # failed for want of data: what it can support is the verdict
                    click.echo(verdict_lines(o), err=True)
            else:
                click.echo(flight_summary(o))
                click.echo(verdict_lines(o))
        echo_err(f"{batch.n_ok} flight(s) identified, {batch.n_failed} failed", quiet)
    sys.exit(batch.exit_code)
