"""Pure kernels of the maneuver design: regressor responses, information matrices, D/A criteria.

Everything here works on arrays (no I/O, no aircraft configs).  The linear model
is ``ẋ = A x + B u`` (SI units), the regressors of an equation-error model are
``y = C x + D u`` (nondimensional rates, angles in rad, controls in rad).

Information of the regressors (Klein & Morelli 2006, §5.2 and §9.2; Mehra 1974):

* in the time domain, a maneuver window fitted with its own bias gives
  ``X̃ᵀX̃ / σ²`` with X̃ the regressors less their window mean (the bias is
  eliminated: the Schur complement of the bias block);
* in the frequency domain, a sinusoid ``a cos(ωt + φ)`` on input ``j`` held over
  ``N`` samples of whole periods gives ``(N a² / 2) Re(g gᴴ) / σ²`` with
  ``g = C (jωI − A)⁻¹ B e_j + D e_j`` the regressors' frequency response: the
  information of a multisine is the sum over its harmonics (their cross terms
  vanish over whole periods), which is what makes the design a convex problem in
  the power per harmonic.

Criteria on the covariance ``C = J⁻¹`` restricted to the target parameters T:
D (``log det C_TT``: the volume of the targets' confidence ellipsoid, scale-free)
and A (``Σ_i w_i C_ii``: weighted variances; the plan weights by 1/goal²).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy.linalg import expm


def discretize(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation ``Φ = e^{AΔt}``, ``Γ = ∫₀^Δt e^{As} ds B``.

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)
        State matrix, 1/s.
    B : numpy.ndarray, shape (n, m)
        Input matrix (state units per input unit per s).
    dt : float
        Sample interval, s.

    Returns
    -------
    (Phi, Gamma) : numpy.ndarray
        Shapes (n, n) and (n, m).
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float).reshape(A.shape[0], -1)
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = expm(M * float(dt))
    return E[:n, :n], E[:n, n:]


def simulate_regressors(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray, u: np.ndarray,
                        dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Regressors ``y = C x + D u`` of the linear model driven from rest by ``u`` (held over each step).

    Parameters
    ----------
    A, B : numpy.ndarray
        Continuous model, shapes (n, n) and (n, m).
    C, D : numpy.ndarray
        Regressor rows, shapes (r, n) and (r, m).
    u : numpy.ndarray, shape (N, m)
        Input perturbations from trim, rad (held over each step of ``dt``).
    dt : float
        Sample interval, s.

    Returns
    -------
    (y, x) : numpy.ndarray
        Regressors (N, r) and states (N, n) at the samples (x[0] = 0: trim).
    """
    u = np.asarray(u, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    Phi, Gam = discretize(A, B, dt)
    N, n = u.shape[0], Phi.shape[0]
    x = np.zeros((N, n))
    drive = u @ Gam.T
    cur = np.zeros(n)
    for k in range(N):
        x[k] = cur
        cur = Phi @ cur + drive[k]
    y = x @ np.asarray(C, dtype=float).T + u @ np.asarray(D, dtype=float).T
    return y, x


def frequency_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                       freqs_hz: Sequence[float]) -> np.ndarray:
    """Frequency response of the regressors to each input, ``G(f) = C (j2πf I − A)⁻¹ B + D``.

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        Model (n×n, n×m) and regressor rows (r×n, r×m).
    freqs_hz : sequence of float
        Frequencies, Hz.

    Returns
    -------
    numpy.ndarray, complex, shape (F, r, m)
        Regressor units per input unit.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    C = np.asarray(C, dtype=float)
    D = np.asarray(D, dtype=float)
    n = A.shape[0]
    out = np.empty((len(freqs_hz), C.shape[0], B.shape[1]), dtype=complex)
    eye = np.eye(n)
    for i, f in enumerate(freqs_hz):
        out[i] = C @ np.linalg.solve(2j * math.pi * float(f) * eye - A, B) + D
    return out


def sinusoid_information(g: np.ndarray, amplitude: float, n_samples: float) -> np.ndarray:
    """``Σ_t y yᵀ`` of the steady response to ``amplitude · cos(ωt + φ)`` over ``n_samples`` (whole periods).

    Parameters
    ----------
    g : numpy.ndarray, complex, shape (r,)
        Regressors' frequency response to the input at ω.
    amplitude : float
        Input amplitude (rad).
    n_samples : float
        Samples in the record (a whole number of periods).

    Returns
    -------
    numpy.ndarray, shape (r, r)
        ``(N a² / 2) Re(g gᴴ)`` (regressor units squared); divide by σ² for the information.
    """
    g = np.asarray(g, dtype=complex).ravel()
    return 0.5 * float(n_samples) * float(amplitude) ** 2 * np.real(np.outer(g, np.conj(g)))


def window_information(y: np.ndarray, windows: Sequence[tuple[int, int]]) -> np.ndarray:
    """``Σ_w X̃_wᵀ X̃_w``: regressors less their mean over each window (each window has its own bias).

    Parameters
    ----------
    y : numpy.ndarray, shape (N, r)
        Regressor histories.
    windows : sequence of (int, int)
        Sample ranges ``[i0, i1)`` fitted, each with its own bias.

    Returns
    -------
    numpy.ndarray, shape (r, r)
        Regressor units squared.
    """
    y = np.asarray(y, dtype=float)
    M = np.zeros((y.shape[1], y.shape[1]))
    for i0, i1 in windows:
        X = y[int(i0):int(i1)]
        if X.shape[0] < 2:
            continue
        Xc = X - X.mean(axis=0)
        M += Xc.T @ Xc
    return 0.5 * (M + M.T)


def covariance(J: np.ndarray) -> np.ndarray:
    """``J⁻¹`` of a symmetric positive semi-definite information matrix, ``inf`` where undetermined.

    Parameters
    ----------
    J : numpy.ndarray, shape (p, p)
        Information matrix (1 / parameter units squared).

    Returns
    -------
    numpy.ndarray, shape (p, p)
        Covariance.  The inverse is taken on the matrix scaled to a unit diagonal (so
        that units do not spoil its conditioning); a parameter along a direction
        without information (an eigenvalue below 1e-12 of the largest) gets an
        infinite variance and zero covariances, the others the inverse on the rest.
    """
    J = np.asarray(J, dtype=float)
    J = 0.5 * (J + J.T)
    p = J.shape[0]
    d = np.sqrt(np.clip(np.diag(J), 0.0, None))
    C = np.zeros((p, p))
    bad = d <= 0
    idx = np.flatnonzero(~bad)
    if idx.size:
        w, V = np.linalg.eigh(J[np.ix_(idx, idx)] / np.outer(d[idx], d[idx]))
        keep = w > max(float(w.max()), 1e-300) * 1e-12
        Cs = (V[:, keep] / w[keep]) @ V[:, keep].T
        # a parameter with a share in a direction without information is undetermined
        undetermined = np.any(np.abs(V[:, ~keep]) > 1e-6, axis=1) if (~keep).any() else np.zeros(idx.size, bool)
        C[np.ix_(idx, idx)] = Cs / np.outer(d[idx], d[idx])
        bad[idx[undetermined]] = True
    C[bad, :] = 0.0
    C[:, bad] = 0.0
    C[bad, bad] = np.inf
    return C


def criterion(C: np.ndarray, targets: Sequence[int], kind: str = "D",
              weights: Sequence[float] | None = None) -> float:
    """D or A criterion of a covariance on the target parameters (smaller is better).

    Parameters
    ----------
    C : numpy.ndarray, shape (p, p)
        Covariance of all parameters.
    targets : sequence of int
        Indices of the target parameters.
    kind : {"D", "A"}
        ``"D"``: ``log det C_TT``; ``"A"``: ``Σ_i w_i C_ii`` over the targets.
    weights : sequence of float, optional
        A-criterion weights (default 1).

    Returns
    -------
    float
        ``inf`` when a target is undetermined.
    """
    T = list(targets)
    if not T:
        return 0.0
    Ct = np.asarray(C, dtype=float)[np.ix_(T, T)]
    if not np.all(np.isfinite(Ct)):
        return math.inf
    if kind == "D":
        sign, logdet = np.linalg.slogdet(Ct)
        return float(logdet) if sign > 0 else math.inf
    if kind == "A":
        w = np.ones(len(T)) if weights is None else np.asarray(weights, dtype=float)
        return float(np.dot(w, np.diag(Ct)))
    raise ValueError(f"criterion must be 'D' or 'A', got {kind!r}")


def criterion_weight(C: np.ndarray, targets: Sequence[int], kind: str = "D",
                     weights: Sequence[float] | None = None) -> np.ndarray:
    """``W`` with ``−dΦ = tr(W dJ)``: how much the criterion Φ improves per unit of added information.

    For Φ = log det C_TT, ``W = C_{:,T} C_TT⁻¹ C_{T,:}``; for Φ = Σ w_i C_ii,
    ``W = C diag(w)_T C`` (from dC = −C dJ C).  The gain of adding information F
    is then ``tr(W F)``; for F = Re(g gᴴ) it is ``Re(gᴴ W g)``.

    Parameters
    ----------
    C : numpy.ndarray, shape (p, p)
        Current covariance (finite on the targets).
    targets, kind, weights
        As :func:`criterion`.

    Returns
    -------
    numpy.ndarray, shape (p, p)
        Symmetric positive semi-definite.
    """
    C = np.asarray(C, dtype=float)
    T = list(targets)
    CT = C[:, T]
    if kind == "D":
        W = CT @ np.linalg.solve(C[np.ix_(T, T)], CT.T)
    elif kind == "A":
        w = np.ones(len(T)) if weights is None else np.asarray(weights, dtype=float)
        W = (CT * w) @ CT.T
    else:
        raise ValueError(f"criterion must be 'D' or 'A', got {kind!r}")
    return 0.5 * (W + W.T)
