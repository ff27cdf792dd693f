"""Perturbation histories from input events, and the maneuver list of a truth file.

One job: evaluate parsed :class:`~fdtool.sim.inputs.spec.InputEvent` objects on
a simulation time base (:func:`build_inputs`) and list them as truth-file
maneuvers (:func:`events_to_maneuvers`).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from ...errors import ConfigError
from .multisine import MultisineDesign, orthogonal_multisine
from .signals import _as_time, doublet, frequency_sweep, pulse, three_two_one_one
from .spec import InputEvent

def _design_dt(event: InputEvent) -> float:
    """Sample interval of a spec multisine's design grid: 50 samples per period of the top harmonic.

    It depends on the event only (not on the simulation's time base), so a spec
    gives the same signal at any simulation rate; the peak is then found to
    about 0.2 % and the signal itself is evaluated analytically.
    """
    T = event.params["duration_s"]
    return T / max(64, math.ceil(50.0 * event.params["f_max_hz"] * T - 1e-9))


def multisine_design(event: InputEvent, dt: float) -> MultisineDesign:
    """The :class:`MultisineDesign` of a multisine event, sampled at ``dt`` (s)."""
    if event.kind != "multisine":
        raise ConfigError(f"event on {','.join(event.channels)} at {event.t_start:g} s is not a multisine")
    p = event.params
    return orthogonal_multisine(event.channels, p["duration_s"], dt, f_base_hz=p.get("f_base_hz"),
                                f_max_hz=p["f_max_hz"], amplitudes=p["amplitude"], f_min_hz=p.get("f_min_hz"))


def build_inputs(events: Sequence[InputEvent], t: np.ndarray) -> dict[str, np.ndarray]:
    """Perturbation histories of the control channels driven by ``events``.

    Parameters
    ----------
    events : sequence of InputEvent
        From :func:`parse_input_spec`.
    t : numpy.ndarray
        Time base, s.

    Returns
    -------
    dict of str to numpy.ndarray
        Perturbation per canonical channel (rad; throttle fraction), events on the
        same channel added.  User sequences are linearly interpolated and zero
        outside their span.
    """
    tt = _as_time(t)
    out: dict[str, np.ndarray] = {}

    def add(ch: str, u: np.ndarray) -> None:
        out[ch] = out[ch] + u if ch in out else u.copy()

    for ev in events:
        p = ev.params
        amp = p.get("amplitude")
        amps = amp if isinstance(amp, tuple) else (amp,) * len(ev.channels)
        if ev.kind == "multisine":
            design = multisine_design(ev, _design_dt(ev))
            for ch in ev.channels:
                add(ch, design.evaluate(ch, tt, ev.t_start))
            continue
        for ch, a in zip(ev.channels, amps):
            if ev.kind == "doublet":
                u = doublet(tt, ev.t_start, p["width_s"], a)
            elif ev.kind == "3-2-1-1":
                u = three_two_one_one(tt, ev.t_start, p["dt_s"], a)
            elif ev.kind == "pulse":
                u = pulse(tt, ev.t_start, p["width_s"], a)
            elif ev.kind == "sweep":
                u = frequency_sweep(tt, ev.t_start, p["duration_s"], p["f0_hz"], p["f1_hz"], a, p.get("sweep", "linear"))
            elif ev.kind == "user":
                ts, vs = p["time"], p["values"][ch]
                u = np.where((tt >= ts[0]) & (tt <= ts[-1]), np.interp(tt, ts, vs), 0.0)
            else:
                raise ConfigError(f"unknown input kind {ev.kind!r} on {ch}")
            add(ch, u)
    return out


def events_to_maneuvers(events: Sequence[InputEvent]) -> list[dict[str, Any]]:
    """The ``maneuvers`` list of a truth file.

    Returns
    -------
    list of dict
        ``{"t_start", "t_end", "axis", "kind", "channels"}`` per event (s), in time order.
    """
    return [
        {"t_start": float(e.t_start), "t_end": float(e.t_end), "axis": e.axis, "kind": e.kind,
         "channels": list(e.channels)}
        for e in sorted(events, key=lambda e: (e.t_start, e.channels))
    ]
