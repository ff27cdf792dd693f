"""The command line's shared pieces, declared once: the options every command spells the same way
(``--aircraft``, ``--out``, ``--settings``, ``--set``, ``--segment``, ``--method``, ``--overwrite``,
``--json``, ``-q``), how they become :class:`~fdtool.settings.Settings` (:func:`build_settings`),
the stage commands' one library call (:func:`run_stage`) and :class:`InputError`::

    from .options import aircraft_option, segment_option

    @click.command()
    @aircraft_option()
    @segment_option
    def cmd(aircraft: str, segment: tuple[tuple[float, float], ...]) -> None: ...

``--segment``'s value is a tuple of ``(start, end)`` pairs in seconds from the
flight start; an empty tuple when not given (detection then runs).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import click

from ..errors import ConfigError


#: the axis suffix of ``--segment START:END:AXIS``
SEGMENT_AXES = {"lon": "longitudinal", "lat": "lateral", "longitudinal": "longitudinal", "lateral": "lateral"}


def parse_segment(text: str) -> tuple[float, float] | tuple[float, float, str]:
    """``"START:END"`` or ``"START:END:lon|lat"`` (seconds from the flight start) → ``(start, end[, axis])``.

    The axis (``longitudinal`` or ``lateral``) assigns the segment to the models of that
    axis; without it the segment is used by every model.

    Raises
    ------
    ConfigError
        One line naming the value when it is not two finite numbers with END > START (and a
        known axis).
    """
    parts = str(text).strip().split(":")
    axis = ""
    if len(parts) == 3:
        axis = SEGMENT_AXES.get(parts[2].strip().lower(), "")
        if not axis:
            raise ConfigError(f"segment {text!r}: the axis after END must be lon or lat")
        parts = parts[:2]
    try:
        if len(parts) != 2:
            raise ValueError
        t0, t1 = float(parts[0]), float(parts[1])
    except ValueError:
        raise ConfigError(f"segment {text!r} is not START:END[:lon|lat] in seconds from the flight start "
                          f"(e.g. 12.5:30)") from None
    if not (math.isfinite(t0) and math.isfinite(t1)):
        raise ConfigError(f"segment {text!r}: START and END must be finite numbers of seconds")
    if not t1 > t0:
        raise ConfigError(f"segment {text!r}: END must be after START")
    return (t0, t1, axis) if axis else (t0, t1)


def parse_segments(values: Sequence[str]) -> tuple[tuple[Any, ...], ...]:
    """Several ``START:END[:lon|lat]`` strings → pairs or triples (see :func:`parse_segment`)."""
    return tuple(parse_segment(v) for v in values)


def _callback(ctx: click.Context, param: click.Parameter, value: Sequence[str]) -> tuple[tuple[float, float], ...]:
    try:
        return parse_segments(value or ())
    except ConfigError as e:
        raise click.BadParameter(str(e), ctx=ctx, param=param) from None


def segment_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """Click decorator adding ``--segment START:END`` (repeatable) as ``segment``: tuple of (float, float)."""
    return click.option(
        "--segment", "segment", multiple=True, metavar="START:END[:lon|lat]", callback=_callback,
        help="Maneuver time range, s from the flight start (repeatable); replaces detection.  Used by every "
             "model, or only by those of the axis given after END.",
    )(f)


Decorator = Callable[[Callable[..., Any]], Callable[..., Any]]


def aircraft_option(required: bool = True, help: str = "Aircraft config (TOML), e.g. configs/f4.toml.") -> Decorator:  # noqa: A002
    """``--aircraft CFG`` as ``aircraft`` (a path; the library loads and checks it)."""
    return click.option("--aircraft", "-a", "aircraft", required=required, type=click.Path(path_type=str), help=help)


def out_option(help: str, required: bool = True) -> Decorator:  # noqa: A002
    """``--out DIR`` as ``out`` (a folder)."""
    return click.option("--out", "-o", "out", required=required, type=click.Path(file_okay=False, path_type=str),
                        help=help)


def settings_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """``--settings FILE`` as ``settings_file``."""
    return click.option("--settings", "settings_file", type=click.Path(dir_okay=False, path_type=str), default=None,
                        help="Analysis settings (TOML, one table per stage).")(f)


def set_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """``--set SECTION.KEY=VALUE`` (repeatable) as ``sets``."""
    return click.option("--set", "sets", multiple=True, metavar="SECTION.KEY=VALUE",
                        help="Override one setting, e.g. estimation.stepwise=true (repeatable).")(f)


def method_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """``--method ee|fd|both|oe|fdoe|tf`` as ``method``."""
    return click.option("--method", type=click.Choice(["ee", "fd", "both", "oe", "fdoe", "tf"]), default=None,
                        help="Estimation method(s): equation error, frequency domain or both (default: the "
                             "settings'); oe, fdoe, tf: output error, frequency-domain output error, transfer "
                             "function of the dynamic model estimation.model names.")(f)


def overwrite_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """``--overwrite`` as ``overwrite``."""
    return click.option("--overwrite", is_flag=True, help="Replace existing results.")(f)


def json_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """``--json`` as ``as_json``."""
    return click.option("--json", "as_json", is_flag=True, help="Print only a JSON document on stdout.")(f)


def quiet_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """``-q/--quiet`` as ``quiet``."""
    return click.option("-q", "--quiet", is_flag=True, help="No progress on stderr (warnings and errors only).")(f)


def rate_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """``--rate HZ`` as ``rate_hz`` (``resample.rate_hz``)."""
    def check(ctx: click.Context, param: click.Parameter, value: float | None) -> float | None:
        if value is not None and not (math.isfinite(value) and value > 0):
            raise click.BadParameter(f"{value!r} must be a positive rate in Hz", ctx=ctx, param=param)
        return value

    return click.option("--rate", "rate_hz", type=float, default=None, callback=check,
                        help="Analysis sample rate, Hz (resample.rate_hz).")(f)


def no_figures_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """``--no-figures`` as ``no_figures`` (``report.figures = false``)."""
    return click.option("--no-figures", is_flag=True, help="Do not draw the PNG figures.")(f)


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


def build_settings(settings_file: str | None, method: str | None = None,
                   segments: Sequence[tuple[float, float]] = (), sets: Sequence[str] = (),
                   **overrides: Any) -> Any:
    """Settings from a TOML file with the command line applied last: ``--set`` overrides, then the
    options (``--method``, ``--segment`` and ``overrides`` given as ``section.key`` with ``__``
    for the dot: ``resample__rate_hz=50``)."""
    from ..settings import Settings

    ov: dict[str, Any] = parse_sets(sets)
    if method:
        ov["estimation.methods"] = ["ee", "fd"] if method == "both" else [method]
    if segments:
        ov["maneuvers.segments"] = [[s[0], s[1]] for s in segments]
        if any(len(s) > 2 for s in segments):
            ov["maneuvers.segment_axes"] = [s[2] if len(s) > 2 else "" for s in segments]
    ov.update({k.replace("__", "."): v for k, v in overrides.items() if v is not None})
    return Settings.from_toml(settings_file, ov)


def command_line(name: str, args: Sequence[Any]) -> str:
    """How the run was started, for ``outcome.json``: this process's arguments when it is ``fdtool``,
    else ``fdtool NAME ARGS...``."""
    import shlex
    import sys
    from pathlib import Path

    if sys.argv and "fdtool" in Path(sys.argv[0]).name:
        return shlex.join(["fdtool", *sys.argv[1:]])
    return shlex.join(["fdtool", name, *map(str, args)])


def run_stage(ctx: click.Context, log: str | Sequence[str], aircraft: str, out: str, settings: Any, overwrite: bool,
              stop_after: str) -> Any:
    """The stage commands' library call: the pipeline up to ``stop_after``, written into ``--out``.

    ``log`` is one log, or a list of files read as the records of one analysis.

    A failed flight exits like ``fdtool identify`` (status 2 for an input error, 1 for an
    analysis that failed), with its one-line error on stderr.

    Returns
    -------
    FlightOutcome
        A successful one.
    """
    from ..outcome import INPUT_ERRORS
    from ..pipeline import error_of, process_flight

    logs = [log] if isinstance(log, str) else list(log)  # several files: the records of one analysis
    for one in logs:
        check_log(one)
    check_outputs([out], overwrite)
    o = process_flight(logs[0] if len(logs) == 1 else logs, aircraft, settings, overwrite=overwrite,
                       command_line=command_line(ctx.info_name or stop_after, logs), stop_after=stop_after,
                       dest=out)
    if not o.ok:
        if (ctx.obj or {}).get("debug"):
            raise error_of(o)
        if o.is_input_error or o.error_type in {e.__name__ for e in INPUT_ERRORS}:
            raise InputError(o.error)
        click.echo(f"fdtool: error: {o.flight_id}: FAILED in {o.stage}: {o.error}", err=True)
        ctx.exit(1)
    # the warnings were shown as they occurred (fdtool.cli.progress); the verdict closes the run
    click.echo(verdict_lines(o), err=True)
    return o


def verdict_lines(o: Any) -> str:
    """The flight's verdict, what each axis gave and the errors and cautions behind it, for the console."""
    v = o.verdict
    if v is None:
        return f"{o.flight_id}: {o.status}"
    n = v.counts()
    lines = [f"{o.flight_id}: {v.verdict.upper()} ({n['error']} error(s), {n['caution']} caution(s), "
             f"{n['note']} note(s))"]
    lines += [f"  {axis}: {text}" for axis, text in v.axes.items()]
    if v.models:
        lines.append("  models: " + ", ".join(f"{k} {m}" for k, m in v.models.items()))
    for f in v.findings:
        if f.severity != "note":
            lines.append(f"  {f.severity}: {f.scope}: {f.message}" + (f" -> {f.remedy}" if f.remedy else ""))
    return "\n".join(lines)


#: most samples per channel a command may be asked to generate (``simulate``, ``design-input``):
#: 5.5 h at 100 Hz; a simulated flight holds some 40 channels, so this is about 640 MB of data
MAX_GENERATED_SAMPLES = 2_000_000


def check_generated_size(duration_s: float, dt_s: float, what: str) -> None:
    """Refuse a duration and sample interval that would make more than :data:`MAX_GENERATED_SAMPLES`.

    Parameters
    ----------
    duration_s : float
        Record length, s.
    dt_s : float
        Sample interval, s.
    what : str
        The options, for the message ("--duration / --rate").

    Raises
    ------
    ConfigError
        Not finite, not positive, or too many samples.
    """
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ConfigError(f"--duration {duration_s!r}: must be a positive number of seconds")
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ConfigError(f"{what}: the sample interval {dt_s!r} s must be a positive number")
    n = duration_s / dt_s
    if n > MAX_GENERATED_SAMPLES:
        raise ConfigError(f"{what}: {duration_s:g} s every {dt_s:g} s is {n:.3g} samples, more than "
                          f"{MAX_GENERATED_SAMPLES:,}; shorten the record or sample more slowly")


def check_log(path: str) -> str:
    """``path`` if it can be read as a flight log (a regular file, or a folder of topic files), else
    an :class:`InputError`: the check :func:`fdtool.io.classify_input` makes before anything opens
    it, for commands whose library function looks at the path first (a link loop is not "no such
    file", and a named pipe must not be opened)."""
    from ..errors import ReaderError
    from ..io import classify_input

    try:
        classify_input(path)
    except ReaderError as e:
        raise InputError(str(e)) from None
    return path


def check_outputs(folders: Sequence[str | Any], overwrite: bool) -> None:
    """Refuse, before any work, results folders that exist (unless ``overwrite``) or whose parent
    cannot be written (:class:`InputError`, naming the folder)."""
    import os
    from pathlib import Path

    from ..atomic import check_writable
    from ..errors import OutputError

    for f in folders:
        p = Path(f)
        if os.path.lexists(p) and not overwrite:
            raise InputError(f"{p} exists; use --overwrite to replace it")
        parent = p.parent
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent  # the folders to be made: the first one that exists must be writable
        try:
            check_writable(parent)
        except (OutputError, OSError) as e:
            raise InputError(str(e)) from None


class InputError(click.ClickException):
    """An FdtoolError shown as one line with exit status 2 (also under click's own runner)."""

    exit_code = 2

    def show(self, file=None) -> None:  # noqa: ANN001 - click's signature
        click.echo(f"fdtool: error: {self.message}", err=True)
