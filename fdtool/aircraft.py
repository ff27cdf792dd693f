"""Aircraft configuration: geometry, mass and inertia, sensor positions, channel map.

An aircraft config is a TOML file (see ``configs/``)::

    [aircraft]
    name = "F-4"
    source = "Napolitano et al. 2001, Tables 1-2"   # where the data come from
    [geometry]
    wing_area_m2 = 49.24
    span_m = 11.80
    chord_m = 4.877
    moment_reference_m = [0.0, 0.0, 0.0]  # moments about this point (default: the CG)
    rate_normalization = "2V"         # p̂ = p b/2V, q̂ = q c̄/2V ("V": q c̄/V)
    lateral_reference = "span"        # Cl, Cn and p̂, r̂ on b ("half_span": b/2)
    [mass]
    mass_kg = 17690.0
    Ixx_kgm2 = 33895.0
    Iyy_kgm2 = 165681.0
    Izz_kgm2 = 189543.0
    Ixz_kgm2 = 2983.0
    cg_m = [0.0, 0.0, 0.0]            # body axes, relative to the reference point
    [sensors.alpha_vane]              # sensor positions, same axes and reference point
    position_m = [5.0, 0.0, 0.0]
    [channels.q]                      # channel map entries (see fdtool.channels)
    source = "/imu/angular_velocity.y"
    unit = "rad/s"
    [controls]                        # sign conventions, stated in words
    de = "trailing edge down positive"
    [flight_condition]                # nominal condition (simulation, a-priori checks)
    V_mps = 267.0
    altitude_m = 10668.0
    [aero]                            # nondimensional derivatives: a-priori / simulation truth
    Cm_alpha = -0.4
    [propulsion]
    thrust_channel = "thrust"         # canonical channel with thrust along body x, N (optional)
    [[propulsion.engines]]            # or: engines, each its own thrust channel (differential thrust)
    position_m = [-1.343, -2.990, -0.652]
    incidence_deg = 0.0               # thrust line pitched nose-up
    thrust_channel = "thrust_left"

Unknown top-level tables are kept in :attr:`AircraftConfig.extra` (the
simulator keeps its model data under ``[sim]``); unknown keys inside the known
tables are errors, so that typos do not pass silently.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ._toml import dumps_toml, load_toml
from .channels import ChannelMap
from .errors import ConfigError

#: values of ``[sensors] air_data``: which air-data sensors the aircraft has
AIR_DATA_SENSORS = ("auto", "vanes", "pitot", "none")


@dataclass(frozen=True)
class Sensor:
    """A sensor's mounting.

    Attributes
    ----------
    position_m : tuple of float
        Position in body axes (x fwd, y right, z down), m, relative to the reference point.
    delay_s : float
        Known time delay of the sensor, s (0 if unknown).
    bias : tuple of float, optional
        Known instrument bias of a three-axis sensor (``accelerometer``: ax, ay, az in
        m/s²; ``rate_gyro``: p, q, r in rad/s), subtracted from the logged signals before
        the coefficients are formed (a legacy analysis's flight-path reconstruction).
    """

    position_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    delay_s: float = 0.0
    bias: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class AircraftConfig:
    """Everything fdtool needs to know about an aircraft.

    Attributes
    ----------
    name : str
        Aircraft name.
    wing_area_m2, span_m, chord_m : float
        Reference area S (m²), span b (m) and mean aerodynamic chord c̄ (m).
    mass_kg : float
        Mass, kg.
    Ixx_kgm2, Iyy_kgm2, Izz_kgm2, Ixz_kgm2 : float
        Inertia about the CG in body axes, kg·m² (Ixz positive as in Etkin's convention,
        i.e. the product of inertia ∫xz dm).
    cg_m : tuple of float
        CG in body axes relative to the reference point, m.
    sensors : mapping of str to Sensor
        Sensor mountings (``alpha_vane``, ``beta_vane``, ``accelerometer``...).
    air_data : str
        Air-data sensors the aircraft has (``[sensors] air_data = "..."``): ``auto``
        (default: whatever the log holds), ``vanes`` (α/β vanes and pitot), ``pitot``
        (pitot, no vanes: α and β are reconstructed from inertial velocity and wind) or
        ``none`` (V too).
    channels : ChannelMap
        Channel map from log names to canonical channels.
    controls : mapping
        Control sign conventions, in words (for reports).
    flight_condition : mapping
        Nominal flight condition (``V_mps``, ``altitude_m``, ``rho_kgm3``, ``alpha_deg``...).
    aero : mapping of str to float
        Nondimensional derivatives by fdtool name (a-priori values or simulation truth).
    propulsion : mapping
        ``thrust_channel`` (canonical channel name), ``thrust_angle_deg``...
    source : str
        Where the data come from.
    extra : mapping
        Other tables of the file (``[sim]``...), kept as read.
    path : str
        File the config was read from ("" if built in code).
    moment_reference_m : tuple of float, optional
        Point the moment coefficients are taken about, body axes relative to the reference
        point (as ``cg_m``), m; None: the CG.
    rate_normalization : {"2V", "V"}
        Nondimensional rates p̂ = p l/(kV), q̂ = q c̄/(kV) with k = 2 (default) or 1.
    lateral_reference : {"span", "half_span"}
        Reference length l of Cl, Cn, p̂ and r̂: the span b (default) or b/2.
    """

    name: str
    wing_area_m2: float
    span_m: float
    chord_m: float
    mass_kg: float
    Ixx_kgm2: float
    Iyy_kgm2: float
    Izz_kgm2: float
    Ixz_kgm2: float = 0.0
    cg_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sensors: Mapping[str, Sensor] = field(default_factory=dict)
    air_data: str = "auto"
    channels: ChannelMap = field(default_factory=ChannelMap)
    controls: Mapping[str, str] = field(default_factory=dict)
    flight_condition: Mapping[str, float] = field(default_factory=dict)
    aero: Mapping[str, float] = field(default_factory=dict)
    propulsion: Mapping[str, Any] = field(default_factory=dict)
    source: str = ""
    extra: Mapping[str, Any] = field(default_factory=dict)
    path: str = ""
    moment_reference_m: tuple[float, float, float] | None = None
    rate_normalization: str = "2V"
    lateral_reference: str = "span"

    # -- derived ------------------------------------------------------------
    @property
    def inertia(self) -> np.ndarray:
        """Inertia tensor about the CG, body axes, kg·m² (3×3, with −Ixz off the diagonal)."""
        return np.array(
            [[self.Ixx_kgm2, 0.0, -self.Ixz_kgm2], [0.0, self.Iyy_kgm2, 0.0], [-self.Ixz_kgm2, 0.0, self.Izz_kgm2]]
        )

    @property
    def lateral_length_m(self) -> float:
        """Reference length of Cl, Cn, p̂, r̂, m: the span or half of it (:attr:`lateral_reference`)."""
        return self.span_m / 2.0 if self.lateral_reference == "half_span" else self.span_m

    @property
    def rate_divisor(self) -> float:
        """k of p̂ = p l/(kV), q̂ = q c̄/(kV): 2 (``"2V"``) or 1 (``"V"``)."""
        return 1.0 if self.rate_normalization == "V" else 2.0

    @property
    def moment_arm_m(self) -> np.ndarray:
        """Moment reference point relative to the CG, body axes, m (zero when it is the CG)."""
        if self.moment_reference_m is None:
            return np.zeros(3)
        return np.asarray(self.moment_reference_m, dtype=float) - np.asarray(self.cg_m, dtype=float)

    def conventions(self) -> dict[str, Any]:
        """The normalisation and reference point in force, in words and numbers (for tables and reports)."""
        k = "V" if self.rate_normalization == "V" else "2V"
        lname = "(b/2)" if self.lateral_reference == "half_span" else "b"
        return {
            "rate_normalization": f"p̂ = p·{lname}/{k}, q̂ = q·c̄/{k}, r̂ = r·{lname}/{k}",
            "lateral_reference": self.lateral_reference,
            "lateral_length_m": self.lateral_length_m,
            "chord_m": self.chord_m,
            "moment_reference": ("CG" if self.moment_reference_m is None else
                                 f"{[round(float(x), 6) for x in self.moment_arm_m]} m from the CG (body axes)"),
        }

    def sensor_position(self, name: str) -> np.ndarray:
        """Position of sensor ``name`` relative to the CG, body axes, m (zero if not configured)."""
        s = self.sensors.get(name)
        pos = np.asarray(s.position_m if s else self.cg_m, dtype=float)
        return pos - np.asarray(self.cg_m, dtype=float)

    def replace(self, **changes: Any) -> "AircraftConfig":
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    # -- I/O -------------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | Path) -> "AircraftConfig":
        """Read an aircraft config file; errors name the file and the key."""
        d = load_toml(path, "aircraft config")
        return cls.from_dict(d, where=str(path))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], where: str = "aircraft config") -> "AircraftConfig":
        """Build from the nested tables of an aircraft config."""

        def table(name: str) -> Mapping[str, Any]:
            t = d.get(name, {})
            if not isinstance(t, Mapping):
                raise ConfigError(f"{where}: [{name}] must be a table")
            return t

        def check_keys(name: str, allowed: set[str]) -> None:
            unknown = set(table(name)) - allowed
            if unknown:
                raise ConfigError(f"{where}: unknown key(s) in [{name}]: {', '.join(sorted(unknown))}")

        def num(tname: str, key: str, required: bool = True, default: float = 0.0, positive: bool = True) -> float:
            t = table(tname)
            if key not in t:
                if required:
                    raise ConfigError(f"{where}: missing {tname}.{key}")
                return default
            try:
                v = float(t[key])
            except (TypeError, ValueError, OverflowError):
                raise ConfigError(f"{where}: {tname}.{key} must be a number, got {t[key]!r}") from None
            if not np.isfinite(v) or (positive and v <= 0):
                raise ConfigError(f"{where}: {tname}.{key} must be a positive number, got {t[key]!r}")
            return v

        def vec3(v: Any, key: str, unit: str = "m") -> tuple[float, float, float]:
            try:
                arr = tuple(float(x) for x in v) if not isinstance(v, (str, bytes)) else ()
            except (TypeError, ValueError, OverflowError):
                arr = ()
            if len(arr) != 3:
                raise ConfigError(f"{where}: {key} must be a list of three numbers ({unit}), got {v!r}")
            if not all(np.isfinite(arr)):
                raise ConfigError(f"{where}: {key} must be three finite numbers ({unit}), got {v!r}")
            return arr  # type: ignore[return-value]

        def finite(tname: str, k: str, v: Any) -> float:
            try:
                x = float(v)
            except (TypeError, ValueError, OverflowError):
                raise ConfigError(f"{where}: {tname}.{k} must be a number, got {v!r}") from None
            if not np.isfinite(x):
                raise ConfigError(f"{where}: {tname}.{k} must be a finite number, got {v!r}")
            return x

        check_keys("aircraft", {"name", "source", "description"})
        check_keys("geometry", {"wing_area_m2", "span_m", "chord_m", "moment_reference_m", "rate_normalization",
                                "lateral_reference"})
        check_keys("mass", {"mass_kg", "Ixx_kgm2", "Iyy_kgm2", "Izz_kgm2", "Ixz_kgm2", "cg_m"})
        ac = table("aircraft")
        name = str(ac.get("name", Path(where).stem if where else "aircraft"))
        sensors = {}
        air_data = "auto"
        for sname, s in table("sensors").items():
            if sname == "air_data" and not isinstance(s, Mapping):
                # a string: which air-data sensors there are ([sensors] air_data = "pitot"); a table
                # [sensors.air_data] is the mounting of the air-data boom (position, delay, bias)
                if s not in AIR_DATA_SENSORS:
                    raise ConfigError(f"{where}: sensors.air_data = {s!r}: use one of {', '.join(AIR_DATA_SENSORS)}")
                air_data = str(s)
                continue
            if not isinstance(s, Mapping):
                raise ConfigError(f"{where}: [sensors.{sname}] must be a table")
            unknown = set(s) - {"position_m", "delay_s", "bias"}
            if unknown:
                raise ConfigError(f"{where}: unknown key(s) in [sensors.{sname}]: {', '.join(sorted(unknown))}")
            delay = finite(f"sensors.{sname}", "delay_s", s.get("delay_s", 0.0))
            if delay < 0:
                raise ConfigError(f"{where}: sensors.{sname}.delay_s = {delay!r} must be >= 0 s "
                                  f"(a sensor reports after the event, never before)")
            bias = vec3(s["bias"], f"sensors.{sname}.bias", "SI units") if "bias" in s else None
            sensors[sname] = Sensor(vec3(s.get("position_m", (0, 0, 0)), f"sensors.{sname}.position_m"), delay,
                                    bias)
        aero = {k: finite("aero", k, v) for k, v in table("aero").items()}
        fc = {k: finite("flight_condition", k, v) for k, v in table("flight_condition").items()}
        known = {"aircraft", "geometry", "mass", "sensors", "channels", "controls", "flight_condition", "aero", "propulsion"}
        ixx, iyy, izz = num("mass", "Ixx_kgm2"), num("mass", "Iyy_kgm2"), num("mass", "Izz_kgm2")
        ixz = num("mass", "Ixz_kgm2", required=False, positive=False)
        # the inertia tensor [[Ixx, -Ixz], [-Ixz, Izz]] (and Iyy) must be positive definite, or the
        # equations of motion divide by Ixx Izz - Ixz^2 <= 0 (a sign or unit slip in the config)
        if ixx * izz - ixz * ixz <= 0:
            raise ConfigError(f"{where}: the inertia is not positive definite: Ixx_kgm2 * Izz_kgm2 - Ixz_kgm2^2 = "
                              f"{ixx * izz - ixz * ixz:.4g} must be > 0 (check Ixz_kgm2 = {ixz:g})")
        geo = table("geometry")
        rate_norm = geo.get("rate_normalization", "2V")
        if rate_norm not in ("2V", "V"):
            raise ConfigError(f"{where}: geometry.rate_normalization = {rate_norm!r}: use \"2V\" (q c/2V) "
                              f"or \"V\" (q c/V)")
        lat_ref = geo.get("lateral_reference", "span")
        if lat_ref not in ("span", "half_span"):
            raise ConfigError(f"{where}: geometry.lateral_reference = {lat_ref!r}: use \"span\" or \"half_span\"")
        mref = (vec3(geo["moment_reference_m"], "geometry.moment_reference_m") if "moment_reference_m" in geo
                else None)
        propulsion = dict(table("propulsion"))
        if "engines" in propulsion:
            propulsion["engines"] = _engines(propulsion["engines"], where, vec3, finite)
        return cls(
            name=name,
            wing_area_m2=num("geometry", "wing_area_m2"),
            span_m=num("geometry", "span_m"),
            chord_m=num("geometry", "chord_m"),
            mass_kg=num("mass", "mass_kg"),
            Ixx_kgm2=ixx,
            Iyy_kgm2=iyy,
            Izz_kgm2=izz,
            Ixz_kgm2=ixz,
            cg_m=vec3(table("mass").get("cg_m", (0.0, 0.0, 0.0)), "mass.cg_m"),
            sensors=sensors,
            air_data=air_data,
            channels=ChannelMap.from_dict(table("channels"), where),
            controls={str(k): str(v) for k, v in table("controls").items()},
            flight_condition=fc,
            aero=aero,
            propulsion=propulsion,
            source=str(ac.get("source", "")),
            extra={k: v for k, v in d.items() if k not in known},
            path=where if where != "aircraft config" else "",
            moment_reference_m=mref,
            rate_normalization=str(rate_norm),
            lateral_reference=str(lat_ref),
        )

    def to_dict(self) -> dict[str, Any]:
        """Nested tables as in the TOML file."""
        d: dict[str, Any] = {
            "aircraft": {"name": self.name, **({"source": self.source} if self.source else {})},
            "geometry": {"wing_area_m2": self.wing_area_m2, "span_m": self.span_m, "chord_m": self.chord_m,
                         **({"moment_reference_m": list(self.moment_reference_m)}
                            if self.moment_reference_m is not None else {}),
                         **({"rate_normalization": self.rate_normalization}
                            if self.rate_normalization != "2V" else {}),
                         **({"lateral_reference": self.lateral_reference}
                            if self.lateral_reference != "span" else {})},
            "mass": {"mass_kg": self.mass_kg, "Ixx_kgm2": self.Ixx_kgm2, "Iyy_kgm2": self.Iyy_kgm2,
                     "Izz_kgm2": self.Izz_kgm2, "Ixz_kgm2": self.Ixz_kgm2, "cg_m": list(self.cg_m)},
        }
        if self.sensors or self.air_data != "auto":
            d["sensors"] = {k: {"position_m": list(s.position_m), **({"delay_s": s.delay_s} if s.delay_s else {}),
                                **({"bias": list(s.bias)} if s.bias is not None else {})}
                            for k, s in self.sensors.items()}
            if self.air_data != "auto":
                d["sensors"]["air_data"] = self.air_data
        if self.controls:
            d["controls"] = dict(self.controls)
        if self.flight_condition:
            d["flight_condition"] = dict(self.flight_condition)
        if self.aero:
            d["aero"] = dict(self.aero)
        if self.propulsion:
            d["propulsion"] = dict(self.propulsion)
        if self.channels.specs:
            d["channels"] = self.channels.to_dict()
        for k, v in self.extra.items():
            d[k] = v
        return d

    def to_toml(self) -> str:
        """The config as TOML text."""
        return dumps_toml(self.to_dict())

    def write_toml(self, path: str | Path) -> Path:
        """Write the config to ``path`` (atomically) and return the path."""
        from .atomic import atomic_write_text

        return atomic_write_text(Path(path), self.to_toml())


def _engines(v: Any, where: str, vec3: Any, finite: Any) -> list[dict[str, Any]]:
    """The ``[[propulsion.engines]]`` list, checked: position (m), incidence (deg), thrust channel."""
    if isinstance(v, Mapping) or isinstance(v, (str, bytes)) or not hasattr(v, "__iter__"):
        raise ConfigError(f"{where}: propulsion.engines must be a list of [[propulsion.engines]] tables")
    out = []
    for i, e in enumerate(v):
        key = f"propulsion.engines[{i}]"
        if not isinstance(e, Mapping):
            raise ConfigError(f"{where}: {key} must be a table with position_m, incidence_deg, thrust_channel")
        unknown = set(e) - {"name", "position_m", "incidence_deg", "thrust_channel"}
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) in {key}: {', '.join(sorted(unknown))}")
        for k in ("position_m", "thrust_channel"):
            if k not in e:
                raise ConfigError(f"{where}: missing {key}.{k}")
        out.append({"name": str(e.get("name", f"engine{i + 1}")),
                    "position_m": list(vec3(e["position_m"], f"{key}.position_m")),
                    "incidence_deg": finite(key, "incidence_deg", e.get("incidence_deg", 0.0)),
                    "thrust_channel": str(e["thrust_channel"])})
    return out


#: the reference aircraft of a source checkout (``configs/`` beside the package)
CONFIG_DIR = Path(__file__).resolve().parent.parent / "configs"


def load_aircraft(spec: "str | Path | AircraftConfig") -> AircraftConfig:
    """An :class:`AircraftConfig` from a path, a bare name, or an existing config.

    A bare name such as ``"f4"`` (no suffix, no folder, not a file) is looked up in
    the repository's ``configs/`` (source checkout or editable install) and then in
    ``./configs`` of the working directory (an installed fdtool run from a checkout).

    Raises
    ------
    ConfigError
        No such file, or no config of that name (the message lists the known ones).
    """
    if isinstance(spec, AircraftConfig):
        return spec
    p = Path(spec)
    # lexists: a link loop "exists" as a name, and is then reported as a loop, not as "not found"
    if p.suffix or os.path.lexists(p) or len(p.parts) > 1:
        return AircraftConfig.from_toml(p)
    folders = [d for d in (CONFIG_DIR, Path.cwd() / "configs") if d.is_dir()]
    for folder in folders:
        path = folder / f"{p.name}.toml"
        if path.exists():
            return AircraftConfig.from_toml(path)
    known = sorted({q.stem for d in folders for q in d.glob("*.toml")})
    raise ConfigError(f"no aircraft config {str(spec)!r} (give a path, or one of: {', '.join(known) or 'none found'})")
