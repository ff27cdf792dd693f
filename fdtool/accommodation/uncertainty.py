"""Propagation of the parameters' covariance to every number an analysis gives.

Two ways, one checking the other:

* **linearised**: the Jacobian J of the outputs with respect to the parameters, by
  central differences with steps of 10⁻³ σ (so the step is small on the scale on
  which the parameter is uncertain), and Σ_out = J Σ Jᵀ;
* **sampling**: parameters drawn from N(θ̂, Σ) with an explicit seed, the whole
  analysis repeated on each draw; the sample standard deviation and the
  percentile interval are reported beside the linearised ones, and outputs where
  the two disagree (the linearisation does not hold over the parameters' spread)
  are flagged.  Draws on which the analysis fails (a regulator that cannot be
  designed) are counted, not hidden.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np

from ..errors import FdtoolError

#: relative step of the central differences, in standard errors of each parameter
STEP_SIGMA = 1e-3
#: sampled / linearised σ outside this range flags an output as not linear over the spread
AGREEMENT = (0.8, 1.25)


@dataclass(frozen=True)
class Propagated:
    """Outputs of an analysis with their propagated uncertainty.

    Attributes
    ----------
    names : tuple of str
        Output names.
    values : numpy.ndarray
        Outputs at the parameter estimates.
    stderr : numpy.ndarray
        Linearised standard errors.
    cov : numpy.ndarray
        Linearised covariance of the outputs.
    jacobian : numpy.ndarray
        d output / d parameter (outputs × parameters).
    confidence : float
        Level of the intervals.
    n_samples : int
        Draws requested (0: no sampling).
    n_failed : int
        Draws on which the analysis failed.
    sample_std, sample_low, sample_high, sample_mean : numpy.ndarray
        Sampling results per output (NaN without sampling).
    """

    names: tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    cov: np.ndarray
    jacobian: np.ndarray
    confidence: float = 0.95
    n_samples: int = 0
    n_failed: int = 0
    sample_mean: np.ndarray | None = None
    sample_std: np.ndarray | None = None
    sample_low: np.ndarray | None = None
    sample_high: np.ndarray | None = None

    def index(self, name: str) -> int:
        """Position of output ``name``."""
        return self.names.index(name)

    def estimate(self, name: str) -> tuple[float, float]:
        """Output ``name`` at the estimates and its linearised standard error."""
        i = self.names.index(name)
        return float(self.values[i]), float(self.stderr[i])

    def agreement(self) -> np.ndarray:
        """Sampled over linearised σ per output (NaN where either is missing or zero)."""
        if self.sample_std is None:
            return np.full(len(self.names), np.nan)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.stderr > 0, self.sample_std / self.stderr, np.nan)

    def nonlinear(self) -> tuple[str, ...]:
        """Outputs whose sampled σ or mean disagree with the linearisation (see :data:`AGREEMENT`)."""
        if self.sample_std is None:
            return ()
        out = []
        ratio = self.agreement()
        for i, n in enumerate(self.names):
            if not np.isfinite(ratio[i]):
                continue
            # an output that is zero by structure (p = 0 when p is held) varies at round-off only
            if max(self.stderr[i], self.sample_std[i]) < 1e-9 * max(1.0, abs(self.values[i])):
                continue
            shift = abs(self.sample_mean[i] - self.values[i]) / self.stderr[i]
            if not (AGREEMENT[0] <= ratio[i] <= AGREEMENT[1]) or shift > 0.25:
                out.append(n)
        return tuple(out)

    def to_dict(self) -> dict[str, object]:
        """Per output: value, linearised σ, and the sampled σ and interval."""
        rows = {}
        for i, n in enumerate(self.names):
            row = {"value": float(self.values[i]), "stderr": float(self.stderr[i])}
            if self.sample_std is not None:
                row.update({"sample_mean": float(self.sample_mean[i]), "sample_std": float(self.sample_std[i]),
                            "sample_low": float(self.sample_low[i]), "sample_high": float(self.sample_high[i])})
            rows[n] = row
        return {"confidence": self.confidence, "n_samples": self.n_samples, "n_failed": self.n_failed,
                "method": "linearised (central differences), checked by sampling" if self.n_samples
                else "linearised (central differences)", "outputs": rows}


def _square_root(cov: np.ndarray) -> np.ndarray:
    """L with L Lᵀ = cov for a positive semi-definite cov (eigen-decomposition: no Cholesky failure at σ = 0)."""
    w, V = np.linalg.eigh(0.5 * (cov + cov.T))
    return V * np.sqrt(np.clip(w, 0.0, None))


def propagate(fn: Callable[[np.ndarray], Mapping[str, float]], theta: np.ndarray, cov: np.ndarray,
              n_samples: int = 0, seed: int = 0, confidence: float = 0.95) -> Propagated:
    """Propagate N(θ̂, Σ) through ``fn``.

    Parameters
    ----------
    fn : callable
        ``fn(theta) -> {name: value}``; the same names in the same order for every
        θ; may raise :class:`~fdtool.errors.FdtoolError` (or give NaN) on a bad draw.
    theta : (p,) array
        Parameter estimates.
    cov : (p, p) array
        Their covariance.
    n_samples : int
        Draws for the sampling check (0: linearised only).
    seed : int
        Seed of the draws (``numpy.random.default_rng``).
    confidence : float
        Level of the sampled percentile interval.

    Returns
    -------
    Propagated
    """
    theta = np.asarray(theta, dtype=float)
    cov = np.asarray(cov, dtype=float).reshape(theta.size, theta.size)
    base = fn(theta)
    names = tuple(base)
    y0 = np.array([base[n] for n in names], dtype=float)
    sig = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    J = np.zeros((len(names), theta.size))
    for j in np.flatnonzero(sig > 0):
        h = STEP_SIGMA * sig[j]
        e = np.zeros(theta.size)
        e[j] = h
        yp, ym = fn(theta + e), fn(theta - e)
        J[:, j] = (np.array([yp[n] for n in names]) - np.array([ym[n] for n in names])) / (2 * h)
    C = J @ cov @ J.T
    se = np.sqrt(np.clip(np.diag(C), 0.0, None))
    if n_samples <= 0 or not np.any(sig > 0):
        return Propagated(names, y0, se, C, J, confidence)
    rng = np.random.default_rng(seed)
    L = _square_root(cov)
    Y = np.full((n_samples, len(names)), np.nan)
    failed = 0
    for i in range(n_samples):
        th = theta + L @ rng.standard_normal(theta.size)
        try:
            out = fn(th)
            Y[i] = [out[n] for n in names]
        except FdtoolError:
            failed += 1
            continue
        if not np.all(np.isfinite(Y[i])):
            failed += 1
            Y[i] = np.nan
    ok = Y[np.all(np.isfinite(Y), axis=1)]
    a = 0.5 * (1.0 - confidence)
    if ok.shape[0] >= 2:
        mean, std = ok.mean(axis=0), ok.std(axis=0, ddof=1)
        low, high = np.quantile(ok, a, axis=0), np.quantile(ok, 1.0 - a, axis=0)
    else:
        mean = std = low = high = np.full(len(names), np.nan)
    return Propagated(names, y0, se, C, J, confidence, n_samples, failed, mean, std, low, high)
