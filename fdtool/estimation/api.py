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
import warnings
from typing import Any, Callable, Sequence

import numpy as np

from ..aircraft import AircraftConfig
from ..errors import ConfigError, DataQualityWarning, EstimationError, IdentifiabilityWarning
from ..flight import FlightData
from ..settings import EstimationSettings
from ..vocabulary import AXES, AXIS_CONTROLS, AXIS_RATES, COLLINEAR_R, POOR_R2, Segment, as_segment
from .coefficients import (RATE_SOURCES, CoefficientData, check_preprocessing, preprocessing_options,
                           segment_coefficients)
from .covariance import COV_TYPES, apply_policy
from .model_api import MODEL_METHODS, estimate_model_based
from .models import (BIAS_MODES, ModelSpec, available_regressors, output_signal, regressor_signal,
                     resolve_models)
from .ols import ols_segments, segment_slices, stack_segments
from .results import DerivativeTable, EstimationResult, is_bias_parameter
from .stepwise import stepwise

#: peak-to-peak control deflection (rad) / rate (rad/s) that counts as excitation of an axis
EXCITE_CONTROL_RAD = np.radians(0.5)
EXCITE_RATE_RADPS = np.radians(3.0)


def check_settings(settings: EstimationSettings) -> None:
    """Raise :class:`ConfigError` naming the first bad ``[estimation]`` setting."""
    bad = [m for m in settings.methods if m not in ("ee", "fd") + MODEL_METHODS]
    if bad or not settings.methods:
        raise ConfigError(f"estimation.methods = {list(settings.methods)!r}: use 'ee', 'fd', 'oe', 'fdoe' and/or 'tf'")
    model_based = [m for m in settings.methods if m in MODEL_METHODS]
    if model_based and not settings.model:
        raise ConfigError(f"estimation.methods {model_based} need estimation.model (a [dynamics.<name>] table of the "
                          f"aircraft config, or a model file)")
    if settings.cov_type not in COV_TYPES:
        raise ConfigError(f"estimation.cov_type = {settings.cov_type!r}: use 'colored' or 'conventional'")
    if not 0.0 < settings.confidence < 1.0:
        raise ConfigError(f"estimation.confidence = {settings.confidence!r} must lie between 0 and 1")
    check_preprocessing(settings)
    if settings.bias not in BIAS_MODES:
        raise ConfigError(f"estimation.bias = {settings.bias!r}: use one of {', '.join(BIAS_MODES)}")
    if settings.rate_regressors not in RATE_SOURCES:
        raise ConfigError(f"estimation.rate_regressors = {settings.rate_regressors!r}: use one of "
                          f"{', '.join(RATE_SOURCES)}")
    if not (np.isfinite(settings.free_response_s) and settings.free_response_s >= 0):
        raise ConfigError(f"estimation.free_response_s = {settings.free_response_s!r} must be a number >= 0 (s)")
    if not 0.0 <= settings.freq_min_hz < settings.freq_max_hz or settings.freq_step_hz <= 0:
        raise ConfigError(f"estimation.freq_min_hz/freq_max_hz/freq_step_hz = {settings.freq_min_hz}/"
                          f"{settings.freq_max_hz}/{settings.freq_step_hz}: need 0 <= min < max and step > 0")


def excited_axes(data: CoefficientData) -> tuple[str, ...]:
    """Axes whose controls or rates move in a segment (peak-to-peak ≥ 0.5° or 3°/s)."""
    out = []
    for ax in AXES:
        ctl = any(k in data and np.ptp(data[k]) >= EXCITE_CONTROL_RAD for k in AXIS_CONTROLS[ax])
        rate = any(k in data and np.ptp(data[k]) >= EXCITE_RATE_RADPS for k in AXIS_RATES[ax])
        if ctl or rate:
            out.append(ax)
    return tuple(out)


def _segment_axes(seg: Segment, data: CoefficientData) -> tuple[str, ...]:
    """A detected maneuver's axis; the axes a manual range's data excite (:func:`excited_axes`)."""
    if seg.axis in AXES and seg.detected:
        return (seg.axis,)
    return excited_axes(data)


def assigned_axes(seg: Segment) -> tuple[str, ...]:
    """The axes a user assigned a manual segment to (``--segment START:END:lon|lat``); () when none."""
    if seg.detected:
        return ()
    return tuple(a for a in (seg.evidence or {}).get("assigned_axes", ()) if a in AXES)


def segment_use(spec: ModelSpec, segments: Sequence[Segment],
                excited: Sequence[tuple[str, ...]]) -> list[dict[str, Any]]:
    """Whether each segment is used by a model, and why (nothing is dropped silently).

    A detected maneuver is used by the models of its axis; a user segment assigned to axes
    (``--segment START:END:lon``) by the models of those axes; any other user segment by
    every model, with a note when it does not excite the model's axis.

    Parameters
    ----------
    spec : ModelSpec
        The model.
    segments : sequence of Segment
        The segments given to the estimator.
    excited : sequence of tuple of str
        The axes each segment's data excite (:func:`excited_axes`).

    Returns
    -------
    list of dict
        Per segment ``t_start``, ``t_end`` (s), ``used`` (bool) and ``reason``.
    """
    out = []
    for seg, exc in zip(segments, excited):
        assigned = assigned_axes(seg)
        if seg.detected and seg.axis in AXES:
            used = seg.axis == spec.axis
            reason = (f"detected {seg.axis} maneuver" + ("" if used else f": the model is {spec.axis}"))
        elif assigned:
            used = spec.axis in assigned
            reason = (f"assigned to {' and '.join(assigned)} by the user"
                      + ("" if used else f": the model is {spec.axis}"))
        else:
            used = True
            reason = "user segment: used by every model" + (
                "" if spec.axis in exc else f" (it does not excite the {spec.axis} axis: no control or rate motion)")
        out.append({"t_start": seg.t_start, "t_end": seg.t_end, "used": bool(used), "reason": reason})
    return out


def as_segments(segments: Sequence[Any]) -> list[Segment]:
    """The segments handed to the estimator as :class:`~fdtool.vocabulary.Segment` s (the one conversion,
    :func:`fdtool.vocabulary.as_segment`, at this edge).

    Raises
    ------
    EstimationError
        A segment that is not a time range, or an empty one.
    """
    out = []
    for s in segments:
        try:
            out.append(as_segment(s))
        except (ValueError, TypeError, KeyError) as e:
            raise EstimationError(f"segment {s!r}: {e}" if "segment" not in str(e) else str(e)) from None
    return out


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
    segs = as_segments(segments)
    ranges = [s.range for s in segs]
    if settings.free_response_s <= 0 or not ranges:
        return ranges
    t_end = float(flight.t_end)
    return estimation_windows(ranges, settings.free_response_s, t_end, extend=[s.detected for s in segs])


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
        The standard errors and ``table.dof`` follow the covariance policy of
        :mod:`fdtool.estimation.covariance` (the Satterthwaite degrees of freedom are
        :func:`fdtool.estimation.ols.colored_dof`).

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
    mode = spec.bias_mode(settings.bias)
    if mode not in BIAS_MODES:
        raise ConfigError(f"estimation.bias = {settings.bias!r}: use one of {', '.join(BIAS_MODES)}")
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
        if spread <= 1e-9 * max(scale, 1e-12) or (mode != "none" and spread == 0):
            notes.append(f"{spec.parameter(r)} is not excited ({r} constant on the segments) and was left out")
        else:
            keep.append(r)
    regs = tuple(keep)
    steps: tuple[dict[str, Any], ...] = ()
    Xs = [np.column_stack([regressor_signal(spec, r, d) for r in regs]) if regs else np.zeros((len(d), 0))
          for d in datas]
    nb = {"per_segment": len(datas), "shared": 1, "none": 0}[mode]
    if settings.stepwise and regs:
        X, z, _ = stack_segments(Xs, zs, intercept=mode == "per_segment")
        if mode == "shared":
            X = np.column_stack([X, np.ones(len(z))])
        sw = stepwise(X[:, :len(regs)], z, list(regs), forced=X[:, len(regs):] if nb else None)
        steps = sw.steps
        if not sw.selected and not nb:
            raise EstimationError(f"model {spec.name!r}: stepwise regression kept no regressor")
        idx = [regs.index(r) for r in sw.selected]
        Xs = [x[:, idx] for x in Xs]
        regs = sw.selected
    # the structured fit: a long flight's hundreds of per-maneuver biases never form a matrix
    if mode == "shared":
        # one intercept column for every segment; the coloured-residual correction stays per segment
        fit = ols_segments([np.column_stack([x, np.ones(len(x))]) for x in Xs], zs, intercept=False)
    else:
        fit = ols_segments(Xs, zs, intercept=mode == "per_segment")
    z = np.concatenate([np.asarray(zk, dtype=float).ravel() for zk in zs])
    slices = segment_slices([len(zk) for zk in zs])
    names = [spec.parameter(r) for r in regs]
    names += _bias_names(spec, nb) if nb else []
    units = [spec.unit(r) for r in regs] + [spec.unit("0")] * nb
    # the one covariance policy of every method (fdtool.estimation.covariance): floor at the
    # conventional standard error, effective samples, small-sample factor, effective dof; the t
    # quantile uses the fewest Satterthwaite dof among the regressors' parameters (the biases sit
    # at zero frequency, about 1 dof, and are trim terms, not derivatives)
    nreg = len(regs)
    sat = None
    if nreg and fit.dof_colored is not None and np.all(np.isfinite(fit.dof_colored[:nreg])):
        sat = fit.dof_colored[:nreg]
    pol = apply_policy(fit.cov_colored, fit.cov_conventional, fit.n, len(regs) + nb, settings.cov_type, sat)
    cov, se, dof_eff = pol.cov, pol.stderr, pol.dof
    table = DerivativeTable(tuple(names), fit.theta, se, fit.stderr_conventional, cov, dof_eff,
                            settings.confidence, "ee", pol.cov_type, tuple(units), spec.name)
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
    extra: dict[str, Any] = {"spec": spec.to_dict(), "bias": mode}
    time = np.concatenate([d.time for d in datas])
    return EstimationResult(
        model=spec.name, method="ee", table=table, fit=stats, time=time, measured=z, modelled=fit.fitted,
        regressors=tuple(regs), correlation=corr, segments=tuple(d.segment for d in datas),
        warnings=tuple(notes), steps=steps, extra=extra, output_unit=spec.output_unit,
        stderr_colored=pol.stderr_colored, segment_slices=tuple((s.start, s.stop) for s in slices),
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
        y, yd = fd_output(spec, d)
        ys.append(y)
        ydots.append(yd)
    use_dot = all(yd is not None for yd in ydots)
    if not use_dot:
        ys = [output_signal(spec, d) for d in datas]
    res = fit_frequency_domain(Xs, ys, datas[0].dt, freqs, list(names), model=spec.name, units=list(units),
                               confidence=settings.confidence, y_dot_of=ydots if use_dot else None,
                               cov_type=settings.cov_type, segment_times=[d.segment for d in datas],
                               bias=spec.bias_mode(settings.bias))
    return dataclasses.replace(res, segments=tuple(d.segment for d in datas), regressors=tuple(regressors))


#: state-space output -> state whose derivative it is
_STATE_OF = {"alpha_dot": "alpha", "u_dot": "u", "q_dot": "q", "beta_dot": "beta", "p_dot": "p", "r_dot": "r"}


def fd_output(spec: ModelSpec, d: CoefficientData) -> tuple[np.ndarray, np.ndarray | None]:
    """Output of a model for the frequency domain as ``(y, z)`` with the fitted output ``y + ż``.

    Angular accelerations and state derivatives enter as jω times the transform of ``z``
    rather than by numerical differencing; ``z`` is None when the output is fitted as it is.
    """
    if spec.form == "state_space" and spec.output not in _STATE_OF:
        return output_signal(spec, d), None  # a measured output (a_z), fitted as it is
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
        ``agreement`` (per parameter: difference, combined σ, agrees).
    """
    ta, tb = a.table, b.table
    tq = max(ta.t_quantile, tb.t_quantile)
    agree: dict[str, dict[str, Any]] = {}
    msgs = []
    for n in ta.names:
        if n not in tb.names or is_bias_parameter(n):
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
        out.append(dataclasses.replace(r, warnings=tuple(r.warnings) + tuple(msgs),
                                       agreement={"with": other.method, "parameters": agree}))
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
    segments = as_segments(segments)
    if not segments:
        raise EstimationError("no segments to estimate from: give --segment START:END or let maneuver detection "
                              "find some")
    windows = estimation_ranges(flight, segments, settings)
    if not any(m in settings.methods for m in ("ee", "fd")):
        # model-based methods only: no coefficients, no regression (fdtool.estimation.model_api)
        return estimate_model_based(flight, aircraft, windows, settings, on_result=on_result)
    datas = segment_coefficients(flight, aircraft, windows, **preprocessing_options(settings))
    excited = [excited_axes(d) for d in datas]
    seg_axes = []
    for s, d, exc in zip(segments, datas, excited):
        # the axes whose default models a segment calls for: a detected maneuver's, the user's
        # assignment, or what a user segment's data excite
        seg_axes.append(assigned_axes(s) or _segment_axes(s, d))
    axes = [ax for ax in ("longitudinal", "lateral") if any(ax in a for a in seg_axes)]
    where = aircraft.path or f"aircraft config {aircraft.name!r}"
    specs = resolve_models(settings.models, aircraft.extra, axes, where)
    explicit = bool(settings.models) or bool((aircraft.extra or {}).get("models"))
    if not specs:
        raise EstimationError("no model to fit: the segments excite neither axis (no control or rate motion); "
                              "name models in estimation.models")
    results: list[EstimationResult] = []
    for spec in specs:
        use = segment_use(spec, segments, excited)
        used = [d for d, u in zip(datas, use) if u["used"]]
        if not used:
            if not explicit:
                msg = (f"model {spec.name!r} not fitted: none of the {len(segments)} segment(s) is for the "
                       f"{spec.axis} axis")
                warnings.warn(msg, DataQualityWarning, stacklevel=2)
                continue
            used = list(datas)  # a model the user asked for is fitted on every segment
            for u in use:
                u["used"] = True
                u["reason"] += "; the model was asked for and no segment is for its axis: fitted on every segment"
        try:
            for d in used:
                output_signal(spec, d)
        except EstimationError as e:
            if explicit:
                raise EstimationError(f"model {spec.name!r}: {e}") from None
            warnings.warn(f"model {spec.name!r} skipped: {e}", DataQualityWarning, stacklevel=2)
            continue
        info = {"segment_use": use, "conventions": {**aircraft.conventions(),
                                                    "bias": spec.bias_mode(settings.bias)}}
        n_before = len(results)
        ee = fit_equation_error(spec, used, settings)
        ee = dataclasses.replace(ee, extra={**ee.extra, **info})
        fd = None
        if "fd" in settings.methods:
            try:
                fd = fit_frequency(spec, used, ee.regressors, settings)
                fd = dataclasses.replace(fd, extra={**(fd.extra or {}), **info})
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
    if any(m in settings.methods for m in MODEL_METHODS):
        # the model-based fits start from the equation-error estimates of the parameters they share
        results += estimate_model_based(flight, aircraft, windows, settings,
                                        previous=[r for r in results if r.method == "ee"], on_result=on_result)
    return results
