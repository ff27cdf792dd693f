"""``simulate_flight``: a whole simulated flight with its truth file.

Chain: trim → control histories (trim + excitation inputs, limits, failures) →
turbulence → linear or nonlinear dynamics → the true flight (canonical channels,
SI, as a perfect logger would write them after mapping) → sensors (lever arms,
delays, scale factors, biases, noise, quantisation) → the measured flight, and
the truth dict that ``fdtool simulate`` writes to ``FILE.truth.json``.

Randomness: one ``numpy.random.SeedSequence(seed)`` is split into independent
streams for turbulence and sensors, so the same seed gives the same numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .._json import jsonable
from ..aircraft import AircraftConfig
from ..channels import CANONICAL
from ..errors import ConfigError
from ..flight import Channel, FlightData, ProcessingStep
from ..version import __version__
from .dimensional import dimensional_derivatives
from .failures import (
    SurfaceFailure,
    apparent_derivatives,
    apply_to_controls,
    failed_derivatives,
    parse_failure_spec,
    payload_drops,
    split_required,
)
from .models import (
    INPUTS,
    aero_derivatives,
    body_axis_derivatives,
    flight_condition,
    has_longitudinal_aero,
    lateral_nondimensional_from_state_space,
    reference_config,
    sim_table,
    state_space_lateral_from_config,
)

#: lowest internal integration rate, Hz
MIN_INTERNAL_RATE_HZ = 100.0


@dataclass(frozen=True)
class SimResult:
    """A simulated flight.

    Attributes
    ----------
    flight : FlightData
        Measured flight: canonical channel names, SI units, uniform time base.
    truth : dict
        The truth file content (JSON-ready).
    true_flight : FlightData
        The flight before the sensor models (exact states).
    """

    flight: FlightData
    truth: dict[str, Any]
    true_flight: FlightData


def _events(inputs: Any) -> tuple[list[Any], Mapping[str, np.ndarray] | None]:
    """Input events from a spec string, a path or a list; or raw arrays."""
    from . import inputs as _inputs

    if inputs is None:
        return [], None
    if isinstance(inputs, (str, Path)):
        return _inputs.parse_input_spec(str(inputs)), None
    if isinstance(inputs, Mapping):
        return [], inputs
    evs = list(inputs)
    for e in evs:
        if not isinstance(e, _inputs.InputEvent):
            raise ConfigError(f"inputs: expected InputEvent items, got {type(e).__name__}")
    return evs, None


def _noise_spec(noise: Any) -> Any:
    from .sensors import SensorSpec

    if noise is None:
        return SensorSpec(noise_level=0.0)
    if isinstance(noise, SensorSpec):
        return noise
    if isinstance(noise, (int, float)) and not isinstance(noise, bool):
        if not (math.isfinite(noise) and 0.0 <= noise <= 1.0):
            raise ConfigError(f"noise level must be within 0..1 (a fraction: 0.05 = 5 %), got {noise}")
        return SensorSpec(noise_level=float(noise))
    raise ConfigError(f"noise must be a level (0..1) or a SensorSpec, got {type(noise).__name__}")


def simulate_flight(
    aircraft: AircraftConfig | str | Path,
    inputs: Any,
    duration_s: float,
    dt: float = 0.02,
    fidelity: str = "nonlinear",
    noise: Any = None,
    seed: int = 0,
    failures: Sequence[SurfaceFailure] | str = (),
    turbulence: str | float | None = None,
    flight_id: str | None = None,
    autopilot: str = "auto",
    envelope: Any = None,
) -> SimResult:
    """Simulate a flight of ``aircraft`` and return it with its truth.

    Parameters
    ----------
    aircraft : AircraftConfig or path
        Aircraft config (``configs/f4.toml``...; a bare name such as ``"f4"`` is looked up there).
    inputs : str, sequence of InputEvent, or mapping
        Excitation: an input spec string or CSV/TOML path
        (:func:`fdtool.sim.inputs.parse_input_spec`), events, or perturbation
        arrays (rad; throttle fraction) keyed by control channel on the output
        time base, added to the trim.
    duration_s : float
        Length of the flight, s.
    dt : float
        Simulation output (logger) interval, s; the dynamics run at a multiple
        of ≥ 100 Hz.  ``noise.rate_hz`` resamples the log when set.
    fidelity : {"nonlinear", "linear"}
        6-DOF rigid-body model, or the linear state-space model about trim.
    noise : float or SensorSpec, optional
        Noise level (fraction: 0.05 = 5 %, seed 000 convention) or a full sensor spec.
    seed : int
        Seed of every random draw (turbulence, sensors).
    failures : sequence of SurfaceFailure or str
        Control failures (or a spec string, see :mod:`fdtool.sim.failures`).
    turbulence : str or float, optional
        Dryden turbulence: ``"light"``, ``"moderate"``, ``"severe"`` or σ_w (m/s).
    flight_id : str, optional
        ``meta["flight_id"]`` of the flight.
    autopilot : {"auto", "off", "between", "on"}
        Trim-holding autopilot (:mod:`fdtool.sim.autopilot`): ``"between"`` engages it
        between maneuvers and disengages it (command frozen) during each maneuver and its
        free response, so the identification data stay open loop; ``"on"`` keeps it
        engaged throughout (closed-loop maneuvers); ``"off"`` flies open loop; ``"auto"``
        (default) is ``"between"`` for a flight longer than
        :data:`~fdtool.sim.autopilot.LONG_FLIGHT_S` (120 s) and ``"off"`` otherwise.
    envelope : Envelope or mapping, optional
        Bounds of the flight condition (:class:`fdtool.sim.envelope.Envelope`; default
        10 % airspeed, 1000 m altitude, 60° bank, 30° pitch from trim).  A flight that
        leaves them gets a ``departure`` entry in its truth and a
        :class:`~fdtool.errors.DataQualityWarning`.

    Returns
    -------
    SimResult

    Raises
    ------
    ConfigError
        For a bad aircraft, input, failure, noise or fidelity setting (one line naming it).
    """
    from . import inputs as _inputs
    from .autopilot import MODES
    from .envelope import Envelope
    from .sensors import apply_sensors

    ac = reference_config(aircraft)
    where = ac.path or ac.name
    if fidelity not in ("nonlinear", "linear"):
        raise ConfigError(f"fidelity must be 'nonlinear' or 'linear', got {fidelity!r}")
    try:
        duration = float(duration_s)
        dt_out = float(dt)
    except (TypeError, ValueError):
        raise ConfigError(f"duration ({duration_s!r}) and dt ({dt!r}) must be numbers") from None
    if not (math.isfinite(duration) and duration > 0):
        raise ConfigError(f"duration must be a positive number of seconds, got {duration_s!r}")
    if not (math.isfinite(dt_out) and 0 < dt_out <= duration / 2):
        raise ConfigError(f"dt must be positive and at most half the duration, got {dt!r} s")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"seed must be an integer >= 0, got {seed!r}")
    if isinstance(failures, str):
        fails = parse_failure_spec(failures) if failures.strip() else []
    else:
        fails = list(failures)
    lon = has_longitudinal_aero(ac)
    lat_ss = state_space_lateral_from_config(ac)
    if not lon and lat_ss is None:
        raise ConfigError(f"{where}: no aerodynamic model ([aero] CL_alpha/Cm_alpha or [sim.lateral_state_space])")
    if not lon and fidelity == "nonlinear":
        raise ConfigError(f"{where}: only a lateral state-space model is given (no longitudinal aerodynamics); "
                          "use fidelity 'linear'")
    # a lateral-only (printed state-space) model cannot change with a failure; a surface stuck
    # without loss of effectiveness leaves the model as it is and only holds the surface
    if not lon and any(f.kind != "stuck" or f.effectiveness != 1.0 for f in fails):
        raise ConfigError(f"{where}: loss-of-effectiveness failures need the full aerodynamic model "
                          "(this config is lateral-only: only 'stuck' failures without eff)")
    lat_inputs = ("da", "dr") + tuple(n for n in (lat_ss[2] if lat_ss is not None else ()) if n not in INPUTS)
    if not lon and any(f.surface not in lat_inputs for f in fails):
        bad = next(f.surface for f in fails if f.surface not in lat_inputs)
        raise ConfigError(f"{where}: the lateral-only model has no surface {bad!r} to fail "
                          f"(it has {', '.join(lat_inputs)})")
    drops = payload_drops(fails)
    if drops and fidelity != "nonlinear":
        raise ConfigError("a payload drop changes the mass and inertia in flight: use fidelity 'nonlinear'")
    spec = _noise_spec(noise)
    events, raw = _events(inputs)
    if autopilot not in MODES:
        raise ConfigError(f"autopilot must be one of {', '.join(MODES)}, got {autopilot!r}")
    env = Envelope.from_value(envelope)

    n_out = int(round(duration / dt_out)) + 1
    t_out = np.arange(n_out) * dt_out
    k = max(1, math.ceil(dt_out * MIN_INTERNAL_RATE_HZ - 1e-9))
    dt_int = dt_out / k
    t_int = np.arange((n_out - 1) * k + 1) * dt_int

    # -- trim and controls -------------------------------------------------
    from .nonlinear import AeroSchedule, airframe, simulate_nonlinear, trim

    tr = trim(ac) if lon else None
    cond = tr.condition if tr is not None else flight_condition(ac)
    trim_u = dict(tr.controls) if tr is not None else {k_: 0.0 for k_ in INPUTS + lat_inputs}
    if events:
        pert = _inputs.build_inputs(events, t_int)
    elif raw is not None:
        pert = {}
        for ch, arr in raw.items():
            a = np.asarray(arr, dtype=float)
            if a.shape != t_out.shape:
                raise ConfigError(f"inputs[{ch!r}]: expected {n_out} samples on the output time base, got {a.shape}")
            pert[ch] = np.interp(t_int, t_out, a)  # held per internal step below
    else:
        pert = {}
    allowed = set(INPUTS) | {"de"} | (set() if lon else set(lat_inputs))
    for ch in pert:
        if ch not in allowed:
            raise ConfigError(f"inputs: this simulator drives {', '.join(sorted(allowed))}, not {ch!r}")
        if not lon and ch not in lat_inputs:
            raise ConfigError(f"{where}: the lateral-only model has inputs {', '.join(lat_inputs)}, not {ch!r}")
    zeros = np.zeros(t_int.size)
    de_common = pert.get("de", zeros)
    commanded = {
        "de_left": trim_u.get("de_left", 0.0) + de_common + pert.get("de_left", zeros),
        "de_right": trim_u.get("de_right", 0.0) + de_common + pert.get("de_right", zeros),
        "da": trim_u.get("da", 0.0) + pert.get("da", zeros),
        "dr": trim_u.get("dr", 0.0) + pert.get("dr", zeros),
        "throttle": trim_u.get("throttle", 0.0) + pert.get("throttle", zeros),
    }
    for ch in lat_inputs[2:]:  # extra controls of a lateral-only model (the B-747's dstab)
        commanded[ch] = trim_u.get(ch, 0.0) + pert.get(ch, zeros)
    from .autopilot import maneuver_windows

    windows = maneuver_windows(t_int, events, pert if raw is not None else None)
    ap_mode, closed = _autopilot(autopilot, duration, ac, tr, lon, t_int, windows, commanded, fails)
    if lon:
        af = airframe(ac)
        for ch in INPUTS:
            lim = af.limits.get("de" if ch.startswith("de") else ch)
            if lim:
                commanded[ch] = np.clip(commanded[ch], lim[0], lim[1])
    actual = apply_to_controls(commanded, t_int, fails)
    if lon:
        for f in fails:
            lim = af.limits.get("de" if f.surface.startswith("de") else f.surface)
            if f.position_rad is not None and lim and not lim[0] <= f.position_rad <= lim[1]:
                raise ConfigError(f"failure on {f.surface}: stuck position {math.degrees(f.position_rad):g} deg "
                                  f"is outside sim.{'de' if f.surface.startswith('de') else f.surface}_limits_deg")

    # -- aerodynamics in force over time (failures) ---------------------------
    nominal = aero_derivatives(ac)
    schedule = None
    failure_truth = []
    tail = sim_table(ac).get("tail_model")
    if fails and not lon:
        # stuck surfaces of a lateral-only model: the model stays the printed one
        A4, B4, names = lat_ss
        from .linear import lateral_coefficients

        lat_derivs = lateral_nondimensional_from_state_space(A4, B4, ac, names)
        for f in fails:
            entry = f.to_dict()
            entry["stuck_position_rad"] = _stuck_position(f, actual, t_int)
            entry["derivatives_post"] = lat_derivs
            entry["dimensional_post"] = lateral_coefficients(A4, B4, names, cond.V_mps)
            failure_truth.append(entry)
    elif fails:
        times, sets = [-math.inf], [nominal]
        for tf in sorted({f.t_s for f in fails}):
            active = [f for f in fails if f.t_s <= tf]
            sets.append(failed_derivatives(nominal, active, tail, {"alpha": tr.alpha_rad}))
            times.append(tf)
        schedule = AeroSchedule(tuple(times), tuple(sets))
        for f in fails:
            post = schedule.at(f.t_s)
            entry = f.to_dict()
            if f.kind == "stuck":
                entry["stuck_position_rad"] = _stuck_position(f, actual, t_int)
            entry["derivatives_post"] = {kk: float(v) for kk, v in post.items()}
            entry["derivatives_body_post"] = body_axis_derivatives(post, tr.alpha_rad, tr.CL, tr.CD)
            ac_post = _mass_after(ac, [d for d in drops if d.t_s <= f.t_s])
            entry["dimensional_post"] = dimensional_derivatives(ac_post, trim=tr.as_trim_point(), aero=post)
            if drops and f in drops:
                m_ratio, i_ratio = ac.mass_kg / ac_post.mass_kg, ac.Iyy_kgm2 / ac_post.Iyy_kgm2
                entry["mass_kg_post"] = ac_post.mass_kg
                entry["inertia_kgm2_post"] = {k: getattr(ac_post, k) for k in ("Ixx_kgm2", "Iyy_kgm2", "Izz_kgm2",
                                                                               "Ixz_kgm2")}
                # what an analysis with the config's (pre-drop) mass and inertia identifies
                entry["derivatives_apparent_post"] = apparent_derivatives(post, m_ratio, i_ratio)
                entry["derivatives_body_apparent_post"] = apparent_derivatives(entry["derivatives_body_post"],
                                                                               m_ratio, i_ratio)
            failure_truth.append(entry)

    # -- turbulence -----------------------------------------------------------
    ss_seed = np.random.SeedSequence(int(seed))
    rng_turb, rng_sens = (np.random.default_rng(s) for s in ss_seed.spawn(2))
    wind = None
    if turbulence is not None:
        from .turbulence import dryden

        wind = dryden(t_int, cond.V_mps, cond.altitude_m, turbulence, ac.span_m, rng_turb)

    # -- dynamics -------------------------------------------------------------
    if fidelity == "nonlinear":
        mass_changes = [(d.t_s, _mass_after(ac, [x for x in drops if x.t_s <= d.t_s])) for d in drops]
        out = simulate_nonlinear(ac, t_out, actual, t_int, trim_result=tr, aero=schedule or nominal, wind_b=wind,
                                 mass_changes=mass_changes, closed_loop=closed)
    else:
        from .linear import simulate_linear

        out = simulate_linear(ac, t_out, actual, t_int, aero_schedule=schedule, trim_result=tr, wind_b=wind,
                              closed_loop=closed)
    if closed is not None:
        # the deflections the closed loop took (maneuver input plus autopilot command, limited)
        actual = closed.actual
        for f, entry in zip(fails, failure_truth):
            if f.kind == "stuck":
                entry["stuck_position_rad"] = _stuck_position(f, actual, t_int)
    idx = np.arange(0, t_int.size, k)[:n_out]
    split = split_required(fails) or any(c in pert for c in ("de_left", "de_right"))
    if lon:
        out["de_left"] = actual["de_left"][idx]
        out["de_right"] = actual["de_right"][idx]
        out["de"] = 0.5 * (out["de_left"] + out["de_right"])
        out["throttle"] = actual["throttle"][idx]
        if not split:
            del out["de_left"], out["de_right"]
    out["da"] = actual["da"][idx]
    out["dr"] = actual["dr"][idx]
    for ch in lat_inputs[2:]:
        if not lon and (ch in pert or any(f.surface == ch for f in fails)):  # logged when the flight uses it
            out[ch] = actual[ch][idx]

    order = [n for n in CANONICAL if n in out]
    chans = [Channel(n, t_out, out[n], CANONICAL[n][0]) for n in order]
    fid = flight_id or f"sim_{ac.name}_{seed}"
    meta = {"format": "simulation", "flight_id": fid,
            "simulation": {"aircraft": ac.name, "fidelity": fidelity, "seed": int(seed)}}
    step = ProcessingStep("simulate", {"aircraft": ac.name, "fidelity": fidelity, "seed": int(seed),
                                       "duration_s": duration, "dt_s": dt_out, "turbulence": turbulence,
                                       "failures": [f.to_dict() for f in fails]})
    true_flight = FlightData(chans, meta, (step,))
    from .envelope import find_departure

    theta0 = tr.theta_rad if tr is not None else cond.theta_rad
    departure = find_departure(t_out, out["V"], out["h"], out["phi"], out["theta"], cond.V_mps, cond.altitude_m,
                               theta0, env)
    # noise from the excitation flown within the flight condition: a departure must not set it
    noise_windows = _before(windows, departure.t_s if departure is not None else None)
    reference = _trim_reference(ac, fidelity, tr, trim_u, commanded, true_flight, t_int[: k + 1])
    measured, instrument_errors = apply_sensors(true_flight, spec, ac, rng_sens, reference=reference,
                                                windows=noise_windows)
    instrument_errors["excitation_windows_s"] = [[a, b] for a, b in noise_windows]
    sim_warnings = []
    if departure is not None:
        import warnings

        from ..errors import DataQualityWarning

        sim_warnings.append(departure.message(fid))
        warnings.warn(sim_warnings[-1], DataQualityWarning, stacklevel=2)

    # -- truth ----------------------------------------------------------------
    if lon:
        derivs = {kk: float(v) for kk, v in nominal.items()}
        derivs_body = body_axis_derivatives(nominal, tr.alpha_rad, tr.CL, tr.CD)
        dim = dimensional_derivatives(ac, trim=tr.as_trim_point())
    else:
        A4, B4, names = lat_ss
        derivs = lateral_nondimensional_from_state_space(A4, B4, ac, names)
        from .linear import lateral_coefficients

        dim = lateral_coefficients(A4, B4, names, cond.V_mps)
        derivs_body = {}
    truth: dict[str, Any] = {
        "fdtool_version": __version__,
        "seed": int(seed),
        "aircraft": {"name": ac.name, "source": ac.source, "config": Path(ac.path).name if ac.path else ""},
        "fidelity": fidelity,
        "duration_s": duration,
        "rate_hz": 1.0 / dt_out,
        "internal_rate_hz": 1.0 / dt_int,
        "flight_condition": {**cond.to_dict(), **({"trim": tr.to_dict()} if tr is not None else {})},
        "derivatives": derivs,
        "derivatives_body": derivs_body,
        "dimensional": dim,
        "dimensional_states": {"longitudinal": ["alpha", "V", "q", "theta"], "lateral": ["beta", "p", "r", "phi"],
                               "units": "SI: rad, m/s, rad/s; rates p q r body axes"},
        "instrument_errors": instrument_errors,
        "maneuvers": _inputs.events_to_maneuvers(events) if events else [],
        "failures": failure_truth,
        "noise": spec.to_dict(),
        "turbulence": None if turbulence is None else {"model": "Dryden", "intensity": turbulence},
        "autopilot": _autopilot_truth(autopilot, ap_mode, closed, duration, windows),
        "envelope": env.to_dict(),
        "departure": None if departure is None else {**departure.to_dict(), "message": departure.message(fid)},
        "warnings": sim_warnings,
        "channels": [c.name for c in measured],
    }
    if lon and "CL_trim" in ac.flight_condition and "CD_trim" in ac.flight_condition:
        truth["dimensional_seed000"] = dimensional_derivatives(ac, convention="seed000")
        if fails:
            for entry, f in zip(failure_truth, fails):
                entry["dimensional_post_seed000"] = dimensional_derivatives(
                    ac, aero=entry["derivatives_post"], convention="seed000")
    return SimResult(measured, jsonable(truth), true_flight)




def _autopilot(mode: str, duration: float, ac: AircraftConfig, tr: Any, lon: bool, t_int: np.ndarray,
               windows: Sequence[tuple[float, float]], commanded: Mapping[str, np.ndarray],
               fails: Sequence[Any]) -> tuple[str, Any]:
    """The autopilot mode in force (``auto`` resolved) and its closed loop (None when off)."""
    from .autopilot import LONG_FLIGHT_S, ClosedLoop, design_autopilot, engagement
    from .linear import build_state_space
    from .nonlinear import airframe

    resolved = mode if mode != "auto" else ("between" if duration > LONG_FLIGHT_S else "off")
    if resolved == "off":
        return resolved, None
    loops = design_autopilot(build_state_space(ac, trim_result=tr), str(ac.path or ac.name))
    weight = np.ones(t_int.size) if resolved == "on" else engagement(t_int, windows)
    limits = airframe(ac).limits if lon else {}
    return resolved, ClosedLoop(loops, weight, dict(commanded), t_int, limits, fails)


def _autopilot_truth(requested: str, mode: str, closed: Any, duration: float,
                     windows: Sequence[tuple[float, float]]) -> dict[str, Any]:
    """The truth file's ``autopilot``: mode, loops closed, and when they were engaged."""
    from .autopilot import FADE_S, FREE_RESPONSE_S, LAT_MAX_EXCURSION, LON_MAX_EXCURSION, LONG_FLIGHT_S

    d: dict[str, Any] = {"requested": requested, "mode": mode, "long_flight_s": LONG_FLIGHT_S}
    if closed is None:
        d.update(loops=[], engaged_s=[], disengaged_s=[[0.0, duration]],
                 note=("open loop" if requested == "off" else
                       f"open loop: a flight of {duration:g} s is not longer than {LONG_FLIGHT_S:g} s"))
        return d
    off = [] if mode == "on" else [[a, b] for a, b in windows]
    on, t0 = [], 0.0
    for a, b in off:
        if a > t0:
            on.append([t0, a])
        t0 = b
    if t0 < duration:
        on.append([t0, duration])
    d.update(loops=[lp.to_dict() for lp in closed.loops], engaged_s=on, disengaged_s=off,
             free_response_s=FREE_RESPONSE_S if mode == "between" else 0.0,
             fade_s=FADE_S if mode == "between" else 0.0,
             design={"method": "LQR on the linear model about trim, Bryson weights",
                     "max_excursion": {"longitudinal": LON_MAX_EXCURSION, "lateral": LAT_MAX_EXCURSION},
                     "units": "deg, deg/s, V fraction of trim, h m, throttle fraction"},
             note=("engaged between maneuvers; during each maneuver and its free response the command is "
                   "frozen (open loop), then fades back in" if mode == "between" else
                   "engaged throughout, also during the maneuvers (closed-loop data)"))
    return d


def _stuck_position(f: SurfaceFailure, actual: Mapping[str, np.ndarray], t: np.ndarray) -> dict[str, float]:
    """Where each side of a stuck surface stays: its deflection at the failure time (rad)."""
    k0 = int(np.searchsorted(t, f.t_s - 1e-12))
    return {s: float(actual[s][min(k0, t.size - 1)]) for s in f.sides}


def _before(windows: Sequence[tuple[float, float]], t_s: float | None) -> list[tuple[float, float]]:
    """``windows`` cut at ``t_s`` (the departure); ``[(0, t_s)]`` when none starts before it."""
    if t_s is None:
        return list(windows)
    cut = [(a, min(b, t_s)) for a, b in windows if a < t_s]
    return cut or [(0.0, t_s)]


def _trim_reference(ac: AircraftConfig, fidelity: str, tr: Any, trim_u: Mapping[str, float],
                    commanded: Mapping[str, np.ndarray], flight: FlightData, t_step: np.ndarray) -> dict[str, np.ndarray]:
    """Each channel's trim trajectory on the flight's time base: the same model flown with the trim
    controls, no input, wind or failure (steady: constant, positions moving at the trim velocity)."""
    from .linear import simulate_linear
    from .nonlinear import simulate_nonlinear

    t = flight.time
    t2 = np.array([0.0, float(t_step[-1])])
    ctrl = {c: np.full(t_step.size, float(trim_u.get(c, 0.0))) for c in commanded}
    sim = simulate_nonlinear if fidelity == "nonlinear" else simulate_linear
    o = sim(ac, t2, ctrl, t_step, trim_result=tr)
    trim_ctrl = {**{c: float(trim_u.get(c, 0.0)) for c in commanded},
                 "de": 0.5 * (float(trim_u.get("de_left", 0.0)) + float(trim_u.get("de_right", 0.0)))}
    rate = {"pos_n": o["vn"][0], "pos_e": o["ve"][0], "pos_d": o["vd"][0], "h": -o["vd"][0]}
    ref = {}
    for n in flight.names:
        v0 = float(o[n][0]) if n in o else trim_ctrl.get(n, 0.0)  # wind: none at trim
        ref[n] = v0 + float(rate.get(n, 0.0)) * (t - t[0])
    return ref


def _mass_after(ac: AircraftConfig, drops: Sequence[Any]) -> AircraftConfig:
    """The config with the mass and inertia left after ``drops`` (payload releases)."""
    import dataclasses

    m, k = 1.0, 1.0
    for d in drops:
        m *= 1.0 - d.mass_fraction
        k *= 1.0 - d.inertia_fraction
    if m == 1.0 and k == 1.0:
        return ac
    return dataclasses.replace(ac, mass_kg=ac.mass_kg * m, Ixx_kgm2=ac.Ixx_kgm2 * k, Iyy_kgm2=ac.Iyy_kgm2 * k,
                               Izz_kgm2=ac.Izz_kgm2 * k, Ixz_kgm2=ac.Ixz_kgm2 * k)


def _truth_path(p: Path, overwrite: bool) -> Path:
    """``<p>.truth.json``, after checking that neither it nor the log ``p`` would be overwritten unasked.

    Raises
    ------
    ConfigError
        When one of them exists and ``overwrite`` is false.
    """
    truth_path = p.with_name(p.name + ".truth.json")
    if not overwrite:
        for q in (p, truth_path):
            if q.exists():
                raise ConfigError(f"{q} exists; use --overwrite to replace it")
    return truth_path


def write_simulation(result: SimResult, path: str | Path, format: str | None = None,  # noqa: A002
                     overwrite: bool = False) -> tuple[Path, Path]:
    """Write the measured flight (``fdtool.io.write``) and ``FILE.truth.json`` beside it, atomically.

    Parameters
    ----------
    result : SimResult
    path : str or Path
        Log file; the truth goes to ``<path>.truth.json``.
    format : {"csv", "parquet", "mcap"}, optional
        By default from the suffix.
    overwrite : bool
        Replace existing files; otherwise an existing log or truth file is an error.

    Returns
    -------
    (Path, Path)
        The log and the truth file.
    """
    import json

    from ..io import write
    from ..atomic import atomic_write_text

    p = Path(path)
    truth_path = _truth_path(p, overwrite)
    from .logger import to_autopilot_layout

    fmt = format or p.suffix.lower().lstrip(".")
    # MCAP logs carry autopilot topics and units (read back through the aircraft config's
    # channel map); CSV and Parquet keep canonical column names, as a hand-made export would.
    flight = to_autopilot_layout(result.flight) if fmt == "mcap" else result.flight
    log = write(flight, p, format=format, overwrite=overwrite)
    text = json.dumps(result.truth, indent=2, sort_keys=False, allow_nan=False) + "\n"
    atomic_write_text(truth_path, text)
    return Path(log), truth_path


def load_sensor_spec(path: str | Path, noise_level: float | None = None) -> Any:
    """A :class:`~fdtool.sim.sensors.SensorSpec` from a TOML file (a ``[sensors]`` table or top-level keys).

    Parameters
    ----------
    path : str or Path
        TOML file, e.g. ``noise_level = 0.05`` and ``[sensors.biases] q = 0.002``.
    noise_level : float, optional
        Overrides the file's ``noise_level`` (fraction).
    """
    import dataclasses

    from .._toml import load_toml
    from .sensors import SensorSpec

    d = load_toml(path, "sensor spec")
    table = d.get("sensors", d)
    spec = SensorSpec.from_dict(table, where=f"{path}: [sensors]" if "sensors" in d else str(path))
    if noise_level is not None:
        spec = dataclasses.replace(spec, noise_level=float(noise_level))
    return spec


def simulate_to_file(
    path: str | Path,
    aircraft: AircraftConfig | str | Path,
    inputs: Any,
    duration_s: float,
    format: str | None = None,  # noqa: A002
    overwrite: bool = False,
    sensors: str | Path | None = None,
    **options: Any,
) -> tuple[SimResult, Path, Path]:
    """Simulate a flight and write it with its truth file (what ``fdtool simulate`` does).

    Existing outputs are checked before the simulation runs, so nothing is
    computed in vain and nothing is overwritten without ``overwrite=True``.

    Parameters
    ----------
    path : str or Path
        Log file (``.mcap``, ``.csv``, ``.parquet``); truth at ``<path>.truth.json``.
    aircraft, inputs, duration_s, **options
        As for :func:`simulate_flight` (``dt``, ``fidelity``, ``noise``, ``seed``,
        ``failures``, ``turbulence``, ``flight_id``).
    format : str, optional
        Output format (default from the suffix).
    overwrite : bool
        Replace existing outputs.
    sensors : str or Path, optional
        Sensor-spec TOML (:func:`load_sensor_spec`); a numeric ``noise`` option
        overrides its noise level.

    Returns
    -------
    (SimResult, Path, Path)
        The simulation, the log path and the truth path.
    """
    p = Path(path)
    if format is not None and format not in ("csv", "parquet", "mcap"):
        raise ConfigError(f"--format must be csv, parquet or mcap, got {format!r}")
    if format is None and p.suffix.lower() not in (".csv", ".parquet", ".pq", ".mcap"):
        raise ConfigError(f"{p}: cannot tell the format from the suffix {p.suffix!r}; give --format")
    _truth_path(p, overwrite)
    if p.is_dir():
        raise ConfigError(f"{p} is a directory, not a file")
    options.setdefault("flight_id", p.name.split(".")[0])
    if sensors is not None:
        level = options.get("noise")
        if level is not None and not isinstance(level, (int, float)):
            raise ConfigError("give either a sensor-spec file or a SensorSpec as noise, not both")
        options["noise"] = load_sensor_spec(sensors, level)
    result = simulate_flight(aircraft, inputs, duration_s, **options)
    log, truth = write_simulation(result, p, format=format, overwrite=overwrite)
    return result, log, truth
