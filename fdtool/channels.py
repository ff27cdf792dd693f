"""Canonical channel vocabulary, channel maps and :func:`apply_mapping`.

Readers keep source names and units; :func:`apply_mapping` renames to the
canonical names below, converts to SI and fixes frame and sign conventions.

Conversion of one mapped entry (``[channels.<name>]`` in an aircraft config)::

    value_SI = sign * to_SI(scale * raw + offset, unit)

so ``scale`` and ``offset`` calibrate in the source's own unit (for example a
servo PWM to degrees: ``scale = 0.09, offset = -135, unit = "deg"``).

Vectors and attitude are mapped as groups so that frame changes are explicit,
never guessed:

``[channels.rates]`` / ``[channels.accel]`` / ``[channels.velocity_body]``
    ``source = [x, y, z]`` and ``frame = "FRD"`` (default) or ``"FLU"`` (ROS);
    FLU is turned into FRD by negating y and z.
``[channels.velocity_ned]`` / ``[channels.position_ned]`` / ``[channels.wind_ned]``
    ``source = [x, y, z]`` and ``frame = "NED"`` (default) or ``"ENU"`` (ROS).
``[channels.quaternion]``
    ``source = [four fields]``, ``order = "wxyz"`` or ``"xyzw"``,
    ``frame = "NED-FRD"`` (PX4, default) or ``"ENU-FLU"`` (ROS): gives
    ``phi``, ``theta``, ``psi``.
"""

from __future__ import annotations

import difflib
import warnings
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .errors import ConfigError, DataQualityWarning, MappingError
from .flight import Channel, FlightData, ProcessingStep, interpolate
from .units import parse_unit

# name -> (SI unit, description)
CANONICAL: dict[str, tuple[str, str]] = {
    "p": ("rad/s", "roll rate, body x"),
    "q": ("rad/s", "pitch rate, body y"),
    "r": ("rad/s", "yaw rate, body z"),
    "pdot": ("rad/s^2", "roll acceleration"),
    "qdot": ("rad/s^2", "pitch acceleration"),
    "rdot": ("rad/s^2", "yaw acceleration"),
    "ax": ("m/s^2", "specific force (accelerometer), body x"),
    "ay": ("m/s^2", "specific force (accelerometer), body y"),
    "az": ("m/s^2", "specific force (accelerometer), body z (about -g in level flight)"),
    "phi": ("rad", "bank angle"),
    "theta": ("rad", "pitch attitude"),
    "psi": ("rad", "heading"),
    "V": ("m/s", "true airspeed"),
    "alpha": ("rad", "angle of attack"),
    "beta": ("rad", "sideslip angle"),
    "u": ("m/s", "air-relative velocity, body x"),
    "v": ("m/s", "air-relative velocity, body y"),
    "w": ("m/s", "air-relative velocity, body z"),
    "vn": ("m/s", "inertial velocity, north"),
    "ve": ("m/s", "inertial velocity, east"),
    "vd": ("m/s", "inertial velocity, down"),
    "pos_n": ("m", "position north of the origin"),
    "pos_e": ("m", "position east of the origin"),
    "pos_d": ("m", "position down from the origin"),
    "wind_n": ("m/s", "wind velocity, north"),
    "wind_e": ("m/s", "wind velocity, east"),
    "wind_d": ("m/s", "wind velocity, down"),
    "de": ("rad", "elevator / stabilator deflection (trailing edge down positive)"),
    "da": ("rad", "aileron deflection (sign per aircraft config)"),
    "dr": ("rad", "rudder deflection (trailing edge left positive)"),
    "de_left": ("rad", "left elevator / stabilator"),
    "de_right": ("rad", "right elevator / stabilator"),
    "da_left": ("rad", "left aileron"),
    "da_right": ("rad", "right aileron"),
    "df": ("rad", "flap deflection"),
    "dstab": ("rad", "differential stabilizer, (left - right)/2: positive gives a positive rolling moment"),
    "throttle": ("1", "throttle setting, 0..1"),
    "thrust": ("N", "thrust along body x"),
    "thrust_left": ("N", "thrust of the left engine(s) (an engine of [[propulsion.engines]])"),
    "thrust_right": ("N", "thrust of the right engine(s) (an engine of [[propulsion.engines]])"),
    "rho": ("kg/m^3", "air density"),
    "h": ("m", "altitude"),
    "qbar": ("Pa", "dynamic pressure"),
    "mach": ("1", "Mach number"),
}

#: group name -> (canonical components, allowed frames, the frame they are converted to)
VECTOR_GROUPS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "rates": (("p", "q", "r"), ("FRD", "FLU")),
    "accel": (("ax", "ay", "az"), ("FRD", "FLU")),
    "velocity_body": (("u", "v", "w"), ("FRD", "FLU")),
    "velocity_ned": (("vn", "ve", "vd"), ("NED", "ENU")),
    "position_ned": (("pos_n", "pos_e", "pos_d"), ("NED", "ENU")),
    "wind_ned": (("wind_n", "wind_e", "wind_d"), ("NED", "ENU")),
}
QUATERNION_FRAMES = ("NED-FRD", "ENU-FLU")

_SPEC_KEYS = {"source", "column", "weights", "unit", "scale", "offset", "sign", "optional", "fallback", "frame",
              "order", "method"}
#: prefix of a source that names a column by its 1-based number (``column = 8`` -> ``"#8"``)
COLUMN_PREFIX = "#"


@dataclass(frozen=True)
class ChannelSpec:
    """How one canonical channel (or group) is formed from source channels.

    Attributes
    ----------
    name : str
        Canonical name or group name (``rates``, ``accel``, ``quaternion``...).
    source : tuple of str
        Source channel name(s) in the log (three for a vector group, four for a quaternion,
        one per weight for a weighted sum).  ``"#8"`` is the log's 8th column
        (``column = 8`` in the config), for readers that know the column order
        (``meta["columns"]``: MATLAB matrices, ASCII tables).
    unit : str
        Unit of the source values (after ``scale`` and ``offset``).
    scale, offset, sign : float
        Calibration: ``value_SI = sign * to_SI(scale * raw + offset, unit)``.
    optional : bool
        Missing source is not an error.
    fallback : tuple of tuple of str
        Alternative sources tried in order when ``source`` is absent.
    frame : str
        Frame of a vector group or quaternion (see module docstring).
    order : str
        Quaternion component order, ``"wxyz"`` or ``"xyzw"``.
    method : str
        Interpolation method for aligning a group's components ("linear").
    weights : tuple of float
        For a channel formed from several sources: ``value = sum(w_i * source_i)`` before
        ``scale``/``offset``/``sign`` (aileron ``(DAIL_R - DAIL_L)/2``: ``weights = [0.5, -0.5]``;
        total thrust ``FN_L + FN_R``: ``weights = [1, 1]``).  The sources share one unit.
    """

    name: str
    source: tuple[str, ...]
    unit: str = ""
    scale: float = 1.0
    offset: float = 0.0
    sign: float = 1.0
    optional: bool = False
    fallback: tuple[tuple[str, ...], ...] = ()
    frame: str = ""
    order: str = "wxyz"
    method: str = "linear"
    weights: tuple[float, ...] = ()

    @classmethod
    def from_dict(cls, name: str, d: Mapping[str, Any], where: str = "channel map") -> "ChannelSpec":
        """Build from a ``[channels.<name>]`` table; raises :class:`ConfigError` naming bad keys."""
        unknown = set(d) - _SPEC_KEYS
        if unknown:
            raise ConfigError(f"{where}: [channels.{name}] has unknown key(s) {', '.join(sorted(unknown))}")
        if ("source" in d) == ("column" in d):
            raise ConfigError(f"{where}: [channels.{name}] needs a 'source' (names) or a 'column' (numbers), "
                              f"not both")

        def as_tuple(s: Any) -> tuple[str, ...]:
            return (s,) if isinstance(s, str) else tuple(str(x) for x in s)

        if "column" in d:
            cols = d["column"] if isinstance(d["column"], (list, tuple)) else [d["column"]]
            if not cols or not all(isinstance(k, int) and not isinstance(k, bool) and k >= 1 for k in cols):
                raise ConfigError(f"{where}: [channels.{name}] column must be a 1-based column number or a list "
                                  f"of them, got {d['column']!r}")
            src = tuple(f"{COLUMN_PREFIX}{k}" for k in cols)
        else:
            src = as_tuple(d["source"])
        fb_raw = d.get("fallback", ())
        if isinstance(fb_raw, str):
            fb_raw = [fb_raw]
        fb = tuple(as_tuple(f) for f in fb_raw)
        is_group = name in VECTOR_GROUPS or name == "quaternion"
        if not is_group and name not in CANONICAL:
            raise ConfigError(
                f"{where}: [channels.{name}] is not a canonical channel "
                f"(known: {', '.join(CANONICAL)}, or groups {', '.join(VECTOR_GROUPS)}, quaternion)"
            )
        w_raw = d.get("weights", ())
        try:
            weights = tuple(float(w) for w in (w_raw if isinstance(w_raw, (list, tuple)) else [w_raw]))
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: [channels.{name}] weights must be a list of numbers") from None
        if weights and (is_group or not all(np.isfinite(weights))):
            raise ConfigError(f"{where}: [channels.{name}] weights apply to a single channel formed from several "
                              f"sources, and must be finite numbers")
        need = 4 if name == "quaternion" else 3 if name in VECTOR_GROUPS else (len(weights) or 1)
        for s in (src,) + fb:
            if len(s) != need:
                raise ConfigError(f"{where}: [channels.{name}] source needs {need} name(s), got {len(s)}")
        frame = str(d.get("frame", ""))
        if name in VECTOR_GROUPS:
            allowed = VECTOR_GROUPS[name][1]
            frame = frame or allowed[0]
            if frame not in allowed:
                raise ConfigError(f"{where}: [channels.{name}] frame {frame!r} is not one of {', '.join(allowed)}")
        elif name == "quaternion":
            frame = frame or "NED-FRD"
            if frame not in QUATERNION_FRAMES:
                raise ConfigError(f"{where}: [channels.quaternion] frame {frame!r} is not one of {', '.join(QUATERNION_FRAMES)}")
        elif frame:
            raise ConfigError(f"{where}: [channels.{name}] 'frame' only applies to vector groups and quaternions")
        order = str(d.get("order", "wxyz"))
        if order not in ("wxyz", "xyzw"):
            raise ConfigError(f"{where}: [channels.{name}] order must be 'wxyz' or 'xyzw'")
        unit = str(d.get("unit", "" if name == "quaternion" else ""))
        try:
            u = parse_unit(unit) if unit else None
        except ConfigError:
            raise ConfigError(f"{where}: [channels.{name}] unknown unit {unit!r}") from None
        if u is not None and name in CANONICAL and u.si != CANONICAL[name][0]:
            raise ConfigError(
                f"{where}: [channels.{name}] unit {unit!r} is {u.si}, but {name} needs {CANONICAL[name][0]}"
            )
        try:
            scale = float(d.get("scale", 1.0))
            offset = float(d.get("offset", 0.0))
            sign = float(d.get("sign", 1.0))
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: [channels.{name}] scale, offset and sign must be numbers") from None
        if sign not in (1.0, -1.0):
            raise ConfigError(f"{where}: [channels.{name}] sign must be 1 or -1, got {sign}")
        return cls(name, src, unit, scale, offset, sign, bool(d.get("optional", False)), fb, frame, order,
                   str(d.get("method", "linear")), weights)

    def to_dict(self) -> dict[str, Any]:
        """TOML/JSON-serialisable form (defaults left out)."""
        if all(s.startswith(COLUMN_PREFIX) for s in self.source):
            cols = [int(s[len(COLUMN_PREFIX):]) for s in self.source]
            d: dict[str, Any] = {"column": cols[0] if len(cols) == 1 else cols}
        else:
            d = {"source": self.source[0] if len(self.source) == 1 else list(self.source)}
        if self.weights:
            d["weights"] = list(self.weights)
        if self.unit:
            d["unit"] = self.unit
        for k, default in (("scale", 1.0), ("offset", 0.0), ("sign", 1.0)):
            if getattr(self, k) != default:
                d[k] = getattr(self, k)
        if self.optional:
            d["optional"] = True
        if self.fallback:
            d["fallback"] = [f[0] if len(f) == 1 else list(f) for f in self.fallback]
        if self.frame:
            d["frame"] = self.frame
        if self.name == "quaternion" and self.order != "wxyz":
            d["order"] = self.order
        return d


@dataclass(frozen=True)
class ChannelMap:
    """A set of :class:`ChannelSpec` keyed by canonical (or group) name."""

    specs: Mapping[str, ChannelSpec] = field(default_factory=dict)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "channel map") -> "ChannelMap":
        """Build from the ``[channels]`` table of an aircraft config."""
        specs = {}
        for name, sub in d.items():
            if not isinstance(sub, Mapping):
                raise ConfigError(f"{where}: [channels.{name}] must be a table")
            specs[name] = ChannelSpec.from_dict(name, sub, where)
        return cls(specs)

    def to_dict(self) -> dict[str, Any]:
        """TOML/JSON-serialisable form."""
        return {k: v.to_dict() for k, v in self.specs.items()}

    def __contains__(self, name: object) -> bool:
        return name in self.specs


def canonical_unit(name: str) -> str:
    """SI unit of a canonical channel; raises :class:`MappingError` for an unknown name."""
    try:
        return CANONICAL[name][0]
    except KeyError:
        raise MappingError(f"{name!r} is not a canonical channel") from None


def _convert(spec: ChannelSpec, raw: np.ndarray, default_unit: str) -> np.ndarray:
    unit = spec.unit if spec.unit else default_unit
    u = parse_unit(unit)
    return spec.sign * u.to_si(spec.scale * raw + spec.offset)


def quaternion_to_euler(qw: np.ndarray, qx: np.ndarray, qy: np.ndarray, qz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Euler angles (3-2-1: ψ, θ, φ) of a body-to-earth quaternion, rad.

    Parameters
    ----------
    qw, qx, qy, qz : numpy.ndarray
        Hamilton quaternion rotating body-axis vectors into earth axes; normalised here.

    Returns
    -------
    phi, theta, psi : numpy.ndarray
        Bank, pitch and heading, rad (ψ in (-π, π]).
    """
    n = np.sqrt(qw**2 + qx**2 + qy**2 + qz**2)
    n = np.where(n > 0, n, 1.0)
    w, x, y, z = qw / n, qx / n, qy / n, qz / n
    phi = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    psi = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return phi, theta, psi


def _quat_mul(a: tuple, b: tuple) -> tuple:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def enu_flu_to_ned_frd(qw: np.ndarray, qx: np.ndarray, qy: np.ndarray, qz: np.ndarray) -> tuple:
    """Turn a ROS FLU-body → ENU-earth quaternion into an FRD-body → NED-earth one.

    q_ned_frd = q_ned_enu ⊗ q_enu_flu ⊗ q_flu_frd, where ENU→NED swaps x, y and negates z
    (a rotation of π about (1, 1, 0)/√2) and FRD→FLU is a rotation of π about body x.
    """
    s = np.sqrt(0.5)
    q_ned_enu = (0.0, s, s, 0.0)
    q_flu_frd = (0.0, 1.0, 0.0, 0.0)
    return _quat_mul(_quat_mul(q_ned_enu, (qw, qx, qy, qz)), q_flu_frd)


def _resolve_columns(flight: FlightData, names: tuple[str, ...], where: Any) -> tuple[str, ...]:
    """Source names with ``"#k"`` (the k-th column of the log) replaced by that column's name."""
    if not any(n.startswith(COLUMN_PREFIX) for n in names):
        return names
    cols = flight.meta.get("columns")
    if not cols:
        raise MappingError(f"{where}: the channel map gives column numbers, but this log's reader does not "
                           f"record a column order (only matrix formats do: MATLAB .mat, ASCII tables)")
    out = []
    for n in names:
        if n.startswith(COLUMN_PREFIX):
            k = int(n[len(COLUMN_PREFIX):])
            if k > len(cols):
                raise MappingError(f"{where}: column {k} asked for, the log has {len(cols)} columns")
            n = str(cols[k - 1])
        out.append(n)
    return tuple(out)


def _find(flight: FlightData, spec: ChannelSpec) -> tuple[str, ...] | None:
    where = flight.meta.get("path", flight.flight_id)
    for cand in (spec.source,) + spec.fallback:
        cand = _resolve_columns(flight, cand, where)
        if all(c in flight for c in cand):
            return cand
    return None


def _aligned(flight: FlightData, names: Sequence[str], method: str) -> tuple[np.ndarray, list[np.ndarray], list[str]]:
    """Components of a group on the time base of the first (they usually share one)."""
    first = flight[names[0]]
    t = first.time
    vals, units = [], []
    for n in names:
        c = flight[n]
        if c.time.shape == t.shape and np.array_equal(c.time, t):
            vals.append(c.values)
        else:
            vals.append(interpolate(c.time, c.values, t, method))
        units.append(c.unit)
    return t, vals, units


def apply_mapping(
    flight: FlightData,
    mapping: "ChannelMap | Any | None" = None,
    required: Iterable[str] = (),
    derive: bool = True,
) -> FlightData:
    """Form canonical SI channels from a flight as read.

    Parameters
    ----------
    flight : FlightData
        Flight with source names and units.
    mapping : ChannelMap or AircraftConfig, optional
        The channel map (an aircraft config's ``channels`` is used when a config is
        given).  Channels of the flight that already carry a canonical name and a
        unit of the right dimension (``alpha [deg]`` in a CSV header) are mapped
        without an entry.
    required : iterable of str
        Canonical channels that must result; all missing ones are named in one
        :class:`MappingError`.
    derive : bool
        Derive missing air data where possible: ``V, alpha, beta`` from ``u, v, w``;
        ``qbar`` from ``rho`` and ``V``; ``rho`` from ``h`` (ISA).

    Returns
    -------
    FlightData
        Canonical channels only, in SI units, each on its own time base.

    Raises
    ------
    MappingError
        A non-optional map entry names source channels not in the log, or required
        channels are missing.
    """
    cmap: ChannelMap
    if mapping is None:
        cmap = ChannelMap()
    elif isinstance(mapping, ChannelMap):
        cmap = mapping
    else:
        cmap = getattr(mapping, "channels", None) or ChannelMap()
    where = flight.meta.get("path", flight.flight_id)
    out: dict[str, Channel] = {}
    absent: list[str] = []
    for name, spec in cmap.specs.items():
        found = _find(flight, spec)
        if found is None:
            if not spec.optional:
                missing = [s for s in _resolve_columns(flight, spec.source, where) if s not in flight]
                absent.append(f"{name} <- {', '.join(missing)}{_nearest_note(missing, flight.names)}")
            continue
        if name == "quaternion":
            srcs = found if spec.order == "wxyz" else (found[3], found[0], found[1], found[2])
            t, (qw, qx, qy, qz), _ = _aligned(flight, srcs, "linear")
            if spec.frame == "ENU-FLU":
                qw, qx, qy, qz = enu_flu_to_ned_frd(qw, qx, qy, qz)
            phi, theta, psi = quaternion_to_euler(qw, qx, qy, qz)
            for cname, v in (("phi", phi), ("theta", theta), ("psi", psi)):
                out[cname] = Channel(cname, t, v, "rad", source="+".join(found), source_unit="1",
                                     meta={"frame": spec.frame})
            continue
        if name in VECTOR_GROUPS:
            comps = VECTOR_GROUPS[name][0]
            t, vals, units = _aligned(flight, found, spec.method)
            x, y, z = (_convert(spec, v, u) for v, u in zip(vals, units))
            # which source component (and sign) each canonical component is made from, so that the
            # provenance names the field the values really come from (ENU north is the y field)
            order, signs = (0, 1, 2), (1, 1, 1)
            if spec.frame in ("FLU",):
                y, z = -y, -z
                signs = (1, -1, -1)
            elif spec.frame == "ENU":
                x, y, z = y, x, -z
                order, signs = (1, 0, 2), (1, 1, -1)
            for cname, v, k, sgn in zip(comps, (x, y, z), order, signs):
                src, su = found[k], units[k]
                si = canonical_unit(cname)
                _check_dim(where, cname, spec.unit or su, si)
                out[cname] = Channel(cname, t, v, si, source=src, source_unit=spec.unit or su,
                                     meta={"frame": spec.frame, "sign": sgn})
            continue
        src = flight[found[0]]
        unit = spec.unit or src.unit
        _check_dim(where, name, unit, canonical_unit(name))
        if spec.weights:
            t, vals, units = _aligned(flight, found, spec.method)
            if len(set(units)) > 1:
                raise MappingError(f"{where}: [channels.{name}] sums sources of different units "
                                   f"({', '.join(f'{n} [{u}]' for n, u in zip(found, units))})")
            raw = np.sum([w * v for w, v in zip(spec.weights, vals)], axis=0)
            label = " ".join(f"{w:+g}*{n}" for w, n in zip(spec.weights, found))
            out[name] = Channel(name, t, _convert(spec, raw, src.unit), canonical_unit(name),
                                source=label, source_unit=unit, meta={"weights": list(spec.weights)})
            continue
        out[name] = Channel(name, src.time, _convert(spec, src.values, src.unit), canonical_unit(name),
                            source=src.source, source_unit=unit, meta=dict(src.meta))
    if absent:
        raise MappingError(f"{where}: the channel map names channels not in the log: {'; '.join(absent)}")
    # canonical columns need no map
    for c in flight:
        if c.name in CANONICAL and c.name not in out:
            si = canonical_unit(c.name)
            if not c.unit and si != "1":
                warnings.warn(f"{where}: channel {c.name!r} has no unit; not mapped (give one in the header or the map)",
                              DataQualityWarning, stacklevel=2)
                continue
            _check_dim(where, c.name, c.unit, si)
            out[c.name] = Channel(c.name, c.time, parse_unit(c.unit).to_si(c.values), si,
                                  source=c.source, source_unit=c.unit, meta=dict(c.meta))
    if derive:
        _derive(out)
    mapped_names = set(out)
    check_required(mapped_names, flight, cmap, required)
    step = ProcessingStep("apply_mapping", {"map": cmap.to_dict(), "channels": sorted(out)})
    return FlightData(out.values(), flight.meta, flight.history + (step,))


def _group_of(name: str, cmap: ChannelMap) -> ChannelSpec | None:
    """The map entry that would give canonical ``name``: its own, its vector group's or the quaternion's."""
    if name in cmap.specs:
        return cmap.specs[name]
    for g, (comps, _) in VECTOR_GROUPS.items():
        if name in comps and g in cmap.specs:
            return cmap.specs[g]
    if name in ("phi", "theta", "psi") and "quaternion" in cmap.specs:
        return cmap.specs["quaternion"]
    return None


def nearest_names(name: str, names: Iterable[str], n: int = 3) -> list[str]:
    """Names of the log closest to ``name`` (:func:`difflib.get_close_matches`; case ignored)."""
    names = list(names)
    low = {m.lower(): m for m in names}
    hits = difflib.get_close_matches(name.lower(), list(low), n=n, cutoff=0.6)
    if not hits:  # a source named by its last part only ("gyro_y" for "/imu/gyro_y")
        tail = name.lower().rsplit("/", 1)[-1]
        hits = [k for k in low if k.rsplit("/", 1)[-1] == tail][:n]
    return [low[h] for h in hits]


def _nearest_note(missing: Sequence[str], names: Iterable[str]) -> str:
    names = list(names)
    near = [m for s in missing for m in nearest_names(s, names)]
    return f" (nearest in the log: {', '.join(dict.fromkeys(near))})" if near else ""


def check_required(present: Iterable[str], raw: FlightData, mapping: "ChannelMap | Any | None",
                   required: Iterable[str], derivable: Iterable[str] = (),
                   reasons: Mapping[str, Sequence[str]] | None = None,
                   derive_from: Mapping[str, Sequence[str]] | None = None) -> None:
    """Raise one :class:`MappingError` naming every required channel that is neither mapped nor derivable.

    For a channel the map has an entry for, the message names the entry's *source* channel(s)
    absent from the log and suggests the nearest names the log holds (an optional entry
    with a typo otherwise passes silently and the canonical name gets the blame).

    Parameters
    ----------
    present : iterable of str
        Canonical channels after mapping.
    raw : FlightData
        The flight as read (its source names, for the suggestions).
    mapping : ChannelMap or AircraftConfig, optional
    required : iterable of str
        Canonical channels needed.
    derivable : iterable of str
        Channels a later derivation (:mod:`fdtool.derive`) gives: not missing.
    reasons : mapping, optional
        Channel → what needs it, added to the message.
    derive_from : mapping, optional
        Channel → the channels a derivation would make it from (the hint for a channel without
        a map entry; :data:`fdtool.derive.DERIVATIONS`).

    Raises
    ------
    MappingError
        Some required channel can be had neither way.
    """
    have = set(present) | set(derivable)
    missing = [r for r in dict.fromkeys(required) if r not in have]
    if not missing:
        return
    cmap = mapping if isinstance(mapping, ChannelMap) else (getattr(mapping, "channels", None) or ChannelMap())
    where = raw.meta.get("path", raw.flight_id)
    parts = []
    for r in missing:
        spec = _group_of(r, cmap)
        why = f" for {', '.join(reasons[r][:2])}" if reasons and reasons.get(r) else ""
        if spec is not None:
            srcs = [s for s in (spec.source + tuple(x for fb in spec.fallback for x in fb)) if s not in raw]
            src = ", ".join(repr(s) for s in srcs) or repr(spec.source[0])
            parts.append(f"{r}{why}: source {src} of [channels.{spec.name}] is not in the log"
                         f"{_nearest_note(srcs, raw.names)}")
        else:
            needs = (derive_from or {}).get(r)
            hint = f"; or log {', '.join(needs)} to derive it" if needs else ""
            parts.append(f"{r}{why}: no [channels.{r}] entry and no column of that name{hint}")
    raise MappingError(f"{where}: required channel(s) missing: {', '.join(missing)} ({'; '.join(parts)})")


def _check_dim(where: Any, name: str, unit: str, si: str) -> None:
    try:
        u = parse_unit(unit)
    except ConfigError:
        raise MappingError(f"{where}: channel {name!r} has unknown unit {unit!r}") from None
    if u.si != si:
        raise MappingError(f"{where}: channel {name!r} has unit {unit!r} ({u.si}); {name} needs {si}")


def _derive(out: dict[str, Channel]) -> None:
    """Fill air data that follow from other canonical channels (in place)."""
    if all(k in out for k in ("u", "v", "w")):
        t, (u, v, w), _ = _aligned(FlightData([out["u"], out["v"], out["w"]]), ["u", "v", "w"], "linear")
        V = np.sqrt(u * u + v * v + w * w)
        derived = {
            "V": V,
            "alpha": np.arctan2(w, u),
            "beta": np.arcsin(np.clip(v / np.where(V > 0, V, 1.0), -1, 1)),
        }
        for k, val in derived.items():
            if k not in out:
                out[k] = Channel(k, t, val, canonical_unit(k), source="derived(u,v,w)", source_unit=canonical_unit(k))
    if "rho" not in out and "h" in out:
        from .atmosphere import density

        h = out["h"]
        out["rho"] = Channel("rho", h.time, density(h.values), "kg/m^3", source="derived(ISA h)", source_unit="kg/m^3")
    if "qbar" not in out and "rho" in out and "V" in out:
        V = out["V"]
        rho = interpolate(out["rho"].time, out["rho"].values, V.time)
        out["qbar"] = Channel("qbar", V.time, 0.5 * rho * V.values**2, "Pa", source="derived(rho,V)", source_unit="Pa")
