"""Seed 003's B-747 lateral model as printed, and the rounding bound of numbers computed from it."""

from __future__ import annotations

from typing import Callable

import numpy as np

from fdtool.accommodation import LinearModel

#: seed 003 §3.1 / ../shared/reference-models.md: states v (m/s), p, r (rad/s), phi (rad)
A = np.array([[-0.104, 8.94, -205.0, 9.79],
              [-0.0144, -0.804, 0.317, 0.0],
              [0.00450, -0.0531, -0.193, 0.0],
              [0.0, 1.0, 0.0437, 0.0]])
#: inputs da, dr, dstab (rad)
B = np.array([[0.0, 2.91, 0.0],
              [0.210, 0.211, 0.279],
              [0.0199, -0.610, 0.0179],
              [0.0, 0.0, 0.0]])
STATES = ("v", "p", "r", "phi")
INPUTS = ("da", "dr", "dstab")
V = 205.0

#: half a unit of the last printed digit of each entry (the printed A and B are rounded)
A_HALF_ULP = np.array([[5e-4, 5e-3, 0.5, 5e-3],
                       [5e-5, 5e-4, 5e-4, 0.0],
                       [5e-6, 5e-5, 5e-4, 0.0],
                       [0.0, 0.0, 5e-5, 0.0]])
B_HALF_ULP = np.array([[0.0, 5e-3, 0.0],
                       [5e-4, 5e-4, 5e-4],
                       [5e-5, 5e-4, 5e-5],
                       [0.0, 0.0, 0.0]])


def model() -> LinearModel:
    """The printed model as a LinearModel (exact: no parameters)."""
    return LinearModel(A, B, STATES, INPUTS, "seed 003 B-747 lateral (printed)", V_mps=V)


def rounding_bound(f: Callable[[np.ndarray, np.ndarray], float]) -> float:
    """First-order bound of |f(A, B)| change when every printed entry moves by half its last digit.

    The seed computed its numbers from unrounded matrices; a test vector is reproduced
    when the difference is within this bound (linear: Σ |∂f/∂entry| × half-ulp).
    """
    total = 0.0
    for which, M, H in (("A", A, A_HALF_ULP), ("B", B, B_HALF_ULP)):
        for i, j in zip(*np.nonzero(H)):
            h = H[i, j] * 1e-3
            Mp, Mm = M.copy(), M.copy()
            Mp[i, j] += h
            Mm[i, j] -= h
            args_p = (Mp, B) if which == "A" else (A, Mp)
            args_m = (Mm, B) if which == "A" else (A, Mm)
            total += abs((f(*args_p) - f(*args_m)) / (2 * h)) * H[i, j]
    return total
