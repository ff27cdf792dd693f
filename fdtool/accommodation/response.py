"""Time responses of the linear model to the failure, with and without accommodation.

As in seed 003 §4.2, the stuck effectors and the slow effectors' commands are steps
at t = 0 from the old trim, actuator dynamics left out (Figs. 5 and 6); the PI
regulator is also simulated in the loop (u₂ = K₁x + K₂ε), which is how Method 2
reaches its steady state in flight.  The integration is exact for the held inputs
(zero-order hold, :func:`fdtool.sim.linear.simulate_linear_states`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ..sim.linear import simulate_linear_states
from .pi import PIDesign

#: the cases simulated, in the order figures and tables show them
CASES = {
    "failure": "failure, no accommodation",
    "mixer": "Method 1: mixer commands (steps)",
    "pi": "Method 2: PI steady-state commands (steps)",
    "pi_loop": "Method 2: PI regulator in the loop",
}


@dataclass(frozen=True)
class Response:
    """One simulated case.

    Attributes
    ----------
    name, label : str
        Key of :data:`CASES` and its description.
    x : numpy.ndarray
        States (N × n), perturbations from the old trim, SI.
    u2 : numpy.ndarray
        Slow-effector commands (N × k), SI (zeros for the unaccommodated failure).
    """

    name: str
    label: str
    x: np.ndarray
    u2: np.ndarray


@dataclass(frozen=True)
class Responses:
    """All cases on one time base.

    Attributes
    ----------
    time : numpy.ndarray
        s from the failure.
    states, slow : tuple of str
        Column names of ``x`` and ``u2``.
    cases : mapping
        name -> :class:`Response`.
    """

    time: np.ndarray
    states: tuple[str, ...]
    slow: tuple[str, ...]
    cases: Mapping[str, Response] = field(default_factory=dict)

    def final(self, case: str) -> np.ndarray:
        """States at the end of ``case``."""
        return self.cases[case].x[-1]


def step_response(A: np.ndarray, forcing: np.ndarray, t: np.ndarray) -> np.ndarray:
    """States of ẋ = A x + f for a constant ``f`` from x(0) = 0, on the uniform grid ``t`` (s)."""
    dt = float(t[1] - t[0])
    x, _ = simulate_linear_states(A, np.asarray(forcing, dtype=float).reshape(-1, 1), np.ones((t.size, 1)), dt)
    return x


def simulate_responses(A: np.ndarray, B2: np.ndarray, d: np.ndarray, duration_s: float, dt: float,
                       states: tuple[str, ...], slow: tuple[str, ...], u2_mixer: np.ndarray | None = None,
                       u2_pi: np.ndarray | None = None, design: PIDesign | None = None) -> Responses:
    """Simulate the failure alone and each method's accommodation.

    Parameters
    ----------
    A, B2 : numpy.ndarray
        Model and the slow effectors' columns.
    d : (n,) array
        Stuck effectors' forcing B₁ u₁.
    duration_s, dt : float
        Length and step, s.
    states, slow : tuple of str
        Names for the result.
    u2_mixer, u2_pi : numpy.ndarray, optional
        Commands of Method 1 / Method 2 (steps); a case is left out when None.
    design : PIDesign, optional
        The regulator, for the closed-loop case.
    """
    t = np.arange(int(round(duration_s / dt)) + 1) * dt
    k = B2.shape[1]
    zeros = np.zeros((t.size, k))
    cases: dict[str, Response] = {"failure": Response("failure", CASES["failure"], step_response(A, d, t), zeros)}
    for name, u2 in (("mixer", u2_mixer), ("pi", u2_pi)):
        if u2 is not None:
            x = step_response(A, d + B2 @ u2, t)
            cases[name] = Response(name, CASES[name], x, np.tile(u2, (t.size, 1)))
    if design is not None:
        n, m = A.shape[0], design.C.shape[0]
        z = step_response(design.closed_loop(A, B2), np.concatenate([d, np.zeros(m)]), t)
        x, eps = z[:, :n], z[:, n:]
        cases["pi_loop"] = Response("pi_loop", CASES["pi_loop"], x, x @ design.K1.T + eps @ design.K2.T)
    return Responses(t, tuple(states), tuple(slow), cases)
