"""Which surface: split-surface asymmetry and naming a change from the parameters that moved."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..flight import FlightData
from .detect import FlightChange

#: surfaces logged as two sides, and their sides
SPLIT_SURFACES = {"de": ("de_left", "de_right"), "da": ("da_left", "da_right")}
#: control power of each surface: the derivative of the moment it exists for.  A failure moves
#: it by the lost fraction (30-70 %); the other derivatives of the surface (CY_da, CX_de...) are
#: small, poorly determined, and drift with the flight condition when the aircraft leaves trim
SURFACE_POWER = {
    "de": ("Cm_de", "Cm_de_left", "Cm_de_right"),
    "da": ("Cl_da", "Cl_da_left", "Cl_da_right"),
    "dr": ("Cn_dr",),
}
#: what a change of the mass properties moves: the force coefficients' stability derivatives
#: and biases (seed 001's payload drop), identified with the config's mass: all of them scaled
#: by m_config / m_true
MASS_PARAMETERS = ("CZ_alpha", "CZ_0", "CL_alpha", "CL_0", "CY_beta")
#: smallest relative change that implicates a surface or the mass (healthy drift of a
#: condition-dependent derivative stays below it; a failure of interest is 30 % or more)
MIN_RELATIVE = 0.1
#: a surface is held when it moves less than this, rad (logged control deflections are noise-free
#: or quantised; a moving healthy side moves by degrees)
HELD_RAD = math.radians(0.05)


@dataclass(frozen=True)
class Asymmetry:
    """Two sides of a surface that stopped moving together.

    Attributes
    ----------
    surface : str
        ``de`` or ``da``.
    t_start : float
        First time the sides differ by more than the threshold for long enough, s.
    side : str
        The side that failed (the one that stopped moving): ``de_left``...; ``""`` when both move.
    stuck_rad : float
        Where the failed side is held, rad (nan when it still moves).
    max_difference_rad : float
        Largest |left − right| after the onset, rad.
    t_last_moved : float
        Last time before the onset at which the failed side still moved, s: it stuck at or
        after this (``t_start`` when it jumped to its stuck position; nan when both move).
    """

    surface: str
    t_start: float
    side: str
    stuck_rad: float
    max_difference_rad: float
    t_last_moved: float = math.nan


def find_asymmetries(flight: FlightData, threshold_rad: float, min_duration_s: float) -> list[Asymmetry]:
    """Split surfaces whose sides stop moving together (seed 000's stuck left stabilator).

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight.
    threshold_rad : float
        |left − right| above this is an asymmetry, rad.
    min_duration_s : float
        For at least this long, s.
    """
    out = []
    t = flight.time
    dt = flight.dt
    need = max(1, int(math.ceil(min_duration_s / dt)))
    for surf, (lname, rname) in SPLIT_SURFACES.items():
        if lname not in flight or rname not in flight:
            continue
        left, right = flight.values(lname), flight.values(rname)
        # remove a constant rigging offset: the sides' difference at the start of the log
        diff = np.abs((left - right) - np.median((left - right)[: max(need, int(round(2.0 / dt)))]))
        over = diff > threshold_rad
        run = np.convolve(over.astype(int), np.ones(need, dtype=int), mode="valid")
        hits = np.flatnonzero(run >= need)
        if hits.size == 0:
            continue
        k0 = int(hits[0])
        after_l, after_r = left[k0:], right[k0:]
        spans = {lname: float(np.ptp(after_l)), rname: float(np.ptp(after_r))}
        side = min(spans, key=spans.get)
        if spans[side] > HELD_RAD or spans[side] >= max(spans.values()):
            side = ""
        stuck = float(np.median(after_l if side == lname else after_r)) if side else math.nan
        t_moved = math.nan
        if side:
            x = left if side == lname else right
            moved = np.flatnonzero(np.abs(np.diff(x[: k0 + 1])) > 0.1 * HELD_RAD)
            t_moved = float(t[moved[-1] + 1]) if moved.size else float(t[0])
        out.append(Asymmetry(surf, float(t[k0]), side, stuck, float(np.max(diff[k0:])), t_moved))
    return out


def surface_scores(change: FlightChange, z_min: float = 3.0) -> dict[str, tuple[float, float]]:
    """``{candidate: (largest |z|, its relative change)}`` over every model compared.

    Candidates: every control surface (its control power, :data:`SURFACE_POWER`) and
    ``mass`` (:data:`MASS_PARAMETERS`).  Only parameters moving by at least ``z_min`` σ and
    :data:`MIN_RELATIVE` of their value count.  Every model counts, not only those past
    their own threshold: the flight-level test has found the change, this only attributes
    it (a weak last elevator doublet showed Cm_de at 3.7 σ while the CX model raised the
    alarm on the condition-dependent CX_alpha).
    """
    scores: dict[str, tuple[float, float]] = {}

    def add(key: str, z: float, rel: float) -> None:
        if abs(z) > scores.get(key, (0.0, 0.0))[0]:
            scores[key] = (abs(z), rel)

    for m in change.models:
        for name, z, b, a in zip(m.names, m.z, m.before, m.after_values):
            rel = abs(a - b) / max(abs(b), 1e-12)
            if abs(z) < z_min or rel < MIN_RELATIVE:
                continue
            for surf, powers in SURFACE_POWER.items():
                if name in powers:
                    add(surf, float(z), float(rel))
            if name in MASS_PARAMETERS:
                add("mass", float(z), float(rel))
    return scores


def name_surface(change: FlightChange, asymmetries: Sequence[Asymmetry]) -> tuple[str, str]:
    """``(surface, how)`` for a change.

    An asymmetry starting within the change's time range names the failed side (``de_left``
    and ``"stuck at 2.0 deg"``); otherwise the candidate whose parameters moved most
    (:func:`surface_scores`); ``("", "stability derivatives")`` when no control derivative
    and no mass parameter moved.
    """
    for a in asymmetries:
        if change.t_low - 1.0 <= a.t_start <= change.t_high:
            if a.side:
                return a.side, f"stuck at {math.degrees(a.stuck_rad):.1f} deg (sides split at t = {a.t_start:.2f} s)"
            return a.surface, f"sides split at t = {a.t_start:.2f} s"
    scores = surface_scores(change)
    if not scores:
        return "", "stability derivatives"
    surfaces = {k: v for k, v in scores.items() if k != "mass"}
    if "mass" in scores:
        # a lighter aircraft identified with the config's mass and inertia scales every force and
        # moment coefficient alike: the control powers move by about the force derivatives' ratio.
        # A surface failure moves its control power much more than that, and the forces not at all
        rel_mass = scores["mass"][1]
        if not any(rel > 1.5 * rel_mass + 0.05 for _, rel in surfaces.values()):
            return "mass", "mass properties (force-coefficient derivatives and biases moved)"
    # the failed surface loses a large fraction of its power; the others' estimates drift with the
    # flight condition when the aircraft leaves trim (10-20 %, at times more σ on a well-determined
    # derivative): the largest relative change names it
    best = max(surfaces, key=lambda k: surfaces[k][1])
    return best, "control effectiveness"
