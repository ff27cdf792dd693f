"""Models written as a Python function, referenced from the config as ``module:function``.

For equations the built-in kinds cannot express::

    [dynamics.my_model]
    kind = "user"
    function = "my_package.models:short_period"    # or "models.py:short_period", next to the config
    states = ["alpha", "q"]
    inputs = ["de"]
    outputs = ["alpha", "q", "az"]

The function is called with four mappings of name → numpy array (every array of
shape ``(k,)``, one value per parameter set of the batch; constants are floats)::

    def short_period(x, u, p, c):
        xdot = {"alpha": ..., "q": ...}
        y = {"alpha": x["alpha"], "q": x["q"], "az": ...}
        return xdot, y

and returns the state derivatives and the outputs, each a mapping by name or an
array ``(k, n)`` in the declared order.  It must be a pure function of its
arguments (no state kept between calls): the estimators call it for many
parameter sets in any order.
"""

from __future__ import annotations

import importlib
import importlib.util
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from .model import DynamicModel, Parameter


def load_function(ref: str, where: str, base_dir: str | Path | None = None) -> Callable[..., Any]:
    """Import the callable ``module:function`` (or ``file.py:function`` relative to ``base_dir``).

    Raises
    ------
    ConfigError
        When the reference is malformed, the module cannot be imported or the name is missing.
    """
    mod_name, sep, fn_name = str(ref).rpartition(":")
    if not sep or not mod_name or not fn_name.isidentifier():
        raise ConfigError(f"{where}: function = {ref!r} must be 'module:function' or 'file.py:function'")
    try:
        if mod_name.endswith(".py"):
            path = Path(mod_name)
            if not path.is_absolute() and base_dir is not None:
                path = Path(base_dir) / path
            if not path.exists():
                raise ConfigError(f"{where}: function = {ref!r}: no file {path}")
            spec = importlib.util.spec_from_file_location(f"fdtool_user_{path.stem}", path)
            if spec is None or spec.loader is None:
                raise ConfigError(f"{where}: function = {ref!r}: cannot load {path}")
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
        else:
            module = importlib.import_module(mod_name)
    except ConfigError:
        raise
    except Exception as e:  # an import error of the user's code: say which and why, in one line
        raise ConfigError(f"{where}: function = {ref!r}: cannot import {mod_name}: {type(e).__name__}: {e}") from None
    fn = getattr(module, fn_name, None)
    if not callable(fn):
        raise ConfigError(f"{where}: function = {ref!r}: {mod_name} has no function {fn_name!r}")
    return fn


class UserModel(DynamicModel):
    """A model whose ẋ and y come from a user function (see the module docstring).

    Parameters
    ----------
    name, states, inputs, outputs, parameters
        As :class:`~fdtool.dynamics.model.DynamicModel`.
    function : callable or str
        The function, or its ``module:function`` reference.
    base_dir : str or Path, optional
        Folder that a ``file.py:function`` reference is relative to (the config's).
    **kw
        The rest of :class:`~fdtool.dynamics.model.DynamicModel`.
    """

    kind = "user"

    def __init__(self, name: str, states: Sequence[str], inputs: Sequence[str], outputs: Sequence[str],
                 parameters: Sequence[Parameter], function: Callable[..., Any] | str,
                 base_dir: str | Path | None = None, **kw: Any) -> None:
        super().__init__(name, states, inputs, outputs, parameters, **kw)
        self.reference = function if isinstance(function, str) else f"{function.__module__}:{function.__name__}"
        self._base_dir = base_dir
        self._fn = load_function(function, f"model {name!r}", base_dir) if isinstance(function, str) else function

    def _as_array(self, v: Any, names: Sequence[str], k: int, what: str) -> np.ndarray:
        if isinstance(v, Mapping):
            missing = [n for n in names if n not in v]
            if missing:
                raise ConfigError(f"model {self.name!r}: {self.reference} returned no {what} {', '.join(missing)}")
            return np.column_stack([np.broadcast_to(np.asarray(v[n], dtype=float), (k,)) for n in names]) \
                if names else np.zeros((k, 0))
        arr = np.asarray(v, dtype=float)
        if arr.ndim == 1 and k == 1:
            arr = arr[None, :]
        if arr.shape != (k, len(names)):
            raise ConfigError(f"model {self.name!r}: {self.reference} returned {what} of shape {arr.shape}, "
                              f"expected ({k}, {len(names)})")
        return np.array(arr, dtype=float)

    def _evaluate(self, x: np.ndarray, u: np.ndarray, p: np.ndarray,
                  want_y: bool) -> tuple[np.ndarray, np.ndarray | None]:
        k = x.shape[0]
        if u.ndim == 1:  # one input row for the whole batch: give the user (k,) arrays as documented
            u = np.broadcast_to(u, (k, u.size))
        xs = {n: x[:, i] for i, n in enumerate(self.states)}
        us = {n: u[:, i] for i, n in enumerate(self.inputs)}
        ps = {n: p[:, i] for i, n in enumerate(self.parameter_names)}
        res = self._fn(xs, us, ps, dict(self.constants))
        if not (isinstance(res, tuple) and len(res) == 2):
            raise ConfigError(f"model {self.name!r}: {self.reference} must return (xdot, y)")
        xd = self._as_array(res[0], self.states, k, "state derivative(s)")
        y = self._as_array(res[1], self.outputs, k, "output(s)") if want_y else None
        return xd, y

    def __reduce__(self) -> tuple[Any, ...]:
        # A function object given directly may not pickle; its reference can be re-imported.
        kw = {"constants": self.constants, "initial_states": self.initial_states, "integrator": self.integrator,
              "interpolation": self.interpolation, "output_biases": self.output_biases,
              "output_units": self.output_units, "description": self.description}
        return (_rebuild, (self.name, self.states, self.inputs, self.outputs, self.parameters, self.reference,
                           self._base_dir, kw))

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d["function"] = self.reference
        return d


def _rebuild(name: str, states: Any, inputs: Any, outputs: Any, parameters: Any, ref: str, base_dir: Any,
             kw: dict[str, Any]) -> UserModel:
    return UserModel(name, states, inputs, outputs, parameters, ref, base_dir, **kw)
