"""``fdtool design-input``: design an excitation input, write its CSV and a plot of signals and spectra."""

from __future__ import annotations

import math

import click

from ..errors import ConfigError
from .options import check_generated_size


def _amps(text: str | None, n: int, axes: tuple[str, ...]) -> list[float]:
    """``--amp`` (deg; throttle as fraction), one value or a ``/``-separated list per axis, to rad."""
    if text is None:
        vals = [1.0]
    else:
        try:
            vals = [float(x) for x in str(text).split("/")]
        except ValueError:
            raise ConfigError(f"--amp {text!r} is not a number or a '/'-separated list") from None
    if len(vals) == 1:
        vals = vals * n
    if len(vals) != n:
        raise ConfigError(f"--amp has {len(vals)} values for {n} axes")
    return [v if a == "throttle" else v * math.pi / 180.0 for v, a in zip(vals, axes)]


@click.command("design-input")
@click.option("--axes", required=True, help="Control channels, comma-separated (de,da,dr).")
@click.option("--duration", "duration", type=float, required=True,
              help="Multisine record length, or window per axis for the other kinds, s.")
@click.option("--fmax", type=float, required=True, help="Highest frequency, Hz.")
@click.option("--fmin", type=float, default=None, help="Lowest frequency, Hz (multisine default 2/T).")
@click.option("--amp", default=None, help="Peak amplitude per axis, deg: one value or a '/'-separated list (2/2/1.5).")
@click.option("--kind", type=click.Choice(["multisine", "sweep", "doublet", "3211"]), default="multisine",
              show_default=True, help="Input type.")
@click.option("--dt", type=float, default=0.02, show_default=True, help="Sample interval, s.")
@click.option("--width", type=float, default=None, help="Doublet half-width, s (default from the band).")
@click.option("--step", type=float, default=None, help="3-2-1-1 unit step, s (default from the band).")
@click.option("--sweep", type=click.Choice(["linear", "log"]), default="linear", show_default=True,
              help="Sweep law.")
@click.option("-o", "--output", "output", required=True, type=click.Path(dir_okay=False, path_type=str),
              help="CSV to write (the plot goes beside it as .png).")
@click.option("--overwrite", is_flag=True, help="Replace existing outputs.")
@click.option("--no-plot", is_flag=True, help="Do not write the PNG.")
def design_input(axes: str, duration: float, fmax: float, fmin: float | None, amp: str | None, kind: str,
                 dt: float, width: float | None, step: float | None, sweep: str, output: str,
                 overwrite: bool, no_plot: bool) -> None:
    """Design an input (orthogonal multisine, sweep, doublet or 3-2-1-1) and write FILE.csv and FILE.png.

    The CSV (`time [s]`, `de [deg]`, ...) can be given to `fdtool simulate --input FILE.csv`.
    Prints the relative peak factor and the frequency content of each axis.
    """
    from ..sim.inputs import design_input as _design

    names = tuple(a.strip() for a in axes.split(",") if a.strip())
    # a multisine spans --duration; the other kinds one window of it per axis
    check_generated_size(duration * (1 if kind == "multisine" else max(1, len(names))), dt, "--duration / --dt")
    design = _design(names, duration, fmax, f_min_hz=fmin, amplitudes=_amps(amp, len(names), names), kind=kind,
                     dt=dt, width_s=width, step_s=step, sweep=sweep)
    csv_path, png_path = design.write(output, overwrite=overwrite, plot=not no_plot)
    click.echo(design.summary())
    click.echo(f"wrote {csv_path}" + (f" and {png_path}" if png_path else ""))
