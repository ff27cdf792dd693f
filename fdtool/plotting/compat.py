"""Figures of a data-compatibility run: measured versus reconstructed outputs, and residuals."""

from __future__ import annotations

from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

_DISPLAY = {"rad": (180.0 / np.pi, "deg"), "m/s": (1.0, "m/s"), "m": (1.0, "m")}
_UNIT = {"V": "m/s", "alpha": "rad", "beta": "rad", "phi": "rad", "theta": "rad", "psi": "rad", "h": "m",
         "vn": "m/s", "ve": "m/s", "vd": "m/s"}


def _axes(n: int, ax: Any, title: str) -> tuple[Figure, list[Any]]:
    if ax is None:
        fig, axs = plt.subplots(n, 1, sharex=True, figsize=(8.0, 1.6 * n + 0.8), squeeze=False)
        fig.suptitle(title)
        return fig, list(axs[:, 0])
    axs = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
    if len(axs) < n:
        raise ValueError(f"need {n} axes for the {n} outputs, got {len(axs)}")
    return axs[0].figure, axs[:n]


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
    names = list(result.measured)
    fig, axs = _axes(len(names), ax, f"data compatibility: {result.corrected.flight_id}")
    t = result.time
    for a, c in zip(axs, names):
        f, u = _DISPLAY.get(_UNIT.get(c, ""), (1.0, ""))
        a.plot(t, result.measured[c] * f, ".", ms=1.5, color="0.55", label="measured")
        a.plot(t, result.reconstructed[c] * f, "-", lw=1.0, color="C0", label="reconstructed")
        a.set_ylabel(f"{c} [{u}]")
        a.grid(True, alpha=0.3)
    axs[0].legend(loc="upper right", fontsize="small")
    axs[-1].set_xlabel("time [s]")
    return fig


def plot_compat_residuals(result: Any, ax: Sequence[Any] | Any = None) -> Figure:
    """Residuals (measured − reconstructed) per output with their rms.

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
    names = list(result.measured)
    fig, axs = _axes(len(names), ax, f"compatibility residuals: {result.corrected.flight_id}")
    t = result.time
    for a, c in zip(axs, names):
        f, u = _DISPLAY.get(_UNIT.get(c, ""), (1.0, ""))
        e = result.measured[c] - result.reconstructed[c]
        if c == "psi":
            e = (e + np.pi) % (2 * np.pi) - np.pi
        a.plot(t, e * f, "-", lw=0.7, color="C3")
        a.axhline(0.0, color="0.3", lw=0.6)
        rms = result.residuals[c]["rms"] * f
        a.set_ylabel(f"{c} [{u}]")
        a.text(0.01, 0.9, f"rms {rms:.3g} {u}", transform=a.transAxes, fontsize="small", va="top")
        a.grid(True, alpha=0.3)
    axs[-1].set_xlabel("time [s]")
    return fig
