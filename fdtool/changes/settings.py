"""``ChangeSettings``: the settings of change detection, blending and failure probability."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

from ..errors import ConfigError


@dataclass(frozen=True)
class ChangeSettings:
    """Settings of :func:`fdtool.changes.analyse_changes` and the blending.

    Attributes
    ----------
    false_alarm : float
        Probability of reporting a change in a flight without one, per flight (0..1; default
        0.01).  The per-test level is this divided by the number of tests the flight makes
        (Bonferroni over every model and every pair "change before maneuver j, seen at
        maneuver k"), so the stated rate is an upper bound when the estimates' σ are honest.
        Measured on 50 healthy simulated F-4 flights in ``benchmarks/changes.py``.
    model_error_rel : float
        Relative σ added in quadrature to every per-maneuver estimate before the tests
        (default 0.03 = 3 % of |value|): the model-structure error (nonlinearity, unmodelled
        terms, amplitude dependence) that makes maneuvers of a healthy flight disagree by
        more than their noise σ.  0 trusts the σ alone.
    model_error_abs : float
        Smallest such σ, in the parameters' own unit (default 0.002), for values near zero.
    max_rel_stderr : float
        Parameters whose pooled σ exceeds this fraction of |value| (plus ``model_error_abs``)
        before or after a split are not tested (default 0.3): poorly determined, what one
        maneuver makes of them follows its spectrum more than the aircraft (``CZ_q`` absorbs
        ``CZ_alphadot`` differently in a doublet and a 3-2-1-1; a healthy sample flight
        showed it at 3.9 σ).
    min_maneuvers : int
        Maneuvers of a model before its first test can be made (default 1: one maneuver
        before the change and one after it).
    asymmetry_deg : float
        Split surfaces (``de_left``/``de_right``, ``da_left``/``da_right``) that differ by more
        than this, deg, for ``asymmetry_s`` are an asymmetry (default 0.2 deg; the sides of a
        healthy symmetric surface move together, and a pitch doublet moves them by 0.5 deg
        or more).
    asymmetry_s : float
        Duration of the asymmetry, s (default 0.3 s).
    confidence : float
        Confidence of the change-time interval (default 0.95).
    prior_rel_sigma : float
        σ of the a-priori values of the config's ``[aero]`` as a fraction of |value| (default
        0.3) when they are the blending prior.
    prior_abs_sigma : float
        Smallest prior σ, the parameters' unit (default 0.01).
    k_r : float
        Seed 002 eq. 2.18 scaling factor, here the largest *extra* variance factor of a
        maneuver far from the natural frequency (default 3: R up to 4 × the estimate's own
        covariance).
    sigma_f_rel : float
        Seed 002's σ_f as a fraction of the natural frequency μ_f (default 0.5).
    q_rel : float
        Process noise: relative σ a blended value gains per hour without measurements
        (default 0.2).
    q_floor : float
        Smallest scale of the process noise, the parameters' unit (default 0.01).
    servo_mean_h, servo_sigma_h, servo_service_h : float
        Theoretical servo model (seed 002 eq. 2.20): mean and σ of the time to failure, and
        hours in service before the flight (defaults 50 h, 1 h, 0 h: seed 002's example).
    tolerance_rel : float
        Empirical model (eq. 2.33): allowed deviation of a control power from nominal, as a
        fraction of |nominal| (default 0.25).
    k_s : float
        Measurement correction gain (eq. 2.22) with the variance normalised by the
        tolerance² (default 1: the measurement is ignored once its σ reaches the tolerance).
    """

    false_alarm: float = 0.01
    model_error_rel: float = 0.03
    model_error_abs: float = 0.002
    max_rel_stderr: float = 0.3
    min_maneuvers: int = 1
    asymmetry_deg: float = 0.2
    asymmetry_s: float = 0.3
    confidence: float = 0.95
    prior_rel_sigma: float = 0.3
    prior_abs_sigma: float = 0.01
    k_r: float = 3.0
    sigma_f_rel: float = 0.5
    q_rel: float = 0.2
    q_floor: float = 0.01
    servo_mean_h: float = 50.0
    servo_sigma_h: float = 1.0
    servo_service_h: float = 0.0
    tolerance_rel: float = 0.25
    k_s: float = 1.0

    def __post_init__(self) -> None:
        def bad(name: str, why: str) -> ConfigError:
            return ConfigError(f"changes.{name}: {why}, got {getattr(self, name)!r}")

        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise bad(f.name, "must be a finite number")
        if not 0 < self.false_alarm < 1:
            raise bad("false_alarm", "must be within (0, 1)")
        if not 0 < self.confidence < 1:
            raise bad("confidence", "must be within (0, 1)")
        if self.min_maneuvers < 1 or int(self.min_maneuvers) != self.min_maneuvers:
            raise bad("min_maneuvers", "must be an integer >= 1")
        for name in ("model_error_rel", "model_error_abs", "asymmetry_deg", "asymmetry_s", "k_r", "q_rel",
                     "q_floor", "servo_service_h", "k_s"):
            if getattr(self, name) < 0:
                raise bad(name, "must be >= 0")
        for name in ("prior_rel_sigma", "sigma_f_rel", "servo_sigma_h", "tolerance_rel", "max_rel_stderr"):
            if not getattr(self, name) > 0:
                raise bad(name, "must be > 0")

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None, where: str = "changes") -> "ChangeSettings":
        """From a ``[changes]`` table; unknown keys are an error naming them."""
        d = dict(d or {})
        known = {f.name for f in fields(cls)}
        unknown = set(d) - known
        if unknown:
            raise ConfigError(f"{where}: unknown setting(s) {', '.join(sorted(unknown))}")
        return cls(**d)
