"""Results of the model-based estimators (output error, frequency-domain output error, transfer functions).

They are ordinary :class:`~fdtool.estimation.results.EstimationResult` objects whose
table is a :class:`ModelDerivativeTable` — a :class:`DerivativeTable` with the
reference analysis's name of each parameter beside fdtool's (``recipe_name``
column of ``to_frame()`` and of ``derivatives.csv``) — and whose
``extra["model_fit"]`` is a frozen :class:`ModelFitExtra` with what the
regression methods do not have: the residual covariance, the convergence history,
both standard errors, the parameter correlation matrix and the residual whiteness.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence, TypeVar

import numpy as np
import pandas as pd

from ..errors import ConfigError
from .covariance import apply_policy
from .results import DerivativeTable
from .whiteness import Whiteness

_S = TypeVar("_S")


def settings_from_mapping(base: _S, d: Mapping[str, Any] | None, where: str) -> _S:
    """``base`` (a frozen settings dataclass) with the keys of a TOML table replaced; unknown keys are errors.

    The estimators' settings can come from a model's ``[dynamics.<name>.fit]`` table; this is
    the one place that reads such a table, naming the table and the key at fault.
    """
    if not d:
        return base
    names = {f.name for f in dataclasses.fields(base)}  # type: ignore[arg-type]
    unknown = set(d) - names
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {', '.join(sorted(unknown))} (known: {', '.join(sorted(names))})")
    kw = {}
    for k, v in d.items():
        if isinstance(getattr(base, k), tuple):
            if isinstance(v, str) or not hasattr(v, "__iter__"):
                raise ConfigError(f"{where}: {k} must be a list, got {v!r}")
            v = tuple(v)
        kw[k] = v
    try:
        return dataclasses.replace(base, **kw)  # type: ignore[type-var]
    except TypeError as e:
        raise ConfigError(f"{where}: {e}") from None


@dataclass(frozen=True)
class ModelDerivativeTable(DerivativeTable):
    """A :class:`DerivativeTable` with the reference names of the parameters.

    Attributes
    ----------
    recipe_names : tuple of str
        The name a reference analysis (the recipe, SIDPAC, FVSysID) uses for each
        parameter; empty strings where it has none.
    """

    recipe_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        super().__post_init__()
        rn = tuple(self.recipe_names) if self.recipe_names else ("",) * len(self.names)
        if len(rn) != len(self.names):
            raise ValueError("ModelDerivativeTable.recipe_names must match names")
        object.__setattr__(self, "recipe_names", rn)

    def to_frame(self) -> pd.DataFrame:
        """The table of :meth:`DerivativeTable.to_frame` with ``recipe_name`` after ``parameter``."""
        df = super().to_frame()
        df.insert(df.columns.get_loc("parameter") + 1, "recipe_name", list(self.recipe_names))
        return df


@dataclass(frozen=True)
class ModelFitExtra:
    """Method-specific results of a model-based fit (``EstimationResult.extra["model_fit"]``).

    Attributes
    ----------
    outputs : tuple of str
        Fitted outputs (columns of ``measured``/``modelled``).
    output_units : tuple of str
    R : numpy.ndarray
        Residual (measurement-noise) covariance at the optimum, output units squared.
    stderr_crb, stderr_colored : numpy.ndarray
        Cramér–Rao and coloured-residual corrected standard errors of the table's
        parameters (before the table's floor; NaN where not available).
    correlation : numpy.ndarray
        Parameter correlation matrix (Cramér–Rao).
    history : tuple of dict
        Convergence history (iteration, cost, det_R, max_step_sigma, halvings, lambda, theta).
    converged : bool
    iterations : int
    message : str
        Why the search stopped.
    whiteness : tuple of Whiteness
        Residual whiteness per output (time domain).
    at_bounds : tuple of str
        Parameters left on a bound.
    fixed : mapping of str to float
        Parameters held at their values.
    model : mapping
        The model's description (:meth:`DynamicModel.to_dict`).
    settings : mapping
        The estimator settings used.
    initial_states : tuple of mapping
        x(0) of every maneuver (state → value), estimated or fixed.
    full_parameters : tuple of numpy.ndarray
        The model's whole parameter vector per maneuver (free and fixed, own biases
        included): what a prediction of that maneuver needs.
    """

    outputs: tuple[str, ...]
    output_units: tuple[str, ...]
    R: np.ndarray
    stderr_crb: np.ndarray
    stderr_colored: np.ndarray
    correlation: np.ndarray
    history: tuple[Mapping[str, Any], ...] = ()
    converged: bool = True
    iterations: int = 0
    message: str = ""
    whiteness: tuple[Whiteness, ...] = ()
    at_bounds: tuple[str, ...] = ()
    fixed: Mapping[str, float] = field(default_factory=dict)
    model: Mapping[str, Any] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)
    initial_states: tuple[Mapping[str, float], ...] = ()
    full_parameters: tuple[np.ndarray, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "outputs": list(self.outputs), "output_units": list(self.output_units),
            "R": np.asarray(self.R).tolist(), "stderr_crb": np.asarray(self.stderr_crb).tolist(),
            "stderr_colored": np.asarray(self.stderr_colored).tolist(),
            "correlation": np.asarray(self.correlation).tolist(),
            "history": [dict(h) for h in self.history], "converged": self.converged, "iterations": self.iterations,
            "message": self.message, "whiteness": [w.to_dict() for w in self.whiteness],
            "at_bounds": list(self.at_bounds), "fixed": dict(self.fixed), "model": dict(self.model),
            "settings": dict(self.settings), "initial_states": [dict(x) for x in self.initial_states],
        }


def stderr_table(names: Sequence[str], values: np.ndarray, cov_crb: np.ndarray, cov_colored: np.ndarray | None,
                 cov_type: str, confidence: float, n: float, n_params: int, method: str, units: Sequence[str],
                 model: str, recipe_names: Sequence[str]) -> tuple[ModelDerivativeTable, np.ndarray, np.ndarray]:
    """The table of a fit under the covariance policy (:func:`fdtool.estimation.covariance.apply_policy`).

    The Cramér–Rao bound is the conventional covariance of a maximum-likelihood fit and the
    coloured-residual correction (Morelli) the corrected one; with ``cov_type = "colored"``
    each standard error is floored at the bound (no estimator beats it; a corrected value
    below it is sampling error of the residual autocorrelation), scaled by the small-sample
    factor, and the intervals use the policy's effective degrees of freedom.  A fit without
    the correction (the frequency domain) reports the bound.

    Parameters
    ----------
    n : float
        Independent data: residual samples times outputs (time domain), real equations
        (frequency domain).
    n_params : int
        Parameters estimated, nuisance ones (initial states, biases, boundary terms) included.

    Returns
    -------
    (ModelDerivativeTable, numpy.ndarray, numpy.ndarray)
        The table, the Cramér–Rao and the raw corrected standard errors (NaN where not available).
    """
    cov_crb = np.asarray(cov_crb, dtype=float)
    se_crb = np.sqrt(np.clip(np.diag(cov_crb), 0.0, None))
    se_crb = np.where(np.isnan(np.diag(cov_crb)), np.nan, se_crb)
    if cov_colored is None:
        cov_type, cov_col = "conventional", cov_crb
        se_col = np.full(len(names), np.nan)
    else:
        cov_col = np.array(cov_colored, dtype=float)
        se_col = np.sqrt(np.clip(np.diag(cov_col), 0.0, None))
        se_col = np.where(np.isnan(np.diag(cov_col)), np.nan, se_col)
        # where the correction is not available the bound stands in (the floor would give it anyway)
        bad = ~np.isfinite(se_col)
        cov_col[bad, :], cov_col[:, bad] = cov_crb[bad, :], cov_crb[:, bad]
    pol = apply_policy(cov_col, cov_crb, n, n_params, cov_type)
    table = ModelDerivativeTable(tuple(names), values, pol.stderr, se_crb, pol.cov, int(pol.dof), confidence, method,
                                 pol.cov_type, tuple(units), model, tuple(recipe_names))
    return table, se_crb, se_col
