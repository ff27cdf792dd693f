"""The command line's progress display: a :mod:`logging` handler on the ``fdtool`` loggers.

The library says what it is doing through :mod:`logging` (``fdtool.pipeline``: one line per
stage of a flight; ``fdtool.batch``: one line per finished flight) and never configures
logging itself.  The commands install :class:`ProgressHandler` once (:func:`install`):
INFO lines go to stderr, stage lines indented under their flight; ``-q`` (or ``--json``)
raises the level to WARNING, so only warnings and errors remain.
"""

from __future__ import annotations

import logging

import click

#: the logger every fdtool module's logger descends from
ROOT = "fdtool"


class ProgressHandler(logging.Handler):
    """Writes fdtool's log records to stderr, one line each (``fdtool: warning: ...`` above INFO)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            msg = record.getMessage()
            if record.levelno > logging.INFO:
                msg = f"fdtool: {record.levelname.lower()}: {msg}"
            elif record.name == f"{ROOT}.pipeline":
                msg = f"  {msg}"  # a stage, under the flight's line
            click.echo(msg, err=True)
        except Exception:  # a broken stderr must not break the analysis
            self.handleError(record)


def install(quiet: bool = False) -> ProgressHandler:
    """Show fdtool's progress on stderr (replacing a handler installed before); ``quiet``: warnings only."""
    logger = logging.getLogger(ROOT)
    for h in list(logger.handlers):
        if isinstance(h, ProgressHandler):
            logger.removeHandler(h)
    handler = ProgressHandler()
    logger.addHandler(handler)
    logger.setLevel(logging.WARNING if quiet else logging.INFO)
    logger.propagate = False  # the display is this handler; an application's root handlers would repeat it
    return handler
