"""Output-error estimation of instrument errors by kinematic reconstruction (the driver).

The kinematic equations (:mod:`fdtool.kinematics.equations`) are integrated per
segment, driven by the measured specific forces and body rates corrected by
instrument-error parameters; the reconstructed V, α, β (at the pitot and the
vanes, i.e. with the lever arms of the aircraft config), φ, θ, ψ, h and inertial
velocity are compared with the measured ones through scale-factor / bias (and
optional delay and wind) parameters.  The parameters and the per-segment initial
states are found by Levenberg–Marquardt–damped Gauss–Newton on the output-error
cost with the measurement-noise covariance R (diagonal) re-estimated every
iteration, the maximum-likelihood estimator with unknown R (Klein & Morelli 2006
§6.2; Jategaonkar 2015 Ch. 4 and 10; SIDPAC ``compat``).

The kinematic model is configurable (``CompatSettings``, presets in
:mod:`fdtool.kinematics.presets`): which states are integrated and which are taken
from the measurements, which outputs are fitted, initial states free or fixed at
the data, the scale-factor convention, per-segment or shared instrument errors, and
the integrator.  The default is the full six-state model with free initial states.

Standard errors, all reported: the Cramér–Rao bound ``M⁻¹`` (``stderr_conventional``,
white residuals, exact inputs), the coloured-residual correction
``M⁻¹ [Σᵢ Σⱼ Sᵢᵀ R⁻¹ R̂ᵥᵥ(i−j) R⁻¹ Sⱼ] M⁻¹`` (Morelli & Klein 1997;
``stderr_colored``), and the part caused by noise on the measured rates and
accelerations (``stderr_input``), which output error treats as exact but
integrates into random walks that the fit absorbs into the biases.  The intervals
use ``stderr`` = the coloured (or, with ``cov_type = "conventional"``, the CRB) plus
the input-noise part; ``info["intervals"]`` states it, and every row whose
``stderr`` exceeds 3× the CRB says why in ``note`` (:mod:`fdtool.kinematics.residuals`).

Parameters the data cannot determine are found from the eigen-decomposition of
the normalised information matrix (near-singular directions) and from standard
errors too large to mean anything; they are fixed at their nominal value, the fit
is repeated, and they are reported with ``determined = False`` and ``value = NaN``.
The warnings about them are made from the final table, so the two never disagree.
"""

from __future__ import annotations

import math
import warnings
from statistics import NormalDist
from typing import Any, Sequence

import numpy as np
import pandas as pd

from ..aircraft import AircraftConfig
from ..errors import DataQualityWarning, EstimationError, IdentifiabilityWarning
from ..flight import FlightData
from ..settings import CompatSettings
from .airdata import airdata_from_inertial, not_measured
from .correct import correct_flight
from .fit import FitResult, output_error_fit, undetermined_parameters
from .model import KinematicModel
from .parameters import AIR, ATT, INPUTS, OUTPUT_UNIT, VEL, known_parameters
from .presets import recipe_names, resolve_settings
from .residuals import RATIO_LIMIT, explain_ratio, information_shares, residual_statistics
from .result import TABLE_COLUMNS, CompatibilityResult, undetermined_warnings
from .setup import Problem, build_problem


def _check_inputs(flight: FlightData, caught: list[str]) -> None:
    if not flight.is_uniform:
        raise EstimationError(f"compat: flight {flight.flight_id!r} is not on one uniform time base; resample it first")
    missing = [c for c in INPUTS if c not in flight]
    if missing:
        raise EstimationError(
            f"compat: flight {flight.flight_id!r} lacks input channel(s) {', '.join(missing)}; the kinematic "
            f"reconstruction needs p, q, r and ax, ay, az")
    for c in INPUTS:
        if not np.all(np.isfinite(flight.values(c))):
            raise EstimationError(f"compat: input channel {c!r} of flight {flight.flight_id!r} has NaN/inf samples")
    g_read = float(np.linalg.norm([np.median(flight.values(c)) for c in ("ax", "ay", "az")]))
    if not 4.0 < g_read < 20.0:
        # in steady flight the accelerometers read about 1 g; far from it the unit or sign is wrong
        msg = (f"compat: accelerometers of flight {flight.flight_id!r} read a median |a| of {g_read:.3g} m/s^2, "
               f"expected about 9.8 (is ax/ay/az specific force in m/s^2, not g?)")
        warnings.warn(msg, DataQualityWarning, stacklevel=3)
        caught.append(msg)


def _check_held(flight: FlightData, outputs: Sequence[str], caught: list[str]) -> None:
    for c in outputs:
        x = flight.values(c)
        x = x[np.isfinite(x)]
        held = float(np.mean(np.diff(x) == 0.0)) if x.size > 2 else 0.0
        if held > 0.5:
            # a channel logged slower than the analysis rate (or frozen) is sample-and-hold
            # stairs after resampling: its residuals are coloured and its weight small
            msg = (f"compat: channel {c!r} of flight {flight.flight_id!r} repeats the previous sample "
                   f"{100 * held:.0f} % of the time (logged slower than {1 / flight.dt:.3g} Hz, or frozen)")
            warnings.warn(msg, DataQualityWarning, stacklevel=3)
            caught.append(msg)


def _fit_until_determined(model: KinematicModel, problem: Problem, settings: CompatSettings,
                          caught: list[str]) -> tuple[FitResult, list[int], dict[int, str]]:
    """Fit; drop what the data cannot determine (one at a time) and fit again."""
    params = model.params
    th = np.array([p.nominal for p in params], dtype=float)
    for s, g in enumerate(problem.x0):  # initial states, fixed or free, start at the data value
        for st, v in g.items():
            j = model.index[s].get(st + "0")
            if j is not None:
                th[j] = v
    fixed = set(problem.fixed)
    undetermined: dict[int, str] = {}
    free = [j for j in range(len(params)) if j not in fixed]
    if not free:
        raise EstimationError("compat: nothing to estimate (no instrument errors and fixed initial states)")
    fit = None
    wlist: list[Any] = []
    for _round in range(len(params) + 1):
        with warnings.catch_warnings(record=True) as wlist:
            warnings.simplefilter("always")
            fit = output_error_fit(model, th.copy(), free, model.mask, settings)
        th = fit.theta
        new = undetermined_parameters(model, fit, free, settings.cov_type)
        if not new or len(free) <= 1:
            break
        for j, why in new.items():
            undetermined[j] = why
            if params[j].kind != "x0":
                th[j] = params[j].nominal
        free = [j for j in free if j not in undetermined]
    for w in wlist:  # only the final fit's warnings matter
        caught.append(str(w.message))
        warnings.warn(w.message, w.category, stacklevel=3)
    assert fit is not None
    return fit, free, undetermined


#: the note of a determined instrument error left uncorrected (compat.apply_significant_only)
NOT_APPLIED = "not applied: not significant (compat.apply_significant_only)"


def _rows(model: KinematicModel, fit: FitResult, free: list[int], undetermined: dict[int, str],
          settings: CompatSettings, stats: dict[str, dict[str, Any]]
          ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Table rows (with the σ-ratio explanations in ``note``) and initial-state rows."""
    z = NormalDist().inv_cdf(0.5 + settings.confidence / 2.0)
    cov = fit.cov(settings.cov_type)
    fpos = {j: i for i, j in enumerate(free)}
    names = recipe_names(settings)
    rows, x0_rows = [], []
    for j, p in enumerate(model.params):
        fixed = j not in fpos and j not in undetermined
        if p.kind == "x0":
            if j in undetermined:
                val, se, det = float("nan"), float("nan"), False
            else:
                val = float(fit.theta[j])
                se = 0.0 if fixed else float(math.sqrt(max(cov[fpos[j], fpos[j]], 0.0)))
                det = True
            x0_rows.append({"segment": p.segment, "state": p.channel, "value": val, "stderr": se,
                            "determined": det, "fixed": fixed, "unit": p.unit})
            continue
        nan = float("nan")
        row = {"parameter": p.name, "nominal": p.nominal, "unit": p.unit, "source": "output-error fit",
               "recipe_name": names.get(p.name, names.get(p.base, ""))}
        if j in undetermined:
            row.update(value=nan, stderr=nan, ci_low=nan, ci_high=nan, significant=False, determined=False,
                       stderr_conventional=nan, stderr_colored=nan, stderr_input=nan, stderr_ratio=nan,
                       note=undetermined[j])
            rows.append(row)
            continue
        i = fpos[j]
        val = float(fit.theta[j])
        se = float(math.sqrt(max(cov[i, i], 0.0)))
        crb = float(math.sqrt(max(fit.cov_crb[i, i], 0.0)))
        col = float(math.sqrt(max(fit.cov_colored[i, i], 0.0)))
        inp = float(math.sqrt(max(fit.cov_input[i, i], 0.0)))
        ratio = se / crb if crb > 0 else float("inf")
        note = ""
        if ratio > RATIO_LIMIT:
            var_res = fit.cov_colored[i, i] if settings.cov_type == "colored" else fit.cov_crb[i, i]
            note = explain_ratio(p.name, se, crb, float(var_res), float(fit.cov_input[i, i]), settings.cov_type,
                                 information_shares(fit.sensitivities, model.mask, fit.R, j), model.outputs, stats,
                                 fit.info["input_noise_std"])
        row.update(value=val, stderr=se, ci_low=val - z * se, ci_high=val + z * se,
                   significant=bool(abs(val - p.nominal) > z * se), determined=True, stderr_conventional=crb,
                   stderr_colored=col, stderr_input=inp, stderr_ratio=ratio, note=note)
        rows.append(row)
    return rows, x0_rows


def _no_vane_air_data(corrected: FlightData, est: dict[str, float], rows: list[dict[str, Any]],
                      fit: FitResult, free: list[int], model: KinematicModel,
                      settings: CompatSettings) -> tuple[Any, list[dict[str, Any]]]:
    """V, α, β from inertial velocity and wind; the wind rows of the table come from one estimator only."""
    by_name = {r["parameter"]: r for r in rows}
    oe_wind = [by_name.get(w) for w in ("wind_n", "wind_e")]
    if settings.wind_model == "constant" and all(r is not None and r["determined"] for r in oe_wind):
        # the output-error fit estimated the wind already (with the IMU errors): use it and its σ
        jj = [model.params.index(next(p for p in model.params if p.name == w)) for w in ("wind_n", "wind_e")]
        ii = [free.index(j) for j in jj]
        wcov = fit.cov(settings.cov_type)[np.ix_(ii, ii)]
        ad = airdata_from_inertial(corrected, confidence=settings.confidence,
                                   wind=(est["wind_n"], est["wind_e"], est.get("wind_d", 0.0)),
                                   wind_source="output-error fit", wind_cov=wcov)
        return ad, rows
    # the direct wind-triangle / zero-sideslip estimate (no integration) replaces an output-error
    # wind the data could not determine (or a varying wind the output-error model does not have)
    ad = airdata_from_inertial(corrected, confidence=settings.confidence, wind_model=settings.wind_model,
                               knot_s=settings.wind_knot_s)
    why = {r["parameter"]: r["note"] for r in oe_wind if r is not None and not r["determined"]}
    kept = {r["parameter"]: r for r in oe_wind if r is not None and r["determined"]}
    new_rows = ad.rows()
    for r in new_rows:
        base = r["parameter"].split("@")[0]
        if not r["determined"]:
            continue
        if base in why:
            r["note"] = (f"the output-error fit could not determine it ({why[base]}); estimated from the "
                         f"inertial velocity instead")
        elif base in kept:
            old = kept[base]
            r["note"] = (f"the output-error fit's {old['value']:.4g} +/- {old['stderr']:.3g} {old['unit']} replaced: "
                         f"{', '.join(why) or 'a varying wind'} {'was' if len(why) == 1 else 'were'} not determined "
                         f"there, so the wind comes from the inertial velocity" if why else
                         f"the output-error fit's {old['value']:.4g} +/- {old['stderr']:.3g} {old['unit']} replaced "
                         f"by the {settings.wind_model} wind from the inertial velocity")
    drop = {"wind_n", "wind_e"} | {r["parameter"] for r in new_rows}
    return ad, [r for r in rows if r["parameter"] not in drop] + new_rows


def reconstruct(
    flight: FlightData,
    aircraft: AircraftConfig | None,
    settings: CompatSettings | None = None,
    segments: Sequence[Any] | None = None,
) -> CompatibilityResult:
    """Estimate instrument errors by kinematic reconstruction and correct the flight.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (SI): inputs ``p q r`` (rad/s) and ``ax ay az`` (m/s², specific
        force); outputs any of ``V`` (m/s), ``alpha beta phi theta psi`` (rad), ``h`` (m),
        ``vn ve vd`` (m/s).  Optional ``pdot qdot rdot`` (rad/s²) for the accelerometer lever arm.
        Without ``V alpha beta`` (or with an aircraft whose ``air_data`` says it has no vanes)
        but with ``vn ve vd``, V, α, β come from the inertial velocity and the wind
        (:func:`fdtool.kinematics.airdata.airdata_from_inertial`).
    aircraft : AircraftConfig or None
        Sensor positions (``sensors.alpha_vane``, ``beta_vane``, ``pitot``, ``accelerometer``)
        relative to the CG, m, and ``air_data``; None takes every sensor at the CG.
    settings : CompatSettings, optional
        The kinematic model, parameters to estimate, iteration limits, wind, delays,
        confidence, covariance type.
    segments : sequence of (t_start, t_end) or objects with ``t_start``/``t_end``, optional
        Time ranges (s) fitted with their own initial states; the whole flight by default.

    Returns
    -------
    CompatibilityResult
        Instrument errors with σ and intervals, residual statistics, the corrected flight.

    Raises
    ------
    EstimationError
        Missing input channels, no outputs, too-short segments, non-finite inputs.
    ConfigError
        Unknown parameter names in ``settings.estimate`` or a bad setting value.
    """
    settings = resolve_settings(settings)
    caught: list[str] = []
    _check_inputs(flight, caught)
    ignored = not_measured(flight, aircraft)
    meas = flight.drop(ignored) if ignored else flight
    problem = build_problem(meas, settings, segments)
    skipped = list(problem.skipped)
    skipped += [(f"{c} as a measurement", "reconstructed, or the aircraft has no such sensor (air_data = "
                 f"{getattr(aircraft, 'air_data', 'auto')!r})") for c in ignored if c in AIR]
    outputs, mode = list(problem.outputs), problem.mode
    for c in ("phi", "theta", "psi", "h"):
        if c not in meas:
            skipped.append((f"{c} reconstruction", f"no channel {c!r} in the flight"))
    if mode == "inertial":
        skipped.append(("air-data calibration (V, alpha, beta scale/bias)",
                        "no air-data channels; V, alpha, beta reconstructed from inertial velocity and wind"))
    _check_held(meas, outputs, caught)
    if aircraft is not None:
        for sname, what in (("alpha_vane", "alpha"), ("beta_vane", "beta"), ("pitot", "V")):
            if what in outputs and sname not in aircraft.sensors:
                skipped.append((f"{sname} lever arm", f"no [sensors.{sname}] position in aircraft config "
                                                      f"{aircraft.name!r}; sensor taken at the CG"))
    else:
        skipped.append(("sensor lever arms", "no aircraft config; all sensors taken at the CG"))

    model = KinematicModel(meas, aircraft, problem, settings.integrator, settings.scale_convention)
    nobs = np.array([sum(int(mk[:, k].sum()) for mk in model.mask) for k in range(len(outputs))])
    if np.any(nobs < 10):
        bad = [outputs[k] for k in np.flatnonzero(nobs < 10)]
        raise EstimationError(f"compat: output channel(s) {', '.join(bad)} of flight {flight.flight_id!r} "
                              f"have fewer than 10 finite samples in the segments")

    fit, free, undetermined = _fit_until_determined(model, problem, settings, caught)
    th = fit.theta
    Y = model.predict(th)
    E = model.residuals(Y)
    stats = residual_statistics(model, E, model.mask, OUTPUT_UNIT)
    rows, x0_rows = _rows(model, fit, free, undetermined, settings, stats)
    # a correction the data do not establish is reported, not applied (compat.apply_significant_only):
    # it would move the later estimates by its own estimation error, which their sigma does not include
    kinds = {p.name: p.kind for p in model.params}
    unapplied: set[str] = set()
    if settings.apply_significant_only:
        for r in rows:
            if r["determined"] and not r["significant"] and kinds.get(r["parameter"]) != "wind":
                unapplied.add(r["parameter"])
                r["note"] = "; ".join(n for n in (NOT_APPLIED, r["note"]) if n)

    meas_sig, recon = {}, {}
    for k, c in enumerate(outputs):
        meas_sig[c] = np.concatenate([np.where(mk[:, k], model.Z[i0:i1, k], np.nan)
                                      for mk, (i0, i1) in zip(model.mask, model.segs)])
        recon[c] = np.concatenate([y[:, k] for y in Y])
    time = np.concatenate([model.t[i0:i1] for (i0, i1) in model.segs])

    est = {p.name: float(th[j]) for j, p in enumerate(model.params)
           if j not in undetermined and p.kind != "x0" and p.name not in unapplied}
    need_air = any(c not in meas for c in AIR) and all(c in meas for c in VEL + ATT)
    seg_times = [[sg.t_start, sg.t_end] for sg in problem.segments]
    corrected = correct_flight(meas, est, aircraft, model.pqr_dot, step_params={
        "mode": mode, "segments": seg_times, "not_applied": sorted(unapplied),
        "airdata_from_inertial": [c for c in AIR if c not in meas] if need_air else []},
        segments=seg_times if settings.instrument_errors == "per_segment" else None)
    info: dict[str, Any] = dict(fit.info)
    info.update({
        "mode": mode, "outputs": outputs, "inputs": list(INPUTS), "cov_type": settings.cov_type,
        "intervals": (f"stderr = sqrt({'stderr_colored' if settings.cov_type == 'colored' else 'stderr_conventional'}"
                      f"^2 + stderr_input^2) (cov_type = {settings.cov_type!r}); stderr_conventional is the "
                      f"Cramer-Rao bound; {100 * settings.confidence:g} % intervals"),
        "confidence": settings.confidence,
        "model": {"preset": settings.preset, "measured_states": list(settings.measured_states),
                  "integrator": settings.integrator, "initial_states": settings.initial_states,
                  "initial_values": settings.initial_values, "scale_convention": settings.scale_convention,
                  "instrument_errors": settings.instrument_errors},
        "lever_arms_m": {"alpha_vane": model.r_alpha.tolist(), "beta_vane": model.r_beta.tolist(),
                         "pitot": model.r_pitot.tolist(), "accelerometer": model.r_acc.tolist()}})
    if need_air:
        # no vanes (or no pitot): the missing air data come from inertial velocity, attitude and wind
        ad, rows = _no_vane_air_data(corrected, est, rows, fit, free, model, settings)
        corrected = ad.flight
        info["wind"] = ad.to_dict()
        caught.extend(ad.warnings)
    table = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    # from the final table: rows replaced by the no-vane wind take their explanations with them
    info["stderr_explained"] = [r["note"] for r in rows if r["determined"] and r["note"]
                                and np.isfinite(r["stderr_ratio"]) and r["stderr_ratio"] > RATIO_LIMIT]
    for msg in undetermined_warnings(table, flight.flight_id):
        warnings.warn(msg, IdentifiabilityWarning, stacklevel=2)
        caught.append(msg)
    x0_table = pd.DataFrame(x0_rows, columns=["segment", "state", "value", "stderr", "determined", "fixed", "unit"])
    return CompatibilityResult(
        table=table, residuals=stats, corrected=corrected, initial_states=x0_table,
        segments=[(sg.t_start, sg.t_end) for sg in problem.segments], time=time, measured=meas_sig,
        reconstructed=recon, warnings=tuple(dict.fromkeys(caught)), skipped=skipped, info=info)


__all__ = ["reconstruct", "correct_flight", "known_parameters"]
