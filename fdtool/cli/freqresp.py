"""``fdtool freqresp``: frequency responses with coherence and random errors of a log's outputs to its inputs."""

from __future__ import annotations

import click

from ..errors import FdtoolError
from .options import InputError, segment_option


@click.command("freqresp")
@click.argument("log", type=click.Path(path_type=str))
@click.option("--input", "inputs", multiple=True, required=True, metavar="CHANNEL",
              help="Input channel (canonical name, e.g. de); repeat for several inputs (conditioned responses).")
@click.option("--output", "outputs", multiple=True, required=True, metavar="CHANNEL",
              help="Output channel (e.g. q); repeatable.")
@click.option("--aircraft", type=click.Path(path_type=str), default=None,
              help="Aircraft config whose channel map names the log's channels (default: canonical names).")
@segment_option
@click.option("--rate", "rate_hz", type=float, default=None, help="Analysis sample rate, Hz.")
@click.option("--window", "windows", type=float, multiple=True, metavar="SECONDS",
              help="Window length, s (repeatable: a composite of several; default five from half the record).")
@click.option("--fmin", "fmin", type=float, default=None, help="Lowest frequency, Hz.")
@click.option("--fmax", "fmax", type=float, default=None, help="Highest frequency, Hz.")
@click.option("--points", type=int, default=200, show_default=True, help="Log-spaced frequencies.")
@click.option("--overlap", type=float, default=0.8, show_default=True, help="Window overlap (0..1).")
@click.option("--out", "out_dir", required=True, type=click.Path(path_type=str),
              help="Output folder for freqresp.csv/.json and the Bode plots (must not exist).")
@click.option("--no-figures", is_flag=True, help="Do not draw the Bode plots.")
@click.option("--overwrite", is_flag=True, help="Replace an existing output folder.")
@click.pass_context
def freqresp_cmd(ctx: click.Context, log: str, inputs: tuple[str, ...], outputs: tuple[str, ...],
                 aircraft: str | None, segment: tuple[tuple[float, float], ...], rate_hz: float | None,
                 windows: tuple[float, ...], fmin: float | None, fmax: float | None, points: int, overlap: float,
                 out_dir: str, no_figures: bool, overwrite: bool) -> None:
    """Frequency responses of the OUTPUT channels of LOG to its INPUT channels, written to OUT."""
    from ..report.freqresp import frequency_response_file

    if len(segment) > 1:
        raise click.BadParameter("give at most one --segment (one record per frequency response)",
                                 param_hint="--segment")
    if rate_hz is not None and not rate_hz > 0:
        raise click.BadParameter(f"{rate_hz!r} must be a positive rate in Hz", param_hint="--rate")
    if points < 4:
        raise click.BadParameter(f"{points} is too few frequencies (at least 4)", param_hint="--points")
    try:
        run = frequency_response_file(log, inputs, outputs, out_dir, aircraft=aircraft,
                                      segment=segment[0] if segment else None, rate_hz=rate_hz,
                                      window_s=windows or None, freq_min_hz=fmin, freq_max_hz=fmax, n_freq=points,
                                      overlap=overlap, overwrite=overwrite, figures=not no_figures)
    except FdtoolError as e:
        if (ctx.obj or {}).get("debug"):
            raise
        raise InputError(str(e)) from None
    click.echo(run.summary())
    click.echo(f"wrote {out_dir}/freqresp.csv, freqresp.json" + ("" if no_figures else " and Bode plots"))
