"""``fdtool compat``: data compatibility (kinematic reconstruction, instrument errors) of one log."""

from __future__ import annotations

import click

from ..errors import FdtoolError
from .options import InputError, check_log


def _read_options(values: tuple[str, ...]) -> dict[str, object]:
    """``key=value`` reader options; the value is read as TOML (``0.0249``, ``"harv"``) or a string."""
    from .identify import parse_sets

    for v in values:
        if "=" not in v or not v.partition("=")[0].strip():
            raise click.BadParameter(f"{v!r} is not key=value", param_hint="--read")
    # the --set parser with a section of its own: one way to read a value on the command line
    return {k.partition(".")[2]: val for k, val in parse_sets([f"read.{v}" for v in values]).items()}


@click.command("compat")
@click.argument("log", type=click.Path(path_type=str))
@click.option("--aircraft", required=True, type=click.Path(path_type=str),
              help="Aircraft config (TOML): channel map and sensor positions.")
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=str),
              help="Output folder for compat.json, compat.csv and the plots (must not exist).")
@click.option("--segment", "segments", multiple=True, metavar="START:END",
              help="Time range in s from the flight start, fitted with its own initial states (repeatable).")
@click.option("--rate", "rate_hz", type=float, default=None, help="Analysis sample rate, Hz.")
@click.option("--settings", "settings_file", type=click.Path(path_type=str), default=None,
              help="Settings TOML ([compat], [resample] sections).")
@click.option("--set", "sets", multiple=True, metavar="SECTION.KEY=VALUE",
              help="Override a setting, e.g. compat.wind=true (repeatable).")
@click.option("--read", "read_opts", multiple=True, metavar="KEY=VALUE",
              help="Reader option, e.g. dt=0.0249 to time a matrix's rows at a fixed interval (repeatable).")
@click.option("--no-figures", is_flag=True, help="Do not write the PNG plots.")
@click.option("--overwrite", is_flag=True, help="Replace an existing output folder.")
@click.pass_context
def compat_cmd(ctx: click.Context, log: str, aircraft: str, out_dir: str, segments: tuple[str, ...],
               rate_hz: float | None, settings_file: str | None, sets: tuple[str, ...],
               read_opts: tuple[str, ...], no_figures: bool, overwrite: bool) -> None:
    """Estimate instrument errors of LOG by kinematic reconstruction and write them to OUT."""
    from ..kinematics.run import compat_file
    from ..settings import Settings
    from .identify import parse_segments, parse_sets

    segs = parse_segments(segments)
    if rate_hz is not None and not rate_hz > 0:
        raise click.BadParameter(f"{rate_hz!r} must be a positive rate in Hz", param_hint="--rate")
    try:
        settings = Settings.from_toml(settings_file, overrides=parse_sets(sets))
        check_log(log)
        res = compat_file(log, aircraft, out_dir, settings=settings, segments=segs, rate_hz=rate_hz,
                          overwrite=overwrite, figures=not no_figures, read_options=_read_options(read_opts))
    except FdtoolError as e:
        if (ctx.obj or {}).get("debug"):
            raise
        raise InputError(str(e)) from None
    click.echo(res.summary())
    click.echo(f"wrote {out_dir}/compat.json, compat.csv" + ("" if no_figures else " and plots"))
