"""Control and state limits, and whether an accommodation stays within them.

Limits are absolute values (a surface's travel, the throttle's 0..1, the largest bank
angle accepted at the new trim), given in an aircraft config or a model file::

    [limits]
    da_deg = [-20.0, 20.0]        # angles in degrees (rad inside)
    dstab_deg = [-10.0, 10.0]
    throttle = [0.0, 1.0]         # no suffix: the name's own SI unit (fraction, N)
    thrust_diff_N = [-2.0e5, 2.0e5]
    phi_deg = [-30.0, 30.0]       # states of the new trim, too
    p_dps = [-5.0, 5.0]           # rates in deg/s
    v_mps = [-15.0, 15.0]         # speeds in m/s
    reserve_fraction = 0.1        # keep 10 % of every range free (for the pilot / fast loop)

Without a ``[limits]`` table the simulator's ``[sim] <control>_limits_deg`` and
``throttle_limits`` are used, when the config has them.  A name without a limit is
not checked (and the report says so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..errors import ConfigError

#: key suffix -> factor to SI
_SUFFIX = {"_deg": math.pi / 180.0, "_rad": 1.0, "_dps": math.pi / 180.0, "_radps": 1.0, "_mps": 1.0, "_N": 1.0}


@dataclass(frozen=True)
class Limits:
    """Absolute limits by name, SI.

    Attributes
    ----------
    ranges : mapping
        ``name -> (low, high)``, SI (rad, rad/s, m/s, N, fraction).
    reserve_fraction : float
        Part of each range that must stay free (0..0.5).
    source : str
        Where they come from (for the report).
    """

    ranges: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    reserve_fraction: float = 0.0
    source: str = ""

    def get(self, name: str) -> tuple[float, float] | None:
        """The (low, high) of ``name``, or None."""
        return self.ranges.get(name)


def parse_limits(table: Mapping[str, Any], where: str) -> Limits:
    """A ``[limits]`` table (see the module docstring).

    Raises
    ------
    ConfigError
        Naming the bad key (unknown suffix, not a pair, low ≥ high, reserve outside 0..0.5).
    """
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where}: [limits] must be a table")
    ranges: dict[str, tuple[float, float]] = {}
    reserve = 0.0
    for key, val in table.items():
        if key == "reserve_fraction":
            try:
                reserve = float(val)
            except (TypeError, ValueError):
                raise ConfigError(f"{where}: limits.reserve_fraction must be a number, got {val!r}") from None
            if not 0.0 <= reserve < 0.5:
                raise ConfigError(f"{where}: limits.reserve_fraction must lie in [0, 0.5), got {val!r}")
            continue
        name, factor = key, 1.0
        for suf, f in _SUFFIX.items():
            if key.endswith(suf):
                name, factor = key[: -len(suf)], f
                break
        try:
            lo, hi = (float(x) * factor for x in val)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: limits.{key} must be a pair [low, high] of numbers, got {val!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"{where}: limits.{key} needs low < high, got {val!r}")
        if name in ranges:
            raise ConfigError(f"{where}: limits for {name!r} are given twice")
        ranges[name] = (lo, hi)
    return Limits(ranges, reserve, f"{where} [limits]")


def limits_from_config(ac: Any) -> Limits:
    """The limits of an aircraft config: ``[limits]``, else the simulator's ``[sim]`` control limits."""
    where = ac.path or ac.name
    table = ac.extra.get("limits")
    if table is not None:
        return parse_limits(table, where)
    sim = ac.extra.get("sim", {}) or {}
    ranges: dict[str, tuple[float, float]] = {}
    for ch in ("de", "da", "dr", "dstab"):
        lim = sim.get(f"{ch}_limits_deg")
        if lim is not None:
            lo, hi = (math.radians(float(x)) for x in lim)
            ranges[ch] = (lo, hi)
            if ch == "de":
                ranges["de_left"] = ranges["de_right"] = (lo, hi)
    if "throttle_limits" in sim or ranges:
        lo, hi = (float(x) for x in sim.get("throttle_limits", (0.0, 1.0)))
        ranges["throttle"] = (lo, hi)
    return Limits(ranges, 0.0, f"{where} [sim] control limits" if ranges else "")


@dataclass(frozen=True)
class LimitCheck:
    """One value against its limits.

    Attributes
    ----------
    name : str
        Input or state.
    value : float
        Absolute value (trim + change), SI.
    stderr : float
        Its standard error, SI.
    low, high : float
        The limits (NaN when none is given).
    margin : float
        Distance to the nearer limit, SI (negative: beyond it; NaN without limits).
    margin_fraction : float
        ``margin`` over the range ``high − low``.
    margin_sigma : float
        ``margin`` in standard errors (inf when σ = 0).
    required : float
        The reserve the margin must keep (``reserve_fraction × range``), SI.
    feasible : bool or None
        ``margin ≥ required`` (None without limits).
    feasible_confident : bool or None
        ``margin − z σ ≥ required`` with z the two-sided normal quantile of the
        confidence level: the interval, not only the estimate, stays inside.
    """

    name: str
    value: float
    stderr: float
    low: float
    high: float
    margin: float
    margin_fraction: float
    margin_sigma: float
    required: float
    feasible: bool | None
    feasible_confident: bool | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (SI)."""
        return {k: getattr(self, k) for k in ("name", "value", "stderr", "low", "high", "margin", "margin_fraction",
                                              "margin_sigma", "required", "feasible", "feasible_confident")}


def check_limit(name: str, value: float, stderr: float, limits: Limits, z: float) -> LimitCheck:
    """Check one absolute ``value`` (± ``stderr``) against ``limits`` (``z``: interval half-width in σ)."""
    lim = limits.get(name)
    if lim is None:
        nan = float("nan")
        return LimitCheck(name, float(value), float(stderr), nan, nan, nan, nan, nan, nan, None, None)
    lo, hi = lim
    margin = min(value - lo, hi - value)
    rng = hi - lo
    required = limits.reserve_fraction * rng
    msig = margin / stderr if stderr > 0 else (math.inf if margin >= 0 else -math.inf)
    return LimitCheck(name, float(value), float(stderr), lo, hi, float(margin), float(margin / rng), float(msig),
                      float(required), bool(margin >= required), bool(margin - z * stderr >= required))


def normal_quantile(confidence: float) -> float:
    """Two-sided standard-normal quantile of ``confidence`` (1.96 at 0.95)."""
    from scipy import special

    return float(special.ndtri(0.5 * (1.0 + confidence)))


def all_feasible(checks: "list[LimitCheck]", confident: bool = False) -> bool | None:
    """True when every checked value with a limit is inside (None when none has a limit)."""
    flags = [c.feasible_confident if confident else c.feasible for c in checks]
    flags = [f for f in flags if f is not None]
    return None if not flags else bool(np.all(flags))
