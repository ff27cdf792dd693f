"""``fdtool plan``: what to fly next, designed from an identify result and its uncertainty."""

from __future__ import annotations

import math
from pathlib import Path

import click

from ..errors import ConfigError
from .options import aircraft_option, no_figures_option, out_option, overwrite_option


def parse_amplitudes(text: str | None) -> dict[str, float]:
    """``--amplitude`` (deg): ``2`` for every control, or ``da=2,dr=3``; to rad.

    Raises
    ------
    ConfigError
        Not a number or ``control=number`` list, or a control twice.
    """
    if text is None or not text.strip():
        return {}
    out: dict[str, float] = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        if not sep:
            name, value = "*", name
        name = name.strip()
        try:
            v = float(value)
        except ValueError:
            raise ConfigError(f"--amplitude {text!r}: give degrees, one value or control=value pairs (da=2,dr=3)") from None
        if not (math.isfinite(v) and v > 0):
            raise ConfigError(f"--amplitude {text!r}: amplitudes must be positive")
        if name in out:
            raise ConfigError(f"--amplitude {text!r}: {name} is given twice")
        out[name] = math.radians(v)
    if "*" in out:
        if len(out) > 1:
            raise ConfigError(f"--amplitude {text!r}: give one value or control=value pairs, not both")
        v = out.pop("*")
        out = {c: v for c in ("de", "da", "dr", "dstab")}
    return out


@click.command("plan")
@click.argument("results", nargs=-1, required=True, type=click.Path(path_type=Path))
@aircraft_option(required=False, help="Aircraft config (default: the one in configs/ the flight was identified with).")
@click.option("--target", "target", default=None,
              help="Derivatives to improve, comma-separated (Cn_r,CY_beta); default: every one missing the goal.")
@click.option("--sigma-goal", default="10%", show_default=True,
              help="Goal per target: a percentage of the estimate (10%) or an absolute standard error (0.002).")
@click.option("--max-duration", type=float, default=60.0, show_default=True,
              help="Flight time available for the planned maneuvers, s.")
@click.option("--criterion", type=click.Choice(["D", "A", "d", "a"]), default="D", show_default=True,
              help="D-optimal (volume of the targets' confidence region) or A-optimal (sum of σ²/goal²).")
@click.option("--amplitude", default=None,
              help="Peak excitation about trim, deg: one value or da=2,dr=3 (default: the config's [planning], "
                   "else the largest perturbation flown).")
@click.option("--fmax", type=float, default=None, help="Highest design frequency, Hz (default 2).")
@click.option("--estimates", type=click.Choice(["ee", "fd"]), default="ee", show_default=True,
              help="Which estimates of the results to use.")
@click.option("--realizations", type=click.IntRange(min=0), default=2, show_default=True,
              help="Noise draws of the simulated analysis (0: the flights' own coloured-residual ratios).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of those draws.")
@out_option("Folder to write (new): plan.csv, maneuver.csv, reference.csv, plan.md, plan.html, plan.json.")
@no_figures_option
@overwrite_option
def plan_cmd(results: tuple[Path, ...], aircraft: str | None, target: str | None, sigma_goal: str,
             max_duration: float, criterion: str, amplitude: str | None, fmax: float | None, estimates: str,
             realizations: int, seed: int, out: str, no_figures: bool, overwrite: bool) -> None:
    """Design the maneuvers to fly next from RESULTS (fdtool identify result folders of the flights flown)."""
    from ..planning import PlanSettings
    from ..planning.report import plan_to_folder

    settings = PlanSettings(amplitudes=parse_amplitudes(amplitude), f_max_hz=fmax, realizations=realizations,
                            seed=seed)
    p, _ = plan_to_folder(out, list(results), overwrite=overwrite, figures=not no_figures, aircraft=aircraft,
                          targets=target, sigma_goal=sigma_goal, max_duration_s=max_duration, criterion=criterion,
                          settings=settings, estimates=estimates)
    for w in p.warnings:
        click.echo(f"fdtool: warning: {w}", err=True)
    click.echo(p.summary().split("\nwarning: ")[0])
    click.echo(f"wrote {Path(out) / 'plan.csv'}, maneuver.csv, reference.csv, plan.md, plan.html, plan.json")
