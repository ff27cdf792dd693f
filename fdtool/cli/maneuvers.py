"""``fdtool maneuvers LOG --aircraft CFG --out DIR``: find and rate the maneuvers of a flight.

Writes ``maneuvers.csv``, ``maneuvers.json`` and ``timeline.png`` into DIR and
prints a table.  ``--segment START:END`` (repeatable) rates those ranges
instead of detecting.  Existing outputs are kept unless ``--overwrite``.
"""

from __future__ import annotations

import math

import click

from .options import check_log, segment_option


def _table(segments) -> str:
    head = f"{'t_start':>8} {'t_end':>8}  {'axis':<12} {'kind':<9} {'rating':<6} {'controls':<8} {'snr':>7} {'max|r|':>6} {'f_Hz':>5} {'cond':>7}"
    lines = [head]
    for s in segments:
        cond = f"{s.condition_number:7.1f}" if math.isfinite(s.condition_number) else "    inf"
        lines.append(f"{s.t_start:8.2f} {s.t_end:8.2f}  {s.axis:<12} {s.kind:<9} {s.rating:<6} "
                     f"{','.join(s.controls):<8} {s.snr:7.1f} {s.max_corr:6.2f} {s.dominant_freq_hz:5.2f} {cond}")
    return "\n".join(lines)


@click.command("maneuvers")
@click.argument("log", type=click.Path())
@click.option("--aircraft", "-a", "aircraft", required=True, type=click.Path(dir_okay=False),
              help="Aircraft config (TOML): channel map, geometry, mass.")
@click.option("--out", "-o", "out", required=True, type=click.Path(file_okay=False),
              help="Output directory for maneuvers.csv, maneuvers.json, timeline.png.")
@segment_option
@click.option("--settings", "settings_file", type=click.Path(dir_okay=False), default=None,
              help="Analysis settings (TOML, [maneuvers] table).")
@click.option("--overwrite", is_flag=True, help="Replace existing output files.")
def maneuvers_cmd(log: str, aircraft: str, out: str, segment: tuple, settings_file: str | None,
                  overwrite: bool) -> None:
    """Find the maneuvers of a flight log and rate them (good / usable / poor)."""
    from ..maneuvers.run import run_maneuvers
    from ..settings import Settings

    settings = Settings.from_toml(settings_file)
    check_log(log)
    run = run_maneuvers(log, aircraft, settings, out_dir=out, overwrite=overwrite, segments=segment)
    click.echo(f"{run.flight.flight_id}: {len(run.segments)} maneuver(s) in {run.flight.duration:.1f} s "
               f"at {1.0 / run.flight.dt:.4g} Hz")
    if run.segments:
        click.echo(_table(run.segments))
    for name, p in run.files.items():
        click.echo(f"wrote {p}")
