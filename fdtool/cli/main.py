"""The ``fdtool`` command group.

Commands are imported lazily (``fdtool info`` does not pay for the estimation
code).  Every :class:`~fdtool.errors.FdtoolError` becomes one line on stderr and
exit status 2; ``--debug`` shows the traceback instead.  Warnings are printed
one line each on stderr.
"""

from __future__ import annotations

import importlib
import sys
import warnings
from typing import Any

import click

from ..errors import FdtoolError
from ..version import __version__

#: command name -> "module:attribute" (add a line here for a new command)
COMMANDS: dict[str, str] = {
    "design-input": "fdtool.cli.design_input:design_input",
    "identify": "fdtool.cli.identify:identify_cmd",
    "baseline": "fdtool.cli.baseline:baseline_cmd",
    "regress": "fdtool.cli.regress:regress_cmd",
    "batch": "fdtool.cli.batch:batch_cmd",
    "info": "fdtool.cli.info:info",
    "compat": "fdtool.cli.compat:compat_cmd",
    "simulate": "fdtool.cli.simulate:simulate_cmd",
    "maneuvers": "fdtool.cli.maneuvers:maneuvers_cmd",
    "estimate": "fdtool.cli.estimate:estimate_cmd",
    "freqresp": "fdtool.cli.freqresp:freqresp_cmd",
}


class LazyGroup(click.Group):
    """A click group whose commands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        target = COMMANDS.get(cmd_name)
        if target is None:
            return None
        mod, _, attr = target.partition(":")
        return getattr(importlib.import_module(mod), attr)


def _showwarning(message: Any, category: type, filename: str, lineno: int, file: Any = None, line: Any = None) -> None:
    click.echo(f"fdtool: warning: {message}", err=True)


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="fdtool")
@click.option("--debug", is_flag=True, help="Show tracebacks of errors.")
@click.pass_context
def cli(ctx: click.Context, debug: bool) -> None:
    """fdtool: flight-test system identification, from flight logs to derivatives with confidence intervals."""
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug


def main(argv: list[str] | None = None) -> None:
    """Console entry point."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    warnings.showwarning = _showwarning  # one line per warning, no source echo
    try:
        cli.main(args=args, prog_name="fdtool", standalone_mode=False)
    except click.exceptions.Exit as e:
        sys.exit(e.exit_code)
    except click.ClickException as e:
        e.show()
        sys.exit(2 if e.exit_code in (1, 2) else e.exit_code)
    except click.exceptions.Abort:
        click.echo("fdtool: aborted", err=True)
        sys.exit(130)
    except FdtoolError as e:
        if debug:
            raise
        click.echo(f"fdtool: error: {e}", err=True)
        sys.exit(2)
    except KeyboardInterrupt:
        click.echo("fdtool: interrupted", err=True)
        sys.exit(130)
    except Exception as e:  # a bug: still one line unless --debug
        if debug:
            raise
        click.echo(f"fdtool: internal error: {type(e).__name__}: {e} (run with --debug for the traceback)", err=True)
        sys.exit(3)


if __name__ == "__main__":  # pragma: no cover
    main()
