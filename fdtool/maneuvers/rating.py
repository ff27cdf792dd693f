"""Rating a segment on its own samples: SNR, regressor correlation, conditioning, band content and
the standard errors an equation-error fit could reach there (:func:`rate_segment`)."""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from ..settings import ManeuverSettings
from ..vocabulary import CONTROLS, Segment
from .axes import PREDICTED_MODELS, AxisSpec
from .features import band_content, condition_number, correlation, correlation_summary, excess_spectrum
from .inputs import classify_input
from .view import FlightView, segment_trim

def airdata(view: FlightView, aircraft: Any, i0: int, i1: int) -> tuple[float, float, dict[str, str]]:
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


def rate_noise(view: FlightView, rate: str, accel: str, fc_hz: float) -> tuple[float, str]:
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
    qbar, V, src = airdata(view, aircraft, i0, i1)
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
            s_qd, srcs["Cm"] = rate_noise(view, "q", "qdot", fcut)
            sig_c["Cm"] = aircraft.Iyy_kgm2 * s_qd / (qbar * S * c)
        if view.has("az"):
            sig_c["CZ"] = aircraft.mass_kg * view.noise("az") / (qbar * S)
            srcs["CZ"] = "channel az"
    else:
        if view.has("p") and view.has("r"):
            s_pd, srcs["Cl"] = rate_noise(view, "p", "pdot", fcut)
            s_rd, srcs["Cn"] = rate_noise(view, "r", "rdot", fcut)
            Ixz = aircraft.Ixz_kgm2
            sig_c["Cl"] = math.hypot(aircraft.Ixx_kgm2 * s_pd, Ixz * s_rd) / (qbar * S * b)
            sig_c["Cn"] = math.hypot(aircraft.Izz_kgm2 * s_rd, Ixz * s_pd) / (qbar * S * b)
    info["sigma_C"] = sig_c
    info["sigma_C_source"] = srcs
    scale = {"p": b / (2 * V), "q": c / (2 * V), "r": b / (2 * V)}
    out: dict[str, float] = {}
    for coef, regs in PREDICTED_MODELS[axis].items():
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


def outside_trim(view: "FlightView", c: str, i0: int, i1: int, trim_s: float) -> float:
    """A control's trim around a segment: the median of the half seconds just before and after it.

    A control is at trim on both sides of its input (a stuck surface or a
    retrim elsewhere in the flight does not matter); the running trim is the
    fallback at the ends of the flight.
    """
    x = view.x(c)
    h = max(2, int(round(0.5 * view.fs)))
    if i0 - h < 0 or i1 + h > x.size:
        return segment_trim(view, c, i0, i1, trim_s)
    return float(np.median(np.concatenate([x[i0 - h:i0], x[i1:i1 + h]])))


def segment_features(view: FlightView, spec: AxisSpec, i0: int, i1: int, s: ManeuverSettings,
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
        tr = outside_trim(view, c, i0, i1, s.trim_s) if c in CONTROLS else segment_trim(view, c, i0, i1, s.trim_s)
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
    f = segment_features(view, spec, i0, i1, s, controls)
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

__all__ = ["airdata", "outside_trim", "predicted_stderr", "rate_segment", "rate_noise", "segment_features"]
