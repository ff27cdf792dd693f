"""Frequency-domain optimal input design: the power of each multisine harmonic (D- or A-optimal).

The information a multisine adds to model m is linear in the power
``p_j = a_j² / 2`` of its harmonics j (each on one control, orthogonal
multisine)::

    J_m(p) = J_m,0 + Σ_j p_j c_m Re(g_mj g_mjᴴ)

with ``g_mj`` the frequency response of model m's regressors to harmonic j
(:func:`fdtool.planning.information.frequency_response`), ``c_m = N / (s_m² κ_m²)``
(N samples, residual variance s², coloured-residual factor κ²) and J_m,0 the
information of the flights already flown.  The criterion Φ(p) = Σ_m φ(J_m(p)⁻¹)
(D: log det of the targets' covariance; A: their weighted variances) is convex in
p, and the constraints are linear: the power of each control (its amplitude
limit over the multisine's peak factor) and, optionally, the mean-square
response of limited states.  The design is solved by the conditional-gradient
(Frank–Wolfe) method with an exact line search: each step moves the power toward
the vertex of the constraint set that the gradient prefers (a linear program),
and the duality gap ``∇Φ·(p − s)`` bounds the distance to the optimum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .information import covariance, criterion, criterion_weight


def _cov(J: np.ndarray) -> np.ndarray:
    """``J⁻¹`` by Cholesky on the unit-diagonal scaling (the optimiser's hot path), else :func:`covariance`."""
    d = np.sqrt(np.diag(J))
    if np.all(d > 0):
        try:
            L = np.linalg.cholesky(J / np.outer(d, d))
        except np.linalg.LinAlgError:
            return covariance(J)
        Li = np.linalg.inv(L)
        return (Li.T @ Li) / np.outer(d, d)
    return covariance(J)


@dataclass(frozen=True)
class DesignProblem:
    """A frequency-domain design problem.

    Attributes
    ----------
    responses : tuple of numpy.ndarray
        Per model, ``G_m`` (complex, n_points × r_m): regressor response of each design point.
    scales : tuple of float
        Per model, ``c_m`` (information per unit power and unit ``Re(g gᴴ)``).
    prior : tuple of numpy.ndarray
        Per model, the information already flown (r_m × r_m).
    targets : tuple of tuple of int
        Per model, the target parameters' indices.
    weights : tuple of numpy.ndarray
        Per model, A-criterion weights of the targets.
    groups : numpy.ndarray of int
        The control (0..n_controls-1) of each design point.
    budgets : numpy.ndarray
        Largest power per control (rad²).
    constraint_rows : numpy.ndarray
        (n_constraints × n_points): mean-square response per unit power of each point.
    constraint_limits : numpy.ndarray
        (n_constraints,): largest mean-square responses.
    kind : str
        ``"D"`` or ``"A"``.
    """

    responses: tuple[np.ndarray, ...]
    scales: tuple[float, ...]
    prior: tuple[np.ndarray, ...]
    targets: tuple[tuple[int, ...], ...]
    weights: tuple[np.ndarray, ...]
    groups: np.ndarray
    budgets: np.ndarray
    constraint_rows: np.ndarray
    constraint_limits: np.ndarray
    kind: str = "D"

    def information(self, p: np.ndarray, only_targets: bool = False) -> list[np.ndarray | None]:
        """Per model ``J_m(p)`` (None for models without targets when ``only_targets``)."""
        out: list[np.ndarray | None] = []
        for G, c, J0, T in zip(self.responses, self.scales, self.prior, self.targets):
            if only_targets and not T:
                out.append(None)
                continue
            M = np.real(G.T @ (p[:, None] * np.conj(G)))
            out.append(J0 + c * 0.5 * (M + M.T))
        return out

    def value(self, p: np.ndarray) -> float:
        """Φ(p) (smaller is better; inf when a target is undetermined)."""
        total = 0.0
        for J, T, w in zip(self.information(p, True), self.targets, self.weights):
            if J is not None:
                total += criterion(_cov(J), T, self.kind, w)
        return total

    def gradient(self, p: np.ndarray) -> np.ndarray:
        """−∂Φ/∂p_j (≥ 0: the gain of power at each design point)."""
        g = np.zeros(self.groups.size)
        for G, c, J, T, w in zip(self.responses, self.scales, self.information(p, True), self.targets, self.weights):
            if J is None:
                continue
            W = criterion_weight(_cov(J), T, self.kind, w)
            g += c * np.real(np.einsum("ji,ik,jk->j", np.conj(G), W, G))
        return g

    def vertex(self, g: np.ndarray) -> np.ndarray:
        """The feasible power allocation that maximises ``g · s`` (a vertex of the constraint set)."""
        n = self.groups.size
        if self.constraint_rows.size == 0:
            s = np.zeros(n)
            for u in range(self.budgets.size):
                idx = np.flatnonzero(self.groups == u)
                if idx.size:
                    s[idx[int(np.argmax(g[idx]))]] = self.budgets[u]
            return s
        from scipy.optimize import linprog

        A_grp = np.zeros((self.budgets.size, n))
        A_grp[self.groups, np.arange(n)] = 1.0
        A = np.vstack([A_grp, self.constraint_rows])
        b = np.concatenate([self.budgets, self.constraint_limits])
        # scaled so that the solver's tolerances do not depend on the units
        scale = float(np.max(g)) if np.max(g) > 0 else 1.0
        res = linprog(-g / scale, A_ub=A, b_ub=b, bounds=[(0.0, None)] * n, method="highs")
        if res.status != 0:
            return np.zeros(n)
        return np.clip(res.x, 0.0, None)

    def feasible_start(self) -> np.ndarray:
        """Each control's budget spread evenly over its points, scaled into the response constraints."""
        p = np.zeros(self.groups.size)
        for u in range(self.budgets.size):
            idx = np.flatnonzero(self.groups == u)
            if idx.size:
                p[idx] = self.budgets[u] / idx.size
        if self.constraint_rows.size:
            load = self.constraint_rows @ p
            with np.errstate(divide="ignore", invalid="ignore"):
                ratio = np.where(load > 0, self.constraint_limits / load, np.inf)
            p *= min(1.0, float(np.min(ratio)))
        return p


@dataclass(frozen=True)
class DesignSolution:
    """The optimal power allocation.

    Attributes
    ----------
    power : numpy.ndarray
        Power per design point (rad²; amplitude ``sqrt(2 p)``).
    value : float
        Φ at the optimum.
    start_value : float
        Φ of the flat (evenly spread) allocation.
    gap : float
        Final duality gap ∇Φ·(p − s) (an upper bound of value − optimum).
    iterations : int
    """

    power: np.ndarray
    value: float
    start_value: float
    gap: float
    iterations: int


def _line_search(problem: DesignProblem, p: np.ndarray, s: np.ndarray, steps: int = 12) -> float:
    """γ in [0, 1] minimising Φ((1 − γ) p + γ s) (golden section; Φ is convex along the segment)."""
    lo, hi = 0.0, 1.0
    r = (math.sqrt(5.0) - 1.0) / 2.0
    a, b = hi - r * (hi - lo), lo + r * (hi - lo)
    fa, fb = problem.value((1 - a) * p + a * s), problem.value((1 - b) * p + b * s)
    for _ in range(steps):
        if fa <= fb:
            hi, b, fb = b, a, fa
            a = hi - r * (hi - lo)
            fa = problem.value((1 - a) * p + a * s)
        else:
            lo, a, fa = a, b, fb
            b = lo + r * (hi - lo)
            fb = problem.value((1 - b) * p + b * s)
    return 0.5 * (lo + hi)


def solve(problem: DesignProblem, iterations: int = 60, tol: float = 1e-3) -> DesignSolution:
    """Minimise Φ(p) over the constraint set by conditional gradients.

    Parameters
    ----------
    problem : DesignProblem
    iterations : int
        Most Frank–Wolfe steps.
    tol : float
        Stop when the duality gap is below ``tol`` (D: in log det units; A: relative to Φ).

    Returns
    -------
    DesignSolution
        The flat start is returned when no step improves it (or Φ is infinite there:
        the design points cannot determine the targets).
    """
    p = problem.feasible_start()
    f0 = problem.value(p)
    f = f0
    gap = math.inf
    it = 0
    if not math.isfinite(f0):
        return DesignSolution(p, f0, f0, gap, 0)
    for it in range(1, iterations + 1):
        g = problem.gradient(p)
        s = problem.vertex(g)
        gap = float(g @ (s - p))
        scale = 1.0 if problem.kind == "D" else max(abs(f), 1e-300)
        if gap <= tol * scale:
            break
        gamma = _line_search(problem, p, s)
        q = (1 - gamma) * p + gamma * s
        fq = problem.value(q)
        if not fq < f:
            break
        p, f = q, fq
    return DesignSolution(p, f, f0, gap, it)


def harmonic_assignment(controls: Sequence[str], k_min: int, k_max: int) -> list[tuple[str, int]]:
    """Harmonics ``k`` of ``1/T`` shared out between the controls (orthogonal multisine, seed 001).

    Harmonics ``k_min..k_max`` are dealt in turn, roll surfaces first, then pitch,
    then yaw (SIDPAC's order, as :func:`fdtool.sim.inputs.orthogonal_multisine`).

    Returns
    -------
    list of (control, k)
    """
    role = {"da": 0, "de": 1, "dr": 2, "dstab": 3}
    ranked = sorted(range(len(controls)), key=lambda i: (role.get(controls[i], 9), i))
    out = []
    for j, k in enumerate(range(int(k_min), int(k_max) + 1)):
        out.append((controls[ranked[j % len(ranked)]], k))
    return out
