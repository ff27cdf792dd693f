"""Reusable command-line pieces: ``--segment START:END`` (repeatable) and :class:`InputError`.

Every command that uses maneuvers (``maneuvers``, ``estimate``, ``compat``,
``identify``) takes manual segments the same way::

    from .options import segment_option

    @click.command()
    @segment_option
    def cmd(segment: tuple[tuple[float, float], ...]) -> None: ...

The option's value is a tuple of ``(start, end)`` pairs in seconds from the
flight start; an empty tuple when not given (detection then runs).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import click

from ..errors import ConfigError


def parse_segment(text: str) -> tuple[float, float]:
    """``"START:END"`` (seconds from the flight start) → ``(start, end)``.

    Raises
    ------
    ConfigError
        One line naming the value when it is not two finite numbers with END > START.
    """
    a, sep, b = str(text).strip().partition(":")
    try:
        if not sep:
            raise ValueError
        t0, t1 = float(a), float(b)
    except ValueError:
        raise ConfigError(f"segment {text!r} is not START:END in seconds from the flight start (e.g. 12.5:30)") from None
    if not (math.isfinite(t0) and math.isfinite(t1)):
        raise ConfigError(f"segment {text!r}: START and END must be finite numbers of seconds")
    if not t1 > t0:
        raise ConfigError(f"segment {text!r}: END must be after START")
    return t0, t1


def parse_segments(values: Sequence[str]) -> tuple[tuple[float, float], ...]:
    """Several ``START:END`` strings → pairs (see :func:`parse_segment`)."""
    return tuple(parse_segment(v) for v in values)


def _callback(ctx: click.Context, param: click.Parameter, value: Sequence[str]) -> tuple[tuple[float, float], ...]:
    try:
        return parse_segments(value or ())
    except ConfigError as e:
        raise click.BadParameter(str(e), ctx=ctx, param=param) from None


def segment_option(f: Callable[..., Any]) -> Callable[..., Any]:
    """Click decorator adding ``--segment START:END`` (repeatable) as ``segment``: tuple of (float, float)."""
    return click.option(
        "--segment", "segment", multiple=True, metavar="START:END", callback=_callback,
        help="Maneuver time range, s from the flight start (repeatable); replaces detection.",
    )(f)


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


class InputError(click.ClickException):
    """An FdtoolError shown as one line with exit status 2 (also under click's own runner)."""

    exit_code = 2

    def show(self, file=None) -> None:  # noqa: ANN001 - click's signature
        click.echo(f"fdtool: error: {self.message}", err=True)
