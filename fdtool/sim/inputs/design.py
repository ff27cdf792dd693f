"""Input design for ``fdtool design-input``: the :class:`InputDesign` record and :func:`design_input`.

One job: design an input record for one or more axes (a multisine, or sweeps,
doublets or 3-2-1-1s taking turns), report its peak factor and frequency
content, and write it as CSV (+ PNG).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ...errors import ConfigError
from .multisine import MultisineDesign, harmonics_text, orthogonal_multisine, relative_peak_factor
from .signals import _DEG, _check_positive, doublet, frequency_sweep, three_two_one_one
from .spec import _KIND_ALIASES, _NOT_ANGLE, InputEvent, _check_channels, axis_of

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
                content = harmonics_text(f)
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
        from ...atomic import atomic_write_text

        csv_path = Path(path)
        png_path = csv_path.with_suffix(".png") if plot else None
        for p in (csv_path, png_path):
            if p is not None and p.exists() and not overwrite:
                raise ConfigError(f"{p} exists; use --overwrite to replace it")
            if p is not None and p.is_dir():
                raise ConfigError(f"output path is a directory: {p}")
        if png_path is not None:
            from ...plotting.inputs import write_inputs_png

            write_inputs_png(self, png_path)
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


#: step inputs of ``design-input``: generator, event parameter, option, wording of the
#: too-long error, ``ω_n Δt`` of the default step (Jategaonkar §2.5) and length in steps Δt
_STEP_KINDS = {
    "doublet": (doublet, "width_s", "--width", "a doublet of width", 2.3, 2),
    "3-2-1-1": (three_two_one_one, "dt_s", "--step", "a 3-2-1-1 of step", 1.6, 7),
}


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
        else:  # doublet or 3-2-1-1 after the lead-in, then free response to the end of the window
            gen, pname, opt, what, wn_dt, n_dt = _STEP_KINDS[k]
            given = width_s if k == "doublet" else step_s
            d = _check_positive(f"design-input {opt}", given) if given is not None else wn_dt / (2 * math.pi * fc)
            if lead + n_dt * d > T:
                raise ConfigError(f"design-input: {what} {d:g} s does not fit in --duration {T:g} s")
            u = gen(time, t0 + lead, d, amp)
            ev = InputEvent((a,), k, t0 + lead, t0 + lead + n_dt * d, axis_of((a,)),
                            {pname: d, "amplitude": float(amp)})
        win = u[i * n_win:(i + 1) * n_win]
        signals[a] = u
        # RPF over the active part of the window (the input itself, not the quiet time)
        active = win[(time[i * n_win:(i + 1) * n_win] >= ev.t_start) & (time[i * n_win:(i + 1) * n_win] < ev.t_end)]
        rpf[a] = relative_peak_factor(active)
        freqs[a] = _band(win, dt_)
        events.append(ev)
    return InputDesign(k, axes_t, time, dt_, signals, rpf, freqs, None, tuple(events))
