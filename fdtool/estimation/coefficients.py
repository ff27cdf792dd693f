"""Aerodynamic force and moment coefficients from flight data.

The "measured" outputs of the equation-error method (Klein & Morelli 2006, §3.5
and §5.2; seed 002 §2.1.2):

* forces from the specific-force (accelerometer) readings at the CG, minus thrust::

      CX = (m ax − Tx) / (q̄ S),  CY = (m ay − Ty) / (q̄ S),  CZ = (m az − Tz) / (q̄ S)
      CL = −CZ cos α + CX sin α,  CD = −CX cos α − CZ sin α

* moments from the rigid-body rotational equation with the full inertia tensor
  (products of inertia included), minus the thrust moment::

      [L M N]ᵀ = I ω̇ + ω × (I ω) − r_T × T
      Cl = L / (q̄ S b),  Cm = M / (q̄ S c̄),  Cn = N / (q̄ S b)

* nondimensional rates p̂ = p b / 2V, q̂ = q c̄ / 2V, r̂ = r b / 2V.

Angular accelerations are the logged ``pdot qdot rdot`` when present, otherwise
the numerical derivative of the smoothed rates, segment by segment, by the
smoother and differentiator the settings choose (``estimation.smoothing``,
``estimation.differentiation``; :mod:`fdtool.dsp.differentiate`).  Accelerometers away from the CG
are moved to it (ω̇ × r + ω × (ω × r)) when the config gives their position.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..aircraft import AircraftConfig
from ..errors import ConfigError, DataQualityWarning, EstimationError
from ..flight import FlightData

#: channels that pass from the flight to the coefficient data unchanged when present
PASS_THROUGH = ("alpha", "beta", "V", "p", "q", "r", "phi", "theta", "psi", "u", "v", "w",
                "de", "da", "dr", "de_left", "de_right", "da_left", "da_right", "df", "dstab", "throttle",
                "thrust", "ax", "ay", "az", "qbar", "rho", "mach", "h")


@dataclass(frozen=True)
class CoefficientData:
    """Coefficients and regressor signals of one segment on a uniform time base.

    Attributes
    ----------
    time : numpy.ndarray
        Sample times, s.
    dt : float
        Sample interval, s.
    signals : mapping of str to numpy.ndarray
        ``CX CY CZ CL CD Cl Cm Cn`` (1), ``phat qhat rhat`` (1), ``pdot qdot rdot`` (rad/s²),
        ``alphadot betadot`` (rad/s), ``alphadothat`` (α̇c̄/2V), ``Vdot udot`` (m/s²) and the flight's channels of :data:`PASS_THROUGH`
        (SI units, radians).
    segment : tuple of float
        Time range of the segment, s.
    sources : mapping of str to str
        How the derived signals were obtained (``"logged"``, ``"differentiated"``...).
    """

    time: np.ndarray
    dt: float
    signals: Mapping[str, np.ndarray]
    segment: tuple[float, float]
    sources: Mapping[str, str] = field(default_factory=dict)

    def __contains__(self, name: object) -> bool:
        return name in self.signals

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise EstimationError(
                f"signal {name!r} is not available for segment {self.segment[0]:.2f}-{self.segment[1]:.2f} s "
                f"(have: {', '.join(sorted(self.signals))})") from None

    def __len__(self) -> int:
        return int(self.time.size)


# -- pure kernels ------------------------------------------------------------------

def nondimensional_rates(p: np.ndarray, q: np.ndarray, r: np.ndarray, V: np.ndarray,
                         span_m: float, chord_m: float,
                         divisor: float = 2.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """p̂ = p b/(kV), q̂ = q c̄/(kV), r̂ = r b/(kV), k = ``divisor`` (2: the c̄/2V convention).

    Parameters
    ----------
    p, q, r : array_like
        Body rates, rad/s.
    V : array_like
        True airspeed, m/s.
    span_m, chord_m : float
        Lateral reference length b (the span, or half of it under
        ``lateral_reference = "half_span"``) and mean aerodynamic chord c̄, m.
    divisor : float
        k: 2 for p b/2V (default), 1 for p b/V (``rate_normalization = "V"``).

    Returns
    -------
    tuple of numpy.ndarray
        p̂, q̂, r̂ (dimensionless, radians).
    """
    kV = divisor * np.asarray(V, dtype=float)
    return (np.asarray(p) * span_m / kV, np.asarray(q) * chord_m / kV, np.asarray(r) * span_m / kV)


def transfer_moments(moments: Mapping[str, np.ndarray], forces: Mapping[str, np.ndarray], arm_m: np.ndarray,
                     lateral_m: float, chord_m: float) -> dict[str, np.ndarray]:
    """Moment coefficients about a point ``arm_m`` from the CG, from those about the CG.

    The moment about P = CG + r is M_P = M_CG − r × F (F the aerodynamic force), so::

        Cl = Cl_CG − (y CZ − z CY)/l,  Cm = Cm_CG − (z CX − x CZ)/c̄,  Cn = Cn_CG − (x CY − y CX)/l

    Parameters
    ----------
    moments : mapping
        ``Cl, Cm, Cn`` about the CG (1).
    forces : mapping
        ``CX, CY, CZ`` (1), thrust removed.
    arm_m : array_like, shape (3,)
        r = (x, y, z) of the reference point from the CG, body axes, m.
    lateral_m, chord_m : float
        Reference lengths of Cl, Cn (l) and Cm (c̄), m.

    Returns
    -------
    dict
        ``Cl, Cm, Cn`` about the reference point (1).
    """
    x, y, z = (float(v) for v in np.asarray(arm_m, dtype=float))
    CX, CY, CZ = (np.asarray(forces[k], dtype=float) for k in ("CX", "CY", "CZ"))
    return {"Cl": np.asarray(moments["Cl"]) - (y * CZ - z * CY) / lateral_m,
            "Cm": np.asarray(moments["Cm"]) - (z * CX - x * CZ) / chord_m,
            "Cn": np.asarray(moments["Cn"]) - (x * CY - y * CX) / lateral_m}


def force_coefficients(ax: np.ndarray, ay: np.ndarray, az: np.ndarray, qbar: np.ndarray,
                       mass_kg: float, wing_area_m2: float, alpha: np.ndarray | None = None,
                       thrust_body: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Body-axis force coefficients (and lift/drag when α is given).

    Parameters
    ----------
    ax, ay, az : array_like
        Specific force at the CG, body axes, m/s² (``az`` ≈ −g in level flight).
    qbar : array_like
        Dynamic pressure, Pa.
    mass_kg : float
        Mass, kg.
    wing_area_m2 : float
        Reference area, m².
    alpha : array_like, optional
        Angle of attack, rad (for CL, CD).
    thrust_body : array_like, shape (N, 3), optional
        Thrust force in body axes, N; removed so the coefficients are aerodynamic.

    Returns
    -------
    dict
        ``CX, CY, CZ`` and, with ``alpha``, ``CL, CD`` (dimensionless).
    """
    qS = np.asarray(qbar, dtype=float) * wing_area_m2
    F = np.column_stack([ax, ay, az]).astype(float) * mass_kg
    if thrust_body is not None:
        F = F - np.asarray(thrust_body, dtype=float)
    out = {"CX": F[:, 0] / qS, "CY": F[:, 1] / qS, "CZ": F[:, 2] / qS}
    if alpha is not None:
        ca, sa = np.cos(alpha), np.sin(alpha)
        out["CL"] = -out["CZ"] * ca + out["CX"] * sa
        out["CD"] = -out["CX"] * ca - out["CZ"] * sa
    return out


def aero_moments(omega: np.ndarray, omega_dot: np.ndarray, inertia: np.ndarray) -> np.ndarray:
    """Total moment about the CG from Euler's equation, I ω̇ + ω × (I ω).

    Parameters
    ----------
    omega : array_like, shape (N, 3)
        Body rates p, q, r, rad/s.
    omega_dot : array_like, shape (N, 3)
        Angular accelerations, rad/s².
    inertia : array_like, shape (3, 3)
        Inertia tensor about the CG, kg·m² (off-diagonal −Ixz, as
        :attr:`AircraftConfig.inertia`).

    Returns
    -------
    numpy.ndarray, shape (N, 3)
        Moments L, M, N, N·m.
    """
    w = np.asarray(omega, dtype=float)
    wd = np.asarray(omega_dot, dtype=float)
    J = np.asarray(inertia, dtype=float)
    return wd @ J.T + np.cross(w, w @ J.T)


def moment_coefficients(omega: np.ndarray, omega_dot: np.ndarray, inertia: np.ndarray,
                        qbar: np.ndarray, wing_area_m2: float, span_m: float, chord_m: float,
                        thrust_moment: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Cl, Cm, Cn from rates and angular accelerations.

    Parameters
    ----------
    omega, omega_dot, inertia
        See :func:`aero_moments` (rad/s, rad/s², kg·m²).
    qbar : array_like
        Dynamic pressure, Pa.
    wing_area_m2, span_m, chord_m : float
        S (m²), b (m), c̄ (m).
    thrust_moment : array_like, shape (N, 3), optional
        Moment of the thrust about the CG, N·m (removed).

    Returns
    -------
    dict
        ``Cl, Cm, Cn`` (dimensionless).
    """
    Mom = aero_moments(omega, omega_dot, inertia)
    if thrust_moment is not None:
        Mom = Mom - np.asarray(thrust_moment, dtype=float)
    qS = np.asarray(qbar, dtype=float) * wing_area_m2
    return {"Cl": Mom[:, 0] / (qS * span_m), "Cm": Mom[:, 1] / (qS * chord_m), "Cn": Mom[:, 2] / (qS * span_m)}


def smoothed_derivative(x: np.ndarray, dt: float, method: str = "fourier") -> np.ndarray:
    """Time derivative of a noisy signal, d x / dt (units of x per second), by ``method`` alone.

    :func:`fdtool.dsp.differentiate.derivative`: the analytic derivative of the global
    Fourier smoothed signal (``fourier``), the Savitzky–Golay derivative (``savgol``) or a
    central-difference stencil (``central3``, ``central5``, ``central17``).

    Parameters
    ----------
    x : array_like, shape (N,) or (N, p)
        Uniformly sampled signal(s), time along axis 0.
    dt : float
        Sample interval, s.
    method : str
        Differentiator (:data:`fdtool.dsp.differentiate.DERIVATIVE_METHODS`).
    """
    from ..dsp.differentiate import derivative

    return np.asarray(derivative(np.asarray(x, dtype=float), dt, method=method), dtype=float)


def preprocessing_options(settings: Any) -> dict[str, Any]:
    """The keyword arguments of :func:`segment_coefficients` that ``[estimation]`` settings choose.

    Parameters
    ----------
    settings : EstimationSettings
        ``smoothing``, ``differentiation``, ``savgol_window_s``, ``savgol_polyorder``,
        ``smooth_regressors``, ``rate_regressors``.

    Returns
    -------
    dict
        ``smoothing, differentiation, smooth_regressors, savgol_window_s, savgol_polyorder, rate_source``.
    """
    return {"smoothing": settings.smoothing, "differentiation": settings.differentiation,
            "smooth_regressors": settings.smooth_regressors, "savgol_window_s": settings.savgol_window_s,
            "savgol_polyorder": settings.savgol_polyorder, "rate_source": settings.rate_regressors}


def check_preprocessing(settings: Any) -> None:
    """Raise :class:`ConfigError` naming the first bad smoothing / differentiation setting.

    Parameters
    ----------
    settings : EstimationSettings
        The ``[estimation]`` settings.
    """
    from ..dsp.differentiate import DERIVATIVE_METHODS
    from ..dsp.smoothing import SMOOTHING_METHODS

    if settings.smoothing not in SMOOTHING_METHODS:
        raise ConfigError(f"estimation.smoothing = {settings.smoothing!r}: use one of {', '.join(SMOOTHING_METHODS)}")
    if settings.differentiation not in DERIVATIVE_METHODS:
        raise ConfigError(f"estimation.differentiation = {settings.differentiation!r}: use one of "
                          f"{', '.join(DERIVATIVE_METHODS)}")
    w = settings.savgol_window_s
    if not (np.isfinite(w) and w >= 0):
        raise ConfigError(f"estimation.savgol_window_s = {w!r} must be a number >= 0 (s; 0 = from the data)")
    low = 1 if settings.differentiation == "savgol" else 0
    if not low <= settings.savgol_polyorder <= 10:
        raise ConfigError(f"estimation.savgol_polyorder = {settings.savgol_polyorder!r} must lie between {low} "
                          f"and 10")


def _smoothed_states(states: dict[str, np.ndarray], dt: float, smoothing: str, differentiation: str,
                     smoothed: bool = True, savgol_window_s: float = 0.0,
                     savgol_polyorder: int = 3) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The states over the segment, smoothed when ``smoothed``, and the derivatives of the smoothed states.

    One pass over all states (:func:`fdtool.dsp.differentiate.smooth_differentiate`): with
    the Fourier smoother and differentiator the smoothed signal and its derivative come
    from the same sine series, identical to smoothing and differentiating each signal on
    its own.  The derivatives are of the smoothed states whether or not the regressors
    take the smoothed copies.
    """
    from ..dsp.differentiate import smooth_differentiate

    names = list(states)
    X = np.column_stack([states[k] for k in names])
    xs, xd, _ = smooth_differentiate(X, dt, smoothing, differentiation,
                                     window_s=savgol_window_s if savgol_window_s > 0 else None,
                                     polyorder=savgol_polyorder)
    if not smoothed:
        xs = X
    return ({k: xs[:, i] for i, k in enumerate(names)}, {k: xd[:, i] for i, k in enumerate(names)})


# -- from a flight -------------------------------------------------------------------

def air_data_to_cg(V: np.ndarray, alpha: np.ndarray, beta: np.ndarray, p: np.ndarray, q: np.ndarray,
                   r: np.ndarray, position_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Airspeed and flow angles at the CG from those measured at one point (a nose boom), exactly.

    The air velocity at the sensor is that at the CG plus ω × r, so with r = (x, y, z)::

        u = V cosβ cosα + y r − z q,  v = V sinβ + z p − x r,  w = V cosβ sinα + x q − y p
        V_CG = |(u, v, w)|,  α_CG = atan(w/u),  β_CG = asin(v/V_CG)

    Parameters
    ----------
    V, alpha, beta : array_like
        Airspeed (m/s), angle of attack and sideslip (rad) at the sensor.
    p, q, r : array_like
        Body rates, rad/s.
    position_m : array_like, shape (3,)
        Sensor position relative to the CG, body axes, m.

    Returns
    -------
    (V, alpha, beta) at the CG : numpy.ndarray
        m/s, rad, rad.
    """
    x, y, z = (float(v) for v in np.asarray(position_m, dtype=float))
    V, alpha, beta = (np.asarray(a, dtype=float) for a in (V, alpha, beta))
    u = V * np.cos(beta) * np.cos(alpha) + y * r - z * q
    v = V * np.sin(beta) + z * p - x * r
    w = V * np.cos(beta) * np.sin(alpha) + x * q - y * p
    Vc = np.sqrt(u * u + v * v + w * w)
    return Vc, np.arctan2(w, u), np.arcsin(v / Vc)


def engine_thrust(thrusts: Sequence[np.ndarray], positions_m: Sequence[Sequence[float]],
                  incidences_rad: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Total thrust force and its moment about the CG from several engines.

    Engine ``i`` pushes with T_i along its thrust line, pitched nose-up by ε_i in the body
    x–z plane: F_i = T_i (cos ε_i, 0, −sin ε_i); its moment is r_i × F_i, so unequal
    thrusts of engines at ±y give a yawing moment (differential thrust).

    Parameters
    ----------
    thrusts : sequence of array_like, each (N,)
        Thrust of each engine, N.
    positions_m : sequence of (float, float, float)
        Each engine's thrust point relative to the CG, body axes, m.
    incidences_rad : sequence of float
        Each thrust line's nose-up incidence, rad.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray), each shape (N, 3)
        Force (N) and moment about the CG (N·m), body axes.
    """
    F = None
    M = None
    for T, pos, eps in zip(thrusts, positions_m, incidences_rad):
        T = np.asarray(T, dtype=float)
        Fi = np.column_stack([T * np.cos(eps), np.zeros(T.size), -T * np.sin(eps)])
        Mi = np.cross(np.broadcast_to(np.asarray(pos, dtype=float), Fi.shape), Fi)
        F = Fi if F is None else F + Fi
        M = Mi if M is None else M + Mi
    if F is None:
        raise EstimationError("engine_thrust: no engines")
    return F, M


def _thrust(fl: FlightData, aircraft: AircraftConfig, n: int) -> tuple[np.ndarray | None, np.ndarray | None, str]:
    """Thrust force (body axes, N) and moment (N·m) when the config models thrust."""
    prop = dict(aircraft.propulsion or {})
    engines = prop.get("engines")
    if engines:
        missing = [e["thrust_channel"] for e in engines if e["thrust_channel"] not in fl]
        if missing:
            raise EstimationError(f"aircraft config {aircraft.name!r}: propulsion.engines thrust_channel(s) "
                                  f"{', '.join(repr(m) for m in missing)} not channels of the flight")
        cg = np.asarray(aircraft.cg_m, dtype=float)
        F, M = engine_thrust([fl.values(e["thrust_channel"]) for e in engines],
                             [np.asarray(e["position_m"], dtype=float) - cg for e in engines],
                             [np.radians(float(e.get("incidence_deg", 0.0))) for e in engines])
        return F, M, "engines: " + ", ".join(f"{e['name']} ({e['thrust_channel']})" for e in engines)
    ch = str(prop.get("thrust_channel", "thrust"))
    if ch not in fl:
        if prop.get("thrust_channel"):
            raise EstimationError(f"aircraft config {aircraft.name!r}: propulsion.thrust_channel {ch!r} "
                                  f"is not a channel of the flight")
        return None, None, "none"
    T = fl.values(ch)
    eps = np.radians(float(prop.get("thrust_angle_deg", 0.0)))  # thrust line pitched nose-up by eps
    F = np.column_stack([T * np.cos(eps), np.zeros(n), -T * np.sin(eps)])
    pos = prop.get("thrust_position_m")
    Mom = None
    if pos is not None:
        try:
            r = np.asarray([float(v) for v in pos]) - np.asarray(aircraft.cg_m, dtype=float)
        except (TypeError, ValueError):
            r = np.zeros(0)
        if r.shape != (3,):
            raise EstimationError(f"aircraft config {aircraft.name!r}: propulsion.thrust_position_m must be "
                                  f"three numbers (m), got {pos!r}")
        Mom = np.cross(np.broadcast_to(r, F.shape), F)
    return F, Mom, ch


#: where the rates of p̂, q̂, r̂ come from (``estimation.rate_regressors``)
RATE_SOURCES = ("regressor", "measured", "uncorrected")


def compute_coefficients(
    flight: FlightData,
    aircraft: AircraftConfig,
    t_range: tuple[float, float] | None = None,
    smoothing: str = "fourier",
    lever_arms: bool = True,
    smooth_regressors: bool = True,
    differentiation: str = "fourier",
    savgol_window_s: float = 0.0,
    savgol_polyorder: int = 3,
    rate_source: str = "regressor",
) -> CoefficientData:
    """Aerodynamic coefficients and regressor signals over one time range.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (SI).  Needs ``p q r`` and ``qbar`` (or ``rho`` and
        ``V``) for moments, ``ax ay az`` for forces, ``V`` for the rate normalisation.
    aircraft : AircraftConfig
        Geometry, mass, inertia (with Ixz), accelerometer position, thrust model.
    t_range : (float, float), optional
        Segment, s.  Derivatives are taken over the segment only so that separate
        maneuvers do not leak into each other.
    smoothing : str
        Smoother of the measured states over the segment
        (:data:`fdtool.dsp.smoothing.SMOOTHING_METHODS`): the regressor copies (with
        ``smooth_regressors``) and the signals differentiated.
    lever_arms : bool
        Move the accelerometer reading and the α, β vane readings to the CG when the
        config gives ``sensors.accelerometer`` / ``alpha_vane`` / ``beta_vane``, unless
        the flight's history shows that the compatibility stage already did.  A vane
        ahead of the CG sees α − q x/V and β + r x/V: left uncorrected, the rate
        derivatives (Cm_q, CZ_q, Cn_r, CY_r...) absorb those terms.
    smooth_regressors : bool
        Smooth the measured states that enter as regressors (α, β, V and the rates of
        p̂, q̂, r̂) over the segment by ``smoothing`` before the fit, as SIDPAC does
        before equation error.  Least squares treats regressors as exact: measurement
        noise on them biases the estimates (errors in variables — on the F-4 sample
        flight at 5 % noise, CY_r by +0.4 and CY_β by 3 %), which smoothing removes.
        The outputs (coefficients from accelerometers and angular accelerations) are
        left as measured, so their residual colour is still what the coloured-residual
        covariance sees.  Control deflections are not smoothed.
    differentiation : str
        Differentiator of the smoothed states (:data:`fdtool.dsp.differentiate.DERIVATIVE_METHODS`)
        for the angular accelerations that are not logged and for α̇, β̇, V̇, u̇.
    savgol_window_s, savgol_polyorder : float, int
        Savitzky–Golay window (s; 0 = from the data) and order, for ``savgol``.
    rate_source : {"regressor", "measured", "uncorrected"}
        The rates of p̂, q̂, r̂ (:data:`RATE_SOURCES`): the regressor copies (smoothed with
        ``smooth_regressors``; default), the measured rates (corrected for the configured
        ``sensors.rate_gyro.bias``, unsmoothed) or the rates as logged (before that
        correction; FVSysID's ``attas_regLS`` does this).  The airspeed of the
        normalisation is the regressor V in every case.

    The aircraft config's conventions apply: ``sensors.accelerometer.bias`` and
    ``sensors.rate_gyro.bias`` are subtracted first; p̂, q̂, r̂ use ``rate_normalization`` and
    ``lateral_reference`` (:func:`nondimensional_rates`); Cl, Cn use the lateral reference
    length; the moments are taken about ``geometry.moment_reference_m``
    (:func:`transfer_moments`); ``propulsion.engines`` thrust (:func:`engine_thrust`) is
    removed from forces and moments.

    Returns
    -------
    CoefficientData

    Raises
    ------
    EstimationError
        The flight is not uniform, the segment is too short, or a needed channel is missing.
    """
    fl = flight.slice(*t_range) if t_range is not None else flight
    # the segment's samples are what must be uniform (checking the whole flight for each of
    # hundreds of maneuvers cost more than their smoothing)
    if len(fl) and fl[fl.names[0]].samples and not fl.is_uniform:
        raise EstimationError("estimation needs a uniform flight: resample it first (fdtool.FlightData.resample)")
    if not len(fl) or fl[fl.names[0]].samples < 8:
        lo, hi = t_range if t_range else (flight.t_start, flight.t_end)
        raise EstimationError(f"segment {lo:.2f}-{hi:.2f} s has fewer than 8 samples")
    t = np.asarray(fl[fl.names[0]].time)
    dt = float(np.median(np.diff(t)))
    n = t.size
    sig: dict[str, np.ndarray] = {k: fl.values(k) for k in PASS_THROUGH if k in fl}
    src: dict[str, str] = {}
    done = {}
    for h in flight.history:
        if h.name == "compat":
            done["acc"] = done.get("acc", False) or bool(h.params.get("accelerometer_to_cg"))
            done["vanes"] = done.get("vanes", False) or bool(h.params.get("vanes_to_cg"))
    acc_arm = lever_arms and not done.get("acc", False)
    vane_arm = lever_arms and not done.get("vanes", False)
    for k, v in sig.items():
        if not np.all(np.isfinite(v)):
            raise EstimationError(f"channel {k!r} has NaN or inf values in segment {t[0]:.2f}-{t[-1]:.2f} s")
    for k in ("pdot", "qdot", "rdot"):
        if k in fl and not np.all(np.isfinite(fl.values(k))):
            raise EstimationError(f"channel {k!r} has NaN or inf values in segment {t[0]:.2f}-{t[-1]:.2f} s")
    if rate_source not in RATE_SOURCES:
        raise ConfigError(f"estimation.rate_regressors = {rate_source!r}: use one of {', '.join(RATE_SOURCES)}")
    uncorrected = {k: sig[k] for k in ("p", "q", "r") if k in sig}
    # known instrument biases (sensors.<name>.bias) come off before anything uses the signals
    for sensor, keys in (("rate_gyro", ("p", "q", "r")), ("accelerometer", ("ax", "ay", "az"))):
        bias = getattr(aircraft.sensors.get(sensor), "bias", None)
        if bias is not None:
            for k, b0 in zip(keys, bias):
                if k in sig and b0:
                    sig[k] = sig[k] - float(b0)
                    src[k] = f"bias {float(b0):.6g} removed (sensors.{sensor}.bias)"
    boom = aircraft.sensors.get("air_data")
    if vane_arm and boom is not None and all(k in sig for k in ("p", "q", "r", "V", "alpha", "beta")):
        r_b = aircraft.sensor_position("air_data")
        if np.any(r_b != 0):
            sig["V"], sig["alpha"], sig["beta"] = air_data_to_cg(sig["V"], sig["alpha"], sig["beta"], sig["p"],
                                                                 sig["q"], sig["r"], r_b)
            src["alpha beta V"] = f"moved to CG from the air_data boom at {r_b.tolist()} m (exact)"
    elif vane_arm and all(k in sig for k in ("p", "q", "r", "V")):
        # first order of the exact relation (seed 001 eq. 15): α_vane = α + (p y − q x)/V,
        # β_vane = β + (r x − p z)/V; the second-order error is (ω r / V)², negligible
        for vane, ang in (("alpha_vane", "alpha"), ("beta_vane", "beta")):
            r_v = aircraft.sensor_position(vane)
            if ang in sig and vane in aircraft.sensors and np.any(r_v != 0):
                if ang == "alpha":
                    d = (sig["p"] * r_v[1] - sig["q"] * r_v[0]) / sig["V"]
                else:
                    d = (sig["r"] * r_v[0] - sig["p"] * r_v[2]) / sig["V"]
                sig[ang] = sig[ang] - d
                src[ang] = f"moved to CG from the {vane} at {r_v.tolist()} m"
    if "qbar" not in sig and "rho" in sig and "V" in sig:
        sig["qbar"] = 0.5 * sig["rho"] * sig["V"] ** 2
        src["qbar"] = "rho*V^2/2"
    # regressor copies of the measured states (the moments and forces keep the raw rates),
    # and the states' derivatives, from one smoothing pass
    reg = {k: sig[k] for k in SMOOTHED_REGRESSORS if k in sig}
    smooth_reg = smooth_regressors and n >= 16  # a shorter segment cannot tell noise from signal
    dots: dict[str, np.ndarray] = {}
    if reg:
        reg, dots = _smoothed_states(reg, dt, smoothing, differentiation, smoothed=smooth_reg,
                                     savgol_window_s=savgol_window_s, savgol_polyorder=savgol_polyorder)
    if smooth_reg and reg and smoothing != "none":
        for k in reg:
            src[k + " (regressor)"] = f"smoothed ({smoothing})"
    how = f"differentiated ({differentiation}, {smoothing} smoothing)"
    S, b, c = aircraft.wing_area_m2, aircraft.lateral_length_m, aircraft.chord_m
    kdiv = aircraft.rate_divisor
    have_rates = all(k in sig for k in ("p", "q", "r"))
    # each angular acceleration a rate gives (a longitudinal record may log q alone)
    for k in ("p", "q", "r"):
        if k + "dot" in fl:
            sig[k + "dot"] = fl.values(k + "dot")
            src[k + "dot"] = "logged"
        elif k in dots:
            sig[k + "dot"] = dots[k]
            src[k + "dot"] = how
    if have_rates:
        omega = np.column_stack([sig["p"], sig["q"], sig["r"]])
        omega_dot = np.column_stack([sig["pdot"], sig["qdot"], sig["rdot"]])
        if "V" in sig:
            rates = {"regressor": reg, "measured": sig, "uncorrected": uncorrected}[rate_source]
            sig["phat"], sig["qhat"], sig["rhat"] = nondimensional_rates(rates["p"], rates["q"], rates["r"],
                                                                         reg["V"], b, c, kdiv)
            src["phat qhat rhat"] = (f"{rate_source} rates, {aircraft.conventions()['rate_normalization']}")
    for k in ("alpha", "beta", "V", "u"):
        if k in sig:
            sig[k + "dot"] = dots[k]
            src[k + "dot"] = how
    # the moment and force equations above used the states as measured; from here on the
    # states are regressors
    sig.update(reg)
    if "alphadot" in sig and "V" in sig:
        # α̇ c̄ / 2V (or / V, rate_normalization), the Cm_alphadot regressor
        sig["alphadothat"] = sig["alphadot"] * c / (kdiv * sig["V"])
    if "qbar" in sig:
        qbar = sig["qbar"]
        if np.any(qbar <= 0):
            raise EstimationError(f"dynamic pressure qbar is not positive in segment {t[0]:.2f}-{t[-1]:.2f} s")
        F_T, M_T, tsrc = _thrust(fl, aircraft, n)
        src["thrust"] = tsrc
        if all(k in sig for k in ("ax", "ay", "az")):
            a = np.column_stack([sig["ax"], sig["ay"], sig["az"]])
            rpos = aircraft.sensor_position("accelerometer")
            if acc_arm and have_rates and np.any(rpos != 0):
                # specific force at the sensor = at CG + ω̇ × r + ω × (ω × r)
                a = a - (np.cross(omega_dot, rpos) + np.cross(omega, np.cross(omega, rpos)))
                src["accel"] = f"moved to CG from {rpos.tolist()} m"
            sig.update(force_coefficients(a[:, 0], a[:, 1], a[:, 2], qbar, aircraft.mass_kg, S,
                                          sig.get("alpha"), F_T))
        if have_rates:
            mom = moment_coefficients(omega, omega_dot, aircraft.inertia, qbar, S, b, c, M_T)
            arm = aircraft.moment_arm_m
            if np.any(arm != 0):
                if not all(k in sig for k in ("CX", "CY", "CZ")):
                    raise EstimationError(f"aircraft config {aircraft.name!r}: geometry.moment_reference_m needs the "
                                          f"force coefficients to transfer the moments (no ax, ay, az)")
                mom = transfer_moments(mom, sig, arm, b, c)
                src["moments"] = f"about {arm.tolist()} m from the CG (geometry.moment_reference_m)"
            sig.update(mom)
            if any(src[k + "dot"] != "logged" for k in ("p", "q", "r")):
                # For the frequency domain: Cx = d/dt(z) + rest with z = (J ω)/(q̄̄ S l), q̄̄ the
                # segment mean, so the transform of the angular-acceleration part is jω Z
                # (no numerical differentiation there); rest holds the differentiated remainder.
                J = aircraft.inertia
                Jw = omega @ J.T
                Jwd = omega_dot @ J.T
                qm = float(np.mean(qbar))
                for i, (co, ln) in enumerate((("Cl", b), ("Cm", c), ("Cn", b))):
                    sig["_dot_" + co] = Jw[:, i] / (qm * S * ln)
                    sig["_rest_" + co] = sig[co] - Jwd[:, i] / (qm * S * ln)
    else:
        warnings.warn(f"no qbar (or rho and V) in segment {t[0]:.2f}-{t[-1]:.2f} s: "
                      f"aerodynamic coefficients cannot be formed", DataQualityWarning, stacklevel=2)
    for k, v in sig.items():
        if not np.all(np.isfinite(v)):
            raise EstimationError(f"channel {k!r} has NaN or inf values in segment {t[0]:.2f}-{t[-1]:.2f} s")
    seg = (float(t[0]), float(t[-1])) if t_range is None else (float(t_range[0]), float(t_range[1]))
    return CoefficientData(t, dt, sig, seg, src)


#: measured states that enter the models as regressors (smoothed unless told otherwise)
SMOOTHED_REGRESSORS = ("alpha", "beta", "V", "u", "p", "q", "r")


def segment_coefficients(
    flight: FlightData,
    aircraft: AircraftConfig,
    segments: Sequence[Any],
    smoothing: str = "fourier",
    lever_arms: bool = True,
    smooth_regressors: bool = True,
    differentiation: str = "fourier",
    savgol_window_s: float = 0.0,
    savgol_polyorder: int = 3,
    rate_source: str = "regressor",
) -> list[CoefficientData]:
    """:func:`compute_coefficients` for each segment, each smoothed and differentiated on its own.

    Parameters
    ----------
    segments : sequence
        :class:`fdtool.maneuvers.Segment` objects or ``(t_start, t_end)`` pairs, s.
    smoothing, lever_arms, smooth_regressors, differentiation, savgol_window_s, savgol_polyorder, rate_source
        As in :func:`compute_coefficients` (:func:`preprocessing_options` gives them from settings).
    """
    return [compute_coefficients(flight, aircraft, segment_range(s), smoothing, lever_arms, smooth_regressors,
                                 differentiation, savgol_window_s, savgol_polyorder, rate_source)
            for s in segments]


def segment_range(seg: Any) -> tuple[float, float]:
    """``(t_start, t_end)`` of a Segment, a mapping or a pair, s."""
    if hasattr(seg, "t_start") and hasattr(seg, "t_end"):
        lo, hi = float(seg.t_start), float(seg.t_end)
    elif isinstance(seg, Mapping):
        lo, hi = float(seg["t_start"]), float(seg["t_end"])
    else:
        try:
            lo, hi = (float(x) for x in seg)
        except (TypeError, ValueError):
            raise EstimationError(f"segment {seg!r} is not a (t_start, t_end) pair") from None
    if not hi > lo:
        raise EstimationError(f"segment {lo:g}:{hi:g} s is empty (end must be after start)")
    return lo, hi
