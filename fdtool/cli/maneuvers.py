"""``fdtool maneuvers``: the maneuvers of one log, rated, with their evidence.

The pipeline of ``fdtool identify`` up to maneuver detection: the same analysis rate and
the same ``maneuvers.csv`` / ``maneuvers.json`` / ``figures/timeline.png``.
"""

from __future__ import annotations

import math
from typing import Sequence

import click

from ..vocabulary import Segment
from .options import (aircraft_option, build_settings, no_figures_option, out_option, overwrite_option,
                      rate_option, run_stage, segment_option, set_option, settings_option)


def segments_table(segments: Sequence[Segment]) -> str:
    """A fixed-width table of segments for the console (times s, frequency Hz)."""
    head = (f"{'t_start':>8} {'t_end':>8}  {'axis':<12} {'kind':<9} {'rating':<6} {'controls':<8} {'snr':>7} "
            f"{'max|r|':>6} {'f_Hz':>5} {'cond':>7}")
    lines = [head]
    for s in segments:
        cond = f"{s.condition_number:7.1f}" if math.isfinite(s.condition_number) else "    inf"
        lines.append(f"{s.t_start:8.2f} {s.t_end:8.2f}  {s.axis:<12} {s.kind:<9} {s.rating:<6} "
                     f"{','.join(s.controls):<8} {s.snr:7.1f} {s.max_corr:6.2f} {s.dominant_freq_hz:5.2f} {cond}")
    return "\n".join(lines)


@click.command("maneuvers")
@click.argument("log", type=click.Path(path_type=str))
@aircraft_option(help="Aircraft config (TOML): channel map, geometry, mass.")
@out_option("Results folder (must not exist): maneuvers.csv, maneuvers.json, figures/timeline.png, outcome.json.")
@segment_option
@rate_option
@settings_option
@set_option
@no_figures_option
@overwrite_option
@click.pass_context
def maneuvers_cmd(ctx: click.Context, log: str, aircraft: str, out: str, segment: tuple[tuple[float, float], ...],
                  rate_hz: float | None, settings_file: str | None, sets: tuple[str, ...], no_figures: bool,
                  overwrite: bool) -> None:
    """Find the maneuvers of a flight log and rate them (good / usable / poor)."""
    settings = build_settings(settings_file, segments=segment, sets=sets, resample__rate_hz=rate_hz,
                              report__figures=False if no_figures else None)
    o = run_stage(ctx, log, aircraft, out, settings, overwrite, "maneuvers")
    s = o.summary
    click.echo(f"{o.flight_id}: {len(o.segments)} maneuver(s) in {s['duration_s']:.1f} s at {s['rate_hz']:.4g} Hz")
    if o.segments:
        click.echo(segments_table(o.segments))
    click.echo(f"wrote {out}/maneuvers.csv, maneuvers.json" + (" and figures" if settings.report.figures else ""))
