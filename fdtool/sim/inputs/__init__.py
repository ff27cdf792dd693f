"""Excitation inputs flight-test engineers fly: doublets, 3-2-1-1s, pulses, sweeps, multisines.

Signal generators are pure functions of a time array ``t`` (s) returning a
perturbation in the unit of ``amplitude`` (rad for surfaces).  An input
*specification* (a short string, a CSV of a user sequence, or a TOML list of
events) is parsed into :class:`InputEvent` objects; :func:`build_inputs` turns
events into perturbation histories on any time base, and
:func:`events_to_maneuvers` gives the maneuver list of a truth file.

Spec strings, items separated by ``;`` (times in s, amplitudes in deg)::

    de:doublet@5,width=1,amp=2
    de:3211@20,dt=0.5,amp=2
    dr:pulse@50,width=2,amp=2
    de:sweep@55,T=20,f0=0.1,f1=2,amp=1,type=log
    de,da,dr:multisine@80,T=20,fmax=2,amp=2/2/1.5

The orthogonal multisine follows seed 001 (Morelli's SIDPAC design): the
harmonics ``k / T`` between ``fmin`` and ``fmax`` are shared out between the
axes, each axis taking every n-th harmonic (n = number of axes), with
Schroeder phases ``φ_k = φ_{k-1} - π k² / M`` per axis.  Because all
frequencies are harmonics of ``1/T``, the axes are mutually orthogonal over a
record of length ``T`` and each signal is periodic in ``T``.

The package is split by job: :mod:`.signals` (step inputs and sweeps),
:mod:`.multisine` (orthogonal multisines), :mod:`.spec` (events and spec
parsing), :mod:`.build` (perturbation histories and truth maneuvers) and
:mod:`.design` (``fdtool design-input``).  Everything public is importable
from ``fdtool.sim.inputs`` as before.
"""

from __future__ import annotations

from .build import build_inputs, events_to_maneuvers, multisine_design
from .design import InputDesign, design_input
from .multisine import (
    MultisineDesign,
    optimise_peak_factor,
    orthogonal_multisine,
    relative_peak_factor,
    schroeder_phases,
)
from .signals import doublet, frequency_sweep, pulse, three_two_one_one
from .spec import CONTROL_CHANNELS, USER_GAP_S, InputEvent, axis_of, parse_input_spec

__all__ = [
    "CONTROL_CHANNELS",
    "USER_GAP_S",
    "InputDesign",
    "InputEvent",
    "MultisineDesign",
    "axis_of",
    "build_inputs",
    "design_input",
    "doublet",
    "events_to_maneuvers",
    "frequency_sweep",
    "multisine_design",
    "optimise_peak_factor",
    "orthogonal_multisine",
    "parse_input_spec",
    "pulse",
    "relative_peak_factor",
    "schroeder_phases",
    "three_two_one_one",
]
