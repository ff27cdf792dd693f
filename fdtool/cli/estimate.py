"""``fdtool estimate``: stability and control derivatives of one log, with both standard errors.

The pipeline of ``fdtool identify`` without its report page: the same maneuvers, the same
data-compatibility corrections, the same numbers and the same table files.
"""

from __future__ import annotations

import click

from .options import (aircraft_option, build_settings, method_option, no_figures_option, out_option,
                      overwrite_option, rate_option, run_stage, segment_option, set_option, settings_option)


@click.command("estimate")
@click.argument("logs", nargs=-1, required=True, type=click.Path(path_type=str))
@aircraft_option(help="Aircraft config (TOML): geometry, mass, inertia, channel map, optional [models].")
@method_option
@segment_option
@settings_option
@set_option
@rate_option
@out_option("Results folder (must not exist): derivatives.csv/.json/.md, maneuvers.*, compat.*, figures/.")
@no_figures_option
@overwrite_option
@click.pass_context
def estimate_cmd(ctx: click.Context, logs: tuple[str, ...], aircraft: str, method: str | None,
                 segment: tuple[tuple[float, float], ...], settings_file: str | None, sets: tuple[str, ...],
                 rate_hz: float | None, out: str, no_figures: bool, overwrite: bool) -> None:
    """Estimate the derivatives of LOGS on their maneuvers (detected, or --segment) and write them to OUT.

    Several LOGS are analysed together, each file its own record and (without --segment) its own segment.
    """
    settings = build_settings(settings_file, method, segment, sets, resample__rate_hz=rate_hz,
                              report__figures=False if no_figures else None)
    o = run_stage(ctx, logs[0] if len(logs) == 1 else logs, aircraft, out, settings, overwrite, "estimate")
    segs = ", ".join(f"{s.t_start:.2f}-{s.t_end:.2f} s" for s in o.segments)
    click.echo("\n\n".join([f"{len(o.segments)} segment(s): {segs}"] + [r.summary() for r in o.results]))
    click.echo(f"wrote {out}/derivatives.csv, derivatives.json" + ("" if no_figures else " and figures"))
