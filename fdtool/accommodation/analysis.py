"""``accommodate()``: the whole failure-accommodation analysis of seed 003 on one model.

Given the model (identified, from a model file or a config), the stuck effectors and
the slow effectors, it computes

1. Method 1, the control mixer (:mod:`.mixer`): commands, residual, whether the
   residual is acceptably small, and the steady state it leaves;
2. Method 2, the PI-type optimal regulator (:mod:`.pi`): gains, closed-loop
   eigenvalues, steady-state commands and the new trim;
3. the limits check of every command and trim state (:mod:`.limits`);
4. the thrust-only check when the model has engine inputs (:mod:`.thrust`);
5. time responses of each case (:mod:`.response`);

and propagates the identified parameters' covariance to every number
(:mod:`.uncertainty`: linearised, checked by sampling).  All numbers are SI and,
for commands and states, perturbations from the old trim unless a name says
``absolute``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import ConfigError, FdtoolError
from .failures import StuckEffector, parse_failures, parse_names
from .limits import LimitCheck, all_feasible, check_limit, normal_quantile
from .mixer import control_mixer
from .model import THRUST_INPUTS, LinearModel, axis_of_input, states_for, unit_of
from .pi import PIDesign, check_pi_structure, pi_regulator, pi_steady_state
from .response import simulate_responses
from .result import AccommodationResult, MethodAnswer, Quantity, ThrustAnswer, fmt_eigenvalue
from .sources import open_source
from .thrust import default_steer_outputs, steer_range, thrust_only_check
from .uncertainty import Propagated, propagate

METHODS = ("mixer", "pi")
#: tracked-output candidates of the PI regulator, in order of preference (seed 003 tracks roll rate)
TRACK_PREFERENCE = ("p", "gamma", "phi", "u", "v", "alpha", "r")
#: default residual ratio below which the mixer counts as cancelling the failure
MIXER_TOLERANCE = 0.1


@dataclass(frozen=True)
class _Plan:
    """What the analysis function computes for one (A, B)."""

    failed: tuple[int, ...]
    u1: np.ndarray
    slow: tuple[int, ...]
    methods: tuple[str, ...]
    C: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    thrust: tuple[int, ...]
    Cs: np.ndarray
    state_scale: np.ndarray
    authority: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    slow_names: tuple[str, ...]
    thrust_names: tuple[str, ...]
    steer: tuple[str, ...]


def _evaluate(A: np.ndarray, B: np.ndarray, plan: _Plan) -> tuple[dict[str, float], dict[str, Any]]:
    """Every output of the analysis for one model, as scalars (for the propagation) and objects."""
    out: dict[str, float] = {}
    obj: dict[str, Any] = {}
    # the model itself, so that its entries carry σ in the report
    for i, si in enumerate(plan.states):
        for j, sj in enumerate(plan.states):
            out[f"model.A.{si}.{sj}"] = float(A[i, j])
        for j, u in enumerate(plan.inputs):
            out[f"model.B.{si}.{u}"] = float(B[i, j])
    B1 = B[:, list(plan.failed)]
    d = B1 @ plan.u1
    for s, v in zip(plan.states, d):
        out[f"disturbance.{s}"] = float(v)
    B2 = B[:, list(plan.slow)]
    if "mixer" in plan.methods:
        mx = control_mixer(B1, plan.u1, B2, A)
        obj["mixer"] = mx
        for n, v in zip(plan.slow_names, mx.u2):
            out[f"mixer.u2.{n}"] = float(v)
        out["mixer.residual_ratio"] = mx.residual_ratio
        for s, v in zip(plan.states, mx.residual):
            out[f"mixer.residual.{s}"] = float(v)
        if mx.x_ss is not None:
            for s, v in zip(plan.states, mx.x_ss):
                out[f"mixer.x.{s}"] = float(v)
    if "pi" in plan.methods:
        design = pi_regulator(A, B2, plan.C, plan.Q, plan.R)
        ss = pi_steady_state(design, A, B2, d)
        obj["pi"], obj["pi_ss"] = design, ss
        for n, v in zip(plan.slow_names, ss.u2):
            out[f"pi.u2.{n}"] = float(v)
        for s, v in zip(plan.states, ss.x):
            out[f"pi.x.{s}"] = float(v)
        out["pi.slowest_pole"] = float(np.max(design.eigenvalues.real))
    if plan.thrust:
        BT = B[:, list(plan.thrust)]
        chk = thrust_only_check(A, BT, plan.Cs, d, plan.state_scale, plan.authority, plan.thrust_names, plan.steer)
        obj["thrust"] = chk
        out["thrust.margin"] = chk.margin
        for i, o in enumerate(plan.steer):
            for j, u in enumerate(plan.thrust_names):
                out[f"thrust.gain.{o}/{u}"] = float(chk.dc_gain[i, j])
        if chk.trim is not None:
            for u, v in zip(plan.thrust_names, chk.trim.u2):
                out[f"thrust.u.{u}"] = float(v)
            for s, v in zip(plan.states, chk.trim.x):
                out[f"thrust.x.{s}"] = float(v)
    return out, obj


def accommodate(
    source: Any,
    failure: str | Sequence[str | StuckEffector],
    slow: str | Sequence[str] | None = None,
    method: str = "both",
    aircraft: Any = None,
    track: str | Sequence[str] | None = None,
    Q: Any = None,
    R: Any = None,
    estimates: str = "ee",
    thrust: str | Sequence[str] | None = None,
    steer: str | Sequence[str] | None = None,
    samples: int = 1000,
    seed: int = 0,
    confidence: float = 0.95,
    duration_s: float = 100.0,
    dt: float = 0.1,
    mixer_tolerance: float = MIXER_TOLERANCE,
) -> AccommodationResult:
    """Failure accommodation analysis (seed 003) from an identified or given model.

    Parameters
    ----------
    source : path, FlightOutcome, results, AircraftConfig or LinearModel
        An ``fdtool identify`` result folder (with ``aircraft``), a model file, an
        aircraft config (its nominal model), or objects (:func:`.sources.open_source`).
    failure : str or sequence
        Stuck effectors, ``"dr:stuck=-5.7deg"`` (absolute positions; see
        :mod:`fdtool.accommodation.failures`).
    slow : str or sequence of str, optional
        Slow effectors (``"dstab,throttle"``); default every healthy input that is not
        an engine.
    method : {"both", "mixer", "pi"}
        Methods to run.
    aircraft : AircraftConfig or path, optional
        Needed for identify results (geometry, mass, condition, limits, nominal derivatives).
    track : str or sequence of str, optional
        Outputs the PI regulator holds at their trim values (states, ``beta``, ``gamma``);
        default: as many as slow effectors from :data:`TRACK_PREFERENCE` (roll rate first,
        as seed 003).
    Q, R : float, sequence or array, optional
        PI weights: a scalar (times the identity), a diagonal, or a matrix; default the identity.
    estimates : {"ee", "fd"}
        Which estimates of an identify result to use.
    thrust : str or sequence of str, optional
        Engine inputs for the thrust-only check; default the model's inputs among
        ``throttle thrust thrust_diff`` (no check when it has none).
    steer : str or sequence of str, optional
        Steering outputs of the thrust-only check; default bank angle (lateral) and
        flight-path angle (longitudinal).
    samples : int
        Draws of the sampling check of the uncertainty propagation (0: linearised only).
    seed : int
        Seed of the draws.
    confidence : float
        Level of the intervals and of the "feasible with confidence" checks.
    duration_s, dt : float
        Length and step of the time responses, s.
    mixer_tolerance : float
        Residual ratio ‖(I − B₂B₂⁺)B₁u₁‖ / ‖B₁u₁‖ the mixer may leave.

    Returns
    -------
    AccommodationResult

    Raises
    ------
    ConfigError, ReaderError
        One line naming the setting, file or input at fault.
    """
    # one BLAS thread: the matrices are tiny, and BLAS threads fighting over the cores made
    # each of the sampling's Riccati solves several times slower (as for process_flight)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        return _accommodate(source, failure, slow, method, aircraft, track, Q, R, estimates, thrust, steer,
                            samples, seed, confidence, duration_s, dt, mixer_tolerance)


def _accommodate(source: Any, failure: Any, slow: Any, method: str, aircraft: Any, track: Any, Q: Any, R: Any,
                 estimates: str, thrust: Any, steer: Any, samples: int, seed: int, confidence: float,
                 duration_s: float, dt: float, mixer_tolerance: float) -> AccommodationResult:
    """:func:`accommodate` (its BLAS thread limit set)."""
    if method not in ("both",) + METHODS:
        raise ConfigError(f"--method {method!r}: use mixer, pi or both")
    methods = METHODS if method == "both" else (method,)
    if not 0.0 < confidence < 1.0:
        raise ConfigError(f"confidence = {confidence!r} must lie between 0 and 1")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 0:
        raise ConfigError(f"--samples must be an integer >= 0, got {samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"--seed must be an integer >= 0, got {seed!r}")
    if not (math.isfinite(duration_s) and math.isfinite(dt) and 0 < dt <= duration_s / 2):
        raise ConfigError(f"response duration {duration_s!r} s and step {dt!r} s: need 0 < dt <= duration / 2")
    if not mixer_tolerance > 0:
        raise ConfigError(f"mixer tolerance must be positive, got {mixer_tolerance!r}")

    src = open_source(source, aircraft, estimates)
    fails = parse_failures(failure)
    failed = tuple(f.name for f in fails)
    for n in failed:
        if n not in src.inputs:
            raise ConfigError(f"--failure {n}: {src.description} has no input {n!r} (inputs: {', '.join(src.inputs)})")
    thrust_names = parse_names(thrust, "--thrust")
    if thrust_names is None:
        thrust_names = tuple(u for u in src.inputs if u in THRUST_INPUTS and u not in failed)
    slow_names = parse_names(slow, "--slow")
    if slow_names is None:
        slow_names = tuple(u for u in src.inputs if u not in failed and u not in THRUST_INPUTS
                           and not _overlaps(u, failed))
        if not slow_names:
            raise ConfigError(f"{src.description}: no healthy input left as a slow effector; give --slow")
    for n in slow_names + thrust_names:
        if n not in src.inputs:
            raise ConfigError(f"{src.description}: no input {n!r} (inputs: {', '.join(src.inputs)})")
    for n in slow_names:
        if n in failed or _overlaps(n, failed):
            raise ConfigError(f"--slow {n}: it is (part of) a stuck effector ({', '.join(failed)})")
    needed = tuple(dict.fromkeys(failed + slow_names + thrust_names))

    if src.derivative_based:
        axes = {axis_of_input(u) for u in needed}
        axis = "both" if ("both" in axes or len(axes) > 1) else axes.pop()
        model = src.model(states_for(axis), needed)
    else:
        model = src.model(src.states, needed)
    states = model.states

    # -- what to compute ---------------------------------------------------------------
    u1 = np.array([f.position - float(model.trim_inputs.get(f.name, 0.0)) for f in fails])
    i_failed = tuple(model.input_index(n) for n in failed)
    i_slow = tuple(model.input_index(n) for n in slow_names)
    i_thrust = tuple(model.input_index(n) for n in thrust_names)
    k = len(slow_names)
    B2 = model.B[:, list(i_slow)]
    tracked = parse_names(track, "--track")
    if tracked is None and "pi" in methods:
        tracked = _default_tracking(model, B2, k)
    tracked = tracked or ()
    C = np.array([model.output_row(o) for o in tracked]) if tracked else np.zeros((0, len(states)))
    if "pi" in methods:
        check_pi_structure(model.A, B2, C, f"--track {','.join(tracked)} with --slow {','.join(slow_names)}")
    Qm = _weight(Q, len(tracked), "Q")
    Rm = _weight(R, k, "R")
    steer_names: tuple[str, ...] = ()
    Cs = np.zeros((0, len(states)))
    if thrust_names:
        steer_names = parse_names(steer, "--steer") or default_steer_outputs(states)
        Cs = np.array([model.output_row(o) for o in steer_names])
    lim = model.limits
    scale = np.array([0.5 * (lim.get(s)[1] - lim.get(s)[0]) if lim.get(s) else 1.0 for s in states])
    auth = np.array([0.5 * (lim.get(u)[1] - lim.get(u)[0]) if lim.get(u) else 1.0 for u in thrust_names])
    plan = _Plan(i_failed, u1, i_slow, methods, C, Qm, Rm, i_thrust, Cs, scale, auth, states, model.inputs,
                 slow_names, thrust_names, steer_names)

    # -- the analysis at the estimates and its uncertainty ------------------------------
    values0, obj = _evaluate(model.A, model.B, plan)
    params = model.parameters

    def fn(theta: np.ndarray) -> dict[str, float]:
        A, B = model.at(theta)
        try:
            vals, _ = _evaluate(A, B, plan)
        except np.linalg.LinAlgError:
            raise ConfigError("singular model at a parameter draw") from None
        # a draw may lose an output (a singular A): keep the names, mark it missing
        return {n: vals.get(n, float("nan")) for n in values0}

    prop = propagate(fn, params.values, params.cov, samples if len(params) else 0, seed, confidence)
    warnings: list[str] = list(src.info.get("warnings", ()))
    if prop.n_failed:
        warnings.append(f"{prop.n_failed} of {prop.n_samples} parameter draws gave no answer (the regulator "
                        f"could not be designed or the model was singular): the sampled intervals leave them out")
    nonlin = [n for n in prop.nonlinear() if not n.startswith(("mixer.residual.", "disturbance.", "model."))]
    if "mixer.residual_ratio" in nonlin:
        # a norm is skewed near its bounds; it matters only when its spread reaches the tolerance
        i = prop.index("mixer.residual_ratio")
        spread = 3.0 * max(prop.stderr[i], prop.sample_std[i])
        if abs(prop.values[i] - mixer_tolerance) > spread:
            nonlin.remove("mixer.residual_ratio")
    if nonlin:
        shown = ", ".join(nonlin[:6]) + (" ..." if len(nonlin) > 6 else "")
        warnings.append(f"the linearised uncertainty does not hold over the parameters' spread for {shown} "
                        f"(sampled and linearised σ or mean disagree): use the sampled intervals")
    z = normal_quantile(confidence)

    def q(key: str, name: str, unit: str) -> Quantity:
        i = prop.index(key)
        v, s = float(prop.values[i]), float(prop.stderr[i])
        if prop.sample_std is not None:
            return Quantity(name, v, s, unit, v - z * s, v + z * s, float(prop.sample_std[i]),
                            float(prop.sample_low[i]), float(prop.sample_high[i]))
        return Quantity(name, v, s, unit, v - z * s, v + z * s)

    disturbance = tuple(q(f"disturbance.{s}", s, _rate_unit(s)) for s in states)
    answers: dict[str, MethodAnswer] = {}
    if "mixer" in methods:
        answers["mixer"] = _mixer_answer(model, plan, prop, q, z, mixer_tolerance)
    if "pi" in methods:
        answers["pi"] = _pi_answer(model, plan, prop, q, z, obj["pi"], tracked)
    thrust_ans, thrust_note = None, ""
    if thrust_names:
        thrust_ans = _thrust_answer(model, plan, obj["thrust"], q, z)
    else:
        thrust_note = f"the model has no engine input ({', '.join(THRUST_INPUTS)}): no thrust-only check"
    responses = simulate_responses(
        model.A, B2, obj_disturbance(model, plan), duration_s, dt, states, slow_names,
        u2_mixer=obj["mixer"].u2 if "mixer" in obj else None,
        u2_pi=obj["pi_ss"].u2 if "pi_ss" in obj else None,
        design=obj.get("pi"))
    settings = {"method": method, "estimates": estimates, "samples": int(samples), "seed": int(seed),
                "confidence": confidence, "duration_s": duration_s, "dt_s": dt, "mixer_tolerance": mixer_tolerance,
                "source": src.description, "source_kind": src.kind, **{k_: v for k_, v in src.info.items()
                                                                        if k_ not in ("warnings",)}}
    return AccommodationResult(model, fails, slow_names, tuple(tracked), Qm, Rm, disturbance, answers, thrust_ans,
                               prop, responses, settings, tuple(dict.fromkeys(warnings)), model.notes, thrust_note)


def obj_disturbance(model: LinearModel, plan: _Plan) -> np.ndarray:
    """B₁u₁ at the estimates."""
    return model.B[:, list(plan.failed)] @ plan.u1


def _overlaps(name: str, failed: Sequence[str]) -> bool:
    """``de`` is both stabilator sides: it overlaps a failed ``de_left`` (and the reverse)."""
    sides = {"de": {"de_left", "de_right"}}
    return any(name in sides.get(f, ()) or f in sides.get(name, ()) for f in failed)


def _rate_unit(state: str) -> str:
    u = unit_of(state)
    return {"rad": "rad/s", "rad/s": "rad/s^2", "m/s": "m/s^2"}.get(u, f"({u})/s" if u else "")


def _weight(w: Any, n: int, what: str) -> np.ndarray:
    """A PI weight from a scalar, a diagonal or a matrix."""
    if w is None:
        return np.eye(n)
    try:
        a = np.array(w, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"PI weight {what} must be numbers, got {w!r}") from None
    if a.ndim == 0:
        return float(a) * np.eye(n)
    if a.ndim == 1 and a.size == n:
        return np.diag(a)
    if a.shape == (n, n):
        return a
    raise ConfigError(f"PI weight {what} must be a scalar, {n} diagonal values or a {n}×{n} matrix, got shape {a.shape}")


def _default_tracking(model: LinearModel, B2: np.ndarray, k: int) -> tuple[str, ...]:
    """As many outputs as slow effectors, from TRACK_PREFERENCE, each keeping the structure stabilisable."""
    chosen: list[str] = []
    for o in TRACK_PREFERENCE:
        if len(chosen) == k:
            break
        try:
            rows = np.array([model.output_row(x) for x in chosen + [o]])
            check_pi_structure(model.A, B2, rows)
        except FdtoolError:
            continue
        chosen.append(o)
    if not chosen:
        raise ConfigError("no output can be held by these slow effectors; give --track")
    return tuple(chosen)


def _absolute_state(model: LinearModel, s: str, v: float) -> float:
    return float(model.trim_states.get(s, 0.0)) + v if s in ("alpha", "theta", "u") else v


def _state_checks(model: LinearModel, trim: Sequence[Quantity], z: float) -> list[LimitCheck]:
    return [check_limit(t.name, _absolute_state(model, t.name, t.value), t.stderr, model.limits, z)
            for t in trim if model.limits.get(t.name) is not None]


def _command_checks(model: LinearModel, cmds: Sequence[Quantity], z: float) -> list[LimitCheck]:
    return [check_limit(c.name, float(model.trim_inputs.get(c.name, 0.0)) + c.value, c.stderr, model.limits, z)
            for c in cmds]


def _mixer_answer(model: LinearModel, plan: _Plan, prop: Propagated, q: Any, z: float, tol: float) -> MethodAnswer:
    cmds = tuple(q(f"mixer.u2.{n}", n, unit_of(n)) for n in plan.slow_names)
    has_x = f"mixer.x.{plan.states[0]}" in prop.names
    trim = tuple(q(f"mixer.x.{s}", s, unit_of(s)) for s in plan.states) if has_x else ()
    ratio = q("mixer.residual_ratio", "residual_ratio", "1")
    checks = _command_checks(model, cmds, z) + _state_checks(model, trim, z)
    feas, feas_c = all_feasible(checks), all_feasible(checks, True)
    small = ratio.value <= tol
    states_ok = all_feasible(_state_checks(model, trim, z))
    reasons = [f"residual {ratio.value:.3g} of the failure's force/moment ({'within' if small else 'above'} {tol:g})"]
    if not has_x:
        reasons.append("A is singular: no steady state")
    elif states_ok is False:
        bad = [c.name for c in _state_checks(model, trim, z) if not c.feasible]
        reasons.append(f"the steady state it leaves is beyond the limits of {', '.join(bad)}")
    if feas is False:
        bad = [c.name for c in _command_checks(model, cmds, z) if c.feasible is False]
        if bad:
            reasons.append(f"commands beyond the limits of {', '.join(bad)}")
    accepted = bool(small and has_x and states_ok is not False and feas is not False)
    res = np.array([prop.estimate(f"mixer.residual.{s}")[0] for s in plan.states])
    return MethodAnswer("mixer", cmds, trim, tuple(checks), feas, feas_c, accepted, "; ".join(reasons),
                        {"residual_ratio": ratio, "residual": res})


def _pi_answer(model: LinearModel, plan: _Plan, prop: Propagated, q: Any, z: float, design: PIDesign,
               tracked: Sequence[str]) -> MethodAnswer:
    cmds = tuple(q(f"pi.u2.{n}", n, unit_of(n)) for n in plan.slow_names)
    trim = tuple(q(f"pi.x.{s}", s, unit_of(s)) for s in plan.states)
    checks = _command_checks(model, cmds, z) + _state_checks(model, trim, z)
    feas, feas_c = all_feasible(checks), all_feasible(checks, True)
    slowest = float(np.max(design.eigenvalues.real))
    reasons = [f"closed loop stable (slowest pole {slowest:.3g} 1/s: time constant {-1.0 / slowest:.3g} s), "
               f"holds {', '.join(tracked)}"]
    if feas is False:
        bad = [c.name for c in checks if c.feasible is False]
        reasons.append(f"beyond the limits of {', '.join(bad)}")
    elif feas_c is False:
        bad = [c.name for c in checks if c.feasible_confident is False]
        reasons.append(f"within the limits, but the {prop.confidence:.0%} interval of {', '.join(bad)} is not")
    return MethodAnswer("pi", cmds, trim, tuple(checks), feas, feas_c, feas is not False, "; ".join(reasons),
                        {"K1": design.K1, "K2": design.K2, "eigenvalues": design.eigenvalues,
                         "tracked": tuple(tracked), "slowest_pole": q("pi.slowest_pole", "slowest_pole", "1/s")})


def _thrust_answer(model: LinearModel, plan: _Plan, chk: Any, q: Any, z: float) -> ThrustAnswer:
    margin = q("thrust.margin", "margin", "1")
    gains = tuple(q(f"thrust.gain.{o}/{u}", f"{o}/{u}", "") for o in plan.steer for u in plan.thrust_names)
    trim: tuple[Quantity, ...] = ()
    checks: list[LimitCheck] = []
    if chk.trim is not None:
        trim = tuple(q(f"thrust.u.{u}", u, unit_of(u)) for u in plan.thrust_names)
        checks = _command_checks(model, trim, z)
    # steady range of each steering output within the limits, from the thrust-trimmed state
    lim = model.limits
    du_lo, du_hi = [], []
    for j, u in enumerate(plan.thrust_names):
        l = lim.get(u)
        used = float(model.trim_inputs.get(u, 0.0)) + (trim[j].value if trim else 0.0)
        du_lo.append(l[0] - used if l else -np.inf)
        du_hi.append(l[1] - used if l else np.inf)
    ranges: dict[str, tuple[Quantity, Quantity]] = {}
    if np.all(np.isfinite(chk.dc_gain)):
        y0 = plan.Cs @ chk.trim.x if chk.trim is not None else np.zeros(len(plan.steer))
        lo, hi = steer_range(chk.dc_gain, y0, np.array(du_lo), np.array(du_hi))
        for i, o in enumerate(plan.steer):
            # the range's σ: the gains' σ times the room used at each end
            g_sig = np.array([gains[i * len(plan.thrust_names) + j].stderr for j in range(len(plan.thrust_names))])
            span_lo = np.where(chk.dc_gain[i] * np.array(du_lo) <= chk.dc_gain[i] * np.array(du_hi),
                               np.array(du_lo), np.array(du_hi))
            span_hi = np.where(chk.dc_gain[i] * np.array(du_lo) > chk.dc_gain[i] * np.array(du_hi),
                               np.array(du_lo), np.array(du_hi))
            with np.errstate(invalid="ignore"):
                s_lo = float(np.sqrt(np.nansum((g_sig * span_lo) ** 2)))
                s_hi = float(np.sqrt(np.nansum((g_sig * span_hi) ** 2)))
            u = unit_of(o)
            ranges[o] = (Quantity(f"{o} low", float(lo[i]), s_lo, u, lo[i] - z * s_lo, lo[i] + z * s_lo),
                         Quantity(f"{o} high", float(hi[i]), s_hi, u, hi[i] - z * s_hi, hi[i] + z * s_hi))
    can_trim = None if chk.trim is None else all_feasible(checks)
    if chk.trim is not None and can_trim is None:
        can_trim = True  # no limits given: the commands exist; the report says limits were not checked
    finite = all(np.isfinite(r[0].value) and np.isfinite(r[1].value) for r in ranges.values())
    can_steer = bool(chk.controllable and chk.steerable) if ranges else False
    if ranges and can_steer and finite:
        # must reach both sides of the trim (turn both ways, climb and descend)
        y0 = plan.Cs @ chk.trim.x if chk.trim is not None else np.zeros(len(plan.steer))
        can_steer = all(r[0].value < y0[i] < r[1].value for i, r in enumerate(ranges.values()))
    parts = [f"{'controllable' if chk.controllable else 'NOT controllable'} (margin {margin.value:.3g} ± "
             f"{margin.stderr:.2g}, weakest mode {fmt_eigenvalue(chk.eigenvalues[int(np.argmin(chk.mode_margins))])})"]
    if chk.trim is None:
        parts.append(f"cannot trim: {chk.trim_note}")
    else:
        parts.append("can trim within the limits" if can_trim else "trim commands beyond the limits")
    parts.append(("can steer " if can_steer else "cannot steer ") + ", ".join(plan.steer))
    return ThrustAnswer(plan.thrust_names, plan.steer, margin,
                        tuple((complex(e), float(m)) for e, m in zip(chk.eigenvalues, chk.mode_margins)),
                        chk.controllable, chk.steerable, gains, trim, tuple(checks), ranges, can_trim, can_steer,
                        "; ".join(parts))




__all__ = ["AccommodationResult", "MethodAnswer", "Quantity", "ThrustAnswer", "accommodate"]
