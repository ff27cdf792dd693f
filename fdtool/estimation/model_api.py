"""The model-based methods of :func:`fdtool.estimation.estimate`: ``oe``, ``fdoe``, ``tf``.

``estimate(..., settings)`` hands the methods that need a dynamic model here:

* ``oe`` — time-domain output error (:func:`fdtool.estimation.output_error.fit_output_error`)
  of the model ``settings.model`` names (a ``[dynamics.<name>]`` table of the aircraft
  config, or ``file.toml[:name]``), on every segment together;
* ``fdoe`` — frequency-domain output error of a linear model
  (:func:`fdtool.estimation.transfer.fit_frequency_output_error`);
* ``tf`` — the same fit of a transfer-function model (low-order equivalent system with
  its equivalent time delay).

Estimator settings come from the model's ``[fit]`` table over the ``[estimation]``
section's ``confidence`` and ``cov_type`` (and, for the frequency domain, its
``freq_min_hz``/``freq_max_hz``/``freq_step_hz``, the step widened to 1/T of the shortest
maneuver if it is finer, and held inputs when the model holds them): the model's table
is the more specific, as a recipe's set-up belongs with its model.  ``verify = [k, ...]`` in that
table holds maneuvers ``k`` (1 = the first) out of the fit and predicts each with the fitted
parameters (:func:`fdtool.estimation.verify.predict_maneuver`: its initial states and own biases
re-estimated, Theil's U per output), in ``extra["predictions"]``.  When equation-error results
of the same flight are given, the output-error fit starts from their estimates of the
parameters both name (the usual practice: Jategaonkar 2015 §4.15).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import ConfigError, EstimationError
from ..settings import EstimationSettings
from .results import EstimationResult, is_bias_parameter

#: methods that need ``settings.model``
MODEL_METHODS = ("oe", "fdoe", "tf")


def start_values(model: Any, previous: Sequence[EstimationResult]) -> dict[str, float]:
    """Estimates of earlier (equation-error) results for the model's free, non-bias parameters of the same name."""
    out: dict[str, float] = {}
    names = {p.name for p in model.parameters if p.free and not p.bias}
    for r in previous:
        for n, v in zip(r.table.names, r.table.values):
            if n in names and not is_bias_parameter(n) and np.isfinite(v):
                out[n] = float(v)
    return out


def held_out(fit_options: Any, n_ranges: int, where: str) -> tuple[int, ...]:
    """0-based indices of the maneuvers ``verify`` (1-based numbers in the model's ``[fit]`` table) holds out.

    Raises
    ------
    ConfigError
        Not a list of maneuver numbers, a number out of range, or every maneuver held out.
    """
    v = (fit_options or {}).get("verify", ())
    if isinstance(v, (bool, str)) or not isinstance(v, (list, tuple)) or \
            not all(isinstance(k, int) and not isinstance(k, bool) for k in v):
        raise ConfigError(f"{where}: verify = {v!r} must be a list of maneuver numbers (1 = the first)")
    bad = [k for k in v if not 1 <= k <= n_ranges]
    if bad:
        raise ConfigError(f"{where}: verify = {list(v)}: maneuver {bad[0]} does not exist ({n_ranges} maneuver(s))")
    hold = tuple(sorted({k - 1 for k in v}))
    if len(hold) >= n_ranges:
        raise ConfigError(f"{where}: verify = {list(v)} holds out every maneuver; none is left to fit")
    return hold


def estimate_model_based(flight: Any, aircraft: Any, ranges: Sequence[tuple[float, float]],
                         settings: EstimationSettings, previous: Sequence[EstimationResult] = (),
                         on_result: Callable[[EstimationResult], None] | None = None) -> list[EstimationResult]:
    """Fit ``settings.model`` by each model-based method of ``settings.methods``.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight.
    aircraft : AircraftConfig
        Holds the ``[dynamics]`` tables (and default constants).
    ranges : sequence of (float, float)
        The time ranges fitted, s (each one maneuver).
    settings : EstimationSettings
    previous : sequence of EstimationResult
        Equation-error results to start from.
    on_result : callable, optional
        Called with each result as it is done.

    Returns
    -------
    list of EstimationResult
        One per model-based method, in the order of ``settings.methods``.

    Raises
    ------
    ConfigError
        No model named, a model of the wrong kind for a method, bad ``[fit]`` settings.
    EstimationError
        Channels missing, no ranges, a failed fit.
    """
    from ..dynamics import resolve_model
    from .output_error import OutputErrorSettings, fit_output_error, maneuvers_from_flight
    from .transfer import FrequencyFitSettings, fit_frequency_output_error
    from .verify import predict_maneuver

    methods = [m for m in settings.methods if m in MODEL_METHODS]
    if not methods:
        return []
    if not settings.model:
        raise ConfigError(f"estimation.methods {methods} need a model: set estimation.model to a "
                          f"[dynamics.<name>] table of the aircraft config or a model file")
    model = resolve_model(settings.model, aircraft)
    where = f"model {model.name!r} [fit]"
    if not ranges:
        raise EstimationError("no segments to estimate from")
    is_tf = getattr(model, "kind", "") == "transfer_function"
    if is_tf:
        ins, outs = (model.input,), (model.output,)
    else:
        ins, outs = model.inputs, model.outputs
    # maneuvers held out of the fit and predicted with its parameters (verification, Theil's U)
    hold = held_out(model.fit_options, len(ranges), where)
    tests = [r for k, r in enumerate(ranges) if k in hold]
    ranges = [r for k, r in enumerate(ranges) if k not in hold]
    fit_options = {k: v for k, v in model.fit_options.items() if k != "verify"}
    results = []
    for method in methods:
        if method == "oe":
            if is_tf:
                raise ConfigError(f"estimation.methods 'oe' needs a state-space model; {model.name!r} is a transfer "
                                  f"function (use 'tf')")
            st = OutputErrorSettings.from_mapping(fit_options, where, OutputErrorSettings(
                confidence=settings.confidence, cov_type=settings.cov_type))
            mans = maneuvers_from_flight(flight, model, ranges)
            res = fit_output_error(model, mans, st, start=start_values(model, previous) or None)
        else:
            if method == "tf" and not is_tf:
                raise ConfigError(f"estimation.methods 'tf' needs a transfer-function model; {model.name!r} is "
                                  f"{model.kind} (use 'fdoe' or 'oe')")
            if method == "fdoe" and is_tf:
                method = "tf"
            from .frequency import frequency_grid

            # frequencies at least 1/T apart (T the shortest maneuver): closer ones have correlated
            # residuals, which the Cramér–Rao bound of the fit takes as independent
            t_min = min(b - a for a, b in ranges)
            step = max(settings.freq_step_hz, 1.0 / t_min) if t_min > 0 else settings.freq_step_hz
            freqs = frequency_grid(max(settings.freq_min_hz, step), settings.freq_max_hz, step)
            freqs = freqs[freqs > 0]
            held = getattr(model, "interpolation", "linear") == "hold"
            base = FrequencyFitSettings(frequencies_hz=tuple(freqs), confidence=settings.confidence, inputs_held=held)
            opts = {k: v for k, v in model.fit_options.items() if k in {f.name for f in dataclasses.fields(base)}}
            st_f = FrequencyFitSettings.from_mapping(opts, where, base)
            nyq = 0.5 / float(flight.dt)
            if st_f.frequencies_hz and max(st_f.frequencies_hz) >= nyq:
                st_f = dataclasses.replace(st_f, frequencies_hz=tuple(f for f in st_f.frequencies_hz if f < nyq))
            mans = maneuvers_from_flight(flight, None, ranges, inputs=ins, outputs=outs)
            res = fit_frequency_output_error(model, mans, st_f, method=method)
        if tests:
            held = (maneuvers_from_flight(flight, model, tests) if res.method == "oe" else
                    maneuvers_from_flight(flight, None, tests, inputs=ins, outputs=outs))
            preds = tuple(predict_maneuver(res, m) for m in held)
            res = dataclasses.replace(res, extra={**res.extra, "predictions": preds})
        results.append(res)
        if on_result is not None:
            on_result(res)
    return results
