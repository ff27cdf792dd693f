"""Thrust-only check: can the engines alone trim and steer the aircraft? (seed 003 §2, PCA)

A propulsion-controlled aircraft has only its engines: collective thrust (throttle)
moves the flight path through the phugoid, differential thrust yaws it and, through
sideslip and dihedral, rolls it.  With the model's thrust columns B_T the check gives

* **controllability** with a margin: for every eigenvalue λ of A the smallest singular
  value of [Ã − λI, B̃] (the PBH test; its minimum over the modes is Eising's estimate of
  the distance to uncontrollability), on states scaled by their limits' half-ranges
  and inputs by their authority (half their limit range), so that the number
  compares modes in "fraction of what is allowed" (1 SI unit where no limit is given);
* **steering**: the steady-state gain G = −C A⁻¹ B_T from the thrust inputs to the
  steering outputs (bank angle for lateral models, flight-path angle γ = θ − α for
  longitudinal ones), its rank, and the steady output range reachable within the
  thrust limits from the accommodated trim;
* **trim**: the thrust commands that hold the steering outputs against the stuck
  effectors' force and moment (Method 2 with the thrust inputs as slow effectors),
  checked against the limits by the caller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, FdtoolError
from .pi import PISteadyState, pi_regulator, pi_steady_state

#: a mode with a scaled PBH margin below this fraction of ‖[Ã, B̃]‖ counts as uncontrollable
UNCONTROLLABLE_TOL = 1e-6


@dataclass(frozen=True)
class ThrustCheck:
    """Result of :func:`thrust_only_check` (SI, perturbations from trim).

    Attributes
    ----------
    inputs : tuple of str
        Thrust inputs used.
    eigenvalues : numpy.ndarray
        Eigenvalues of A, 1/s.
    mode_margins : numpy.ndarray
        Scaled PBH margin of each eigenvalue (σ_min of [Ã − λI, B̃]).
    margin : float
        Their minimum (distance-to-uncontrollability estimate).
    controllable : bool
        Every mode's margin above :data:`UNCONTROLLABLE_TOL` × ‖[Ã, B̃]‖.
    outputs : tuple of str
        Steering outputs.
    dc_gain : numpy.ndarray
        Steady output per unit thrust input (outputs × inputs); NaN when A is singular.
    steerable : bool
        ``dc_gain`` has full row rank: every steering output can be set independently.
    trim : PISteadyState or None
        Thrust commands and state change that hold the outputs against the disturbance.
    trim_note : str
        Why ``trim`` is None, if it is.
    """

    inputs: tuple[str, ...]
    eigenvalues: np.ndarray
    mode_margins: np.ndarray
    margin: float
    controllable: bool
    outputs: tuple[str, ...]
    dc_gain: np.ndarray
    steerable: bool
    trim: PISteadyState | None
    trim_note: str = ""


def thrust_only_check(A: np.ndarray, BT: np.ndarray, C: np.ndarray, d: np.ndarray,
                      state_scale: np.ndarray | None = None, authority: np.ndarray | None = None,
                      inputs: tuple[str, ...] = (), outputs: tuple[str, ...] = ()) -> ThrustCheck:
    """Controllability, steering gain and trim of a model by its thrust inputs alone.

    Parameters
    ----------
    A : (n, n) array
        State matrix, SI.
    BT : (n, k) array
        Thrust inputs' columns of B.
    C : (m, n) array
        Steering outputs.
    d : (n,) array
        Constant forcing of the stuck effectors (B₁ u₁); zeros when none.
    state_scale : (n,) array, optional
        Scale of each state (half its limit range), default 1.
    authority : (k,) array, optional
        Half the range of each thrust input, default 1.
    inputs, outputs : tuple of str
        Names (for the result).
    """
    A = np.asarray(A, dtype=float)
    BT = np.atleast_2d(np.asarray(BT, dtype=float).T).T
    C = np.atleast_2d(np.asarray(C, dtype=float))
    n, k = BT.shape
    s = np.ones(n) if state_scale is None else np.asarray(state_scale, dtype=float)
    a = np.ones(k) if authority is None else np.asarray(authority, dtype=float)
    At = A * s[None, :] / s[:, None]
    Bt = BT * a[None, :] / s[:, None]
    ev = np.linalg.eigvals(A)
    margins = np.array([np.linalg.svd(np.hstack([At - lam * np.eye(n), Bt]), compute_uv=False)[-1] for lam in ev])
    scale = max(1.0, float(np.linalg.norm(np.hstack([At, Bt]), 2)))
    margin = float(margins.min()) if margins.size else 0.0
    controllable = bool(margin > UNCONTROLLABLE_TOL * scale)
    if np.linalg.cond(A) < 1e12:
        G = -C @ np.linalg.solve(A, BT)
        steerable = bool(np.linalg.matrix_rank(G, tol=1e-9 * max(1.0, np.abs(G).max())) == C.shape[0])
    else:
        G = np.full((C.shape[0], k), np.nan)
        steerable = False
    trim, note = None, ""
    try:
        design = pi_regulator(A, BT, C)
        trim = pi_steady_state(design, A, BT, d)
    except FdtoolError as e:
        note = str(e)
    except np.linalg.LinAlgError as e:  # a singular closed loop
        note = f"no steady state ({e})"
    return ThrustCheck(tuple(inputs), ev, margins, margin, controllable, tuple(outputs), G, steerable, trim, note)


def steer_range(G: np.ndarray, y0: np.ndarray, du_low: np.ndarray, du_high: np.ndarray) -> tuple[np.ndarray,
                                                                                                   np.ndarray]:
    """Steady output range y0 + G Δu over the box du_low ≤ Δu ≤ du_high, one output at a time.

    Parameters
    ----------
    G : (m, k) array
        Steady-state gain.
    y0 : (m,) array
        Outputs at the trim the range starts from.
    du_low, du_high : (k,) array
        Room left to each input (limit minus its trimmed value; ±inf without limits).
    """
    G = np.atleast_2d(G)
    with np.errstate(invalid="ignore"):
        lo = G * du_low[None, :]
        hi = G * du_high[None, :]
    lo = np.where(G == 0, 0.0, lo)
    hi = np.where(G == 0, 0.0, hi)
    return y0 + np.minimum(lo, hi).sum(axis=1), y0 + np.maximum(lo, hi).sum(axis=1)


def default_steer_outputs(states: tuple[str, ...]) -> tuple[str, ...]:
    """Bank angle for a lateral model, flight-path angle for a longitudinal one, both for a full one."""
    out = []
    if "theta" in states and "alpha" in states:
        out.append("gamma")
    if "phi" in states:
        out.append("phi")
    if not out:
        raise ConfigError(f"no default steering output for states {list(states)}: give --steer")
    return tuple(out)
