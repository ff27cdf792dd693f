"""The one data model: :class:`Channel`, :class:`FlightData`, :class:`ProcessingStep`.

Every reader ends in a :class:`FlightData`; after I/O no stage sees raw log rows.
Channels keep the time base they were logged on (float64 seconds from the
flight's start) until :meth:`FlightData.resample` puts chosen channels on one
uniform time base.  Objects are treated as immutable: methods return new ones.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass, field
from typing import Any, Iterable, Iterator, Mapping, Sequence

import numpy as np

from .errors import DataQualityWarning, FdtoolError, MappingError
from .version import __version__


def _freeze(a: Any) -> np.ndarray:
    arr = np.ascontiguousarray(np.asarray(a, dtype=np.float64))
    if arr.flags.writeable and arr.base is None:
        arr.setflags(write=False)
    elif arr.flags.writeable:
        arr = arr.copy()
        arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Channel:
    """One logged signal.

    Attributes
    ----------
    name : str
        Channel name (a source name such as ``"/imu/angular_velocity.y"`` as read,
        or a canonical name such as ``"q"`` after mapping).
    time : numpy.ndarray
        Sample times, float64 s from the flight start, non-decreasing.
    values : numpy.ndarray
        Samples, float64, same length as ``time``.
    unit : str
        Unit of ``values`` (SI after mapping).
    source : str
        Name in the source log (equal to ``name`` before mapping).
    source_unit : str
        Unit in the source log.
    meta : Mapping
        Format extras (frame, topic, message type...).
    """

    name: str
    time: np.ndarray
    values: np.ndarray
    unit: str = ""
    source: str = ""
    source_unit: str = ""
    meta: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = _freeze(self.time)
        v = _freeze(self.values)
        if t.ndim != 1 or v.ndim != 1 or t.shape != v.shape:
            raise FdtoolError(
                f"channel {self.name!r}: time and values must be 1-D of equal length "
                f"(got {t.shape} and {v.shape})"
            )
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "values", v)
        if not self.source:
            object.__setattr__(self, "source", self.name)
        if not self.source_unit:
            object.__setattr__(self, "source_unit", self.unit)

    def __len__(self) -> int:
        return int(self.time.size)

    @property
    def samples(self) -> int:
        """Number of samples."""
        return int(self.time.size)

    @property
    def rate_hz(self) -> float:
        """Nominal sample rate, Hz, from the median sample interval (0 for < 2 samples)."""
        if self.time.size < 2:
            return 0.0
        dt = np.diff(self.time)
        dt = dt[dt > 0]
        if dt.size == 0:
            return 0.0
        return float(1.0 / np.median(dt))

    def gaps(self, factor: float = 3.0) -> list[tuple[float, float]]:
        """Intervals longer than ``factor`` nominal sample intervals.

        Returns
        -------
        list of (float, float)
            ``(t_start, t_end)`` of each gap, s.
        """
        if self.time.size < 3:
            return []
        dt = np.diff(self.time)
        pos = dt[dt > 0]
        if pos.size == 0:
            return []
        nominal = float(np.median(pos))
        idx = np.flatnonzero(dt > factor * nominal)
        return [(float(self.time[i]), float(self.time[i + 1])) for i in idx]

    def replace(self, **changes: Any) -> "Channel":
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class ProcessingStep:
    """One entry of a flight's provenance history.

    Attributes
    ----------
    name : str
        What was done (``"read"``, ``"apply_mapping"``, ``"resample"``...).
    params : Mapping
        The settings it used (JSON-serialisable).
    fdtool_version : str
        fdtool version that did it.
    """

    name: str
    params: Mapping[str, Any] = field(default_factory=dict)
    fdtool_version: str = __version__

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable form."""
        return {"name": self.name, "params": dict(self.params), "fdtool_version": self.fdtool_version}


class FlightData:
    """A flight: named :class:`Channel` objects, metadata and provenance.

    Parameters
    ----------
    channels : iterable of Channel or mapping of name to Channel
        The channels; names must be unique.
    meta : mapping, optional
        Flight metadata: ``format``, ``path``, ``start_time_ns`` (epoch of t = 0 when
        known), ``flight_id``, and format extras under ``meta["<format>"]``.
    history : sequence of ProcessingStep, optional
        Provenance so far.
    """

    __slots__ = ("_channels", "_meta", "_history")

    def __init__(
        self,
        channels: Iterable[Channel] | Mapping[str, Channel],
        meta: Mapping[str, Any] | None = None,
        history: Sequence[ProcessingStep] = (),
    ) -> None:
        chans = list(channels.values()) if isinstance(channels, Mapping) else list(channels)
        d: dict[str, Channel] = {}
        for c in chans:
            if c.name in d:
                raise FdtoolError(f"duplicate channel name {c.name!r}")
            d[c.name] = c
        self._channels = d
        self._meta = dict(meta or {})
        self._history = tuple(history)

    # -- container protocol -------------------------------------------------
    def __getitem__(self, name: str) -> Channel:
        try:
            return self._channels[name]
        except KeyError:
            raise MappingError(f"no channel {name!r} in flight {self.flight_id!r}") from None

    def __contains__(self, name: object) -> bool:
        return name in self._channels

    def __iter__(self) -> Iterator[Channel]:
        return iter(self._channels.values())

    def __len__(self) -> int:
        return len(self._channels)

    def __repr__(self) -> str:
        return (
            f"FlightData({self.flight_id!r}, {len(self)} channels, "
            f"{self.duration:.1f} s, format={self.meta.get('format')!r})"
        )

    @property
    def names(self) -> list[str]:
        """Channel names in order."""
        return list(self._channels)

    @property
    def channels(self) -> Mapping[str, Channel]:
        """Read-only view of the channels by name."""
        return dict(self._channels)

    @property
    def meta(self) -> dict[str, Any]:
        """Flight metadata (a copy; use :meth:`with_meta` to change)."""
        return dict(self._meta)

    @property
    def history(self) -> tuple[ProcessingStep, ...]:
        """Provenance history, oldest first."""
        return self._history

    @property
    def flight_id(self) -> str:
        """Identifier of the flight (``meta['flight_id']``, else the file stem)."""
        fid = self._meta.get("flight_id")
        if fid:
            return str(fid)
        path = self._meta.get("path")
        if path:
            from pathlib import Path

            return Path(str(path)).name.split(".")[0]
        return "flight"

    # -- time -----------------------------------------------------------------
    @property
    def t_start(self) -> float:
        """Earliest sample time over all channels, s."""
        ts = [c.time[0] for c in self if c.time.size]
        return float(min(ts)) if ts else 0.0

    @property
    def t_end(self) -> float:
        """Latest sample time over all channels, s."""
        ts = [c.time[-1] for c in self if c.time.size]
        return float(max(ts)) if ts else 0.0

    @property
    def duration(self) -> float:
        """``t_end - t_start``, s."""
        return self.t_end - self.t_start

    @property
    def is_uniform(self) -> bool:
        """True when every channel shares one uniformly spaced time base."""
        chans = list(self)
        if not chans:
            return False
        t0 = chans[0].time
        if any(c.time is not t0 and not np.array_equal(c.time, t0) for c in chans[1:]):
            return False
        if t0.size < 2:
            return True
        dt = np.diff(t0)
        # np.allclose(dt, dt[0], rtol=1e-6, atol=1e-9), without its overhead (called per maneuver)
        return bool(np.max(np.abs(dt - dt[0])) <= 1e-9 + 1e-6 * abs(dt[0]))

    @property
    def time(self) -> np.ndarray:
        """The shared time base, s (only for uniform flights; see :meth:`resample`)."""
        if not self.is_uniform:
            raise FdtoolError(
                f"flight {self.flight_id!r} has channels on different time bases; resample it first"
            )
        return next(iter(self)).time

    @property
    def dt(self) -> float:
        """Sample interval of a uniform flight, s."""
        t = self.time
        return float((t[-1] - t[0]) / (t.size - 1)) if t.size > 1 else 0.0

    def values(self, name: str) -> np.ndarray:
        """Samples of channel ``name``."""
        return self[name].values

    def matrix(self, names: Sequence[str]) -> np.ndarray:
        """Columns of a uniform flight as an ``(n, len(names))`` float64 array."""
        _ = self.time  # checks uniformity
        return np.column_stack([self[n].values for n in names]) if names else np.empty((0, 0))

    # -- new flights from this one -------------------------------------------
    def with_channels(self, channels: Iterable[Channel], step: ProcessingStep | None = None) -> "FlightData":
        """A new flight with ``channels`` added (or replacing those of the same name)."""
        d = dict(self._channels)
        for c in channels:
            d[c.name] = c
        hist = self._history + ((step,) if step else ())
        return FlightData(d, self._meta, hist)

    def select(self, names: Iterable[str]) -> "FlightData":
        """A new flight with only the named channels (in that order)."""
        return FlightData([self[n] for n in names], self._meta, self._history)

    def drop(self, names: Iterable[str]) -> "FlightData":
        """A new flight without the named channels."""
        gone = set(names)
        return FlightData([c for c in self if c.name not in gone], self._meta, self._history)

    def with_meta(self, **meta: Any) -> "FlightData":
        """A new flight with metadata keys set."""
        m = dict(self._meta)
        m.update(meta)
        return FlightData(self._channels, m, self._history)

    def with_step(self, step: ProcessingStep) -> "FlightData":
        """A new flight with ``step`` appended to the history."""
        return FlightData(self._channels, self._meta, self._history + (step,))

    def slice(self, t_start: float, t_end: float) -> "FlightData":
        """Samples with ``t_start <= t <= t_end`` (s) of every channel."""
        out = []
        # channels of a resampled flight share one time array: find the span once per array,
        # by bisection when it is in order (a view, no copy: slicing a long flight into its
        # maneuvers was a scan of every channel per maneuver)
        spans: dict[int, tuple[slice | np.ndarray, np.ndarray]] = {}
        for c in self:
            key = id(c.time)
            if key not in spans:
                t = c.time
                if t.size < 2 or bool(np.all(t[1:] >= t[:-1])):
                    sel: slice | np.ndarray = slice(int(np.searchsorted(t, t_start, side="left")),
                                                    int(np.searchsorted(t, t_end, side="right")))
                else:
                    sel = (t >= t_start) & (t <= t_end)
                spans[key] = (sel, _freeze(t[sel]))  # one time array for the channels that shared one
            sel, t_new = spans[key]
            out.append(c.replace(time=t_new, values=c.values[sel]))
        return FlightData(out, self._meta, self._history)

    def resample(
        self,
        rate_hz: float,
        names: Sequence[str] | None = None,
        method: str = "linear",
        t_start: float | None = None,
        t_end: float | None = None,
        band_hz: float | None = None,
        gap_factor: float = 3.0,
    ) -> "FlightData":
        """Put chosen channels on one uniform time base.

        Parameters
        ----------
        rate_hz : float
            Output sample rate, Hz.
        names : sequence of str, optional
            Channels to resample (all by default).
        method : {"linear", "previous", "nearest", "cubic"}
            Interpolation: linear (default), zero-order hold (``previous``, for
            discrete channels), nearest sample, or cubic spline.
        t_start, t_end : float, optional
            Span of the output, s; by default the span common to all chosen channels.
        band_hz : float, optional
            Highest frequency of the analysis, Hz.  A channel logged at less than
            five times this rate gets a :class:`DataQualityWarning` naming it.
        gap_factor : float
            A gap longer than this many sample intervals in a chosen channel gets
            a :class:`DataQualityWarning`.

        Returns
        -------
        FlightData
            Uniform flight; the step is added to the history.
        """
        if not rate_hz or rate_hz <= 0 or not np.isfinite(rate_hz):
            raise FdtoolError(f"resample: rate_hz must be positive, got {rate_hz!r}")
        if method not in ("linear", "previous", "nearest", "cubic"):
            raise FdtoolError(f"resample: unknown method {method!r} (linear, previous, nearest, cubic)")
        chosen = [self[n] for n in (names if names is not None else self.names)]
        chosen = [c for c in chosen]
        empty = [c.name for c in chosen if c.samples < 2]
        if empty:
            raise MappingError(f"cannot resample channel(s) with fewer than 2 samples: {', '.join(empty)}")
        lo = max(c.time[0] for c in chosen) if t_start is None else float(t_start)
        hi = min(c.time[-1] for c in chosen) if t_end is None else float(t_end)
        if hi <= lo:
            raise MappingError(
                "channels do not overlap in time: " + ", ".join(f"{c.name} [{c.time[0]:.2f}, {c.time[-1]:.2f}] s" for c in chosen)
            )
        n = int(np.floor((hi - lo) * rate_hz + 1e-9)) + 1
        t = lo + np.arange(n) / rate_hz
        t = _freeze(t)
        out = []
        for c in chosen:
            r = c.rate_hz
            if band_hz is not None and r < 5.0 * band_hz:
                warnings.warn(
                    f"channel {c.name!r} is logged at {r:.3g} Hz, below 5x the analysis band of {band_hz:g} Hz",
                    DataQualityWarning,
                    stacklevel=2,
                )
            g = [gp for gp in c.gaps(gap_factor) if gp[1] > lo and gp[0] < hi]
            if g:
                worst = max(g, key=lambda x: x[1] - x[0])
                warnings.warn(
                    f"channel {c.name!r} has {len(g)} gap(s) in the resampled span, the longest "
                    f"{worst[1] - worst[0]:.3g} s at t = {worst[0]:.3f} s",
                    DataQualityWarning,
                    stacklevel=2,
                )
            out.append(c.replace(time=t, values=interpolate(c.time, c.values, t, method)))
        step = ProcessingStep(
            "resample",
            {"rate_hz": float(rate_hz), "method": method, "t_start": float(lo), "t_end": float(t[-1]),
             "channels": [c.name for c in chosen]},
        )
        return FlightData(out, self._meta, self._history + (step,))


def interpolate(t: np.ndarray, v: np.ndarray, t_new: np.ndarray, method: str = "linear") -> np.ndarray:
    """Interpolate samples ``(t, v)`` at times ``t_new``.

    Parameters
    ----------
    t, v : numpy.ndarray
        Source times (s, non-decreasing) and values.
    t_new : numpy.ndarray
        Target times, s.
    method : {"linear", "previous", "nearest", "cubic"}
        Interpolation method; outside the source span values are held.

    Returns
    -------
    numpy.ndarray
        Interpolated values (float64).
    """
    t = np.asarray(t, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    # duplicate stamps: keep the last sample, as a logger that re-sent a value would mean
    if t.size > 1 and np.any(np.diff(t) <= 0):
        keep = np.r_[np.diff(t) > 0, True]
        t, v = t[keep], v[keep]
    if method == "linear":
        return np.interp(t_new, t, v)
    if method == "previous":
        idx = np.clip(np.searchsorted(t, t_new, side="right") - 1, 0, t.size - 1)
        return v[idx]
    if method == "nearest":
        idx = np.clip(np.searchsorted(t, t_new), 1, t.size - 1)
        left = t_new - t[idx - 1] <= t[idx] - t_new
        return v[np.where(left, idx - 1, idx)]
    if method == "cubic":
        from scipy.interpolate import CubicSpline

        return CubicSpline(t, v, extrapolate=False)(np.clip(t_new, t[0], t[-1]))
    raise FdtoolError(f"unknown interpolation method {method!r}")
