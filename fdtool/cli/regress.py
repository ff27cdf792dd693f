"""``fdtool regress``: compare current estimates with a baseline (exit 0 pass, 1 regressed, 2 usage/input error)."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .options import aircraft_option, build_settings, command_line, json_option, out_option, set_option, settings_option


@click.command("regress")
@click.argument("inputs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--baseline", "baseline", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Baseline file written by `fdtool baseline`.")
@click.option("--tolerance-sigma", "tol_sigma", type=float, default=None,
              help="Tolerance in combined standard errors (default 1 when no other tolerance is given).")
@click.option("--tolerance-rel", "tol_rel", type=float, default=None, help="Relative tolerance (0.02 = 2 %).")
@click.option("--tolerances", "tol_file", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="TOML with [default] and per-parameter [parameters] tolerances.")
@click.option("--junit", "junit", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Write JUnit XML for CI systems.")
@aircraft_option(required=False, help="Aircraft config, needed when INPUTS are logs to identify first.")
@settings_option
@set_option
@out_option("Keep the results of identified logs here (a temporary folder otherwise).", required=False)
@click.option("--jobs", type=int, default=1, show_default=True, help="Logs identified in parallel.")
@click.option("--overwrite", is_flag=True, help="Replace an existing --junit file.")
@json_option
@click.option("-q", "--quiet", is_flag=True, help="Print only the parameters that moved (no progress).")
def regress_cmd(inputs: tuple[Path, ...], baseline: Path, tol_sigma: float | None, tol_rel: float | None,
                tol_file: Path | None, junit: Path | None, aircraft: str | None, settings_file: str | None,
                sets: tuple[str, ...], out: str | None, jobs: int, overwrite: bool, as_json: bool,
                quiet: bool) -> None:
    """Compare results folders (or logs, identified first) with BASELINE parameter by parameter."""
    from ..regression import Tolerances, regress, write_junit
    from ..report.tables import dumps_json
    from .progress import install

    tol = Tolerances.from_toml(tol_file, sigma=tol_sigma, rel=tol_rel)
    if junit is not None and junit.exists() and not overwrite:
        from ..errors import FdtoolError

        raise FdtoolError(f"{junit} exists; use --overwrite to replace it")
    settings = build_settings(settings_file, sets=sets)
    install(quiet=quiet or as_json)
    report = regress(baseline, list(inputs), tol, aircraft=aircraft, settings=settings, out_dir=out, jobs=jobs,
                     command_line=command_line("regress", inputs))
    if junit is not None:
        write_junit(report, junit, overwrite=True)
    if as_json:
        click.echo(dumps_json(report.to_dict()), nl=False)
    else:
        click.echo(report.format_table(only_failures=quiet))
        click.echo("PASSED" if report.passed else "REGRESSED")
    sys.exit(report.exit_code)
