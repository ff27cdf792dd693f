"""Time-domain output error: maximum likelihood on simulated model outputs.

The model (:mod:`fdtool.dynamics`) is simulated over each maneuver from its
initial state with the measured inputs; the free parameters maximise the
likelihood of the measured outputs with the measurement-noise covariance R
re-estimated every iteration (:func:`fdtool.estimation.ml.maximum_likelihood`,
Gauss–Newton or Levenberg–Marquardt).  Jategaonkar (2015) ch. 4; Klein & Morelli
(2006) §6.

Several maneuvers are fitted together: the aerodynamic parameters are shared;
initial states and biases are, per the settings, estimated for each maneuver
(``own``), estimated once for all (``shared``) or held (``fixed``).  A maneuver's
fixed initial state is, in this order, the one the :class:`Maneuver` gives, the
model's ``initial_states``, or the first measured sample of the output of the same
name (0 when there is none).

Sensitivities are the exact sensitivity equations for linear models
(``sensitivities = "analytic"``) or central (or forward) differences with steps
``rel_step · max(|θ|, 1)`` on one batched simulation of all perturbed parameter
sets.  σ: Cramér–Rao bound and the coloured-residual correction, both reported;
the table's standard error is chosen by ``cov_type``.  The residuals' whiteness
(autocorrelation band and Ljung–Box test) is reported per output.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError, DataQualityWarning, EstimationError
from ..dynamics.integrate import simulate, simulate_sensitivities
from ..dynamics.model import DynamicModel
from .ml import ALGORITHMS, NOISE_MODELS, MLFit, MLSettings, maximum_likelihood
from .model_results import ModelFitExtra, settings_from_mapping, stderr_table
from .results import EstimationResult
from .whiteness import residual_whiteness

SCOPES = ("own", "shared", "fixed")
SENSITIVITIES = ("auto", "analytic", "central", "forward")


@dataclass(frozen=True)
class Maneuver:
    """One record for output error: uniformly sampled inputs and measured outputs.

    Attributes
    ----------
    time : numpy.ndarray
        Sample times, s (uniform).
    inputs : numpy.ndarray
        ``(N, n_u)`` in the model's input order (SI, rad).
    outputs : numpy.ndarray
        ``(N, n_y)`` measured, in the model's output order (SI, rad).
    x0 : mapping of str to float
        Known initial states (used when they are fixed).
    name : str
        Label (``"fAttasElv1"``, ``"12.0-40.0 s"``).
    """

    time: np.ndarray
    inputs: np.ndarray
    outputs: np.ndarray
    x0: Mapping[str, float] = field(default_factory=dict)
    name: str = ""

    def __post_init__(self) -> None:
        t = np.asarray(self.time, dtype=float).ravel()
        u = np.asarray(self.inputs, dtype=float)
        z = np.asarray(self.outputs, dtype=float)
        u = u.reshape(t.size, -1) if u.size or t.size == 0 else np.zeros((t.size, 0))
        z = z.reshape(t.size, -1)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "inputs", u)
        object.__setattr__(self, "outputs", z)
        object.__setattr__(self, "x0", {str(k): float(v) for k, v in dict(self.x0).items()})
        where = f"maneuver {self.name or ''}".strip()
        if t.size < 3:
            raise EstimationError(f"{where}: {t.size} samples, at least 3 needed")
        d = np.diff(t)
        if not np.all(d > 0) or np.ptp(d) > 1e-6 * max(float(np.mean(d)), 1e-12) + 1e-9:
            raise EstimationError(f"{where}: the sample times are not uniform (resample the flight first)")
        for label, a in (("inputs", u), ("outputs", z)):
            if not np.all(np.isfinite(a)):
                raise EstimationError(f"{where}: the {label} contain NaN or infinite samples")

    @property
    def dt(self) -> float:
        """Sample interval, s."""
        return float((self.time[-1] - self.time[0]) / (self.time.size - 1))

    def __len__(self) -> int:
        return int(self.time.size)

    @classmethod
    def from_signals(cls, model: DynamicModel, time: Any, signals: Mapping[str, Any], x0: Mapping[str, float] | None = None,
                     name: str = "") -> "Maneuver":
        """Build from a mapping of channel name → samples holding the model's inputs and outputs.

        Raises
        ------
        EstimationError
            A model input or output is missing from ``signals``.
        """
        missing = [c for c in (*model.inputs, *model.outputs) if c not in signals]
        if missing:
            raise EstimationError(f"maneuver {name!r}: no channel(s) {', '.join(missing)} for model "
                                  f"{model.name!r} (inputs {', '.join(model.inputs) or 'none'}; outputs "
                                  f"{', '.join(model.outputs)})")
        t = np.asarray(time, dtype=float)
        u = np.column_stack([np.asarray(signals[c], dtype=float) for c in model.inputs]) if model.inputs \
            else np.zeros((t.size, 0))
        z = np.column_stack([np.asarray(signals[c], dtype=float) for c in model.outputs])
        return cls(t, u, z, x0 or {}, name)


def maneuvers_from_flight(flight: Any, model: DynamicModel | None, ranges: Sequence[tuple[float, float]],
                          inputs: Sequence[str] | None = None, outputs: Sequence[str] | None = None) -> list[Maneuver]:
    """One :class:`Maneuver` per time range of a uniform canonical flight.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (SI units, radians).
    model : DynamicModel or None
        Its inputs and outputs name the channels (or give ``inputs`` and ``outputs``).
    ranges : sequence of (float, float)
        Time ranges, s from the flight start.
    inputs, outputs : sequence of str, optional
        Channels, when there is no model (a transfer function's input and output).
    """
    ins = tuple(model.inputs) if model is not None else tuple(inputs or ())
    outs = tuple(model.outputs) if model is not None else tuple(outputs or ())
    missing = [c for c in (*ins, *outs) if c not in flight]
    if missing:
        what = f"model {model.name!r}" if model is not None else "the fit"
        raise EstimationError(f"{flight.meta.get('path') or flight.flight_id}: no channel(s) {', '.join(missing)} "
                              f"that {what} needs")
    out = []
    for t0, t1 in ranges:
        # a hair of slack: a range ending on the last sample's time (60.04 s) must keep that sample
        # although the grid puts it at 60.040000000000006 s
        seg = flight.slice(t0 - 1e-6, t1 + 1e-6)
        t = np.asarray(seg.time, dtype=float)
        u = np.column_stack([seg.values(c) for c in ins]) if ins else np.zeros((t.size, 0))
        z = np.column_stack([seg.values(c) for c in outs])
        out.append(Maneuver(t, u, z, name=f"{t0:.2f}-{t1:.2f} s"))
    return out


@dataclass(frozen=True)
class OutputErrorSettings:
    """Settings of :func:`fit_output_error`.

    Attributes
    ----------
    algorithm : {"gauss-newton", "levenberg-marquardt"}
    max_iter : int
    tol : float
        Relative change of det R ending the search (twice in a row).
    step_tol : float
        Largest step in standard errors ending the search.
    noise : {"diagonal", "full"}
        Residual covariance re-estimated each iteration: diagonal (FVSysID) or full.
    sensitivities : {"auto", "analytic", "central", "forward"}
        ``auto``: analytic for linear models, central differences otherwise.
    rel_step : float
        Finite-difference step relative to max(|θ|, 1) (default 1e-5 central, use ~1e-7 forward).
    initial_states : {"own", "shared", "fixed"}
        x(0) of each maneuver estimated, one estimated for all, or held.
    initial_state_overrides : mapping of str to str
        Per state, overriding ``initial_states`` (``{"V": "fixed"}``).
    biases : {"own", "shared", "fixed"}
        Parameters marked ``bias``: one per maneuver, one for all, or held.
    free, fixed : tuple of str
        Parameters to free or to hold, overriding the model's flags.
    cov_type : {"colored", "conventional"}
        Standard error of the table: coloured-residual corrected (floored at the
        Cramér–Rao bound) or the Cramér–Rao bound.
    confidence : float
        Level of the intervals.
    """

    algorithm: str = "gauss-newton"
    max_iter: int = 50
    tol: float = 1e-8
    step_tol: float = 1e-4
    noise: str = "diagonal"
    sensitivities: str = "auto"
    rel_step: float = 1e-5
    initial_states: str = "own"
    initial_state_overrides: Mapping[str, str] = field(default_factory=dict)
    biases: str = "own"
    free: tuple[str, ...] = ()
    fixed: tuple[str, ...] = ()
    cov_type: str = "colored"
    confidence: float = 0.95

    def __post_init__(self) -> None:
        def one(key: str, allowed: Sequence[str]) -> None:
            v = getattr(self, key)
            if v not in allowed:
                raise ConfigError(f"output error: {key} = {v!r}: use one of {', '.join(allowed)}")

        one("algorithm", ALGORITHMS)
        one("noise", [n for n in NOISE_MODELS if n != "fixed"])
        one("sensitivities", SENSITIVITIES)
        one("initial_states", SCOPES)
        one("biases", SCOPES)
        one("cov_type", ("colored", "conventional"))
        for k, v in dict(self.initial_state_overrides).items():
            if v not in SCOPES:
                raise ConfigError(f"output error: initial_state_overrides.{k} = {v!r}: use one of {', '.join(SCOPES)}")
        if not 0.0 < self.confidence < 1.0:
            raise ConfigError(f"output error: confidence = {self.confidence!r} must lie between 0 and 1")
        if not (math.isfinite(self.rel_step) and 0 < self.rel_step < 0.1):
            raise ConfigError(f"output error: rel_step = {self.rel_step!r} must lie between 0 and 0.1")
        object.__setattr__(self, "free", tuple(self.free))
        object.__setattr__(self, "fixed", tuple(self.fixed))
        object.__setattr__(self, "initial_state_overrides", dict(self.initial_state_overrides))
        MLSettings(self.algorithm, self.max_iter, self.tol, self.step_tol, 10, self.noise)  # checks the rest

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any] | None, where: str = "output error settings",
                     base: "OutputErrorSettings | None" = None) -> "OutputErrorSettings":
        """From a TOML table (the model's ``[dynamics.<name>.fit]``), over ``base``; unknown keys are errors."""
        return settings_from_mapping(base or cls(), d, where)

    def ml_settings(self) -> MLSettings:
        """The engine settings."""
        return MLSettings(self.algorithm, self.max_iter, self.tol, self.step_tol, 10, self.noise)

    def to_dict(self) -> dict[str, Any]:
        """Plain form."""
        import dataclasses

        d = dataclasses.asdict(self)
        d["free"], d["fixed"] = list(self.free), list(self.fixed)
        return d


class _Layout:
    """Where each free quantity of the estimation sits: model parameters and initial states per maneuver.

    Global vector: shared free parameters, then per-maneuver ones (own biases,
    own initial states), in a fixed order that names the table's rows.
    """

    def __init__(self, model: DynamicModel, maneuvers: Sequence[Maneuver], st: OutputErrorSettings) -> None:
        self.model = model
        nm = len(maneuvers)
        unknown = [n for n in (*st.free, *st.fixed) if n not in model.parameter_names]
        if unknown:
            raise ConfigError(f"output error: free/fixed name(s) {', '.join(unknown)} are not parameters of model "
                              f"{model.name!r} ({', '.join(model.parameter_names)})")
        both = set(st.free) & set(st.fixed)
        if both:
            raise ConfigError(f"output error: {', '.join(sorted(both))} both freed and fixed")
        bad_x0 = set(st.initial_state_overrides) - set(model.states)
        if bad_x0:
            raise ConfigError(f"output error: initial_state_overrides for {', '.join(sorted(bad_x0))}, "
                              f"which are not states of {model.name!r}")
        self.names: list[str] = []
        self.recipe: list[str] = []
        self.units: list[str] = []
        self.start: list[float] = []
        self.lower: list[float] = []
        self.upper: list[float] = []
        # per maneuver: list of (global index, 'p' | 'x', local index)
        self.slots: list[list[tuple[int, str, int]]] = [[] for _ in range(nm)]
        self.base_p = [model.values() for _ in range(nm)]
        self.base_x0 = [self._x0(model, m) for m in maneuvers]
        suffix = (lambda k: f"_s{k + 1}") if nm > 1 else (lambda k: "")

        def add(name: str, recipe: str, unit: str, value: float, lo: float, hi: float,
                targets: Sequence[tuple[int, str, int]]) -> None:
            g = len(self.names)
            self.names.append(name)
            self.recipe.append(recipe)
            self.units.append(unit)
            self.start.append(value)
            self.lower.append(lo)
            self.upper.append(hi)
            for m, kind, i in targets:
                self.slots[m].append((g, kind, i))

        for i, p in enumerate(model.parameters):
            free = (p.free or p.name in st.free) and p.name not in st.fixed
            if not free:
                continue
            scope = st.biases if p.bias else "shared"
            if p.bias and p.name in st.free and scope == "fixed":
                scope = "own"
            if scope == "fixed":
                continue
            if scope == "shared":
                add(p.name, p.recipe_name, p.unit, p.value, p.lower, p.upper, [(m, "p", i) for m in range(nm)])
            else:
                for m in range(nm):
                    add(p.name + suffix(m), p.recipe_name + (suffix(m) if p.recipe_name else ""), p.unit, p.value,
                        p.lower, p.upper, [(m, "p", i)])
        for j, s in enumerate(model.states):
            scope = st.initial_state_overrides.get(s, st.initial_states)
            unit = model.output_units.get(s, "")
            if scope == "shared":
                add(f"x0_{s}", "", unit, float(self.base_x0[0][j]), -math.inf, math.inf,
                    [(m, "x", j) for m in range(nm)])
            elif scope == "own":
                for m in range(nm):
                    add(f"x0_{s}" + suffix(m), "", unit, float(self.base_x0[m][j]), -math.inf, math.inf,
                        [(m, "x", j)])
        self.n_free = len(self.names)
        if self.n_free == 0:
            raise EstimationError(f"model {model.name!r}: nothing to estimate (every parameter and initial state is fixed)")

    @staticmethod
    def _x0(model: DynamicModel, man: Maneuver) -> np.ndarray:
        x = np.zeros(model.n_states)
        for j, s in enumerate(model.states):
            if s in man.x0:
                x[j] = man.x0[s]
            elif s in model.initial_states:
                x[j] = model.initial_states[s]
            elif s in model.outputs:
                x[j] = man.outputs[0, model.outputs.index(s)]
        return x

    def unpack(self, theta: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
        """The model parameters and initial state of maneuver ``m`` for the global vector ``theta``."""
        p = self.base_p[m].copy()
        x = self.base_x0[m].copy()
        for g, kind, i in self.slots[m]:
            if kind == "p":
                p[i] = theta[g]
            else:
                x[i] = theta[g]
        return p, x


class OutputErrorPredictor:
    """The output-error prediction step: simulate the model over every maneuver (see :mod:`fdtool.estimation.ml`).

    Parameters
    ----------
    model : DynamicModel
    maneuvers : sequence of Maneuver
    layout : _Layout
    sensitivities : {"analytic", "central", "forward"}
    rel_step : float
    """

    def __init__(self, model: DynamicModel, maneuvers: Sequence[Maneuver], layout: _Layout, sensitivities: str,
                 rel_step: float) -> None:
        self.model = model
        self.maneuvers = list(maneuvers)
        self.layout = layout
        self.n_free = layout.n_free
        self.sensitivities = sensitivities
        self.rel_step = rel_step

    def predict(self, theta: np.ndarray) -> list[np.ndarray]:
        out = []
        for m, man in enumerate(self.maneuvers):
            p, x0 = self.layout.unpack(theta, m)
            out.append(simulate(self.model, p, x0, man.inputs, man.dt)[0])
        return out

    def predict_with_jacobian(self, theta: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        Ys, Js = [], []
        for m, man in enumerate(self.maneuvers):
            p, x0 = self.layout.unpack(theta, m)
            slots = self.layout.slots[m]
            J = np.zeros((len(man), self.model.n_outputs, self.n_free))
            if self.sensitivities == "analytic":
                free_p = [i for _, k, i in slots if k == "p"]
                free_x = [i for _, k, i in slots if k == "x"]
                cols = [g for g, k, _ in slots if k == "p"] + [g for g, k, _ in slots if k == "x"]
                Y, dY = simulate_sensitivities(self.model, p, x0, man.inputs, man.dt, free_p, free_x)
                J[:, :, cols] = dY
            else:
                central = self.sensitivities == "central"
                L = len(slots)
                k = 1 + (2 * L if central else L)
                P = np.repeat(p[None, :], k, axis=0)
                X = np.repeat(x0[None, :], k, axis=0)
                h = np.empty(L)
                for c, (g, kind, i) in enumerate(slots):
                    val = p[i] if kind == "p" else x0[i]
                    h[c] = self.rel_step * max(abs(val), 1.0)
                    arr = P if kind == "p" else X
                    if central:
                        arr[1 + 2 * c, i] += h[c]
                        arr[2 + 2 * c, i] -= h[c]
                    else:
                        arr[1 + c, i] += h[c]
                Yb = simulate(self.model, P, X, man.inputs, man.dt)
                Y = Yb[0]
                for c, (g, _, _) in enumerate(slots):
                    if central:
                        J[:, :, g] = (Yb[1 + 2 * c] - Yb[2 + 2 * c]) / (2.0 * h[c])
                    else:
                        J[:, :, g] = (Yb[1 + c] - Y) / h[c]
            Ys.append(Y)
            Js.append(J)
        return Ys, Js


def _r2(z: np.ndarray, y: np.ndarray) -> float:
    ss = float(np.sum((z - z.mean()) ** 2))
    return 1.0 - float(np.sum((z - y) ** 2)) / ss if ss > 0 else float("nan")


def fit_output_error(model: DynamicModel, maneuvers: Sequence[Maneuver], settings: OutputErrorSettings | None = None,
                     start: Mapping[str, float] | None = None) -> EstimationResult:
    """Output-error (maximum-likelihood) estimate of a model's free parameters from one or more maneuvers.

    Parameters
    ----------
    model : DynamicModel
        The model (its parameters' ``value`` are the start values, ``free`` and bounds apply).
    maneuvers : sequence of Maneuver
        Records with the model's inputs and outputs, each uniformly sampled.
    settings : OutputErrorSettings, optional
        Algorithm, noise model, sensitivities, initial states, biases, covariance type.
    start : mapping of str to float, optional
        Start values overriding the model's (e.g. the equation-error estimates).

    Returns
    -------
    EstimationResult
        ``method = "oe"``; ``table`` a :class:`~fdtool.estimation.model_results.ModelDerivativeTable`
        (free parameters, then estimated initial states); ``measured``/``modelled`` ``(N, n_y)``
        stacked over the maneuvers; ``fit`` with cost, det_R, r2 (mean over outputs), n,
        n_outputs, dof, iterations, converged; ``extra["model_fit"]`` a
        :class:`~fdtool.estimation.model_results.ModelFitExtra`; ``extra["segment_slices"]``.

    Raises
    ------
    EstimationError
        No maneuvers, mismatched shapes, a start that cannot be simulated, nothing free.
    ConfigError
        Bad settings.
    """
    st = settings or OutputErrorSettings()
    mans = list(maneuvers)
    if not mans:
        raise EstimationError(f"model {model.name!r}: no maneuvers to fit")
    for k, man in enumerate(mans):
        if man.inputs.shape[1] != model.n_inputs or man.outputs.shape[1] != model.n_outputs:
            raise EstimationError(f"maneuver {man.name or k + 1}: {man.inputs.shape[1]} inputs and "
                                  f"{man.outputs.shape[1]} outputs, model {model.name!r} has {model.n_inputs} and "
                                  f"{model.n_outputs}")
    dts = [m.dt for m in mans]
    if max(dts) - min(dts) > 1e-9 * max(dts):
        warnings.warn(f"model {model.name!r}: the maneuvers have different sample intervals ({min(dts):g} to "
                      f"{max(dts):g} s); each is simulated at its own", DataQualityWarning, stacklevel=2)
    if start:
        model = model.with_values(start)
    sens = st.sensitivities
    if sens == "auto":
        sens = "analytic" if model.is_linear else "central"
    if sens == "analytic" and not model.is_linear:
        raise ConfigError(f"output error: sensitivities = 'analytic' needs a linear model; {model.name!r} is "
                          f"{model.kind} (use 'central')")
    layout = _Layout(model, mans, st)
    pred = OutputErrorPredictor(model, mans, layout, sens, st.rel_step)
    ml: MLFit = maximum_likelihood(pred, [m.outputs for m in mans], np.array(layout.start), np.array(layout.lower),
                                   np.array(layout.upper), st.ml_settings(), names=layout.names)
    return _result(model, mans, layout, ml, st, "oe")


def _result(model: DynamicModel, mans: Sequence[Maneuver], layout: _Layout, ml: MLFit, st: OutputErrorSettings,
            method: str) -> EstimationResult:
    n_samples = sum(len(m) for m in mans)
    ny = model.n_outputs
    table, se_crb, se_col = stderr_table(layout.names, ml.theta, ml.cov_crb, ml.cov_colored, st.cov_type,
                                         st.confidence, n_samples * ny, layout.n_free, method, layout.units,
                                         model.name, layout.recipe)
    notes = list(ml.warnings)
    Z = np.concatenate([m.outputs for m in mans])
    Y = np.concatenate(ml.predictions)
    wh = tuple(residual_whiteness([v[:, j] for v in ml.residuals], model.outputs[j]) for j in range(ny))
    r2s = [_r2(Z[:, j], Y[:, j]) for j in range(ny)]
    for j, o in enumerate(model.outputs):
        if np.isfinite(r2s[j]) and r2s[j] < 0.5:
            notes.append(f"{model.name}: output {o} is poorly fitted (R² = {r2s[j]:.2f})")
    for w in notes:
        if "identifiable" not in w and "no information" not in w and "converge" not in w:
            warnings.warn(w, DataQualityWarning, stacklevel=3)
    lengths = np.cumsum([0] + [len(m) for m in mans])
    slices = [(int(a), int(b)) for a, b in zip(lengths[:-1], lengths[1:])]
    fixed = {p.name: p.value for p in model.parameters if p.name not in layout.names
             and not any(n.startswith(p.name + "_s") for n in layout.names)}
    full = []
    x0s = []
    for k in range(len(mans)):
        p, x = layout.unpack(ml.theta, k)
        full.append(p)
        x0s.append({s: float(x[j]) for j, s in enumerate(model.states)})
    extra_fit = ModelFitExtra(
        outputs=model.outputs, output_units=tuple(model.output_units.get(o, "") for o in model.outputs), R=ml.R,
        stderr_crb=se_crb, stderr_colored=se_col, correlation=table.correlation, history=ml.history,
        converged=ml.converged, iterations=ml.n_iter, message=ml.message, whiteness=wh,
        at_bounds=tuple(n for n, b in zip(layout.names, ml.at_bounds) if b), fixed=fixed, model=model.to_dict(),
        settings=st.to_dict(), initial_states=tuple(x0s), full_parameters=tuple(full))
    t_all = np.concatenate([m.time for m in mans])
    stats = {
        "cost": ml.cost, "det_R": float(np.linalg.det(ml.R)), "r2": float(np.nanmean(r2s)), "n": n_samples,
        "n_outputs": ny, "n_parameters": layout.n_free, "dof": table.dof, "iterations": ml.n_iter,
        "converged": bool(ml.converged), "n_segments": len(mans),
    }
    return EstimationResult(
        model=model.name, method=method, table=table, fit=stats, time=t_all, measured=Z, modelled=Y,
        regressors=(), correlation=table.correlation,
        segments=tuple((float(m.time[0]), float(m.time[-1])) for m in mans), warnings=tuple(notes),
        stderr_colored=se_col, segment_slices=tuple(slices),
        output_unit=", ".join(u for u in extra_fit.output_units if u),
        extra={"model_fit": extra_fit, "outputs": list(model.outputs), "model_object": model,
               "maneuver_names": [m.name for m in mans]},
    )
