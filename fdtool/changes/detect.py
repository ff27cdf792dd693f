"""Sequential change detection over the maneuvers of a flight (GLR on normalised innovations).

For one model, the maneuvers' estimates ``θ_1 … θ_n`` (each with its covariance ``C_i``)
arrive in time order.  After maneuver ``k`` every split "the parameters changed before
maneuver ``j``" is tested: ``θ̄`` and ``P``, the generalised-least-squares pool of the
maneuvers on each side and its covariance, give each parameter's change in σ,

    z_i = (θ̄_{j..k} − θ̄_{s..j−1})_i / √(P_{j..k} + P_{s..j−1})_ii,

(``s`` the first maneuver since the last change) and the statistic is ``T_jk = max_i z_i²``,
the generalised likelihood ratio of a change of one parameter (a Gaussian estimate with
known variance), maximised over the parameters.  An alarm is raised at the first ``k``
where ``max_j T_jk`` passes the threshold; the change then lies between maneuvers
``ĵ − 1`` and ``ĵ`` and the test restarts from ``ĵ`` (a second change can follow).

False alarms: the threshold is the χ²₁ quantile at ``1 − α / (N d)``, ``N`` the number of
``(j, k)`` pairs of every model in the flight and ``d`` the parameters of the test, so the
probability of any alarm in a flight without change is at most ``α`` (Bonferroni) when the
variances are right.
Each pool's covariance has a model-error term added once (it does not shrink with the
number of maneuvers: maneuvers of one flight share their model-structure error).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.special import chdtrc, chdtri

from .maneuver_fits import ManeuverEstimate
from .settings import ChangeSettings


@dataclass(frozen=True)
class ModelChange:
    """A change of one model's parameters found by the sequential test.

    Attributes
    ----------
    model : str
        Model name.
    after : int
        Index (in the model's own maneuver sequence) of the first maneuver after the change.
    t_low, t_high : float
        The change lies in this time range, s: from the start of the last maneuver window
        before it (its data may already be mixed) to the end of the first one after it.
    t_alarm : float
        Time the test passed its threshold (end of the window of the maneuver that raised
        it), s.
    statistic, threshold : float
        ``max_j T_jk`` (``max_i z_i²``) and the threshold it passed.
    dof : int
        Parameters tested.
    p_value : float
        Tail probability of the statistic for one split: ``d`` times the χ²₁ tail (at most 1;
        before the factor ``N`` of the splits).
    names : tuple of str
        Parameters tested.
    before, after_values : numpy.ndarray
        Pooled values before and after, their units.
    before_cov, after_cov : numpy.ndarray
        Their covariances (model error included).
    z : numpy.ndarray
        Per-parameter change in σ: ``(after − before) / √(var_a + var_b)``.
    """

    model: str
    after: int
    t_low: float
    t_high: float
    t_alarm: float
    statistic: float
    threshold: float
    dof: int
    p_value: float
    names: tuple[str, ...]
    before: np.ndarray
    after_values: np.ndarray
    before_cov: np.ndarray
    after_cov: np.ndarray
    z: np.ndarray

    def changed(self, z_min: float = 3.0) -> list[tuple[str, float]]:
        """``(name, z)`` of the parameters that moved by more than ``z_min`` σ, largest first."""
        pairs = [(n, float(z)) for n, z in zip(self.names, self.z) if abs(z) >= z_min]
        return sorted(pairs, key=lambda p: -abs(p[1]))


def _model_error(values: np.ndarray, settings: ChangeSettings) -> np.ndarray:
    return np.diag((settings.model_error_rel * np.abs(values)) ** 2 + settings.model_error_abs ** 2)


def pool(estimates: Sequence[ManeuverEstimate], names: Sequence[str],
         settings: ChangeSettings) -> tuple[np.ndarray, np.ndarray]:
    """Generalised-least-squares pool of several estimates of ``names``, model error added once.

    Each estimate informs the names it has (a rudder doublet has no ``Cl_da``: the aileron
    did not move): the pool adds ``Hᵀ C⁻¹ H`` and ``Hᵀ C⁻¹ θ`` over the estimates, ``H``
    selecting their names among ``names``.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Pooled values and covariance.
    """
    idx = {n: i for i, n in enumerate(names)}
    info = np.zeros((len(names), len(names)))
    vec = np.zeros(len(names))
    for e in estimates:
        mine = [n for n in e.names if n in idx]
        if not mine:
            continue
        v, c = e.subset(mine)
        ci = np.linalg.pinv(c)
        k = [idx[n] for n in mine]
        info[np.ix_(k, k)] += ci
        vec[k] += ci @ v
    P = np.linalg.pinv(info)
    theta = P @ vec
    return theta, P + _model_error(theta, settings)


def _shared(before: Sequence[ManeuverEstimate], after: Sequence[ManeuverEstimate]) -> list[str]:
    """Names estimated at least once on each side, in the first estimate's order."""
    seen_b = {n for e in before for n in e.names}
    seen_a = {n for e in after for n in e.names}
    order: list[str] = []
    for e in list(before) + list(after):
        order.extend(n for n in e.names if n not in order)
    return [n for n in order if n in seen_b and n in seen_a]


def n_tests(counts: Sequence[int], min_maneuvers: int = 1) -> int:
    """Number of ``(j, k)`` pairs the test makes over models with ``counts`` maneuvers each."""
    total = 0
    for n in counts:
        for k in range(min_maneuvers, n):
            total += k - min_maneuvers + 1
    return max(total, 1)


def glr(before: Sequence[ManeuverEstimate], after: Sequence[ManeuverEstimate],
        settings: ChangeSettings) -> tuple[float, list[str], tuple[np.ndarray, ...]]:
    """Test statistic of a change between the ``before`` and ``after`` maneuvers.

    ``T = max_i z_i²``, ``z_i`` the change of parameter ``i`` in σ of the difference: the
    GLR of a change of one parameter, maximised over the parameters (a union-intersection
    test).  The full-vector χ² would weigh the directions the estimates' correlations
    single out, and those correlations are the least reliable part of a short maneuver's
    covariance (a healthy flight's lateral-force model passed the χ²₆ threshold with no
    parameter moving by 1.5 σ); a failure moves a control derivative on its own.

    Returns
    -------
    (float, list of str, tuple)
        ``T``, the names tested and ``(θ_b, P_b, θ_a, P_a)``.
    """
    names = _shared(before, after)
    if not names:
        return 0.0, [], ()
    tb, Pb = pool(before, names, settings)
    ta, Pa = pool(after, names, settings)
    # poorly determined parameters are not tested: what a short maneuver makes of them follows
    # its spectrum (C_q absorbing C_α̇ differently in a doublet and a 3-2-1-1) more than the aircraft
    lim = settings.max_rel_stderr
    keep = [i for i in range(len(names))
            if np.sqrt(Pb[i, i]) <= lim * abs(tb[i]) + settings.model_error_abs
            and np.sqrt(Pa[i, i]) <= lim * abs(ta[i]) + settings.model_error_abs]
    if not keep:
        return 0.0, [], ()
    sub = np.ix_(keep, keep)
    names = [names[i] for i in keep]
    tb, Pb, ta, Pa = tb[keep], Pb[sub], ta[keep], Pa[sub]
    z = (ta - tb) / np.sqrt(np.diag(Pa) + np.diag(Pb))
    return float(np.max(z ** 2)), names, (tb, Pb, ta, Pa)


def threshold(n_names: int, level: float) -> float:
    """Threshold of ``max z²`` over ``n_names`` parameters at ``level`` (Bonferroni over them)."""
    return chi2_threshold(1, level / max(n_names, 1))


def detect_model_changes(estimates: Sequence[ManeuverEstimate], settings: ChangeSettings,
                         total_tests: int) -> list[ModelChange]:
    """Run the sequential test on one model's maneuvers (time order).

    Parameters
    ----------
    estimates : sequence of ManeuverEstimate
        One model's estimates, ordered by time.
    settings : ChangeSettings
    total_tests : int
        Tests made over the whole flight (:func:`n_tests`), for the per-test level.
    """
    out: list[ModelChange] = []
    est = list(estimates)
    m = int(settings.min_maneuvers)
    alpha = settings.false_alarm / max(total_tests, 1)
    s = 0
    k = s + m
    while k < len(est):
        best = None
        for j in range(s + m, k + 1):
            T, names, parts = glr(est[s:j], est[j:k + 1], settings)
            if not names:
                continue
            h = threshold(len(names), alpha)
            if T > h and (best is None or T - h > best[0] - best[1]):
                best = (T, h, j, names, parts)
        if best is None:
            k += 1
            continue
        T, h, j, names, (tb, Pb, ta, Pa) = best
        z = (ta - tb) / np.sqrt(np.diag(Pa) + np.diag(Pb))
        # the maneuvers that do not inform the parameter that moved most (a rudder doublet for
        # Cl_da) cannot place the change: it lies between the last one before and the first
        # one after that do, and the regime after starts with the latter
        key = names[int(np.argmax(np.abs(z)))]
        lo = max((i for i in range(s, j) if key in est[i].names), default=j - 1)
        j = min((i for i in range(j, k + 1) if key in est[i].names), default=j)
        out.append(ModelChange(
            model=est[k].model, after=j, t_low=est[lo].t_start, t_high=est[j].t_end, t_alarm=est[k].t_end,
            statistic=T, threshold=h, dof=len(names), p_value=min(1.0, len(names) * float(chdtrc(1, T))),
            names=tuple(names), before=tb, after_values=ta, before_cov=Pb, after_cov=Pa, z=z))
        s = j
        k = max(k + 1, s + m)
    return out


def group_by_model(estimates: Sequence[ManeuverEstimate]) -> dict[str, list[ManeuverEstimate]]:
    """Estimates per model, each list in time order."""
    out: dict[str, list[ManeuverEstimate]] = {}
    for e in sorted(estimates, key=lambda e: (e.t_start, e.model)):
        out.setdefault(e.model, []).append(e)
    return out


@dataclass(frozen=True)
class FlightChange:
    """A change of the aircraft: one time, every model compared across it.

    Attributes
    ----------
    t_low, t_high : float
        The change lies in this range, s (from the sequential test: the start of the last
        maneuver window before it to the end of the first one after it).
    t_alarm : float
        When the first model's test passed its threshold, s.
    trigger : ModelChange
        That model's test.
    models : tuple of ModelChange
        Every model with maneuvers on both sides, compared over the whole regimes before
        and after (up to the neighbouring changes); its ``statistic`` against its own
        ``threshold`` says whether that model changed.
    """

    t_low: float
    t_high: float
    t_alarm: float
    trigger: ModelChange
    models: tuple[ModelChange, ...]

    def changed_models(self) -> list[ModelChange]:
        """The models whose parameters changed significantly (their statistic above threshold)."""
        return [m for m in self.models if m.statistic > m.threshold]


def compare_models(before: Sequence[ManeuverEstimate], after: Sequence[ManeuverEstimate], settings: ChangeSettings,
             level: float, t_alarm: float) -> ModelChange | None:
    """One model compared over the maneuvers ``before`` and ``after`` a change (None: nothing shared)."""
    T, names, parts = glr(before, after, settings)
    if not names:
        return None
    tb, Pb, ta, Pa = parts
    z = (ta - tb) / np.sqrt(np.diag(Pa) + np.diag(Pb))
    return ModelChange(model=before[0].model, after=len(before), t_low=before[-1].t_start, t_high=after[0].t_end,
                       t_alarm=t_alarm, statistic=T, threshold=threshold(len(names), level), dof=len(names),
                       p_value=min(1.0, len(names) * float(chdtrc(1, T))), names=tuple(names), before=tb,
                       after_values=ta,
                       before_cov=Pb, after_cov=Pa, z=z)


def detect_changes(estimates: Sequence[ManeuverEstimate],
                   settings: ChangeSettings | None = None) -> list[FlightChange]:
    """Changes of the aircraft over a flight, in time order.

    Every model runs the sequential test from the last change on; the earliest alarm
    (any model) places a change, common to all models (a failure changes the aircraft at
    one time), and all tests restart after it.  Each change then compares every model over
    the regimes before and after it.  The per-test level is ``settings.false_alarm`` over
    all the tests of all the models (:func:`n_tests`).
    """
    settings = settings or ChangeSettings()
    groups = group_by_model(estimates)
    total = n_tests([len(v) for v in groups.values()], int(settings.min_maneuvers))
    level = per_test_level(settings, total)
    boundaries: list[tuple[float, ModelChange]] = []  # (first post-change window start, trigger)
    regime_start = -math.inf
    while True:
        first: ModelChange | None = None
        for ests in groups.values():
            regime = [e for e in ests if e.t_start >= regime_start]
            found = detect_model_changes(regime, settings, total)
            if found and (first is None or (found[0].t_alarm, -found[0].statistic) < (first.t_alarm, -first.statistic)):
                first = found[0]
        if first is None:
            break
        ests = [e for e in groups[first.model] if e.t_start >= regime_start]
        boundary = ests[first.after].t_start
        boundaries.append((boundary, first))
        regime_start = boundary
    out: list[FlightChange] = []
    edges = [-math.inf] + [b for b, _ in boundaries] + [math.inf]
    for i, (b, trig) in enumerate(boundaries):
        lo, hi = edges[i], edges[i + 2]
        models = []
        for ests in groups.values():
            before = [e for e in ests if lo <= e.t_start < b]
            after = [e for e in ests if b <= e.t_start < hi]
            if before and after:
                c = compare_models(before, after, settings, level, trig.t_alarm)
                if c is not None:
                    models.append(c)
        out.append(FlightChange(trig.t_low, trig.t_high, trig.t_alarm, trig,
                                tuple(sorted(models, key=lambda m: -m.statistic / m.threshold))))
    return out


def per_test_level(settings: ChangeSettings, total_tests: int) -> float:
    """The level of one test, ``α / N``."""
    return settings.false_alarm / max(total_tests, 1)


def chi2_threshold(dof: int, level: float) -> float:
    """χ²_dof quantile with upper tail ``level``."""
    if dof < 1 or not 0 < level < 1:
        return math.inf
    return float(chdtri(dof, level))
