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
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..channels import CANONICAL
from ..errors import ConfigError

_DEG = math.pi / 180.0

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
CONTROL_CHANNELS = ("de", "da", "dr", "de_left", "de_right", "da_left", "da_right", "df", "throttle")
_LONGITUDINAL = {"de", "throttle", "de_left", "de_right"}
_LATERAL = {"da", "dr", "da_left", "da_right"}
# axis role used to share out multisine harmonics as in seed 001: roll first, then pitch, then yaw
_ROLE = {"da": 0, "da_left": 0, "da_right": 0, "de": 1, "de_left": 1, "de_right": 1, "dr": 2}


# --------------------------------------------------------------------------
# signal generators
# --------------------------------------------------------------------------
def _as_time(t: np.ndarray) -> np.ndarray:
    tt = np.asarray(t, dtype=np.float64)
    if tt.ndim != 1:
        raise ConfigError(f"input time array must be 1-D, got shape {tt.shape}")
    return tt


def _check_positive(name: str, value: float) -> float:
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ConfigError(f"input {name} must be a positive number, got {value!r}")
    return v


def _steps(t: np.ndarray, t_start: float, widths: Sequence[float], levels: Sequence[float]) -> np.ndarray:
    """Piecewise-constant signal: ``levels[i]`` on ``[edge_i, edge_i+1)`` from ``t_start``.

    Half-open intervals make every sample belong to exactly one step, so the
    levels are exact and the switch times are at the sample at or after each edge.
    """
    u = np.zeros_like(t)
    edge = float(t_start)
    for w, lev in zip(widths, levels):
        m = (t >= edge) & (t < edge + w)
        u[m] = lev
        edge += w
    return u


def doublet(t: np.ndarray, t_start: float, width_s: float, amplitude: float) -> np.ndarray:
    """Doublet: ``+amplitude`` for ``width_s``, then ``-amplitude`` for ``width_s``.

    Parameters
    ----------
    t : numpy.ndarray
        Time, s.
    t_start : float
        Start of the doublet, s.
    width_s : float
        Duration of each half, s (total ``2 * width_s``).
    amplitude : float
        Level of the first half (rad for a surface); the second is its negative.

    Returns
    -------
    numpy.ndarray
        Perturbation, same unit as ``amplitude``; zero outside ``[t_start, t_start + 2 width_s)``.
    """
    tt = _as_time(t)
    w = _check_positive("doublet width", width_s)
    return _steps(tt, t_start, (w, w), (amplitude, -amplitude))


def three_two_one_one(t: np.ndarray, t_start: float, dt_s: float, amplitude: float) -> np.ndarray:
    """3-2-1-1: alternating steps of 3, 2, 1 and 1 units ``dt_s``, starting positive.

    Parameters
    ----------
    t : numpy.ndarray
        Time, s.
    t_start : float
        Start, s.
    dt_s : float
        Unit step duration, s (total ``7 * dt_s``).
    amplitude : float
        Step level (rad for a surface): ``+A, -A, +A, -A``.

    Returns
    -------
    numpy.ndarray
        Perturbation, same unit as ``amplitude``.
    """
    tt = _as_time(t)
    d = _check_positive("3-2-1-1 dt", dt_s)
    return _steps(tt, t_start, (3 * d, 2 * d, d, d), (amplitude, -amplitude, amplitude, -amplitude))


def pulse(t: np.ndarray, t_start: float, width_s: float, amplitude: float) -> np.ndarray:
    """Rectangular pulse of ``amplitude`` for ``width_s`` from ``t_start``.

    Parameters
    ----------
    t : numpy.ndarray
        Time, s.
    t_start, width_s : float
        Start and duration, s.
    amplitude : float
        Level (rad for a surface).

    Returns
    -------
    numpy.ndarray
        Perturbation, same unit as ``amplitude``.
    """
    tt = _as_time(t)
    w = _check_positive("pulse width", width_s)
    return _steps(tt, t_start, (w,), (amplitude,))


def frequency_sweep(
    t: np.ndarray,
    t_start: float,
    duration_s: float,
    f0_hz: float,
    f1_hz: float,
    amplitude: float,
    kind: str = "linear",
) -> np.ndarray:
    """Constant-amplitude frequency sweep (chirp) from ``f0_hz`` to ``f1_hz``.

    The instantaneous frequency rises linearly (``kind="linear"``) or
    exponentially (``kind="log"``) in time; the signal starts at zero (sine).

    Parameters
    ----------
    t : numpy.ndarray
        Time, s.
    t_start, duration_s : float
        Start and length of the sweep, s.
    f0_hz, f1_hz : float
        Start and end frequency, Hz (positive).
    amplitude : float
        Amplitude (rad for a surface).
    kind : {"linear", "log"}
        Frequency law.

    Returns
    -------
    numpy.ndarray
        Perturbation, zero outside ``[t_start, t_start + duration_s)``.
    """
    tt = _as_time(t)
    T = _check_positive("sweep duration", duration_s)
    f0 = _check_positive("sweep f0", f0_hz)
    f1 = _check_positive("sweep f1", f1_hz)
    tau = tt - float(t_start)
    m = (tau >= 0) & (tau < T)
    x = tau[m]
    if kind == "linear":
        phase = 2 * np.pi * (f0 * x + 0.5 * (f1 - f0) * x**2 / T)
    elif kind == "log":
        if f1 == f0:
            phase = 2 * np.pi * f0 * x
        else:
            k = math.log(f1 / f0) / T
            phase = 2 * np.pi * f0 * (np.expm1(k * x)) / k
    else:
        raise ConfigError(f"sweep kind must be 'linear' or 'log', got {kind!r}")
    u = np.zeros_like(tt)
    u[m] = amplitude * np.sin(phase)
    return u


# --------------------------------------------------------------------------
# orthogonal multisines (seed 001)
# --------------------------------------------------------------------------
def relative_peak_factor(u: np.ndarray) -> float:
    """Relative peak factor ``(max - min) / (2 √2 rms)``: 1 for a single sinusoid.

    Parameters
    ----------
    u : numpy.ndarray
        Signal (any unit).

    Returns
    -------
    float
        RPF (dimensionless); ``nan`` for a zero signal.
    """
    x = np.asarray(u, dtype=np.float64)
    rms = float(np.sqrt(np.mean(x**2))) if x.size else 0.0
    if rms == 0.0:
        return float("nan")
    return float((x.max() - x.min()) / (2.0 * math.sqrt(2.0) * rms))


def schroeder_phases(m: int, recursive: bool = False) -> np.ndarray:
    """Schroeder phases for ``M`` equal-amplitude harmonics, rad, wrapped to ``(-π, π]``.

    Parameters
    ----------
    m : int
        Number of harmonics M of the axis.
    recursive : bool
        ``False`` (default): Schroeder's closed form ``φ_k = φ_1 - π k² / M``
        with ``φ_1 = -π / M`` (a quadratic phase: the signal is a sweep-like sum
        with a low peak factor).  ``True``: the OCR'd text of seed 001 Eq. 9
        read literally as a recursion ``φ_k = φ_{k-1} - π k² / M``, which makes
        the phase cubic in ``k`` and the peak factor larger (1.5–2.4 measured);
        kept only to reproduce that reading.

    Returns
    -------
    numpy.ndarray
        ``M`` phases, rad.
    """
    k = np.arange(1, m + 1, dtype=np.float64)
    phi = -np.cumsum(np.pi * k**2 / m) if recursive else -np.pi * k**2 / m
    return np.angle(np.exp(1j * phi))


def _synth(bins: np.ndarray, phases: np.ndarray, n: int) -> np.ndarray:
    """``Σ sin(2π k i / N + φ_k)`` for i = 0..N-1 by an inverse FFT (unit amplitudes)."""
    S = np.zeros(n // 2 + 1, dtype=complex)
    # sin(x + φ) = cos(x + φ - π/2); a cosine of phase θ at bin k has rfft (N/2) e^{iθ}
    S[bins] = (n / 2.0) * np.exp(1j * (phases - np.pi / 2))
    return np.fft.irfft(S, n=n)


def optimise_peak_factor(bins: np.ndarray, phases: np.ndarray, n: int, iterations: int = 100) -> np.ndarray:
    """Lower the relative peak factor of a multisine by iterative clipping.

    The classic crest-factor iteration (as SIDPAC's phase optimisation that seed
    001 used): clip the signal's peaks, take the phases of the clipped signal's
    Fourier coefficients at the designed harmonics, rebuild the signal with the
    designed amplitudes, and keep the best phases.  Only the phases change, so
    the frequencies (and therefore the orthogonality between axes) and the
    power per harmonic are exactly as designed.  Deterministic.

    Parameters
    ----------
    bins : numpy.ndarray
        Harmonic numbers (FFT bins over the record), int.
    phases : numpy.ndarray
        Starting phases, rad (Schroeder phases).
    n : int
        Samples in the record.
    iterations : int
        Iterations per clipping level.

    Returns
    -------
    numpy.ndarray
        Phases, rad, with the lowest peak factor found.
    """
    best_ph = np.asarray(phases, dtype=np.float64)
    best = relative_peak_factor(_synth(bins, best_ph, n))
    for frac in (0.7, 0.8, 0.85, 0.9, 0.95, 0.98):  # coarse to fine clipping levels
        ph = best_ph
        for _ in range(iterations):
            u = _synth(bins, ph, n)
            mid, half = 0.5 * (u.max() + u.min()), 0.5 * (u.max() - u.min())
            uc = np.clip(u, mid - frac * half, mid + frac * half)
            ph = np.angle(np.fft.rfft(uc)[bins]) + np.pi / 2
            r = relative_peak_factor(_synth(bins, ph, n))
            if r < best - 1e-12:
                best, best_ph = r, ph
    return np.angle(np.exp(1j * best_ph))


def _shift_to_zero_crossing(f: np.ndarray, ph: np.ndarray, T: float) -> np.ndarray:
    """Phases of the same periodic signal shifted in time to start at an upward zero crossing.

    Of the upward crossings in one period the steepest is taken (a well-conditioned
    root), refined by Newton's method on the analytic sum ``Σ sin(2π f_k τ + φ_k)``;
    the shift τ becomes the phase change ``2π f_k τ`` of each harmonic.
    """
    n = max(64, int(40 * f.max() * T))  # dense enough to see every crossing
    tau = np.arange(n) * (T / n)
    u = np.sin(2 * np.pi * np.outer(tau, f) + ph).sum(axis=1)
    up = np.flatnonzero((u[:-1] < 0) & (u[1:] >= 0))
    if up.size == 0:
        return ph
    slope = u[up + 1] - u[up]
    i = int(up[np.argmax(slope)])
    x = tau[i] + (T / n) * (-u[i]) / (u[i + 1] - u[i])
    for _ in range(20):
        arg = 2 * np.pi * f * x + ph
        val, der = float(np.sin(arg).sum()), float((2 * np.pi * f * np.cos(arg)).sum())
        if der == 0.0:
            break
        step = val / der
        x -= step
        if abs(step) < 1e-15 * T:
            break
    return np.angle(np.exp(1j * (ph + 2 * np.pi * f * x)))


@dataclass(frozen=True)
class MultisineDesign:
    """An orthogonal multisine design.

    Attributes
    ----------
    axes : tuple of str
        Channel names, in the order given by the caller.
    duration_s : float
        Record length T, s (the signals are periodic in T).
    dt : float
        Sample interval of :attr:`time`, s.
    f_base_hz : float
        Frequency spacing of the harmonics, Hz (``1/T`` by default).
    time : numpy.ndarray
        ``arange(N) * dt``, s, with ``N dt = T``.
    signals : dict of str to numpy.ndarray
        The signal of each axis on :attr:`time`, unit of the amplitudes (rad).
    frequencies_hz : dict of str to numpy.ndarray
        The harmonics of each axis, Hz.
    harmonics : dict of str to numpy.ndarray
        The same as integer multiples of ``f_base_hz``.
    phases : dict of str to numpy.ndarray
        Phase of each harmonic, rad.
    component_amplitudes : dict of str to numpy.ndarray
        Amplitude of each sinusoid (equal within an axis, scaled so that the
        axis peak ``max |u|`` equals the requested amplitude).
    amplitudes : dict of str to float
        Requested peak amplitude of each axis.
    rpf : dict of str to float
        Relative peak factor of each axis on :attr:`time`.
    """

    axes: tuple[str, ...]
    duration_s: float
    dt: float
    f_base_hz: float
    time: np.ndarray
    signals: Mapping[str, np.ndarray]
    frequencies_hz: Mapping[str, np.ndarray]
    harmonics: Mapping[str, np.ndarray]
    phases: Mapping[str, np.ndarray]
    component_amplitudes: Mapping[str, np.ndarray]
    amplitudes: Mapping[str, float]
    rpf: Mapping[str, float]

    def orthogonality(self) -> np.ndarray:
        """Normalised inner products ``<u_i, u_j> / (|u_i| |u_j|)`` over the record.

        Returns
        -------
        numpy.ndarray
            ``(n_axes, n_axes)`` matrix, ≈ identity (off-diagonal ~1e-15) for a
            record of whole periods.
        """
        U = np.vstack([self.signals[a] for a in self.axes])
        norms = np.linalg.norm(U, axis=1)
        norms[norms == 0] = 1.0
        return (U @ U.T) / np.outer(norms, norms)

    def evaluate(self, channel: str, t: np.ndarray, t_start: float = 0.0) -> np.ndarray:
        """The signal of ``channel`` at arbitrary times (analytic sum of sines).

        Parameters
        ----------
        channel : str
            One of :attr:`axes`.
        t : numpy.ndarray
            Time, s.
        t_start : float
            Time at which the record starts, s; zero outside ``[t_start, t_start + T)``.

        Returns
        -------
        numpy.ndarray
            Perturbation, unit of the amplitudes.
        """
        if channel not in self.signals:
            raise ConfigError(f"multisine has no axis {channel!r} (axes: {', '.join(self.axes)})")
        tt = _as_time(t)
        tau = tt - float(t_start)
        m = (tau >= 0) & (tau < self.duration_s - 1e-9 * self.duration_s)
        f = self.frequencies_hz[channel]
        A = self.component_amplitudes[channel]
        ph = self.phases[channel]
        u = np.zeros_like(tt)
        if f.size:
            u[m] = np.sin(2 * np.pi * np.outer(tau[m], f) + ph) @ A
        return u

    def power_fractions(self) -> dict[str, float]:
        """Fraction of each axis' power (FFT of the record) that sits at its designed harmonics.

        Returns
        -------
        dict of str to float
            1.0 up to rounding when all power is at the design frequencies.
        """
        out = {}
        for a in self.axes:
            X = np.fft.rfft(self.signals[a])
            P = np.abs(X) ** 2
            tot = P.sum()
            out[a] = float(P[self.harmonics[a]].sum() / tot) if tot > 0 else float("nan")
        return out

    def summary(self) -> str:
        """Lines ``axis: RPF, frequencies`` for printing."""
        lines = []
        for a in self.axes:
            f = self.frequencies_hz[a]
            lines.append(
                f"{a}: RPF {self.rpf[a]:.3f}, {f.size} harmonics {f[0]:.3g}-{f[-1]:.3g} Hz: "
                + ", ".join(f"{x:.3g}" for x in f)
            )
        return "\n".join(lines)


def orthogonal_multisine(
    axes: Sequence[str],
    duration_s: float,
    dt: float,
    f_base_hz: float | None = None,
    f_max_hz: float = 2.0,
    amplitudes: float | Sequence[float] = 1.0,
    phases: str | Mapping[str, Sequence[float]] = "schroeder",
    f_min_hz: float | None = None,
    order: str = "role",
    optimise: bool = True,
    zero_start: bool = True,
) -> MultisineDesign:
    """Orthogonal multisines for several axes (seed 001, SIDPAC's design).

    The harmonics ``k f_base`` in ``[f_min, f_max]`` are shared out between the
    ``n`` axes, axis ``i`` taking harmonics ``i, i + n, i + 2n, …`` of the band.
    With ``order="role"`` the roll surfaces take the first share, pitch the
    second and yaw the third (seed 001: for 3 axes on 0.1 Hz harmonics over
    0.2–3 Hz, roll 0.2, 0.5, …; pitch 0.3, 0.6, …; yaw 0.4, 0.7, …); other
    channels follow in the order given.  Each axis gets equal component
    amplitudes, Schroeder phases, and is scaled so that ``max |u|`` equals
    its amplitude.

    Parameters
    ----------
    axes : sequence of str
        Channel names (``de``, ``da``, ``dr``, ...), unique.
    duration_s : float
        Record length T, s; must be a whole number of ``dt``.
    dt : float
        Sample interval, s.
    f_base_hz : float, optional
        Harmonic spacing, Hz; ``1/T`` by default.  ``T f_base`` must be an integer
        so that the record holds whole periods (orthogonality).
    f_max_hz : float
        Highest frequency, Hz (below the Nyquist frequency ``1/(2 dt)``).
    amplitudes : float or sequence of float
        Peak amplitude per axis (same order as ``axes``), rad for surfaces.
    phases : {"schroeder", "schroeder-recursive"} or mapping of axis to phases
        Schroeder phases (default; see :func:`schroeder_phases`), or explicit
        phases (rad) per axis.
    f_min_hz : float, optional
        Lowest frequency, Hz; ``2 f_base`` by default (seed 001 starts at the
        second 0.1 Hz harmonic, which keeps a whole-record cycle of drift out).
    order : {"role", "given"}
        How the axes are ranked for sharing out harmonics.
    optimise : bool
        Start from the Schroeder phases and lower the peak factor with
        :func:`optimise_peak_factor` (seed 001 used phase-optimised multisines:
        RPF about 1.0–1.2 instead of about 1.3 for plain Schroeder phases).
        Ignored for explicit phases.
    zero_start : bool
        Shift each axis in time (a phase change ``2π f_k τ`` per harmonic; the
        signal is periodic, so frequencies, amplitudes, peak factor and
        orthogonality are unchanged) so that it starts at zero on an upward
        zero crossing, as SIDPAC does: no step when the input is switched on.

    Returns
    -------
    MultisineDesign

    Raises
    ------
    ConfigError
        For inconsistent durations, bands or amplitudes (message names the setting).
    """
    axes_t = tuple(str(a) for a in axes)
    if not axes_t:
        raise ConfigError("multisine: at least one axis is needed")
    if len(set(axes_t)) != len(axes_t):
        raise ConfigError(f"multisine: axes repeat: {', '.join(axes_t)}")
    T = _check_positive("multisine duration_s", duration_s)
    dt_ = _check_positive("multisine dt", dt)
    n = int(round(T / dt_))
    if abs(n * dt_ - T) > 1e-9 * T:
        raise ConfigError(f"multisine: duration {T:g} s is not a whole number of dt = {dt_:g} s")
    fb = 1.0 / T if f_base_hz is None else _check_positive("multisine f_base_hz", f_base_hz)
    periods = T * fb
    if abs(periods - round(periods)) > 1e-6:
        raise ConfigError(
            f"multisine: T * f_base = {periods:g} is not an integer; the axes would not be orthogonal over the record"
        )
    fmax = _check_positive("multisine f_max_hz", f_max_hz)
    fmin = 2.0 * fb if f_min_hz is None else _check_positive("multisine f_min_hz", f_min_hz)
    if fmax >= 0.5 / dt_:
        raise ConfigError(f"multisine: f_max {fmax:g} Hz is not below the Nyquist frequency {0.5 / dt_:g} Hz")
    k_lo = int(math.ceil(fmin / fb - 1e-9))
    k_hi = int(math.floor(fmax / fb + 1e-9))
    ks = np.arange(max(k_lo, 1), k_hi + 1)
    na = len(axes_t)
    if ks.size < na:
        raise ConfigError(
            f"multisine: band {fmin:g}-{fmax:g} Hz holds {ks.size} harmonic(s) of {fb:g} Hz, fewer than the {na} axes; "
            "lengthen T or widen the band"
        )
    amps = np.atleast_1d(np.asarray(amplitudes, dtype=np.float64))
    if amps.size == 1:
        amps = np.repeat(amps, na)
    if amps.size != na or not np.all(np.isfinite(amps)):
        raise ConfigError(f"multisine: {amps.size} amplitude(s) given for {na} axes ({', '.join(axes_t)})")
    if order == "role":
        ranked = sorted(range(na), key=lambda i: (_ROLE.get(axes_t[i], 3), i))
    elif order == "given":
        ranked = list(range(na))
    else:
        raise ConfigError(f"multisine: order must be 'role' or 'given', got {order!r}")
    time = np.arange(n) * dt_
    signals, freqs, harms, phs, camps, amp_map, rpf = {}, {}, {}, {}, {}, {}, {}
    for share, i in enumerate(ranked):
        a = axes_t[i]
        k = ks[share::na]
        m = k.size
        if isinstance(phases, str):
            if phases not in ("schroeder", "schroeder-recursive"):
                raise ConfigError(
                    f"multisine: phases must be 'schroeder', 'schroeder-recursive' or a mapping, got {phases!r}"
                )
            ph = schroeder_phases(m, recursive=phases == "schroeder-recursive")
            if optimise:
                ph = optimise_peak_factor(np.rint(k * fb * T).astype(int), ph, n)
        else:
            if a not in phases:
                raise ConfigError(f"multisine: no phases given for axis {a!r}")
            ph = np.asarray(phases[a], dtype=np.float64)
            if ph.shape != (m,):
                raise ConfigError(f"multisine: axis {a!r} needs {m} phases, got {ph.size}")
        f = k * fb
        if zero_start:
            ph = _shift_to_zero_crossing(f, ph, T)
        unit = np.sin(2 * np.pi * np.outer(time, f) + ph).sum(axis=1)
        peak = float(np.max(np.abs(unit)))
        comp = np.full(m, amps[i] / peak if peak > 0 else 0.0)
        u = unit * comp[0]
        signals[a] = u
        freqs[a] = f
        harms[a] = np.rint(f * T).astype(int)  # FFT bin of each harmonic over the record
        phs[a] = ph
        camps[a] = comp
        amp_map[a] = float(amps[i])
        rpf[a] = relative_peak_factor(u)
    return MultisineDesign(
        axes=axes_t, duration_s=T, dt=dt_, f_base_hz=fb, time=time, signals=signals,
        frequencies_hz=freqs, harmonics=harms, phases=phs, component_amplitudes=camps,
        amplitudes=amp_map, rpf=rpf,
    )


# --------------------------------------------------------------------------
# events and specs
# --------------------------------------------------------------------------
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

    from ..units import parse_unit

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
    from .._toml import load_toml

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


# --------------------------------------------------------------------------
# input design for `fdtool design-input`
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class InputDesign:
    """A designed input record for one or more axes (what ``fdtool design-input`` writes).

    Attributes
    ----------
    kind : str
        ``"multisine"``, ``"sweep"``, ``"doublet"`` or ``"3-2-1-1"``.
    axes : tuple of str
        Control channels.
    time : numpy.ndarray
        Time, s, from 0 with step :attr:`dt`.
    dt : float
        Sample interval, s.
    signals : dict of str to numpy.ndarray
        Perturbation per axis, rad (throttle: fraction).
    rpf : dict of str to float
        Relative peak factor per axis over its own excitation.
    frequencies_hz : dict of str to numpy.ndarray
        Multisine: the harmonics of each axis.  Other kinds: ``[f_low, f_peak, f_high]``,
        the band holding 90 % of the axis' power (5 % to 95 % of the cumulative
        spectrum) and the frequency of its spectral peak.
    multisine : MultisineDesign or None
        The multisine design (``kind == "multisine"``).
    events : tuple of InputEvent
        The inputs as events (one per axis, or one multisine event).
    """

    kind: str
    axes: tuple[str, ...]
    time: np.ndarray
    dt: float
    signals: Mapping[str, np.ndarray]
    rpf: Mapping[str, float]
    frequencies_hz: Mapping[str, np.ndarray]
    multisine: MultisineDesign | None
    events: tuple[InputEvent, ...]

    def summary(self) -> str:
        """Peak factor and frequency content per axis, one line each."""
        lines = []
        for a in self.axes:
            f = self.frequencies_hz[a]
            peak = float(np.max(np.abs(self.signals[a]))) * (1.0 if a in _NOT_ANGLE else 180.0 / math.pi)
            unit = "" if a in _NOT_ANGLE else " deg"
            if self.kind == "multisine":
                content = f"{f.size} harmonics {f[0]:.3g}-{f[-1]:.3g} Hz: " + ", ".join(f"{x:.3g}" for x in f)
            else:
                content = f"90 % of power in {f[0]:.3g}-{f[2]:.3g} Hz, peak at {f[1]:.3g} Hz"
            lines.append(f"{a}: RPF {self.rpf[a]:.3f}, peak {peak:.3g}{unit}, {content}")
        if self.multisine is not None:
            O = self.multisine.orthogonality()
            off = float(np.max(np.abs(O - np.eye(O.shape[0])))) if O.size else 0.0
            lines.append(f"orthogonality: max |normalised inner product| between axes {off:.1e}")
        return "\n".join(lines)

    def to_csv_text(self) -> str:
        """CSV with ``time [s]`` and one column per axis in deg (throttle in fraction ``[1]``)."""
        cols = ["time [s]"] + [f"{a} [1]" if a in _NOT_ANGLE else f"{a} [deg]" for a in self.axes]
        data = np.column_stack([self.time] + [
            self.signals[a] * (1.0 if a in _NOT_ANGLE else 180.0 / math.pi) for a in self.axes
        ])
        rows = [",".join(cols)]
        rows += [",".join(f"{x:.12g}" for x in row) for row in data]
        return "\n".join(rows) + "\n"

    def write(self, path: str | Path, overwrite: bool = False, plot: bool = True) -> tuple[Path, Path | None]:
        """Write the CSV and, beside it, a PNG of the signals and their spectra.

        Parameters
        ----------
        path : str or Path
            CSV path; the plot goes to the same stem with ``.png``.
        overwrite : bool
            Replace existing files; otherwise an existing output is an error.
        plot : bool
            Also write the PNG.

        Returns
        -------
        (Path, Path or None)
            The CSV and PNG paths.

        Raises
        ------
        ConfigError
            When an output exists and ``overwrite`` is false.
        """
        from ..io.atomic import atomic_path, atomic_write_text

        csv_path = Path(path)
        png_path = csv_path.with_suffix(".png") if plot else None
        for p in (csv_path, png_path):
            if p is not None and p.exists() and not overwrite:
                raise ConfigError(f"{p} exists; use --overwrite to replace it")
            if p is not None and p.is_dir():
                raise ConfigError(f"output path is a directory: {p}")
        if png_path is not None:
            from ..plotting.inputs import plot_inputs

            fig = plot_inputs(self)
            try:
                with atomic_path(png_path) as tmp:
                    fig.savefig(tmp, format="png", dpi=110)
            finally:
                import matplotlib.pyplot as plt

                plt.close(fig)
        atomic_write_text(csv_path, self.to_csv_text())
        return csv_path, png_path


def _band(u: np.ndarray, dt: float) -> np.ndarray:
    """``[f5, f_peak, f95]`` (Hz) of the power spectrum of ``u``."""
    P = np.abs(np.fft.rfft(u)) ** 2
    f = np.fft.rfftfreq(u.size, dt)
    if P.sum() == 0:
        return np.array([0.0, 0.0, 0.0])
    c = np.cumsum(P) / P.sum()
    lo = f[int(np.searchsorted(c, 0.05))]
    hi = f[min(int(np.searchsorted(c, 0.95)), f.size - 1)]
    return np.array([float(lo), float(f[int(np.argmax(P))]), float(hi)])


def design_input(
    axes: Sequence[str],
    duration_s: float,
    f_max_hz: float,
    f_min_hz: float | None = None,
    amplitudes: float | Sequence[float] = 1.0 * _DEG,
    kind: str = "multisine",
    dt: float = 0.02,
    width_s: float | None = None,
    step_s: float | None = None,
    sweep: str = "linear",
) -> InputDesign:
    """Design an input record for ``fdtool design-input``.

    A multisine excites all axes at once over ``duration_s`` (orthogonal
    harmonics, see :func:`orthogonal_multisine`).  Sweeps, doublets and
    3-2-1-1s excite the axes one after another, each in its own window of
    ``duration_s`` (simultaneous identical inputs would be collinear): a
    sweep from ``f_min`` to ``f_max`` over the window, or a doublet / 3-2-1-1
    one second into the window followed by free response.

    Parameters
    ----------
    axes : sequence of str
        Control channels (``de``, ``da``, ``dr``, ...).
    duration_s : float
        Multisine record length, or window per axis, s.
    f_max_hz : float
        Highest frequency, Hz.
    f_min_hz : float, optional
        Lowest frequency, Hz (multisine: ``2/T`` by default; sweep: ``f_max / 20``).
    amplitudes : float or sequence of float
        Peak amplitude per axis, rad (throttle: fraction).
    kind : {"multisine", "sweep", "doublet", "3211"}
        Input type.
    dt : float
        Sample interval, s.
    width_s : float, optional
        Doublet half-width, s; by default ``2.3 / ω_c`` (see Notes).
    step_s : float, optional
        3-2-1-1 unit step, s; by default ``1.6 / ω_c`` (see Notes).
    sweep : {"linear", "log"}
        Sweep law.

    Returns
    -------
    InputDesign

    Notes
    -----
    Jategaonkar (Flight Vehicle System Identification, §2.5) gives the time
    steps that centre a doublet and a 3-2-1-1 on a mode of natural frequency
    ω_n: ``Δt = 2.3 / ω_n`` and ``Δt = 1.6 / ω_n``.  The defaults use
    ``ω_c = 2π √(f_min f_max)``, the geometric centre of the band, with
    ``f_min`` defaulting to ``f_max / 10`` for these kinds (a doublet's energy
    then peaks at ``0.37 / Δt`` Hz = ``f_c``).
    """
    axes_t = _check_channels(list(axes), "design-input --axes")
    k = _KIND_ALIASES.get(str(kind).strip().lower())
    if k not in ("multisine", "sweep", "doublet", "3-2-1-1"):
        raise ConfigError(f"design-input: --kind must be multisine, sweep, doublet or 3211, got {kind!r}")
    T = _check_positive("design-input --duration", duration_s)
    dt_ = _check_positive("design-input --dt", dt)
    fmax = _check_positive("design-input --fmax", f_max_hz)
    if fmax >= 0.5 / dt_:
        raise ConfigError(f"design-input: --fmax {fmax:g} Hz is not below the Nyquist frequency {0.5 / dt_:g} Hz")
    amps = np.atleast_1d(np.asarray(amplitudes, dtype=np.float64))
    if amps.size == 1:
        amps = np.repeat(amps, len(axes_t))
    if amps.size != len(axes_t):
        raise ConfigError(f"design-input: {amps.size} amplitudes for {len(axes_t)} axes")
    if not np.all(np.isfinite(amps)) or np.any(amps <= 0):
        raise ConfigError("design-input: --amp must be positive")
    if k == "multisine":
        ms = orthogonal_multisine(axes_t, T, dt_, f_max_hz=fmax, amplitudes=amps, f_min_hz=f_min_hz)
        ev = InputEvent(axes_t, "multisine", 0.0, T, axis_of(axes_t),
                        {"duration_s": T, "f_max_hz": fmax, "amplitude": tuple(float(a) for a in amps),
                         **({"f_min_hz": float(f_min_hz)} if f_min_hz is not None else {})})
        return InputDesign("multisine", axes_t, ms.time, dt_, dict(ms.signals), dict(ms.rpf),
                           dict(ms.frequencies_hz), ms, (ev,))
    n_win = int(round(T / dt_))
    if abs(n_win * dt_ - T) > 1e-9 * T:
        raise ConfigError(f"design-input: --duration {T:g} s is not a whole number of --dt {dt_:g} s")
    fmin = (fmax / (20.0 if k == "sweep" else 10.0)) if f_min_hz is None else _check_positive("design-input --fmin", f_min_hz)
    if fmin >= fmax:
        raise ConfigError(f"design-input: --fmin {fmin:g} Hz must be below --fmax {fmax:g} Hz")
    fc = math.sqrt(fmin * fmax)
    time = np.arange(n_win * len(axes_t)) * dt_
    signals, rpf, freqs, events = {}, {}, {}, []
    for i, (a, amp) in enumerate(zip(axes_t, amps)):
        t0 = i * T
        lead = min(1.0, 0.1 * T)  # quiet lead-in so that each window starts from trim
        if k == "sweep":
            u = frequency_sweep(time, t0, T, fmin, fmax, amp, sweep)
            ev = InputEvent((a,), "sweep", t0, t0 + T, axis_of((a,)),
                            {"duration_s": T, "f0_hz": fmin, "f1_hz": fmax, "amplitude": float(amp), "sweep": sweep})
        elif k == "doublet":
            w = _check_positive("design-input --width", width_s) if width_s is not None else 2.3 / (2 * math.pi * fc)
            if lead + 2 * w > T:
                raise ConfigError(f"design-input: a doublet of width {w:g} s does not fit in --duration {T:g} s")
            u = doublet(time, t0 + lead, w, amp)
            ev = InputEvent((a,), "doublet", t0 + lead, t0 + lead + 2 * w, axis_of((a,)),
                            {"width_s": w, "amplitude": float(amp)})
        else:
            d = _check_positive("design-input --step", step_s) if step_s is not None else 1.6 / (2 * math.pi * fc)
            if lead + 7 * d > T:
                raise ConfigError(f"design-input: a 3-2-1-1 of step {d:g} s does not fit in --duration {T:g} s")
            u = three_two_one_one(time, t0 + lead, d, amp)
            ev = InputEvent((a,), "3-2-1-1", t0 + lead, t0 + lead + 7 * d, axis_of((a,)),
                            {"dt_s": d, "amplitude": float(amp)})
        win = u[i * n_win:(i + 1) * n_win]
        signals[a] = u
        # RPF over the active part of the window (the input itself, not the quiet time)
        active = win[(time[i * n_win:(i + 1) * n_win] >= ev.t_start) & (time[i * n_win:(i + 1) * n_win] < ev.t_end)]
        rpf[a] = relative_peak_factor(active)
        freqs[a] = _band(win, dt_)
        events.append(ev)
    return InputDesign(k, axes_t, time, dt_, signals, rpf, freqs, None, tuple(events))
