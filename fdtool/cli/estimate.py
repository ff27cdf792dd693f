"""``fdtool estimate``: stability and control derivatives of one log, with both standard errors."""

from __future__ import annotations

import click

from ..errors import FdtoolError
from .options import InputError, check_log, segment_option


@click.command("estimate")
@click.argument("log", type=click.Path(path_type=str))
@click.option("--aircraft", required=True, type=click.Path(path_type=str),
              help="Aircraft config (TOML): geometry, mass, inertia, channel map, optional [models].")
@click.option("--method", type=click.Choice(["ee", "fd", "both"]), default=None,
              help="Equation error (time domain), frequency domain, or both (default: settings, ee+fd).")
@segment_option
@click.option("--settings", "settings_file", type=click.Path(path_type=str), default=None,
              help="Settings TOML ([estimation], [resample], [maneuvers]).")
@click.option("--set", "sets", multiple=True, metavar="SECTION.KEY=VALUE",
              help="Override a setting, e.g. estimation.stepwise=true (repeatable).")
@click.option("--rate", "rate_hz", type=float, default=None, help="Analysis sample rate, Hz.")
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=str),
              help="Output folder for derivatives.csv/.json and plots (must not exist).")
@click.option("--no-figures", is_flag=True, help="Do not write the PNG plots.")
@click.option("--overwrite", is_flag=True, help="Replace an existing output folder.")
@click.pass_context
def estimate_cmd(ctx: click.Context, log: str, aircraft: str, method: str | None,
                 segment: tuple[tuple[float, float], ...], settings_file: str | None, sets: tuple[str, ...],
                 rate_hz: float | None, out_dir: str, no_figures: bool, overwrite: bool) -> None:
    """Estimate the derivatives of LOG on its maneuvers (detected, or --segment) and write them to OUT."""
    from ..estimation.api import estimate_file
    from ..settings import Settings
    from .identify import parse_sets

    if rate_hz is not None and not rate_hz > 0:
        raise click.BadParameter(f"{rate_hz!r} must be a positive rate in Hz", param_hint="--rate")
    methods = None if method is None else (("ee", "fd") if method == "both" else (method,))
    try:
        settings = Settings.from_toml(settings_file, overrides=parse_sets(sets))
        check_log(log)
        run = estimate_file(log, aircraft, out_dir, settings=settings, segments=segment, methods=methods,
                            rate_hz=rate_hz, overwrite=overwrite, figures=not no_figures)
    except FdtoolError as e:
        if (ctx.obj or {}).get("debug"):
            raise
        raise InputError(str(e)) from None
    click.echo(run.summary())
    click.echo(f"wrote {out_dir}/derivatives.csv, derivatives.json" + ("" if no_figures else " and plots"))
