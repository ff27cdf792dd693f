"""``fdtool info``: what is in a log (format, start, duration, channels, canonical coverage)."""

from __future__ import annotations

import json

import click

from ..errors import FdtoolError
from .options import InputError


@click.command("info")
@click.argument("logs", nargs=-1, required=True, type=click.Path(path_type=str))
@click.option("--aircraft", "aircraft", type=click.Path(path_type=str), default=None,
              help="Aircraft config (TOML): report which canonical channels its map finds and which are missing.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
@click.option("--format", "fmt", default=None, help="Log format (csv, parquet, mcap, ulog, dataflash); default: detect.")
@click.pass_context
def info(ctx: click.Context, logs: tuple[str, ...], aircraft: str | None, as_json: bool, fmt: str | None) -> None:
    """Describe LOG: format, start time, duration, every channel with unit, samples, rate and gaps.

    Several LOGs are read as the files of one flight (CSV topic exports).
    """
    from ..io.summary import format_text, info as _info

    try:
        d = _info(list(logs), aircraft=aircraft, format=fmt)
    except FdtoolError as e:
        if (ctx.obj or {}).get("debug"):
            raise
        raise InputError(str(e)) from None
    click.echo(json.dumps(d, indent=None if as_json else 2, default=str) if as_json else format_text(d))
