"""``fdtool compat``: data compatibility (kinematic reconstruction, instrument errors) of one log.

The pipeline of ``fdtool identify`` up to its compatibility stage: the same maneuvers
(detected, or ``--segment``), the same analysis rate, the same files.
"""

from __future__ import annotations

import click

from .options import (aircraft_option, build_settings, no_figures_option, out_option, overwrite_option, rate_option,
                      run_stage, segment_option, set_option, settings_option)


@click.command("compat")
@click.argument("log", type=click.Path(path_type=str))
@aircraft_option(help="Aircraft config (TOML): channel map and sensor positions.")
@out_option("Results folder (must not exist): maneuvers.csv/.json, compat.json, compat.csv, figures/, outcome.json.")
@segment_option
@rate_option
@settings_option
@set_option
@no_figures_option
@overwrite_option
@click.pass_context
def compat_cmd(ctx: click.Context, log: str, aircraft: str, out: str, segment: tuple[tuple[float, float], ...],
               rate_hz: float | None, settings_file: str | None, sets: tuple[str, ...], no_figures: bool,
               overwrite: bool) -> None:
    """Estimate instrument errors of LOG by kinematic reconstruction on its maneuvers and write them to OUT."""
    settings = build_settings(settings_file, segments=segment, sets=sets, resample__rate_hz=rate_hz,
                              report__figures=False if no_figures else None)
    o = run_stage(ctx, log, aircraft, out, settings, overwrite, "compat")
    click.echo(o.compat.summary())
    click.echo(f"wrote {out}/compat.json, compat.csv" + ("" if no_figures else " and figures"))
