"""Fleet history: the blended state carried from flight to flight in a file of its own.

The file (JSON, format ``fdtool-blend``) holds the aircraft's name, the estimation method
blended, the :class:`~fdtool.changes.blending.BlendState` and one entry per flight blended
in (its id, input hash, duration and the values after it).  Each flight is a
measurement of its identified derivatives (σ from its table, no correlations: the
tables keep σ only); between flights the process noise grows the variances by the
flight time elapsed.  A flight already in the file (same id and input hash) is not
blended again, so re-running with the same results does nothing.  Writes are atomic.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from .._json import jsonable
from ..aircraft import AircraftConfig, load_aircraft
from ..errors import ConfigError, ReaderError
from ..estimation.results import is_bias_parameter
from ..io.atomic import atomic_write_text
from ..version import __version__
from .blending import BlendState, predict, prior_state, update
from .settings import ChangeSettings

FLEET_FORMAT = "fdtool-blend"
FLEET_VERSION = 1


@dataclass(frozen=True)
class FleetState:
    """The content of a fleet-history file.

    Attributes
    ----------
    aircraft : str
        Aircraft name.
    method : str
        Estimation method blended (``ee`` or ``fd``).
    state : BlendState
        Blended values (keys ``model:parameter``), time in s of flight accumulated.
    flights : tuple of dict
        ``flight_id``, ``input_sha256``, ``duration_s``, ``values`` (after the flight).
    """

    aircraft: str
    method: str
    state: BlendState
    flights: tuple[dict[str, Any], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"format": FLEET_FORMAT, "version": FLEET_VERSION, "fdtool_version": __version__,
                "aircraft": self.aircraft, "method": self.method, "state": self.state.to_dict(),
                "flights": list(self.flights)}


@dataclass(frozen=True)
class FleetUpdate:
    """What :func:`blend_results` did: the state written and the flights added or skipped."""

    path: Path
    state: FleetState
    added: tuple[str, ...]
    skipped: tuple[str, ...]


def load_fleet_state(path: str | Path) -> FleetState:
    """Read a fleet-history file.

    Raises
    ------
    ReaderError
        Unreadable, or not a fleet-history file.
    """
    p = Path(path)
    try:
        d = json.loads(p.read_text())
    except (OSError, ValueError) as e:
        raise ReaderError(f"{p}: cannot read the blended state ({e})") from None
    if not isinstance(d, dict) or d.get("format") != FLEET_FORMAT:
        raise ReaderError(f"{p}: not an fdtool blended-state file (format {FLEET_FORMAT!r})")
    if int(d.get("version", 0)) > FLEET_VERSION:
        raise ReaderError(f"{p}: blended-state version {d.get('version')} is newer than this fdtool reads")
    try:
        state = BlendState.from_dict(d["state"])
    except (KeyError, TypeError, ValueError) as e:
        raise ReaderError(f"{p}: malformed blended state ({e})") from None
    return FleetState(str(d.get("aircraft", "")), str(d.get("method", "ee")), state, tuple(d.get("flights", ())))


def _measurement(record: Any, method: str) -> tuple[list[str], np.ndarray, np.ndarray]:
    names, vals, var = [], [], []
    for row in record.parameters():
        if row["method"] != method or is_bias_parameter(row["parameter"]):
            continue
        if not (np.isfinite(row["value"]) and np.isfinite(row["stderr"]) and row["stderr"] > 0):
            continue
        names.append(f"{row['model']}:{row['parameter']}")
        vals.append(row["value"])
        var.append(row["stderr"] ** 2)
    return names, np.array(vals), np.diag(var) if var else np.zeros((0, 0))


def _prior(aircraft: AircraftConfig, names: Sequence[str], settings: ChangeSettings) -> BlendState:
    vals = {}
    for n in names:
        param = n.split(":", 1)[1]
        if param in (aircraft.aero or {}):
            vals[n] = float(aircraft.aero[param])
    return prior_state(vals, settings.prior_rel_sigma, settings.prior_abs_sigma)


def blend_results(results: Sequence[str | Path], aircraft: AircraftConfig | str | Path, out: str | Path,
                  settings: ChangeSettings | None = None, method: str = "ee") -> FleetUpdate:
    """Blend identified flights into the fleet history ``out`` (created when missing).

    Parameters
    ----------
    results : sequence of path
        Results folders written by ``identify``/``batch`` (a flight's folder or a root of them),
        blended in the order given (flights of one root in name order).
    aircraft : AircraftConfig or path
        Its ``[aero]`` values are the prior of a new history.
    out : path
        The fleet-history file (JSON).
    settings : ChangeSettings, optional
        Prior σ and process noise.
    method : str
        Which method's estimates to blend (``ee`` or ``fd``).

    Returns
    -------
    FleetUpdate

    Raises
    ------
    ReaderError
        Unreadable results or history file.
    ConfigError
        History of another aircraft or method, or a bad method.
    """
    from ..regression import load_results

    settings = settings or ChangeSettings()
    if method not in ("ee", "fd"):
        raise ConfigError(f"blend method must be 'ee' or 'fd', got {method!r}")
    ac = load_aircraft(aircraft)
    out = Path(out)
    if out.exists():
        fleet = load_fleet_state(out)
        if fleet.aircraft != ac.name:
            raise ConfigError(f"{out}: blended state of aircraft {fleet.aircraft!r}, not {ac.name!r}")
        if fleet.method != method:
            raise ConfigError(f"{out}: blended state of method {fleet.method!r}, not {method!r}")
    else:
        fleet = FleetState(ac.name, method, BlendState(), ())
    records = load_results(results)
    seen = {(f.get("flight_id"), f.get("input_sha256")) for f in fleet.flights}
    state, flights = fleet.state, list(fleet.flights)
    added, skipped = [], []
    for rec in records:
        key = (rec.flight_id, str(rec.outcome.get("input_sha256", "")))
        if key in seen or rec.outcome.get("status") == "failed":
            skipped.append(rec.flight_id)
            continue
        names, z, R = _measurement(rec, method)
        if not names:
            skipped.append(rec.flight_id)
            continue
        if not state.names:
            state = _prior(ac, names, settings)
        duration = float((rec.outcome.get("summary") or {}).get("duration_s", 0.0) or 0.0)
        state = predict(state, state.time_s + duration, settings.q_rel, settings.q_floor)
        state = update(state, names, z, R)
        flights.append({"flight_id": rec.flight_id, "input_sha256": key[1], "duration_s": duration,
                        "values": {n: [float(v), float(s)] for n, v, s in
                                   zip(state.names, state.values, state.stderr())}})
        seen.add(key)
        added.append(rec.flight_id)
    new = FleetState(ac.name, method, state, tuple(flights))
    if added or not out.exists():
        atomic_write_text(out, json.dumps(jsonable(new.to_dict()), indent=1) + "\n")
    return FleetUpdate(out, new, tuple(added), tuple(skipped))
