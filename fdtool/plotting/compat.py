"""Figures of a data-compatibility run: measured versus reconstructed outputs, and residuals."""

from __future__ import annotations

from typing import Any, Callable, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..channels import CANONICAL

_DISPLAY = {"rad": (180.0 / np.pi, "deg"), "m/s": (1.0, "m/s"), "m": (1.0, "m")}


def with_gaps(t: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``t`` and ``y`` with a NaN inserted wherever the time steps by more than 1.5 sample intervals,
    so that a line breaks between the maneuvers instead of joining them across the gap."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.size < 3:
        return t, y
    d = np.diff(t)
    step = float(np.median(d))
    cut = np.flatnonzero(d > 1.5 * step) + 1
    if not cut.size:
        return t, y
    return np.insert(t, cut, np.nan), np.insert(y, cut, np.nan)


def _axes(n: int, ax: Any, title: str) -> tuple[Figure, list[Any]]:
    if ax is None:
        fig, axs = plt.subplots(n, 1, sharex=True, figsize=(8.0, 1.6 * n + 0.8), squeeze=False)
        fig.suptitle(title)
        return fig, list(axs[:, 0])
    axs = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
    if len(axs) < n:
        raise ValueError(f"need {n} axes for the {n} outputs, got {len(axs)}")
    return axs[0].figure, axs[:n]


def _per_output(result: Any, ax: Any, title: str,
                draw: Callable[[Any, str, np.ndarray, float, str], None]) -> tuple[Figure, list[Any]]:
    """One panel per output of ``result``, each drawn by ``draw(axes, channel, time, factor, unit)``.

    ``factor`` converts the SI values to the display ``unit`` (rad to deg); the
    panels share the labels, grid and time axis.
    """
    names = list(result.measured)
    fig, axs = _axes(len(names), ax, f"{title}: {result.corrected.flight_id}")
    for a, c in zip(axs, names):
        # SI unit from the canonical vocabulary, shown as deg for angles
        f, u = _DISPLAY.get(CANONICAL.get(c, ("",))[0], (1.0, ""))
        draw(a, c, result.time, f, u)
        a.set_ylabel(f"{c} [{u}]")
        a.grid(True, alpha=0.3)
    axs[-1].set_xlabel("time [s]")
    return fig, axs


def plot_compat(result: Any, ax: Sequence[Any] | Any = None) -> Figure:
    """Measured and reconstructed outputs (one panel each), segments separated by gaps.

    Parameters
    ----------
    result : CompatibilityResult
        Result of :func:`fdtool.kinematics.reconstruct`.
    ax : sequence of matplotlib Axes, optional
        One axes per output; a new figure when omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """

    def draw(a: Any, c: str, t: np.ndarray, f: float, u: str) -> None:
        a.plot(t, result.measured[c] * f, ".", ms=1.5, color="0.55", label="measured")
        a.plot(*with_gaps(t, result.reconstructed[c] * f), "-", lw=1.0, color="C0", label="reconstructed")

    fig, axs = _per_output(result, ax, "data compatibility", draw)
    axs[0].legend(loc="upper right", fontsize="small")
    return fig


def plot_compat_residuals(result: Any, ax: Sequence[Any] | Any = None) -> Figure:
    """Residuals (measured − reconstructed) per output with their rms.

    Parameters
    ----------
    result : CompatibilityResult
        Result of :func:`fdtool.kinematics.reconstruct`.
    ax : sequence of matplotlib Axes, optional
        One axes per output, as for :func:`plot_compat`.

    Returns
    -------
    matplotlib.figure.Figure
        One residual panel per output, heading residuals wrapped to ±180 deg.
    """

    def draw(a: Any, c: str, t: np.ndarray, f: float, u: str) -> None:
        e = result.measured[c] - result.reconstructed[c]
        if c == "psi":
            e = (e + np.pi) % (2 * np.pi) - np.pi
        a.plot(*with_gaps(t, e * f), "-", lw=0.7, color="C3")
        a.axhline(0.0, color="0.3", lw=0.6)
        rms = result.residuals[c]["rms"] * f
        a.text(0.01, 0.9, f"rms {rms:.3g} {u}", transform=a.transAxes, fontsize="small", va="top")

    return _per_output(result, ax, "compatibility residuals", draw)[0]
