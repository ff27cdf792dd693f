"""Sensor models: what a real logger records of a simulated (true) flight.

:func:`apply_sensors` turns the true uniform flight of the simulator into a
measured one, in this order (physical order of a sensor chain):

1. **lever arms** — α and β vanes, pitot and accelerometer away from the CG sense
   the motion of their own point: the air velocity there is
   ``V_s = V_cg + ω × r`` (α, β, V from its components) and the specific force
   is ``a_s = a_cg + ω̇ × r + ω × (ω × r)``;
2. **delays** — ``x(t - τ)`` by linear interpolation (the first value is held
   before the record starts), and sampling at the logger rate;
3. **scale factors and biases** — ``measured = scale × true + bias``;
4. **noise** — white Gaussian noise on every non-control channel, scaled from
   the excitation (:attr:`SensorSpec.noise_scale`): by default
   ``σ_j = level × RMS_j`` with ``RMS_j`` the RMS excursion of the true channel
   from its trim over the maneuver windows, so that ``level`` is the
   noise-to-excitation ratio whatever the flight does elsewhere; or seed 000's
   ``σ_j = level × (max_j − min_j) / 3`` over the whole record (``"range"``, for
   studies that reproduce that paper).  First-order Gauss–Markov (coloured) noise
   with given σ and correlation time is added to it;
5. **quantisation** — rounding to the LSB of the channel (after the noise, as
   an ADC does, so logged values lie on the LSB grid).

Every injected error is returned in ``instrument_errors`` for the truth file.
"""

from __future__ import annotations

import dataclasses
import math
import zlib
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..aircraft import AircraftConfig
from ..channels import CANONICAL
from ..kinematics import equations as kin
from ..errors import ConfigError, MappingError
from ..flight import Channel, FlightData, ProcessingStep, interpolate

#: channels measured by each configurable sensor (for its delay)
_SENSOR_CHANNELS = {"alpha_vane": ("alpha",), "beta_vane": ("beta",), "pitot": ("V",),
                    "accelerometer": ("ax", "ay", "az"), "gyro": ("p", "q", "r")}

#: what a noise level is a fraction of (:attr:`SensorSpec.noise_scale`)
NOISE_SCALES = ("excitation", "range")

#: control deflections and throttle: no measurement noise on them (seed 000)
CONTROL_CHANNELS = ("de", "da", "dr", "de_left", "de_right", "da_left", "da_right", "df", "dstab", "throttle")


@dataclass(frozen=True)
class SensorSpec:
    """What the sensors do to the true signals.

    Attributes
    ----------
    noise_level : float
        White-noise level, fraction (0.05 = 5 %) of each channel's excitation (:attr:`noise_scale`).
    noise_scale : {"excitation", "range"}
        What the level is a fraction of.  ``"excitation"`` (default): the RMS excursion of
        the true channel from its trim over the maneuver windows (``σ_j = level × RMS_j``);
        :func:`apply_sensors` takes the trim reference and the windows, and uses the whole
        record and the first sample when they are not given.  ``"range"``: seed 000 Eq. 35,
        ``σ_j = level × (max_j − min_j) / 3`` over the whole record (a departure or a slow
        drift then makes the noise large on every sample).
    rate_hz : float, optional
        Logger sample rate, Hz; the simulation rate when ``None``.
    biases : mapping of str to float
        Additive bias per channel, SI units.
    scale_factors : mapping of str to float
        Scale factor per channel (``measured = scale × true + bias``).
    delays_s : mapping of str to float
        Time delay per channel, s (>= 0).
    quantization : mapping of str to float
        Least significant bit per channel, SI units (> 0).
    colored : mapping of str to (float, float)
        Channel → (σ in SI units, correlation time in s) of first-order
        Gauss–Markov noise, added to the white noise.
    channels : tuple of str
        Channels that get white noise; empty (default) means every non-control
        canonical channel present in the flight.
    seed_offset : int
        Mixed with the draw from the generator, so that several sensor
        realisations can be made from one simulation seed.
    lever_arms : bool
        Apply the lever-arm effects of the sensor positions in the aircraft config.
    config_delays : bool
        Also delay the channels of the sensors whose ``delay_s`` the aircraft
        config states (alpha_vane → alpha, beta_vane → beta, pitot → V,
        accelerometer → ax ay az, gyro → p q r), added to ``delays_s``.
    """

    noise_level: float = 0.0
    noise_scale: str = "excitation"
    rate_hz: float | None = None
    biases: Mapping[str, float] = field(default_factory=dict)
    scale_factors: Mapping[str, float] = field(default_factory=dict)
    delays_s: Mapping[str, float] = field(default_factory=dict)
    quantization: Mapping[str, float] = field(default_factory=dict)
    colored: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    channels: tuple[str, ...] = ()
    seed_offset: int = 0
    lever_arms: bool = True
    config_delays: bool = False

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "sensor spec") -> "SensorSpec":
        """Build from a mapping with the field names (a TOML table, the inverse of :meth:`to_dict`).

        Raises
        ------
        ConfigError
            For unknown keys or values of the wrong type, naming them.
        """
        if not isinstance(d, Mapping):
            raise ConfigError(f"{where}: must be a table, got {type(d).__name__}")
        fields = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - fields
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} (allowed: {', '.join(sorted(fields))})")
        kw: dict[str, Any] = {}
        for k, v in d.items():
            if k in ("biases", "scale_factors", "delays_s", "quantization", "colored"):
                if not isinstance(v, Mapping):
                    raise ConfigError(f"{where}: {k} must be a table of channel = value")
                kw[k] = {str(c): (tuple(x) if k == "colored" and isinstance(x, (list, tuple)) else x) for c, x in v.items()}
            elif k == "channels":
                if isinstance(v, str) or not all(isinstance(c, str) for c in v):
                    raise ConfigError(f"{where}: channels must be a list of channel names")
                kw[k] = tuple(v)
            elif k == "seed_offset":
                if isinstance(v, bool) or not isinstance(v, int):
                    raise ConfigError(f"{where}: seed_offset must be an integer, got {v!r}")
                kw[k] = v
            elif k == "noise_scale":
                if v not in NOISE_SCALES:
                    raise ConfigError(f"{where}: noise_scale must be one of {', '.join(NOISE_SCALES)}, got {v!r}")
                kw[k] = v
            elif k in ("lever_arms", "config_delays"):
                if not isinstance(v, bool):
                    raise ConfigError(f"{where}: {k} must be true or false, got {v!r}")
                kw[k] = v
            else:  # noise_level, rate_hz
                if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
                    raise ConfigError(f"{where}: {k} must be a number, got {v!r}")
                kw[k] = None if v is None else float(v)
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (the truth file's ``noise`` entry)."""
        return {
            "noise_level": float(self.noise_level),
            "noise_scale": self.noise_scale,
            "rate_hz": None if self.rate_hz is None else float(self.rate_hz),
            "biases": {k: float(v) for k, v in self.biases.items()},
            "scale_factors": {k: float(v) for k, v in self.scale_factors.items()},
            "delays_s": {k: float(v) for k, v in self.delays_s.items()},
            "quantization": {k: float(v) for k, v in self.quantization.items()},
            "colored": {k: [float(v[0]), float(v[1])] for k, v in self.colored.items()},
            "channels": list(self.channels),
            "seed_offset": int(self.seed_offset),
            "lever_arms": bool(self.lever_arms),
            "config_delays": bool(self.config_delays),
        }


def vane_angles(
    V: np.ndarray, alpha: np.ndarray, beta: np.ndarray, omega: np.ndarray, r_m: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Airspeed, angle of attack and sideslip sensed at a point away from the CG.

    The lever-arm kernel of the data-compatibility check
    (:func:`fdtool.kinematics.equations.vane_angles`), with pitot and vanes at one point:
    ``V_s = V_cg + ω × r``; to first order ``α_s ≈ α + (p y − q x) / V`` and
    ``β_s ≈ β + (r x − p z) / V``.

    Parameters
    ----------
    V, alpha, beta : numpy.ndarray
        True airspeed (m/s), angle of attack and sideslip (rad) at the CG.
    omega : numpy.ndarray
        ``(n, 3)`` body rates p, q, r, rad/s.
    r_m : numpy.ndarray
        Sensor position relative to the CG, body axes, m.

    Returns
    -------
    (V_s, alpha_s, beta_s) : tuple of numpy.ndarray
        m/s, rad, rad.
    """
    r = np.asarray(r_m, dtype=np.float64)
    Vs, alpha_s, beta_s = kin.vane_angles(kin.body_velocity(V, alpha, beta), np.asarray(omega).T, r, r, r)
    return Vs, alpha_s, beta_s


def accelerometer_at(a_cg: np.ndarray, omega: np.ndarray, omega_dot: np.ndarray, r_m: np.ndarray) -> np.ndarray:
    """Specific force sensed by an accelerometer at ``r_m`` from the CG.

    ``a_s = a_cg + ω̇ × r + ω × (ω × r)`` (rigid body), by the kernel of the
    data-compatibility check (:func:`fdtool.kinematics.equations.accel_at_sensor`).

    Parameters
    ----------
    a_cg : numpy.ndarray
        ``(n, 3)`` specific force at the CG, m/s².
    omega, omega_dot : numpy.ndarray
        ``(n, 3)`` body rates (rad/s) and angular accelerations (rad/s²).
    r_m : numpy.ndarray
        Position relative to the CG, body axes, m.

    Returns
    -------
    numpy.ndarray
        ``(n, 3)`` specific force at the sensor, m/s².
    """
    return kin.accel_at_sensor(np.asarray(a_cg).T, np.asarray(omega).T, np.asarray(omega_dot).T,
                               np.asarray(r_m, dtype=np.float64)).T


def gauss_markov(n: int, dt: float, sigma: float, tau_s: float, rng: np.random.Generator) -> np.ndarray:
    """Stationary first-order Gauss–Markov noise, exactly discretised.

    ``x_{k+1} = e^{-dt/τ} x_k + σ √(1 − e^{-2 dt/τ}) w_k`` with ``x_0 ~ N(0, σ²)``:
    variance ``σ²`` and autocorrelation ``e^{-|lag|/τ}`` at every sample.

    Parameters
    ----------
    n : int
        Number of samples.
    dt : float
        Sample interval, s.
    sigma : float
        Standard deviation, unit of the channel.
    tau_s : float
        Correlation time, s.
    rng : numpy.random.Generator
        Random source.

    Returns
    -------
    numpy.ndarray
        ``n`` samples.
    """
    from scipy.signal import lfilter

    a = math.exp(-dt / tau_s)
    w = rng.standard_normal(n)
    w[0] = w[0] / math.sqrt(1.0 - a * a)  # stationary start: x_0 = σ w_0
    return lfilter([sigma * math.sqrt(1.0 - a * a)], [1.0, -a], w)


def _base_seed(rng: np.random.Generator | int | None) -> int:
    """One integer from the caller's generator (or the int seed itself) to seed the sensor streams."""
    if rng is None:
        return 0
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        if int(rng) < 0:
            raise ConfigError(f"sensors: seed must be >= 0, got {rng}")
        return int(rng)
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(0, 2**63 - 1))
    raise ConfigError(f"sensors: rng must be a numpy Generator or an int seed, got {type(rng).__name__}")


def _channel_rng(base: int, offset: int, name: str, stream: int) -> np.random.Generator:
    # one stream per channel and error kind (0 white, 1 coloured), so that adding noise
    # to one channel never changes another channel's noise
    return np.random.default_rng([base, int(offset), zlib.crc32(name.encode()), stream])


def _window_mask(t: np.ndarray, windows: Sequence[tuple[float, float]] | None) -> np.ndarray:
    """Samples of ``t`` inside any of ``windows`` (every sample when that leaves fewer than 2)."""
    mask = np.zeros(t.size, dtype=bool)
    for a, b in windows or ():
        mask |= (t >= a) & (t <= b)
    return mask if np.count_nonzero(mask) >= 2 else np.ones(t.size, dtype=bool)


def _check_map(spec_map: Mapping[str, Any], what: str, names: set[str]) -> None:
    for k in spec_map:
        if k not in names:
            raise ConfigError(f"sensors: {what} given for channel {k!r}, which the flight does not have")


def _finite(what: str, ch: str, v: Any, positive: bool = False, nonneg: bool = False) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise ConfigError(f"sensors: {what} of {ch!r} is not a number: {v!r}") from None
    if not np.isfinite(x) or (positive and x <= 0) or (nonneg and x < 0):
        cond = "positive" if positive else ("non-negative" if nonneg else "finite")
        raise ConfigError(f"sensors: {what} of {ch!r} must be {cond}, got {v!r}")
    return x


def apply_sensors(
    flight: FlightData,
    spec: SensorSpec,
    aircraft: AircraftConfig | None,
    rng: np.random.Generator | int | None,
    reference: Mapping[str, np.ndarray] | None = None,
    windows: Sequence[tuple[float, float]] | None = None,
) -> tuple[FlightData, dict[str, Any]]:
    """Measured flight from a true one.

    Parameters
    ----------
    flight : FlightData
        True uniform flight with canonical channels (SI).  Lever arms use
        ``p q r``, ``pdot qdot rdot`` (differentiated from p q r when absent),
        ``V alpha beta`` and ``ax ay az`` when present.
    spec : SensorSpec
        The sensor errors.
    aircraft : AircraftConfig or None
        Sensor positions ``alpha_vane``, ``beta_vane``, ``pitot`` and
        ``accelerometer`` (relative to the CG via ``aircraft.sensor_position``);
        ``None`` puts every sensor at the CG.
    rng : numpy.random.Generator or int or None
        Random source (one draw seeds the sensor streams together with
        ``spec.seed_offset``); an int is used as the seed itself.
    reference : mapping of str to numpy.ndarray, optional
        Trim value of each channel on the flight's time base (SI; positions move with
        the trim velocity), for ``noise_scale = "excitation"``; a channel without one
        takes its first sample (a simulated flight starts in trim).
    windows : sequence of (float, float), optional
        Spans (s) over which the excitation is measured: the maneuvers and their free
        response; the whole record when None or when they hold fewer than 2 samples.

    Returns
    -------
    (FlightData, dict)
        The measured flight (uniform, at ``spec.rate_hz`` or the input rate) and
        ``instrument_errors``: ``noise_level``, ``noise_sigma`` (white σ per
        channel, SI), ``colored``, ``biases``, ``scale_factors``, ``delays_s``,
        ``quantization``, ``rate_hz``, ``lever_arms`` (position and affected
        channels per sensor), ``angular_acceleration`` (how ω̇ was obtained),
        ``units`` and the order in which errors were applied.

    Raises
    ------
    ConfigError
        For errors on channels the flight lacks, or bad values (naming them).
    """
    if not isinstance(spec, SensorSpec):
        raise ConfigError(f"sensors: spec must be a SensorSpec, got {type(spec).__name__}")
    if not flight.is_uniform:
        raise MappingError(f"sensors: flight {flight.flight_id!r} must be uniform (resample it first)")
    t = flight.time
    if t.size < 2:
        raise MappingError(f"sensors: flight {flight.flight_id!r} has fewer than 2 samples")
    names = set(flight.names)
    level = _finite("noise level", "all", spec.noise_level, nonneg=True)
    if not isinstance(spec.seed_offset, (int, np.integer)) or spec.seed_offset < 0:
        raise ConfigError(f"sensors: seed_offset must be an integer >= 0, got {spec.seed_offset!r}")
    for what, m in (("bias", spec.biases), ("scale factor", spec.scale_factors), ("delay", spec.delays_s),
                    ("quantization", spec.quantization), ("colored noise", spec.colored)):
        _check_map(m, what, names)
    noisy = tuple(spec.channels) if spec.channels else tuple(
        n for n in flight.names if n in CANONICAL and n not in CONTROL_CHANNELS
    )
    _check_map({n: 0 for n in noisy}, "noise", names)
    rate = None
    if spec.rate_hz is not None:
        rate = _finite("rate_hz", "logger", spec.rate_hz, positive=True)

    values = {n: np.array(flight.values(n), dtype=np.float64) for n in flight.names}

    # 1. lever arms --------------------------------------------------------
    lever: dict[str, Any] = {}
    omega_dot_source = "not needed"
    if spec.lever_arms and aircraft is not None and {"p", "q", "r"} <= names:
        omega = np.column_stack([values["p"], values["q"], values["r"]])
        if {"V", "alpha", "beta"} <= names:
            for sensor, outs in (("alpha_vane", ("alpha",)), ("beta_vane", ("beta",)), ("pitot", ("V",))):
                if sensor not in aircraft.sensors:
                    continue
                r_m = aircraft.sensor_position(sensor)
                Vs, a_s, b_s = vane_angles(flight.values("V"), flight.values("alpha"), flight.values("beta"), omega, r_m)
                got = {"V": Vs, "alpha": a_s, "beta": b_s}
                for o in outs:
                    values[o] = got[o]
                lever[sensor] = {"position_m": [float(x) for x in r_m], "channels": list(outs)}
        if "accelerometer" in aircraft.sensors and {"ax", "ay", "az"} <= names:
            r_m = aircraft.sensor_position("accelerometer")
            if {"pdot", "qdot", "rdot"} <= names:
                omega_dot = np.column_stack([values["pdot"], values["qdot"], values["rdot"]])
                omega_dot_source = "channels pdot qdot rdot"
            else:
                # second-order central differences of the true rates (exact for quadratic motion)
                omega_dot = np.gradient(omega, t, axis=0, edge_order=2)
                omega_dot_source = "differentiated p q r"
            a = accelerometer_at(np.column_stack([values["ax"], values["ay"], values["az"]]), omega, omega_dot, r_m)
            values["ax"], values["ay"], values["az"] = a[:, 0], a[:, 1], a[:, 2]
            lever["accelerometer"] = {"position_m": [float(x) for x in r_m], "channels": ["ax", "ay", "az"]}

    # 2. delays and sampling -----------------------------------------------
    if rate is None:
        t_out = np.array(t)
    else:
        n_out = int(np.floor((t[-1] - t[0]) * rate + 1e-9)) + 1
        t_out = t[0] + np.arange(n_out) / rate
        if n_out < 2:
            raise ConfigError(f"sensors: rate_hz {rate:g} gives fewer than 2 samples over {t[-1] - t[0]:g} s")
    dt_out = float((t_out[-1] - t_out[0]) / (t_out.size - 1))
    delays = {k: _finite("delay", k, v, nonneg=True) for k, v in spec.delays_s.items()}
    if spec.config_delays and aircraft is not None:
        for sensor, outs in _SENSOR_CHANNELS.items():
            s_cfg = aircraft.sensors.get(sensor)
            if s_cfg is None or not s_cfg.delay_s:
                continue
            tau_cfg = _finite("delay_s of sensor", sensor, s_cfg.delay_s, nonneg=True)
            for o in outs:
                if o in names:
                    delays[o] = delays.get(o, 0.0) + tau_cfg
    sampled: dict[str, np.ndarray] = {}
    for n in flight.names:
        tau = delays.get(n, 0.0)
        if tau == 0.0 and rate is None:
            sampled[n] = values[n]
        else:
            sampled[n] = interpolate(t, values[n], t_out - tau, "linear")

    # 3. scale factors and biases -------------------------------------------
    scales = {k: _finite("scale factor", k, v) for k, v in spec.scale_factors.items()}
    biases = {k: _finite("bias", k, v) for k, v in spec.biases.items()}
    for n in set(scales) | set(biases):
        sampled[n] = scales.get(n, 1.0) * sampled[n] + biases.get(n, 0.0)

    # 4. noise ----------------------------------------------------------------
    base = _base_seed(rng)
    sigmas: dict[str, float] = {}
    if spec.noise_scale not in NOISE_SCALES:
        raise ConfigError(f"sensors: noise_scale must be one of {', '.join(NOISE_SCALES)}, got {spec.noise_scale!r}")
    in_windows = _window_mask(t, windows)
    for n in noisy:
        x = values[n]
        if spec.noise_scale == "range":
            # seed 000: σ from the range of the true channel over the whole record
            sig = level * float(np.max(x) - np.min(x)) / 3.0
        else:
            ref = reference.get(n) if reference is not None else None
            dev = (x - (x[0] if ref is None else np.asarray(ref, dtype=np.float64)))[in_windows]
            sig = level * float(np.sqrt(np.mean(dev * dev)))
        sigmas[n] = sig
        if sig > 0:
            sampled[n] = sampled[n] + sig * _channel_rng(base, spec.seed_offset, n, 0).standard_normal(t_out.size)
    colored: dict[str, dict[str, float]] = {}
    for n, sv in spec.colored.items():
        try:
            s_c, tau_c = sv
        except (TypeError, ValueError):
            raise ConfigError(f"sensors: colored noise of {n!r} must be (sigma, correlation time s), got {sv!r}") from None
        s_c = _finite("colored noise sigma", n, s_c, nonneg=True)
        tau_c = _finite("colored noise correlation time", n, tau_c, positive=True)
        colored[n] = {"sigma": s_c, "tau_s": tau_c}
        if s_c > 0:
            g = _channel_rng(base, spec.seed_offset, n, 1)
            sampled[n] = sampled[n] + gauss_markov(t_out.size, dt_out, s_c, tau_c, g)

    # 5. quantisation ------------------------------------------------------
    lsb = {k: _finite("quantization", k, v, positive=True) for k, v in spec.quantization.items()}
    for n, q in lsb.items():
        sampled[n] = np.round(sampled[n] / q) * q

    t_frozen = np.array(t_out)
    chans = []
    for c in flight:
        chans.append(Channel(c.name, t_frozen, sampled[c.name], c.unit, c.source, c.source_unit, c.meta))
    errors: dict[str, Any] = {
        "noise_level": level,
        "noise_scale": spec.noise_scale,
        "noise_sigma": sigmas,
        "colored": colored,
        "biases": biases,
        "scale_factors": scales,
        "delays_s": delays,
        "quantization": lsb,
        "rate_hz": float(1.0 / dt_out),
        "lever_arms": lever,
        "angular_acceleration": omega_dot_source,
        "units": {n: flight[n].unit for n in sorted(set(sigmas) | set(colored) | set(biases) | set(scales) | set(lsb))},
        "order": ["lever_arms", "delays", "scale_factors_and_biases", "white_and_colored_noise", "quantization"],
        "seed_offset": int(spec.seed_offset),
    }
    step = ProcessingStep("sensors", {"noise_level": level, "rate_hz": errors["rate_hz"],
                                      "lever_arms": sorted(lever), "seed_offset": int(spec.seed_offset)})
    return FlightData(chans, flight.meta, flight.history + (step,)), errors
