"""Candidate maneuvers of a plan: shaped multisines, doublets, 3-2-1-1s and sweeps, as flyable records.

A :class:`Maneuver` is one unit of the plan: control perturbations (rad) on a
uniform time base, starting and ending at trim, with the windows the estimator
will fit (each input plus its free response, each with its own bias).  Step
inputs and sweeps take the controls in turn (simultaneous identical inputs would
be collinear); a multisine moves all controls at once on interleaved harmonics.

The multisine of a frequency-domain design has unequal harmonic amplitudes, so
its phases start from Schroeder's formula for an arbitrary power spectrum
(``φ_k = φ_1 − 2π Σ_{l<k} (k − l) P_l``, P the normalised powers) and are then
improved by the clipping iteration SIDPAC uses (the amplitudes, hence the
information, stay exactly as designed); the record is shifted to start on an
upward zero crossing, so the input switches on without a step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError


def relative_peak_factor(u: np.ndarray) -> float:
    """``(max − min) / (2√2 rms)`` of a signal (1 for a sinusoid), via :mod:`fdtool.sim.inputs`."""
    from ..sim.inputs import relative_peak_factor as rpf

    return rpf(u)


def _synth(bins: np.ndarray, amps: np.ndarray, phases: np.ndarray, n: int) -> np.ndarray:
    """``Σ_k a_k sin(2π k i / N + φ_k)``, i = 0..N−1, by an inverse real FFT."""
    S = np.zeros(n // 2 + 1, dtype=complex)
    S[bins] = (n / 2.0) * amps * np.exp(1j * (phases - np.pi / 2))
    return np.fft.irfft(S, n=n)


def schroeder_phases_shaped(amps: np.ndarray) -> np.ndarray:
    """Schroeder's low-peak phases for harmonics of amplitudes ``amps`` (any power spectrum), rad.

    ``φ_k = −2π Σ_{l<k} (k − l) P_l`` with ``P_l = a_l² / Σ a²`` (Schroeder 1970);
    equal amplitudes give his familiar ``−π k² / M`` up to a linear phase.
    """
    a = np.asarray(amps, dtype=float)
    P = a**2 / max(float(np.sum(a**2)), 1e-300)
    k = np.arange(a.size)
    phi = np.array([-2.0 * np.pi * float(np.sum((kk - k[:kk]) * P[:kk])) for kk in k])
    return np.angle(np.exp(1j * phi))


def shaped_multisine(freqs_hz: np.ndarray, amps: np.ndarray, duration_s: float, dt: float,
                     iterations: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Phases and signal of a multisine with given harmonic amplitudes, low peak factor, zero start.

    Parameters
    ----------
    freqs_hz : numpy.ndarray
        Harmonics, Hz (multiples of ``1/duration_s``).
    amps : numpy.ndarray
        Amplitude of each harmonic (rad).
    duration_s : float
        Record length T, s (a whole number of ``dt``).
    dt : float
        Sample interval, s.
    iterations : int
        Clipping iterations per clipping level.

    Returns
    -------
    (phases, signal) : numpy.ndarray
        Phases (rad) and the signal on ``arange(N) dt`` (rad).
    """
    n = int(round(duration_s / dt))
    f = np.asarray(freqs_hz, dtype=float)
    a = np.asarray(amps, dtype=float)
    if f.size == 0:
        return np.zeros(0), np.zeros(n)
    bins = np.rint(f * duration_s).astype(int)
    best_ph = schroeder_phases_shaped(a)
    best = relative_peak_factor(_synth(bins, a, best_ph, n))
    for frac in (0.75, 0.85, 0.92, 0.97):  # coarse to fine clipping levels
        ph = best_ph
        for _ in range(iterations):
            u = _synth(bins, a, ph, n)
            mid, half = 0.5 * (u.max() + u.min()), 0.5 * (u.max() - u.min())
            ph = np.angle(np.fft.rfft(np.clip(u, mid - frac * half, mid + frac * half))[bins]) + np.pi / 2
            r = relative_peak_factor(_synth(bins, a, ph, n))
            if r < best - 1e-12:
                best, best_ph = r, ph
    from ..sim.inputs.multisine import shift_to_zero_crossing

    ph = shift_to_zero_crossing(f, best_ph, duration_s, a)
    return ph, _synth(bins, a, ph, n)


@dataclass(frozen=True)
class Maneuver:
    """One unit of a plan, from trim to trim.

    Attributes
    ----------
    label : str
        For tables (``"multisine T=20 s (optimal)"``, ``"doublet 0.6 s"``).
    kind : str
        ``"multisine"``, ``"doublet"``, ``"3-2-1-1"`` or ``"sweep"``.
    controls : tuple of str
        Controls moved, in column order.
    dt : float
        Sample interval, s.
    signals : numpy.ndarray, shape (N, n_controls)
        Perturbations from trim, rad.
    windows : tuple of (int, int)
        Sample ranges the estimator fits, each with its own bias.
    inputs : tuple of (float, float, tuple of str)
        Start and end (s) of each input and the controls it moves.
    frequencies_hz : mapping
        Per control, the multisine's harmonics or the band ``[f5, f_peak, f95]`` of a step input.
    params : mapping
        Kind parameters (``T_s``, ``width_s``, ``step_s``...; SI).
    """

    label: str
    kind: str
    controls: tuple[str, ...]
    dt: float
    signals: np.ndarray
    windows: tuple[tuple[int, int], ...]
    inputs: tuple[tuple[float, float, tuple[str, ...]], ...]
    frequencies_hz: Mapping[str, np.ndarray] = field(default_factory=dict)
    params: Mapping[str, Any] = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        """Length from trim to trim, s."""
        return self.signals.shape[0] * self.dt

    @property
    def peaks(self) -> dict[str, float]:
        """Largest |perturbation| of each control, rad."""
        return {c: float(np.max(np.abs(self.signals[:, j]))) if self.signals.size else 0.0
                for j, c in enumerate(self.controls)}

    def scaled(self, factors: Mapping[str, float] | float) -> "Maneuver":
        """The same maneuver with each control's perturbation multiplied by a factor."""
        k = np.array([factors if isinstance(factors, (int, float)) else factors.get(c, 1.0) for c in self.controls],
                     dtype=float)
        return Maneuver(self.label, self.kind, self.controls, self.dt, self.signals * k, self.windows, self.inputs,
                        self.frequencies_hz, self.params)

    def repeated(self, n: int) -> tuple[np.ndarray, list[tuple[int, int]]]:
        """``n`` copies end to end: (signals, windows in samples)."""
        N = self.signals.shape[0]
        sig = np.tile(self.signals, (max(int(n), 0), 1))
        wins = [(i0 + k * N, i1 + k * N) for k in range(int(n)) for i0, i1 in self.windows]
        return sig, wins

    def input_design(self, repeats: int = 1) -> Any:
        """The maneuver (repeated) as an :class:`fdtool.sim.inputs.InputDesign` (CSV and PNG writer)."""
        from ..sim.inputs import InputDesign, InputEvent, axis_of

        sig, _ = self.repeated(repeats)
        time = np.arange(sig.shape[0]) * self.dt
        signals = {c: sig[:, j].copy() for j, c in enumerate(self.controls)}
        rpf = {}
        for j, c in enumerate(self.controls):
            active = self.signals[:, j][self.signals[:, j] != 0.0]
            rpf[c] = relative_peak_factor(active) if active.size else float("nan")
        events = []
        for k in range(int(repeats)):
            for t0, t1, chans in self.inputs:
                shift = k * self.duration_s
                events.append(InputEvent(chans, self.kind, t0 + shift, t1 + shift, axis_of(chans), dict(self.params)))
        return InputDesign(self.kind, self.controls, time, self.dt, signals, rpf, dict(self.frequencies_hz), None,
                           tuple(events))


def _samples(t: float, dt: float) -> int:
    return int(round(t / dt))


def multisine_maneuver(controls: Sequence[str], freqs: Mapping[str, np.ndarray], amps: Mapping[str, np.ndarray],
                       duration_s: float, dt: float, lead_s: float, free_s: float, label: str) -> Maneuver:
    """A multisine on every control at once: lead-in, one record of ``duration_s``, free response.

    Parameters
    ----------
    controls : sequence of str
    freqs, amps : mapping
        Per control, its harmonics (Hz) and their amplitudes (rad); a control without
        harmonics stays at trim.
    duration_s : float
        Record length T, s.
    dt : float
        Sample interval, s.
    lead_s, free_s : float
        Quiet time before and after, s.
    label : str
    """
    n_lead, n_rec, n_free = _samples(lead_s, dt), _samples(duration_s, dt), _samples(free_s, dt)
    if abs(n_rec * dt - duration_s) > 1e-9 * duration_s:
        raise ConfigError(f"multisine record {duration_s:g} s is not a whole number of dt = {dt:g} s")
    sig = np.zeros((n_lead + n_rec + n_free, len(controls)))
    moved = []
    for j, c in enumerate(controls):
        f, a = np.asarray(freqs.get(c, ())), np.asarray(amps.get(c, ()))
        if f.size and np.any(a > 0):
            _, u = shaped_multisine(f[a > 0], a[a > 0], duration_s, dt)
            sig[n_lead:n_lead + n_rec, j] = u
            moved.append(c)
    return Maneuver(label, "multisine", tuple(controls), dt, sig, ((n_lead, n_lead + n_rec + n_free),),
                    ((n_lead * dt, (n_lead + n_rec) * dt, tuple(moved)),),
                    {c: np.asarray(freqs.get(c, ()))[np.asarray(amps.get(c, ())) > 0] for c in controls},
                    {"T_s": float(duration_s)})


def _band(u: np.ndarray, dt: float) -> np.ndarray:
    """``[f5, f_peak, f95]`` (Hz): the band holding 90 % of a signal's power and its peak."""
    P = np.abs(np.fft.rfft(u, n=max(u.size, int(round(20.0 / dt))))) ** 2
    f = np.fft.rfftfreq(max(u.size, int(round(20.0 / dt))), dt)
    if P.sum() == 0:
        return np.zeros(3)
    c = np.cumsum(P) / P.sum()
    return np.array([f[int(np.searchsorted(c, 0.05))], f[int(np.argmax(P))],
                     f[min(int(np.searchsorted(c, 0.95)), f.size - 1)]])


def step_maneuver(kind: str, controls: Sequence[str], step_s: float, amplitudes: Mapping[str, float], dt: float,
                  lead_s: float, free_s: float, label: str | None = None) -> Maneuver:
    """Doublets or 3-2-1-1s on the controls in turn, each with lead-in and free response.

    Parameters
    ----------
    kind : {"doublet", "3-2-1-1"}
    controls : sequence of str
    step_s : float
        Doublet half-width or 3-2-1-1 unit step, s.
    amplitudes : mapping
        Peak perturbation per control, rad.
    dt : float
        Sample interval, s.
    lead_s, free_s : float
        Quiet time before and after each input, s.
    label : str, optional
    """
    from ..sim.inputs import doublet, three_two_one_one

    if kind not in ("doublet", "3-2-1-1"):
        raise ConfigError(f"step maneuver kind must be doublet or 3-2-1-1, got {kind!r}")
    gen, n_steps = (doublet, 2) if kind == "doublet" else (three_two_one_one, 7)
    length = n_steps * step_s
    return _in_turn(kind, controls, length, lambda t, t0, a: gen(t, t0, step_s, a), amplitudes, dt, lead_s, free_s,
                    label or f"{kind} {step_s:.2g} s", {("width_s" if kind == "doublet" else "step_s"): float(step_s)})


def sweep_maneuver(controls: Sequence[str], duration_s: float, f0_hz: float, f1_hz: float,
                   amplitudes: Mapping[str, float], dt: float, lead_s: float, free_s: float,
                   label: str | None = None) -> Maneuver:
    """Logarithmic frequency sweeps ``f0 → f1`` of ``duration_s`` on the controls in turn."""
    from ..sim.inputs import frequency_sweep

    return _in_turn("sweep", controls, duration_s,
                    lambda t, t0, a: frequency_sweep(t, t0, duration_s, f0_hz, f1_hz, a, "log"), amplitudes, dt,
                    lead_s, free_s, label or f"sweep {f0_hz:.2g}-{f1_hz:.2g} Hz, {duration_s:g} s",
                    {"T_s": float(duration_s), "f0_hz": float(f0_hz), "f1_hz": float(f1_hz)})


def _in_turn(kind: str, controls: Sequence[str], length_s: float, gen: Any, amplitudes: Mapping[str, float],
             dt: float, lead_s: float, free_s: float, label: str, params: Mapping[str, Any]) -> Maneuver:
    slot = _samples(lead_s + length_s + free_s, dt) + 1
    n_lead = _samples(lead_s, dt)
    sig = np.zeros((slot * len(controls), len(controls)))
    t = np.arange(slot) * dt
    windows, inputs, bands = [], [], {}
    for j, c in enumerate(controls):
        u = gen(t, n_lead * dt, float(amplitudes[c]))
        sig[j * slot:(j + 1) * slot, j] = u
        on = np.flatnonzero(u != 0.0)
        i0 = j * slot + n_lead
        i1 = j * slot + (int(on[-1]) + 1 if on.size else n_lead) + _samples(free_s, dt)
        windows.append((i0, min(i1, (j + 1) * slot)))
        inputs.append((i0 * dt, (j * slot + (int(on[-1]) + 1 if on.size else n_lead)) * dt, (c,)))
        bands[c] = _band(u, dt)
    return Maneuver(label, kind, tuple(controls), dt, sig, tuple(windows), tuple(inputs), bands, dict(params))
