"""``fdtool accommodate``: can the aircraft be trimmed and controlled after a surface jams? (seed 003)"""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import ConfigError


def _weights(text: str | None, what: str) -> list[float] | None:
    """``--q 1`` or ``--q 1,10``: a scalar (times the identity) or the diagonal."""
    if text is None:
        return None
    try:
        vals = [float(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise ConfigError(f"--{what} {text!r}: give a number or comma-separated diagonal values") from None
    if not vals:
        raise ConfigError(f"--{what}: no value given")
    return vals[0] if len(vals) == 1 else vals  # type: ignore[return-value]


@click.command("accommodate")
@click.argument("source", type=click.Path(path_type=Path))
@click.option("--failure", "failure", required=True,
              help="Stuck effectors, absolute positions: 'da:stuck=0.1rad' or 'dr:stuck=-5.7deg;dstab:stuck=1deg'.")
@click.option("--slow", default=None, help="Slow effectors, e.g. 'dstab' or 'dstab,throttle' "
                                           "(default: every healthy input that is not an engine).")
@click.option("--method", type=click.Choice(["mixer", "pi", "both"]), default="both", show_default=True,
              help="Method 1 (control mixer), Method 2 (PI-type optimal regulator) or both.")
@click.option("--aircraft", "aircraft", default=None, type=click.Path(dir_okay=False, path_type=Path),
              help="Aircraft config (needed for an identify result: geometry, mass, condition, limits).")
@click.option("--estimates", type=click.Choice(["ee", "fd"]), default="ee", show_default=True,
              help="Which estimates of an identify result to use.")
@click.option("--track", default=None, help="Outputs the PI regulator holds, e.g. 'p' or 'p,phi' (default: roll rate first).")
@click.option("--q", "q_weight", default=None, help="PI weight Q on the tracked outputs: a number or the diagonal [1].")
@click.option("--r", "r_weight", default=None, help="PI weight R on the slow effectors' rates: a number or the diagonal [1].")
@click.option("--thrust", default=None, help="Engine inputs of the thrust-only check (default: the model's throttle, "
                                             "thrust, thrust_diff).")
@click.option("--steer", default=None, help="Steering outputs of the thrust-only check (default: phi and/or gamma).")
@click.option("--samples", type=click.IntRange(min=0), default=1000, show_default=True,
              help="Parameter draws checking the linearised uncertainty (0: linearised only).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of the draws.")
@click.option("--confidence", type=float, default=0.95, show_default=True, help="Level of the intervals.")
@click.option("--duration", type=float, default=100.0, show_default=True, help="Length of the time responses, s.")
@click.option("--mixer-tolerance", type=float, default=0.1, show_default=True,
              help="Residual ratio the mixer may leave of the failure's force and moment.")
@click.option("--out", "out", required=True, type=click.Path(path_type=Path), help="Folder to write (new).")
@click.option("--no-figures", is_flag=True, help="No figures (faster).")
@click.option("--overwrite", is_flag=True, help="Replace an existing --out folder.")
def accommodate_cmd(source: Path, failure: str, slow: str | None, method: str, aircraft: Path | None, estimates: str,
                    track: str | None, q_weight: str | None, r_weight: str | None, thrust: str | None,
                    steer: str | None, samples: int, seed: int, confidence: float, duration: float,
                    mixer_tolerance: float, out: Path, no_figures: bool, overwrite: bool) -> None:
    """Failure accommodation from SOURCE: an identify result folder, a model file or an aircraft config."""
    from ..accommodation.report import accommodate_to_folder

    result, written = accommodate_to_folder(
        out, source, failure, overwrite=overwrite, figures=not no_figures, slow=slow, method=method,
        aircraft=aircraft, track=track, Q=_weights(q_weight, "q"), R=_weights(r_weight, "r"), estimates=estimates,
        thrust=thrust, steer=steer, samples=samples, seed=seed, confidence=confidence, duration_s=duration,
        mixer_tolerance=mixer_tolerance)
    for w in result.warnings:
        click.echo(f"fdtool: warning: {w}", err=True)
    click.echo(result.summary().split("\nwarning: ")[0])
    click.echo(f"wrote {out / 'accommodation.html'}, accommodation.md, accommodation.json")
