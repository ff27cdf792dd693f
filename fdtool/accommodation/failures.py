"""Stuck effectors: what the accommodation counteracts.

Spec strings (``fdtool accommodate --failure``), several separated by ``;``::

    da:stuck=0.1rad          # ailerons jammed at +0.1 rad (absolute deflection)
    dr:stuck=-5.7deg         # rudder jammed at -5.7 deg
    throttle:stuck=0.6       # throttle (a fraction: no unit)
    thrust_diff:stuck=-1e4N  # differential thrust, N

The position is absolute; the model's trim value of the input is subtracted to give
the perturbation ``u₁`` of seed 003's eq. (15).  Angles need their unit (``rad`` or
``deg``): a bare number for a surface is refused rather than guessed.  A model
file's own input names (not in fdtool's vocabulary) take the number as written.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Sequence

from ..errors import ConfigError
from .model import unit_of

_ITEM = re.compile(r"^\s*(\w+)\s*:\s*(\w+)\s*=\s*([-+0-9.eE]+)\s*([A-Za-z%]*)\s*$")
_TO_SI = {"rad": 1.0, "deg": math.pi / 180.0, "N": 1.0, "kN": 1e3, "": 1.0, "%": 0.01}


@dataclass(frozen=True)
class StuckEffector:
    """An effector that no longer moves.

    Attributes
    ----------
    name : str
        Input name (``da``, ``dr``, ``dstab``, ``de_left``, ``throttle``...).
    position : float
        Absolute position, SI (rad; throttle fraction; N).
    """

    name: str
    position: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (SI, and degrees for angles)."""
        d: dict[str, Any] = {"name": self.name, "position": self.position, "unit": unit_of(self.name) or "1"}
        if unit_of(self.name) == "rad":
            d["position_deg"] = math.degrees(self.position)
        return d


def parse_failures(spec: str | Sequence[str | StuckEffector]) -> tuple[StuckEffector, ...]:
    """Stuck effectors from a spec string (see the module docstring), a list of them, or objects.

    Raises
    ------
    ConfigError
        Naming the bad item.
    """
    items: list[str | StuckEffector] = (
        [s for s in spec.split(";") if s.strip()] if isinstance(spec, str) else list(spec))
    out: list[StuckEffector] = []
    for item in items:
        if isinstance(item, StuckEffector):
            out.append(item)
            continue
        for part in (s for s in str(item).split(";") if s.strip()):
            out.append(_parse_one(part))
    if not out:
        raise ConfigError("--failure: no stuck effector given (e.g. 'da:stuck=0.1rad')")
    names = [f.name for f in out]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup:
        raise ConfigError(f"--failure: {dup} is given twice")
    return tuple(out)


def _parse_one(text: str) -> StuckEffector:
    m = _ITEM.match(text)
    if not m:
        raise ConfigError(f"--failure {text.strip()!r}: expected NAME:stuck=VALUE[rad|deg|N], e.g. 'da:stuck=0.1rad'")
    name, kind, num, unit = m.group(1), m.group(2).lower(), m.group(3), m.group(4)
    if kind != "stuck":
        raise ConfigError(f"--failure {text.strip()!r}: only 'stuck' failures are accommodated (got {kind!r})")
    try:
        value = float(num)
    except ValueError:
        raise ConfigError(f"--failure {text.strip()!r}: {num!r} is not a number") from None
    si = unit_of(name)
    if si == "rad" and unit not in ("rad", "deg"):
        raise ConfigError(f"--failure {text.strip()!r}: give the angle's unit, rad or deg (e.g. '{name}:stuck={num}deg')")
    if si == "1" and unit not in ("", "%"):
        raise ConfigError(f"--failure {text.strip()!r}: {name} takes a plain number or a percentage, not {unit!r}")
    if si == "N" and unit not in ("N", "kN", ""):
        raise ConfigError(f"--failure {text.strip()!r}: {name} is a force: N or kN, not {unit!r}")
    if unit not in _TO_SI:
        raise ConfigError(f"--failure {text.strip()!r}: unknown unit {unit!r}")
    v = value * _TO_SI[unit]
    if not math.isfinite(v):
        raise ConfigError(f"--failure {text.strip()!r}: the position must be finite")
    return StuckEffector(name, v)


def parse_names(text: str | Sequence[str] | None, what: str) -> tuple[str, ...] | None:
    """A comma-separated list of names (``--slow dstab,throttle``); None stays None."""
    if text is None:
        return None
    names = [s.strip() for s in text.split(",")] if isinstance(text, str) else [str(s).strip() for s in text]
    names = [n for n in names if n]
    if not names:
        raise ConfigError(f"{what}: no name given")
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup:
        raise ConfigError(f"{what}: {dup} is listed twice")
    return tuple(names)
