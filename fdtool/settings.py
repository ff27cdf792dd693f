"""Analysis settings: one frozen dataclass per stage, read from TOML, overridable.

A settings file has one table per stage::

    [resample]
    rate_hz = 50.0
    [maneuvers]
    window_s = 4.0
    [estimation]
    methods = ["ee", "fd"]

Keys are checked: a misspelt key is a :class:`ConfigError` naming it.  Values
with human units carry a suffix (``window_s``, ``freq_max_hz``).  Settings are
immutable and passed down explicitly; :meth:`Settings.hash` identifies them in
every output.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ._toml import load_toml
from .errors import ConfigError
from .vocabulary import COLLINEAR_R


@dataclass(frozen=True)
class ReadSettings:
    """Reading the log (options of the matrix readers, :mod:`fdtool.io.matlab` and ASCII).

    Attributes
    ----------
    dt : float
        Sample interval, s, that times a matrix's rows, instead of its time column; 0 (the
        default) keeps the logged times.  A legacy analysis that integrated at a fixed
        ``dt`` although its logged intervals jitter (SIDPAC's F-18 HARV lateral example) is
        reproduced only on its own time base.
    """

    dt: float = 0.0

    def options(self) -> dict[str, Any]:
        """Keyword options for :func:`fdtool.read` (none when every value is the default)."""
        return {"dt": self.dt} if self.dt > 0 else {}


@dataclass(frozen=True)
class ResampleSettings:
    """Putting canonical channels on one time base.

    Attributes
    ----------
    rate_hz : float
        Analysis sample rate, Hz; 0 takes the rate of the fastest required channel
        (capped at ``max_rate_hz``).
    max_rate_hz : float
        Upper limit of the automatic rate, Hz.
    method : str
        Interpolation: ``linear`` (default), ``previous``, ``nearest``, ``cubic``.
    band_hz : float
        Highest frequency of interest, Hz; channels slower than 5× this are warned about.
    """

    rate_hz: float = 0.0
    max_rate_hz: float = 100.0
    method: str = "linear"
    band_hz: float = 3.0


@dataclass(frozen=True)
class CompatSettings:
    """Data compatibility (kinematic reconstruction).

    Attributes
    ----------
    enabled : bool
        Run the stage.
    estimate : tuple of str
        Instrument errors to estimate (``ax_bias``, ``q_bias``, ``alpha_scale``, ``alpha_bias``,
        ``V_bias``, ``q_scale``, ``alpha_delay``, ``wind_n``...; all names:
        ``fdtool.kinematics.known_parameters()``); empty means the default set for the
        channels present (IMU biases, V bias, α/β bias and, when excited, scale factors of
        α, β, φ, θ).
    apply : bool
        Hand the corrected flight to later stages.
    apply_significant_only : bool
        Correct only the instrument errors found significant at ``confidence`` (the others
        are reported, not applied).  A correction the data do not establish moves the later
        estimates by its own estimation error, which their σ does not include: on the F-4
        sample design an airspeed bias of 14 ± 8 m/s (confounded with each maneuver's
        initial velocity) rescaled p̂, q̂, r̂ by 5 % and put Cl_p 2.5 σ off
        (``benchmarks/README.md``, coverage).
    max_iter : int
        Iteration limit of the Gauss–Newton / Levenberg–Marquardt search.
    tol : float
        Change of log det R (the relative change of the maximum-likelihood cost) below
        which the search ends, together with steps below 0.25 σ and changes of R below 5 %
        (Klein & Morelli 2006 §6.2); steps below 0.01 σ always end it.
    wind : bool
        Estimate a constant wind.
    delays : bool
        Estimate time delays of the air-data channels.
    confidence : float
        Confidence level of the intervals and of the significance test.
    cov_type : str
        Standard error used for intervals: ``colored`` (coloured-residual corrected,
        default) or ``conventional`` (Cramér–Rao bound).
    max_segments : int
        The pipeline fits the kinematics on at most this many maneuvers (the best
        rated, in time order; 0 = all).  Instrument errors are constant over a flight,
        every maneuver adds its own initial states to the fit, and the cost grows
        faster than the data: on a one-hour flight with a maneuver a minute, all 60
        took 540 s.
    preset : str
        Kinematic-model preset (``fdtool.kinematics.presets``): ``""`` (none), ``"full"``
        (six integrated states, every output, free initial states: the default model),
        ``"sidpac_lon"``, ``"sidpac_lat"`` (SIDPAC's ``compat_lon_demo`` /
        ``compat_lat_demo`` set-ups).  The model keys below left empty (``""``, ``()``,
        0) take the preset's value, else the default named with each; ``estimate`` too.
    outputs : tuple of str
        Outputs fitted (``V alpha beta phi theta psi h vn ve vd``); default: every one the
        flight has.
    measured_states : tuple of str
        States taken from the measurements instead of integrated (``u v w`` from
        ``V alpha beta``, ``phi theta psi`` from the attitude channels); needs the
        ``ab3`` integrator.  Default: none.
    initial_states : str
        ``free`` (estimated per segment; default) or ``fixed`` (held at the value from
        the data).
    initial_values : str
        How the initial states are taken from the data: ``mean`` (mean of the first
        0.1 s; default), ``first`` (first sample) or ``smoothed`` (SIDPAC's end-point
        smoothing: low-pass at ``smooth_hz``, extrapolated to the first sample).
    smooth_hz : float
        Cut-off of the ``smoothed`` initial values, Hz (default 2).
    scale_convention : str
        What an output scale factor k multiplies: ``absolute`` (y = k·x + b; default),
        ``first_sample`` (y = k·(x − x₀) + x₀ + b, x₀ the model output at the segment's
        first sample: SIDPAC's) or ``trim`` (y = k·(x − x̄) + x̄ + b, x̄ the measured
        mean over the segment).  k is reported with nominal 1 in every convention.
    instrument_errors : str
        ``shared`` (one value per flight, the default) or ``per_segment`` (each segment
        its own, named ``q_bias[0]``, ``q_bias[1]``...).
    integrator : str
        ``auto`` (default: ``quaternion`` unless states are measured, then ``ab3``),
        ``quaternion`` (attitude quaternion and NED velocity, trapezoidal) or ``ab3``
        (Euler-angle body-axis equations, third-order Adams–Bashforth started by two
        second-order Runge–Kutta steps: SIDPAC's).
    step_tol : float
        The search ends when every step is below this many standard errors (default 0.01).
    wind_model : str
        Wind of the no-vane air-data reconstruction: ``constant`` or
        ``piecewise_linear`` (slowly varying, knots every ``wind_knot_s``, merged
        where the heading changes too little to tell the wind apart).
    wind_knot_s : float
        Knot spacing of the ``piecewise_linear`` wind, s (default 60: a knot needs a turn or
        two of data to tell its wind from the turbulence).
    recipe_names : tuple of (str, str)
        A name for each parameter beside fdtool's, written to the ``recipe_name``
        column (for reproductions of published analyses); in TOML an inline table
        ``recipe_names = { ax_bias = "ax bias" }`` or a list of pairs.
    """

    enabled: bool = True
    estimate: tuple[str, ...] = ()
    apply: bool = True
    apply_significant_only: bool = True
    max_iter: int = 50
    tol: float = 1e-3
    wind: bool = False
    delays: bool = False
    confidence: float = 0.95
    cov_type: str = "colored"
    max_segments: int = 12
    preset: str = ""
    outputs: tuple[str, ...] = ()
    measured_states: tuple[str, ...] = ()
    initial_states: str = ""
    initial_values: str = ""
    smooth_hz: float = 0.0
    scale_convention: str = ""
    instrument_errors: str = "shared"
    integrator: str = ""
    step_tol: float = 0.0
    wind_model: str = "constant"
    wind_knot_s: float = 60.0
    recipe_names: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class ManeuverSettings:
    """Maneuver detection and rating (seed 002 §2.1.3 tuning parameters).

    Attributes
    ----------
    window_s, step_s : float
        Sliding-window length and step, s (seed 002's batch "Length of Window";
        the window is rounded to a whole number of steps).  Longer windows
        resolve lower frequencies (resolution 1/window_s) but blur boundaries.
        Defaults 4.0 and 0.5.
    snr_usable, snr_good : float
        Signal-to-noise thresholds (RMS excursion from trim over the noise σ)
        for "usable" and "good"; seed 002 and Klein & Morelli: 3 and 10.  A window
        is a candidate only when an input and a response reach ``snr_usable``.
    corr_threshold : float
        Regressor |r| at or above which a pair is collinear and the segment is
        rated poor (seed 002: 0.9).
    power_threshold : float
        Fraction of the response's power above the noise that must lie in
        ``band_hz`` for the window to count as exciting the modes (seed 002's
        power-spectrum threshold, eqs. 2.25–2.26; higher demands inputs closer
        to the modes).  Default 0.5.
    band_hz : tuple of float
        Band around the aircraft's modes, Hz.  Default (0.1, 3.0).
    min_duration_s : float
        Shortest maneuver (control activity plus ``pad_s``) kept, s.  Default 0.5:
        a small aircraft's doublet lasts one second.
    merge_gap_s : float
        Passing windows, and control activity, closer than this are merged, s.
        Default 1.0.
    segments : tuple of (float, float)
        Manual segments (s from the flight start); when given they replace detection.
        Each is used by every model unless ``segment_axes`` assigns it to an axis.
    segment_axes : tuple of str
        One per manual segment (or empty): ``""`` (every model), ``longitudinal`` or
        ``lateral`` (the models of that axis only); ``--segment START:END:lon|lat``.
    corr_rate_max : float
        Largest mean change of the regressor correlations between windows, per s,
        for a window to pass (seed 002's correlation rate: in trim the
        correlations of sensor noise jump about; in a maneuver they are steady).
        Default 1.0.
    cond_good, cond_usable : float
        Largest condition number (λmax/λmin of the regressor correlation matrix)
        of a good / usable segment; 100 and 1000 are condition indices of 10 and
        about 30, Belsley's "moderate" and "strong" collinearity.
    activity_level : float
        A control is active where it departs from trim by more than this
        fraction of its peak excursion in the run (and by ``snr_usable`` σ);
        sets the segment boundaries.  Default 0.15 (a pilot's retrim of a
        tenth of the input's size between two inputs is not activity).
    pad_s : float
        Time added before and after the control activity of a segment, s.
        Default 0.0 (the segment is the input).
    trim_s : float
        Span of the running median taken as the trim of each channel, s; more
        than twice the longest maneuver so that maneuvers do not move it (a
        long elevator pulse lasts 15 s).  Default 60.0.
    min_input_deg : float
        Smallest peak control excursion from trim that counts as an input, deg.
        Default 0.25.
    incidental_ratio : float
        A control whose peak excursion is below this fraction of the largest
        concurrent control excursion (any axis) is a pilot's correction, not an
        input (real flights: 0.03–0.2 for the held axes, 1 for the flown one).
        Default 0.25.
    """

    window_s: float = 4.0
    step_s: float = 0.5
    snr_usable: float = 3.0
    snr_good: float = 10.0
    corr_threshold: float = COLLINEAR_R
    power_threshold: float = 0.5
    band_hz: tuple[float, float] = (0.1, 3.0)
    min_duration_s: float = 0.5
    merge_gap_s: float = 1.0
    segments: tuple[tuple[float, float], ...] = ()
    segment_axes: tuple[str, ...] = ()
    corr_rate_max: float = 1.0
    cond_good: float = 100.0
    cond_usable: float = 1000.0
    activity_level: float = 0.15
    pad_s: float = 0.0
    trim_s: float = 60.0
    min_input_deg: float = 0.25
    incidental_ratio: float = 0.25


@dataclass(frozen=True)
class EstimationSettings:
    """Parameter estimation.

    Attributes
    ----------
    methods : tuple of str
        ``ee`` (time-domain equation error), ``fd`` (frequency-domain regression), and the
        model-based ``oe`` (output error), ``fdoe`` (frequency-domain output error), ``tf``
        (transfer-function fit) of the dynamic ``model``.
    confidence : float
        Confidence level of the intervals.
    cov_type : str
        Standard error the intervals use: ``colored`` (coloured-residual corrected,
        default) or ``conventional``.
    freq_min_hz, freq_max_hz, freq_step_hz : float
        Frequencies of the Fourier transform for the frequency-domain method, Hz.
    models : tuple of str
        Models to fit (names of default or configured models); empty = the defaults
        for the axes that were excited.
    stepwise : bool
        Choose the model structure by stepwise regression.
    smoothing : str
        Smoothing of each segment's measured states before they are used
        (:mod:`fdtool.dsp.smoothing`): ``fourier`` (global Fourier / Wiener smoothing,
        noise from the data, glitches at segment ends taken out; default), ``sidpac``
        (SIDPAC's optimal Fourier smoothing), ``spencer`` (Spencer's 15-point filter with
        the ATTAS end rules), ``savgol`` (Savitzky–Golay) or ``none``.  It smooths the
        regressors (with ``smooth_regressors``) and the signals that are differentiated.
    differentiation : str
        Differentiator of the smoothed states, for ṗ, q̇, ṙ (when not logged) and α̇, β̇,
        V̇, u̇ (:mod:`fdtool.dsp.differentiate`): ``fourier`` (analytic derivative of the
        Fourier-smoothed signal; default), ``savgol`` (local polynomial), ``central3``,
        ``central5`` or ``central17`` (central-difference stencils with the ATTAS end
        rules).  ``smoothing = "spencer"`` with ``differentiation = "central17"`` is the
        ATTAS recipe.  Each segment is smoothed and differentiated on its own.
    savgol_window_s : float
        Savitzky–Golay window, s, of the ``savgol`` smoother and differentiator; 0 (default)
        chooses it from the Fourier cut-off of the data.
    savgol_polyorder : int
        Savitzky–Golay polynomial order (default 3).
    smooth_regressors : bool
        Smooth the measured states that enter as regressors (α, β, V, p, q, r) over
        each segment before the fit (SIDPAC practice): least squares takes regressors
        as exact, and their measurement noise would bias the estimates.
    model : str
        Dynamic model of the model-based methods: a ``[dynamics.<name>]`` table of the
        aircraft config (``"hfb320_oem"``) or a model file (``"models.toml"``,
        ``"models.toml:name"``); see :mod:`fdtool.dynamics.config`.
    free_response_s : float
        Estimation window, s: each *detected* maneuver is fitted up to this long past
        the end of its input, so that the free response (the decaying motion with the
        controls back at trim) is used too; the window stops 0.5 s before the next
        maneuver and at the flight's end (:func:`fdtool.maneuvers.windows.estimation_windows`).
        Manual segments (``--segment``, ``[maneuvers] segments``) are fitted as given.
        0 fits the maneuvers as detected.  Default 3.0: over 10 simulated F-4 flights
        (f4_doublets inputs, 5 % noise) and 6 B-747 flights (b747_lateral inputs, 3 %),
        3 s gives most of the gain in standard error (F-4 CY_r 0.38 -> 0.14, CY_beta
        0.013 -> 0.005; B-747 CY_beta 0.027 -> 0.015) and the best-calibrated lateral
        intervals (rms of (estimate - truth)/σ 1.40 -> 1.12 and 1.27 -> 1.10); 6 and 9 s
        shrink σ little more and calibrate worse on the B-747 (rms 1.44).
    bias : str
        Intercepts of the models that have one, when several segments are fitted together:
        ``per_segment`` (one bias per segment, ``Cm_0_s1``...; default), ``shared`` (one
        ``Cm_0`` for all segments, as FVSysID's ``attas_regLS``) or ``none`` (no intercept).
        A model's own ``bias`` key in ``[models.<name>]`` overrides it.  The frequency
        domain never estimates an intercept (the zero frequency is not used).
    rate_regressors : str
        Rates of the regressors p̂, q̂, r̂: ``regressor`` (the regressor copies, smoothed with
        ``smooth_regressors``; default), ``measured`` (bias-corrected, unsmoothed) or
        ``uncorrected`` (as logged, before ``sensors.rate_gyro.bias`` comes off).
    """

    methods: tuple[str, ...] = ("ee", "fd")
    confidence: float = 0.95
    cov_type: str = "colored"
    freq_min_hz: float = 0.1
    freq_max_hz: float = 2.0
    freq_step_hz: float = 0.02
    models: tuple[str, ...] = ()
    stepwise: bool = False
    smoothing: str = "fourier"
    differentiation: str = "fourier"
    savgol_window_s: float = 0.0
    savgol_polyorder: int = 3
    smooth_regressors: bool = True
    free_response_s: float = 3.0
    model: str = ""
    bias: str = "per_segment"
    rate_regressors: str = "regressor"


@dataclass(frozen=True)
class ReportSettings:
    """Outputs.

    Attributes
    ----------
    figures : bool
        Draw the figures (PNG files under ``figures/`` and embedded in the HTML).
    html : bool
        Write ``report.html``.
    dpi : int
        Figure resolution.
    """

    figures: bool = True
    html: bool = True
    dpi: int = 100


@dataclass(frozen=True)
class Settings:
    """All analysis settings."""

    read: ReadSettings = field(default_factory=ReadSettings)
    resample: ResampleSettings = field(default_factory=ResampleSettings)
    compat: CompatSettings = field(default_factory=CompatSettings)
    maneuvers: ManeuverSettings = field(default_factory=ManeuverSettings)
    estimation: EstimationSettings = field(default_factory=EstimationSettings)
    report: ReportSettings = field(default_factory=ReportSettings)

    @classmethod
    def from_toml(cls, path: str | Path | None = None, overrides: Mapping[str, Any] | None = None) -> "Settings":
        """Read a settings file (or the defaults when ``path`` is None) and apply overrides.

        Parameters
        ----------
        path : str or Path, optional
            TOML file with one table per stage.
        overrides : mapping, optional
            Dotted keys (``"estimation.methods"``) or nested tables, applied last.
        """
        d = load_toml(path, "settings") if path else {}
        return cls.from_dict(d, where=str(path) if path else "settings", overrides=overrides)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "settings",
                  overrides: Mapping[str, Any] | None = None) -> "Settings":
        """Build from nested tables; see :meth:`from_toml`."""
        merged: dict[str, dict[str, Any]] = {}
        for k, v in d.items():
            if not isinstance(v, Mapping):
                raise ConfigError(f"{where}: top-level key {k!r} must be a table such as [estimation]")
            merged[k] = dict(v)
        for k, v in (overrides or {}).items():
            if isinstance(v, Mapping):
                merged.setdefault(k, {}).update(v)
            else:
                sec, _, key = k.partition(".")
                if not key:
                    raise ConfigError(f"settings override {k!r} must be 'section.key'")
                merged.setdefault(sec, {})[key] = v
        sections = {f.name: f for f in dataclasses.fields(cls)}
        unknown = set(merged) - set(sections)
        if unknown:
            raise ConfigError(f"{where}: unknown section(s) {', '.join(sorted(unknown))} "
                              f"(known: {', '.join(sections)})")
        kw = {}
        for name, f in sections.items():
            sec_type = f.default_factory()  # type: ignore[misc]
            kw[name] = _build(type(sec_type), merged.get(name, {}), f"{where}: [{name}]")
            check_section(name, kw[name], where)
        return cls(**kw)

    def validate(self, where: str = "settings") -> "Settings":
        """Check every value against its allowed range (:data:`LIMITS`); ``self`` when all are.

        Settings read from files and ``--set`` are checked as they load; this is for
        settings built in code (the pipeline checks them before a flight).

        Raises
        ------
        ConfigError
            One line naming the first bad setting, its value and the allowed range.
        """
        for f in dataclasses.fields(self):
            check_section(f.name, getattr(self, f.name), where)
        return self

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable nested form."""
        return json.loads(json.dumps(dataclasses.asdict(self)))

    def hash(self) -> str:
        """sha256 (hex, first 16 characters) of the canonical JSON form."""
        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":")).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    def replace(self, **sections: Any) -> "Settings":
        """A copy with whole sections replaced."""
        return dataclasses.replace(self, **sections)


def _coerce(value: Any, tp: Any, where: str, key: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    try:
        if tp is bool:
            if not isinstance(value, bool):
                raise TypeError
            return value
        if tp is int:
            if isinstance(value, bool) or float(value) != int(value):
                raise TypeError
            return int(value)
        if tp is float:
            if isinstance(value, bool):
                raise TypeError
            return float(value)
        if tp is str:
            if not isinstance(value, str):
                raise TypeError
            return value
        if origin is tuple:
            if isinstance(value, Mapping):  # a TOML table for a tuple of (key, value) pairs
                value = list(value.items())
            if isinstance(value, str) or not hasattr(value, "__iter__"):
                value = [value]
            items = list(value)
            if len(args) == 2 and args[1] is Ellipsis:
                return tuple(_coerce(x, args[0], where, key) for x in items)
            if len(items) != len(args):
                raise TypeError
            return tuple(_coerce(x, a, where, key) for x, a in zip(items, args))
    except (TypeError, ValueError, OverflowError):  # int(inf), int(nan), float(10**400)
        raise ConfigError(f"{where}: {key} = {_show(value)} is not a valid {_tname(tp)}") from None
    return value


def _tname(tp: Any) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _build(cls: type, d: Mapping[str, Any], where: str) -> Any:
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(d) - names
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} (known: {', '.join(sorted(names))})")
    return cls(**{k: _coerce(v, hints[k], where, k) for k, v in d.items()})


# -- limits -----------------------------------------------------------------------------------------------
#
# Every number a setting can make large (a grid, a window count, an image size) is bounded
# here, when settings load, so that no value costs unbounded memory or time later
# (``estimation.freq_step_hz = 1e-7`` asked for 19 million frequencies and ran past 300 s
# at 3.6 GB; ``compat.max_segments = inf`` failed deep inside the compatibility stage).


@dataclass(frozen=True)
class Range:
    """Allowed numbers: ``low <= x <= high`` (``low < x`` when ``open_low``), always finite.

    Attributes
    ----------
    low, high : float
    open_low : bool
    unit : str
        For messages ("s", "Hz").
    """

    low: float
    high: float
    open_low: bool = False
    unit: str = ""

    def check(self, value: Any) -> str:
        """"" when ``value`` is allowed, else what is wrong ("must be in (0, 100] Hz")."""
        try:
            x = float(value)
        except (TypeError, ValueError, OverflowError):
            return "must be a number"
        ok = math.isfinite(x) and (x > self.low if self.open_low else x >= self.low) and x <= self.high
        if ok:
            return ""
        u = f" {self.unit}" if self.unit else ""
        return f"must be a finite number in {'(' if self.open_low else '['}{self.low:g}, {self.high:g}]{u}"


@dataclass(frozen=True)
class Choice:
    """Allowed strings (``many``: a non-empty tuple of them)."""

    options: tuple[str, ...]
    many: bool = False

    def check(self, value: Any) -> str:
        vals = tuple(value) if self.many else (value,)
        if (self.many and not vals) or any(v not in self.options for v in vals):
            return f"must be {'one or more of' if self.many else 'one of'} {', '.join(map(repr, self.options))}"
        return ""


#: most frequencies of the frequency-domain grid (``freq_min_hz`` to ``freq_max_hz`` by ``freq_step_hz``);
#: the default grid has 96, and 10,000 already resolves 0.2 mHz over 2 Hz
MAX_FREQUENCIES = 10_000
#: most steps in a maneuver-detection window (``window_s / step_s``; default 8): the windows'
#: cross products are materialised per step, so memory grows with this ratio times the flight
MAX_WINDOW_STEPS = 200
#: most steps in the running-median trim span (``trim_s / step_s``; default 120)
MAX_TRIM_STEPS = 1_200
#: most manual segments
MAX_SEGMENTS = 10_000

_CONFIDENCE = Range(0.0, 1.0 - 1e-12, open_low=True)
_COV = Choice(("colored", "conventional"))
_S_LONG = 3600.0  # an hour: longer than any maneuver, window or trim span

#: allowed values per section and key (keys not listed are free: names checked by their stage)
LIMITS: dict[str, dict[str, Range | Choice]] = {
    "read": {"dt": Range(0.0, _S_LONG, unit="s (0 = the logged times)")},
    "resample": {
        "rate_hz": Range(0.0, 10_000.0, unit="Hz (0 = automatic)"),
        "max_rate_hz": Range(0.0, 10_000.0, open_low=True, unit="Hz"),
        "method": Choice(("linear", "previous", "nearest", "cubic")),
        "band_hz": Range(0.0, 1_000.0, open_low=True, unit="Hz"),
    },
    "compat": {
        "max_iter": Range(1, 10_000),
        "tol": Range(0.0, 1.0, open_low=True),
        "confidence": _CONFIDENCE,
        "cov_type": _COV,
        "max_segments": Range(0, 10_000, unit="(0 = all)"),
        # the kinematic-model keys ("" / 0 = the preset's value, else the default)
        "preset": Choice(("", "full", "sidpac_lon", "sidpac_lat")),
        "initial_states": Choice(("", "free", "fixed")),
        "initial_values": Choice(("", "mean", "first", "smoothed")),
        "smooth_hz": Range(0.0, 1_000.0, unit="Hz (0 = the preset's or 2)"),
        "scale_convention": Choice(("", "absolute", "first_sample", "trim")),
        "instrument_errors": Choice(("shared", "per_segment")),
        "integrator": Choice(("", "auto", "quaternion", "ab3")),
        "step_tol": Range(0.0, 100.0, unit="standard errors (0 = the preset's or 0.01)"),
        "wind_model": Choice(("constant", "piecewise_linear")),
        "wind_knot_s": Range(1.0, _S_LONG, unit="s"),
    },
    "maneuvers": {
        "window_s": Range(0.0, _S_LONG, open_low=True, unit="s"),
        "step_s": Range(0.001, _S_LONG, unit="s"),
        "snr_usable": Range(0.0, 1e6, open_low=True),
        "snr_good": Range(0.0, 1e6, open_low=True),
        "corr_threshold": Range(0.0, 1.0, open_low=True),
        "power_threshold": Range(0.0, 1.0),
        "min_duration_s": Range(0.0, _S_LONG, unit="s"),
        "merge_gap_s": Range(0.0, _S_LONG, unit="s"),
        "corr_rate_max": Range(0.0, 1e6, unit="1/s"),
        "cond_good": Range(1.0, 1e300),
        "cond_usable": Range(1.0, 1e300),
        "activity_level": Range(0.0, 1.0),
        "pad_s": Range(0.0, _S_LONG, unit="s"),
        "trim_s": Range(0.0, _S_LONG, open_low=True, unit="s"),
        "min_input_deg": Range(0.0, 90.0, unit="deg"),
        "incidental_ratio": Range(0.0, 1.0),
    },
    "estimation": {
        "methods": Choice(("ee", "fd", "oe", "fdoe", "tf"), many=True),
        "confidence": _CONFIDENCE,
        "cov_type": _COV,
        "freq_min_hz": Range(0.0, 1_000.0, unit="Hz"),
        "freq_max_hz": Range(0.0, 1_000.0, open_low=True, unit="Hz"),
        "freq_step_hz": Range(1e-6, 1_000.0, unit="Hz"),
        # the names of fdtool.dsp.smoothing.SMOOTHING_METHODS and fdtool.dsp.differentiate.DERIVATIVE_METHODS
        # (written out: settings load without the numerical modules; tests/dsp checks they agree)
        "smoothing": Choice(("fourier", "sidpac", "spencer", "savgol", "none")),
        "differentiation": Choice(("fourier", "savgol", "central3", "central5", "central17")),
        "savgol_window_s": Range(0.0, 600.0, unit="s (0 = from the data)"),
        "savgol_polyorder": Range(0, 10),
        "free_response_s": Range(0.0, 600.0, unit="s"),
        "bias": Choice(("per_segment", "shared", "none")),
        "rate_regressors": Choice(("regressor", "measured", "uncorrected")),
    },
    "report": {
        # a 10 x 8 inch figure at 600 dpi is 6000 x 4800 pixels (115 MB of RGBA while drawn)
        "dpi": Range(10, 600),
    },
}


def check_section(name: str, section: Any, where: str) -> None:
    """Check one section against :data:`LIMITS` and its cross-field rules.

    Raises
    ------
    ConfigError
        ``"<where>: <section>.<key> = <value> must be ..."`` (the name as ``--set`` takes it)
        for the first bad value.
    """
    for key, rule in LIMITS.get(name, {}).items():
        value = getattr(section, key)
        problem = rule.check(value)
        if problem:
            raise ConfigError(f"{where}: {name}.{key} = {_show(value)} {problem}")
    for key, problem in _cross_checks(name, section):
        raise ConfigError(f"{where}: {name}.{key} {problem}")


def _show(v: Any, width: int = 60) -> str:
    """``repr`` of a setting's value for a message, cut to ``width`` characters (a 400-digit number)."""
    r = repr(list(v)) if isinstance(v, tuple) else repr(v)
    return r if len(r) <= width else r[: width - 3] + "..."


def _cross_checks(name: str, s: Any) -> list[tuple[str, str]]:
    """(key, problem) of rules between the keys of a section, in order."""
    out: list[tuple[str, str]] = []
    if name == "estimation":
        if not s.freq_max_hz > s.freq_min_hz:
            out.append(("freq_max_hz", f"= {s.freq_max_hz!r} must be above freq_min_hz = {s.freq_min_hz!r}"))
        else:
            n = math.floor((s.freq_max_hz - s.freq_min_hz) / s.freq_step_hz) + 1
            if n > MAX_FREQUENCIES:
                out.append(("freq_step_hz", f"= {s.freq_step_hz!r} gives {n} frequencies from {s.freq_min_hz:g} to "
                                            f"{s.freq_max_hz:g} Hz, more than {MAX_FREQUENCIES}; use a larger step"))
        if s.differentiation == "savgol" and s.savgol_polyorder < 1:
            out.append(("savgol_polyorder", f"= {s.savgol_polyorder!r} must be at least 1 for "
                                            f"differentiation = 'savgol' (a slope needs a line)"))
    elif name == "maneuvers":
        if s.step_s > s.window_s:
            out.append(("step_s", f"= {s.step_s!r} must not exceed window_s = {s.window_s!r}"))
        elif s.window_s / s.step_s > MAX_WINDOW_STEPS:
            out.append(("step_s", f"= {s.step_s!r} makes {s.window_s / s.step_s:.0f} steps per window "
                                  f"(window_s / step_s), more than {MAX_WINDOW_STEPS}; use a larger step"))
        elif s.trim_s / s.step_s > MAX_TRIM_STEPS:
            out.append(("trim_s", f"= {s.trim_s!r} makes {s.trim_s / s.step_s:.0f} steps in the trim span "
                                  f"(trim_s / step_s), more than {MAX_TRIM_STEPS}"))
        if s.snr_usable > s.snr_good:
            out.append(("snr_usable", f"= {s.snr_usable!r} must not exceed snr_good = {s.snr_good!r}"))
        if s.cond_good > s.cond_usable:
            out.append(("cond_good", f"= {s.cond_good!r} must not exceed cond_usable = {s.cond_usable!r}"))
        lo, hi = s.band_hz
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi <= 1_000.0):
            out.append(("band_hz", f"= {_show(s.band_hz)} must be [low, high] Hz with 0 <= low < high <= 1000"))
        if len(s.segments) > MAX_SEGMENTS:
            out.append(("segments", f"holds {len(s.segments)} segments, more than {MAX_SEGMENTS}"))
        for a, b in s.segments:
            if not (math.isfinite(a) and math.isfinite(b) and b > a):
                out.append(("segments", f"entry [{a!r}, {b!r}] must be [start, end] s with finite start < end"))
                break
        if s.segment_axes and len(s.segment_axes) != len(s.segments):
            out.append(("segment_axes", f"has {len(s.segment_axes)} entries for {len(s.segments)} segments "
                                        f"(one per segment, \"\" for every model)"))
        bad = [a for a in s.segment_axes if a not in ("", "longitudinal", "lateral")]
        if bad:
            out.append(("segment_axes", f"entry {bad[0]!r} must be \"\", \"longitudinal\" or \"lateral\""))
    return out
