"""Simulation of a :class:`~fdtool.dynamics.model.DynamicModel` at the data rate.

Two fixed-step integrators, as the reference analyses use them:

* ``rk4`` — classical fourth-order Runge–Kutta over each sample interval.  The
  input at the two half-step stages is the mean of u(k) and u(k+1) for
  ``interpolation = "linear"`` (FVSysID's ``ruku4``) or u(k) for ``"hold"``.
* ``ab3`` — third-order Adams–Bashforth, x(k+1) = x(k) + Δt/12 (23 f(k) − 16 f(k−1)
  + 5 f(k−2)) (SIDPAC's ``adamb3``), one model evaluation per sample.  It needs two
  past derivatives: the first two steps are taken by RK4.

Every simulation is batched over parameter sets (``theta`` of shape ``(k, n_θ)``):
the Jacobians of output error simulate all perturbed sets together.

For a linear model, :func:`simulate_sensitivities` integrates the sensitivity
equations ṡ_j = A s_j + ∂A/∂θ_j x + ∂B/∂θ_j u + ∂b_x/∂θ_j with the *same* scheme.
Differentiating an explicit Runge–Kutta or Adams step gives exactly that scheme
applied to the variational equations, so these sensitivities are the exact
derivatives of the discrete simulation (not an approximation of them).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..errors import EstimationError
from .model import DynamicModel


class SimulationDiverged(EstimationError):
    """The simulated states left the finite numbers (an unstable parameter trial)."""


def _inputs(model: DynamicModel, u: Any, n: int | None = None) -> np.ndarray:
    arr = np.asarray(u, dtype=float)
    if model.n_inputs == 0:
        if n is None:
            n = arr.shape[0] if arr.ndim >= 1 else 0
        return np.zeros((n, 0))
    if arr.ndim == 1 and model.n_inputs == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] != model.n_inputs:
        raise EstimationError(f"model {model.name!r}: inputs must be an (N, {model.n_inputs}) array "
                              f"({', '.join(model.inputs)}), got shape {arr.shape}")
    return arr


def _check(x: np.ndarray, model: DynamicModel, i: int, dt: float) -> None:
    if not np.all(np.isfinite(x)):
        raise SimulationDiverged(f"model {model.name!r}: the simulation diverged at sample {i} "
                                 f"(t = {i * dt:.3g} s from the maneuver start)")


def simulate(model: DynamicModel, theta: Any, x0: Any, u: Any, dt: float, method: str | None = None,
             interpolation: str | None = None, return_states: bool = False) -> Any:
    """Outputs (and states) of ``model`` over a maneuver.

    Parameters
    ----------
    model : DynamicModel
    theta : array_like, shape (n_θ,) or (k, n_θ)
        Parameter set(s).
    x0 : array_like, shape (n_x,) or (k, n_x)
        Initial state(s) at the first sample.
    u : array_like, shape (N, n_u)
        Inputs at the samples (SI units, radians).
    dt : float
        Sample interval, s.
    method : {"rk4", "ab3"}, optional
        Integrator (default: the model's).
    interpolation : {"linear", "hold"}, optional
        Inputs between samples (default: the model's).
    return_states : bool
        Also return the states.

    Returns
    -------
    numpy.ndarray or (numpy.ndarray, numpy.ndarray)
        Outputs ``(k, N, n_y)``; with ``return_states`` also the states ``(k, N, n_x)``.

    Raises
    ------
    SimulationDiverged
        When the states become NaN or infinite.
    """
    method = method or model.integrator
    interp = interpolation or model.interpolation
    U = _inputs(model, u)
    n = U.shape[0]
    P = np.atleast_2d(np.asarray(theta, dtype=float))
    X0 = np.atleast_2d(np.asarray(x0, dtype=float)) if model.n_states else np.zeros((1, 0))
    k = max(P.shape[0], X0.shape[0])
    if P.shape[1] != model.n_parameters or X0.shape[1] != model.n_states:
        raise EstimationError(f"model {model.name!r}: theta must have {model.n_parameters} and x0 "
                              f"{model.n_states} columns, got {P.shape[1]} and {X0.shape[1]}")
    P = np.ascontiguousarray(np.broadcast_to(P, (k, P.shape[1])))
    x = np.array(np.broadcast_to(X0, (k, X0.shape[1])), dtype=float)
    if method == "rk4" and getattr(model, "is_linear", False) and not return_states:
        return model.simulate_rk4(P, x, U, dt, interp)
    Y = np.empty((k, n, model.n_outputs))
    X = np.empty((k, n, model.n_states)) if return_states else None
    hist: list[np.ndarray] = []
    rhs = model.rhs
    for i in range(n):
        u1 = U[i]
        xd, y = rhs(x, u1, P, True)
        Y[:, i] = y
        if X is not None:
            X[:, i] = x
        if i == n - 1 or model.n_states == 0:
            continue
        u2 = U[i + 1]
        if method == "ab3" and len(hist) >= 2:
            x = x + (dt / 12.0) * (23.0 * xd - 16.0 * hist[-1] + 5.0 * hist[-2])
        else:
            um = 0.5 * (u1 + u2) if interp == "linear" else u1
            ue = u2 if interp == "linear" else u1
            k1 = xd
            k2 = rhs(x + 0.5 * dt * k1, um, P, False)[0]
            k3 = rhs(x + 0.5 * dt * k2, um, P, False)[0]
            k4 = rhs(x + dt * k3, ue, P, False)[0]
            x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if method == "ab3":
            hist.append(xd)
            if len(hist) > 2:
                hist.pop(0)
        _check(x, model, i + 1, dt)
    if X is not None:
        return Y, X
    return Y


def simulate_sensitivities(model: Any, theta: Any, x0: Any, u: Any, dt: float, free: Sequence[int],
                           free_x0: Sequence[int] = (), method: str | None = None,
                           interpolation: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Outputs of a linear model and their exact derivatives with respect to chosen parameters and initial states.

    Parameters
    ----------
    model : LinearModel
        A model with ``is_linear`` true (``matrices`` and ``matrix_derivatives``).
    theta : array_like, shape (n_θ,)
        Parameters.
    x0 : array_like, shape (n_x,)
        Initial state.
    u : array_like, shape (N, n_u)
        Inputs, SI.
    dt : float
        Sample interval, s.
    free : sequence of int
        Parameter indices to differentiate with respect to.
    free_x0 : sequence of int
        State indices whose initial value is differentiated with respect to.
    method, interpolation : str, optional
        As in :func:`simulate`.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Outputs ``(N, n_y)`` and sensitivities ``(N, n_y, len(free) + len(free_x0))``
        (parameter columns first, then the initial states).
    """
    if not getattr(model, "is_linear", False):
        raise EstimationError(f"model {model.name!r}: analytic sensitivities need a linear model")
    method = method or model.integrator
    interp = interpolation or model.interpolation
    U = _inputs(model, u)
    n = U.shape[0]
    p = np.asarray(theta, dtype=float).ravel()
    A, B, C, D, bx, by = model.matrices(p)
    dA, dB, dC, dD, dbx, dby = model.matrix_derivatives(p, free)
    free = list(free)
    nf, nx0 = len(free), len(free_x0)
    m = nf + nx0
    nx = model.n_states
    x = np.asarray(x0, dtype=float).ravel().copy()
    S = np.zeros((nx, m))
    for c, i in enumerate(free_x0):
        S[i, nf + c] = 1.0
    if method == "rk4":
        return _rk4_sensitivities(model, p, x, S, U, dt, interp, free, (A, B, C, D, bx, by),
                                  (dA, dB, dC, dD, dbx, dby))
    Y = np.empty((n, model.n_outputs))
    dY = np.empty((n, model.n_outputs, m))

    def rhs(xs: np.ndarray, Ss: np.ndarray, uu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xd = A @ xs + B @ uu + bx
        Sd = A @ Ss
        if nf:
            # forcing of each parameter's sensitivity: ∂A/∂θ x + ∂B/∂θ u + ∂b_x/∂θ
            Sd[:, :nf] += (dA @ xs + dB @ uu + dbx).T
        return xd, Sd

    hist: list[tuple[np.ndarray, np.ndarray]] = []
    for i in range(n):
        u1 = U[i]
        Y[i] = C @ x + D @ u1 + by
        dY[i] = C @ S
        if nf:
            dY[i, :, :nf] += (dC @ x + dD @ u1 + dby).T
        if i == n - 1 or nx == 0:
            continue
        u2 = U[i + 1]
        xd, Sd = rhs(x, S, u1)
        if method == "ab3" and len(hist) >= 2:
            (x1, S1), (x2, S2) = hist[-1], hist[-2]
            x = x + (dt / 12.0) * (23.0 * xd - 16.0 * x1 + 5.0 * x2)
            S = S + (dt / 12.0) * (23.0 * Sd - 16.0 * S1 + 5.0 * S2)
        else:
            um = 0.5 * (u1 + u2) if interp == "linear" else u1
            ue = u2 if interp == "linear" else u1
            k1x, k1s = xd, Sd
            k2x, k2s = rhs(x + 0.5 * dt * k1x, S + 0.5 * dt * k1s, um)
            k3x, k3s = rhs(x + 0.5 * dt * k2x, S + 0.5 * dt * k2s, um)
            k4x, k4s = rhs(x + dt * k3x, S + dt * k3s, ue)
            x = x + (dt / 6.0) * (k1x + 2.0 * k2x + 2.0 * k3x + k4x)
            S = S + (dt / 6.0) * (k1s + 2.0 * k2s + 2.0 * k3s + k4s)
        if method == "ab3":
            hist.append((xd, Sd))
            if len(hist) > 2:
                hist.pop(0)
        _check(x, model, i + 1, dt)
    return Y, dY


def _rk4_sensitivities(model: Any, p: np.ndarray, x0: np.ndarray, S0: np.ndarray, U: np.ndarray, dt: float,
                       interp: str, free: Sequence[int], mats: tuple[np.ndarray, ...],
                       dmats: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray]:
    """RK4 of the state and its sensitivities as one augmented linear system z = [x, s₁ … s_m].

    ż = Ã z + f̃(t) with Ã = [[A, 0], [∂A/∂θ_j, A]] (block lower triangular) and
    f̃ = [B u + b_x, ∂B/∂θ_j u + ∂b_x/∂θ_j]; one RK4 step of it is a linear map
    (:func:`fdtool.dynamics.linear.rk4_maps`), the same numbers as stepping the
    variational equations, in one small matrix product per sample.
    """
    from .linear import _forcing, rk4_maps

    A, B, C, D, bx, by = mats
    dA, dB, dC, dD, dbx, dby = dmats
    nx, nu = A.shape[0], B.shape[1]
    m = S0.shape[1]
    nf = len(free)
    na = nx * (1 + m)
    At = np.zeros((na, na))
    Bt = np.zeros((na, nu))
    bt = np.zeros(na)
    At[:nx, :nx] = A
    Bt[:nx] = B
    bt[:nx] = bx
    for c in range(m):
        blk = slice(nx * (1 + c), nx * (2 + c))
        At[blk, blk] = A
        if c < nf:
            At[blk, :nx] = dA[c]
            Bt[blk] = dB[c]
            bt[blk] = dbx[c]
    Phi, c1, cm, c2 = rk4_maps(At[None], dt)
    G = (U @ Bt.T + bt)[None]
    F = _forcing(G, c1, cm, c2, interp)[0]
    n = U.shape[0]
    Z = np.empty((n, na))
    z = np.concatenate([x0, S0.T.ravel()])
    Ph = Phi[0]
    for i in range(n):
        Z[i] = z
        if i < n - 1:
            z = Ph @ z + F[i]
    if not np.all(np.isfinite(Z)):
        raise SimulationDiverged(f"model {model.name!r}: the simulation diverged")
    X = Z[:, :nx]
    Sx = Z[:, nx:].reshape(n, m, nx)  # (N, m, n_x)
    Y = X @ C.T + U @ D.T + by
    dY = np.einsum("ij,nmj->nim", C, Sx)
    if nf:
        dY[:, :, :nf] += np.einsum("cij,nj->nic", dC, X) + np.einsum("cij,nj->nic", dD, U) + dby.T[None]
    return Y, dY
