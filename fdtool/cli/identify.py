"""``fdtool identify``: the whole pipeline per flight (read → compat → maneuvers → estimate → report).

Exit status: 0 every flight identified; 1 a flight failed (the others are still
written); 2 usage or input error (bad options, settings or aircraft config; every
flight unreadable).  Progress goes to stderr (``-q`` silences it); ``--json``
prints nothing but one JSON document on stdout.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path
from typing import Any, Sequence

import click

from ..errors import ConfigError


def parse_segments(values: Sequence[str]) -> tuple[tuple[float, float], ...]:
    """``START:END`` strings (s from the flight start) to pairs (:func:`fdtool.cli.options.parse_segment`);
    a bad value is a ``--segment`` usage error."""
    from ..errors import ConfigError
    from .options import parse_segments as _parse

    try:
        return _parse(values)
    except ConfigError as e:
        raise click.BadParameter(str(e), param_hint="--segment") from None


def parse_sets(values: Sequence[str]) -> dict[str, Any]:
    """``section.key=value`` overrides; the value is read as TOML (``3``, ``true``, ``["ee"]``) or a string."""
    from .._toml import loads_toml

    out: dict[str, Any] = {}
    for v in values:
        k, sep, val = v.partition("=")
        if not sep or "." not in k:
            raise click.BadParameter(f"{v!r} is not section.key=value", param_hint="--set")
        try:
            out[k.strip()] = loads_toml(f"x = {val}")["x"]
        except Exception:
            out[k.strip()] = val
    return out


def build_settings(settings_file: str | None, method: str | None = None, segments: Sequence[str] = (),
                   sets: Sequence[str] = ()) -> Any:
    """Settings from a TOML file with the command-line overrides applied last."""
    from ..settings import Settings

    ov: dict[str, Any] = parse_sets(sets)
    if method:
        ov["estimation.methods"] = ["ee", "fd"] if method == "both" else [method]
    segs = parse_segments(segments)
    if segs:
        ov["maneuvers.segments"] = [list(s) for s in segs]
    return Settings.from_toml(settings_file, ov)


def echo_err(msg: str, quiet: bool = False) -> None:
    if not quiet:
        click.echo(msg, err=True)


def flight_summary(o: Any) -> str:
    """A few lines per flight for the console: status, where, the estimates."""
    if o.status == "failed":
        return f"{o.flight_id}: FAILED in {o.stage}: {o.error}"
    lines = [f"{o.flight_id}: {o.status}, {len(o.warnings)} warning(s) -> {Path(o.out_dir) / 'report.html'}"]
    try:
        t = o.table()
    except Exception:  # the summary is a courtesy; the files are the result
        return lines[0]
    for rec in t.to_dict(orient="records"):
        lines.append(f"  {rec['model']:<6} {rec['method']:<3} {rec['parameter']:<14} {rec['value']:>11.5g} "
                     f"± {rec['stderr']:.3g}  [{rec['ci_low']:.5g}, {rec['ci_high']:.5g}] {rec.get('unit', '') or ''}")
    return "\n".join(lines)


@click.command("identify")
@click.argument("logs", nargs=-1, required=True, type=click.Path(dir_okay=True, path_type=Path))
@click.option("--aircraft", "aircraft", required=True, type=click.Path(path_type=Path),
              help="Aircraft config (TOML), e.g. configs/f4.toml.")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Results folder; each flight goes to OUT/<flight_id>/.")
@click.option("--settings", "settings_file", type=click.Path(dir_okay=False), default=None,
              help="Analysis settings (TOML, one table per stage).")
@click.option("--method", type=click.Choice(["ee", "fd", "both", "oe", "fdoe", "tf"]), default=None,
              help="Estimation method(s): equation error, frequency domain or both (default: the settings'); "
                   "oe, fdoe, tf: the model-based fits of estimation.model.")
@click.option("--segment", "segments", multiple=True, metavar="START:END",
              help="Manual maneuver, s from the flight start (repeatable); replaces detection.")
@click.option("--set", "sets", multiple=True, metavar="SECTION.KEY=VALUE", help="Override one setting (repeatable).")
@click.option("--jobs", type=int, default=1, show_default=True, help="Flights in parallel (0 = one per CPU).")
@click.option("--overwrite", is_flag=True, help="Replace existing results of a flight.")
@click.option("--json", "as_json", is_flag=True, help="Print only a JSON document on stdout.")
@click.option("-q", "--quiet", is_flag=True, help="No progress on stderr.")
def identify_cmd(logs: tuple[Path, ...], aircraft: Path, out: Path, settings_file: str | None, method: str | None,
                 segments: tuple[str, ...], sets: tuple[str, ...], jobs: int, overwrite: bool, as_json: bool,
                 quiet: bool) -> None:
    """Identify the derivatives of one or more flights and write tables, figures and report.html."""
    from ..aircraft import load_aircraft
    from ..pipeline import run_batch
    from ..report.tables import dumps_json

    settings = build_settings(settings_file, method, segments, sets)
    ac = load_aircraft(aircraft)
    if jobs < 0:
        raise ConfigError(f"--jobs {jobs}: must be 0 (one per CPU) or positive")
    cmd = shlex.join(["fdtool", *sys.argv[1:]]) if sys.argv and "fdtool" in Path(sys.argv[0]).name else \
        shlex.join(["fdtool", "identify", *map(str, logs)])
    quiet_progress = quiet or as_json
    batch = run_batch(list(logs), ac, settings, out, jobs=jobs, resume=False, overwrite=overwrite, campaign=False,
                      command_line=cmd, progress=None if quiet_progress else (lambda m: echo_err(m)),
                      stage_progress=None if quiet_progress else (lambda m: echo_err(f"  {m}")))
    if as_json:
        click.echo(dumps_json({"exit_code": batch.exit_code, "flights": [o.to_dict() for o in batch.outcomes]}),
                   nl=False)
    else:
        for o in batch.outcomes:
            for w in o.warnings:
                click.echo(f"fdtool: warning: {o.flight_id}: {w}", err=True)
            if o.status == "failed":
                click.echo(f"fdtool: error: {flight_summary(o)}", err=True)
            else:
                click.echo(flight_summary(o))
        echo_err(f"{batch.n_ok} flight(s) identified, {batch.n_failed} failed", quiet)
    sys.exit(batch.exit_code)
