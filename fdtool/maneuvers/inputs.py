"""Input-type recognition: doublet, 3-2-1-1, multisine, sweep, pulse, from a control's shape."""

from __future__ import annotations

from typing import Any

import numpy as np

def input_pulses(u: np.ndarray, fs: float, trim: float, level: float = 0.3) -> list[tuple[int, float, float]]:
    """The pulses of a control signal: runs beyond ``level`` × its peak excursion.

    Parameters
    ----------
    u : numpy.ndarray
        Control samples over the maneuver, rad.
    fs : float
        Sample rate, Hz.
    trim : float
        Trim value of the control, rad.
    level : float
        Fraction of the peak excursion that makes a sample part of a pulse.

    Returns
    -------
    list of (sign, duration_s, peak)
        One entry per pulse in time order; adjacent runs of one sign separated
        by less than a quarter of the shorter one are joined (noise dips).
    """
    d = np.asarray(u, dtype=np.float64) - trim
    peak = float(np.max(np.abs(d))) if d.size else 0.0
    if peak <= 0:
        return []
    s = np.where(np.abs(d) > level * peak, np.sign(d), 0.0).astype(int)
    change = np.flatnonzero(np.diff(s)) + 1
    bounds = np.concatenate([[0], change, [s.size]])
    runs = []  # (sign, i0, i1)
    for a, b in zip(bounds[:-1], bounds[1:]):
        if s[a] != 0:
            runs.append([int(s[a]), int(a), int(b)])
    joined: list[list[int]] = []
    for r in runs:
        if joined and joined[-1][0] == r[0]:
            gap = r[1] - joined[-1][2]
            shorter = min(r[2] - r[1], joined[-1][2] - joined[-1][1])
            if gap <= max(1, shorter // 4):
                joined[-1][2] = r[2]
                continue
        joined.append(r)
    # runs of one or two samples are noise spikes, not pulses
    joined = [r for r in joined if r[2] - r[1] >= max(2, int(0.04 * fs))]
    # after dropping spikes, merge again same-sign neighbours
    out: list[list[int]] = []
    for r in joined:
        if out and out[-1][0] == r[0]:
            out[-1][2] = r[2]
        else:
            out.append(list(r))
    return [(sg, (b - a) / fs, float(np.max(np.abs(d[a:b])))) for sg, a, b in out]


def _centroid_ratio(d: np.ndarray, fs: float) -> float:
    """Spectral centroid of the second half of a signal over that of the first half."""
    h = d.size // 2
    if h < 8:
        return 1.0
    cents = []
    for part in (d[:h], d[h:2 * h]):
        x = (part - part.mean()) * np.hanning(h)
        P = np.abs(np.fft.rfft(x)) ** 2
        f = np.fft.rfftfreq(h, 1.0 / fs)
        cents.append(float(np.sum(f * P) / np.sum(P)) if np.sum(P) > 0 else 0.0)
    return cents[1] / cents[0] if cents[0] > 0 else 1.0


def classify_input(u: np.ndarray, fs: float, trim: float) -> tuple[str, dict[str, Any]]:
    """Recognise the input type from the shape of a control signal.

    Doublet: two opposite pulses of similar width (ratio 0.5–2).  3-2-1-1: four
    alternating pulses whose widths are 3:2:1:1 (each within 35 %).  Pulse: one
    one-sided pulse.  Many alternating pulses (≥ 5): a *sweep* when the pulse
    widths trend monotonically (rank correlation with time |ρ| ≥ 0.95, widths
    spanning a factor ≥ 1.5) at a steady amplitude (coefficient of variation of
    the pulse peaks < 0.1), a *multisine* when the widths vary (spread ≥ 1.5).
    Anything else (a single sinusoid, three pulses, ...): other.

    Parameters
    ----------
    u : numpy.ndarray
        Control samples over the maneuver, rad.
    fs : float
        Sample rate, Hz.
    trim : float
        Trim value, rad.

    Returns
    -------
    kind : str
    evidence : dict
        ``pulse_signs``, ``pulse_widths_s``.
    """
    pulses = input_pulses(u, fs, trim)
    signs = [p[0] for p in pulses]
    widths = np.array([p[1] for p in pulses])
    ev: dict[str, Any] = {"pulse_signs": signs, "pulse_widths_s": [round(float(w), 3) for w in widths]}
    n = len(pulses)
    alternating = all(signs[i] != signs[i + 1] for i in range(n - 1))
    if n == 0:
        return "other", ev
    if n == 1:
        return "pulse", ev
    if n == 2 and alternating and 0.5 <= widths[0] / widths[1] <= 2.0:
        return "doublet", ev
    if n == 4 and alternating:
        unit = widths / (widths.sum() / 7.0)
        if np.all(np.abs(unit - np.array([3.0, 2.0, 1.0, 1.0])) <= 0.35 * np.array([3.0, 2.0, 1.0, 1.0])):
            return "3-2-1-1", ev
    if n >= 5:
        from scipy.stats import spearmanr

        # the pulses of a sweep narrow (or widen) steadily at a constant
        # amplitude; those of a multisine vary in width and height irregularly
        inner = slice(1, n - 1)  # the first and last pulse are cut by the start and end
        w_in = widths[inner] if n >= 6 else widths
        rho = float(spearmanr(np.arange(w_in.size), w_in)[0]) if np.ptp(w_in) > 0 else 0.0
        spread = float(widths.max() / max(widths.min(), 1e-12))
        peaks = np.array([p[2] for p in pulses])[inner] if n >= 6 else np.array([p[2] for p in pulses])
        cv = float(np.std(peaks) / np.mean(peaks)) if np.mean(peaks) > 0 else 0.0
        ev["width_trend"] = round(rho, 3)
        ev["width_spread"] = round(spread, 3)
        ev["peak_variation"] = round(cv, 3)
        ev["centroid_ratio"] = round(_centroid_ratio(np.asarray(u, dtype=np.float64) - trim, fs), 3)
        # Schroeder-phased multisines are sweep-like too (their spectral centroid
        # moves as well), so the test is the steadiness: a sweep's half-periods
        # shrink (or grow) strictly monotonically at a constant amplitude
        if abs(rho) >= 0.95 and spread >= 1.5 and cv < 0.1:
            return "sweep", ev
        if spread < 1.5:
            return "other", ev  # one frequency throughout: a sinusoid, neither sweep nor multisine
        return "multisine", ev
    return "other", ev


__all__ = ["classify_input", "input_pulses"]
