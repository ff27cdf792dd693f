"""``fdtool batch``: identify many flights (resumable, isolated), then the campaign summary and report.

Exit status: 0 every flight identified or up to date; 1 a flight failed (in its
analysis, or its worker died or ran past ``--timeout-s``; the others are written);
2 usage or input error (bad options, settings or aircraft config, an output folder
that cannot be written, every flight unreadable).
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .options import (aircraft_option, build_settings, command_line, json_option, method_option, out_option,
                      no_figures_option, overwrite_option, quiet_option, set_option, settings_option)


@click.command("batch")
@click.argument("inputs", nargs=-1, required=True, type=click.Path(path_type=Path))
@aircraft_option()
@out_option("Campaign folder: OUT/<flight_id>/, summary.csv, campaign.html.")
@settings_option
@method_option
@set_option
@click.option("--jobs", type=int, default=1, show_default=True, help="Worker processes (0 = one per CPU).")
@click.option("--executor", type=click.Choice(["local", "dask"]), default="local", show_default=True,
              help="Local process pool, or a Dask cluster (needs the 'dask' extra).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Dask scheduler address (tcp://host:8786); a local Dask cluster when omitted.")
@click.option("--timeout-s", "timeout_s", type=float, default=None, metavar="SECONDS",
              help="Time limit per flight: a flight still running after it is stopped and fails (local executor).")
@click.option("--no-resume", "no_resume", is_flag=True, help="Redo flights whose results are up to date.")
@overwrite_option
@no_figures_option
@json_option
@quiet_option
def batch_cmd(inputs: tuple[Path, ...], aircraft: str, out: str, settings_file: str | None, method: str | None,
              sets: tuple[str, ...], jobs: int, executor: str, scheduler: str | None, timeout_s: float | None,
              no_resume: bool, overwrite: bool, no_figures: bool, as_json: bool, quiet: bool) -> None:
    """Identify INPUTS (log files) one isolated job each; skip flights already done with the same settings."""
    from ..batch import run_batch
    from ..report.tables import dumps_json
    from .progress import install

    settings = build_settings(settings_file, method, sets=sets, report__figures=False if no_figures else None)
    install(quiet=quiet or as_json)
    res = run_batch(list(inputs), aircraft, settings, out, jobs=jobs, executor=executor, scheduler=scheduler,
                    timeout_s=timeout_s, resume=not no_resume, overwrite=overwrite or no_resume, campaign=True,
                    command_line=command_line("batch", inputs))
    if as_json:
        click.echo(dumps_json({"exit_code": res.exit_code, "summary_csv": res.summary_csv,
                               "report_html": res.report_html, "flights": [o.to_dict() for o in res.outcomes]}),
                   nl=False)
    else:
        for o in res.outcomes:
            if o.status == "failed":
                click.echo(f"fdtool: error: {o.flight_id}: {o.error}", err=True)
        click.echo(f"{res.n_ok} identified, {res.n_skipped} up to date, {res.n_failed} failed; "
                   f"summary {res.summary_csv}; report {res.report_html}")
    sys.exit(res.exit_code)
