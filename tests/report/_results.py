"""Estimation results for report/regression tests: ordinary least squares on synthetic data.

The numbers come from an actual fit (known truth, seeded noise), so tables and
comparisons are exercised on realistic values, standard errors and intervals.
"""

from __future__ import annotations

import numpy as np

from fdtool.estimation.results import DerivativeTable, EstimationResult


def ols_result(model: str = "Cm", method: str = "ee", names=("Cm_alpha", "Cm_q", "Cm_de", "Cm_0"),
               truth=(-0.4, -8.0, -0.6, 0.01), seed: int = 0, n: int = 400, noise: float = 0.002,
               scale: float = 1.0) -> EstimationResult:
    """Fit ``y = X θ + e`` by OLS; ``scale`` multiplies the true parameters (a 'changed' flight)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.02
    p = len(names)
    X = np.column_stack([np.sin(0.7 * (k + 1) * t + k) * 0.05 for k in range(p - 1)] + [np.ones(n)])
    theta = np.asarray(truth, dtype=float) * scale
    y = X @ theta + noise * rng.standard_normal(n)
    th, *_ = np.linalg.lstsq(X, y, rcond=None)
    res = y - X @ th
    dof = n - p
    s2 = float(res @ res / dof)
    cov = s2 * np.linalg.inv(X.T @ X)
    se = np.sqrt(np.diag(cov))
    if method == "fd":
        meas = np.fft.rfft(y)[:40]
        mod = np.fft.rfft(X @ th)[:40]
        kw = {"frequency_hz": np.fft.rfftfreq(n, 0.02)[:40], "measured": meas, "modelled": mod}
    else:
        kw = {"time": t, "measured": y, "modelled": X @ th}
    table = DerivativeTable(names=tuple(names), values=th, stderr=se * 1.2, stderr_conventional=se, cov=cov * 1.44,
                            dof=dof, method=method, units=("1/rad",) * (p - 1) + ("1",), model=model)
    r2 = 1 - float(res @ res) / float(((y - y.mean()) ** 2).sum())
    return EstimationResult(model=model, method=method, table=table,
                            fit={"r2": r2, "s": s2 ** 0.5, "pse": s2 * 1.1, "condition_number": float(np.linalg.cond(X)),
                                 "n": n, "dof": dof},
                            regressors=tuple(names), segments=((0.0, t[-1]),),
                            warnings=("Cm_0 poorly determined: relative σ 45 %",) if method == "ee" else (), **kw)
