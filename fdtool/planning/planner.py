"""``plan()``: what to fly next, designed from the identified model and its uncertainty.

Steps (docs/planning.md has the reasoning and the measured accuracy):

1. read the flights flown (:func:`fdtool.planning.current.read_current`): per model
   the derivatives, the information ``J₀ = Σ C_k⁻¹`` and the residual σ;
2. build the identified linear model (:func:`fdtool.planning.dynamics.design_model`)
   and the regressor rows of every model on the planned axes;
3. design candidates: for each multisine period T a frequency-domain D- or
   A-optimal power spectrum (:mod:`fdtool.planning.optimal`), a flat multisine,
   doublets and 3-2-1-1s timed on the identified modes, log sweeps, and the
   default doublet set of ``fdtool design-input``; each scaled to the amplitude
   limits (and, predicted in the time domain, to the response limits) and repeated
   to fill the plan's length;
4. predict each candidate's information in the time domain (the identified model
   driven by the candidate, from trim; its regressors less their window means):
   ``J = J₀ + K⁻¹ X̃ᵀX̃ K⁻¹ / s²`` per model;
5. rehearse the best few (:mod:`fdtool.planning.rehearsal`: flown in fdtool's
   simulator on the identified model with the flights' sensor noise, detected, rated
   and fitted together with the flights flown, which measures the coloured-residual
   correction), choose the best by the criterion, and find how many repeats reach
   the σ goal.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from .rehearsal import NoiseModel, flown_data, simulated_analysis
from .current import CurrentModel, FittedModel, outcome_rate_hz, read_current, resolve_aircraft
from .dynamics import DESIGN_INPUTS, INPUT_AXIS, OUTPUT_AXIS, DesignModel, design_model
from .information import covariance, criterion, frequency_response, simulate_regressors, window_information
from .maneuvers import Maneuver, multisine_maneuver, step_maneuver, sweep_maneuver
from .optimal import DesignProblem, harmonic_assignment, solve
from .result import Candidate, Plan, Prediction
from .settings import DEFAULT_AMPLITUDE, PlanSettings, settings_from_config

#: peak factor assumed for a designed multisine's power budget (the record is scaled to its peak exactly)
DESIGN_RPF = 1.1
#: peak factor assumed for the responses in the response-limit constraints (checked in the time domain)
RESPONSE_RPF = 1.5
#: candidates (besides the default doublets) whose colour correction is measured by simulated analysis
ANALYSED = 3
#: most repeats searched for the goal
MAX_GOAL_REPEATS = 100_000
#: doublet widths and 3-2-1-1 steps tried besides the mode-timed ones, s
_STEP_GRID = {"doublet": (0.25, 0.4, 0.6, 1.0, 1.5, 2.5), "3-2-1-1": (0.15, 0.25, 0.4, 0.6, 1.0)}
#: time-step rule of Jategaonkar §2.5 (ω_n Δt): doublet 2.3, 3-2-1-1 1.6
_WN_DT = {"doublet": 2.3, "3-2-1-1": 1.6}
#: sweep lengths tried, s
_SWEEP_T = (15.0, 30.0)
_STATE_INDEX = {"alpha": 0, "V": 1, "q": 2, "theta": 3, "beta": 4, "p": 5, "r": 6, "phi": 7}


def parse_goal(goal: float | str) -> tuple[float, bool, str]:
    """(value, relative, text) of a σ goal: ``"10%"`` or 0.1 (relative), ``"0.002"`` (absolute σ).

    Raises
    ------
    ConfigError
        Not a positive number or percentage.
    """
    if isinstance(goal, (int, float)) and not isinstance(goal, bool):
        v, rel = float(goal), True
    else:
        text = str(goal).strip()
        m = re.fullmatch(r"([0-9.eE+-]+)\s*%", text)
        try:
            v, rel = (float(m.group(1)) / 100.0, True) if m else (float(text), False)
        except ValueError:
            raise ConfigError(f"--sigma-goal {goal!r}: give a percentage of the estimate (10%) or an absolute "
                              f"standard error (0.002)") from None
    if not (math.isfinite(v) and v > 0):
        raise ConfigError(f"--sigma-goal {goal!r} must be positive")
    return v, rel, (f"{100 * v:g} % of each estimate" if rel else f"σ ≤ {v:g}")


@dataclass
class _Context:
    """Everything the candidates are evaluated against (internal)."""

    design: DesignModel
    models: list[FittedModel]           # models of the planned axes
    target_idx: dict[str, list[int]]    # model -> indices of its targets
    weights: dict[str, np.ndarray]      # model -> A weights of its targets
    rows: dict[str, tuple[np.ndarray, np.ndarray]]
    controls: tuple[str, ...]
    B: np.ndarray
    rate_hz: float
    kind: str
    response_limits: Mapping[str, float]
    design_K: dict[str, np.ndarray]     # model -> the flights' own colour ratios

    def _all_rows(self) -> tuple[np.ndarray, np.ndarray, list[slice]]:
        Cs, Ds, sl, k = [], [], [], 0
        for m in self.models:
            C, D = self.rows[m.model]
            Cs.append(C)
            Ds.append(D)
            sl.append(slice(k, k + C.shape[0]))
            k += C.shape[0]
        return np.vstack(Cs), np.vstack(Ds), sl

    def simulate(self, man: Maneuver, repeats: int) -> tuple[dict[str, np.ndarray], np.ndarray, list[tuple[int, int]]]:
        """Noise-free regressors per model, states, and the designed windows of ``repeats`` maneuvers."""
        part, wins = man.repeated(repeats)
        sig = np.zeros((part.shape[0], len(self.controls)))
        for j, c in enumerate(man.controls):
            sig[:, self.controls.index(c)] = part[:, j]
        C, D, sl = self._all_rows()
        y, x = simulate_regressors(self.design.A, self.B, C, D, sig, man.dt)
        return {m.model: y[:, s] for m, s in zip(self.models, sl)}, x, wins

    def xtx(self, y: Mapping[str, np.ndarray], windows: Mapping[str, Sequence[tuple[int, int]]] | Sequence[tuple[int, int]],
            dt: float) -> dict[str, np.ndarray]:
        """Per model ``X̃ᵀX̃`` over its windows, counted at the analysis rate (not the design grid)."""
        k = dt * self.rate_hz
        return {m.model: window_information(y[m.model], windows[m.model] if isinstance(windows, Mapping)
                                            else windows) * k for m in self.models}

    def respond(self, man: Maneuver, repeats: int) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        """Per model ``X̃ᵀX̃`` over the designed windows, and the largest state perturbations."""
        y, x, wins = self.simulate(man, repeats)
        peaks = {n: float(np.max(np.abs(x[:, i]))) for n, i in _STATE_INDEX.items()} if x.size else {}
        return self.xtx(y, wins, man.dt), peaks

    def new_information(self, XtX: Mapping[str, np.ndarray], K: Mapping[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        """Per model ``K⁻¹ X̃ᵀX̃ K⁻¹ / s²`` (K: coloured-residual factors; the flights' own by default)."""
        out = {}
        for m in self.models:
            k = self.design_K[m.model] if K is None or m.model not in K else K[m.model]
            out[m.model] = XtX[m.model] / np.outer(k, k) / m.s ** 2
        return out

    def information(self, XtX: Mapping[str, np.ndarray], K: Mapping[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        """Per model ``J₀ + K⁻¹ X̃ᵀX̃ K⁻¹ / s²``."""
        return self.total(self.new_information(XtX, K))

    def total(self, new: Mapping[str, np.ndarray], times: float = 1.0) -> dict[str, np.ndarray]:
        """Per model ``J₀ + times · new``."""
        return {m.model: m.information + times * new[m.model] for m in self.models}

    def value(self, J: Mapping[str, np.ndarray]) -> float:
        """Φ of information matrices: Σ over the target models."""
        return self.value_cov({m: covariance(J[m]) for m in self.target_idx})

    def value_cov(self, C: Mapping[str, np.ndarray]) -> float:
        """Φ of covariance matrices: Σ over the target models."""
        return float(sum(criterion(C[m], T, self.kind, self.weights[m]) for m, T in self.target_idx.items()))

    def effective_new(self, C: Mapping[str, np.ndarray], repeats: int) -> dict[str, np.ndarray]:
        """Per model the information one repeat adds, ``(C⁻¹ − J₀) / repeats`` (negative directions set to 0).

        ``C`` is a rehearsal's covariance of the flights flown and the new ones fitted together.
        """
        out = {}
        for m in self.models:
            Cm = np.asarray(C[m.model], dtype=float)
            fin = np.isfinite(np.diag(Cm))
            J = np.zeros_like(m.information)
            if fin.any():
                J[np.ix_(fin, fin)] = np.linalg.pinv(Cm[np.ix_(fin, fin)])
            D = 0.5 * ((J - m.information) + (J - m.information).T)
            w, V = np.linalg.eigh(D)
            out[m.model] = (V * np.clip(w, 0.0, None)) @ V.T / max(int(repeats), 1)
        return out


def _amplitudes(controls: Sequence[str], ps: PlanSettings, noise: NoiseModel | None, design: DesignModel,
                ac: Any) -> tuple[dict[str, float], dict[str, str], list[str]]:
    """Peak excitation per control and where it comes from, capped by the config's travel."""
    from ..accommodation.limits import limits_from_config

    lim = limits_from_config(ac)
    amps, srcs, notes = {}, {}, []
    for c in controls:
        if c in ps.amplitudes:
            a, src = float(ps.amplitudes[c]), "settings"
        elif noise is not None and noise.amplitudes.get(c, 0.0) > 1e-4:
            a, src = float(noise.amplitudes[c]), "largest perturbation flown"
        else:
            a, src = DEFAULT_AMPLITUDE, "default (1 deg)"
        rng = lim.get(c)
        if rng is not None:
            trim = design.trim_inputs.get(c, 0.0)
            margin = min(rng[1] - trim, trim - rng[0]) - lim.reserve_fraction * (rng[1] - rng[0])
            if margin <= 0:
                raise ConfigError(f"{c}: the trim deflection {math.degrees(trim):.3g} deg leaves no travel within "
                                  f"the limits of {lim.source} (with the reserve)")
            if a > margin:
                notes.append(f"{c} amplitude {math.degrees(a):.3g} deg capped at {math.degrees(margin):.3g} deg "
                             f"by the travel from trim ({lim.source})")
                a, src = margin, src + ", capped by the travel"
        amps[c], srcs[c] = a, src
    return amps, srcs, notes


def _response_scale(peaks: Mapping[str, float], limits: Mapping[str, float]) -> float:
    """Factor (≤ 1) that brings every limited state's predicted peak within its limit."""
    k = 1.0
    for name, lim in limits.items():
        pk = peaks.get(name, 0.0)
        if pk > lim:
            k = min(k, lim / pk)
    return k


def _fit_to_limits(ctx: _Context, man: Maneuver, amps: Mapping[str, float], repeats: int = 1) -> tuple[Maneuver, float]:
    """Each control's peak at its amplitude, then all scaled down so that ``repeats`` of it keep the response limits."""
    pk = man.peaks
    man = man.scaled({c: (amps[c] / pk[c] if pk.get(c, 0) > 0 else 1.0) for c in man.controls})
    if not ctx.response_limits:
        return man, 1.0
    _, peaks = ctx.respond(man, repeats)
    k = _response_scale(peaks, ctx.response_limits)
    return (man.scaled(k) if k < 1.0 else man), k


def _multisines(ctx: _Context, ps: PlanSettings, amps: Mapping[str, float], max_duration_s: float,
                dt: float) -> list[tuple[Maneuver, int]]:
    """The frequency-domain optimal and the flat multisine of every period that fits."""
    out = []
    fmax = ps.band_top_hz
    nc = len(ctx.controls)
    C_all, D_all, sl = ctx._all_rows()
    for T in ps.record_lengths_s:
        unit = ps.lead_s + T + ps.free_response_s
        reps = int(math.floor(max_duration_s / unit + 1e-9))
        if reps < 1 or abs(round(T / dt) * dt - T) > 1e-9 * T:
            continue
        k_min = max(1, int(math.ceil((ps.f_min_hz if ps.f_min_hz else 2.0 / T) * T - 1e-9)))
        k_max = int(math.floor(fmax * T + 1e-9))
        if k_max - k_min + 1 < nc:
            continue
        points = harmonic_assignment(list(ctx.controls), k_min, k_max)
        freqs = np.array([k / T for _, k in points])
        groups = np.array([ctx.controls.index(c) for c, _ in points])
        n_tot = reps * T * ctx.rate_hz
        G_all = frequency_response(ctx.design.A, ctx.B, C_all, D_all, freqs)
        pts = np.arange(freqs.size)
        responses, scales, prior, targets, weights = [], [], [], [], []
        for m, s in zip(ctx.models, sl):
            # each point's response to its own control: (points, regressors of the model)
            G = G_all[pts[:, None], np.arange(s.start, s.stop)[None, :], groups[:, None]]
            responses.append(G / ctx.design_K[m.model][None, :])
            scales.append(n_tot / m.s ** 2)
            prior.append(m.information)
            targets.append(tuple(ctx.target_idx.get(m.model, ())))
            weights.append(ctx.weights.get(m.model, np.zeros(0)))
        budgets = np.array([(amps[c] / (math.sqrt(2.0) * DESIGN_RPF)) ** 2 for c in ctx.controls])
        limited = list(ctx.response_limits)
        rows = np.zeros((0, freqs.size))
        if limited:
            H = frequency_response(ctx.design.A, ctx.B, np.eye(9), np.zeros((9, nc)), freqs)
            rows = np.array([np.abs(H[pts, _STATE_INDEX[n], groups]) ** 2 for n in limited])
        rpf = {n: RESPONSE_RPF for n in limited}
        flat = None
        for _ in range(3):
            # the responses' mean square within their limit over the assumed peak factor; the peak
            # factors are then measured on the synthesised record and the design solved again
            lims = np.array([(ctx.response_limits[n] / (math.sqrt(2.0) * rpf[n])) ** 2 for n in limited])
            prob = DesignProblem(tuple(responses), tuple(scales), tuple(prior), tuple(targets), tuple(weights),
                                 groups, budgets, rows, lims, ctx.kind)
            sol = solve(prob)
            flat = prob.feasible_start()
            p = (1.0 - ps.spread) * sol.power + ps.spread * flat
            man = _synthesise(ctx, p, freqs, groups, T, dt, ps, f"multisine T={T:g} s ({ctx.kind}-optimal)")
            if not limited:
                break
            man, _ = _fit_to_limits(ctx, man, amps)
            _, x, _ = ctx.simulate(man, 1)
            worst = 1.0
            for n in limited:
                i = _STATE_INDEX[n]
                peak, rms = float(np.max(np.abs(x[:, i]))), float(np.sqrt(np.mean(x[:, i] ** 2)))
                worst = max(worst, peak / ctx.response_limits[n])
                if rms > 0:
                    rpf[n] = max(rpf[n], peak / (math.sqrt(2.0) * rms))
            if worst <= 1.02:
                break
        out.append((man, reps))
        out.append((_synthesise(ctx, flat, freqs, groups, T, dt, ps, f"multisine T={T:g} s (flat)"), reps))
    return out


def _synthesise(ctx: _Context, power: np.ndarray, freqs: np.ndarray, groups: np.ndarray, T: float, dt: float,
                ps: PlanSettings, label: str) -> Maneuver:
    """The multisine maneuver of a power allocation (harmonics below 1e-3 of a control's largest dropped)."""
    a = np.sqrt(2.0 * np.clip(power, 0.0, None))
    fq, am = {}, {}
    for j, c in enumerate(ctx.controls):
        idx = np.flatnonzero(groups == j)
        keep = idx[a[idx] > 1e-3 * max(float(a[idx].max()), 1e-300)] if idx.size else idx
        fq[c], am[c] = freqs[keep], a[keep]
    return multisine_maneuver(ctx.controls, fq, am, T, dt, ps.lead_s, ps.free_response_s, label)


def _steps(ctx: _Context, ps: PlanSettings, amps: Mapping[str, float], max_duration_s: float,
           dt: float) -> list[tuple[Maneuver, int]]:
    """Doublets and 3-2-1-1s (mode-timed and on a grid) and log sweeps, on all controls in turn and on each alone."""
    axes = {INPUT_AXIS[c] for c in ctx.controls}
    fn = [f for ax in axes for f in ctx.design.natural_frequencies_hz(ax) if 0.02 <= f <= ps.band_top_hz]
    subsets = [tuple(ctx.controls)] + ([(c,) for c in ctx.controls] if len(ctx.controls) > 1 else [])
    out = []
    for kind in ("doublet", "3-2-1-1"):
        steps = sorted({round(_WN_DT[kind] / (2 * math.pi * f), 3) for f in fn} | set(_STEP_GRID[kind]))
        for st in steps:
            for sub in subsets:
                man = step_maneuver(kind, sub, st, {c: amps[c] for c in sub}, dt, ps.lead_s, ps.free_response_s)
                reps = int(math.floor(max_duration_s / man.duration_s + 1e-9))
                if reps >= 1:
                    out.append((man, reps))
    f0 = max(0.05, ps.band_top_hz / 20.0)
    for T in _SWEEP_T:
        for sub in subsets:
            man = sweep_maneuver(sub, T, f0, ps.band_top_hz, {c: amps[c] for c in sub}, dt, ps.lead_s,
                                 ps.free_response_s)
            reps = int(math.floor(max_duration_s / man.duration_s + 1e-9))
            if reps >= 1:
                out.append((man, reps))
    return out


def default_doublets(controls: Sequence[str], amps: Mapping[str, float], ps: PlanSettings, dt: float) -> Maneuver:
    """The default doublet set of ``fdtool design-input --kind doublet``: one doublet per control in turn.

    Its half-width is design-input's default ``2.3 / ω_c`` with ``ω_c = 2π √(f_min f_max)``,
    ``f_min = f_max / 10`` (Jategaonkar §2.5), at the plan's amplitudes.
    """
    fmax = ps.band_top_hz
    width = 2.3 / (2 * math.pi * math.sqrt(fmax / 10.0 * fmax))
    return step_maneuver("doublet", controls, round(width, 3), {c: amps[c] for c in controls}, dt, ps.lead_s,
                         ps.free_response_s, label=f"default doublets {round(width, 3):g} s")


def _target_stderr(ctx: _Context, C: Mapping[str, np.ndarray]) -> dict[str, float]:
    """σ of every target from per-model covariances."""
    out = {}
    for m in ctx.models:
        for i in ctx.target_idx.get(m.model, ()):
            out[m.names[i]] = float(np.sqrt(C[m.model][i, i]))
    return out


def _goal_repeats(ctx: _Context, new_per_repeat: Mapping[str, np.ndarray], goals: Mapping[str, float]) -> int | None:
    """Fewest repeats of a maneuver (new information ``new_per_repeat`` each) that bring every target to its goal."""
    def ok(n: int) -> bool:
        se = _target_stderr(ctx, {m: covariance(J) for m, J in ctx.total(new_per_repeat, n).items()})
        return all(se[t] <= goals[t] for t in goals)

    if ok(0):
        return 0
    if not ok(MAX_GOAL_REPEATS):
        return None
    lo, hi = 0, MAX_GOAL_REPEATS
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return hi


def _condition_warnings(current: CurrentModel, ac: Any) -> list[str]:
    """The flights' mean airspeed and altitude against the config's condition (the model is built at the latter)."""
    out = []
    fc = ac.flight_condition
    for o in current.outcomes:
        cond = (o.get("summary") or {}).get("condition") or {}
        for key, what in (("V_mps", "airspeed"), ("altitude_m", "altitude")):
            if key in cond and key in fc and float(fc[key]) > 0:
                rel = abs(float(cond[key]) - float(fc[key])) / float(fc[key])
                if rel > 0.05:
                    out.append(f"flight {o.get('flight_id', '')}: mean {what} {float(cond[key]):.5g} differs by "
                               f"{rel:.0%} from the config's flight condition ({float(fc[key]):.5g}), at which the "
                               f"plan's model is built")
    return out


def plan(
    sources: Any,
    aircraft: Any = None,
    targets: Sequence[str] | str | None = None,
    sigma_goal: float | str = 0.10,
    max_duration_s: float = 60.0,
    criterion: str = "D",
    settings: PlanSettings | None = None,
    estimates: str = "ee",
    analysis: Any = None,
) -> Plan:
    """Design the maneuvers to fly next, from the identified model and its covariance.

    Parameters
    ----------
    sources : path, FlightOutcome, or a sequence of them
        The flights already flown: ``fdtool identify`` result folders or outcomes.
    aircraft : AircraftConfig or path, optional
        Geometry, mass, flight condition, travel and ``[planning]`` limits; by default the
        config in ``configs/`` the flights were identified with.
    targets : sequence of str or comma-separated str, optional
        Derivatives whose standard errors to minimise (default: every derivative of
        the results whose σ misses the goal).
    sigma_goal : float or str
        Goal per target: a fraction of the estimate (0.1, ``"10%"``) or an absolute σ (``"0.002"``).
    max_duration_s : float
        Flight time available for the planned maneuvers, s.
    criterion : {"D", "A"}
        D-optimal (log det of the targets' covariance) or A-optimal (Σ σ²/goal²).
    settings : PlanSettings, optional
        Amplitudes, response limits, band, timing, prediction (the config's ``[planning]``
        fills what is not set).
    estimates : {"ee", "fd"}
        Which estimates of the results.
    analysis : EstimationSettings, optional
        The estimator's settings of the simulated analysis (default ones).

    Returns
    -------
    Plan

    Raises
    ------
    ConfigError, ReaderError
        Bad targets, goal, duration, limits or results (one line naming them).
    """
    kind = str(criterion).strip().upper()
    if kind not in ("D", "A"):
        raise ConfigError(f"--criterion {criterion!r}: use D or A")
    try:
        max_dur = float(max_duration_s)
    except (TypeError, ValueError):
        raise ConfigError(f"--max-duration {max_duration_s!r} is not a number of seconds") from None
    if not (math.isfinite(max_dur) and max_dur > 0):
        raise ConfigError(f"--max-duration must be a positive number of seconds, got {max_duration_s!r}")
    goal_v, goal_rel, goal_text = parse_goal(sigma_goal)
    current = read_current(sources, estimates)
    ac = resolve_aircraft(aircraft, current)
    ps = settings_from_config(ac, settings or PlanSettings())
    notes: list[str] = list(current.notes)
    warns: list[str] = _condition_warnings(current, ac)

    # -- targets and goals ------------------------------------------------------------------
    if isinstance(targets, str):
        targets = [t.strip() for t in targets.split(",") if t.strip()]
    def goal_of(m: FittedModel, i: int) -> float:
        return goal_v * abs(float(m.values[i])) if goal_rel else goal_v
    if targets:
        tg = list(dict.fromkeys(targets))
        for t in tg:
            current.parameter(t)
    else:
        tg = [n for m in current.models.values() for i, n in enumerate(m.names)
              if m.output in OUTPUT_AXIS and not m.stderr[i] <= goal_of(m, i)]
        if not tg:
            raise ConfigError(f"every derivative meets the goal ({goal_text}) already; name the derivatives "
                              f"to improve with --target")
    goals: dict[str, float] = {}
    for t in tg:
        m, i = current.parameter(t)
        goals[t] = goal_of(m, i)
        if not goals[t] > 0:
            raise ConfigError(f"--target {t}: its estimate is 0, so a relative goal is 0; give an absolute "
                              f"--sigma-goal")

    # -- the identified model -----------------------------------------------------------------
    design, dnotes = design_model(ac, current)
    notes += dnotes
    axes = {OUTPUT_AXIS[current.parameter(t)[0].output] for t in tg}
    models = [m for m in current.models.values() if OUTPUT_AXIS.get(m.output) in axes]
    target_models = {current.parameter(t)[0].model for t in tg}
    controls = tuple(u for u in design.inputs if u in DESIGN_INPUTS and INPUT_AXIS[u] in axes
                     and any(u in current.models[tm].regressors for tm in target_models))
    if not controls:
        raise ConfigError(f"no control of the identified model ({', '.join(design.inputs) or 'none'}) moves the "
                          f"{' and '.join(sorted(axes))} axis of {', '.join(tg)}")
    flown, why = flown_data(current, ac)
    noise = flown.noise if flown is not None else None
    if flown is not None:
        notes += list(flown.notes)
    rate = outcome_rate_hz(current) or (noise.rate_hz if noise is not None else 1.0 / ps.dt_s)
    amps, amp_src, anotes = _amplitudes(controls, ps, noise, design, ac)
    notes += anotes
    limits, limit_src = dict(ps.response_limits), "settings"
    if not limits and noise is not None:
        # the range the model was identified in: the largest perturbations the flights flown reached
        states = ([n for n in ("alpha", "q") if "longitudinal" in axes] +
                  [n for n in ("beta", "p", "r", "phi") if "lateral" in axes])
        limits = {n: noise.responses[n] for n in states if noise.responses.get(n, 0.0) > 0}
        limit_src = "largest perturbation flown"
    if not limits:
        limit_src = "none"
        warns.append("no response limits (none set in [planning] and no flight data to take them from): the "
                     "design may drive the aircraft far beyond the range its model was identified in")
    Bc = design.input_columns(controls)
    rows = {m.model: design.regressor_rows(m.regressors, controls) for m in models}
    t_idx: dict[str, list[int]] = {}
    wts: dict[str, np.ndarray] = {}
    for t in tg:
        m, i = current.parameter(t)
        t_idx.setdefault(m.model, []).append(i)
    for mname, idx in t_idx.items():
        m = current.models[mname]
        wts[mname] = np.array([1.0 / goals[m.names[i]] ** 2 for i in idx])
    ctx = _Context(design, models, t_idx, wts, rows, controls, Bc, float(rate), kind, limits,
                   {m.model: m.colour_ratio for m in models})
    dt = ps.dt_s

    # -- candidates, ranked with the design weights --------------------------------------------
    cands: list[tuple[Maneuver, int, float]] = []
    for man, reps in _multisines(ctx, ps, amps, max_dur, dt) + _steps(ctx, ps, amps, max_dur, dt):
        man, k = _fit_to_limits(ctx, man, amps, reps)
        cands.append((man, reps, k))
    if not cands:
        raise ConfigError(f"--max-duration {max_dur:g} s holds no maneuver (the shortest needs "
                          f"{ps.lead_s + ps.free_response_s + 0.5:.1f} s with the lead-in and free response)")
    evaluated = []
    for man, reps, k in cands:
        XtX, peaks = ctx.respond(man, reps)
        J = ctx.information(XtX)
        evaluated.append((ctx.value(J), man, reps, k, XtX, peaks, J))
    evaluated.sort(key=lambda e: (e[0], e[1].duration_s * e[2]))

    # -- the best few rehearsed: flown on the identified model, identified with the flights flown --
    finals: dict[int, tuple[float, dict[str, np.ndarray]]] = {}
    rehearsed = flown is not None and ps.realizations > 0
    if rehearsed:
        colour = (f"rehearsal: {ps.realizations} noise draw(s) of the planned flight in fdtool's {ps.fidelity} "
                  f"simulator on the identified model, with the sensor noise of {noise.source}; maneuvers detected "
                  f"and rated, and fitted together with the flights flown as fdtool identify does")

        def rehearse(man: Maneuver, reps: int) -> dict[str, np.ndarray]:
            sig, _ = man.repeated(reps)
            draws = simulated_analysis(design, models, sig, man.controls, man.dt, flown, ac, ps.realizations,
                                       ps.seed, ps.fidelity, analysis)
            return {m.model: sum(np.asarray(d.covariances[m.model]) for d in draws) / len(draws) for m in models}

        for j in range(min(ANALYSED, len(evaluated))):
            _, man, reps, _, _, _, _ = evaluated[j]
            C = rehearse(man, reps)
            finals[j] = (ctx.value_cov(C), C)
        order = sorted(finals, key=lambda j: finals[j][0]) + [j for j in range(len(evaluated)) if j not in finals]
    else:
        why = why if flown is None else "realizations = 0"
        colour = ("design prediction only (no rehearsal: " + why + "): the flights' own ratio σ/σ_conv of each "
                  "derivative, every planned maneuver taken as usable; predicted σ may be off by 30 % or more")
        warns.append(f"the plan was not rehearsed ({why}): its predicted σ use the flights' own coloured-residual "
                     f"ratios and take every planned maneuver as usable")
        order = list(range(len(evaluated)))
    best_j = order[0]
    _, man, reps, kscale, XtX, peaks, J_design = evaluated[best_j]
    C_best = finals[best_j][1] if best_j in finals else {m: covariance(J) for m, J in J_design.items()}

    # -- the reference: the default doublet set repeated to at least the plan's length ----------
    # (never shorter than the plan, so that "the plan beats the doublets" is not a matter of time)
    ref_unit = default_doublets(controls, amps, ps, dt)
    ref_reps = max(1, int(math.ceil(man.duration_s * reps / ref_unit.duration_s - 1e-9)))
    ref_unit, ref_k = _fit_to_limits(ctx, ref_unit, amps, ref_reps)
    XtX_ref, peaks_ref = ctx.respond(ref_unit, ref_reps)
    C_ref = rehearse(ref_unit, ref_reps) if rehearsed else {m: covariance(J)
                                                             for m, J in ctx.information(XtX_ref).items()}

    # -- goal, predictions, candidates --------------------------------------------------------
    goal_reps = _goal_repeats(ctx, ctx.effective_new(C_best, reps) if best_j in finals else
                              {k: v / reps for k, v in ctx.new_information(XtX).items()}, goals)
    preds = []
    for m in models:
        C_today, C_plan, C_r = m.cov, C_best[m.model], C_ref[m.model]
        for i, n in enumerate(m.names):
            preds.append(Prediction(n, m.model, m.units[i], float(m.values[i]), float(np.sqrt(C_today[i, i])),
                                    float(np.sqrt(C_plan[i, i])), float(np.sqrt(C_r[i, i])),
                                    goals.get(n, math.nan), n in goals))
    cand_out = []
    for j in order:
        val, mj, rj, kj, XtXj, pj, Jj = evaluated[j]
        fin, Cj = finals.get(j, (math.nan, None))
        Cj = Cj if Cj is not None else {m: covariance(J) for m, J in Jj.items()}
        cand_out.append(Candidate(mj.label, mj.kind, mj.controls, mj.duration_s, rj, val, fin,
                                  _target_stderr(ctx, Cj), mj.peaks, {s: pj[s] for s in _limited_states(ctx)}, kj))
    ref_c = Candidate(ref_unit.label, "doublet", ref_unit.controls, ref_unit.duration_s, ref_reps,
                      ctx.value(ctx.information(XtX_ref)), ctx.value_cov(C_ref) if rehearsed else math.nan,
                      _target_stderr(ctx, C_ref), ref_unit.peaks, {s: peaks_ref[s] for s in _limited_states(ctx)},
                      ref_k, reference=True)
    if goal_reps is not None and goal_reps > reps:
        notes.append(f"the goal needs {goal_reps} repeats ({goal_reps * man.duration_s:.0f} s), more than the "
                     f"{reps} that fit in --max-duration {max_dur:g} s")
    if kscale < 1.0:
        notes.append(f"the maneuver is flown at {kscale:.2f} of the amplitude limits to keep the predicted "
                     f"response within the response limits")
    cond = {"V_mps": design.V_mps, **{k: float(v) for k, v in ac.flight_condition.items()
                                      if isinstance(v, (int, float)) and k in ("altitude_m", "mach", "alpha_deg")}}
    return Plan(tuple(tg), goals, goal_text, kind, max_dur, man, reps, tuple(preds), goal_reps, ref_c, ref_unit,
                tuple(cand_out), amps, amp_src, limits, limit_src, colour, design.identified,
                design.from_config, current.sources, ac.path or ac.name, cond, tuple(dict.fromkeys(notes)),
                tuple(dict.fromkeys(warns)), ps)


def _limited_states(ctx: _Context) -> list[str]:
    """States reported with every candidate: the limited ones, else the axis' angles and rates."""
    if ctx.response_limits:
        return list(ctx.response_limits)
    lat = any(INPUT_AXIS[c] == "lateral" for c in ctx.controls)
    lon = any(INPUT_AXIS[c] == "longitudinal" for c in ctx.controls)
    return ([s for s in ("alpha", "q", "theta") if lon] + [s for s in ("beta", "p", "r", "phi") if lat])
