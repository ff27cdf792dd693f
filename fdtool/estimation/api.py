"""``estimate()``: fit every model on the segments by every chosen method.

For each model (:mod:`fdtool.estimation.models`) the segments of its axis are
turned into coefficients (:mod:`fdtool.estimation.coefficients`), then

* ``ee`` — time-domain equation error (:func:`fdtool.estimation.ols.ols`), all
  segments together with one bias each, coloured-residual corrected and
  conventional standard errors;
* ``fd`` — frequency-domain regression on the same regressors
  (:func:`fdtool.estimation.frequency.fit_frequency_domain`), all segments together,
  angular accelerations by jω rather than by numerical differentiation.

Where both ran, every common parameter is compared: a difference beyond the
combined interval t·sqrt(σ_ee² + σ_fd²) is a warning in both results.
"""

from __future__ import annotations

import dataclasses
import re
import warnings
from typing import Any, Callable, Sequence

import numpy as np

from ..aircraft import AircraftConfig
from ..errors import ConfigError, DataQualityWarning, EstimationError, IdentifiabilityWarning
from ..flight import FlightData
from ..settings import EstimationSettings
from .coefficients import (CoefficientData, check_preprocessing, preprocessing_options, segment_coefficients,
                           segment_range)
from .models import (ModelSpec, available_regressors, output_signal, regressor_signal, resolve_models)
from .ols import ols_segments, segment_slices, stack_segments
from .results import DerivativeTable, EstimationResult
from .stepwise import stepwise

#: |r| between two regressors above which the pair is reported as collinear
COLLINEAR_R = 0.9
#: R² below which a fit is reported as poor
POOR_R2 = 0.5
#: peak-to-peak control deflection (rad) / rate (rad/s) that counts as excitation of an axis
_EXCITE_CONTROL = np.radians(0.5)
_EXCITE_RATE = np.radians(3.0)
_AXIS_CONTROLS = {"longitudinal": ("de", "de_left", "de_right"),
                  "lateral": ("da", "dr", "da_left", "da_right", "dstab")}
_BIAS = re.compile(r"_0(_s\d+)?$")
_AXIS_RATES = {"longitudinal": ("q",), "lateral": ("p", "r")}


def check_settings(settings: EstimationSettings) -> None:
    """Raise :class:`ConfigError` naming the first bad ``[estimation]`` setting."""
    bad = [m for m in settings.methods if m not in ("ee", "fd")]
    if bad or not settings.methods:
        raise ConfigError(f"estimation.methods = {list(settings.methods)!r}: use 'ee' and/or 'fd'")
    if settings.cov_type not in ("colored", "conventional"):
        raise ConfigError(f"estimation.cov_type = {settings.cov_type!r}: use 'colored' or 'conventional'")
    if not 0.0 < settings.confidence < 1.0:
        raise ConfigError(f"estimation.confidence = {settings.confidence!r} must lie between 0 and 1")
    check_preprocessing(settings)
    if not (np.isfinite(settings.free_response_s) and settings.free_response_s >= 0):
        raise ConfigError(f"estimation.free_response_s = {settings.free_response_s!r} must be a number >= 0 (s)")
    if not 0.0 <= settings.freq_min_hz < settings.freq_max_hz or settings.freq_step_hz <= 0:
        raise ConfigError(f"estimation.freq_min_hz/freq_max_hz/freq_step_hz = {settings.freq_min_hz}/"
                          f"{settings.freq_max_hz}/{settings.freq_step_hz}: need 0 <= min < max and step > 0")


def excited_axes(data: CoefficientData) -> tuple[str, ...]:
    """Axes whose controls or rates move in a segment (peak-to-peak ≥ 0.5° or 3°/s)."""
    out = []
    for ax in ("longitudinal", "lateral"):
        ctl = any(k in data and np.ptp(data[k]) >= _EXCITE_CONTROL for k in _AXIS_CONTROLS[ax])
        rate = any(k in data and np.ptp(data[k]) >= _EXCITE_RATE for k in _AXIS_RATES[ax])
        if ctl or rate:
            out.append(ax)
    return tuple(out)


def _segment_axes(seg: Any, data: CoefficientData) -> tuple[str, ...]:
    ax = getattr(seg, "axis", None)
    kind = getattr(seg, "kind", None)
    if ax in ("longitudinal", "lateral") and kind != "manual":
        return (ax,)
    return excited_axes(data)


def _is_detected(seg: Any) -> bool:
    """Whether a segment came from maneuver detection (its estimation window may grow).

    Detected :class:`~fdtool.maneuvers.Segment` objects (or their ``to_dict`` mappings)
    carry a ``kind`` other than ``"manual"``; ranges the user gave are ``kind="manual"``
    Segments (:func:`fdtool.maneuvers.manual_segments`) or plain ``(t_start, t_end)`` pairs.
    """
    kind = seg.get("kind") if isinstance(seg, dict) else getattr(seg, "kind", None)
    return kind is not None and kind != "manual"


def estimation_ranges(flight: FlightData, segments: Sequence[Any],
                      settings: EstimationSettings | None = None) -> list[tuple[float, float]]:
    """The time ranges (s) the estimator fits: each detected maneuver with its free response.

    Detected maneuvers are extended by up to ``settings.free_response_s`` past their end
    (:func:`fdtool.maneuvers.windows.estimation_windows`: never into another maneuver, kept
    0.5 s before its start, never past the flight's end); manual segments and plain
    ``(t_start, t_end)`` pairs are returned as given.
    """
    from ..maneuvers.windows import estimation_windows

    settings = settings or EstimationSettings()
    ranges = [segment_range(s) for s in segments]
    if settings.free_response_s <= 0 or not ranges:
        return ranges
    t_end = float(flight.t_end)
    return estimation_windows(ranges, settings.free_response_s, t_end, extend=[_is_detected(s) for s in segments])


def _bias_names(spec: ModelSpec, k: int) -> list[str]:
    if k == 1:
        return [spec.parameter("0")]
    return [f"{spec.parameter('0')}_s{i + 1}" for i in range(k)]


def fit_equation_error(
    spec: ModelSpec,
    datas: Sequence[CoefficientData],
    settings: EstimationSettings | None = None,
) -> EstimationResult:
    """Equation-error least squares of one model over one or more segments.

    Parameters
    ----------
    spec : ModelSpec
        The model.
    datas : sequence of CoefficientData
        The segments (each gets its own bias when the model has an intercept).
    settings : EstimationSettings, optional
        ``confidence``, ``cov_type`` (the standard error the intervals use) and
        ``stepwise`` (choose the regressors among the model's by stepwise regression).
        With ``cov_type = "colored"`` the corrected standard error is never reported
        below the conventional one, carries the small-sample factor
        sqrt(N_eff/(N_eff − n)) with N_eff = N (σ_conv/σ_col)², and ``table.dof``, the
        degrees of freedom the t intervals use, is the smaller of min(N_eff) − n and
        the fewest Satterthwaite degrees of freedom of the regressors' corrected
        variances (:func:`fdtool.estimation.ols.colored_dof`).

    Returns
    -------
    EstimationResult
        ``method = "ee"``; ``table.stderr`` is the coloured-residual corrected standard
        error unless ``cov_type = "conventional"``; ``fit`` has r2, s, pse,
        condition_number, n, dof (N − n), dof_effective (the table's), se_ratio (mean raw
        corrected / conventional) and max_abs_corr.

    Raises
    ------
    EstimationError
        No segments, output missing, singular regressors.
    """
    settings = settings or EstimationSettings()
    if not datas:
        raise EstimationError(f"model {spec.name!r}: no segments to fit")
    notes: list[str] = []
    regs, n_ = available_regressors(spec, datas)
    notes += n_
    zs = [output_signal(spec, d) for d in datas]
    # A regressor that does not vary within any segment is not identifiable (with a
    # bias per segment it would make the problem singular): leave it out, say so.
    keep = []
    for r in regs:
        cols = [regressor_signal(spec, r, d) for d in datas]
        spread = max(np.ptp(c) for c in cols)
        scale = max(np.max(np.abs(c)) for c in cols)
        if spread <= 1e-9 * max(scale, 1e-12) or (spec.intercept and spread == 0):
            notes.append(f"{spec.parameter(r)} is not excited ({r} constant on the segments) and was left out")
        else:
            keep.append(r)
    regs = tuple(keep)
    steps: tuple[dict[str, Any], ...] = ()
    Xs = [np.column_stack([regressor_signal(spec, r, d) for r in regs]) if regs else np.zeros((len(d), 0))
          for d in datas]
    nb = len(datas) if spec.intercept else 0
    if settings.stepwise and regs:
        X, z, _ = stack_segments(Xs, zs, intercept=spec.intercept)
        sw = stepwise(X[:, :len(regs)], z, list(regs), forced=X[:, len(regs):] if nb else None)
        steps = sw.steps
        if not sw.selected and not nb:
            raise EstimationError(f"model {spec.name!r}: stepwise regression kept no regressor")
        idx = [regs.index(r) for r in sw.selected]
        Xs = [x[:, idx] for x in Xs]
        regs = sw.selected
    # the structured fit: a long flight's hundreds of per-maneuver biases never form a matrix
    fit = ols_segments(Xs, zs, intercept=spec.intercept)
    z = np.concatenate([np.asarray(zk, dtype=float).ravel() for zk in zs])
    slices = segment_slices([len(zk) for zk in zs])
    names = [spec.parameter(r) for r in regs]
    names += _bias_names(spec, nb) if nb else []
    units = [spec.unit(r) for r in regs] + [spec.unit("0")] * nb
    use_colored = settings.cov_type == "colored"
    if use_colored:
        # The residual-autocorrelation estimate is itself noisy and, on short records,
        # biased low (the residuals are orthogonal to the regressors); below the
        # conventional value it says "whiter than white", which is sampling error.
        # The conventional standard error is therefore a floor (the raw corrected ones
        # stay in extra["stderr_colored"]).
        with np.errstate(divide="ignore", invalid="ignore"):
            k = np.where(fit.stderr_colored > 0, fit.stderr_conventional / fit.stderr_colored, 1.0)
        k = np.maximum(k, 1.0)
        # Small-sample correction, the coloured analogue of s² = SSE/(N − n): each
        # parameter's effective number of independent samples is N_eff = N (σ_conv/σ_col)²;
        # its variance is scaled by N_eff/(N_eff − n), and the intervals use Student t
        # with the effective degrees of freedom of the least determined parameter.
        npar = len(regs) + nb  # regressors and biases
        ratio = fit.stderr_colored * k / np.where(fit.stderr_conventional > 0, fit.stderr_conventional, 1.0)
        neff = np.minimum(fit.n / np.maximum(ratio, 1.0) ** 2, float(fit.n))
        k = k * np.sqrt(neff / np.maximum(neff - npar, 1.0))
        cov = fit.cov_colored * np.outer(k, k)
        se = fit.stderr_colored * k
        dof_eff = int(max(1, np.floor(np.min(neff)) - npar))
        # A slowly varying regressor leans on a few low-frequency residual ordinates, so
        # its corrected variance has far fewer degrees of freedom than N_eff suggests
        # (ols.colored_dof; the calibration of benchmarks/calibration.py needs it): the
        # t quantile uses the fewest among the regressors' parameters (the biases sit
        # at zero frequency, about 1 dof, and are trim terms, not derivatives).
        nreg = len(regs)
        if nreg and fit.dof_colored is not None and np.all(np.isfinite(fit.dof_colored[:nreg])):
            dof_eff = int(max(1, min(dof_eff, np.floor(np.min(fit.dof_colored[:nreg])))))
    else:
        cov, se = fit.cov_conventional, fit.stderr_conventional
        dof_eff = fit.dof
    table = DerivativeTable(tuple(names), fit.theta, se, fit.stderr_conventional, cov, dof_eff,
                            settings.confidence, "ee", "colored" if use_colored else "conventional",
                            tuple(units), spec.name)
    nr = len(regs)
    corr = fit.correlation[:nr, :nr] if nr else np.zeros((0, 0))
    max_corr = 0.0
    for i in range(nr):
        for j in range(i + 1, nr):
            c = abs(corr[i, j])
            max_corr = max(max_corr, c)
            if c > COLLINEAR_R:
                notes.append(f"{spec.name}: regressors {regs[i]} and {regs[j]} are collinear (|r| = {c:.3f}); "
                             f"{spec.parameter(regs[i])} and {spec.parameter(regs[j])} may be poorly separated")
    if fit.r2 < POOR_R2:
        notes.append(f"{spec.name}: poor fit (R² = {fit.r2:.3f}); the model may be missing terms or the "
                     f"segments may not excite it")
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = fit.stderr_colored / fit.stderr_conventional
    for w in notes:
        warnings.warn(w, IdentifiabilityWarning if ("collinear" in w or "excited" in w) else DataQualityWarning,
                      stacklevel=2)
    stats = {
        "r2": fit.r2, "s": float(np.sqrt(fit.s2)), "pse": fit.pse, "condition_number": fit.condition_number,
        "n": fit.n, "dof": fit.dof, "dof_effective": dof_eff, "se_ratio": float(np.nanmean(ratio)), "max_abs_corr": max_corr,
        "n_segments": len(datas),
    }
    time = np.concatenate([d.time for d in datas])
    return EstimationResult(
        model=spec.name, method="ee", table=table, fit=stats, time=time, measured=z, modelled=fit.fitted,
        regressors=tuple(regs), correlation=corr, segments=tuple(d.segment for d in datas),
        warnings=tuple(notes), steps=steps,
        extra={"spec": spec.to_dict(), "output_unit": spec.output_unit,
               "stderr_colored": fit.stderr_colored.tolist(), "segment_slices": [(s.start, s.stop) for s in slices]},
    )


def fit_frequency(
    spec: ModelSpec,
    datas: Sequence[CoefficientData],
    regressors: Sequence[str],
    settings: EstimationSettings | None = None,
) -> EstimationResult:
    """Frequency-domain regression of one model on the same regressors as ``ee``.

    Calls :func:`fdtool.estimation.frequency.fit_frequency_domain` with all segments
    (no bias: the zero frequency is not used).  Angular accelerations that were not
    logged enter as jω times the transform of the rates (``y_dot_of``).

    Parameters
    ----------
    spec : ModelSpec
        The model.
    datas : sequence of CoefficientData
        The segments (same sample interval).
    regressors : sequence of str
        Regressors to use (those the ``ee`` fit kept, so the tables compare).
    settings : EstimationSettings, optional
        Frequencies ``freq_min_hz``/``freq_max_hz``/``freq_step_hz`` (Hz; those at or above
        the Nyquist frequency are dropped), ``confidence``, ``cov_type``.

    Returns
    -------
    EstimationResult
        ``method = "fd"`` (see :func:`fdtool.estimation.frequency.fit_frequency_domain`).

    Raises
    ------
    EstimationError
        The frequency-domain module is not installed, or a segment is too short.
    """
    settings = settings or EstimationSettings()
    try:
        from .frequency import fit_frequency_domain
    except ImportError:
        raise EstimationError("method 'fd' needs fdtool.estimation.frequency, which is not installed") from None
    names = tuple(spec.parameter(r) for r in regressors)
    units = tuple(spec.unit(r) for r in regressors)
    if not regressors:
        raise EstimationError(f"model {spec.name!r}: no regressors for the frequency-domain fit")
    freqs = np.arange(settings.freq_min_hz, settings.freq_max_hz + 0.5 * settings.freq_step_hz,
                      settings.freq_step_hz)
    freqs = freqs[freqs > 0]
    nyq = 0.5 / max(d.dt for d in datas)
    freqs = freqs[freqs < nyq]
    Xs = [np.column_stack([regressor_signal(spec, r, d) for r in regressors]) for d in datas]
    ys, ydots = [], []
    for d in datas:
        y, yd = _fd_output(spec, d)
        ys.append(y)
        ydots.append(yd)
    use_dot = all(yd is not None for yd in ydots)
    if not use_dot:
        ys = [output_signal(spec, d) for d in datas]
    res = fit_frequency_domain(Xs, ys, datas[0].dt, freqs, list(names), model=spec.name, units=list(units),
                               confidence=settings.confidence, y_dot_of=ydots if use_dot else None,
                               cov_type=settings.cov_type, segment_times=[d.segment for d in datas])
    return dataclasses.replace(res, segments=tuple(d.segment for d in datas), regressors=tuple(regressors))


#: state-space output -> state whose derivative it is
_STATE_OF = {"alpha_dot": "alpha", "u_dot": "u", "q_dot": "q", "beta_dot": "beta", "p_dot": "p", "r_dot": "r"}


def _fd_output(spec: ModelSpec, d: CoefficientData) -> tuple[np.ndarray, np.ndarray | None]:
    """Output for the frequency domain as ``y + ż``: derivatives by jω, not by differencing."""
    if spec.form == "state_space":
        state = _STATE_OF[spec.output]
        key = {"p": "pdot", "q": "qdot", "r": "rdot"}.get(state)
        if key and d.sources.get(key) == "logged":
            return output_signal(spec, d), None
        if state == "u" and "u" not in d:
            state = "V"
        return np.zeros(len(d)), np.asarray(d[state])
    if "_dot_" + spec.output in d:
        return np.asarray(d["_rest_" + spec.output]), np.asarray(d["_dot_" + spec.output])
    return output_signal(spec, d), None


def compare_methods(a: EstimationResult, b: EstimationResult) -> tuple[EstimationResult, EstimationResult]:
    """Flag parameters on which two results disagree beyond their combined interval.

    A parameter disagrees when |θ_a − θ_b| > t·sqrt(σ_a² + σ_b²), t the larger of the
    two tables' interval quantiles.  Biases (``_0``) are not compared (the frequency
    domain does not estimate them).

    Returns
    -------
    tuple of EstimationResult
        Copies of ``a`` and ``b`` with the disagreements added to ``warnings`` and
        ``extra["agreement"]`` (per parameter: difference, combined σ, agrees).
    """
    ta, tb = a.table, b.table
    tq = max(ta.t_quantile, tb.t_quantile)
    agree: dict[str, dict[str, Any]] = {}
    msgs = []
    for n in ta.names:
        if n not in tb.names or _BIAS.search(n):
            continue
        d = ta.value(n) - tb.value(n)
        sig = float(np.hypot(ta.se(n), tb.se(n)))
        ok = abs(d) <= tq * sig
        agree[n] = {"difference": d, "combined_stderr": sig, "agrees": bool(ok)}
        if not ok:
            msgs.append(f"{a.model}: {n} differs between {a.method} ({ta.value(n):.4g} ± {ta.se(n):.2g}) and "
                        f"{b.method} ({tb.value(n):.4g} ± {tb.se(n):.2g}) beyond the combined "
                        f"{ta.confidence:.0%} interval")
    for m in msgs:
        warnings.warn(m, DataQualityWarning, stacklevel=2)
    out = []
    for r, other in ((a, b), (b, a)):
        extra = dict(r.extra)
        extra["agreement"] = {"with": other.method, "parameters": agree}
        out.append(dataclasses.replace(r, warnings=tuple(r.warnings) + tuple(msgs), extra=extra))
    return out[0], out[1]


def estimate(
    flight: FlightData,
    aircraft: AircraftConfig,
    segments: Sequence[Any],
    settings: EstimationSettings | None = None,
    on_result: Callable[[EstimationResult], None] | None = None,
) -> list[EstimationResult]:
    """Stability and control derivatives of every model by every method.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (SI units, radians), after compatibility correction
        when that stage ran.
    aircraft : AircraftConfig
        Geometry, mass, inertia, thrust model and optional ``[models]`` table.
    segments : sequence
        :class:`fdtool.maneuvers.Segment` objects (their ``axis`` chooses the models
        fitted on them) or ``(t_start, t_end)`` pairs in s (the axes are then those
        whose controls or rates move, see :func:`excited_axes`).  Detected segments are
        fitted over their estimation window, the maneuver plus up to
        ``settings.free_response_s`` of free response (:func:`estimation_ranges`); the
        results' ``segments`` are the ranges fitted.
    settings : EstimationSettings, optional
        Methods, models, confidence, covariance type, stepwise, frequencies, smoothing,
        free response.
    on_result : callable, optional
        Called with each result as soon as its model is fitted, before the next model
        (the pipeline starts a result's estimate history on the other core then).

    Returns
    -------
    list of EstimationResult
        One per model and method, ``ee`` before ``fd`` for each model.

    Raises
    ------
    EstimationError
        No segments, no model can be fitted, or a fit fails.
    ConfigError
        Bad ``[estimation]`` settings or ``[models]`` table.
    """
    settings = settings or EstimationSettings()
    check_settings(settings)
    segments = list(segments)
    if not segments:
        raise EstimationError("no segments to estimate from: give --segment START:END or let maneuver detection "
                              "find some")
    windows = estimation_ranges(flight, segments, settings)
    datas = segment_coefficients(flight, aircraft, windows, **preprocessing_options(settings))
    seg_axes = [_segment_axes(s, d) for s, d in zip(segments, datas)]
    axes = [ax for ax in ("longitudinal", "lateral") if any(ax in a for a in seg_axes)]
    where = aircraft.path or f"aircraft config {aircraft.name!r}"
    specs = resolve_models(settings.models, aircraft.extra, axes, where)
    explicit = bool(settings.models) or bool((aircraft.extra or {}).get("models"))
    if not specs:
        raise EstimationError("no model to fit: the segments excite neither axis (no control or rate motion); "
                              "name models in estimation.models")
    results: list[EstimationResult] = []
    for spec in specs:
        used = [d for d, a in zip(datas, seg_axes) if spec.axis in a]
        if not used:
            if not explicit:
                continue
            used = list(datas)  # a model the user asked for is fitted on every segment
        try:
            for d in used:
                output_signal(spec, d)
        except EstimationError as e:
            if explicit:
                raise EstimationError(f"model {spec.name!r}: {e}") from None
            warnings.warn(f"model {spec.name!r} skipped: {e}", DataQualityWarning, stacklevel=2)
            continue
        n_before = len(results)
        ee = fit_equation_error(spec, used, settings)
        fd = None
        if "fd" in settings.methods:
            try:
                fd = fit_frequency(spec, used, ee.regressors, settings)
            except EstimationError as e:
                if settings.methods == ("fd",):
                    raise
                # keep the time-domain result; say why the other method is missing
                msg = f"{spec.name}: frequency-domain fit failed: {e}"
                warnings.warn(msg, DataQualityWarning, stacklevel=2)
                ee = dataclasses.replace(ee, warnings=tuple(ee.warnings) + (msg,))
            if fd is not None and "ee" in settings.methods:
                ee, fd = compare_methods(ee, fd)
        if "ee" in settings.methods:
            results.append(ee)
        if fd is not None:
            results.append(fd)
        if on_result is not None:
            for r in results[n_before:]:
                on_result(r)
    if not results:
        raise EstimationError("no model could be fitted on the segments (see the warnings)")
    return results


# -- files (the ``fdtool estimate`` command) ---------------------------------------------

@dataclasses.dataclass(frozen=True)
class EstimateRun:
    """What :func:`estimate_file` did.

    Attributes
    ----------
    results : list of EstimationResult
    segments : list
        The segments used (detected or manual).
    out_dir : Path
        Folder written.
    rate_hz : float
        Analysis sample rate, Hz.
    """

    results: list
    segments: list
    out_dir: Any
    rate_hz: float

    def summary(self) -> str:
        """One block per result (see :meth:`EstimationResult.summary`)."""
        head = f"{len(self.segments)} segment(s): " + ", ".join(
            f"{a:.2f}-{b:.2f} s" for a, b in (segment_range(s) for s in self.segments))
        return "\n\n".join([head] + [r.summary() for r in self.results])


def _json_ready(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_ready(v) for v in x]
    if isinstance(x, np.ndarray):
        return _json_ready(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if np.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    return x


def _model_entry(r: EstimationResult) -> dict[str, Any]:
    """A result's JSON entry: table rows, fit statistics, and the regressor correlation matrix."""
    d = r.to_dict()
    if r.correlation is not None and len(r.regressors):
        d["regressor_correlation"] = {"regressors": list(r.regressors), "matrix": np.asarray(r.correlation).tolist()}
    d["parameter_correlation"] = {"parameters": list(r.table.names), "matrix": r.table.correlation.tolist()}
    return d


def estimate_file(
    path: Any,
    aircraft: Any,
    out_dir: Any,
    settings: Any = None,
    segments: Sequence[tuple[float, float]] = (),
    methods: Sequence[str] | None = None,
    rate_hz: float | None = None,
    overwrite: bool = False,
    figures: bool = True,
) -> EstimateRun:
    """Read a log, estimate the derivatives and write ``derivatives.csv`` / ``.json`` (and plots).

    Parameters
    ----------
    path : str or Path
        Flight log (any format :func:`fdtool.read` knows).
    aircraft : str, Path or AircraftConfig
        Aircraft config.
    out_dir : str or Path
        Output folder, written atomically; it must not exist unless ``overwrite``.
    settings : Settings, optional
        Analysis settings (``resample``, ``maneuvers``, ``estimation``).
    segments : sequence of (float, float)
        Manual segments, s from the flight start; when empty, ``settings.maneuvers.segments``,
        else the maneuver detector's usable segments.
    methods : sequence of str, optional
        Overrides ``settings.estimation.methods``.
    rate_hz : float, optional
        Analysis rate, Hz (default: ``settings.resample.rate_hz`` or the rate-gyro rate).
    overwrite : bool
        Replace an existing ``out_dir``.
    figures : bool
        Write ``<model>_<method>_fit.png``, ``_residuals.png`` and ``<model>_estimates.png``.

    Returns
    -------
    EstimateRun

    Raises
    ------
    FdtoolError
        Missing or unreadable file, bad config or settings, no segments, a failed fit.
    """
    from pathlib import Path

    from .. import read
    from ..aircraft import load_aircraft
    from ..channels import apply_mapping
    from ..errors import ReaderError
    from ..io.atomic import atomic_directory
    from ..settings import Settings
    from ..version import __version__

    settings = settings or Settings()
    if methods:
        settings = settings.replace(estimation=dataclasses.replace(settings.estimation, methods=tuple(methods)))
    check_settings(settings.estimation)
    out = Path(out_dir)
    if out.exists() and not overwrite:
        raise ConfigError(f"{out} exists; use --overwrite to replace it")
    ac = load_aircraft(aircraft)
    p = Path(path)
    if not p.exists():
        raise ReaderError(f"{p}: no such file")
    raw = read(p)
    mapped = apply_mapping(raw, ac)
    for need in ("p", "q", "r"):
        if need not in mapped:
            raise EstimationError(f"{p}: no {need!r} channel after mapping with {ac.path or ac.name} "
                                  f"(the moment equations need body rates)")
    rate = rate_hz if rate_hz and rate_hz > 0 else settings.resample.rate_hz
    if not rate or rate <= 0:
        rate = float(round(min(max(mapped[c].rate_hz for c in ("p", "q", "r")), settings.resample.max_rate_hz), 6))
    flight = mapped.resample(rate, method=settings.resample.method, band_hz=settings.resample.band_hz)
    segs: list[Any] = list(segments) or [tuple(s) for s in settings.maneuvers.segments]
    if segs:
        try:
            from ..maneuvers import manual_segments

            segs = list(manual_segments(segs, flight, ac, settings.maneuvers))
        except ImportError:
            pass
    else:
        try:
            from ..maneuvers import detect_maneuvers
        except ImportError:
            raise EstimationError("no --segment given and maneuver detection is not installed: "
                                  "give the maneuvers as --segment START:END") from None
        found = detect_maneuvers(flight, ac, settings.maneuvers)
        segs = [s for s in found if getattr(s, "rating", "good") != "poor"]
        if not segs:
            raise EstimationError(f"{p}: maneuver detection found no usable maneuver "
                                  f"({len(found)} poor); give --segment START:END")
    results = estimate(flight, ac, segs, settings.estimation)
    from .results import results_frame

    frame = results_frame(results)
    doc = {
        "provenance": {"fdtool_version": __version__, "input": str(p), "input_sha256": raw.meta.get("sha256"),
                       "aircraft": ac.name, "settings_hash": settings.hash(), "rate_hz": rate,
                       "segments": [list(segment_range(s)) for s in segs]},
        "models": [_model_entry(r) for r in results],
        "parameters": frame.to_dict(orient="records"),
    }
    with atomic_directory(out, overwrite=overwrite) as tmp:
        frame.to_csv(tmp / "derivatives.csv", index=False)
        import json

        (tmp / "derivatives.json").write_text(json.dumps(_json_ready(doc), indent=2) + "\n", encoding="utf-8")
        if figures:
            import matplotlib.pyplot as plt

            from ..plotting.estimation import plot_estimates, plot_fit, plot_residuals

            dpi = settings.report.dpi
            for r in results:
                for suffix, fn in (("fit", plot_fit), ("residuals", plot_residuals)):
                    fig = fn(r)
                    fig.savefig(tmp / f"{r.model}_{r.method}_{suffix}.png", dpi=dpi)
                    plt.close(fig)
            for model in dict.fromkeys(r.model for r in results):
                fig = plot_estimates([r for r in results if r.model == model])
                fig.savefig(tmp / f"{model}_estimates.png", dpi=dpi)
                plt.close(fig)
    return EstimateRun(results, segs, out, float(rate))
