"""The verdict on a flight and on each of its models: ``accepted``, ``review`` or ``rejected``.

Every problem the rules find is a :class:`Finding` with a severity:

- ``error``: the result must not be used (the flight's data are physically implausible, the
  aircraft departed from the flight condition during a maneuver, a fit explains almost nothing);
- ``caution``: an engineer has to look before signing (a poor or structured fit, the two methods
  disagree, a primary derivative is poorly determined, an axis was flown but not identified,
  the maneuvers span different flight conditions, the compatibility corrections were refused);
- ``note``: worth knowing, no action needed (an axis that was not logged, a secondary derivative
  that is poorly determined, every other warning of a stage).

A model's verdict is ``rejected`` with an error, ``review`` with a caution, ``accepted``
otherwise; a flight-wide error rejects every model.  The flight's verdict is the worst of its
own findings and its models' verdicts.  The rules and their limits (the constants below) are
documented in ``docs/report.md``; each has a test in ``tests/core/test_verdict.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .vocabulary import AXES, AXIS_COEFFICIENTS, AXIS_CONTROLS, POOR_R2

#: verdicts, best first
VERDICTS: tuple[str, ...] = ("accepted", "review", "rejected")
#: severities, least first; the verdict each one leads to
SEVERITIES: dict[str, str] = {"note": "accepted", "caution": "review", "error": "rejected"}

#: R² below which a fit explains almost nothing: rejected (below :data:`~fdtool.vocabulary.POOR_R2`: review)
REJECT_R2 = 0.2
#: fraction of residual autocorrelation lags (0.2-1 s, :mod:`fdtool.estimation.diagnostics`) outside the
#: 95 % bounds above which the residuals are structured (white: about 0.05; the sample flights' fits
#: 0.02-0.08 (F-4, B-747) and 0.18-0.26 (Aerosonde multisine, turbulence), their body-axis CX fits 0.73 and 0.91)
NONWHITE_FRACTION = 0.3
#: relative standard error above which a derivative is poorly determined (a caution for a primary
#: derivative, :data:`PRIMARY`; a note for the others, which are often near zero)
WIDE_REL_STDERR = 0.3
#: the derivatives each model exists for: damping, stiffness and control power
PRIMARY: dict[str, tuple[str, ...]] = {
    "Cm": ("alpha", "q", "de"), "CZ": ("alpha",), "CL": ("alpha",), "CX": ("alpha",), "CD": ("alpha",),
    "CY": ("beta",), "Cl": ("beta", "p", "da"), "Cn": ("beta", "r", "dr"),
}
#: physically implausible values during a maneuver (the data, not the aircraft, are wrong)
MAX_SPECIFIC_FORCE = 15 * 9.80665  # m/s²
MAX_RATE = 10.0  # rad/s
MAX_FLOW_ANGLE = 1.2  # rad (69 deg), |alpha| and |beta|
MIN_ALTITUDE = -500.0  # m: below any runway on Earth
#: departure during a maneuver: bank beyond this (rad), or airspeed changing by more than this fraction
DEPARTED_BANK = math.radians(120.0)
DEPARTED_DV = 0.35
#: envelope: the maneuvers' mean airspeeds spread by more than this fraction of their median, or their
#: mean altitudes by more than :data:`ENVELOPE_DH` m, or differ from the config's [flight_condition]
#: airspeed by more than :data:`ENVELOPE_DV`: one linear model across different conditions
ENVELOPE_DV = 0.2
ENVELOPE_DH = 1500.0
#: words of a stage's warning that say the simulated or flown aircraft left its flight condition
DEPARTURE_WORDS = ("departed", "left its flight condition", "departure")


@dataclass(frozen=True)
class Finding:
    """One thing a rule found.

    Attributes
    ----------
    rule : str
        The rule (``implausible-data``, ``departed``, ``out-of-envelope``, ``compat-refused``,
        ``axis-unexcited``, ``axis-not-logged``, ``poor-fit``, ``non-white-residuals``,
        ``methods-disagree``, ``wide-interval``, ``stage-warning``, ``no-usable-maneuver``).
    severity : str
        ``error``, ``caution`` or ``note``.
    scope : str
        ``"flight"``, or the model and method (``"Cm (ee)"``).
    message : str
        What was found, with the numbers.
    remedy : str
        What would change it ("" when nothing simple would).
    """

    rule: str
    severity: str
    scope: str
    message: str
    remedy: str = ""

    def to_dict(self) -> dict[str, str]:
        return {"rule": self.rule, "severity": self.severity, "scope": self.scope, "message": self.message,
                "remedy": self.remedy}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Finding":
        return cls(str(d.get("rule", "")), str(d.get("severity", "note")), str(d.get("scope", "flight")),
                   str(d.get("message", "")), str(d.get("remedy", "")))


@dataclass(frozen=True)
class Verdict:
    """The verdict on one flight.

    Attributes
    ----------
    verdict : str
        The flight's: ``accepted``, ``review`` or ``rejected``.
    models : mapping
        ``"Cm (ee)"`` -> verdict.
    findings : tuple of Finding
        Everything the rules found, errors first.
    axes : mapping
        ``"longitudinal"`` / ``"lateral"`` -> one sentence: what was identified, or why not.
    """

    verdict: str
    models: Mapping[str, str] = field(default_factory=dict)
    findings: tuple[Finding, ...] = ()
    axes: Mapping[str, str] = field(default_factory=dict)

    def of(self, scope: str) -> list[Finding]:
        """The findings of one scope (``"flight"`` or ``"Cm (ee)"``)."""
        return [f for f in self.findings if f.scope == scope]

    def counts(self) -> dict[str, int]:
        """Findings per severity."""
        return {s: sum(f.severity == s for f in self.findings) for s in ("error", "caution", "note")}

    def to_dict(self) -> dict[str, Any]:
        return {"verdict": self.verdict, "models": dict(self.models), "axes": dict(self.axes),
                "counts": self.counts(), "findings": [f.to_dict() for f in self.findings]}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None) -> "Verdict | None":
        if not isinstance(d, Mapping) or "verdict" not in d:
            return None
        return cls(str(d["verdict"]), dict(d.get("models", {})),
                   tuple(Finding.from_dict(f) for f in d.get("findings", ()) if isinstance(f, Mapping)),
                   dict(d.get("axes", {})))


def failure_verdict(error_type: str, error: str) -> Verdict | None:
    """The verdict of a flight that failed because the data hold nothing to identify.

    A flight whose maneuvers were all rated poor (``NoUsableManeuverError``: a multicopter, a
    vehicle on the ground, a log without deliberate inputs) is analysed as far as it can be, and
    the answer to "what can this flight support?" is a verdict, not only an error: ``rejected``
    with the rule ``no-usable-maneuver`` naming why and what would admit maneuvers.  Other
    failures (unreadable input, bad config, a bug) carry no verdict: the flight was not judged.

    Parameters
    ----------
    error_type : str
        Class name of the error the flight failed with.
    error : str
        Its one-line message.

    Returns
    -------
    Verdict or None
    """
    if error_type != "NoUsableManeuverError":
        return None
    remedy = "give maneuvers with --segment START:END, or check the [maneuvers] settings and the controls' mapping"
    sentence = "not identified: no usable maneuver"
    return Verdict("rejected", {}, (Finding("no-usable-maneuver", "error", "flight", error, remedy),),
                   {"longitudinal": sentence, "lateral": sentence})


def worst(verdicts: Iterable[str]) -> str:
    """The worst of some verdicts (``accepted`` for none)."""
    return max(verdicts, key=VERDICTS.index, default="accepted")


def model_key(result: Any) -> str:
    """``"Cm (ee)"``: how findings and verdicts name a model fitted by a method."""
    return f"{result.model} ({result.method})"


# -- the rules ----------------------------------------------------------------------------------

def _mask(t: np.ndarray, segments: Sequence[Any]) -> list[slice]:
    return [slice(int(np.searchsorted(t, s.t_start, "left")), int(np.searchsorted(t, s.t_end, "right")))
            for s in segments]


def flight_findings(flight: Any, aircraft: Any, used: Sequence[Any]) -> list[Finding]:
    """Implausible data, departure and envelope, over the maneuvers used (the data the models see;
    a log's take-off, landing and ground time are not judged)."""
    out: list[Finding] = []
    if flight is None or not used:
        return out
    t = flight.time
    sl = _mask(t, used)
    limits = [(("ax", "ay", "az"), MAX_SPECIFIC_FORCE, "specific force", "m/s²", 1.0),
              (("p", "q", "r"), MAX_RATE, "angular rate", "rad/s", 1.0),
              (("alpha", "beta"), MAX_FLOW_ANGLE, "flow angle", "deg", 180 / math.pi)]
    for names, lim, what, unit, k in limits:
        for n in names:
            if n not in flight:
                continue
            v = flight.values(n)
            peak = max((float(np.nanmax(np.abs(v[s]))) for s in sl if v[s].size), default=0.0)
            if not math.isfinite(peak) or peak > lim:
                out.append(Finding("implausible-data", "error", "flight",
                                   f"{n} reaches {peak * k:.4g} {unit} during the maneuvers, beyond the plausible "
                                   f"{lim * k:.4g} {unit} of a {what}",
                                   "check the channel's mapping (unit, scale, sign) in the aircraft config"))
    if "h" in flight:
        h = flight.values("h")
        low = min((float(np.nanmin(h[s])) for s in sl if h[s].size), default=0.0)
        if low < MIN_ALTITUDE:
            out.append(Finding("implausible-data", "error", "flight",
                               f"altitude h reaches {low:.4g} m during the maneuvers (below {MIN_ALTITUDE:g} m)",
                               "check the altitude channel's mapping; a simulated flight that ends below ground "
                               "has departed"))
    if "V" in flight:
        V = flight.values("V")
        vmin = min((float(np.nanmin(V[s])) for s in sl if V[s].size), default=1.0)
        if vmin <= 0:
            out.append(Finding("implausible-data", "error", "flight",
                               f"airspeed V reaches {vmin:.4g} m/s during the maneuvers",
                               "check the airspeed channel (units, mapping) or the maneuver ranges"))
    # departure: bank beyond any identification maneuver, or the airspeed lost or gained
    for seg, s in zip(used, sl):
        where = f"maneuver {seg.t_start:.1f}-{seg.t_end:.1f} s"
        if "phi" in flight:
            phi = flight.values("phi")[s]
            if phi.size and float(np.nanmax(np.abs(phi))) > DEPARTED_BANK:
                out.append(Finding("departed", "error", "flight",
                                   f"bank angle reaches {math.degrees(float(np.nanmax(np.abs(phi)))):.4g} deg in {where}",
                                   "the aircraft left its flight condition: fit the maneuvers before the departure "
                                   "(--segment START:END)"))
                break
        if "V" in flight:
            v = flight.values("V")[s]
            if v.size > 1 and abs(v[0]) > 0:
                dv = float(np.nanmax(np.abs(v - v[0]))) / abs(float(v[0]))
                if dv > DEPARTED_DV:
                    out.append(Finding("departed", "error", "flight",
                                       f"airspeed changes by {dv:.0%} in {where} (more than {DEPARTED_DV:.0%})",
                                       "fit the maneuvers before the departure (--segment START:END)"))
                    break
    # envelope: one linear model across different conditions
    if "V" in flight:
        V = flight.values("V")
        means = np.array([float(np.nanmean(V[s])) for s in sl if V[s].size])
        if means.size:
            med = float(np.median(means))
            if means.size > 1 and med > 0 and (means.max() - means.min()) / med > ENVELOPE_DV:
                out.append(Finding("out-of-envelope", "caution", "flight",
                                   f"the maneuvers' mean airspeeds span {means.min():.4g}-{means.max():.4g} m/s "
                                   f"(more than {ENVELOPE_DV:.0%} of {med:.4g} m/s): one linear model across "
                                   f"flight conditions", "fit each condition apart (--segment, or one log each)"))
            ref = (getattr(aircraft, "flight_condition", None) or {}).get("V_mps")
            if ref and abs(med - float(ref)) / float(ref) > ENVELOPE_DV:
                out.append(Finding("out-of-envelope", "caution", "flight",
                                   f"the maneuvers were flown at {med:.4g} m/s, {abs(med / float(ref) - 1):.0%} "
                                   f"from the config's flight condition ({float(ref):.4g} m/s)",
                                   "check [flight_condition] V_mps of the aircraft config"))
    if "h" in flight:
        h = flight.values("h")
        means = np.array([float(np.nanmean(h[s])) for s in sl if h[s].size])
        if means.size > 1 and means.max() - means.min() > ENVELOPE_DH:
            out.append(Finding("out-of-envelope", "caution", "flight",
                               f"the maneuvers' mean altitudes span {means.min():.5g}-{means.max():.5g} m (more than "
                               f"{ENVELOPE_DH:g} m)", "fit each condition apart"))
    return out


def poor_reason(seg: Any, settings: Any = None) -> tuple[str, str]:
    """Why a maneuver was rated poor, and the setting or segment that would admit it.

    Returns
    -------
    (str, str)
        The failed criteria with their numbers; the ``--set`` / ``--segment`` options that
        would admit it.
    """
    ev = getattr(seg, "evidence", None) or {}
    crit = ev.get("criteria") or {}
    ms = getattr(settings, "maneuvers", None)

    def setting(name: str, default: Any) -> Any:
        return getattr(ms, name, default) if ms is not None else default

    reasons, fixes = [], []
    if crit.get("snr_usable") is False:
        thr = setting("snr_usable", float("nan"))
        snr = float(ev.get("response_snr", seg.snr))
        reasons.append(f"response SNR {snr:.3g} below maneuvers.snr_usable = {thr:g}")
        fixes.append(f"--set maneuvers.snr_usable={math.floor(snr * 10) / 10:g}")
    if crit.get("controls_moved") is False:
        reasons.append("no control of the axis moved beyond the noise")
    if crit.get("corr_below_threshold") is False:
        thr = setting("corr_threshold", float("nan"))
        pair = ev.get("most_correlated")
        if isinstance(pair, (list, tuple)):
            pair = "/".join(map(str, pair))
        pair_s = f" ({str(pair).replace('/', ' / ')})" if pair else ""
        reasons.append(f"regressors correlated{pair_s}: |r| = {seg.max_corr:.3g} at or above "
                       f"maneuvers.corr_threshold = {thr:g}")
        fixes.append(f"--set maneuvers.corr_threshold={math.ceil(seg.max_corr * 100 + 0.5) / 100:g}")
    if crit.get("cond_usable") is False:
        thr = setting("cond_usable", float("nan"))
        reasons.append(f"condition number {seg.condition_number:.3g} above maneuvers.cond_usable = {thr:g}")
        if math.isfinite(seg.condition_number):
            fixes.append(f"--set maneuvers.cond_usable={math.ceil(seg.condition_number)}")
    if crit.get("band_power") is False:
        thr = setting("power_threshold", float("nan"))
        frac = float(ev.get("band_fraction", float("nan")))
        reasons.append(f"{frac:.0%} of the input power in the band {ev.get('band_hz', '')} Hz, below "
                       f"maneuvers.power_threshold = {thr:g}")
        if math.isfinite(frac):
            fixes.append(f"--set maneuvers.power_threshold={math.floor(frac * 100) / 100:g}")
    if not reasons:
        reasons.append("rated poor")
    fixes.append(f"--segment {seg.t_start:.2f}:{seg.t_end:.2f} (fitted as given, replaces detection)")
    return "; ".join(reasons), " or ".join(fixes)


def axis_findings(flight: Any, segments: Sequence[Any], used: Sequence[Any], results: Sequence[Any],
                  settings: Any, estimated: bool) -> tuple[list[Finding], dict[str, str]]:
    """Per axis: what was identified, or why not (not logged, not flown, every maneuver poor)."""
    out: list[Finding] = []
    axes: dict[str, str] = {}
    for axis in AXES:
        models = [r for r in results if r.model in AXIS_COEFFICIENTS[axis]]
        if models:
            names = sorted({r.model for r in models}, key=[r.model for r in models].index)
            n = sum(1 for s in used if s.axis == axis)
            axes[axis] = f"identified: {', '.join(names)} from {n} maneuver(s)"
            continue
        controls = AXIS_CONTROLS[axis]
        flown = [s for s in segments if s.axis == axis]
        manual = [s for s in used if not s.axis]
        if flight is not None and not any(c in flight for c in controls):
            msg = f"not identified: no {'/'.join(controls)} channel logged"
            out.append(Finding("axis-not-logged", "note", "flight", f"{axis} axis {msg}",
                               f"map the {axis} controls under [channels] of the aircraft config if they were logged"))
        elif manual and not flown:
            msg = "not identified: the manual segments given did not excite it"
            out.append(Finding("axis-unexcited", "caution", "flight", f"{axis} axis {msg}",
                               "give segments with that axis's inputs (--segment)"))
        elif not flown:
            msg = f"not identified: no {axis} maneuver found (no {'/'.join(controls)} input passed detection)"
            out.append(Finding("axis-unexcited", "caution", "flight", f"{axis} axis {msg}",
                               "fly inputs on that axis, or give their ranges with --segment START:END"))
        elif not any(s.axis == axis for s in used):
            why = [poor_reason(s, settings) for s in flown]
            first = why[0]
            msg = (f"not identified: all {len(flown)} {axis} maneuver(s) rated poor (first: "
                   f"{flown[0].t_start:.1f}-{flown[0].t_end:.1f} s, {first[0]})")
            out.append(Finding("axis-unexcited", "caution", "flight", f"{axis} axis {msg}", first[1]))
        elif not estimated:
            msg = "not estimated (the run stopped before estimation)"
        else:
            msg = "not identified: no model of this axis was fitted (estimation.models)"
            out.append(Finding("axis-unexcited", "caution", "flight", f"{axis} axis {msg}",
                               "add the axis's models to estimation.models"))
        axes[axis] = msg
    return out, axes


def model_findings(result: Any, whiteness: Mapping[str, float] | None = None) -> list[Finding]:
    """Poor fit, structured residuals, disagreement with the other method, poorly determined derivatives.

    ``whiteness`` maps a model name to the fraction of residual lags outside the bounds of its
    time-domain (ee) fit (:func:`fdtool.estimation.diagnostics.residual_whiteness`): a structure the
    model misses is there for either method.
    """
    from .estimation.results import is_bias_parameter

    key = model_key(result)
    out: list[Finding] = []
    r2 = result.fit.get("r2") if result.fit else None
    if r2 is not None and math.isfinite(float(r2)):
        r2 = float(r2)
        if r2 < REJECT_R2:
            out.append(Finding("poor-fit", "error", key, f"R² = {r2:.3g}: the model explains almost none of "
                               f"{result.model} (below {REJECT_R2:g})",
                               "check the output's mapping and the maneuvers; a model with these regressors "
                               "does not describe the data"))
        elif r2 < POOR_R2:
            out.append(Finding("poor-fit", "caution", key, f"R² = {r2:.3g} (below {POOR_R2:g})",
                               "look at the fit figure: missing regressors, turbulence or a wrong output"))
    frac = (whiteness or {}).get(result.model)
    if frac is not None and math.isfinite(frac) and frac > NONWHITE_FRACTION:
        src = "" if result.method == "ee" else " (time-domain residuals of the ee fit of this model)"
        out.append(Finding("non-white-residuals", "caution", key,
                           f"residuals structured{src}: {frac:.0%} of the autocorrelation lags 0.2-1 s outside "
                           f"the 95 % bounds (more than {NONWHITE_FRACTION:.0%})",
                           "the model misses a term (nonlinearity, α̇, u, thrust) or the data carry "
                           "turbulence; see the residual autocorrelation figure"))
    agree = (result.agreement or {}).get("parameters") or {}
    bad = [n for n, a in agree.items() if not a.get("agrees", True)]
    if bad:
        out.append(Finding("methods-disagree", "caution", key,
                           f"{', '.join(bad)} differ between ee and fd beyond their combined interval",
                           "see the agreement table; a difference points at a model-structure or data problem"))
    t = result.table
    prim = PRIMARY.get(result.model, ())
    for i, n in enumerate(t.names):
        if is_bias_parameter(n):
            continue
        v, se = float(t.values[i]), float(t.stderr[i])
        rel = abs(se / v) if v else float("inf")
        if rel > WIDE_REL_STDERR:
            reg = n.split("_", 1)[1] if "_" in n else n
            primary = reg in prim
            out.append(Finding("wide-interval", "caution" if primary else "note", key,
                               f"{n} = {v:.4g} ± {se:.2g} (relative σ {rel:.0%}{', a primary derivative' if primary else ''})",
                               "more or longer maneuvers exciting it; a multistep or multisine input" if primary
                               else ""))
    return out


def truth_findings(truth: Mapping[str, Any] | None, used: Sequence[Any]) -> list[Finding]:
    """A simulated flight's recorded departure (the truth file's ``departure``): an error when it
    happened before the last maneuver used ended (the truth no longer holds for those data), a note after."""
    dep = (truth or {}).get("departure")
    if not isinstance(dep, Mapping) or not dep:
        return []
    t = dep.get("t_s")
    try:
        t = float(t)
    except (TypeError, ValueError):
        t = float("nan")
    end = max((float(s.t_end) for s in used), default=float("inf"))
    def num(k: str) -> str:
        try:
            return f"{float(dep[k]):.4g}"
        except (KeyError, TypeError, ValueError):
            return "?"

    what = dep.get("message") or (f"{dep.get('channel', '')} = {num('value')} at t = {t:.2f} s; trim {num('trim')}, "
                                  f"bound {num('bound')}")
    if not (t >= end):
        return [Finding("departed", "error", "flight", f"the simulated flight left its flight condition during the "
                        f"maneuvers used ({what})", "fit the maneuvers before the departure (--segment START:END), "
                        "or simulate with the autopilot holding trim")]
    return [Finding("departed", "note", "flight", f"the simulated flight left its flight condition after the last "
                    f"maneuver used ({what})")]


def judge(flight: Any, aircraft: Any, segments: Sequence[Any], used: Sequence[Any], results: Sequence[Any],
          warnings: Sequence[str], settings: Any = None, estimated: bool = True,
          truth: Mapping[str, Any] | None = None) -> Verdict:
    """The verdict on one analysed flight (every rule of this module).

    Parameters
    ----------
    flight : FlightData
        The analysed (uniform, canonical) flight.
    aircraft : AircraftConfig
    segments, used : sequence of Segment
        Every maneuver, and those handed to estimation.
    results : sequence of EstimationResult
    warnings : sequence of str
        The stages' warnings (a departure or refused correction among them becomes a finding;
        every other one a note).
    settings : Settings, optional
        For the thresholds named in the remedies.
    estimated : bool
        The run went through estimation.
    truth : mapping, optional
        A simulated flight's truth file (its ``departure``, :func:`truth_findings`).

    Returns
    -------
    Verdict
    """
    from .estimation.diagnostics import residual_whiteness

    found = flight_findings(flight, aircraft, used) + truth_findings(truth, used)
    for w in warnings:
        low = w.lower()
        if any(k in low for k in DEPARTURE_WORDS):
            found.append(Finding("departed", "error", "flight", w, "fit the maneuvers before the departure"))
        elif "corrections not applied" in low:
            found.append(Finding("compat-refused", "caution", "flight", w,
                                 "check the sensor positions and the air-data channels; compat.json has the fit"))
    axis_f, axes = axis_findings(flight, segments, used, results, settings, estimated)
    found += axis_f
    white: dict[str, float] = {}
    for r in results:
        if r.method != "ee" or r.residuals is None or r.time is None or len(r.time) < 2:
            continue
        dt = float(np.median(np.diff(np.asarray(r.time, dtype=float))))
        if dt > 0:
            white[r.model] = residual_whiteness(r.residuals, list(r.segment_slices), dt).fraction_outside
    models: dict[str, str] = {}
    flight_worst = worst(SEVERITIES[f.severity] for f in found)
    for r in results:
        mf = model_findings(r, white)
        found += mf
        v = worst(SEVERITIES[f.severity] for f in mf)
        models[model_key(r)] = "rejected" if flight_worst == "rejected" else v
    # the stages' other warnings, as notes (the rules above already judged what they say)
    judged = {f.message for f in found}
    for w in warnings:
        if w not in judged:
            found.append(Finding("stage-warning", "note", "flight", w))
    order = {"error": 0, "caution": 1, "note": 2}
    found.sort(key=lambda f: order[f.severity])
    return Verdict(worst([flight_worst, *models.values()]), models, tuple(found), axes)


__all__ = ["DEPARTED_BANK", "DEPARTED_DV", "ENVELOPE_DH", "ENVELOPE_DV", "Finding", "MAX_FLOW_ANGLE", "MAX_RATE",
           "MAX_SPECIFIC_FORCE", "MIN_ALTITUDE", "NONWHITE_FRACTION", "PRIMARY", "REJECT_R2", "SEVERITIES",
           "VERDICTS", "Verdict", "WIDE_REL_STDERR", "axis_findings", "flight_findings", "judge", "model_findings",
           "model_key", "poor_reason", "truth_findings", "worst"]
