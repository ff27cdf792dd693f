"""Estimation results: :class:`DerivativeTable` and :class:`EstimationResult`.

Immutable; every estimator (equation error, frequency domain, ...) returns these.
Both the conventional standard error and the coloured-residual corrected one are
kept; ``stderr`` is the one the intervals use (``cov_type``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
import pandas as pd

from .covariance import t_quantile

TABLE_COLUMNS = (
    "model", "parameter", "value", "stderr", "stderr_conventional", "ci_low", "ci_high",
    "confidence", "method", "unit",
)


_BIAS = re.compile(r"_0(_s\d+)?$")


def is_bias_parameter(name: str) -> bool:
    """True for a model's bias term (``CZ_0``) or a per-maneuver bias (``CZ_0_s3``).

    Biases absorb the trim value of each maneuver; they are nuisance parameters,
    not derivatives, so figures and summaries leave them out (the tables keep them).
    """
    return _BIAS.search(name) is not None


def _ro(a: Any, ndim: int) -> np.ndarray:
    arr = np.array(a, dtype=np.float64, ndmin=ndim)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class DerivativeTable:
    """Estimated parameters with standard errors and covariance.

    Attributes
    ----------
    names : tuple of str
        Parameter names (``Cm_alpha``, ``M_q``...).
    values : numpy.ndarray
        Estimates.
    stderr : numpy.ndarray
        Standard errors the intervals use (see ``cov_type``).
    stderr_conventional : numpy.ndarray
        Conventional standard errors, sqrt(diag(s² (XᵀX)⁻¹)).
    cov : numpy.ndarray
        Covariance matrix matching ``stderr``.
    dof : int
        Residual degrees of freedom (``N - n_parameters``); the intervals use the
        Student t distribution with ``dof`` (normal when ``dof`` is 0 or very large).
    confidence : float
        Confidence level of the intervals (0.95 by default).
    method : str
        ``"ee"`` (equation error, time domain), ``"fd"`` (frequency domain), ...
    cov_type : str
        ``"colored"`` or ``"conventional"``: which covariance ``stderr`` and ``cov`` are.
    units : tuple of str
        Unit of each parameter (``"1/rad"``, ``"1"``, ``"1/s"``...).
    model : str
        Model name (``"Cm"``, ``"CZ"``, ``"q_dot"``...).
    """

    names: tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    stderr_conventional: np.ndarray
    cov: np.ndarray
    dof: int
    confidence: float = 0.95
    method: str = "ee"
    cov_type: str = "colored"
    units: tuple[str, ...] = ()
    model: str = ""

    def __post_init__(self) -> None:
        n = len(self.names)
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "values", _ro(self.values, 1))
        object.__setattr__(self, "stderr", _ro(self.stderr, 1))
        object.__setattr__(self, "stderr_conventional", _ro(self.stderr_conventional, 1))
        object.__setattr__(self, "cov", _ro(self.cov, 2) if n else np.zeros((0, 0)))
        units = tuple(self.units) if self.units else ("",) * n
        object.__setattr__(self, "units", units)
        for k in ("values", "stderr", "stderr_conventional"):
            if getattr(self, k).shape != (n,):
                raise ValueError(f"DerivativeTable.{k} has shape {getattr(self, k).shape}, expected ({n},)")
        if self.cov.shape != (n, n):
            raise ValueError(f"DerivativeTable.cov has shape {self.cov.shape}, expected ({n}, {n})")
        if len(units) != n:
            raise ValueError("DerivativeTable.units must match names")

    def __len__(self) -> int:
        return len(self.names)

    def __contains__(self, name: object) -> bool:
        return name in self.names

    def index(self, name: str) -> int:
        """Position of parameter ``name``."""
        return self.names.index(name)

    def value(self, name: str) -> float:
        """Estimate of parameter ``name``."""
        return float(self.values[self.index(name)])

    def se(self, name: str) -> float:
        """Standard error (the one the intervals use) of parameter ``name``."""
        return float(self.stderr[self.index(name)])

    @property
    def t_quantile(self) -> float:
        """Two-sided quantile of the table's ``confidence`` interval (Student t with ``dof``, normal if
        ``dof`` ≤ 0; :func:`fdtool.estimation.covariance.t_quantile`)."""
        return t_quantile(self.confidence, self.dof)

    def conf_int(self, alpha: float | None = None) -> np.ndarray:
        """Confidence intervals, ``(n, 2)`` array of ``[low, high]`` (units of the parameters).

        Parameters
        ----------
        alpha : float, optional
            Significance level: the intervals hold ``1 - alpha`` (``alpha=0.05``: 95 %);
            by default the table's ``confidence``.  As in statsmodels' ``conf_int(alpha)``.

        Raises
        ------
        ValueError
            ``alpha`` not strictly between 0 and 1.
        """
        if alpha is None:
            q = self.t_quantile
        else:
            if not 0.0 < alpha < 1.0:
                raise ValueError(f"conf_int: alpha must lie strictly between 0 and 1, got {alpha!r}")
            q = t_quantile(1.0 - alpha, self.dof)
        h = q * self.stderr
        return np.column_stack([self.values - h, self.values + h])

    @property
    def correlation(self) -> np.ndarray:
        """Parameter correlation matrix from ``cov``."""
        d = np.sqrt(np.clip(np.diag(self.cov), 0, None))
        d = np.where(d > 0, d, 1.0)
        return self.cov / np.outer(d, d)

    @classmethod
    def from_frame(cls, frame: pd.DataFrame, *, confidence: float = 0.95, method: str = "", cov_type: str = "colored",
                   model: str = "", dof: int = 0) -> "DerivativeTable":
        """A table from a frame with ``parameter, value, stderr`` (and optionally ``stderr_conventional``,
        ``unit``) columns; the covariance is diagonal (the frame holds no correlations).

        Parameters
        ----------
        frame : pandas.DataFrame
            One row per parameter (values and standard errors in the parameters' units).
        confidence, method, cov_type, model : optional
            As the attributes.
        dof : int
            Degrees of freedom of the intervals (0: normal quantiles).
        """
        se = frame["stderr"].to_numpy(dtype=float)
        conv = frame["stderr_conventional"].to_numpy(dtype=float) if "stderr_conventional" in frame else se
        units = tuple(str(u) for u in frame["unit"]) if "unit" in frame else ()
        return cls(tuple(str(n) for n in frame["parameter"]), frame["value"].to_numpy(dtype=float), se, conv,
                   np.diag(se ** 2), int(dof), float(confidence), method, cov_type, units, model)

    def to_frame(self) -> pd.DataFrame:
        """One row per parameter with the columns of :data:`TABLE_COLUMNS`."""
        ci = self.conf_int() if len(self) else np.zeros((0, 2))
        return pd.DataFrame({
            "model": [self.model] * len(self),
            "parameter": list(self.names),
            "value": self.values,
            "stderr": self.stderr,
            "stderr_conventional": self.stderr_conventional,
            "ci_low": ci[:, 0],
            "ci_high": ci[:, 1],
            "confidence": [self.confidence] * len(self),
            "method": [self.method] * len(self),
            "unit": list(self.units),
        }, columns=list(TABLE_COLUMNS))


#: fields of :class:`EstimationResult` that used to ride in ``extra``
_TYPED_EXTRAS = ("stderr_colored", "segment_slices", "segment_index", "output_unit", "agreement")


def _is_unset(v: Any) -> bool:
    return v is None or (isinstance(v, (str, tuple)) and len(v) == 0)


@dataclass(frozen=True)
class EstimationResult:
    """The outcome of fitting one model by one method.

    Attributes
    ----------
    model : str
        Model name (the output it explains: ``"Cm"``, ``"CZ"``, ``"Cl"``, ``"q_dot"``...).
    method : str
        ``"ee"`` or ``"fd"`` (or another estimator's short name).
    table : DerivativeTable
        The estimates.
    fit : mapping
        Fit statistics: ``r2``, ``s`` (fit error), ``pse`` (predicted squared error),
        ``condition_number``, ``n`` (data points), ``dof``, and anything method-specific.
    time : numpy.ndarray or None
        Times of the fitted samples (time domain), s.
    frequency_hz : numpy.ndarray or None
        Frequencies of the fit (frequency domain), Hz.
    measured, modelled : numpy.ndarray
        The output and the model's prediction at those points (complex for the
        frequency domain).
    regressors : tuple of str
        Regressor names in the order of the table.
    correlation : numpy.ndarray
        Regressor correlation matrix.
    segments : tuple of (float, float)
        Time ranges (s) the fit used.
    warnings : tuple of str
        "This result may be wrong" messages (collinearity, poor determination, poor fit).
    steps : tuple of mapping
        Stepwise-regression steps, when the structure was chosen that way.
    stderr_colored : numpy.ndarray or None
        Raw coloured-residual corrected standard errors, before the covariance policy's
        floor and small-sample factor (:mod:`fdtool.estimation.covariance`).
    segment_slices : tuple of (int, int)
        Time domain: ``(start, stop)`` of each segment's samples in ``time``/``measured``.
    segment_index : numpy.ndarray or None
        Frequency domain: the segment of each entry of ``frequency_hz``/``measured``.
    output_unit : str
        Unit of ``measured``/``modelled`` (``"1"`` for a coefficient, ``"rad/s^2"``...).
    agreement : mapping or None
        The comparison with the other method (:func:`fdtool.estimation.api.compare_methods`):
        ``{"with": method, "parameters": {name: {difference, combined_stderr, agrees}}}``.
    extra : mapping
        Method-specific details without a field of their own (the frequency domain's
        residual spectrum, nuisance estimates, the seed's eq. 12 standard errors).  For
        one release it also repeats the typed fields above under their names
        (``extra["segment_slices"]``...), and a result built with them only in ``extra``
        gets its typed fields from there.
    """

    model: str
    method: str
    table: DerivativeTable
    fit: Mapping[str, float] = field(default_factory=dict)
    time: np.ndarray | None = None
    frequency_hz: np.ndarray | None = None
    measured: np.ndarray | None = None
    modelled: np.ndarray | None = None
    regressors: tuple[str, ...] = ()
    correlation: np.ndarray | None = None
    segments: tuple[tuple[float, float], ...] = ()
    warnings: tuple[str, ...] = ()
    steps: tuple[Mapping[str, Any], ...] = ()
    extra: Mapping[str, Any] = field(default_factory=dict)
    stderr_colored: np.ndarray | None = None
    segment_slices: tuple[tuple[int, int], ...] = ()
    segment_index: np.ndarray | None = None
    output_unit: str = ""
    agreement: Mapping[str, Any] | None = None

    def __post_init__(self) -> None:
        extra = dict(self.extra or {})
        # a result built the old way (everything in extra) gets its typed fields from there ...
        for name in _TYPED_EXTRAS:
            if name in extra and _is_unset(getattr(self, name)):
                object.__setattr__(self, name, extra[name])
        if self.stderr_colored is not None:
            object.__setattr__(self, "stderr_colored", _ro(self.stderr_colored, 1))
        if self.segment_index is not None:
            object.__setattr__(self, "segment_index", np.asarray(self.segment_index, dtype=int))
        object.__setattr__(self, "segment_slices", tuple((int(a), int(b)) for a, b in self.segment_slices))
        # ... and, for one release, extra repeats them for code that reads them there
        for name in _TYPED_EXTRAS:
            if not _is_unset(getattr(self, name)):
                extra[name] = getattr(self, name)
        object.__setattr__(self, "extra", extra)

    @property
    def has_history(self) -> bool:
        """True for a frequency-domain fit with its segments and regressors: one whose recursive
        estimate history can be followed over the flight (:func:`fdtool.pipeline.estimate_history`)."""
        return self.method == "fd" and bool(self.segments) and bool(self.regressors)

    @property
    def residuals(self) -> np.ndarray | None:
        """``measured - modelled``."""
        if self.measured is None or self.modelled is None:
            return None
        return np.asarray(self.measured) - np.asarray(self.modelled)

    def to_frame(self) -> pd.DataFrame:
        """The derivative table as a DataFrame (see :meth:`DerivativeTable.to_frame`)."""
        return self.table.to_frame()

    def summary(self) -> str:
        """A fixed-width text table of the estimates and fit statistics."""
        t = self.table
        ci = t.conf_int() if len(t) else np.zeros((0, 2))
        lines = [
            f"{self.model} by {self.method} ({t.cov_type} standard errors, {t.confidence:.0%} intervals)",
            f"{'parameter':<16}{'value':>12}{'stderr':>12}{'conv. se':>12}{'ci_low':>12}{'ci_high':>12}",
        ]
        for i, n in enumerate(t.names):
            lines.append(f"{n:<16}{t.values[i]:>12.5g}{t.stderr[i]:>12.3g}{t.stderr_conventional[i]:>12.3g}"
                         f"{ci[i, 0]:>12.5g}{ci[i, 1]:>12.5g}")
        stats_ = ", ".join(f"{k} = {v:.4g}" for k, v in self.fit.items() if isinstance(v, (int, float)))
        if stats_:
            lines.append(stats_)
        lines.extend(f"warning: {w}" for w in self.warnings)
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (table rows and fit statistics)."""
        return {
            "model": self.model,
            "method": self.method,
            "cov_type": self.table.cov_type,
            "parameters": self.to_frame().to_dict(orient="records"),
            "fit": {k: (float(v) if isinstance(v, (int, float, np.floating, np.integer)) else v)
                    for k, v in self.fit.items()},
            "segments": [list(s) for s in self.segments],
            "warnings": list(self.warnings),
            "steps": [dict(s) for s in self.steps],
            **{k: self.extra[k] for k in ("segment_use", "conventions", "bias") if k in (self.extra or {})},
        }


def compat_table(compat: Any) -> DerivativeTable:
    """The instrument errors of a data-compatibility result as a :class:`DerivativeTable`.

    The adapter that lets reports, baselines and comparisons treat
    :attr:`fdtool.kinematics.CompatibilityResult.table` (a DataFrame) like every other
    table: ``method = "compat"``, the result's confidence and covariance type
    (``info``), normal quantiles (``dof = 0``: the output-error fit has many samples
    and its intervals are z intervals), a diagonal covariance, undetermined parameters
    as NaN.

    Parameters
    ----------
    compat : CompatibilityResult
        From :func:`fdtool.kinematics.reconstruct`.
    """
    info = getattr(compat, "info", {}) or {}
    return DerivativeTable.from_frame(compat.table, confidence=float(info.get("confidence", 0.95)), method="compat",
                                      cov_type=str(info.get("cov_type", "colored")), model="compat", dof=0)


def results_frame(results: Sequence[EstimationResult]) -> pd.DataFrame:
    """All results' tables stacked (one row per model, method and parameter)."""
    frames = [r.to_frame() for r in results]
    if not frames:
        return pd.DataFrame(columns=list(TABLE_COLUMNS))
    return pd.concat(frames, ignore_index=True)
