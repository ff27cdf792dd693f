"""The ``fdtool`` command group.

Commands are imported lazily (``fdtool info`` does not pay for the estimation
code).  fdtool's own are the one-line entries of :data:`COMMANDS`; other packages add
subcommands through ``[project.entry-points."fdtool.commands"]`` (:func:`plugin_commands`).  Every :class:`~fdtool.errors.FdtoolError` and every operating-system error
(no space, read-only file system, permission denied) becomes one line on stderr and
exit status 2; ``--debug`` shows the traceback instead.  Warnings are printed
one line each on stderr.  Matplotlib keeps its cache in fdtool's own folder
(:func:`matplotlib_config_dir`), not under the home folder.
"""

from __future__ import annotations

import importlib
import os
import sys
import tempfile
import warnings
from pathlib import Path
from typing import Any

import click

from ..errors import FdtoolError, os_error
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
    "accommodate": "fdtool.cli.accommodate:accommodate_cmd",
    "blend": "fdtool.cli.blend:blend_cmd",
    "plan": "fdtool.cli.plan:plan_cmd",
}


#: entry-point group through which other packages add subcommands: ``name = "module:click_command"``
COMMAND_GROUP = "fdtool.commands"


def plugin_commands() -> dict[str, str]:
    """Subcommands other packages add (entry points of :data:`COMMAND_GROUP`), ``name -> "module:attr"``;
    they cannot replace one of fdtool's own :data:`COMMANDS`."""
    from importlib import metadata

    return {ep.name: ep.value for ep in metadata.entry_points(group=COMMAND_GROUP) if ep.name not in COMMANDS}


class LazyGroup(click.Group):
    """A click group whose commands (fdtool's and the plugins') are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({**COMMANDS, **plugin_commands()})

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        target = COMMANDS.get(cmd_name) or plugin_commands().get(cmd_name)
        if target is None:
            return None
        mod, _, attr = target.partition(":")
        try:
            cmd = getattr(importlib.import_module(mod), attr)
        except (ImportError, AttributeError) as e:
            if cmd_name in COMMANDS:
                raise
            raise click.ClickException(f"command {cmd_name!r} of a plugin cannot be loaded ({target}: {e})") from None
        if not isinstance(cmd, click.Command):
            raise click.ClickException(f"command {cmd_name!r} ({target}) is not a click command")
        return cmd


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


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split())


def matplotlib_config_dir() -> Path | None:
    """Where the command line makes matplotlib keep its configuration and font cache.

    ``$FDTOOL_CACHE_DIR/matplotlib`` when that variable is set, else
    ``<temporary folder>/fdtool-<uid>/matplotlib`` (``/tmp/fdtool-1000/matplotlib``):
    fdtool's own, per user, created private (0700) and used only if it is a real
    folder owned by this user (never a link planted by someone else).  Not under the
    home folder, which may be read-only or shared (matplotlib's default is
    ``~/.config/matplotlib`` and ``~/.cache/matplotlib``).  None when no such folder
    can be had (matplotlib then makes a temporary one itself).
    """
    base = os.environ.get("FDTOOL_CACHE_DIR")
    uid = os.getuid() if hasattr(os, "getuid") else None
    root = Path(base) if base else Path(tempfile.gettempdir()) / f"fdtool-{uid if uid is not None else 'user'}"
    d = root / "matplotlib"
    try:
        for p in (root, d):
            p.mkdir(mode=0o700, exist_ok=True)
            st = os.lstat(p)
            if not Path(p).is_dir() or os.path.islink(p) or (uid is not None and st.st_uid != uid):
                return None
        if not os.access(d, os.W_OK | os.X_OK):
            return None
    except OSError:
        return None
    return d


def _configure_matplotlib() -> None:
    """Before matplotlib is imported (it reads both variables once): the non-interactive Agg backend
    unless the user chose one (the command line only writes files; the library never switches a
    backend, which would change a notebook's), and ``MPLCONFIGDIR`` at :func:`matplotlib_config_dir`
    unless the user chose one."""
    if "matplotlib" in sys.modules:
        return
    os.environ.setdefault("MPLBACKEND", "Agg")
    if "MPLCONFIGDIR" in os.environ:
        return
    d = matplotlib_config_dir()
    if d is not None:
        os.environ["MPLCONFIGDIR"] = str(d)


def main(argv: list[str] | None = None) -> None:
    """Console entry point."""
    args = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in args
    warnings.showwarning = _showwarning  # one line per warning, no source echo
    _configure_matplotlib()
    from .progress import install

    install(quiet=True)  # warnings only; the commands that show progress lower it (unless -q)
    try:
        cli.main(args=args, prog_name="fdtool", standalone_mode=False)
    except click.exceptions.Exit as e:
        sys.exit(e.exit_code)
    except click.UsageError as e:  # one line, as every other error (click's own form takes three)
        hint = f" (see '{e.ctx.command_path} --help')" if e.ctx is not None else ""
        click.echo(f"fdtool: error: {_one_line(e.format_message())}{hint}", err=True)
        sys.exit(2)
    except click.ClickException as e:
        e.show()
        sys.exit(2 if e.exit_code in (1, 2) else e.exit_code)
    except click.exceptions.Abort:
        click.echo("fdtool: aborted", err=True)
        sys.exit(130)
    except FdtoolError as e:
        if debug:
            raise
        click.echo(f"fdtool: error: {_one_line(e)}", err=True)
        sys.exit(2)
    except KeyboardInterrupt:
        click.echo("fdtool: interrupted", err=True)
        sys.exit(130)
    except OSError as e:  # the disk or the system, not fdtool: full, read-only, no permission
        if debug:
            raise
        click.echo(f"fdtool: error: {os_error(e)}", err=True)
        sys.exit(2)
    except Exception as e:  # a bug: still one line unless --debug
        if debug:
            raise
        click.echo(f"fdtool: internal error: {type(e).__name__}: {_one_line(e)} (run with --debug for the traceback)",
                   err=True)
        sys.exit(3)


if __name__ == "__main__":  # pragma: no cover
    main()
