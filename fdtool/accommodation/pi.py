"""Method 2 of seed 003: steady-state controls of the PI-type optimal regulator.

The slow effectors are the inputs of a stabilising regulator with integral action on
chosen outputs ``e = C x`` (seed 003 §3.2, eqs. 19-22; the PI-type optimal regulator
of Saeki et al.'s textbook).  On the augmented system

    d/dt [ẋ; e] = Ā [ẋ; e] + B̄ u̇₂,   Ā = [[A, 0], [C, 0]],   B̄ = [[B₂], [0]]

the cost ∫ (eᵀQe + u̇₂ᵀRu̇₂) dt (the frequency weight s on u₂ keeps the slow
effectors' motion small) is minimised by u̇₂ = K₁ẋ + K₂e, i.e.

    u₂ = K₁ x + K₂ ε,  ε = ∫ e dt,   [K₁ K₂] = −R⁻¹ B̄ᵀ P,
    P Ā + Āᵀ P − P B̄ R⁻¹ B̄ᵀ P + C̄ᵀ Q C̄ = 0,   C̄ = [0  I].

Against the stuck effectors' constant force and moment d = B₁u₁ the closed loop
settles where (eq. 22)

    [[A + B₂K₁, B₂K₂], [C, 0]] [x_ss; ε_ss] = [−d; 0],   u₂,ss = K₁ x_ss + K₂ ε_ss.

``u₂,ss`` are the slow effectors' commands and ``x_ss`` the change of the trim
state.  When there are as many tracked outputs as slow effectors, the steady state
is the solution of A x + B₂ u₂ = −d, C x = 0 and does not depend on Q and R (they
shape the transient only); with fewer outputs, Q and R choose among the equilibria.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError


@dataclass(frozen=True)
class PIDesign:
    """A PI-type optimal regulator u₂ = K₁ x + K₂ ∫ C x dt.

    Attributes
    ----------
    K1 : numpy.ndarray
        State gain (k×n), input units per state unit.
    K2 : numpy.ndarray
        Integral gain (k×m).
    C : numpy.ndarray
        Tracked outputs (m×n).
    Q, R : numpy.ndarray
        Weights (m×m, k×k).
    P : numpy.ndarray
        Riccati solution ((n+m)×(n+m)).
    eigenvalues : numpy.ndarray
        Closed-loop eigenvalues of [[A + B₂K₁, B₂K₂], [C, 0]], 1/s.
    """

    K1: np.ndarray
    K2: np.ndarray
    C: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    P: np.ndarray
    eigenvalues: np.ndarray

    def closed_loop(self, A: np.ndarray, B2: np.ndarray) -> np.ndarray:
        """The closed-loop matrix on [x; ε]."""
        m = self.C.shape[0]
        return np.block([[A + B2 @ self.K1, B2 @ self.K2], [self.C, np.zeros((m, m))]])


@dataclass(frozen=True)
class PISteadyState:
    """Where the PI-regulated aircraft settles (perturbations from the old trim, SI).

    Attributes
    ----------
    u2 : numpy.ndarray
        Slow-effector commands (k,).
    x : numpy.ndarray
        State change (n,): the new trim is the old one plus ``x``.
    eps : numpy.ndarray
        Integrator states (m,).
    """

    u2: np.ndarray
    x: np.ndarray
    eps: np.ndarray


def check_pi_structure(A: np.ndarray, B2: np.ndarray, C: np.ndarray, what: str = "the PI regulator") -> None:
    """Raise ConfigError unless the PI regulator on (A, B₂, C) can be stabilising.

    Needs no more tracked outputs than slow effectors, and
    rank [[A, B₂], [C, 0]] = n + m (otherwise the integrators cannot all be
    driven: the outputs cannot be held at their references in steady state).
    """
    n, k = B2.shape
    m = C.shape[0]
    if m > k:
        raise ConfigError(f"{what}: {m} tracked outputs but {k} slow effector(s); track at most {k} "
                          f"(integral action needs one effector per output)")
    M = np.block([[A, B2], [C, np.zeros((m, k))]])
    if np.linalg.matrix_rank(M, tol=1e-9 * max(1.0, np.abs(M).max())) < n + m:
        raise ConfigError(f"{what}: the tracked outputs cannot be held by these slow effectors in steady state "
                          f"(rank [[A, B2], [C, 0]] < n + m); choose other outputs")


def pi_regulator(A: np.ndarray, B2: np.ndarray, C: np.ndarray, Q: np.ndarray | None = None,
                 R: np.ndarray | None = None) -> PIDesign:
    """Design the PI-type optimal regulator (see the module docstring).

    Parameters
    ----------
    A : (n, n) array
        State matrix, SI.
    B2 : (n, k) array
        Slow effectors' columns of B.
    C : (m, n) array
        Tracked outputs (e = C x is driven to zero).
    Q : (m, m) array, optional
        Weight on e (default the identity, as seed 003).
    R : (k, k) array, optional
        Weight on u̇₂ (default the identity: R = 1 for one effector, as seed 003).

    Raises
    ------
    ConfigError
        When the structure cannot be stabilised (:func:`check_pi_structure`) or the
        Riccati equation has no stabilising solution.
    """
    from scipy.linalg import solve_continuous_are

    A = np.asarray(A, dtype=float)
    B2 = np.atleast_2d(np.asarray(B2, dtype=float).T).T
    C = np.atleast_2d(np.asarray(C, dtype=float))
    n, k = B2.shape
    m = C.shape[0]
    Q = np.eye(m) if Q is None else np.atleast_2d(np.asarray(Q, dtype=float))
    R = np.eye(k) if R is None else np.atleast_2d(np.asarray(R, dtype=float))
    if Q.shape != (m, m) or R.shape != (k, k):
        raise ConfigError(f"PI weights: Q must be {m}×{m} and R {k}×{k} (got {Q.shape}, {R.shape})")
    if np.any(np.linalg.eigvalsh(0.5 * (Q + Q.T)) < 0) or np.any(np.linalg.eigvalsh(0.5 * (R + R.T)) <= 0):
        raise ConfigError("PI weights: Q must be positive semi-definite and R positive definite")
    check_pi_structure(A, B2, C)
    Abar = np.block([[A, np.zeros((n, m))], [C, np.zeros((m, m))]])
    Bbar = np.vstack([B2, np.zeros((m, k))])
    Cbar = np.hstack([np.zeros((m, n)), np.eye(m)])
    try:
        P = solve_continuous_are(Abar, Bbar, Cbar.T @ Q @ Cbar, R)
    except (np.linalg.LinAlgError, ValueError) as e:
        raise ConfigError(f"the PI regulator's Riccati equation has no stabilising solution ({e})") from None
    K = -np.linalg.solve(R, Bbar.T @ P)
    K1, K2 = K[:, :n], K[:, n:]
    ev = np.linalg.eigvals(Abar + Bbar @ K)
    if np.max(ev.real) >= 0:
        raise ConfigError("the PI regulator does not stabilise the model (a closed-loop eigenvalue has Re >= 0): "
                          "an unstable mode that the slow effectors cannot reach, or one the outputs do not see")
    return PIDesign(K1, K2, C, Q, R, P, ev)


def pi_steady_state(design: PIDesign, A: np.ndarray, B2: np.ndarray, d: np.ndarray) -> PISteadyState:
    """The equilibrium of the PI-regulated model under the constant disturbance ``d`` (eq. 22).

    Parameters
    ----------
    design : PIDesign
    A, B2 : numpy.ndarray
        The model the regulator acts on.
    d : (n,) array
        Constant state-derivative forcing (the stuck effectors' B₁ u₁).
    """
    A = np.asarray(A, dtype=float)
    B2 = np.atleast_2d(np.asarray(B2, dtype=float).T).T
    n = A.shape[0]
    m = design.C.shape[0]
    z = np.linalg.solve(design.closed_loop(A, B2), np.concatenate([-np.asarray(d, dtype=float), np.zeros(m)]))
    x, eps = z[:n], z[n:]
    return PISteadyState(design.K1 @ x + design.K2 @ eps, x, eps)
