"""``fdtool blend``: carry the blended derivatives from flight to flight (seed 002 Kalman blending)."""

from __future__ import annotations

from pathlib import Path

import click


@click.command("blend")
@click.argument("results", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--aircraft", "aircraft", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Aircraft config; its [aero] values are the prior of a new history.")
@click.option("--out", "out", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Blended-state file (JSON), created or updated; flights already in it are skipped.")
@click.option("--method", type=click.Choice(["ee", "fd"]), default="ee", show_default=True,
              help="Which estimation method's derivatives to blend.")
@click.option("--json", "as_json", is_flag=True, help="Print the blended state as JSON.")
def blend_cmd(results: tuple[Path, ...], aircraft: Path, out: Path, method: str, as_json: bool) -> None:
    """Blend results folders (written by `fdtool identify` or `batch`) into the fleet history OUT."""
    from ..changes.fleet import blend_results
    from ..report.tables import dumps_json

    upd = blend_results(list(results), aircraft, out, method=method)
    if as_json:
        click.echo(dumps_json(upd.state.to_dict()), nl=False)
        return
    click.echo(f"{upd.path}: {len(upd.added)} flight(s) blended, {len(upd.skipped)} already in it or failed "
               f"({len(upd.state.flights)} in the history)")
    st = upd.state.state
    for name, v, s in zip(st.names, st.values, st.stderr()):
        click.echo(f"  {name:<28} {v:>12.5g} ± {s:.2g}")
