"""The model interface of the model-based methods: states, inputs, outputs, parameters.

A :class:`DynamicModel` is the system

    ẋ = f(x, u, θ),    y = g(x, u, θ)

with named states ``x``, inputs ``u`` (controls, and measured signals used as
inputs such as β in a lateral model), outputs ``y`` and parameters ``θ``.  Every
evaluation is **batched** over a leading axis: ``x`` is ``(k, n_x)``, ``u``
``(k, n_u)`` (or ``(n_u,)``, broadcast) and ``θ`` ``(k, n_θ)``, so that the ``2 n + 1``
parameter sets of a central-difference Jacobian (or the sigma points of an
unscented filter) are simulated together at the cost of one.

The estimators need only this interface:

* output error simulates the model (:mod:`fdtool.dynamics.integrate`) and
  differentiates the simulation (finite differences, or the exact sensitivity
  equations of a :class:`~fdtool.dynamics.linear.LinearModel`);
* the filter-error method and the extended Kalman filter need, in addition,
  :meth:`DynamicModel.jacobians` (∂f/∂x, ∂f/∂θ, ∂g/∂x, ∂g/∂θ at one point), which
  are central differences here and exact for linear models.

Units: SI and radians inside (states, inputs and outputs in the canonical units of
``docs/interfaces.md``); the units of each parameter are whatever its model
equation gives them, and are stated in the config (``unit = "1/s"``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from .expressions import Expression

#: integrators of :mod:`fdtool.dynamics.integrate`
INTEGRATORS = ("rk4", "ab3")
#: how the inputs vary between samples within an integration step
INTERPOLATIONS = ("linear", "hold")


@dataclass(frozen=True)
class Parameter:
    """One model parameter.

    Attributes
    ----------
    name : str
        fdtool's name (``Cm_alpha``, ``L_p``, ``CD_0``; biases end in ``_0``).
    value : float
        Start value of the estimation (or the value of a fixed parameter).
    free : bool
        Estimated (True) or held at ``value``.
    lower, upper : float
        Bounds of the estimate (``-inf``/``inf``: none).
    unit : str
        Unit of the parameter (``"1/rad"``, ``"1/s"``, ``"m/s^2"``...).
    recipe_name : str
        The name a reference analysis (SIDPAC, FVSysID, a paper) gives it, shown beside.
    bias : bool
        A nuisance bias (trim offset of an output or a state equation): estimated once per
        maneuver unless the settings say otherwise.
    note : str
        Free text (e.g. ``"derivative with respect to V/V0"``).
    """

    name: str
    value: float
    free: bool = True
    lower: float = -math.inf
    upper: float = math.inf
    unit: str = ""
    recipe_name: str = ""
    bias: bool = False
    note: str = ""

    def __post_init__(self) -> None:
        if not math.isfinite(self.value):
            raise ConfigError(f"parameter {self.name!r}: start value {self.value!r} is not a finite number")
        if not self.lower < self.upper:
            raise ConfigError(f"parameter {self.name!r}: bounds [{self.lower}, {self.upper}] are empty")
        if not self.lower <= self.value <= self.upper:
            raise ConfigError(f"parameter {self.name!r}: start value {self.value} lies outside its bounds "
                              f"[{self.lower}, {self.upper}]")

    def to_dict(self) -> dict[str, Any]:
        """Plain form (JSON-ready; infinite bounds as None)."""
        return {"name": self.name, "value": self.value, "free": self.free,
                "lower": self.lower if math.isfinite(self.lower) else None,
                "upper": self.upper if math.isfinite(self.upper) else None,
                "unit": self.unit, "recipe_name": self.recipe_name, "bias": self.bias, "note": self.note}


def _batch(a: Any, n: int, what: str) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != n:
        raise ValueError(f"{what}: expected shape (k, {n}) or ({n},), got {np.shape(a)}")
    return arr


class DynamicModel:
    """Base class of the models (see the module docstring).

    Subclasses implement :meth:`_evaluate`; everything else (batching, output
    biases, Jacobians, parameter bookkeeping) is here.

    Parameters
    ----------
    name : str
        Model name (the results' ``model``).
    states, inputs, outputs : sequence of str
        Names, in the order of the arrays.
    parameters : sequence of Parameter
        Every parameter the equations use (free and fixed).
    constants : mapping of str to float
        Numbers the equations use (geometry, mass, flight condition...).
    initial_states : mapping of str to float, optional
        Default initial states (a maneuver may give its own; see the estimators' settings).
    integrator : {"rk4", "ab3"}
        Fourth-order Runge–Kutta or third-order Adams–Bashforth at the data rate.
    interpolation : {"linear", "hold"}
        Inputs between two samples: linear (FVSysID's RK4 takes the mean of u(k) and
        u(k+1) at the half step) or held at u(k) (zero-order hold).
    output_biases : mapping of str to str, optional
        Output → name of a parameter added to it (``{"ay": "ay_0"}``).
    output_units : mapping of str to str, optional
        Unit of each output (for tables and figures).
    description : str
        Free text.
    """

    kind = "model"
    #: estimator settings from the config's ``[fit]`` table (see :mod:`fdtool.dynamics.config`)
    fit_options: dict[str, Any] = {}

    def __init__(self, name: str, states: Sequence[str], inputs: Sequence[str], outputs: Sequence[str],
                 parameters: Sequence[Parameter], constants: Mapping[str, float] | None = None,
                 initial_states: Mapping[str, float] | None = None, integrator: str = "rk4",
                 interpolation: str = "linear", output_biases: Mapping[str, str] | None = None,
                 output_units: Mapping[str, str] | None = None, description: str = "") -> None:
        where = f"model {name!r}"
        self.name = str(name)
        self.states = tuple(states)
        self.inputs = tuple(inputs)
        self.outputs = tuple(outputs)
        self.parameters = tuple(parameters)
        self.constants = {str(k): float(v) for k, v in (constants or {}).items()}
        self.initial_states = {str(k): float(v) for k, v in (initial_states or {}).items()}
        self.output_biases = dict(output_biases or {})
        self.output_units = {o: str((output_units or {}).get(o, "")) for o in self.outputs}
        self.description = description
        if integrator not in INTEGRATORS:
            raise ConfigError(f"{where}: integrator = {integrator!r}: use one of {', '.join(INTEGRATORS)}")
        if interpolation not in INTERPOLATIONS:
            raise ConfigError(f"{where}: interpolation = {interpolation!r}: use one of {', '.join(INTERPOLATIONS)}")
        self.integrator = integrator
        self.interpolation = interpolation
        for label, names in (("states", self.states), ("inputs", self.inputs), ("outputs", self.outputs),
                             ("parameters", [p.name for p in self.parameters])):
            dup = sorted({n for n in names if list(names).count(n) > 1})
            if dup:
                raise ConfigError(f"{where}: {label} listed twice: {', '.join(dup)}")
        if not self.outputs:
            raise ConfigError(f"{where}: no outputs")
        self.parameter_names = tuple(p.name for p in self.parameters)
        self._pindex = {n: i for i, n in enumerate(self.parameter_names)}
        clash = set(self.parameter_names) & (set(self.states) | set(self.inputs) | set(self.constants))
        if clash:
            raise ConfigError(f"{where}: names used both as parameters and as states, inputs or constants: "
                              f"{', '.join(sorted(clash))}")
        for o, pname in self.output_biases.items():
            if o not in self.outputs:
                raise ConfigError(f"{where}: output bias for {o!r}, which is not an output ({', '.join(self.outputs)})")
            if pname not in self._pindex:
                raise ConfigError(f"{where}: output bias {pname!r} of {o!r} is not a declared parameter")
        unknown_x0 = set(self.initial_states) - set(self.states)
        if unknown_x0:
            raise ConfigError(f"{where}: initial states given for {', '.join(sorted(unknown_x0))}, "
                              f"which are not states ({', '.join(self.states)})")
        self._bias_slots = [(self.outputs.index(o), self._pindex[p]) for o, p in self.output_biases.items()]

    # -- sizes and parameters -------------------------------------------------------

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.states)

    @property
    def n_inputs(self) -> int:
        """Number of inputs."""
        return len(self.inputs)

    @property
    def n_outputs(self) -> int:
        """Number of outputs."""
        return len(self.outputs)

    @property
    def n_parameters(self) -> int:
        """Number of parameters (free and fixed)."""
        return len(self.parameters)

    @property
    def is_linear(self) -> bool:
        """True when f and g are linear in x and u with parameter-only matrices (exact sensitivities)."""
        return False

    def parameter(self, name: str) -> Parameter:
        """The :class:`Parameter` called ``name``."""
        try:
            return self.parameters[self._pindex[name]]
        except KeyError:
            raise ConfigError(f"model {self.name!r}: no parameter {name!r} "
                              f"(parameters: {', '.join(self.parameter_names)})") from None

    def index(self, name: str) -> int:
        """Position of parameter ``name`` in θ."""
        self.parameter(name)
        return self._pindex[name]

    def values(self) -> np.ndarray:
        """Start values of all parameters, ``(n_θ,)``."""
        return np.array([p.value for p in self.parameters], dtype=float)

    def with_values(self, values: Mapping[str, float]) -> "DynamicModel":
        """A copy whose parameters start at ``values`` (name → value; the others keep theirs)."""
        import copy

        new = copy.copy(self)
        params = []
        for p in self.parameters:
            if p.name in values:
                v = float(values[p.name])
                lo, hi = p.lower, p.upper
                params.append(Parameter(p.name, min(max(v, lo), hi), p.free, lo, hi, p.unit, p.recipe_name,
                                        p.bias, p.note))
            else:
                params.append(p)
        new.parameters = tuple(params)
        return new

    def with_free(self, free: Mapping[str, bool]) -> "DynamicModel":
        """A copy with some parameters freed or fixed (name → free)."""
        import copy

        for n in free:
            self.parameter(n)
        new = copy.copy(self)
        new.parameters = tuple(Parameter(p.name, p.value, bool(free.get(p.name, p.free)), p.lower, p.upper, p.unit,
                                         p.recipe_name, p.bias, p.note) for p in self.parameters)
        return new

    # -- evaluation -----------------------------------------------------------------

    def _namespace(self, x: np.ndarray, u: np.ndarray, p: np.ndarray) -> dict[str, Any]:
        """Columns of x, u, θ by name, and the constants (every value shape ``(k,)`` or scalar).

        ``u`` may be one row ``(n_u,)`` shared by the whole batch (its values are then scalars:
        broadcasting them costs nothing, and a simulation step has one input for every set).
        """
        ns: dict[str, Any] = dict(self.constants)
        for i, n in enumerate(self.states):
            ns[n] = x[:, i]
        if u.ndim == 1:
            for i, n in enumerate(self.inputs):
                ns[n] = float(u[i])
        else:
            for i, n in enumerate(self.inputs):
                ns[n] = u[:, i]
        for i, n in enumerate(self.parameter_names):
            ns[n] = p[:, i]
        return ns

    def _evaluate(self, x: np.ndarray, u: np.ndarray, p: np.ndarray,
                  want_y: bool) -> tuple[np.ndarray, np.ndarray | None]:  # pragma: no cover - abstract
        """ẋ ``(k, n_x)`` and, when ``want_y``, a new array y ``(k, n_y)`` without output biases.

        ``x`` is ``(k, n_x)``, ``p`` ``(k, n_θ)`` and ``u`` ``(k, n_u)`` or one row ``(n_u,)``.
        """
        raise NotImplementedError

    def rhs(self, x: np.ndarray, u: np.ndarray, p: np.ndarray,
            want_y: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """:meth:`evaluate` without the shape checks, for integrators (arrays as in :meth:`_evaluate`)."""
        xd, y = self._evaluate(x, u, p, want_y)
        if want_y and self._bias_slots:
            for j, i in self._bias_slots:
                y[:, j] += p[:, i]
        return xd, y

    def _shapes(self, x: Any, u: Any, p: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        xb = _batch(x, self.n_states, f"model {self.name!r}: x") if self.n_states else np.zeros((1, 0))
        pb = _batch(p, self.n_parameters, f"model {self.name!r}: theta")
        ub = _batch(u, self.n_inputs, f"model {self.name!r}: u") if self.n_inputs else np.zeros((1, 0))
        k = max(xb.shape[0], pb.shape[0], ub.shape[0])
        return (np.broadcast_to(xb, (k, xb.shape[1])), np.broadcast_to(ub, (k, ub.shape[1])),
                np.broadcast_to(pb, (k, pb.shape[1])))

    def evaluate(self, x: Any, u: Any, p: Any) -> tuple[np.ndarray, np.ndarray]:
        """ẋ = f(x, u, θ) and y = g(x, u, θ) at once (batched, see the module docstring).

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            ``(k, n_x)`` state derivatives and ``(k, n_y)`` outputs (output biases added).
        """
        xb, ub, pb = self._shapes(x, u, p)
        xdot, y = self.rhs(xb, ub, pb, True)
        assert y is not None
        return xdot, y

    def f(self, x: Any, u: Any, p: Any) -> np.ndarray:
        """State derivatives ẋ ``(k, n_x)`` (units of each state per second)."""
        xb, ub, pb = self._shapes(x, u, p)
        return self._evaluate(xb, ub, pb, False)[0]

    def g(self, x: Any, u: Any, p: Any) -> np.ndarray:
        """Outputs y ``(k, n_y)`` (output biases included)."""
        return self.evaluate(x, u, p)[1]

    # -- Jacobians (filter error, EKF) ----------------------------------------------

    def jacobians(self, x: Any, u: Any, p: Any, rel_step: float = 1e-6) -> dict[str, np.ndarray]:
        """∂f/∂x, ∂f/∂θ, ∂g/∂x, ∂g/∂θ at one point, by central differences on one batch.

        Parameters
        ----------
        x, u, p : array_like
            One state ``(n_x,)``, input ``(n_u,)`` and parameter vector ``(n_θ,)``.
        rel_step : float
            Step of each variable relative to ``max(|value|, 1)``.

        Returns
        -------
        dict
            ``fx (n_x, n_x)``, ``fp (n_x, n_θ)``, ``gx (n_y, n_x)``, ``gp (n_y, n_θ)``.
        """
        x = np.asarray(x, dtype=float).ravel()
        u = np.asarray(u, dtype=float).ravel()
        p = np.asarray(p, dtype=float).ravel()
        nx, npar = x.size, p.size
        hx = rel_step * np.maximum(np.abs(x), 1.0)
        hp = rel_step * np.maximum(np.abs(p), 1.0)
        m = nx + npar
        X = np.repeat(x[None, :], 2 * m, axis=0)
        P = np.repeat(p[None, :], 2 * m, axis=0)
        for i in range(nx):
            X[2 * i, i] += hx[i]
            X[2 * i + 1, i] -= hx[i]
        for j in range(npar):
            P[2 * (nx + j), j] += hp[j]
            P[2 * (nx + j) + 1, j] -= hp[j]
        xd, y = self.evaluate(X, u, P)
        d_f = (xd[0::2] - xd[1::2]) / (2.0 * np.concatenate([hx, hp]))[:, None]
        d_g = (y[0::2] - y[1::2]) / (2.0 * np.concatenate([hx, hp]))[:, None]
        return {"fx": d_f[:nx].T, "fp": d_f[nx:].T, "gx": d_g[:nx].T, "gp": d_g[nx:].T}

    # -- description ----------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """Plain description (goes to the JSON outputs)."""
        return {"name": self.name, "kind": self.kind, "states": list(self.states), "inputs": list(self.inputs),
                "outputs": list(self.outputs), "parameters": [p.to_dict() for p in self.parameters],
                "constants": dict(self.constants), "initial_states": dict(self.initial_states),
                "integrator": self.integrator, "interpolation": self.interpolation,
                "output_biases": dict(self.output_biases), "output_units": dict(self.output_units),
                "description": self.description}

    def __repr__(self) -> str:
        return (f"{type(self).__name__}({self.name!r}: states {list(self.states)}, inputs {list(self.inputs)}, "
                f"outputs {list(self.outputs)}, {self.n_parameters} parameters)")


@dataclass(frozen=True)
class ExpressionSet:
    """Named expressions evaluated in order, each seeing the ones before it.

    Attributes
    ----------
    names : tuple of str
    expressions : tuple of Expression
    """

    names: tuple[str, ...] = ()
    expressions: tuple[Expression, ...] = field(default_factory=tuple)

    def evaluate(self, ns: dict[str, Any]) -> dict[str, Any]:
        """Add each value to ``ns`` (in place) and return ``ns``."""
        for n, e in zip(self.names, self.expressions):
            ns[n] = e(ns)
        return ns

    def __contains__(self, name: object) -> bool:
        return name in self.names

    def __getitem__(self, name: str) -> Expression:
        return self.expressions[self.names.index(name)]


def evaluate_constants(table: Mapping[str, Any], where: str, base: Mapping[str, float] | None = None) -> dict[str, float]:
    """Constants from a table whose values are numbers or expressions of the constants before them.

    Parameters
    ----------
    table : mapping
        ``name = value`` in order (``S = "4.028e-3*m"`` after ``m = 7472``).
    where : str
        Table named in errors.
    base : mapping, optional
        Constants known beforehand (from the aircraft config), overridden by the table.

    Returns
    -------
    dict of str to float
    """
    out = dict(base or {})
    for k, v in table.items():
        e = Expression(v, f"{where} {k}")
        unknown = sorted(e.symbols - set(out))
        if unknown:
            raise ConfigError(f"{where}: constant {k} = {v!r} uses {', '.join(unknown)}, not defined before it")
        val = float(e(out))
        if not math.isfinite(val):
            raise ConfigError(f"{where}: constant {k} = {v!r} is not finite")
        out[str(k)] = val
    return out
