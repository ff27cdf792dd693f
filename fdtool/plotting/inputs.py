"""Designed input signals and their spectra (``fdtool design-input``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..atomic import atomic_path

_NOT_ANGLE = {"throttle"}


def plot_inputs(design: Any, ax: Any = None) -> Figure:
    """Signals (top) and their amplitude spectra (bottom) of an input design.

    Parameters
    ----------
    design : InputDesign or MultisineDesign
        From :func:`fdtool.sim.inputs.design_input` or
        :func:`fdtool.sim.inputs.orthogonal_multisine` (signals in rad; shown in deg,
        throttle as a fraction).
    ax : matplotlib Axes or pair of Axes, optional
        One axes: only the signals are drawn into it.  Two: signals and spectra.

    Returns
    -------
    matplotlib.figure.Figure
    """
    axes_names = tuple(design.axes)
    t = np.asarray(design.time)
    dt = float(design.dt)
    if ax is None:
        fig, (ax_t, ax_f) = plt.subplots(2, 1, figsize=(10, 6.5))
    elif isinstance(ax, (list, tuple)):
        ax_t, ax_f = ax[0], (ax[1] if len(ax) > 1 else None)
        fig = ax_t.figure
    else:
        ax_t, ax_f, fig = ax, None, ax.figure
    rpf = getattr(design, "rpf", {})
    for a in axes_names:
        k = 1.0 if a in _NOT_ANGLE else 180.0 / np.pi
        label = f"{a} (RPF {rpf[a]:.2f})" if a in rpf else a
        ax_t.plot(t, np.asarray(design.signals[a]) * k, lw=1.0, label=label)
    ax_t.set_xlabel("time [s]")
    ax_t.set_ylabel("deflection [deg]" if not set(axes_names) <= _NOT_ANGLE else "throttle [1]")
    ax_t.grid(True, alpha=0.3)
    ax_t.legend(loc="upper right", fontsize=8)
    kind = getattr(design, "kind", "multisine")
    ax_t.set_title(f"{kind} input: {', '.join(axes_names)}")
    if ax_f is not None:
        for a in axes_names:
            k = 1.0 if a in _NOT_ANGLE else 180.0 / np.pi
            u = np.asarray(design.signals[a]) * k
            # amplitude spectrum scaled so that a sinusoid of amplitude A shows as A
            X = np.abs(np.fft.rfft(u)) * 2.0 / u.size
            f = np.fft.rfftfreq(u.size, dt)
            ax_f.plot(f, X, lw=1.0, marker="." if kind == "multisine" else None, ms=3, label=a)
        fmax = 0.0
        freqs = getattr(design, "frequencies_hz", {})
        for a in axes_names:
            if a in freqs and np.size(freqs[a]):
                fmax = max(fmax, float(np.max(freqs[a])))
        if fmax > 0:
            ax_f.set_xlim(0, 1.5 * fmax)
        ax_f.set_xlabel("frequency [Hz]")
        ax_f.set_ylabel("amplitude [deg]" if not set(axes_names) <= _NOT_ANGLE else "amplitude [1]")
        ax_f.grid(True, alpha=0.3)
        ax_f.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def write_inputs_png(design: Any, path: str | Path, dpi: int = 110) -> Path:
    """Draw :func:`plot_inputs` of ``design`` into the PNG ``path`` (written atomically) and close the figure."""
    fig = plot_inputs(design)
    try:
        with atomic_path(Path(path)) as tmp:
            fig.savefig(tmp, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    return Path(path)
