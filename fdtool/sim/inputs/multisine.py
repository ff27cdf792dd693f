"""Orthogonal multisines (seed 001, Morelli's SIDPAC design) and peak-factor tools.

One job: design multi-axis orthogonal multisines: share the harmonics ``k / T``
between the axes, give them Schroeder (optionally optimised) phases, and
measure the relative peak factor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ...errors import ConfigError
from .signals import _as_time, _check_positive

# axis role used to share out multisine harmonics as in seed 001: roll first, then pitch, then yaw
_ROLE = {"da": 0, "da_left": 0, "da_right": 0, "de": 1, "de_left": 1, "de_right": 1, "dr": 2}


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


def shift_to_zero_crossing(f: np.ndarray, ph: np.ndarray, T: float, amps: np.ndarray | None = None) -> np.ndarray:
    """Phases of the same periodic signal shifted in time to start at an upward zero crossing.

    Of the upward crossings in one period the steepest is taken (a well-conditioned
    root), refined by Newton's method on the analytic sum ``Σ a_k sin(2π f_k τ + φ_k)``;
    the shift τ becomes the phase change ``2π f_k τ`` of each harmonic.

    Parameters
    ----------
    f : numpy.ndarray
        Harmonics, Hz.
    ph : numpy.ndarray
        Their phases, rad.
    T : float
        Period, s.
    amps : numpy.ndarray, optional
        Amplitude of each harmonic (default: equal amplitudes).
    """
    n = max(64, int(40 * f.max() * T))  # dense enough to see every crossing
    tau = np.arange(n) * (T / n)
    # equal amplitudes summed as such: design-input's multisines stay bit-identical
    a = None if amps is None else np.asarray(amps, dtype=float)

    def total(x: np.ndarray) -> np.ndarray:
        return x.sum(axis=-1) if a is None else x @ a

    u = total(np.sin(2 * np.pi * np.outer(tau, f) + ph))
    up = np.flatnonzero((u[:-1] < 0) & (u[1:] >= 0))
    if up.size == 0:
        return ph
    slope = u[up + 1] - u[up]
    i = int(up[np.argmax(slope)])
    x = tau[i] + (T / n) * (-u[i]) / (u[i + 1] - u[i])
    for _ in range(20):
        arg = 2 * np.pi * f * x + ph
        val, der = float(total(np.sin(arg))), float(total(2 * np.pi * f * np.cos(arg)))
        if der == 0.0:
            break
        step = val / der
        x -= step
        if abs(step) < 1e-15 * T:
            break
    return np.angle(np.exp(1j * (ph + 2 * np.pi * f * x)))


def harmonics_text(f: np.ndarray) -> str:
    """``"n harmonics f_lo-f_hi Hz: f1, f2, ..."`` for an axis' harmonics ``f`` (Hz), for summaries."""
    return f"{f.size} harmonics {f[0]:.3g}-{f[-1]:.3g} Hz: " + ", ".join(f"{x:.3g}" for x in f)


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
            lines.append(f"{a}: RPF {self.rpf[a]:.3f}, " + harmonics_text(f))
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
            ph = shift_to_zero_crossing(f, ph, T)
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
