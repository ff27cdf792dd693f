"""Rehearsal of a plan: fly it in the simulator on the identified model and identify it with the flights flown.

The design stage predicts a candidate's information from the identified linear
model (regressors less their window means, over the fit's residual variance).
Three things it cannot know decide what an identification of the new flight
*together with the flights flown* reports, and each was measured to matter on
fdtool's simulated F-4 flights:

* the coloured-residual correction of the fit's σ depends on the input: most of
  the colour comes from the smoothing of the noisy regressors, whose cut-off
  follows the maneuver's own spectrum (the fit's ratio σ/σ_conv of CY was 1.71 on
  aileron and rudder doublets and 1.27 on a 0.1–2 Hz multisine), so the flown
  flight's ratio does not carry over;
* maneuver detection rates some maneuvers poor, and those are not fitted (5 of 8
  default doublets of one plan);
* estimates from different kinds of maneuver disagree beyond their σ (the
  regressor smoothing biases control derivatives by an amount that depends on the
  input: CY_dr 0.107 from a multisine against 0.092 from doublets, σ 0.002), and a
  joint fit's coloured-residual correction then grows with that disagreement (Cn_dr's
  σ of the joint fit was 1.7× that of the multisine alone).

So the plan rehearses its best candidates: :func:`simulated_analysis` flies the
candidate once in fdtool's simulator on the identified model (no sensor errors;
only the channels the flown flight logged), and for each noise draw adds white
noise of the size the flown flight's channels show (:func:`flown_data`), detects
and rates its maneuvers, lays it after the flights flown (one sample interval
apart, as :func:`fdtool.io.read_records` lays records) and fits every model on the
flown fit's ranges and the new usable maneuvers, as ``fdtool identify`` of the two
logs read together would.  The predicted covariance is the fit's, averaged over
the draws.
"""

from __future__ import annotations

import dataclasses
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
#: states whose largest flown perturbation is a default response limit
_STATES = ("alpha", "beta", "theta", "phi", "p", "q", "r")


@dataclass(frozen=True)
class NoiseModel:
    """The sensors of the flights flown, as the rehearsal reproduces them.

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
    responses : mapping of str to float
        Largest perturbation of the states α, β, θ, φ (rad) and p, q, r (rad/s) from
        their medians, less three noise σ: the range the model was identified in.
    source : str
        Where it came from.
    """

    sigma: Mapping[str, float]
    channels: tuple[str, ...]
    rate_hz: float
    amplitudes: Mapping[str, float] = field(default_factory=dict)
    responses: Mapping[str, float] = field(default_factory=dict)
    source: str = ""


@dataclass(frozen=True)
class FlownData:
    """The flights flown as analysed, for the rehearsal's joint fits.

    Attributes
    ----------
    flights : tuple of FlightData
        Uniform canonical flights as the identification analysed them (after data compatibility).
    segments : tuple of mapping
        Per flight, per model, the ranges its fit used (s).
    noise : NoiseModel
        Of the first flight.
    notes : tuple of str
    """

    flights: tuple[Any, ...]
    segments: tuple[Mapping[str, tuple[tuple[float, float], ...]], ...]
    noise: NoiseModel
    notes: tuple[str, ...] = ()


def noise_of(flight: Any, source: str) -> NoiseModel:
    """The :class:`NoiseModel` of a uniform canonical flight."""
    from ..maneuvers.features import noise_std

    sig, amps, resp = {}, {}, {}
    for name in flight.names:
        x = np.asarray(flight.values(name), dtype=float)
        if name in _CONTROLS:
            if name in _DESIGN_CONTROLS and x.size:
                amps[name] = float(np.max(np.abs(x - np.median(x))))
            continue
        sig[name] = float(noise_std(x))
        if name in _STATES and x.size:
            # less the noise: a quiet channel's peak is its noise, not a response
            resp[name] = max(float(np.max(np.abs(x - np.median(x)))) - 3.0 * sig[name], 0.0)
    return NoiseModel(sig, tuple(flight.names), 1.0 / float(flight.dt), amps, resp, source)


def _log_of(outcome: Mapping[str, Any]) -> tuple[Path | None, str]:
    path = str(outcome.get("input_path", ""))
    if not path:
        return None, "the outcome records no input log"
    p = Path(path)
    folder = Path(outcome.get("_folder", "."))
    cands = [p] if p.is_absolute() else [p, folder / p, folder.parent / p]
    found = next((q for q in cands if q.is_file()), None)
    if found is None:
        return None, f"the flown log {path} was not found"
    from ..io import input_sha256

    want = str(outcome.get("input_sha256", ""))
    if want and input_sha256(found) != want:
        return None, f"{found} is not the log the result was identified from (sha256 differs)"
    return found, ""


def flown_data(current: CurrentModel, aircraft: Any, settings: Any = None) -> tuple[FlownData | None, str]:
    """The analysed flights flown: in memory (an outcome's ``flight``), else re-identified from their logs.

    A result folder's log (``input_path`` of its ``outcome.json``, found as given, or
    beside the folder) is used only when its sha256 is the one recorded; it is
    identified again (:func:`fdtool.identify`, nothing written) with ``settings``
    (default ones), which should reproduce the recorded analysis: a settings hash
    other than the recorded one is noted.

    Returns
    -------
    (FlownData or None, reason)
        None, with the reason, when a flight's data cannot be had.
    """
    from ..pipeline import identify
    from ..settings import Settings

    flights, notes = [], []
    for k, (flight, outcome) in enumerate(zip(current.flights, current.outcomes)):
        if flight is None:
            log, why = _log_of(outcome)
            if log is None:
                return None, why
            s = settings or Settings()
            if outcome.get("settings_hash") and outcome["settings_hash"] != s.hash():
                notes.append(f"{log} was re-analysed with other settings than the recorded result "
                             f"(settings hash {s.hash()} against {outcome['settings_hash']})")
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    flight = identify(log, aircraft, s).flight
            except FdtoolError as e:
                return None, f"{log}: {' '.join(str(e).split())}"
        flights.append(flight)
    if not flights:
        return None, "no flight"
    src = current.sources[0]
    return FlownData(tuple(flights), tuple(current.segments), noise_of(flights[0], src), tuple(notes)), ""


def end_to_end(flights: Sequence[Any], flight_id: str = "plan_rehearsal") -> tuple[Any, list[float]]:
    """Uniform flights laid end to end, one sample interval apart, on their common channels.

    Returns
    -------
    (FlightData, offsets)
        The joint flight (the first flight's metadata and history) and the shift (s)
        added to each flight's times.
    """
    from ..flight import Channel, FlightData

    dt = float(flights[0].dt)
    common = [n for n in flights[0].names if all(n in f for f in flights[1:])]
    offsets, t0 = [], 0.0
    for f in flights:
        offsets.append(round(t0 - float(f.t_start), 9))
        t0 = t0 + round((float(f.t_end) - float(f.t_start)) / dt) * dt + dt
    chans = []
    for n in common:
        t = np.concatenate([np.asarray(f[n].time) + off for f, off in zip(flights, offsets)])
        v = np.concatenate([np.asarray(f[n].values) for f in flights])
        chans.append(Channel(n, t, v, flights[0][n].unit))
    meta = dict(flights[0].meta)
    meta["flight_id"] = flight_id
    return FlightData(chans, meta, flights[0].history), offsets


@dataclass(frozen=True)
class AnalysedDraw:
    """One noise draw of the rehearsal.

    Attributes
    ----------
    covariances : mapping of str to numpy.ndarray
        Per model, the joint fit's covariance of its derivatives (the model's regressor
        order; ``inf`` variance for one the fit left out).
    new_windows : mapping of str to tuple of (float, float)
        Per model, the ranges of the new flight the fit used (s from its start).
    ratings : tuple of str
        The rating of every new maneuver detected.
    """

    covariances: Mapping[str, np.ndarray]
    new_windows: Mapping[str, tuple[tuple[float, float], ...]]
    ratings: tuple[str, ...]


def simulated_analysis(design: Any, models: Sequence[FittedModel], signals: np.ndarray, controls: Sequence[str],
                       dt: float, flown: FlownData, aircraft: Any, realizations: int = 2, seed: int = 0,
                       fidelity: str = "linear", estimation: Any = None,
                       maneuver_settings: Any = None) -> list[AnalysedDraw]:
    """Rehearse a planned sequence (see the module docstring).

    Parameters
    ----------
    design : DesignModel
        The identified model (its ``aircraft`` is flown).
    models : sequence of FittedModel
        Models to fit.
    signals : numpy.ndarray, shape (N, n_controls)
        The planned perturbations (rad) on the time base of ``dt`` (held over each step).
    controls : sequence of str
        Their controls.
    dt : float
        Sample interval of ``signals``, s.
    flown : FlownData
    aircraft : AircraftConfig
        The config the flights were identified with (used for the fits).
    realizations : int
        Noise draws (≥ 1), run in forked processes where :func:`fdtool.parallel.fork_map`
        allows (same numbers either way).
    seed : int
        Seed of the noise draws (draw k uses ``SeedSequence([seed, k])``).
    fidelity : {"linear", "nonlinear"}
    estimation : EstimationSettings, optional
        The fit's settings (default ones; equation error only).
    maneuver_settings : ManeuverSettings, optional
        Detection settings (default ones).

    Returns
    -------
    list of AnalysedDraw
    """
    from ..flight import Channel, ProcessingStep
    from ..parallel import fork_map
    from ..sim import simulate_flight
    from ..sim.sensors import SensorSpec

    noise = flown.noise
    dt_sim = 1.0 / noise.rate_hz
    T = signals.shape[0] * dt
    n_out = int(round(T / dt_sim)) + 1
    t_out = np.arange(n_out) * dt_sim
    # the sample-and-hold input, sampled at the analysis rate
    idx = np.clip(np.floor(t_out / dt + 1e-9).astype(int), 0, signals.shape[0] - 1)
    inputs = {c: np.where(t_out < T, signals[idx, j], 0.0) for j, c in enumerate(controls)}
    ac_sim = dataclasses.replace(design.aircraft, sensors={})
    # one flight without sensor errors (the data compatibility stage moved the flown data to the CG)
    true = simulate_flight(ac_sim, inputs, T, dt=dt_sim, fidelity=fidelity, noise=SensorSpec(lever_arms=False),
                           seed=int(seed), flight_id="plan_rehearsal").flight
    true = true.select([n for n in true.names if n in noise.channels or n in controls])

    def draw(k: int) -> AnalysedDraw:
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), k]))
        noisy = [Channel(c.name, c.time, c.values + rng.normal(0.0, noise.sigma[c.name], c.values.size), c.unit)
                 for c in true if noise.sigma.get(c.name, 0.0) > 0]
        new = true.with_channels(noisy, ProcessingStep("plan_noise", {"draw": k}))
        return _analyse(new, flown, aircraft, models, estimation, maneuver_settings)

    return fork_map(draw, list(range(max(int(realizations), 1))))


def _analyse(new: Any, flown: FlownData, aircraft: Any, models: Sequence[FittedModel], estimation: Any,
             maneuver_settings: Any) -> AnalysedDraw:
    """Detect and rate the new flight's maneuvers, and fit every model on the flown and the new ranges."""
    from ..maneuvers import detect_maneuvers
    from ..estimation import estimate
    from ..settings import EstimationSettings

    base = dataclasses.replace(estimation or EstimationSettings(), methods=("ee",))
    joint, offsets = end_to_end(list(flown.flights) + [new])
    covs: dict[str, np.ndarray] = {}
    wins: dict[str, tuple[tuple[float, float], ...]] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        found = detect_maneuvers(new, aircraft, maneuver_settings)
        usable = [dataclasses.replace(s, t_start=s.t_start + offsets[-1], t_end=s.t_end + offsets[-1])
                  for s in found if s.rating != "poor"]
        t_new = offsets[-1] + float(new.t_start)
        for m in models:
            old = [(a + off, b + off) for segs, off in zip(flown.segments, offsets[:-1]) for a, b in segs.get(m.model, ())]
            C = np.full((len(m.regressors),) * 2, 0.0)
            np.fill_diagonal(C, np.inf)
            try:
                res = estimate(joint, aircraft, old + usable, dataclasses.replace(base, models=(m.model,)))
            except FdtoolError:
                res = []
            for r in res:
                if r.model != m.model:
                    continue
                t = r.table
                idx = [t.index(f"{m.output}_{reg}") if f"{m.output}_{reg}" in t.names else -1 for reg in m.regressors]
                have = [i for i, j in enumerate(idx) if j >= 0]
                sub = np.asarray(t.cov)[np.ix_([idx[i] for i in have], [idx[i] for i in have])]
                C = np.zeros_like(C)
                np.fill_diagonal(C, np.inf)
                C[np.ix_(have, have)] = sub
                wins[m.model] = tuple((a - t_new, b - t_new) for a, b in r.segments if a >= t_new - 1e-9)
            covs[m.model] = C
    return AnalysedDraw(covs, wins, tuple(s.rating for s in found))
