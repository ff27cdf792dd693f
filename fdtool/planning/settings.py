"""Settings of a plan: amplitude and response limits, band, timing, and how the prediction is made.

An aircraft config may carry a ``[planning]`` table (every key optional)::

    [planning]
    amplitude_deg = { de = 1.0, da = 2.0, dr = 2.0 }   # peak excitation about trim, deg
    response_deg = { beta = 2.0, phi = 15.0 }          # largest perturbation accepted, deg
    response_dps = { p = 20.0, r = 5.0 }                # largest rate perturbation, deg/s
    f_max_hz = 2.0                                      # highest frequency designed for, Hz

Without amplitudes the plan uses the largest perturbation of each control in
the maneuvers already flown (what the aircraft and the pilot already accepted),
else 1 deg (``fdtool design-input``'s default); the surface travel of the config
(``[limits]``, else ``[sim] <control>_limits_deg``) less its reserve caps either.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping

from ..errors import ConfigError

_DEG = math.pi / 180.0
#: states whose perturbation a plan can limit, and their unit suffix in [planning]
RESPONSE_ANGLES = ("alpha", "beta", "theta", "phi")
RESPONSE_RATES = ("p", "q", "r")
_KEYS = {"amplitude_deg", "response_deg", "response_dps", "f_max_hz"}
#: amplitude of a control when neither the config nor the flights say, rad (design-input's default)
DEFAULT_AMPLITUDE = 1.0 * _DEG
#: highest design frequency without a setting, Hz (the frequency-domain estimator's default band)
DEFAULT_F_MAX_HZ = 2.0


@dataclass(frozen=True)
class PlanSettings:
    """How a plan is designed and predicted.

    Attributes
    ----------
    amplitudes : mapping of str to float
        Peak excitation per control about trim, rad (missing: from the flights, else 1 deg).
    response_limits : mapping of str to float
        Largest predicted perturbation per state (``alpha beta theta phi`` rad, ``p q r`` rad/s).
    f_max_hz : float or None
        Highest frequency of the designs, Hz (None: the config's ``[planning] f_max_hz``,
        else :data:`DEFAULT_F_MAX_HZ`, the frequency-domain estimator's band).
    f_min_hz : float or None
        Lowest multisine frequency, Hz (default 2/T, as ``design-input``).
    lead_s : float
        Quiet time before each input, s (the maneuver starts from trim).
    free_response_s : float
        Free response after each input that the fit uses, s (``estimation.free_response_s``).
    record_lengths_s : tuple of float
        Multisine periods tried, s.
    spread : float
        Fraction of each control's multisine power spread evenly over its harmonics
        (0..1): keeps the whole band excited for the model-structure checks and the
        frequency-domain fit, at a small cost in the criterion.
    realizations : int
        Noise draws of the simulated analysis that corrects the predicted σ for
        coloured residuals (0: use the flights' own correction ratios).
    seed : int
        Seed of those draws.
    fidelity : {"linear", "nonlinear"}
        Simulator fidelity of the simulated analysis.
    dt_s : float
        Sample interval of the written input files, s.
    """

    amplitudes: Mapping[str, float] = field(default_factory=dict)
    response_limits: Mapping[str, float] = field(default_factory=dict)
    f_max_hz: float | None = None
    f_min_hz: float | None = None
    lead_s: float = 1.0
    free_response_s: float = 3.0
    record_lengths_s: tuple[float, ...] = (10.0, 15.0, 20.0, 30.0, 40.0, 60.0)
    spread: float = 0.2
    realizations: int = 2
    seed: int = 0
    fidelity: str = "linear"
    dt_s: float = 0.02

    def __post_init__(self) -> None:
        for k, v in self.amplitudes.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"planning amplitude of {k!r} must be a positive number, got {v!r}")
        for k, v in self.response_limits.items():
            if k not in RESPONSE_ANGLES + RESPONSE_RATES:
                raise ConfigError(f"planning response limit {k!r}: limits are for "
                                  f"{', '.join(RESPONSE_ANGLES + RESPONSE_RATES)}")
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ConfigError(f"planning response limit of {k!r} must be a positive number, got {v!r}")
        if not (math.isfinite(self.dt_s) and self.dt_s > 0):
            raise ConfigError(f"planning dt_s must be positive, got {self.dt_s!r}")
        fmax = self.band_top_hz
        if not (math.isfinite(fmax) and fmax > 0):
            raise ConfigError(f"planning f_max_hz must be positive, got {self.f_max_hz!r}")
        if fmax >= 0.5 / self.dt_s:
            raise ConfigError(f"planning f_max_hz {fmax:g} Hz is not below the Nyquist frequency "
                              f"{0.5 / self.dt_s:g} Hz of dt_s {self.dt_s:g} s")
        if self.f_min_hz is not None and not (0 < self.f_min_hz < fmax):
            raise ConfigError(f"planning f_min_hz {self.f_min_hz!r} must lie between 0 and f_max_hz {fmax:g}")
        for name in ("lead_s", "free_response_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"planning {name} must be a number >= 0 (s), got {v!r}")
        if not self.record_lengths_s or any(not (math.isfinite(T) and T > 0) for T in self.record_lengths_s):
            raise ConfigError(f"planning record_lengths_s must be positive durations, got {self.record_lengths_s!r}")
        if not 0.0 <= self.spread <= 1.0:
            raise ConfigError(f"planning spread must lie within 0..1, got {self.spread!r}")
        if isinstance(self.realizations, bool) or not isinstance(self.realizations, int) or self.realizations < 0:
            raise ConfigError(f"planning realizations must be an integer >= 0, got {self.realizations!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"planning seed must be an integer >= 0, got {self.seed!r}")
        if self.fidelity not in ("linear", "nonlinear"):
            raise ConfigError(f"planning fidelity must be 'linear' or 'nonlinear', got {self.fidelity!r}")

    @property
    def band_top_hz(self) -> float:
        """The highest design frequency in force, Hz."""
        return DEFAULT_F_MAX_HZ if self.f_max_hz is None else float(self.f_max_hz)

    def with_(self, **changes: Any) -> "PlanSettings":
        """A copy with some fields changed (None values are ignored)."""
        return replace(self, **{k: v for k, v in changes.items() if v is not None})


def _table(d: Any, key: str, where: str, scale: float) -> dict[str, float]:
    if not isinstance(d, Mapping):
        raise ConfigError(f"{where}: [planning] {key} must be a table such as {{ da = 2.0 }}")
    out = {}
    for k, v in d.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise ConfigError(f"{where}: [planning] {key}.{k} must be a positive number, got {v!r}")
        out[str(k)] = float(v) * scale
    return out


def settings_from_config(ac: Any, base: PlanSettings | None = None) -> PlanSettings:
    """``base`` (defaults) with the aircraft config's ``[planning]`` table applied.

    Raises
    ------
    ConfigError
        Unknown keys or bad values, naming the config and the key.
    """
    base = base or PlanSettings()
    table = (ac.extra or {}).get("planning")
    if table is None:
        return base
    where = ac.path or ac.name
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where}: [planning] must be a table")
    unknown = sorted(set(table) - _KEYS)
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) in [planning]: {', '.join(unknown)} (allowed: {', '.join(sorted(_KEYS))})")
    amps = dict(base.amplitudes)
    resp = dict(base.response_limits)
    if "amplitude_deg" in table:
        amps = {**_table(table["amplitude_deg"], "amplitude_deg", where, _DEG), **amps}
    for key, allowed, what in (("response_deg", RESPONSE_ANGLES, "angles"), ("response_dps", RESPONSE_RATES, "rates")):
        if key in table:
            got = _table(table[key], key, where, _DEG)
            bad = [k for k in got if k not in allowed]
            if bad:
                raise ConfigError(f"{where}: [planning] {key}.{bad[0]}: {what} are {', '.join(allowed)}")
            resp = {**got, **resp}  # the settings given win over the config
    fmax = base.f_max_hz
    if "f_max_hz" in table and fmax is None:
        v = table["f_max_hz"]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ConfigError(f"{where}: [planning] f_max_hz must be a number, got {v!r}")
        fmax = float(v)
    return replace(base, amplitudes=amps, response_limits=resp, f_max_hz=fmax)
