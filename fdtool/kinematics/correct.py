"""Removal of estimated instrument errors from a flight (:func:`correct_flight`).

One job: apply scale factors, biases and delays, and move the air data and
specific forces from the sensor positions to the CG.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..aircraft import AircraftConfig
from ..flight import FlightData, ProcessingStep
from . import equations as eq
from .parameters import AIR, ATT, split_segment
from .sensors import accelerometer_position, sensor_position, smoothed_derivative


def per_sample(est: dict[str, float], name: str, default: float, t: np.ndarray,
               segments: list[list[float]] | None) -> np.ndarray | float:
    """Value of parameter ``name`` at every sample: shared, or per segment (``name[s]``) inside segment s.

    Outside every segment a per-segment parameter takes the mean of its segments' values.
    """
    if name in est:
        return est[name]
    vals = {seg: v for n, v in est.items() for base, seg in [split_segment(n)] if base == name and seg >= 0}
    if not vals or not segments:
        return default
    out = np.full(t.size, float(np.mean(list(vals.values()))))
    for seg, v in vals.items():
        a, b = segments[seg]
        out[(t >= a - 1e-9) & (t <= b + 1e-9)] = v
    return out


def correct_flight(flight: FlightData, est: dict[str, float], aircraft: AircraftConfig | None,
                   pqr_dot: np.ndarray | None = None, step_params: dict[str, Any] | None = None,
                   segments: list[list[float]] | None = None) -> FlightData:
    """Remove estimated instrument errors from a flight.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (SI).
    est : dict of str to float
        Parameter values (SI) by name (``q_bias``, ``alpha_scale``...); absent ones are nominal.
    aircraft : AircraftConfig or None
        Sensor positions; V, α, β are moved from the pitot / vanes to the CG, and
        ``ax ay az`` from the accelerometer to the CG, when positions are configured.
    pqr_dot : array (3, n), optional
        Angular accelerations, rad/s² (smoothed derivative of the rates by default).
    step_params : dict, optional
        Extra entries of the ``compat`` processing step.
    segments : list of [t_start, t_end], optional
        Segment time ranges (s) of per-segment parameters (``q_bias[1]`` applies inside
        segment 1; outside all segments the mean over the segments is applied).

    Returns
    -------
    FlightData
        Same channel names, errors removed: ``(x − bias) / scale`` (scale 1 unless estimated),
        delayed air data advanced by their delay.  A ``compat`` processing step records the
        values applied and whether ``accelerometer_to_cg`` / ``vanes_to_cg`` were done.
    """
    t = flight.time
    dt = flight.dt
    new: dict[str, np.ndarray] = {}

    def val(name: str, default: float) -> np.ndarray | float:
        return per_sample(est, name, default, t, segments)

    for c in ("p", "q", "r", "ax", "ay", "az"):
        if c in flight:
            new[c] = (flight.values(c) - val(f"{c}_bias", 0.0)) / val(f"{c}_scale", 1.0)
    for c in AIR + ATT:
        if c in flight:
            x = (flight.values(c) - val(f"{c}_bias", 0.0)) / val(f"{c}_scale", 1.0)
            tau = float(np.mean(val(f"{c}_delay", 0.0)))
            if tau:
                x = np.interp(t + tau, t, x)
            new[c] = x

    vanes_done = acc_done = False
    if all(c in new for c in ("p", "q", "r")):
        w = np.stack([new["p"], new["q"], new["r"]])
        ra, rb, rp = (sensor_position(aircraft, n) for n in ("alpha_vane", "beta_vane", "pitot"))
        have = [c for c in ("alpha", "beta") if c in new]
        if "V" in new and have and (np.any(ra) or np.any(rb) or np.any(rp)):
            # the CG air data that the pitot and vanes would read as measured: fixed-point
            # iteration in air-data space (the lever-arm terms are small, it converges in a few
            # steps); a missing angle is taken as zero for the velocity and not written back
            V = new["V"]
            a = new.get("alpha", np.zeros_like(V))
            b = new.get("beta", np.zeros_like(V))
            Vc, ac, bc = V.copy(), a.copy(), b.copy()
            for _ in range(5):
                Vs, As, Bs = eq.vane_angles(eq.body_velocity(Vc, ac, bc), w, ra, rb, rp)
                Vc, ac, bc = Vc + (V - Vs), ac + (a - As), bc + (b - Bs)
            new["V"] = Vc
            if "alpha" in new:
                new["alpha"] = ac
            if "beta" in new:
                new["beta"] = bc
            vanes_done = True
        ra_acc = accelerometer_position(aircraft)
        if all(c in new for c in ("ax", "ay", "az")) and np.any(ra_acc):
            wd = pqr_dot if pqr_dot is not None else np.stack([smoothed_derivative(x, dt) for x in w])
            a = eq.accel_to_cg(np.stack([new["ax"], new["ay"], new["az"]]), w, wd, ra_acc)
            new["ax"], new["ay"], new["az"] = a
            acc_done = True
    chans = [flight[c].replace(values=v) for c, v in new.items()]
    # later stages read these flags so that lever arms are not corrected twice
    params = {"applied": dict(est), "accelerometer_to_cg": acc_done, "vanes_to_cg": vanes_done}
    params.update(step_params or {})
    return flight.with_channels(chans, ProcessingStep("compat", params))
