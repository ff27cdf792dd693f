"""``analyse_changes``: detect changes in a flight and model the aircraft before and after them."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import Any, Sequence

import numpy as np

from ..aircraft import AircraftConfig
from ..errors import EstimationError, FdtoolError
from ..estimation import estimate
from ..estimation.api import estimation_ranges
from ..estimation.models import resolve_models
from ..flight import FlightData
from ..settings import EstimationSettings, Settings
from .detect import FlightChange, ModelChange, compare_models, detect_changes, group_by_model, n_tests, per_test_level
from .history import BlendHistory, FailureProbability, blend_flight, failure_probabilities
from .localise import ChangeTime, range_only, scan_change_time
from .maneuver_fits import ManeuverEstimate, fit_maneuvers
from .settings import ChangeSettings
from .surfaces import SPLIT_SURFACES, Asymmetry, find_asymmetries, name_surface


@dataclass(frozen=True)
class DetectedChange:
    """One change of the aircraft found in a flight.

    Attributes
    ----------
    time : ChangeTime
        When (s, with its interval).
    t_alarm : float
        When the sequential test raised it, s.
    surface : str
        ``de_left``, ``de``, ``da``, ``dr``, ``mass``; ``""`` when no surface is implicated.
    how : str
        What happened to it (``"control effectiveness"``, ``"stuck at 2.0 deg ..."``).
    model : str
        Model whose test raised it ("" for an asymmetry alone).
    statistic, threshold : float
        Its statistic (``max z²`` over ``dof`` parameters) and threshold; for an asymmetry
        alone, the largest side difference over ``asymmetry_deg`` and 1.
    dof : int
    p_value : float
        Tail probability of one split (nan for an asymmetry alone).
    parameters : tuple of tuple
        ``(model, parameter, before, after, z)`` of every parameter that moved by 3 σ or
        more, in the changed models, largest first.
    models : tuple of ModelChange
        Every model compared over the maneuvers before and after the change (those whose
        window holds the change time left out), up to the neighbouring changes.
    flight_change : FlightChange or None
        The sequential test's record; None for a change found by a split-surface asymmetry
        alone.
    """

    time: ChangeTime
    t_alarm: float
    surface: str
    how: str
    model: str
    statistic: float
    threshold: float
    dof: int
    p_value: float
    parameters: tuple[tuple[str, str, float, float, float], ...]
    models: tuple[ModelChange, ...]
    flight_change: FlightChange | None

    def changed_models(self) -> list[ModelChange]:
        """The models whose parameters changed significantly."""
        return [m for m in self.models if m.statistic > m.threshold]

    def sentence(self) -> str:
        """``"t = 15.0 ± 0.0 s: de_left stuck at 2.0 deg ...; Cm_alpha -0.39 -> -0.24, ..."``."""
        what = f"{self.surface} {self.how}" if self.surface else self.how
        moved = ", ".join(f"{p} {b:.3g} -> {a:.3g}" for _, p, b, a, _ in self.parameters[:3])
        return (f"t = {self.time.t:.1f} ± {self.time.uncertainty:.1f} s: {what}"
                + (f"; {moved}" if moved else ""))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"t_s": self.time.t, "t_low_s": self.time.low, "t_high_s": self.time.high,
                "time_method": self.time.method, "t_alarm_s": self.t_alarm, "surface": self.surface,
                "how": self.how, "model": self.model, "statistic": self.statistic, "threshold": self.threshold,
                "dof": self.dof, "p_value": self.p_value,
                "parameters": [{"model": m, "parameter": p, "before": b, "after": a, "z": z}
                               for m, p, b, a, z in self.parameters]}


@dataclass(frozen=True)
class ChangeAnalysis:
    """What :func:`analyse_changes` found.

    Attributes
    ----------
    changes : tuple of DetectedChange
        In time order; empty when the flight shows no change.
    before, after : tuple of EstimationResult
        Models of the aircraft before the first change and after the last one (every model
        and method of the estimation settings); ``after`` carries the failed surface's sides
        as separate regressors where they are logged.  Empty when there is no change.
    maneuver_estimates : tuple of ManeuverEstimate
        Every model fitted on every maneuver alone.
    asymmetries : tuple of Asymmetry
        Split surfaces whose sides stopped moving together.
    blend : BlendHistory
        Blended knowledge over the flight (reset at each change for the changed models).
    failure_probability : tuple of FailureProbability
        Per surface over the flight.
    verdict : str
        ``"changed at t = 15.0 ± 0.0 s: ..."`` or ``"no change found ..."``.
    n_tests : int
        Tests made (for the per-test level ``false_alarm / n_tests``).
    settings : ChangeSettings
    warnings : tuple of str
    """

    changes: tuple[DetectedChange, ...]
    before: tuple[Any, ...]
    after: tuple[Any, ...]
    maneuver_estimates: tuple[ManeuverEstimate, ...]
    asymmetries: tuple[Asymmetry, ...]
    blend: BlendHistory
    failure_probability: tuple[FailureProbability, ...]
    verdict: str
    n_tests: int
    settings: ChangeSettings
    warnings: tuple[str, ...] = ()

    @property
    def changed(self) -> bool:
        """True when a change was found."""
        return bool(self.changes)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (the estimation results as their tables)."""
        def tables(rs: Sequence[Any]) -> list[dict[str, Any]]:
            return [{"model": r.model, "method": r.method,
                     "parameters": r.table.to_frame().to_dict(orient="records")} for r in rs]

        return {"verdict": self.verdict, "changes": [c.to_dict() for c in self.changes],
                "before": tables(self.before), "after": tables(self.after), "n_tests": self.n_tests,
                "false_alarm": self.settings.false_alarm,
                "asymmetries": [{"surface": a.surface, "t_start_s": a.t_start, "side": a.side,
                                 "stuck_rad": None if math.isnan(a.stuck_rad) else a.stuck_rad}
                                for a in self.asymmetries],
                "failure_probability": [f.to_dict() for f in self.failure_probability],
                "warnings": list(self.warnings)}


def _estimation_settings(settings: Settings | EstimationSettings | None) -> EstimationSettings:
    if settings is None:
        return EstimationSettings()
    if isinstance(settings, Settings):
        return settings.estimation
    return settings


def split_models(models: Sequence[Any], flight: FlightData, surfaces: Sequence[str]) -> list[str]:
    """Model formulas with each combined control of ``surfaces`` replaced by its logged sides.

    Parameters
    ----------
    models : sequence of ModelSpec
    flight : FlightData
        The sides must be logged in it.
    surfaces : sequence of str
        Combined controls to split (``de``, ``da``).
    """
    out = []
    for spec in models:
        regs = []
        for r in spec.regressors:
            sides = SPLIT_SURFACES.get(r)
            if r in surfaces and sides and all(s in flight for s in sides):
                regs.extend(sides)
            else:
                regs.append(r)
        formula = f"{spec.name} = {spec.output} ~ {' + '.join(regs)}" + ("" if spec.intercept else " - 0")
        out.append(formula)
    return out


def _asymmetry_time(a: Asymmetry, dt: float) -> ChangeTime:
    """The side stuck between its last motion and the split's onset: the middle of that range.

    A side that jumped to its stuck position (seed 000's) gives the onset to a sample; one
    stuck where it was between maneuvers is only known to have stuck after its last motion.
    """
    low = min(a.t_last_moved if math.isfinite(a.t_last_moved) else a.t_start, a.t_start) - dt
    return ChangeTime(0.5 * (low + a.t_start), low, a.t_start + dt, "asymmetry onset")


def _after_from(ct: ChangeTime) -> float:
    """Where the regime after a change starts, s.

    After the change's interval; for a stuck side, from its last motion on: every maneuver
    since then moved the other side alone (that is how the split showed).
    """
    return ct.low if ct.method == "asymmetry onset" else ct.high


def _locate(flight: FlightData, aircraft: AircraftConfig, fc: FlightChange, asym: Sequence[Asymmetry],
            es: EstimationSettings, settings: ChangeSettings) -> ChangeTime:
    for a in asym:
        if fc.t_low - 1.0 <= a.t_start <= fc.t_high:
            return _asymmetry_time(a, flight.dt)
    m = fc.trigger
    try:
        return scan_change_time(flight, aircraft, m.model, m.names, m.before, m.after_values, fc.t_low, fc.t_high,
                                settings.confidence, es.smoothing)
    except (FdtoolError, ValueError, IndexError, np.linalg.LinAlgError):
        return range_only(fc.t_low, fc.t_high)


def _regime_models(ests: Sequence[ManeuverEstimate], ct: ChangeTime, prev_edge: float, next_edge: float,
                   cs: ChangeSettings, level: float, t_alarm: float) -> tuple[ModelChange, ...]:
    """Every model compared over its maneuvers clear of the change, between the neighbouring changes."""
    out = []
    for group in group_by_model(ests).values():
        before = [e for e in group if e.t_start >= prev_edge and e.t_end <= ct.low]
        after = [e for e in group if e.t_start >= _after_from(ct) and e.t_end <= next_edge]
        if before and after:
            c = compare_models(before, after, cs, level, t_alarm)
            if c is not None:
                out.append(c)
    return tuple(sorted(out, key=lambda m: -m.statistic / m.threshold))


def _fit(flight: FlightData, aircraft: AircraftConfig, segments: Sequence[Any], es: EstimationSettings,
         notes: list[str], what: str) -> tuple[Any, ...]:
    if not segments:
        notes.append(f"no maneuver {what}: no model {what}")
        return ()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            res = estimate(flight, aircraft, segments, es)
        notes.extend(f"{what}: {w.message}" for w in caught)
        return tuple(res)
    except EstimationError as e:
        notes.append(f"{what}: {e}")
        return ()


def analyse_changes(flight: FlightData, aircraft: AircraftConfig, segments: Sequence[Any],
                    settings: Settings | EstimationSettings | None = None,
                    changes: ChangeSettings | None = None) -> ChangeAnalysis:
    """Find changes of the aircraft in a flight and model it before and after them.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (the pipeline's, after compatibility correction).
    aircraft : AircraftConfig
        Geometry, mass, inertia; its ``[aero]`` is the blending prior and the nominal
        control power.
    segments : sequence of Segment
        The flight's maneuvers (detected; poor ones are ignored).
    settings : Settings or EstimationSettings, optional
        Estimation settings (models, methods, confidence...) for every fit.
    changes : ChangeSettings, optional
        Test level, model error, blending and failure-probability settings.

    Returns
    -------
    ChangeAnalysis
        Never raises for "nothing found"; the fits that could not be made are in its
        ``warnings``.
    """
    cs = changes or ChangeSettings()
    es = _estimation_settings(settings)
    notes: list[str] = []
    segs = sorted((s for s in segments if getattr(s, "rating", "usable") != "poor"), key=lambda s: s.t_start)
    ests = fit_maneuvers(flight, aircraft, segs, es)
    groups = group_by_model(ests)
    total = n_tests([len(v) for v in groups.values()], int(cs.min_maneuvers))
    asym = find_asymmetries(flight, math.radians(cs.asymmetry_deg), cs.asymmetry_s)
    found = detect_changes(ests, cs)
    level = per_test_level(cs, total)
    located: list[tuple[ChangeTime, FlightChange | None, Asymmetry | None]] = []
    for fc in found:
        ct = _locate(flight, aircraft, fc, asym, es, cs)
        a = next((a for a in asym if ct.method == "asymmetry onset" and ct.low <= a.t_start <= ct.high), None)
        located.append((ct, fc, a))
    # a split-surface asymmetry is a change by itself (the sides of a symmetric surface part),
    # even before (or without) enough maneuvers for the estimates to show it
    for a in asym:
        if not any(x is a for _, _, x in located):
            located.append((_asymmetry_time(a, flight.dt), None, a))
    located.sort(key=lambda x: x[0].t)
    detected: list[DetectedChange] = []
    for i, (ct, fc, a) in enumerate(located):
        prev_edge = _after_from(located[i - 1][0]) if i else -math.inf
        next_edge = located[i + 1][0].low if i + 1 < len(located) else math.inf
        t_alarm = fc.t_alarm if fc is not None else math.inf
        if a is not None:
            t_alarm = min(t_alarm, a.t_start + cs.asymmetry_s)
        models = _regime_models(ests, ct, prev_edge, next_edge, cs, level, t_alarm)
        if fc is not None:
            # name from the clean comparison and from the test's own (the clean one may have lost the
            # only maneuvers that inform the surface, when they hold the change)
            named = [name_surface(replace(fc, models=mm), asym) for mm in (models, fc.models) if mm]
            surface, how = next((n for n in named if n[0]), named[0] if named else ("", "stability derivatives"))
            tr = fc.trigger
            stat = (tr.model, tr.statistic, tr.threshold, tr.dof, tr.p_value)
        else:
            surface = a.side or a.surface
            how = (f"stuck at {math.degrees(a.stuck_rad):.1f} deg (sides split at t = {a.t_start:.2f} s)" if a.side
                   else f"sides split at t = {a.t_start:.2f} s")
            ratio = a.max_difference_rad / math.radians(cs.asymmetry_deg)
            stat = ("", ratio, 1.0, 0, math.nan)
        params = []
        for m in models or (fc.models if fc is not None else ()):
            if m.statistic <= m.threshold:
                continue
            for name, z, b, av in zip(m.names, m.z, m.before, m.after_values):
                if abs(z) >= 3.0:
                    params.append((m.model, name, float(b), float(av), float(z)))
        params.sort(key=lambda p: -abs(p[4]))
        detected.append(DetectedChange(ct, t_alarm, surface, how, *stat, tuple(params), tuple(models), fc))
    before_res: tuple[Any, ...] = ()
    after_res: tuple[Any, ...] = ()
    if detected:
        windows = estimation_ranges(flight, segs, es)
        first = detected[0].time
        until = detected[1].time.low if len(detected) > 1 else math.inf
        before_segs = [s for s, w in zip(segs, windows) if w[1] <= first.low]
        after_segs = [s for s, w in zip(segs, windows) if w[0] >= _after_from(first) and w[1] <= until]
        if not after_segs:
            # the change lies inside the last maneuver: after it, only the part past the change
            after_segs = [replace(s, t_start=max(w[0], first.high), t_end=min(w[1], until), kind="manual")
                          for s, w in zip(segs, windows) if min(w[1], until) > max(w[0], first.high) + 2.0]
        before_res = _fit(flight, aircraft, before_segs, es, notes, "before the change")
        split = sorted({detected[0].surface.split("_")[0]} & set(SPLIT_SURFACES))
        es_after = es
        if split and any(all(s in flight for s in SPLIT_SURFACES[x]) for x in split):
            axes = sorted({getattr(s, "axis", "longitudinal") for s in after_segs})
            specs = resolve_models(es.models, aircraft.extra, axes, aircraft.path or aircraft.name)
            es_after = replace(es, models=tuple(split_models(specs, flight, split)))
        after_res = _fit(flight, aircraft, after_segs, es_after, notes, "after the change")
    resets = [(d.time.low, [n for m in d.changed_models() for n in m.names]) for d in detected]
    blend = blend_flight(ests, aircraft, cs, resets=resets)
    stuck = {a.surface: a.t_start for a in asym if a.side}
    probs = failure_probabilities(blend, aircraft, cs, stuck=stuck)
    if detected:
        verdict = "changed at " + "; then at ".join(d.sentence() for d in detected)
    elif not any(len(g) > cs.min_maneuvers for g in groups.values()):
        verdict = (f"no change test possible: {len(segs)} usable maneuver(s), and a test needs "
                   f"{int(cs.min_maneuvers) + 1} maneuvers of one axis (one before a change and one after it)")
    else:
        verdict = (f"no change found ({len(segs)} maneuvers, {total} tests at level {level:.2g} each: "
                   f"false-alarm rate at most {cs.false_alarm:g} per flight)")
    return ChangeAnalysis(tuple(detected), before_res, after_res, tuple(ests), tuple(asym), blend, tuple(probs),
                          verdict, total, cs, tuple(notes))
