"""Maneuver detection, input-type recognition and rating over a whole flight.

A window *passes* (seed 002 §2.1.3, Table 2.5) when

1. a control of the axis was moved: input SNR ≥ ``snr_usable``;
2. the aircraft responded: response SNR ≥ ``snr_usable`` (the seed's α / β
   signal-to-noise test with the trim removed);
3. the response's Fourier content lies around the aircraft's modes: the
   fraction of the response's excess power inside ``band_hz`` reaches
   ``power_threshold`` (eqs. 2.12, 2.25–2.26);
4. the regressor correlations are not random: their rate of change stays
   below ``corr_rate_max`` (in trim the "correlations" are those of sensor
   noise and jump from window to window; in a maneuver they are steady).

A maneuver is a run of windows in which a control moved that holds at least
one passing window.  Inside it the samples where a control departs from its
trim give the boundaries (one segment per cluster of control activity closer
than ``merge_gap_s``).  The trim is the smaller excursion of two references: a
running median over ``trim_s`` (a long pulse is not a trim change) and the
run's edge levels with a least-absolute-deviation change point between them (a
retrim or a surface stuck in mid-flight is not a maneuver).  Controls and
activity clusters much smaller than the largest concurrent input (any axis,
``incidental_ratio``, ``min_input_deg``) are a pilot's corrections, not inputs.
An input flown for several identical periods (a multisine) is cut into one
segment per period.  Each segment is then rated on its own samples (not on
windows): SNR, largest regressor |r|, condition number and effective rank of
the regressor correlation matrix, band content, and the standard errors an
equation-error fit of the default model could reach there.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from ..errors import ConfigError, DataQualityWarning, FdtoolError
from ..flight import FlightData
from ..settings import ManeuverSettings
from .features import (
    WindowFeatures,
    band_content,
    condition_number,
    correlation,
    correlation_summary,
    excess_spectrum,
    noise_floor,
    noise_std,
    window_features,
)
from .segment import Segment


@dataclass(frozen=True)
class AxisSpec:
    """Channels of one axis.

    Attributes
    ----------
    name : str
        ``"longitudinal"`` or ``"lateral"``.
    responses : tuple of str
        Response channels (SNR, spectrum).
    inputs : tuple of str
        Control channels.
    regressors : tuple of str
        Regressors of the default models (rates are made nondimensional with
        the aircraft geometry for the standard errors).
    extra : tuple of str
        Further channels reported in the evidence (attitude, acceleration).
    """

    name: str
    responses: tuple[str, ...]
    inputs: tuple[str, ...]
    regressors: tuple[str, ...]
    extra: tuple[str, ...]


# split surfaces count as inputs of their axis (a failed aircraft is flown on the healthy side)
LONGITUDINAL = AxisSpec("longitudinal", ("alpha", "q", "az"), ("de", "de_left", "de_right"), ("alpha", "q", "de"),
                        ("theta",))
LATERAL = AxisSpec("lateral", ("beta", "p", "r", "ay"), ("da", "dr", "da_left", "da_right"),
                   ("beta", "p", "r", "da", "dr"), ("phi",))
CONTROLS = LONGITUDINAL.inputs + LATERAL.inputs
AXIS_SPECS = (LONGITUDINAL, LATERAL)

#: default models: coefficient -> regressors (besides the bias ``_0``)
DEFAULT_MODELS = {
    "longitudinal": {"Cm": ("alpha", "q", "de"), "CZ": ("alpha", "q", "de")},
    "lateral": {"Cl": ("beta", "p", "r", "da", "dr"), "Cn": ("beta", "p", "r", "da", "dr")},
}


# ---------------------------------------------------------------------------
# input-type recognition
# ---------------------------------------------------------------------------
def input_pulses(u: np.ndarray, fs: float, trim: float, level: float = 0.3) -> list[tuple[int, float, float]]:
    """The pulses of a control signal: runs beyond ``level`` × its peak excursion.

    Parameters
    ----------
    u : numpy.ndarray
        Control samples over the maneuver, rad.
    fs : float
        Sample rate, Hz.
    trim : float
        Trim value of the control, rad.
    level : float
        Fraction of the peak excursion that makes a sample part of a pulse.

    Returns
    -------
    list of (sign, duration_s, peak)
        One entry per pulse in time order; adjacent runs of one sign separated
        by less than a quarter of the shorter one are joined (noise dips).
    """
    d = np.asarray(u, dtype=np.float64) - trim
    peak = float(np.max(np.abs(d))) if d.size else 0.0
    if peak <= 0:
        return []
    s = np.where(np.abs(d) > level * peak, np.sign(d), 0.0).astype(int)
    change = np.flatnonzero(np.diff(s)) + 1
    bounds = np.concatenate([[0], change, [s.size]])
    runs = []  # (sign, i0, i1)
    for a, b in zip(bounds[:-1], bounds[1:]):
        if s[a] != 0:
            runs.append([int(s[a]), int(a), int(b)])
    joined: list[list[int]] = []
    for r in runs:
        if joined and joined[-1][0] == r[0]:
            gap = r[1] - joined[-1][2]
            shorter = min(r[2] - r[1], joined[-1][2] - joined[-1][1])
            if gap <= max(1, shorter // 4):
                joined[-1][2] = r[2]
                continue
        joined.append(r)
    # runs of one or two samples are noise spikes, not pulses
    joined = [r for r in joined if r[2] - r[1] >= max(2, int(0.04 * fs))]
    # after dropping spikes, merge again same-sign neighbours
    out: list[list[int]] = []
    for r in joined:
        if out and out[-1][0] == r[0]:
            out[-1][2] = r[2]
        else:
            out.append(list(r))
    return [(sg, (b - a) / fs, float(np.max(np.abs(d[a:b])))) for sg, a, b in out]


def _centroid_ratio(d: np.ndarray, fs: float) -> float:
    """Spectral centroid of the second half of a signal over that of the first half."""
    h = d.size // 2
    if h < 8:
        return 1.0
    cents = []
    for part in (d[:h], d[h:2 * h]):
        x = (part - part.mean()) * np.hanning(h)
        P = np.abs(np.fft.rfft(x)) ** 2
        f = np.fft.rfftfreq(h, 1.0 / fs)
        cents.append(float(np.sum(f * P) / np.sum(P)) if np.sum(P) > 0 else 0.0)
    return cents[1] / cents[0] if cents[0] > 0 else 1.0


def classify_input(u: np.ndarray, fs: float, trim: float) -> tuple[str, dict[str, Any]]:
    """Recognise the input type from the shape of a control signal.

    Doublet: two opposite pulses of similar width (ratio 0.5–2).  3-2-1-1: four
    alternating pulses whose widths are 3:2:1:1 (each within 35 %).  Pulse: one
    one-sided pulse.  Many alternating pulses (≥ 5): a *sweep* when the pulse
    widths trend monotonically (rank correlation with time |ρ| ≥ 0.95, widths
    spanning a factor ≥ 1.5) at a steady amplitude (coefficient of variation of
    the pulse peaks < 0.1), a *multisine* when the widths vary (spread ≥ 1.5).
    Anything else (a single sinusoid, three pulses, ...): other.

    Parameters
    ----------
    u : numpy.ndarray
        Control samples over the maneuver, rad.
    fs : float
        Sample rate, Hz.
    trim : float
        Trim value, rad.

    Returns
    -------
    kind : str
    evidence : dict
        ``pulse_signs``, ``pulse_widths_s``.
    """
    pulses = input_pulses(u, fs, trim)
    signs = [p[0] for p in pulses]
    widths = np.array([p[1] for p in pulses])
    ev: dict[str, Any] = {"pulse_signs": signs, "pulse_widths_s": [round(float(w), 3) for w in widths]}
    n = len(pulses)
    alternating = all(signs[i] != signs[i + 1] for i in range(n - 1))
    if n == 0:
        return "other", ev
    if n == 1:
        return "pulse", ev
    if n == 2 and alternating and 0.5 <= widths[0] / widths[1] <= 2.0:
        return "doublet", ev
    if n == 4 and alternating:
        unit = widths / (widths.sum() / 7.0)
        if np.all(np.abs(unit - np.array([3.0, 2.0, 1.0, 1.0])) <= 0.35 * np.array([3.0, 2.0, 1.0, 1.0])):
            return "3-2-1-1", ev
    if n >= 5:
        from scipy.stats import spearmanr

        # the pulses of a sweep narrow (or widen) steadily at a constant
        # amplitude; those of a multisine vary in width and height irregularly
        inner = slice(1, n - 1)  # the first and last pulse are cut by the start and end
        w_in = widths[inner] if n >= 6 else widths
        rho = float(spearmanr(np.arange(w_in.size), w_in)[0]) if np.ptp(w_in) > 0 else 0.0
        spread = float(widths.max() / max(widths.min(), 1e-12))
        peaks = np.array([p[2] for p in pulses])[inner] if n >= 6 else np.array([p[2] for p in pulses])
        cv = float(np.std(peaks) / np.mean(peaks)) if np.mean(peaks) > 0 else 0.0
        ev["width_trend"] = round(rho, 3)
        ev["width_spread"] = round(spread, 3)
        ev["peak_variation"] = round(cv, 3)
        ev["centroid_ratio"] = round(_centroid_ratio(np.asarray(u, dtype=np.float64) - trim, fs), 3)
        # Schroeder-phased multisines are sweep-like too (their spectral centroid
        # moves as well), so the test is the steadiness: a sweep's half-periods
        # shrink (or grow) strictly monotonically at a constant amplitude
        if abs(rho) >= 0.95 and spread >= 1.5 and cv < 0.1:
            return "sweep", ev
        if spread < 1.5:
            return "other", ev  # one frequency throughout: a sinusoid, neither sweep nor multisine
        return "multisine", ev
    return "other", ev


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------
def _check(flight: FlightData, settings: ManeuverSettings | None) -> ManeuverSettings:
    if settings is None:
        settings = ManeuverSettings()
    if not isinstance(settings, ManeuverSettings):
        raise ConfigError(f"maneuver settings must be a ManeuverSettings, got {type(settings).__name__}")
    if not isinstance(flight, FlightData):
        raise FdtoolError(f"detect_maneuvers needs a FlightData, got {type(flight).__name__}")
    if not flight.is_uniform:
        raise FdtoolError(f"flight {flight.flight_id!r} is not on one uniform time base; resample it first")
    s = settings
    if not s.window_s > 0:
        raise ConfigError(f"settings: [maneuvers] window_s must be positive, got {s.window_s}")
    if not 0 < s.step_s <= s.window_s:
        raise ConfigError(f"settings: [maneuvers] step_s must be in (0, window_s], got {s.step_s}")
    if not 0 < s.snr_usable <= s.snr_good:
        raise ConfigError(f"settings: [maneuvers] need 0 < snr_usable <= snr_good, got {s.snr_usable}, {s.snr_good}")
    if not 0 < s.corr_threshold <= 1:
        raise ConfigError(f"settings: [maneuvers] corr_threshold must be in (0, 1], got {s.corr_threshold}")
    if not 0 <= s.power_threshold <= 1:
        raise ConfigError(f"settings: [maneuvers] power_threshold must be in [0, 1], got {s.power_threshold}")
    lo, hi = s.band_hz
    if not 0 <= lo < hi:
        raise ConfigError(f"settings: [maneuvers] band_hz must be (low, high) with 0 <= low < high, got {s.band_hz}")
    if not s.cond_good <= s.cond_usable:
        raise ConfigError(f"settings: [maneuvers] need cond_good <= cond_usable, got {s.cond_good}, {s.cond_usable}")
    return s


class FlightView:
    """Arrays of a uniform flight with per-channel noise estimates, each computed once.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight.
    band_hz : (float, float)
        Band of the aircraft's modes, Hz (its upper edge bounds the smoothed
        derivatives of the standard-error prediction).

    Non-finite samples are bridged by linear interpolation (with a
    :class:`DataQualityWarning` naming the channel).
    """

    def __init__(self, flight: FlightData, band_hz: tuple[float, float]) -> None:
        self.flight = flight
        self.t = flight.time
        self.fs = 1.0 / flight.dt if flight.dt > 0 else 0.0
        self.band_hz = band_hz
        self._noise: dict[str, float] = {}
        self._clean: dict[str, np.ndarray] = {}
        self._trim: dict[tuple[str, float], np.ndarray] = {}

    def has(self, name: str) -> bool:
        """Whether channel ``name`` is in the flight."""
        return name in self.flight

    def x(self, name: str) -> np.ndarray:
        """Samples of channel ``name`` (SI), non-finite ones interpolated."""
        if name not in self._clean:
            v = np.asarray(self.flight.values(name), dtype=np.float64)
            if not np.all(np.isfinite(v)):
                bad = ~np.isfinite(v)
                warnings.warn(f"channel {name!r}: {int(bad.sum())} non-finite samples interpolated for maneuver detection",
                              DataQualityWarning, stacklevel=3)
                idx = np.flatnonzero(~bad)
                if idx.size == 0:
                    v = np.zeros_like(v)
                else:
                    v = np.interp(np.arange(v.size), idx, v[idx])
            self._clean[name] = v
        return self._clean[name]

    def trim(self, name: str, trim_s: float) -> np.ndarray:
        """Running trim of channel ``name`` over the whole flight (:func:`running_trim`), cached.

        After a scan the window trims of :class:`WindowFeatures` are used (the
        same running median, already computed), held over each window's centre.
        """
        key = (name, float(trim_s))
        if key not in self._trim:
            self._trim[key] = running_trim(self.x(name), self.fs, trim_s)
        return self._trim[key]

    def adopt_trims(self, feats: WindowFeatures, trim_s: float) -> None:
        """Take the per-window trims of a scan as the channels' running trims (no second median)."""
        n = self.t.size
        step_n = max(1, int(round(feats.step_s * self.fs)))
        win_n = int(round(feats.window_s * self.fs))
        w = np.clip((np.arange(n) - win_n // 2) // step_n, 0, max(feats.n_windows - 1, 0))
        for c, tr in feats.trim.items():
            if tr.size:
                self._trim.setdefault((c, float(trim_s)), tr[w])

    def noise(self, name: str) -> float:
        """Noise standard deviation of channel ``name`` (floored, > 0), its unit."""
        if name not in self._noise:
            x = self.x(name)
            self._noise[name] = noise_floor(x, noise_std(x))
        return self._noise[name]


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last+1) index pairs of the True runs of a boolean array."""
    if mask.size == 0:
        return []
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def _trim(view: "FlightView", c: str, i0: int, i1: int, trim_s: float) -> float:
    """Trim value over a segment: the median of the running trim (:func:`running_trim`) there.

    Not the samples just before the segment: those may be the end of a
    previous maneuver (a multisine flown twice).
    """
    return float(np.median(view.trim(c, trim_s)[i0:i1]))


def _airdata(view: FlightView, aircraft: Any, i0: int, i1: int) -> tuple[float, float, dict[str, str]]:
    """Mean dynamic pressure (Pa) and airspeed (m/s) over a segment, with where they came from."""
    src: dict[str, str] = {}
    fc = dict(getattr(aircraft, "flight_condition", {}) or {})
    V = math.nan
    if view.has("V"):
        V = float(np.mean(view.x("V")[i0:i1]))
        src["V"] = "channel V"
    elif "V_mps" in fc:
        V = float(fc["V_mps"])
        src["V"] = "aircraft flight_condition.V_mps"
    qbar = math.nan
    if view.has("qbar"):
        qbar = float(np.mean(view.x("qbar")[i0:i1]))
        src["qbar"] = "channel qbar"
    elif math.isfinite(V):
        rho = math.nan
        if view.has("rho"):
            rho = float(np.mean(view.x("rho")[i0:i1]))
            src["rho"] = "channel rho"
        elif "rho_kgm3" in fc:
            rho = float(fc["rho_kgm3"])
            src["rho"] = "aircraft flight_condition.rho_kgm3"
        elif view.has("h") or "altitude_m" in fc:
            from ..atmosphere import density

            h = float(np.mean(view.x("h")[i0:i1])) if view.has("h") else float(fc["altitude_m"])
            rho = float(density(h))
            src["rho"] = "ISA at " + ("channel h" if view.has("h") else "flight_condition.altitude_m")
        if math.isfinite(rho):
            qbar = 0.5 * rho * V * V
            src["qbar"] = "0.5 rho V^2"
    return qbar, V, src


def _rate_noise(view: FlightView, rate: str, accel: str, fc_hz: float) -> tuple[float, str]:
    """Noise σ of an angular acceleration (rad/s²): measured channel, else smoothed derivative of the rate.

    For white rate noise σ at ``fs`` differentiated and low-passed at ``fc``,
    the one-sided spectrum (2πf)²·2σ²/fs integrates to (2π)²·2σ²·fc³/(3 fs).
    """
    if view.has(accel):
        return view.noise(accel), f"channel {accel}"
    s = view.noise(rate)
    return s * 2.0 * math.pi * fc_hz * math.sqrt(2.0 * fc_hz / (3.0 * view.fs)), f"derivative of {rate} to {fc_hz:g} Hz"


def predicted_stderr(view: FlightView, aircraft: Any, axis: str, i0: int, i1: int,
                     excited: dict[str, bool]) -> tuple[dict[str, float], dict[str, Any]]:
    """Standard errors an equation-error fit of the default models could reach on a segment.

    cov(θ) = σ_C² (XᵀX)⁻¹ with X = [1, regressors] (rates nondimensional:
    p̂ = p b/2V, q̂ = q c̄/2V, r̂ = r b/2V) and σ_C the noise of the measured
    coefficient: CZ = m a_z / (q̄ S), Cm = I_y q̇ / (q̄ S c̄), Cl = (I_x ṗ − I_xz ṙ) / (q̄ S b),
    Cn = (I_z ṙ − I_xz ṗ) / (q̄ S b).  Regressor noise is ignored, so these are
    lower bounds (what white equation errors of that size allow).  Controls that
    were not moved get ``inf``: the segment cannot determine their derivatives.

    Returns
    -------
    stderr : dict of str to float
    info : dict
        ``sigma_C`` per coefficient, air-data sources, or a ``note`` why nothing
        could be computed.
    """
    info: dict[str, Any] = {}
    if aircraft is None:
        info["note"] = "no aircraft config: geometry needed for coefficient noise"
        return {}, info
    qbar, V, src = _airdata(view, aircraft, i0, i1)
    info["airdata"] = src
    if not (math.isfinite(qbar) and qbar > 0 and math.isfinite(V) and V > 0):
        info["note"] = "no airspeed / dynamic pressure (channels V, qbar, rho or flight_condition V_mps, rho_kgm3)"
        return {}, info
    S, b, c = aircraft.wing_area_m2, aircraft.span_m, aircraft.chord_m
    fcut = view.band_hz[1]
    sig_c: dict[str, float] = {}
    srcs: dict[str, str] = {}
    if axis == "longitudinal":
        if view.has("q"):
            s_qd, srcs["Cm"] = _rate_noise(view, "q", "qdot", fcut)
            sig_c["Cm"] = aircraft.Iyy_kgm2 * s_qd / (qbar * S * c)
        if view.has("az"):
            sig_c["CZ"] = aircraft.mass_kg * view.noise("az") / (qbar * S)
            srcs["CZ"] = "channel az"
    else:
        if view.has("p") and view.has("r"):
            s_pd, srcs["Cl"] = _rate_noise(view, "p", "pdot", fcut)
            s_rd, srcs["Cn"] = _rate_noise(view, "r", "rdot", fcut)
            Ixz = aircraft.Ixz_kgm2
            sig_c["Cl"] = math.hypot(aircraft.Ixx_kgm2 * s_pd, Ixz * s_rd) / (qbar * S * b)
            sig_c["Cn"] = math.hypot(aircraft.Izz_kgm2 * s_rd, Ixz * s_pd) / (qbar * S * b)
    info["sigma_C"] = sig_c
    info["sigma_C_source"] = srcs
    scale = {"p": b / (2 * V), "q": c / (2 * V), "r": b / (2 * V)}
    out: dict[str, float] = {}
    for coef, regs in DEFAULT_MODELS[axis].items():
        if coef not in sig_c:
            continue
        present = [r for r in regs if view.has(r)]
        used = [r for r in present if not (r in ("de", "da", "dr") and not excited.get(r, False))]
        X = np.column_stack([np.ones(i1 - i0)] + [view.x(r)[i0:i1] * scale.get(r, 1.0) for r in used])
        # scale columns before inverting so the conditioning is that of the data, not of units
        nrm = np.sqrt(np.sum(X * X, axis=0))
        nrm[nrm == 0] = 1.0
        Xs = X / nrm
        try:
            cov_s = np.linalg.inv(Xs.T @ Xs)
            se = np.sqrt(np.clip(np.diag(cov_s), 0.0, None)) / nrm * sig_c[coef]
            if not np.all(np.isfinite(se)) or np.linalg.cond(Xs.T @ Xs) > 1e12:
                raise np.linalg.LinAlgError
        except np.linalg.LinAlgError:
            se = np.full(len(used) + 1, math.inf)
        out[f"{coef}_0"] = float(se[0])
        for r, v in zip(used, se[1:]):
            out[f"{coef}_{r}"] = float(v)
        for r in present:
            if r not in used:
                out[f"{coef}_{r}"] = math.inf
    return out, info


def _outside_trim(view: "FlightView", c: str, i0: int, i1: int, trim_s: float) -> float:
    """A control's trim around a segment: the median of the half seconds just before and after it.

    A control is at trim on both sides of its input (a stuck surface or a
    retrim elsewhere in the flight does not matter); the running trim is the
    fallback at the ends of the flight.
    """
    x = view.x(c)
    h = max(2, int(round(0.5 * view.fs)))
    if i0 - h < 0 or i1 + h > x.size:
        return _trim(view, c, i0, i1, trim_s)
    return float(np.median(np.concatenate([x[i0 - h:i0], x[i1:i1 + h]])))


def _segment_features(view: FlightView, spec: AxisSpec, i0: int, i1: int, s: ManeuverSettings,
                      controls: Sequence[str] | None = None) -> dict[str, Any]:
    """SNR, correlations, condition number and band content over the samples of one segment.

    Controls not in ``controls`` (when given) are left out of the correlation
    matrix: a model fitted to this segment would not hold them.
    """
    chans = [c for c in dict.fromkeys([*spec.responses, *spec.inputs, *spec.regressors, *spec.extra]) if view.has(c)]
    snr: dict[str, float] = {}
    trims: dict[str, float] = {}
    for c in chans:
        x = view.x(c)
        tr = _outside_trim(view, c, i0, i1, s.trim_s) if c in CONTROLS else _trim(view, c, i0, i1, s.trim_s)
        trims[c] = tr
        ms = float(np.mean((x[i0:i1] - tr) ** 2))
        snr[c] = math.sqrt(max(ms / view.noise(c) ** 2 - 1.0, 0.0))
    responses = [c for c in spec.responses if c in snr]
    inputs = [c for c in spec.inputs if c in snr]
    regs = [c for c in spec.regressors if c in snr]
    excited = {c: snr[c] >= s.snr_usable and (controls is None or c not in CONTROLS or c in controls) for c in regs}
    used = [c for c in regs if excited[c]]
    if len(used) >= 2:
        X = np.column_stack([view.x(c)[i0:i1] for c in used])
        R = correlation(np.cov(X, rowvar=False, bias=True))
        max_corr, corr_sum = (float(v) for v in correlation_summary(R))
        cond = float(condition_number(R))
        ev = np.linalg.eigvalsh(R)
        # HDSIdent's effective rank: directions the data resolve to within the usable conditioning
        eff_rank = int(np.sum(ev > ev[-1] / s.cond_usable))
        pair = np.unravel_index(np.argmax(np.abs(R - np.eye(len(used)))), R.shape)
        worst = f"{used[pair[0]]}/{used[pair[1]]}"
    else:
        max_corr, corr_sum, cond, worst = 0.0, 0.0, (1.0 if used else math.inf), ""
        eff_rank = len(used)
    ys = [c for c in responses]
    if ys and i1 - i0 >= 8:
        Y = np.column_stack([view.x(c)[i0:i1] for c in ys])
        freqs, exc = excess_spectrum(Y, np.array([0]), i1 - i0, view.fs, np.array([view.noise(c) for c in ys]))
        dom, frac, tot = (float(v[0]) for v in band_content(freqs, exc, s.band_hz))
    else:
        dom = frac = tot = 0.0
    return {
        "snr": snr, "trim": trims, "responses": responses, "inputs": inputs, "regressors_excited": used,
        "excited": excited, "max_corr": max_corr, "corr_sum": corr_sum, "most_correlated": worst,
        "effective_rank": eff_rank, "n_regressors": len(regs),
        "condition_number": cond, "dominant_freq_hz": dom, "band_fraction": frac, "band_power": tot,
    }


def rate_segment(view: FlightView, aircraft: Any, spec: AxisSpec, i0: int, i1: int, s: ManeuverSettings,
                 kind: str | None = None, controls: Sequence[str] | None = None) -> Segment:
    """Rate the samples ``i0:i1`` of a flight as a maneuver on one axis.

    Rating: *good* when response SNR ≥ ``snr_good``, the largest regressor |r|
    < ``corr_threshold``, condition number ≤ ``cond_good`` and the band
    fraction ≥ ``power_threshold``; *usable* when SNR ≥ ``snr_usable``, |r| <
    ``corr_threshold``, condition number ≤ ``cond_usable`` and the band test
    passes; *poor* otherwise.  The evidence lists each criterion.
    ``controls`` are the deliberately moved controls (:func:`deliberate_inputs`);
    by default those of the axis whose SNR reaches ``snr_usable``.
    """
    f = _segment_features(view, spec, i0, i1, s, controls)
    snr = f["snr"]
    resp_snr = max((snr[c] for c in f["responses"]), default=0.0)
    moved = tuple(c for c in f["inputs"] if snr[c] >= s.snr_usable and (controls is None or c in controls))
    if kind is None:
        if moved:
            main = max(moved, key=lambda c: snr[c])
            kind, kev = classify_input(view.x(main)[i0:i1], view.fs, f["trim"][main])
            kev = {"control": main, **kev}
        else:
            kind, kev = "other", {"control": ""}
    else:
        kev = {}
    crit = {
        "snr_usable": resp_snr >= s.snr_usable,
        "snr_good": resp_snr >= s.snr_good,
        "controls_moved": bool(moved),
        "corr_below_threshold": f["max_corr"] < s.corr_threshold,
        "cond_usable": f["condition_number"] <= s.cond_usable,
        "cond_good": f["condition_number"] <= s.cond_good,
        "band_power": f["band_fraction"] >= s.power_threshold,
    }
    usable = crit["snr_usable"] and crit["controls_moved"] and crit["corr_below_threshold"] and crit["cond_usable"] \
        and crit["band_power"]
    good = usable and crit["snr_good"] and crit["cond_good"]
    rating = "good" if good else "usable" if usable else "poor"
    se, se_info = predicted_stderr(view, aircraft, spec.name, i0, i1, {c: c in moved for c in spec.inputs})
    evidence = {
        "criteria": crit,
        "response_snr": resp_snr,
        "snr": {k: round(v, 4) for k, v in snr.items()},
        "corr_sum": f["corr_sum"],
        "most_correlated": f["most_correlated"],
        "regressors_excited": f["regressors_excited"],
        "effective_rank": f["effective_rank"],
        "n_regressors": f["n_regressors"],
        "band_fraction": f["band_fraction"],
        "band_hz": list(s.band_hz),
        "noise": {c: view.noise(c) for c in snr},
        "input": kev,
        "stderr_basis": se_info,
        "n_samples": int(i1 - i0),
    }
    return Segment(
        t_start=float(view.t[i0]), t_end=float(view.t[min(i1, view.t.size) - 1]), axis=spec.name, kind=kind,
        controls=moved, rating=rating, snr=float(resp_snr), max_corr=f["max_corr"],
        dominant_freq_hz=f["dominant_freq_hz"], condition_number=f["condition_number"], evidence=evidence,
        predicted_stderr=se,
    )


# ---------------------------------------------------------------------------
# detection
# ---------------------------------------------------------------------------
def scan_axis(view: FlightView, spec: AxisSpec, s: ManeuverSettings) -> "WindowFeatures | None":
    """Window features of one axis over the whole flight.

    Returns
    -------
    WindowFeatures or None
        ``None`` when the axis has no control or no response logged, or the
        flight is shorter than two steps.
    """
    responses = [c for c in spec.responses if view.has(c)]
    inputs = [c for c in spec.inputs if view.has(c)]
    regs = [c for c in spec.regressors if view.has(c)]
    if not responses or not inputs:
        return None
    names = list(dict.fromkeys([*responses, *inputs, *regs]))
    if view.t.size < 2 * max(1, int(round(s.step_s * view.fs))):
        return None
    return window_features(
        {c: view.x(c) for c in names}, view.fs, responses, inputs, regs, s.window_s, s.step_s, s.band_hz,
        t0=float(view.t[0]), snr_excited=s.snr_usable, noise={c: view.noise(c) for c in names}, trim_s=s.trim_s,
    )


def passing_windows(feats: "WindowFeatures", s: ManeuverSettings) -> np.ndarray:
    """Boolean per window: the four tests of the module docstring (SNR of input and response, band power, correlation rate)."""
    return ((feats.input_snr >= s.snr_usable) & (feats.response_snr >= s.snr_usable)
            & (feats.band_fraction >= s.power_threshold) & (feats.corr_rate <= s.corr_rate_max))


def running_trim(x: np.ndarray, fs: float, trim_s: float, block_s: float = 0.5) -> np.ndarray:
    """Trim of a signal at every sample: running median over ``trim_s`` of block means.

    A median much longer than a maneuver ignores the maneuver (even a long
    pulse, as long as it fills less than half the span).  The median is
    evaluated every eighth of its span and held in between: the trim moves
    slowly by construction, and an hour-long flight stays cheap.

    Parameters
    ----------
    x : numpy.ndarray
        Uniformly sampled signal.
    fs : float
        Sample rate, Hz.
    trim_s : float
        Median span, s.
    block_s : float
        Block length of the means, s.

    Returns
    -------
    numpy.ndarray, same shape as ``x``
    """
    from numpy.lib.stride_tricks import sliding_window_view

    n = x.size
    bn = max(1, int(round(block_s * fs)))
    nb = n // bn
    if nb < 1:
        return np.full(n, float(np.median(x)) if n else 0.0)
    means = x[: nb * bn].reshape(nb, bn).mean(axis=1)
    k = min(max(3, int(round(trim_s / (bn / fs)))), nb)
    hold = max(1, k // 8)
    at = np.arange(0, nb, hold)
    first = np.clip(at - k // 2, 0, nb - k)
    med = np.median(sliding_window_view(means, k)[first], axis=1)
    blk = np.minimum(np.arange(n) // bn, nb - 1)
    return med[np.minimum(blk // hold, at.size - 1)]


def _excursions(view: FlightView, names: Sequence[str], i0: int, i1: int, s: ManeuverSettings) -> dict[str, np.ndarray]:
    """|control − trim| over ``i0:i1``, the smaller of two trims' excursions.

    The running median (:func:`running_trim`, ``trim_s``) keeps a long pulse
    from passing for a trim change.  The other trim comes from the span's
    edges (in trim: a window passes as soon as any of the input is in it):
    the first half second's median before, the last half second's after, with
    the change at the least-absolute-deviation change point; it follows a
    retrim or a surface stuck in mid-flight, which the running median of a
    short flight cannot.  A sample is away from trim only when it is away from both.
    """
    out = {}
    edge = max(2, int(round(0.5 * view.fs)))
    for c in names:
        x = view.x(c)
        if i1 - i0 < 2 * edge:
            continue
        seg = x[i0:i1]
        e_run = np.abs(seg - view.trim(c, s.trim_s)[i0:i1])
        out[c] = np.minimum(e_run, np.abs(seg - edge_trim(seg, edge)))
    return out


def edge_trim(seg: np.ndarray, edge: int) -> np.ndarray:
    """Trim over a span from its edges: one level before a change point, another after.

    Parameters
    ----------
    seg : numpy.ndarray
        Control samples over the span.
    edge : int
        Samples at each end taken as in trim.

    Returns
    -------
    numpy.ndarray
        Trim at every sample: the median of the first ``edge`` samples up to
        the change point τ, of the last ``edge`` after it; τ minimises
        Σ|x − before| (t < τ) + Σ|x − after| (t ≥ τ) (a single change point in
        one pass of cumulative sums).
    """
    before = float(np.median(seg[:edge]))
    after = float(np.median(seg[-edge:]))
    if before == after:
        return np.full(seg.size, before)
    cb = np.concatenate([[0.0], np.cumsum(np.abs(seg - before))])
    ca = np.concatenate([[0.0], np.cumsum(np.abs(seg - after))])
    cost = cb + (ca[-1] - ca)                 # change point at τ = 0..n
    tau = int(np.argmin(cost))
    return np.where(np.arange(seg.size) < tau, before, after)


def repeat_period(U: np.ndarray, fs: float, min_period_s: float, min_corr: float = 0.9) -> int | None:
    """Period (samples) of an input made of two or more identical repeats, else None.

    The normalised autocorrelation of the mean-removed, unit-variance signals
    (columns of ``U``, summed: the period at which *all* of them repeat, which
    for orthogonal multisines is the record length T, not the shorter period
    of one axis's harmonics) is searched over lags from ``min_period_s`` to
    half the length; a peak of at least ``min_corr`` at a lag that divides the
    length into a whole number of periods (within 5 %) marks a repeated input,
    such as a multisine flown for several periods.
    """
    U = np.asarray(U, dtype=np.float64)
    if U.ndim == 1:
        U = U[:, None]
    n = U.shape[0]
    lo = int(round(min_period_s * fs))
    if n < 2 * max(lo, 4):
        return None
    D = U - U.mean(axis=0)
    sd = D.std(axis=0)
    D = D[:, sd > 0] / sd[sd > 0]
    if D.shape[1] == 0:
        return None
    F = np.fft.rfft(D, 2 * n, axis=0)
    ac = np.fft.irfft(np.abs(F) ** 2, 2 * n, axis=0)[:n].sum(axis=1)
    e = np.concatenate([[0.0], np.cumsum((D * D).sum(axis=1))])
    lags = np.arange(lo, n // 2 + 1)
    e1 = e[n - lags]                   # energy of the first n − L samples
    e2 = e[n] - e[lags]                # energy of the last n − L samples
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where((e1 > 0) & (e2 > 0), ac[lags] / np.sqrt(e1 * e2), 0.0)
    if r.size == 0:
        return None
    # the longest lag that is (nearly) as good as the best: a period, not a sub-period of one axis
    good = np.flatnonzero(r >= max(min_corr, float(r.max()) - 0.02))
    for j in good[::-1]:
        L = int(lags[j])
        k = n / L
        if round(k) >= 2 and abs(k - round(k)) <= 0.05 * round(k):
            return L
    return None


def deliberate_inputs(view: FlightView, inputs: Sequence[str], i0: int, i1: int,
                      s: ManeuverSettings) -> tuple[list[str], dict[str, float]]:
    """The controls of an axis that were moved on purpose over ``i0:i1``.

    A pilot holding the other axes steady moves those controls too, and their
    noise is so small that the SNR alone calls every correction an input.  A
    control counts only when its peak excursion from trim reaches
    ``min_input_deg`` and ``incidental_ratio`` × the largest peak excursion of
    any control (either axis) over the same span.

    Returns
    -------
    kept : list of str
    peaks : dict of str to float
        Peak excursion of every control logged, rad.
    """
    every = [c for c in CONTROLS if view.has(c)]
    exc = _excursions(view, every, i0, i1, s)
    peaks = {c: float(d.max()) for c, d in exc.items()}
    ref = max(peaks.values(), default=0.0)
    floor = max(math.radians(s.min_input_deg), s.incidental_ratio * ref)
    kept = [c for c in inputs if peaks.get(c, 0.0) >= floor and peaks[c] > s.snr_usable * view.noise(c)]
    return kept, peaks


def _activity_clusters(view: FlightView, inputs: Sequence[str], i0: int, i1: int, s: ManeuverSettings) -> list[tuple[int, int]]:
    """Index ranges inside ``i0:i1`` where a control departs from its trim.

    A sample is active when a control differs from its trim (a running median
    over ``trim_s``, :func:`running_trim`) by more than
    ``max(snr_usable σ, activity_level × peak)``.  Active samples closer than
    ``merge_gap_s`` are one cluster.
    """
    act = np.zeros(i1 - i0, dtype=bool)
    exc = _excursions(view, inputs, i0, i1, s)
    for c, d in exc.items():
        thr = max(s.snr_usable * view.noise(c), s.activity_level * float(d.max()))
        if d.max() <= s.snr_usable * view.noise(c):
            continue
        act |= d > thr
    gap = int(round(s.merge_gap_s * view.fs))
    out: list[list[int]] = []
    for a, b in _runs(act):
        if out and a - out[-1][1] <= gap:
            out[-1][1] = b
        else:
            out.append([a, b])
    # a cluster much smaller than the span's main input is a correction before
    # or after it (same rule as between controls: deliberate_inputs)
    if out and exc:
        peak = [max(float(d[a:b].max()) for d in exc.values()) for a, b in out]
        floor = max(math.radians(s.min_input_deg), s.incidental_ratio * max(peak))
        out = [ab for ab, pk in zip(out, peak) if pk >= floor]
    return [(i0 + a, i0 + b) for a, b in out]


def _split_repeats(view: FlightView, inputs: Sequence[str], a: int, b: int, s: ManeuverSettings) -> list[tuple[int, int]]:
    """One range per period when the input is a multisine (or sweep) flown several times over."""
    if (b - a) < 2 * int(round(s.window_s * view.fs)):
        return [(a, b)]  # too short to hold two periods
    movers, peaks = deliberate_inputs(view, CONTROLS, a, b, s)
    own = [c for c in inputs if c in peaks]
    if not own:
        return [(a, b)]
    main = max(own, key=lambda c: peaks[c])
    u = view.x(main)[a:b]
    # every control moved on purpose here, of either axis: orthogonal multisines repeat together
    movers = movers or [main]
    L = repeat_period(np.column_stack([view.x(c)[a:b] for c in movers]), view.fs, s.window_s)
    if L is None:
        return [(a, b)]
    # only a period that is a whole input by itself is a maneuver (not one cycle of a sinusoid)
    kind, _ = classify_input(u[:L], view.fs, float(np.median(u)))
    if kind not in ("multisine", "sweep"):
        return [(a, b)]
    k = int(round((b - a) / L))
    edges = [a + round(j * (b - a) / k) for j in range(k + 1)]
    return list(zip(edges[:-1], edges[1:]))


def detect_maneuvers(flight: FlightData, aircraft: Any = None, settings: ManeuverSettings | None = None) -> list[Segment]:
    """Find and rate the maneuvers of a whole flight.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (after :func:`fdtool.apply_mapping` and
        :meth:`FlightData.resample`); uses ``alpha q az de`` (longitudinal) and
        ``beta p r ay da dr`` (lateral) where present, plus ``V qbar rho h``
        and ``qdot pdot rdot`` for the standard errors.
    aircraft : AircraftConfig, optional
        Geometry, mass and inertia for the predicted standard errors.
    settings : ManeuverSettings, optional
        Tuning parameters; when ``settings.segments`` is non-empty those ranges
        are returned (rated) instead of detected ones.

    Returns
    -------
    list of Segment
        In time order (longitudinal before lateral at equal start).
    """
    s = _check(flight, settings)
    if s.segments:
        return manual_segments(s.segments, flight, aircraft, s)
    view = FlightView(flight, s.band_hz)
    segs: list[Segment] = []
    for spec in AXIS_SPECS:
        feats = scan_axis(view, spec, s)
        if feats is None:
            continue
        view.adopt_trims(feats, s.trim_s)
        ok = passing_windows(feats, s)
        # a maneuver is a run of windows in which a control moved that holds at
        # least one passing window; taking the whole run (not only the passing
        # windows) keeps the parts of an input whose response is weak and puts
        # the run's edges in trim, where the activity search takes its trim from
        moved = feats.input_snr >= s.snr_usable
        step_n = max(1, int(round(feats.step_s * view.fs)))
        win_n = int(round(feats.window_s * view.fs))
        gap_n = int(round(s.merge_gap_s * view.fs))
        spans: list[list[int]] = []
        for a, b in _runs(moved):
            if not ok[a:b].any():
                continue
            lo, hi = a * step_n, min((b - 1) * step_n + win_n, view.t.size)
            if spans and lo - spans[-1][1] <= gap_n:
                spans[-1][1] = max(spans[-1][1], hi)
            else:
                spans.append([lo, hi])
        inputs = [c for c in spec.inputs if view.has(c)]
        pre = int(round(s.pad_s * view.fs))
        for lo, hi in spans:
            kept, _ = deliberate_inputs(view, inputs, lo, hi, s)
            if not kept:
                continue
            margin = max(2, int(round(1.0 * view.fs)))
            pieces = []
            for a, b in _activity_clusters(view, kept, lo, hi, s):
                # which controls were flown is decided per maneuver, not per span: a
                # span may hold an aileron input and, later, a rudder one
                here, _ = deliberate_inputs(view, kept, max(lo, a - margin), min(hi, b + margin), s)
                if not here:
                    continue
                sub = [(a, b)] if here == kept else \
                    _activity_clusters(view, here, max(lo, a - margin), min(hi, b + margin), s)
                for a1, b1 in sub:
                    pieces.extend((x, y, tuple(here)) for x, y in _split_repeats(view, here, a1, b1, s))
            for a, b, here in pieces:
                a2, b2 = max(0, a - pre), min(view.t.size, b + pre)
                if (b2 - a2) / view.fs < s.min_duration_s - 0.5 / view.fs:  # half a sample of slack
                    continue
                seg = rate_segment(view, aircraft, spec, a2, b2, s, controls=here)
                if seg.controls:  # no control reached the SNR threshold over the segment itself
                    segs.append(seg)
    segs.sort(key=lambda g: (g.t_start, g.axis != "longitudinal"))
    return segs


def parse_ranges(ranges: Iterable[Any]) -> list[tuple[float, float]]:
    """Check manual ranges: pairs (start, end) of finite seconds with start < end."""
    out = []
    for r in ranges:
        try:
            a, b = (float(v) for v in r)
        except (TypeError, ValueError):
            raise ConfigError(f"segment {r!r} must be a pair (start, end) of seconds") from None
        if not (math.isfinite(a) and math.isfinite(b)) or not b > a:
            raise ConfigError(f"segment {a:g}:{b:g}: end must be after start (seconds from the flight start)")
        out.append((a, b))
    return out


def manual_segments(ranges: Iterable[Any], flight: FlightData, aircraft: Any = None,
                    settings: ManeuverSettings | None = None) -> list[Segment]:
    """Segments for user-given time ranges, rated like detected ones.

    Parameters
    ----------
    ranges : iterable of (float, float)
        ``(start, end)`` in s on the flight's time base (s from the flight start).
    flight : FlightData
        Uniform canonical flight.
    aircraft : AircraftConfig, optional
        For the predicted standard errors.
    settings : ManeuverSettings, optional
        Thresholds of the rating.

    Returns
    -------
    list of Segment
        ``kind="manual"``, one per range, on the axis of the control with the
        largest excursion from trim (longitudinal when no control is logged);
        ``controls`` as in detection (:func:`deliberate_inputs`).
        A range reaching past the flight is clipped with a warning; one wholly
        outside it is a :class:`ConfigError`.
    """
    s = _check(flight, settings if settings is not None else ManeuverSettings())
    view = FlightView(flight, s.band_hz)
    t = view.t
    out = []
    for a, b in parse_ranges(ranges):
        if b <= t[0] or a >= t[-1]:
            raise ConfigError(f"segment {a:g}:{b:g} s lies outside the flight ({t[0]:g} to {t[-1]:g} s)")
        if a < t[0] or b > t[-1]:
            warnings.warn(f"segment {a:g}:{b:g} s clipped to the flight ({t[0]:g} to {t[-1]:g} s)",
                          DataQualityWarning, stacklevel=2)
        i0 = int(np.searchsorted(t, a, side="left"))
        i1 = int(np.searchsorted(t, b, side="right"))
        if i1 - i0 < 4:
            raise ConfigError(f"segment {a:g}:{b:g} s holds fewer than 4 samples")
        # the axis whose control made the largest excursion (rad): the SNR would
        # favour whichever control happens to have the least noise
        best, kept = LONGITUDINAL, None
        _, peaks = deliberate_inputs(view, CONTROLS, i0, i1, s)
        if peaks:
            top = max(peaks, key=lambda c: peaks[c])
            best = next(sp for sp in AXIS_SPECS if top in sp.inputs)
            kept = deliberate_inputs(view, best.inputs, i0, i1, s)[0]
        out.append(rate_segment(view, aircraft, best, i0, i1, s, kind="manual", controls=kept))
    return out
