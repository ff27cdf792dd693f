"""Method 1 of seed 003: the control mixer.

The slow effectors ``u₂`` cancel, in the least-squares sense, the force and moment
the stuck effectors ``u₁`` produce (seed 003 eqs. 16-18)::

    B₁ u₁ + B₂ u₂ = 0   →   u₂ = −B₂⁺ B₁ u₁,   residual  (I − B₂ B₂⁺) B₁ u₁

The system matrix A is not used: the method ignores what the residual does through
the aircraft's dynamics, which is why it can fail (the seed's rudder case).  The
steady state with both held, ``x = −A⁻¹ (B₁ u₁ + B₂ u₂)``, shows it.

The least-squares weights are the model's rows as they stand (the seed's
unweighted pseudo-inverse), so the residual mixes the units of the state
derivatives (m/s² for v̇, rad/s² for ṗ, ṙ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class MixerSolution:
    """The mixer's answer (perturbations from trim, SI).

    Attributes
    ----------
    u2 : numpy.ndarray
        Slow-effector commands (k,), input units.
    disturbance : numpy.ndarray
        ``B₁ u₁`` (n,), state-derivative units.
    residual : numpy.ndarray
        ``B₁ u₁ + B₂ u₂ = (I − B₂B₂⁺) B₁ u₁`` (n,).
    residual_ratio : float
        ``‖residual‖ / ‖B₁ u₁‖`` (0: cancelled exactly; 1: not at all).
    x_ss : numpy.ndarray or None
        Steady state with the commands held, ``−A⁻¹ residual`` (None when A is singular
        or was not given).
    """

    u2: np.ndarray
    disturbance: np.ndarray
    residual: np.ndarray
    residual_ratio: float
    x_ss: np.ndarray | None


def control_mixer(B1: np.ndarray, u1: np.ndarray, B2: np.ndarray, A: np.ndarray | None = None) -> MixerSolution:
    """Slow-effector commands that cancel the stuck effectors' force and moment.

    Parameters
    ----------
    B1 : (n, j) array
        Columns of B of the stuck effectors.
    u1 : (j,) array
        Their positions relative to trim (rad; throttle fraction; N).
    B2 : (n, k) array
        Columns of B of the slow effectors.
    A : (n, n) array, optional
        State matrix, for the steady state with the commands held.

    Returns
    -------
    MixerSolution
    """
    B1 = np.atleast_2d(np.asarray(B1, dtype=float).T).T
    B2 = np.atleast_2d(np.asarray(B2, dtype=float).T).T
    u1 = np.atleast_1d(np.asarray(u1, dtype=float))
    d = B1 @ u1
    # lstsq is the pseudo-inverse solution (minimum norm when B₂ is rank-deficient) without forming B₂⁺
    u2 = np.linalg.lstsq(B2, -d, rcond=None)[0]
    res = d + B2 @ u2
    nd = float(np.linalg.norm(d))
    ratio = float(np.linalg.norm(res) / nd) if nd > 0 else 0.0
    x_ss = None
    if A is not None:
        A = np.asarray(A, dtype=float)
        if np.linalg.cond(A) < 1e12:
            x_ss = -np.linalg.solve(A, res)
    return MixerSolution(u2, d, res, ratio, x_ss)
