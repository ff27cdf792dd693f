"""Output-error estimation of instrument errors by kinematic reconstruction.

The kinematic equations (:mod:`fdtool.kinematics.equations`) are integrated per
segment, driven by the measured specific forces and body rates corrected by bias
parameters; the reconstructed V, α, β (at the pitot and the vanes, i.e. with the
lever arms of the aircraft config), φ, θ, ψ, h and inertial velocity are compared
with the measured ones through scale-factor / bias (and optional delay and wind)
parameters.  The parameters and the per-segment initial states are found by
Levenberg–Marquardt–damped Gauss–Newton on the output-error cost with the
measurement-noise covariance R (diagonal) re-estimated every iteration, the
maximum-likelihood estimator with unknown R (Klein & Morelli 2006 §6.2;
Jategaonkar 2015 Ch. 4 and 10; SIDPAC ``dcmp`` / ``oe``).

Standard errors: the Cramér–Rao bound ``M⁻¹`` (``stderr_conventional``) and the
coloured-residual correction ``M⁻¹ [Σᵢ Σⱼ Sᵢᵀ R⁻¹ R̂ᵥᵥ(i−j) R⁻¹ Sⱼ] M⁻¹`` (Morelli &
Klein 1997) with the residual auto- and cross-correlations estimated per segment,
truncated where they die out and tapered (Bartlett) so that the estimate stays
positive.  With white residuals the two agree; real flight residuals are
coloured (turbulence, unmodelled sensor dynamics), where the CRB is optimistic
by factors of 2–5, so ``cov_type = "colored"`` (the default) reports the
corrected one.  Output error also treats the measured rates and accelerations as
exact; their noise integrates into random walks of the reconstructed attitude and
velocity that the fit absorbs into the biases (where no residual-based correction
can see it), so the covariance of that effect, found by propagating white noise of
the level measured on each input (:mod:`fdtool.kinematics.covariance`), is added to
``stderr`` (not to ``stderr_conventional``).  On simulated flights this brings the
95 % intervals from about 65 % to 95 % coverage.

Parameters the data cannot determine are found from the eigen-decomposition of
the normalised information matrix (near-singular directions) and from standard
errors too large to mean anything; they are fixed at their nominal value, the fit
is repeated, and they are reported with ``determined = False`` and ``value = NaN``.

This module holds the driver :func:`reconstruct`; the set-up of the problem is in
:mod:`fdtool.kinematics.compat_setup`, the model in :mod:`fdtool.kinematics.compat_model`,
the fit in :mod:`fdtool.kinematics.compat_fit` and :func:`correct_flight` in
:mod:`fdtool.kinematics.correct`.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Sequence

import numpy as np
import pandas as pd

from ..aircraft import AircraftConfig
from ..errors import ConfigError, DataQualityWarning, EstimationError, IdentifiabilityWarning
from ..flight import FlightData
from ..settings import CompatSettings
from .compat_fit import _fit, _undetermined
from .compat_model import _Model
from .compat_setup import (_DEG, _OUT_UNIT, _STATE_UNIT, AIR, ATT, INPUTS, STATES, VEL, _choose_outputs,
                           _initial_state, _Param, _requested, _segments, _spec, known_parameters)
from .correct import correct_flight
from .result import TABLE_COLUMNS, CompatibilityResult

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
        Without ``V alpha beta`` but with ``vn ve vd`` the fit uses the inertial velocity and
        :func:`fdtool.kinematics.airdata.airdata_from_inertial` supplies V, α, β.
    aircraft : AircraftConfig or None
        Sensor positions (``sensors.alpha_vane``, ``beta_vane``, ``pitot``, ``accelerometer``)
        relative to the CG, m; None takes every sensor at the CG.
    settings : CompatSettings, optional
        Parameters to estimate, iteration limits, wind, delays, confidence, covariance type.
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
    from statistics import NormalDist

    settings = settings or CompatSettings()
    if settings.cov_type not in ("colored", "conventional"):
        raise ConfigError(f"compat.cov_type = {settings.cov_type!r}: use 'colored' or 'conventional'")
    if not 0.5 <= settings.confidence < 1.0:
        raise ConfigError(f"compat.confidence = {settings.confidence!r}: must be in [0.5, 1)")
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
    caught: list[str] = []
    g_read = float(np.linalg.norm([np.median(flight.values(c)) for c in ("ax", "ay", "az")]))
    if not 4.0 < g_read < 20.0:
        # in steady flight the accelerometers read about 1 g; far from it the unit or sign is wrong
        msg = (f"compat: accelerometers of flight {flight.flight_id!r} read a median |a| of {g_read:.3g} m/s^2, "
               f"expected about 9.8 (is ax/ay/az specific force in m/s^2, not g?)")
        warnings.warn(msg, DataQualityWarning, stacklevel=2)
        caught.append(msg)
    skipped: list[tuple[str, str]] = []
    outputs, mode = _choose_outputs(flight, settings, skipped)
    for c in ("phi", "theta", "psi", "h"):
        if c not in flight:
            skipped.append((f"{c} reconstruction", f"no channel {c!r} in the flight"))
    if mode == "inertial":
        skipped.append(("air-data calibration (V, alpha, beta scale/bias)",
                        "no air-data channels; V, alpha, beta reconstructed from inertial velocity and wind"))
    for c in outputs:
        x = flight.values(c)
        x = x[np.isfinite(x)]
        held = float(np.mean(np.diff(x) == 0.0)) if x.size > 2 else 0.0
        if held > 0.5:
            # a channel logged slower than the analysis rate (or frozen) is sample-and-hold
            # stairs after resampling: its residuals are coloured and its weight small
            msg = (f"compat: channel {c!r} of flight {flight.flight_id!r} repeats the previous sample "
                   f"{100 * held:.0f} % of the time (logged slower than {1 / flight.dt:.3g} Hz, or frozen)")
            warnings.warn(msg, DataQualityWarning, stacklevel=2)
            caught.append(msg)
    segs = _segments(flight, segments)
    V_ref = float(np.nanmedian(flight.values("V"))) if "V" in flight else 50.0
    if aircraft is not None:
        for sname, what in (("alpha_vane", "alpha"), ("beta_vane", "beta"), ("pitot", "V")):
            if what in outputs and sname not in aircraft.sensors:
                skipped.append((f"{sname} lever arm", f"no [sensors.{sname}] position in aircraft config "
                                                      f"{aircraft.name!r}; sensor taken at the CG"))
    else:
        skipped.append(("sensor lever arms", "no aircraft config; all sensors taken at the CG"))

    wanted = _requested(outputs, mode, settings, skipped, flight)
    params = [_spec(n, V_ref) for n in wanted]
    x0_guess = []
    for s, (i0, i1, _, _) in enumerate(segs):
        g = _initial_state(flight, i0, mode)
        x0_guess.append(g)
        for st in STATES:
            if st == "h" and "h" not in outputs:
                continue
            if st == "psi" and not ("psi" in outputs or mode == "inertial" or "vn" in outputs):
                continue  # heading does not affect any output
            stp = {"m/s": 1e-4, "rad": 1e-6, "m": 1e-3}[_STATE_UNIT[st]]
            lim = {"m/s": 0.5 * V_ref, "rad": 30 * _DEG, "m": 1e4}[_STATE_UNIT[st]]
            params.append(_Param(f"{st}0[{s}]", "x0", st, g[st], stp, lim, _STATE_UNIT[st], s))

    model = _Model(flight, aircraft, outputs, params, segs)
    th = np.array([p.nominal for p in params], dtype=float)
    for s, g in enumerate(x0_guess):  # x0 params that are fixed still need their guess
        for k, st in enumerate(STATES):
            j = model.idx.get(f"{st}0[{s}]")
            if j is not None:
                th[j] = g[st]
    mask = [np.isfinite(model.Z[i0:i1]) for (i0, i1, _, _) in segs]
    model.Z = np.where(np.isfinite(model.Z), model.Z, 0.0)
    nobs = np.array([sum(int(mk[:, k].sum()) for mk in mask) for k in range(len(outputs))])
    if np.any(nobs < 10):
        bad = [outputs[k] for k in np.flatnonzero(nobs < 10)]
        raise EstimationError(f"compat: output channel(s) {', '.join(bad)} of flight {flight.flight_id!r} "
                              f"have fewer than 10 finite samples in the segments")

    undetermined: dict[int, str] = {}
    free = list(range(len(params)))
    result = None
    for _round in range(len(params) + 1):
        with warnings.catch_warnings(record=True) as wlist:
            warnings.simplefilter("always")
            fit = _fit(model, th.copy(), free, mask, settings)
        th = fit["theta"]
        new = _undetermined(model, fit, free, settings.cov_type)
        result = fit
        if not new or len(free) <= 1:
            break
        for j, why in new.items():
            undetermined[j] = why
            if params[j].kind != "x0":
                th[j] = params[j].nominal
        free = [j for j in free if j not in undetermined]
    for w in wlist:  # only the final fit's warnings matter
        caught.append(str(w.message))
        warnings.warn(w.message, w.category, stacklevel=2)
    th, info = result["theta"], result["info"]
    cov_c, cov_w = result["cov_colored"], result["cov_crb"]
    cov = (cov_c if settings.cov_type == "colored" else cov_w) + result["cov_input"]
    z = NormalDist().inv_cdf(0.5 + settings.confidence / 2.0)

    rows = []
    x0_rows = []
    unapplied: set[str] = set()
    fpos = {j: i for i, j in enumerate(free)}
    for j, p in enumerate(params):
        if j in undetermined:
            val = se = se_w = float("nan")
            det = False
            note = undetermined[j]
        else:
            val = float(th[j])
            se = float(math.sqrt(max(cov[fpos[j], fpos[j]], 0.0)))
            se_w = float(math.sqrt(max(cov_w[fpos[j], fpos[j]], 0.0)))
            det = True
            note = ""
        if p.kind == "x0":
            x0_rows.append({"segment": p.segment, "state": p.channel, "value": val, "stderr": se,
                            "determined": det, "unit": p.unit})
            continue
        sig = bool(det and abs(val - p.nominal) > z * se)
        if det and not sig and settings.apply_significant_only and p.kind != "wind":  # instrument errors only
            note = "not applied: not significant (compat.apply_significant_only)"
            unapplied.add(p.name)
        rows.append({"parameter": p.name, "value": val, "stderr": se,
                     "ci_low": val - z * se if det else float("nan"), "ci_high": val + z * se if det else float("nan"),
                     "significant": sig, "determined": det, "nominal": p.nominal, "stderr_conventional": se_w,
                     "unit": p.unit, "note": note})
        if not det:
            warnings.warn(f"compat: parameter {p.name} is not determined by flight {flight.flight_id!r} ({note})",
                          IdentifiabilityWarning, stacklevel=2)
            caught.append(f"compat: parameter {p.name} is not determined by flight {flight.flight_id!r} ({note})")
    table = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
    x0_table = pd.DataFrame(x0_rows, columns=["segment", "state", "value", "stderr", "determined", "unit"])

    # residuals and signals for plots
    Y = model.predict(th)
    E = model.residuals(Y)
    resid = {}
    meas, recon = {}, {}
    for k, c in enumerate(outputs):
        e = np.concatenate([ee[mk[:, k], k] for ee, mk in zip(E, mask)])
        resid[c] = {"rms": float(np.sqrt(np.mean(e ** 2))), "mean": float(np.mean(e)), "std": float(np.std(e)),
                    "n": int(e.size), "unit": _OUT_UNIT[c]}
        meas[c] = np.concatenate([np.where(mk[:, k], model.Z[i0:i1, k], np.nan)
                                  for mk, (i0, i1, _, _) in zip(mask, segs)])
        recon[c] = np.concatenate([y[:, k] for y in Y])
    time = np.concatenate([model.t[i0:i1] for (i0, i1, _, _) in segs])

    est = {p.name: float(th[j]) for j, p in enumerate(params)
           if j not in undetermined and p.kind != "x0" and p.name not in unapplied}
    need_air = any(c not in flight for c in AIR) and all(c in flight for c in VEL + ATT)
    corrected = correct_flight(flight, est, aircraft, model.pqr_dot, step_params={
        "mode": mode, "segments": [[a, b] for (_, _, a, b) in segs], "not_applied": sorted(unapplied),
        "airdata_from_inertial": [c for c in AIR if c not in flight] if need_air else []})
    info.update({"mode": mode, "outputs": outputs, "inputs": list(INPUTS), "cov_type": settings.cov_type,
                 "confidence": settings.confidence, "lever_arms_m": {
                     "alpha_vane": model.r_alpha.tolist(), "beta_vane": model.r_beta.tolist(),
                     "pitot": model.r_pitot.tolist(), "accelerometer": model.r_acc.tolist()}})
    if need_air:
        # no vanes (or no pitot): the missing air data come from inertial velocity, attitude and wind
        from .airdata import airdata_from_inertial

        if "wind_n" in est:  # the output-error fit estimated the wind already
            ad = airdata_from_inertial(corrected, confidence=settings.confidence,
                                       wind=(est["wind_n"], est["wind_e"], est.get("wind_d", 0.0)),
                                       wind_source="output-error fit")
        else:
            # the direct wind-triangle / zero-sideslip estimate (no integration) replaces an
            # output-error wind the data could not determine
            ad = airdata_from_inertial(corrected, confidence=settings.confidence)
            new_rows = ad.rows()
            names = {r["parameter"] for r in new_rows}
            rows = [r for r in rows if r["parameter"] not in names] + new_rows
            table = pd.DataFrame(rows, columns=list(TABLE_COLUMNS))
        corrected = ad.flight
        info["wind"] = ad.to_dict()
        caught.extend(ad.warnings)
    return CompatibilityResult(
        table=table, residuals=resid, corrected=corrected, initial_states=x0_table,
        segments=[(a, b) for (_, _, a, b) in segs], time=time, measured=meas, reconstructed=recon,
        warnings=tuple(dict.fromkeys(caught)), skipped=skipped, info=info)


__all__ = ["reconstruct", "correct_flight", "known_parameters"]
