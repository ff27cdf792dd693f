"""``fdtool batch``: identify many flights (resumable, isolated), then the campaign summary and report.

Exit status: 0 every flight identified or up to date; 1 a flight failed (in its
analysis, or its worker died or ran past ``--timeout-s``; the others are written);
2 usage or input error (bad options, settings or aircraft config, an output folder
that cannot be written, every flight unreadable).
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import click


@click.command("batch")
@click.argument("inputs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--aircraft", "aircraft", required=True, type=click.Path(path_type=Path), help="Aircraft config (TOML).")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Campaign folder: OUT/<flight_id>/, summary.csv, campaign.html.")
@click.option("--settings", "settings_file", type=click.Path(dir_okay=False), default=None, help="Settings (TOML).")
@click.option("--method", type=click.Choice(["ee", "fd", "both"]), default=None, help="Estimation method(s).")
@click.option("--set", "sets", multiple=True, metavar="SECTION.KEY=VALUE", help="Override one setting (repeatable).")
@click.option("--jobs", type=int, default=1, show_default=True, help="Worker processes (0 = one per CPU).")
@click.option("--executor", type=click.Choice(["local", "dask"]), default="local", show_default=True,
              help="Local process pool, or a Dask cluster (needs the 'dask' extra).")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Dask scheduler address (tcp://host:8786); a local Dask cluster when omitted.")
@click.option("--timeout-s", "timeout_s", type=float, default=None, metavar="SECONDS",
              help="Time limit per flight: a flight still running after it is stopped and fails (local executor).")
@click.option("--no-resume", "no_resume", is_flag=True, help="Redo flights whose results are up to date.")
@click.option("--overwrite", is_flag=True, help="Replace out-of-date results of a flight.")
@click.option("--json", "as_json", is_flag=True, help="Print only a JSON document on stdout.")
@click.option("-q", "--quiet", is_flag=True, help="No progress on stderr.")
def batch_cmd(inputs: tuple[Path, ...], aircraft: Path, out: Path, settings_file: str | None, method: str | None,
              sets: tuple[str, ...], jobs: int, executor: str, scheduler: str | None, timeout_s: float | None,
              no_resume: bool, overwrite: bool, as_json: bool, quiet: bool) -> None:
    """Identify INPUTS (log files) one isolated job each; skip flights already done with the same settings."""
    from ..pipeline import run_batch
    from ..report.tables import dumps_json
    from .identify import build_settings

    settings = build_settings(settings_file, method, sets=sets)
    quiet_p = quiet or as_json
    res = run_batch(list(inputs), aircraft, settings, out, jobs=jobs, executor=executor, scheduler=scheduler,
                    timeout_s=timeout_s, resume=not no_resume, overwrite=overwrite or no_resume, campaign=True,
                    command_line=shlex.join(["fdtool", "batch", *map(str, inputs)]),
                    progress=None if quiet_p else (lambda m: click.echo(m, err=True)))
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
