"""Figures of the frequency-domain method: measured vs modelled transforms, estimate histories."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_fd_fit", "plot_estimate_history"]


def _two_axes(ax: Any, title: str) -> tuple[Figure, list[Any]]:
    if ax is None:
        fig, axs = plt.subplots(2, 1, sharex=True, figsize=(8.0, 5.5))
        fig.suptitle(title, fontsize="medium")
        return fig, list(axs)
    axs = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
    if len(axs) < 2:
        raise ValueError("plot_fd_fit needs two axes (magnitude, phase)")
    return axs[0].figure, axs[:2]


#: most maneuvers one frequency-domain fit figure shows (the worst-fitted ones)
MAX_SEGMENTS_SHOWN = 4


def plot_fd_fit(result: Any, ax: Sequence[Any] | None = None, max_segments: int = MAX_SEGMENTS_SHOWN) -> Figure:
    """Magnitude and phase of the measured and modelled output transforms.

    Parameters
    ----------
    result : EstimationResult
        A frequency-domain result (``method="fd"``): ``frequency_hz``,
        ``measured``, ``modelled`` complex, one block per segment
        (``segment_index``).
    ax : pair of matplotlib Axes, optional
        Magnitude and phase axes; a new figure when omitted.
    max_segments : int
        Most segments drawn: the worst-fitted ones (largest residual RMS), in
        time order; the title says how many of how many are shown.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .estimation import worst_segments

    if result.frequency_hz is None or result.measured is None or result.modelled is None:
        raise ValueError(f"plot_fd_fit: result {result.model!r} ({result.method}) has no frequency-domain fit")
    f = np.asarray(result.frequency_hz)
    meas = np.asarray(result.measured)
    mod = np.asarray(result.modelled)
    seg = getattr(result, "segment_index", None)
    seg = seg if seg is not None else np.zeros(f.size, dtype=int)
    ids = [int(k) for k in np.unique(seg)]
    slices = [slice(int(np.flatnonzero(seg == k)[0]), int(np.flatnonzero(seg == k)[-1]) + 1) for k in ids]
    keep = [ids[i] for i in worst_segments(meas - mod, slices, max_segments)]
    r2 = result.fit.get("r2", float("nan"))
    note = f"; the {len(keep)} worst-fitted of {len(ids)} maneuvers" if len(keep) < len(ids) else ""
    fig, (am, ap) = _two_axes(ax, f"{result.model}: frequency-domain fit (R² = {r2:.3f}{note}); "
                                  f"o measured, — model")
    spans = list(result.segments or ())
    for j, k in enumerate(keep):
        m = seg == k
        col = f"C{j % 10}"
        lab = (f"seg {k}" + (f" ({spans[k][0]:.0f}–{spans[k][1]:.0f} s)" if k < len(spans) else "")
               if len(ids) > 1 else "measured / model")
        am.semilogy(f[m], np.abs(meas[m]), "o", ms=3, mfc="none", color=col, label=lab)
        am.semilogy(f[m], np.abs(mod[m]), "-", lw=1.2, color=col)
        ap.plot(f[m], np.degrees(np.unwrap(np.angle(meas[m]))), "o", ms=3, mfc="none", color=col)
        ap.plot(f[m], np.degrees(np.unwrap(np.angle(mod[m]))), "-", lw=1.2, color=col)
    am.set_ylabel("|Y(f)|")
    ap.set_ylabel("phase [deg]")
    ap.set_xlabel("frequency [Hz]")
    for a in (am, ap):
        a.grid(True, alpha=0.3, which="both")
    am.legend(loc="best", fontsize="x-small", ncol=2)
    return fig


def plot_estimate_history(history: Any, truth: Mapping[str, float] | None = None,
                          ax: Sequence[Any] | None = None, nsigma: float = 1.0) -> Figure:
    """Estimates over time with ±σ bands (recursive Fourier transform).

    Parameters
    ----------
    history : EstimateHistory
        From :func:`fdtool.estimation.recursive.recursive_fd`.
    truth : mapping, optional
        Known values (simulation), drawn as dashed lines.
    ax : sequence of matplotlib Axes, optional
        One axes per parameter; a new figure when omitted.
    nsigma : float
        Half-width of the band in standard errors.

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(history.names)
    n = len(names)
    if ax is None:
        fig, axs_ = plt.subplots(n, 1, sharex=True, figsize=(8.0, 1.7 * n + 0.8), squeeze=False)
        fig.suptitle(f"{history.model}: frequency-domain estimates (±{nsigma:g}σ, {history.cov_type})")
        axs = list(axs_[:, 0])
    else:
        axs = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
        if len(axs) < n:
            raise ValueError(f"plot_estimate_history needs {n} axes, got {len(axs)}")
        fig = axs[0].figure
    t = np.asarray(history.times)
    for i, (a, name) in enumerate(zip(axs, names)):
        v = history.values[:, i]
        s = history.stderr[:, i]
        a.plot(t, v, "-", lw=1.2, color="C0", label="estimate")
        a.fill_between(t, v - nsigma * s, v + nsigma * s, color="C0", alpha=0.25, lw=0, label=f"±{nsigma:g}σ")
        if truth is not None and name in truth:
            a.axhline(truth[name], ls="--", color="k", lw=1.0, label="truth")
        # Early updates can be wild; scale the axis to the settled second half.
        late = np.isfinite(v) & (t >= t[0] + 0.5 * (t[-1] - t[0]))
        if np.any(late):
            lo = np.nanmin(v[late] - 3 * s[late])
            hi = np.nanmax(v[late] + 3 * s[late])
            if truth is not None and name in truth:
                lo, hi = min(lo, truth[name]), max(hi, truth[name])
            pad = 0.1 * (hi - lo) if hi > lo else 1.0
            a.set_ylim(lo - pad, hi + pad)
        unit = history.units[i] if i < len(history.units) and history.units[i] else ""
        a.set_ylabel(f"{name}" + (f" [{unit}]" if unit else ""))
        a.grid(True, alpha=0.3)
    axs[0].legend(loc="upper right", fontsize="small")
    axs[n - 1].set_xlabel("time [s]")
    return fig
