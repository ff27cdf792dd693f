"""``fdtool simulate``: a simulated flight log with its truth file."""

from __future__ import annotations

import math

import click

from ..errors import ConfigError
from .options import check_generated_size


def _noise_level(text: str) -> float:
    """``--noise`` as a fraction: ``0.05`` or ``5%``."""
    s = text.strip()
    try:
        v = float(s[:-1]) / 100.0 if s.endswith("%") else float(s)
    except ValueError:
        raise ConfigError(f"--noise {text!r} is not a number (0.05 or 5%)") from None
    if not 0.0 <= v <= 1.0:
        raise ConfigError(f"--noise {text!r} must be a fraction within 0..1 (0.05) or a percentage (5%)")
    return v


def _turbulence(text: str | None) -> str | float | None:
    if text is None:
        return None
    s = text.strip().lower()
    if s in ("light", "moderate", "severe"):
        return s
    try:
        v = float(s)
    except ValueError:
        raise ConfigError(f"--turbulence {text!r}: use light, moderate, severe or sigma_w in m/s") from None
    if not v >= 0:
        raise ConfigError(f"--turbulence {text!r}: sigma_w must be >= 0 m/s")
    return v


@click.command("simulate")
@click.option("--aircraft", "aircraft", required=True,
              help="Aircraft config (configs/f4.toml; or f4, b747, aerosonde).")
@click.option("--input", "input_spec", default="", show_default=False,
              help="Excitation: 'de:doublet@5,width=1,amp=2;da:doublet@20,amp=3' (s, deg) or a CSV/TOML file.")
@click.option("--noise", default=None, help="Noise level: fraction (0.05) or percentage (5%) [default: 0, or the --sensors file's].")
@click.option("--sensors", "sensors", default=None, type=click.Path(dir_okay=False, path_type=str),
              help="Sensor-spec TOML: noise_level, rate_hz, [biases], [scale_factors], [delays_s], [quantization], [colored].")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Random seed.")
@click.option("--duration", type=float, required=True, help="Flight length, s.")
@click.option("--rate", type=float, default=50.0, show_default=True, help="Log sample rate, Hz.")
@click.option("--format", "fmt", type=click.Choice(["mcap", "csv", "parquet"]), default=None,
              help="Log format (default from the suffix of -o).")
@click.option("--fidelity", type=click.Choice(["nonlinear", "linear"]), default="nonlinear", show_default=True,
              help="6-DOF nonlinear or linear state-space dynamics.")
@click.option("--turbulence", default=None, help="Dryden turbulence: light, moderate, severe or sigma_w (m/s).")
@click.option("--failure", "failure", default="", help="Failures: 'de_left:stuck@30,pos=2,eff=0.33' (s, deg).")
@click.option("--autopilot", type=click.Choice(["auto", "off", "between", "on"]), default="auto", show_default=True,
              help="Trim-holding autopilot: between maneuvers (disengaged during each maneuver and its free "
                   "response), on throughout, or off; auto = between for flights longer than 120 s.")
@click.option("-o", "--output", "output", required=True, type=click.Path(dir_okay=False, path_type=str),
              help="Log file to write (the truth goes to FILE.truth.json).")
@click.option("--overwrite", is_flag=True, help="Replace existing outputs.")
def simulate_cmd(aircraft: str, input_spec: str, noise: str | None, sensors: str | None, seed: int, duration: float, rate: float,
                 fmt: str | None, fidelity: str, turbulence: str | None, failure: str, autopilot: str, output: str,
                 overwrite: bool) -> None:
    """Simulate a flight of a reference aircraft and write FILE with FILE.truth.json (the known truth)."""
    from ..sim.simulate import simulate_to_file

    if not (math.isfinite(rate) and rate > 0):
        raise ConfigError(f"--rate must be a positive number of Hz, got {rate}")
    check_generated_size(duration, 1.0 / rate, "--duration / --rate")
    result, log, truth = simulate_to_file(
        output, aircraft, input_spec or None, duration, format=fmt, overwrite=overwrite,
        sensors=sensors, dt=1.0 / rate, fidelity=fidelity,
        noise=None if noise is None else _noise_level(noise), seed=seed, failures=failure,
        turbulence=_turbulence(turbulence), autopilot=autopilot,
    )
    f = result.flight
    t = result.truth
    trim = t["flight_condition"].get("trim")
    click.echo(f"{t['aircraft']['name']}: {fidelity}, {f.duration:.1f} s at {1 / f.dt:g} Hz, "
               f"{len(f.names)} channels, noise {t['noise']['noise_level']:g}, seed {seed}")
    if trim:
        click.echo(f"trim: alpha {trim['alpha_deg']:.3f} deg, de {trim['de_deg']:.3f} deg, thrust {trim['thrust_N']:.0f} N")
    for m in t["maneuvers"]:
        click.echo(f"  {m['kind']:<9} {m['axis']:<12} {m['t_start']:7.2f}-{m['t_end']:7.2f} s  {','.join(m['channels'])}")
    for fl in t["failures"]:
        click.echo(f"  failure: {fl['surface']} {fl['kind']} at {fl['t_s']:g} s, effectiveness {fl['effectiveness']:g}")
    ap = t["autopilot"]
    loops = "; ".join(f"{lp['axis']} ({', '.join(lp['controls'])})" for lp in ap["loops"])
    click.echo(f"autopilot: {ap['mode']}" + (f": {loops}" if loops else f" ({ap['note']})"))
    if t["departure"] is not None:  # also warned (DataQualityWarning) as it happened
        click.echo(f"DEPARTED at {t['departure']['t_s']:.2f} s: the truth holds only before that time")
    click.echo(f"wrote {log} and {truth}")
