"""``fdtool baseline``: store the derivative tables of identified flights as a regression baseline."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("baseline")
@click.argument("results", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--out", "out", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Baseline file (JSON), e.g. baselines/sample_flights.json.")
@click.option("--update", is_flag=True, help="Change an existing baseline (lists what changed).")
def baseline_cmd(results: tuple[Path, ...], out: Path, update: bool) -> None:
    """Make (or --update) a baseline from results folders written by `fdtool identify` or `batch`."""
    from ..regression import write_baseline

    path, changes = write_baseline(list(results), out, update=update)
    if update:
        if changes:
            click.echo(f"{path}: updated, {len(changes)} change(s):")
            for c in changes:
                click.echo(f"  {c}")
        else:
            click.echo(f"{path}: updated, no changes")
    else:
        click.echo(f"{path}: written")
