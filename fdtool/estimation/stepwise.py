"""Stepwise regression for model structure (Klein & Morelli 2006 §5.4.2; SIDPAC ``swr``).

Candidates enter one at a time, the one with the largest partial F statistic
first, while that F exceeds ``f_in``; after each entry, included terms whose
partial F has fallen below ``f_out`` leave again.  Every step records R², the
fit error s, the predicted squared error PSE = SSE/N + σ²_max p/N (σ²_max =
Σ(z − z̄)²/N, fixed for the whole search so that PSE values compare) and the
partial F.  The chosen structure is the visited model of least PSE: PSE
penalises each added parameter, so terms that only fit noise are left out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import EstimationError


@dataclass(frozen=True)
class StepwiseResult:
    """Outcome of :func:`stepwise`.

    Attributes
    ----------
    selected : tuple of str
        Chosen regressors (candidates only; forced columns are always in), in
        candidate order.
    steps : tuple of dict
        ``step, action ("start"|"add"|"remove"), regressor, F, r2, s, pse, included``
        per step, plus ``chosen`` (True on the step whose structure was kept).
    """

    selected: tuple[str, ...]
    steps: tuple[dict[str, Any], ...]


def _sse(X: np.ndarray, z: np.ndarray) -> float:
    if X.shape[1] == 0:
        return float(z @ z)
    theta, *_ = np.linalg.lstsq(X, z, rcond=None)
    r = z - X @ theta
    return float(r @ r)


def stepwise(
    X: np.ndarray,
    z: np.ndarray,
    names: Sequence[str],
    forced: np.ndarray | None = None,
    f_in: float = 4.0,
    f_out: float = 4.0,
    max_steps: int | None = None,
) -> StepwiseResult:
    """Choose regressors by stepwise regression.

    Parameters
    ----------
    X : array_like, shape (N, n)
        Candidate regressors.
    z : array_like, shape (N,)
        Output.
    names : sequence of str
        Names of the candidates.
    forced : array_like, shape (N, m), optional
        Columns always in the model (the per-segment bias columns).
    f_in, f_out : float
        Partial-F thresholds to enter and to leave (``f_out <= f_in`` avoids cycling;
        4 is about the 95 % point of F(1, ∞)).
    max_steps : int, optional
        Limit of add/remove steps (default 4 n).

    Returns
    -------
    StepwiseResult
    """
    X = np.asarray(X, dtype=float)
    z = np.asarray(z, dtype=float).ravel()
    N, n = X.shape
    if len(names) != n:
        raise EstimationError(f"stepwise: {n} candidate columns but {len(names)} names")
    if f_out > f_in:
        raise EstimationError(f"stepwise: f_out ({f_out}) must not exceed f_in ({f_in})")
    F0 = np.zeros((N, 0)) if forced is None else np.asarray(forced, dtype=float).reshape(N, -1)
    zc = z - z.mean()
    sst = float(zc @ zc)
    sigma2_max = sst / N
    included: list[int] = []

    def design(idx: Sequence[int]) -> np.ndarray:
        return np.hstack([F0, X[:, sorted(idx)]])

    def stats(idx: Sequence[int]) -> tuple[float, float, float, float, int]:
        p = F0.shape[1] + len(idx)
        sse = _sse(design(idx), z)
        dof = max(N - p, 1)
        r2 = 1.0 - sse / sst if sst > 0 else 1.0
        return sse, r2, float(np.sqrt(sse / dof)), sse / N + sigma2_max * p / N, dof

    sse, r2, s, pse, dof = stats(included)
    steps: list[dict[str, Any]] = [dict(step=0, action="start", regressor="", F=float("nan"), r2=r2, s=s, pse=pse,
                                        included=[])]
    seen = {()}
    limit = max_steps if max_steps is not None else 4 * n
    for k in range(1, limit + 1):
        changed = False
        # entry: largest partial F among the excluded candidates
        best, best_F = None, -np.inf
        for j in range(n):
            if j in included:
                continue
            sse_j, *_, dof_j = stats(included + [j])
            F = (sse - sse_j) / (sse_j / dof_j) if sse_j > 0 else np.inf
            if F > best_F:
                best, best_F = j, F
        if best is not None and best_F > f_in and tuple(sorted(included + [best])) not in seen:
            included.append(best)
            sse, r2, s, pse, dof = stats(included)
            seen.add(tuple(sorted(included)))
            steps.append(dict(step=len(steps), action="add", regressor=names[best], F=float(best_F), r2=r2, s=s,
                              pse=pse, included=[names[i] for i in sorted(included)]))
            changed = True
        # removal: smallest partial F among the included
        if len(included) > 1:
            worst, worst_F = None, np.inf
            for j in included:
                rest = [i for i in included if i != j]
                sse_r = stats(rest)[0]
                F = (sse_r - sse) / (sse / dof) if sse > 0 else np.inf
                if F < worst_F:
                    worst, worst_F = j, F
            rest = [i for i in included if i != worst]
            if worst is not None and worst_F < f_out and tuple(sorted(rest)) not in seen:
                included = rest
                sse, r2, s, pse, dof = stats(included)
                seen.add(tuple(sorted(included)))
                steps.append(dict(step=len(steps), action="remove", regressor=names[worst], F=float(worst_F), r2=r2,
                                  s=s, pse=pse, included=[names[i] for i in sorted(included)]))
                changed = True
        if not changed:
            break
    i_best = int(np.argmin([st["pse"] for st in steps]))
    for i, st in enumerate(steps):
        st["chosen"] = i == i_best
    chosen = set(steps[i_best]["included"])
    selected = tuple(nm for nm in names if nm in chosen)
    return StepwiseResult(selected, tuple(steps))
