"""Coloured-residual correction of the predicted standard errors, by a simulated analysis.

The fit's own σ are coloured-residual corrected (Morelli & Klein): the residual
autocorrelation enters a sandwich covariance, floored at the conventional one.
How much that correction adds for a *new* input depends on the input: on
fdtool's simulated flights the colour comes mostly from the smoothing of the
noisy regressors, whose cut-off follows the maneuver's own spectrum (measured:
the fit's ratio σ/σ_conv was 1.71 for CY on rudder and aileron doublets and 1.27
on a 0.1–2 Hz multisine of the same flight condition), so the flown flight's
ratio does not carry over.  The plan therefore measures it: it flies the
candidate in fdtool's simulator on the identified model, with white sensor noise
of the size the flown flight's channels show (:func:`noise_model`), on the
channels that flight logged, fits the windows with :func:`fdtool.estimation.estimate`
exactly as an identification would, and takes each derivative's ratio
σ_used / σ_conventional (averaged over a few noise draws: ``K² = mean`` of the
squared ratios).  The predicted covariance of the new maneuvers is then
``s² K (X̃ᵀX̃)⁻¹ K`` with the *identified* residual variance s² and the noise-free
regressors of the identified model: the level from the flights flown, the
colour from the analysis of the new input.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import FdtoolError
from .current import CurrentModel, FittedModel

#: channels never given noise (the simulator's controls are exact, as in seed 000)
_CONTROLS = ("de", "da", "dr", "de_left", "de_right", "da_left", "da_right", "df", "dstab", "throttle")
#: channels whose perturbation amplitude is a default excitation amplitude
_DESIGN_CONTROLS = ("de", "da", "dr", "dstab")


@dataclass(frozen=True)
class NoiseModel:
    """The sensors of the flights flown, as the simulated analysis reproduces them.

    Attributes
    ----------
    sigma : mapping of str to float
        White-noise standard deviation per canonical channel (SI), from the data
        (:func:`fdtool.maneuvers.features.noise_std`).
    channels : tuple of str
        Canonical channels the flight had (the analysis of a new flight sees these).
    rate_hz : float
        Analysis sample rate, Hz.
    amplitudes : mapping of str to float
        Largest perturbation of each control from its median (trim) in the flight, rad.
    source : str
        Where it came from.
    """

    sigma: Mapping[str, float]
    channels: tuple[str, ...]
    rate_hz: float
    amplitudes: Mapping[str, float] = field(default_factory=dict)
    source: str = ""


def _from_flight(flight: Any, source: str) -> NoiseModel:
    from ..maneuvers.features import noise_std

    sig, amps = {}, {}
    for name in flight.names:
        x = np.asarray(flight.values(name), dtype=float)
        if name in _CONTROLS:
            if name in _DESIGN_CONTROLS and x.size:
                amps[name] = float(np.max(np.abs(x - np.median(x))))
            continue
        sig[name] = float(noise_std(x))
    rate = 1.0 / float(flight.dt)
    return NoiseModel(sig, tuple(flight.names), rate, amps, source)


def noise_model(current: CurrentModel, aircraft: Any, rate_hz: float | None = None) -> tuple[NoiseModel | None, str]:
    """The noise of the first flight whose data can be had: in memory, else its log (outcome ``input_path``).

    A log is used only when its sha256 is the one the outcome recorded (the same
    flight); it is read, mapped with the aircraft config and resampled at the
    analysis rate, as the identification did.

    Returns
    -------
    (NoiseModel or None, note)
        None (with the reason) when no flight data can be found.
    """
    reasons = []
    for flight, outcome in zip(current.flights, current.outcomes):
        if flight is not None:
            return _from_flight(flight, f"analysed flight {outcome.get('flight_id', '')}".strip()), ""
        path = str(outcome.get("input_path", ""))
        if not path:
            reasons.append("the outcome records no input log")
            continue
        p = Path(path)
        cands = [p] if p.is_absolute() else [p, Path(outcome.get("_folder", ".")) / p,
                                                Path(outcome.get("_folder", ".")).parent / p]
        found = next((q for q in cands if q.is_file()), None)
        if found is None:
            reasons.append(f"the flown log {path} was not found")
            continue
        try:
            from .. import apply_mapping, read
            from ..io import input_sha256

            want = str(outcome.get("input_sha256", ""))
            if want and input_sha256(found) != want:
                reasons.append(f"{found} is not the log the result was identified from (sha256 differs)")
                continue
            raw = read(found)
            mapped = apply_mapping(raw, aircraft)
            rate = rate_hz or float((outcome.get("summary") or {}).get("rate_hz") or 0.0)
            if not rate:
                rate = float(max(mapped[c].rate_hz for c in ("p", "q", "r") if c in mapped))
            flight = mapped.resample(rate)
        except FdtoolError as e:
            reasons.append(f"{found}: {' '.join(str(e).split())}")
            continue
        return _from_flight(flight, f"log {found}"), ""
    return None, "; ".join(reasons) or "no flight data"


@dataclass(frozen=True)
class AnalysedDraw:
    """One noise draw of the simulated analysis.

    Attributes
    ----------
    windows : mapping of str to tuple of (float, float)
        Per model, the ranges the estimator fitted (s from the start of the planned
        sequence): the maneuvers detection rated good or usable, with their free response.
    factors : mapping of str to numpy.ndarray
        Per model, σ_used / σ_conventional of each regressor's derivative (NaN where
        the fit left it out).
    ratings : tuple of str
        The rating of every maneuver detected.
    """

    windows: Mapping[str, tuple[tuple[float, float], ...]]
    factors: Mapping[str, np.ndarray]
    ratings: tuple[str, ...]


def simulated_analysis(design: Any, models: Sequence[FittedModel], signals: np.ndarray, controls: Sequence[str],
                       dt: float, noise: NoiseModel, realizations: int = 2, seed: int = 0,
                       fidelity: str = "linear", estimation: Any = None,
                       maneuver_settings: Any = None) -> list[AnalysedDraw]:
    """Fly a planned sequence on the identified model and analyse it as an identification would.

    Each draw: :func:`fdtool.sim.simulate_flight` of ``design.aircraft`` driven by
    ``signals`` (white sensor noise of ``noise``, no lever arms, only the channels the
    flown flight had), :func:`fdtool.detect_maneuvers`, and
    :func:`fdtool.estimation.estimate` of the maneuvers not rated poor (each over its
    estimation window), as ``fdtool identify`` does after its compatibility stage.

    Parameters
    ----------
    design : DesignModel
        The identified model (its ``aircraft`` is flown).
    models : sequence of FittedModel
        Models whose factors are wanted.
    signals : numpy.ndarray, shape (N, n_controls)
        The planned perturbations (rad) on the time base of ``dt`` (held over each step).
    controls : sequence of str
        Their controls.
    dt : float
        Sample interval of ``signals``, s.
    noise : NoiseModel
    realizations : int
        Noise draws (≥ 1).
    seed : int
        Seed of the first draw.
    fidelity : {"linear", "nonlinear"}
    estimation : EstimationSettings, optional
        The fit's settings (default ones; equation error only).
    maneuver_settings : ManeuverSettings, optional
        Detection settings (default ones).

    Returns
    -------
    list of AnalysedDraw
    """
    from .. import detect_maneuvers
    from ..estimation import estimate
    from ..settings import EstimationSettings
    from ..sim import simulate_flight
    from ..sim.sensors import SensorSpec

    es = estimation or EstimationSettings()
    es = dataclasses.replace(es, methods=("ee",), models=tuple(m.model for m in models))
    dt_sim = 1.0 / noise.rate_hz
    T = signals.shape[0] * dt
    n_out = int(round(T / dt_sim)) + 1
    t_out = np.arange(n_out) * dt_sim
    # the sample-and-hold input, sampled at the analysis rate
    idx = np.clip(np.floor(t_out / dt + 1e-9).astype(int), 0, signals.shape[0] - 1)
    inputs = {c: np.where(t_out < T, signals[idx, j], 0.0) for j, c in enumerate(controls)}
    # white noise of the flown flight's size: Gauss-Markov noise with a correlation time far below dt
    spec = SensorSpec(noise_level=0.0, lever_arms=False,
                      colored={c: (float(s), 1e-3 * dt_sim) for c, s in noise.sigma.items() if s > 0})
    ac = dataclasses.replace(design.aircraft, sensors={})
    draws = []
    for k in range(max(int(realizations), 1)):
        sim = simulate_flight(ac, inputs, T, dt=dt_sim, fidelity=fidelity, noise=spec, seed=int(seed) + k,
                              flight_id="plan_prediction")
        fl = sim.flight.select([n for n in sim.flight.names if n in noise.channels or n in controls])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            segs = detect_maneuvers(fl, ac, maneuver_settings)
            usable = [s for s in segs if s.rating != "poor"]
            try:
                results = estimate(fl, ac, usable, es) if usable else []
            except FdtoolError:
                results = []
        factors: dict[str, np.ndarray] = {}
        windows: dict[str, tuple[tuple[float, float], ...]] = {}
        for r in results:
            m = next((mm for mm in models if mm.model == r.model), None)
            if m is None:
                continue
            windows[m.model] = tuple((float(a), float(b)) for a, b in r.segments)
            t = r.table
            f = np.full(len(m.regressors), np.nan)
            for i, reg in enumerate(m.regressors):
                name = f"{m.output}_{reg}"
                if name in t.names:
                    j = t.index(name)
                    if t.stderr_conventional[j] > 0:
                        f[i] = float(t.stderr[j] / t.stderr_conventional[j])
            factors[m.model] = f
        draws.append(AnalysedDraw(windows, factors, tuple(s.rating for s in segs)))
    return draws
