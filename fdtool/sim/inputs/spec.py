"""Input specifications: the :class:`InputEvent` record and the spec parsers.

One job: turn a spec string (``de:doublet@5,width=1,amp=2;...``), a CSV user
sequence or a TOML list of events into validated :class:`InputEvent` objects
in SI units and radians.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ...channels import CANONICAL
from ...errors import ConfigError
from .signals import _DEG

#: input kinds understood by the spec parser (spec spelling -> kind name)
_KIND_ALIASES = {
    "doublet": "doublet",
    "3211": "3-2-1-1",
    "3-2-1-1": "3-2-1-1",
    "pulse": "pulse",
    "sweep": "sweep",
    "chirp": "sweep",
    "multisine": "multisine",
}

#: control channels an input may drive
CONTROL_CHANNELS = ("de", "da", "dr", "de_left", "de_right", "da_left", "da_right", "df", "dstab", "throttle")
_LONGITUDINAL = {"de", "throttle", "de_left", "de_right"}
_LATERAL = {"da", "dr", "da_left", "da_right", "dstab"}


def axis_of(channels: Sequence[str]) -> str:
    """``"longitudinal"``, ``"lateral"`` or ``"both"`` for a set of control channels."""
    s = set(channels)
    if s and s <= _LONGITUDINAL:
        return "longitudinal"
    if s and s <= _LATERAL:
        return "lateral"
    return "both"


@dataclass(frozen=True)
class InputEvent:
    """One excitation input on one or more control channels.

    Attributes
    ----------
    channels : tuple of str
        Canonical control channels driven.
    kind : str
        ``"doublet"``, ``"3-2-1-1"``, ``"multisine"``, ``"sweep"``, ``"pulse"`` or ``"user"``.
    t_start, t_end : float
        Span of the input, s.
    axis : str
        ``"longitudinal"`` (de, throttle, de_left, de_right), ``"lateral"`` (da, dr) or ``"both"``.
    params : dict
        Kind parameters in SI units and rad: ``width_s``, ``dt_s``, ``amplitude``
        (rad; a tuple per channel for multisines), ``duration_s``, ``f0_hz``,
        ``f1_hz``, ``sweep``, ``f_max_hz``, ``f_min_hz``, ``f_base_hz``; for
        ``"user"``: ``time`` (s) and ``values`` (channel → rad array), ``source``.
    """

    channels: tuple[str, ...]
    kind: str
    t_start: float
    t_end: float
    axis: str
    params: Mapping[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (arrays of user sequences left out)."""
        p = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.params.items()
             if k not in ("time", "values")}
        return {"channels": list(self.channels), "kind": self.kind, "t_start": self.t_start,
                "t_end": self.t_end, "axis": self.axis, "params": p}


_ITEM_RE = re.compile(r"^\s*([A-Za-z_][\w,\s]*?)\s*:\s*([\w-]+)\s*@\s*([^,]+?)\s*(?:,(.*))?$")

# kind -> {spec key: (param name, scale to SI, required)}
_KEYS: dict[str, dict[str, tuple[str, float, bool]]] = {
    "doublet": {"width": ("width_s", 1.0, False), "amp": ("amplitude", _DEG, True)},
    "3-2-1-1": {"dt": ("dt_s", 1.0, False), "amp": ("amplitude", _DEG, True)},
    "pulse": {"width": ("width_s", 1.0, False), "amp": ("amplitude", _DEG, True)},
    "sweep": {"T": ("duration_s", 1.0, True), "f0": ("f0_hz", 1.0, True), "f1": ("f1_hz", 1.0, True),
              "amp": ("amplitude", _DEG, True), "type": ("sweep", 1.0, False)},
    "multisine": {"T": ("duration_s", 1.0, True), "fmax": ("f_max_hz", 1.0, True), "fmin": ("f_min_hz", 1.0, False),
                  "fbase": ("f_base_hz", 1.0, False), "amp": ("amplitude", _DEG, True)},
}
_DEFAULTS = {"doublet": {"width_s": 1.0}, "3-2-1-1": {"dt_s": 1.0}, "pulse": {"width_s": 1.0},
             "sweep": {"sweep": "linear"}, "multisine": {}}
# amplitudes of throttle are in throttle units (0..1), not degrees
_NOT_ANGLE = {"throttle"}


def _check_channels(chans: Sequence[str], where: str) -> tuple[str, ...]:
    out = tuple(c.strip() for c in chans if c.strip())
    if not out:
        raise ConfigError(f"{where}: no channel named")
    for c in out:
        if c not in CONTROL_CHANNELS:
            raise ConfigError(f"{where}: {c!r} is not a control channel ({', '.join(CONTROL_CHANNELS)})")
    if len(set(out)) != len(out):
        raise ConfigError(f"{where}: a channel is named twice")
    return out


def _make_event(chans: tuple[str, ...], kind_word: str, t_start: Any, raw: Mapping[str, Any], where: str) -> InputEvent:
    kind = _KIND_ALIASES.get(str(kind_word).strip().lower())
    if kind is None:
        raise ConfigError(f"{where}: unknown input kind {kind_word!r} ({', '.join(sorted(set(_KIND_ALIASES)))})")
    try:
        t0 = float(t_start)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: start time {t_start!r} is not a number") from None
    if not np.isfinite(t0) or t0 < 0:
        raise ConfigError(f"{where}: start time must be a finite number >= 0, got {t_start!r}")
    keys = _KEYS[kind]
    params: dict[str, Any] = dict(_DEFAULTS[kind])
    for k, v in raw.items():
        if k not in keys:
            raise ConfigError(f"{where}: unknown key {k!r} for {kind} (allowed: {', '.join(keys)})")
        pname, scale, _ = keys[k]
        if pname == "sweep":
            s = str(v).strip().lower()
            if s not in ("linear", "log"):
                raise ConfigError(f"{where}: type must be 'linear' or 'log', got {v!r}")
            params[pname] = s
            continue
        if pname == "amplitude":
            parts = v if isinstance(v, (list, tuple)) else str(v).split("/")
            try:
                vals = [float(x) for x in parts]
            except (TypeError, ValueError):
                raise ConfigError(f"{where}: amp {v!r} is not a number or a '/'-separated list") from None
            if len(vals) == 1:
                vals = vals * len(chans)
            if len(vals) != len(chans):
                raise ConfigError(f"{where}: {len(vals)} amplitudes for {len(chans)} channels")
            if not all(np.isfinite(vals)):
                raise ConfigError(f"{where}: amp must be finite")
            params[pname] = tuple(x if c in _NOT_ANGLE else x * scale for x, c in zip(vals, chans))
            continue
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: {k}={v!r} is not a number") from None
        if not np.isfinite(x) or x <= 0:
            raise ConfigError(f"{where}: {k} must be positive, got {v!r}")
        params[pname] = x * scale
    for k, (pname, _, required) in keys.items():
        if required and pname not in params:
            raise ConfigError(f"{where}: {kind} needs {k}=")
    if kind != "multisine" and len(params["amplitude"]) == 1:
        params["amplitude"] = params["amplitude"][0]
    if kind == "doublet":
        t1 = t0 + 2 * params["width_s"]
    elif kind == "3-2-1-1":
        t1 = t0 + 7 * params["dt_s"]
    elif kind == "pulse":
        t1 = t0 + params["width_s"]
    else:
        t1 = t0 + params["duration_s"]
    if kind == "sweep" and params["f0_hz"] == params["f1_hz"] and params["sweep"] == "log":
        params["sweep"] = "linear"
    if kind == "multisine":
        fb = params.get("f_base_hz", 1.0 / params["duration_s"])
        fmin = params.get("f_min_hz", 2.0 * fb)
        if params["f_max_hz"] < fmin:
            raise ConfigError(f"{where}: fmax {params['f_max_hz']:g} Hz is below fmin {fmin:g} Hz")
    return InputEvent(channels=chans, kind=kind, t_start=t0, t_end=t1, axis=axis_of(chans), params=params)


def _parse_item(item: str) -> InputEvent:
    where = f"input spec item {item.strip()!r}"
    m = _ITEM_RE.match(item)
    if not m:
        raise ConfigError(f"{where}: expected 'channels:kind@t_start,key=value,...'")
    chans = _check_channels(m.group(1).split(","), where)
    raw: dict[str, str] = {}
    if m.group(4):
        for kv in m.group(4).split(","):
            if not kv.strip():
                continue
            if "=" not in kv:
                raise ConfigError(f"{where}: {kv.strip()!r} is not key=value")
            k, v = kv.split("=", 1)
            k = k.strip()
            if k in raw:
                raise ConfigError(f"{where}: key {k!r} given twice")
            raw[k] = v.strip()
    return _make_event(chans, m.group(2), m.group(3), raw, where)


def _parse_csv(path: Path, offset: float) -> list[InputEvent]:
    import pandas as pd

    from ...units import parse_unit

    try:
        df = pd.read_csv(path, comment="#")
    except Exception as e:  # pandas raises many types for unreadable files
        raise ConfigError(f"{path}: cannot read input CSV: {e}") from None
    if df.shape[1] < 2 or df.shape[0] < 2:
        raise ConfigError(f"{path}: input CSV needs a time column, a channel column and at least 2 rows")
    cols = [str(c).strip() for c in df.columns]
    parsed = []
    for c in cols:
        mm = re.fullmatch(r"(.*?)\s*\[(.*)\]", c)
        parsed.append((mm.group(1).strip(), mm.group(2).strip()) if mm else (c, ""))
    tname, tunit = parsed[0]
    if tname.lower() not in ("time", "t", "time_s", "timestamp"):
        raise ConfigError(f"{path}: first column must be the time (got {cols[0]!r})")
    try:
        tu = parse_unit(tunit or "s")
    except ConfigError:
        raise ConfigError(f"{path}: unknown unit {tunit!r} of column {cols[0]!r}") from None
    if tu.si != "s":
        raise ConfigError(f"{path}: time column {cols[0]!r} must be in a time unit")
    try:
        arr = df.to_numpy(dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(f"{path}: input CSV has non-numeric values") from None
    if not np.all(np.isfinite(arr)):
        bad = cols[int(np.flatnonzero(~np.isfinite(arr).all(axis=0))[0])]
        raise ConfigError(f"{path}: column {bad!r} has missing or non-finite values")
    t = tu.to_si(arr[:, 0]) + offset
    if np.any(np.diff(t) <= 0):
        raise ConfigError(f"{path}: time column {cols[0]!r} is not strictly increasing")
    values: dict[str, np.ndarray] = {}
    for j, (name, unit) in enumerate(parsed[1:], start=1):
        _check_channels([name], f"{path}: column {cols[j]!r}")
        want = CANONICAL[name][0]
        try:
            u = parse_unit(unit or want)
        except ConfigError:
            raise ConfigError(f"{path}: unknown unit {unit!r} of column {cols[j]!r}") from None
        if u.si != want:
            raise ConfigError(f"{path}: column {cols[j]!r} has unit {unit!r}, not convertible to {want}")
        v = u.to_si(arr[:, j])
        v.setflags(write=False)
        values[name] = v
    t.setflags(write=False)
    return _split_user_sequence(t, values, str(path))


#: quiet time (all channels exactly zero) that separates two maneuvers of a user sequence, s
USER_GAP_S = 2.0


def _split_user_sequence(t: np.ndarray, values: Mapping[str, np.ndarray], source: str) -> list[InputEvent]:
    """One ``"user"`` event per maneuver of a user sequence.

    Each channel's activity (samples not exactly zero) is cut into stretches
    wherever it stays zero for ``USER_GAP_S`` or more; overlapping stretches of
    different channels form one maneuver, stretches that merely follow each
    other (the axes of ``fdtool design-input`` taking turns) stay separate.  So
    the truth file lists each maneuver with its own span, channels and axis.
    An event keeps its channels' samples from the last zero before to the first
    zero after its span, which makes the sum of the events' linear
    interpolations equal to the interpolation of the whole sequence.
    """
    names = tuple(values)
    stretches: list[tuple[int, int, str]] = []
    for c in names:
        idx = np.flatnonzero(values[c] != 0.0)
        if idx.size == 0:
            continue
        cut = np.flatnonzero(t[idx[1:]] - t[idx[:-1]] > USER_GAP_S)
        for i0, i1 in zip(np.r_[idx[0], idx[cut + 1]], np.r_[idx[cut], idx[-1]]):
            stretches.append((int(i0), int(i1), c))
    if not stretches:
        raise ConfigError(f"{source}: the input sequence is zero everywhere")
    stretches.sort()
    groups: list[list[Any]] = []
    for i0, i1, c in stretches:
        if groups and i0 <= groups[-1][1]:
            groups[-1][1] = max(groups[-1][1], i1)
            groups[-1][2].add(c)
        else:
            groups.append([i0, i1, {c}])
    events = []
    for i0, i1, chan_set in groups:
        j0, j1 = max(i0 - 1, 0), min(i1 + 1, t.size - 1)
        chans = tuple(c for c in names if c in chan_set)
        ts = t[j0:j1 + 1].copy()
        ts.setflags(write=False)
        vals = {}
        for c in chans:
            v = values[c][j0:j1 + 1].copy()
            v.setflags(write=False)
            vals[c] = v
        events.append(InputEvent(chans, "user", float(ts[0]), float(ts[-1]), axis_of(chans),
                                 {"time": ts, "values": vals, "source": source}))
    return events


def _parse_toml(path: Path, offset: float) -> list[InputEvent]:
    from ..._toml import load_toml

    d = load_toml(path, "input events")
    evs = d.get("event", d.get("events"))
    if not isinstance(evs, list) or not evs:
        raise ConfigError(f"{path}: expected a list of [[event]] tables")
    out = []
    for i, e in enumerate(evs):
        where = f"{path}: event {i + 1}"
        if not isinstance(e, dict):
            raise ConfigError(f"{where}: must be a table")
        e = dict(e)
        ch = e.pop("channels", e.pop("channel", None))
        if ch is None:
            raise ConfigError(f"{where}: needs 'channels'")
        chans = _check_channels([ch] if isinstance(ch, str) else list(ch), where)
        if "kind" not in e:
            raise ConfigError(f"{where}: needs 'kind'")
        kind = e.pop("kind")
        at = e.pop("t_start", e.pop("at", None))
        if at is None:
            raise ConfigError(f"{where}: needs 't_start'")
        out.append(_make_event(chans, kind, float(at) + offset if isinstance(at, (int, float)) else at, e, where))
    return out


def parse_input_spec(spec: str) -> list[InputEvent]:
    """Parse an input specification into events.

    Parameters
    ----------
    spec : str
        Either items ``channels:kind@t_start,key=value,...`` separated by ``;``
        (times s, amplitudes deg, throttle amplitudes as fractions; ``amp`` a
        ``/``-separated list per channel for multisines), or the path of a CSV
        (``time [s]`` column then canonical control columns with ``name [unit]``
        headers, rad when no unit is given: a user sequence, one ``"user"``
        event per maneuver found in it, see :data:`USER_GAP_S`) or of a TOML file
        with ``[[event]]`` tables (``channels``, ``kind``, ``t_start`` and the
        same keys as the string form).  ``PATH@t0`` shifts a file's events by ``t0`` s.

    Returns
    -------
    list of InputEvent
        Sorted by start time.

    Raises
    ------
    ConfigError
        Naming the bad item, key, file or column.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise ConfigError("input spec is empty")
    s = spec.strip()
    offset = 0.0
    mpath = re.fullmatch(r"(.+?\.(?:csv|toml))(?:@([-+0-9.eE]+))?", s, flags=re.IGNORECASE)
    if mpath:
        p = Path(mpath.group(1))
        if mpath.group(2):
            try:
                offset = float(mpath.group(2))
            except ValueError:
                raise ConfigError(f"input spec {s!r}: bad time offset {mpath.group(2)!r}") from None
        if not p.exists():
            raise ConfigError(f"input file not found: {p}")
        if p.is_dir():
            raise ConfigError(f"input path is a directory, not a file: {p}")
        events = _parse_csv(p, offset) if p.suffix.lower() == ".csv" else _parse_toml(p, offset)
    else:
        events = [_parse_item(it) for it in s.split(";") if it.strip()]
        if not events:
            raise ConfigError(f"input spec {s!r} has no items")
    return sorted(events, key=lambda e: (e.t_start, e.channels))
