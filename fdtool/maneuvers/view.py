"""A uniform flight as maneuver detection reads it (:class:`FlightView`), trims and the settings check."""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import ConfigError, DataQualityWarning, FdtoolError
from ..flight import FlightData
from ..settings import ManeuverSettings
from .features import WindowFeatures, noise_floor, noise_std


def check_settings(flight: FlightData, settings: ManeuverSettings | None) -> ManeuverSettings:
    """The ``[maneuvers]`` settings (defaults when None) once checked, for a uniform ``flight``.

    Raises
    ------
    ConfigError
        A setting out of its range (named).
    FdtoolError
        ``flight`` is not a uniform FlightData.
    """
    if settings is None:
        settings = ManeuverSettings()
    if not isinstance(settings, ManeuverSettings):
        raise ConfigError(f"maneuver settings must be a ManeuverSettings, got {type(settings).__name__}")
    if not isinstance(flight, FlightData):
        raise FdtoolError(f"detect_maneuvers needs a FlightData, got {type(flight).__name__}")
    if not flight.is_uniform:
        raise FdtoolError(f"flight {flight.flight_id!r} is not on one uniform time base; resample it first")
    s = settings
    if not s.window_s > 0:
        raise ConfigError(f"settings: [maneuvers] window_s must be positive, got {s.window_s}")
    if not 0 < s.step_s <= s.window_s:
        raise ConfigError(f"settings: [maneuvers] step_s must be in (0, window_s], got {s.step_s}")
    if not 0 < s.snr_usable <= s.snr_good:
        raise ConfigError(f"settings: [maneuvers] need 0 < snr_usable <= snr_good, got {s.snr_usable}, {s.snr_good}")
    if not 0 < s.corr_threshold <= 1:
        raise ConfigError(f"settings: [maneuvers] corr_threshold must be in (0, 1], got {s.corr_threshold}")
    if not 0 <= s.power_threshold <= 1:
        raise ConfigError(f"settings: [maneuvers] power_threshold must be in [0, 1], got {s.power_threshold}")
    lo, hi = s.band_hz
    if not 0 <= lo < hi:
        raise ConfigError(f"settings: [maneuvers] band_hz must be (low, high) with 0 <= low < high, got {s.band_hz}")
    if not s.cond_good <= s.cond_usable:
        raise ConfigError(f"settings: [maneuvers] need cond_good <= cond_usable, got {s.cond_good}, {s.cond_usable}")
    return s


class FlightView:
    """Arrays of a uniform flight with per-channel noise estimates, each computed once.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight.
    band_hz : (float, float)
        Band of the aircraft's modes, Hz (its upper edge bounds the smoothed
        derivatives of the standard-error prediction).

    Non-finite samples are bridged by linear interpolation (with a
    :class:`DataQualityWarning` naming the channel).
    """

    def __init__(self, flight: FlightData, band_hz: tuple[float, float]) -> None:
        self.flight = flight
        self.t = flight.time
        self.fs = 1.0 / flight.dt if flight.dt > 0 else 0.0
        self.band_hz = band_hz
        self._noise: dict[str, float] = {}
        self._clean: dict[str, np.ndarray] = {}
        self._trim: dict[tuple[str, float], np.ndarray] = {}

    def has(self, name: str) -> bool:
        """Whether channel ``name`` is in the flight."""
        return name in self.flight

    def x(self, name: str) -> np.ndarray:
        """Samples of channel ``name`` (SI), non-finite ones interpolated."""
        if name not in self._clean:
            v = np.asarray(self.flight.values(name), dtype=np.float64)
            if not np.all(np.isfinite(v)):
                bad = ~np.isfinite(v)
                warnings.warn(f"channel {name!r}: {int(bad.sum())} non-finite samples interpolated for maneuver detection",
                              DataQualityWarning, stacklevel=3)
                idx = np.flatnonzero(~bad)
                if idx.size == 0:
                    v = np.zeros_like(v)
                else:
                    v = np.interp(np.arange(v.size), idx, v[idx])
            self._clean[name] = v
        return self._clean[name]

    def trim(self, name: str, trim_s: float) -> np.ndarray:
        """Running trim of channel ``name`` over the whole flight (:func:`running_trim`), cached.

        After a scan the window trims of :class:`WindowFeatures` are used (the
        same running median, already computed), held over each window's centre.
        """
        key = (name, float(trim_s))
        if key not in self._trim:
            self._trim[key] = running_trim(self.x(name), self.fs, trim_s)
        return self._trim[key]

    def adopt_trims(self, feats: WindowFeatures, trim_s: float) -> None:
        """Take the per-window trims of a scan as the channels' running trims (no second median)."""
        n = self.t.size
        step_n = max(1, int(round(feats.step_s * self.fs)))
        win_n = int(round(feats.window_s * self.fs))
        w = np.clip((np.arange(n) - win_n // 2) // step_n, 0, max(feats.n_windows - 1, 0))
        for c, tr in feats.trim.items():
            if tr.size:
                self._trim.setdefault((c, float(trim_s)), tr[w])

    def noise(self, name: str) -> float:
        """Noise standard deviation of channel ``name`` (floored, > 0), its unit."""
        if name not in self._noise:
            x = self.x(name)
            self._noise[name] = noise_floor(x, noise_std(x))
        return self._noise[name]


def true_runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(first, last+1) index pairs of the True runs of a boolean array."""
    if mask.size == 0:
        return []
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def segment_trim(view: "FlightView", c: str, i0: int, i1: int, trim_s: float) -> float:
    """Trim value over a segment: the median of the running trim (:func:`running_trim`) there.

    Not the samples just before the segment: those may be the end of a
    previous maneuver (a multisine flown twice).
    """
    return float(np.median(view.trim(c, trim_s)[i0:i1]))


def running_trim(x: np.ndarray, fs: float, trim_s: float, block_s: float = 0.5) -> np.ndarray:
    """Trim of a signal at every sample: running median over ``trim_s`` of block means.

    A median much longer than a maneuver ignores the maneuver (even a long
    pulse, as long as it fills less than half the span).  The median is
    evaluated every eighth of its span and held in between: the trim moves
    slowly by construction, and an hour-long flight stays cheap.

    Parameters
    ----------
    x : numpy.ndarray
        Uniformly sampled signal.
    fs : float
        Sample rate, Hz.
    trim_s : float
        Median span, s.
    block_s : float
        Block length of the means, s.

    Returns
    -------
    numpy.ndarray, same shape as ``x``
    """
    from numpy.lib.stride_tricks import sliding_window_view

    n = x.size
    bn = max(1, int(round(block_s * fs)))
    nb = n // bn
    if nb < 1:
        return np.full(n, float(np.median(x)) if n else 0.0)
    means = x[: nb * bn].reshape(nb, bn).mean(axis=1)
    k = min(max(3, int(round(trim_s / (bn / fs)))), nb)
    hold = max(1, k // 8)
    at = np.arange(0, nb, hold)
    first = np.clip(at - k // 2, 0, nb - k)
    med = np.median(sliding_window_view(means, k)[first], axis=1)
    blk = np.minimum(np.arange(n) // bn, nb - 1)
    return med[np.minimum(blk // hold, at.size - 1)]


__all__ = ["FlightView", "check_settings", "running_trim", "segment_trim", "true_runs"]
