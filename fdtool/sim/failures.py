"""Control-surface failures: stuck surfaces, loss of effectiveness, split left/right surfaces.

Following seed 000 (Napolitano et al. 2001, §4-5, studies C1-C3) and seed 003:

* **stuck**: from ``t_s`` on the surface stays at ``position_rad`` (or where it
  was at ``t_s`` when no position is given), whatever is commanded;
* **loss of effectiveness**: from ``t_s`` on every control derivative of the
  surface (CL, CD, Cm, Cl, Cn of it) is multiplied by ``effectiveness``
  (0.33 for seed 000's 67 % loss); both can be combined, as in seed 000's "left
  stabilator stuck and partly missing";
* **split surfaces**: a failure of ``de_left`` or ``de_right`` makes the two
  stabilator sides independent; the log then carries ``de_left`` and
  ``de_right`` (``de`` is their mean).  The asymmetric deflection produces a
  rolling moment through ``Cl_de_left`` / ``Cl_de_right``.  When the config has
  a ``[sim.tail_model]`` (seed 000 Table 3), the tail-dependent stability
  derivatives follow the remaining lift effectiveness:
  ``C_x = K0 + K1 (CL_de,R + CL_de,L)``, applied as a change about trim.

A **payload drop** (seed 001: a payload released in flight) is a :class:`PayloadDrop`:
from ``t_s`` on the mass and the moments of inertia fall by the given fractions and the
CG moves forward by ``dx_cg_chord`` chords, which moves every pitching-moment derivative
by ``dx_cg_chord · CZ_x`` (the normal force's moment about the new CG).  An analysis
that keeps the config's mass and inertia identifies scaled coefficients
(:func:`apparent_derivatives`).

Spec strings (``fdtool simulate --failure``)::

    de_left:stuck@30,pos=2,eff=0.33      # stuck at 2 deg from t = 30 s, 67 % effectiveness loss
    de_left:stuck@30                     # stuck where it is at t = 30 s
    da:loss@20,eff=0.5                   # half the aileron effectiveness from 20 s
    payload:drop@25,mass=0.15,inertia=0.1,dx=0.03   # 15 % of the mass, 10 % of the inertia, CG 3 % chord fwd

several separated by ``;``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError

#: surfaces a failure can name
SURFACES = ("de", "de_left", "de_right", "da", "dr", "dstab")
_COEFS = ("CL", "CD", "Cm", "CY", "Cl", "Cn")
#: stability derivatives that a stabilator tail model may change (zero at trim except α)
_TAIL_TERMS = ("CL_alpha", "Cm_alpha", "CL_alphadot", "Cm_alphadot", "CL_q", "Cm_q")


@dataclass(frozen=True)
class SurfaceFailure:
    """One control-surface failure.

    Attributes
    ----------
    surface : str
        ``de`` (both stabilator sides), ``de_left``, ``de_right``, ``da`` or ``dr``.
    t_s : float
        Time of the failure, s.
    kind : str
        ``"stuck"`` (the surface stops moving) or ``"loss"`` (it moves, with less effect).
    position_rad : float or None
        Stuck position, rad (absolute deflection); None: where it is at ``t_s``.
    effectiveness : float
        Remaining fraction of the surface's control derivatives, 0..1 (1: no loss).
    """

    surface: str
    t_s: float
    kind: str = "stuck"
    position_rad: float | None = None
    effectiveness: float = 1.0

    def __post_init__(self) -> None:
        if self.surface not in SURFACES:
            raise ConfigError(f"failure: unknown surface {self.surface!r} (use one of {', '.join(SURFACES)})")
        if self.kind not in ("stuck", "loss"):
            raise ConfigError(f"failure on {self.surface}: kind must be 'stuck' or 'loss', got {self.kind!r}")
        if not (math.isfinite(self.t_s) and self.t_s >= 0):
            raise ConfigError(f"failure on {self.surface}: time must be >= 0 s, got {self.t_s}")
        if not 0.0 <= self.effectiveness <= 1.0:
            raise ConfigError(f"failure on {self.surface}: eff must be within 0..1, got {self.effectiveness}")

    @property
    def sides(self) -> tuple[str, ...]:
        """The model's control channels the failure acts on (``de`` → both sides)."""
        return ("de_left", "de_right") if self.surface == "de" else (self.surface,)

    @property
    def splits(self) -> bool:
        """True when the failure makes the left and right stabilators differ."""
        return self.surface in ("de_left", "de_right")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (angles in rad and deg)."""
        return {
            "surface": self.surface, "t_s": self.t_s, "kind": self.kind,
            "position_rad": self.position_rad,
            "position_deg": None if self.position_rad is None else math.degrees(self.position_rad),
            "effectiveness": self.effectiveness, "effectiveness_loss": 1.0 - self.effectiveness,
        }



@dataclass(frozen=True)
class PayloadDrop:
    """A payload released in flight (seed 001): mass, inertia and CG change at ``t_s``.

    Attributes
    ----------
    t_s : float
        Time of the release, s.
    mass_fraction : float
        Fraction of the aircraft's mass released, 0..0.9.
    inertia_fraction : float
        Fraction by which every moment and product of inertia falls, 0..0.9.
    dx_cg_chord : float
        CG shift after the release, forward positive, in mean aerodynamic chords (|.| <= 0.5).
    """

    t_s: float
    mass_fraction: float
    inertia_fraction: float = 0.0
    dx_cg_chord: float = 0.0

    surface = "payload"
    kind = "drop"
    position_rad = None
    effectiveness = 1.0
    sides: tuple[str, ...] = ()
    splits = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t_s) and self.t_s >= 0):
            raise ConfigError(f"payload drop: time must be >= 0 s, got {self.t_s}")
        if not 0.0 <= self.mass_fraction <= 0.9:
            raise ConfigError(f"payload drop: mass fraction must be within 0..0.9, got {self.mass_fraction}")
        if not 0.0 <= self.inertia_fraction <= 0.9:
            raise ConfigError(f"payload drop: inertia fraction must be within 0..0.9, got {self.inertia_fraction}")
        if not (math.isfinite(self.dx_cg_chord) and abs(self.dx_cg_chord) <= 0.5):
            raise ConfigError(f"payload drop: CG shift must be within -0.5..0.5 chords, got {self.dx_cg_chord}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description."""
        return {"surface": "payload", "t_s": self.t_s, "kind": "drop", "mass_fraction": self.mass_fraction,
                "inertia_fraction": self.inertia_fraction, "dx_cg_chord": self.dx_cg_chord}


def payload_drops(failures: Sequence[Any]) -> list[PayloadDrop]:
    """The payload drops among ``failures``, in time order."""
    return sorted((f for f in failures if isinstance(f, PayloadDrop)), key=lambda f: f.t_s)


def apparent_derivatives(derivs: Mapping[str, float], mass_ratio: float, inertia_ratio: float) -> dict[str, float]:
    """Derivatives as identified with the config's mass and inertia after a payload drop.

    The identified force coefficients are ``m_config / m_true`` times the true ones and the
    moment coefficients ``I_config / I_true`` times (products of inertia scale alike, so
    the ratio is one number); ``mass_ratio`` and ``inertia_ratio`` are those ratios.
    """
    out = {}
    for k, v in derivs.items():
        coef = k.split("_", 1)[0]
        if coef in ("CL", "CD", "CY", "CX", "CZ"):
            out[k] = float(v) * mass_ratio
        elif coef in ("Cl", "Cm", "Cn"):
            out[k] = float(v) * inertia_ratio
        else:
            out[k] = float(v)
    return out

_ITEM = re.compile(r"^\s*(\w+)\s*:\s*(\w+)\s*@\s*([^,]+?)\s*(?:,(.*))?$")


def parse_failure_spec(spec: str) -> list[SurfaceFailure]:
    """Failures from a spec string (see the module docstring); angles in deg.

    Raises
    ------
    ConfigError
        Naming the bad item.
    """
    out = []
    for item in (s for s in spec.split(";") if s.strip()):
        m = _ITEM.match(item)
        if not m:
            raise ConfigError(f"failure spec {item.strip()!r}: expected 'surface:stuck@T[,pos=DEG][,eff=F]'")
        surface, kind, t, rest = m.group(1), m.group(2).lower(), m.group(3), m.group(4) or ""
        try:
            t_s = float(t)
        except ValueError:
            raise ConfigError(f"failure spec {item.strip()!r}: time {t!r} is not a number") from None
        drop = surface == "payload"
        allowed = ("mass", "inertia", "dx") if drop else ("pos", "eff")
        params: dict[str, float] = {}
        for kv in (x for x in rest.split(",") if x.strip()):
            k, _, v = kv.partition("=")
            k = k.strip()
            if k not in allowed or not _:
                hint = "mass=F, inertia=F, dx=CHORDS" if drop else "pos=DEG, eff=0..1"
                raise ConfigError(f"failure spec {item.strip()!r}: unknown parameter {kv.strip()!r} ({hint})")
            try:
                params[k] = float(v)
            except ValueError:
                raise ConfigError(f"failure spec {item.strip()!r}: {k}={v.strip()!r} is not a number") from None
        if drop:
            if kind != "drop":
                raise ConfigError(f"failure spec {item.strip()!r}: a payload can only 'drop'")
            out.append(PayloadDrop(t_s, params.get("mass", 0.0), params.get("inertia", 0.0), params.get("dx", 0.0)))
            continue
        if kind == "loss" and "pos" in params:
            raise ConfigError(f"failure spec {item.strip()!r}: a 'loss' failure has no stuck position")
        pos = math.radians(params["pos"]) if "pos" in params else None
        out.append(SurfaceFailure(surface, t_s, kind, pos, params.get("eff", 1.0)))
    if not out:
        raise ConfigError(f"failure spec {spec!r} has no items")
    return out


def apply_to_controls(
    controls: Mapping[str, np.ndarray], t: np.ndarray, failures: Sequence[SurfaceFailure]
) -> dict[str, np.ndarray]:
    """Actual surface deflections: stuck surfaces hold their position from the failure on.

    Parameters
    ----------
    controls : mapping
        Commanded absolute deflections on ``t`` (``de_left de_right da dr`` rad, ``throttle``).
    t : numpy.ndarray
        Time base, s.
    failures : sequence of SurfaceFailure

    Returns
    -------
    dict of str to numpy.ndarray
        The deflections the surfaces really take.
    """
    out = {k: np.array(v, dtype=float, copy=True) for k, v in controls.items()}
    for f in failures:
        if f.kind != "stuck":  # losses and payload drops leave the deflections as they are
            continue
        after = t >= f.t_s
        if not np.any(after):
            continue
        k0 = int(np.argmax(after))
        for side in f.sides:
            pos = out[side][k0] if f.position_rad is None else f.position_rad
            out[side][after] = pos
    return out


def failed_derivatives(
    aero: Mapping[str, float], failures: Sequence[SurfaceFailure], tail_model: Mapping[str, Any] | None = None,
    trim_state: Mapping[str, float] | None = None,
) -> dict[str, float]:
    """Nondimensional derivatives after ``failures``.

    Parameters
    ----------
    aero : mapping
        Nominal derivatives (:func:`~fdtool.sim.models.aero_derivatives`).
    failures : sequence of SurfaceFailure
        The failures in force.
    tail_model : mapping, optional
        ``[sim.tail_model]``: ``{name: [K0, K1]}`` for tail-dependent derivatives.
    trim_state : mapping, optional
        ``{"alpha": α₀}`` (rad): stability-derivative changes are applied about
        this trim (the intercept ``C_0`` is moved so that the coefficient at trim
        is unchanged: a linear-in-the-states model about trim).

    Returns
    -------
    dict of str to float
        The derivatives in force (``C*_de`` updated to the sum of the sides).
    """
    a = dict(aero)
    for f in failures:
        if isinstance(f, PayloadDrop) or f.effectiveness == 1.0:
            continue
        for side in f.sides:
            for c in _COEFS:
                key = f"{c}_{side}"
                if key in a:
                    a[key] *= f.effectiveness
    for c in ("CL", "CD", "Cm"):
        a[f"{c}_de"] = a[f"{c}_de_left"] + a[f"{c}_de_right"]
    if tail_model and any(f.surface.startswith("de") and f.effectiveness != 1.0 for f in failures):
        d_eff = a["CL_de"] - aero["CL_de"]  # change of the stabilators' total lift effectiveness
        alpha0 = float((trim_state or {}).get("alpha", 0.0))
        for name, ks in tail_model.items():
            if name not in _TAIL_TERMS:
                raise ConfigError(f"sim.tail_model.{name}: only {', '.join(_TAIL_TERMS)} can be modelled")
            try:
                k1 = float(ks[1])
            except (TypeError, ValueError, IndexError):
                raise ConfigError(f"sim.tail_model.{name} must be [K0, K1]") from None
            delta = k1 * d_eff
            a[name] += delta
            if name.endswith("_alpha"):
                a[name.split("_")[0] + "_0"] -= delta * alpha0  # unchanged coefficient at trim
    dx = sum(f.dx_cg_chord for f in payload_drops(failures))
    if dx:
        # moment of the normal force about the CG moved forward by dx chords:
        # ΔCm = dx · CZ with CZ = −(CL cos α₀ + CD sin α₀) for each term of the coefficients
        alpha0 = float((trim_state or {}).get("alpha", 0.0))
        ca, sa = math.cos(alpha0), math.sin(alpha0)
        for term in ("0", "alpha", "q", "alphadot", "u", "de_left", "de_right"):
            cz = -(a.get(f"CL_{term}", 0.0) * ca + a.get(f"CD_{term}", 0.0) * sa)
            a[f"Cm_{term}"] = a.get(f"Cm_{term}", 0.0) + dx * cz
        a["Cm_de"] = a["Cm_de_left"] + a["Cm_de_right"]
    return a


def split_required(failures: Sequence[Any]) -> bool:
    """True when any failure acts on one stabilator side only."""
    return any(f.splits for f in failures)
