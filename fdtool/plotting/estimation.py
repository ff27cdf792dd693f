"""Figures of parameter estimation: measured vs modelled output, residuals, estimates with intervals."""

from __future__ import annotations

from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

_COLOURS = {"ee": "tab:blue", "fd": "tab:orange"}


def _segments_of(result: Any) -> list[slice]:
    """Row ranges of each segment in the result's stacked time series."""
    sl = (result.extra or {}).get("segment_slices")
    if sl:
        return [slice(a, b) for a, b in sl]
    n = 0 if result.measured is None else len(result.measured)
    return [slice(0, n)]


def _one_ax(ax: Any, figsize: tuple[float, float]) -> tuple[Figure, Any]:
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
        return fig, ax
    return ax.figure, ax


def plot_fit(result: Any, ax: Any = None) -> Figure:
    """Measured and modelled output of one result.

    Time domain (``ee``): the output against time, each segment drawn separately.
    Frequency domain (``fd``): magnitudes of the output's and model's transforms.

    Parameters
    ----------
    result : EstimationResult
    ax : matplotlib Axes, optional
        Where to draw; a new figure when omitted.

    Returns
    -------
    Figure
    """
    fig, ax = _one_ax(ax, (8.0, 3.0))
    unit = (result.extra or {}).get("output_unit", "")
    if result.measured is None or result.modelled is None:
        ax.text(0.5, 0.5, "no fitted data", ha="center", transform=ax.transAxes)
        return fig
    if result.time is not None and not np.iscomplexobj(result.measured):
        for i, s in enumerate(_segments_of(result)):
            ax.plot(result.time[s], result.measured[s], color="k", lw=1.0, label="measured" if i == 0 else None)
            ax.plot(result.time[s], result.modelled[s], color=_COLOURS.get(result.method, "tab:red"), lw=1.0,
                    ls="--", label="model" if i == 0 else None)
        ax.set_xlabel("time (s)")
    else:
        f = np.asarray(result.frequency_hz) if result.frequency_hz is not None else np.arange(len(result.measured))
        m = np.abs(np.asarray(result.measured))
        y = np.abs(np.asarray(result.modelled))
        k = len(f)
        for i in range(0, len(m), k):  # segments are tiled along the frequency axis
            ax.plot(f, m[i:i + k], "k.", ms=3, label="measured" if i == 0 else None)
            ax.plot(f, y[i:i + k], color=_COLOURS.get(result.method, "tab:red"), lw=1.0,
                    label="model" if i == 0 else None)
        ax.set_xlabel("frequency (Hz)")
        unit = f"|·| ({unit}·s)" if unit else "|·|"
    r2 = result.fit.get("r2") if result.fit else None
    ax.set_title(f"{result.model} ({result.method})" + (f", R² = {r2:.3f}" if r2 is not None else ""))
    ax.set_ylabel(f"{result.model} ({unit})" if unit else result.model)
    ax.legend(loc="best", fontsize="small")
    ax.grid(True, alpha=0.3)
    return fig


def plot_residuals(result: Any, ax: Any = None) -> Figure:
    """Residuals of one result and their autocorrelation (the colour the corrected errors account for).

    Parameters
    ----------
    result : EstimationResult
    ax : sequence of two Axes, optional
        Residual panel and autocorrelation panel.

    Returns
    -------
    Figure
    """
    if ax is None:
        fig, axs = plt.subplots(1, 2, figsize=(10.0, 3.0), gridspec_kw={"width_ratios": [3, 1]})
    else:
        axs = list(ax)
        fig = axs[0].figure
    res = result.residuals
    if res is None:
        axs[0].text(0.5, 0.5, "no residuals", ha="center", transform=axs[0].transAxes)
        return fig
    res = np.asarray(res)
    if np.iscomplexobj(res):
        f = np.asarray(result.frequency_hz) if result.frequency_hz is not None else np.arange(len(res))
        k = len(f)
        for i in range(0, len(res), k):
            axs[0].plot(f, np.abs(res[i:i + k]), ".", ms=3, color=_COLOURS.get(result.method, "k"))
        axs[0].set_xlabel("frequency (Hz)")
        axs[1].set_visible(False)
    else:
        segs = _segments_of(result)
        t = result.time if result.time is not None else np.arange(len(res))
        for s in segs:
            axs[0].plot(t[s], res[s], lw=0.8, color=_COLOURS.get(result.method, "k"))
        axs[0].set_xlabel("time (s)")
        # autocorrelation of the longest segment, normalised
        s = max(segs, key=lambda x: x.stop - x.start)
        v = res[s] - res[s].mean()
        n = v.size
        if n > 2 and v @ v > 0:
            from ..estimation.ols import residual_autocorrelation

            rho = residual_autocorrelation(v)
            rho = rho / rho[0]
            dt = float(np.median(np.diff(t[s]))) if n > 1 else 1.0
            lags = min(n, max(10, n // 4))
            axs[1].plot(np.arange(lags) * dt, rho[:lags], color="k", lw=1.0)
            band = 1.96 / np.sqrt(n)
            axs[1].axhspan(-band, band, color="0.85")
        axs[1].set_xlabel("lag (s)")
        axs[1].set_title("autocorrelation", fontsize="small")
        axs[1].grid(True, alpha=0.3)
    axs[0].axhline(0.0, color="0.5", lw=0.5)
    axs[0].set_title(f"{result.model} residuals ({result.method}), s = {result.fit.get('s', float('nan')):.3g}")
    axs[0].grid(True, alpha=0.3)
    return fig


def plot_estimates(results: Sequence[Any] | Any, ax: Any = None) -> Figure:
    """Estimates with their intervals, methods side by side, one panel per parameter.

    Parameters
    ----------
    results : EstimationResult or sequence of them
        Results of one model (e.g. its ``ee`` and ``fd`` fits); biases are left out.
    ax : sequence of Axes, optional
        One per parameter.

    Returns
    -------
    Figure
        Each panel shows the estimate and its interval (thick: the interval the table
        uses; thin: from the conventional standard error) for every method.
    """
    rs = [results] if hasattr(results, "table") else list(results)
    names: list[str] = []
    for r in rs:
        names += [n for n in r.table.names if n not in names and not _is_bias(n)]
    n = max(len(names), 1)
    if ax is None:
        cols = min(n, 4)
        rows = int(np.ceil(n / cols))
        fig, axs = plt.subplots(rows, cols, figsize=(2.4 * cols + 0.5, 2.2 * rows + 0.6), squeeze=False)
        axs = list(axs.ravel())
        for a in axs[n:]:
            a.set_visible(False)
    else:
        axs = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
        fig = axs[0].figure
    for a, name in zip(axs, names):
        for j, r in enumerate(rs):
            t = r.table
            if name not in t.names:
                continue
            i = t.index(name)
            ci = t.conf_int()[i]
            hc = t.t_quantile * t.stderr_conventional[i]
            c = _COLOURS.get(r.method, f"C{j}")
            a.plot([j, j], ci, color=c, lw=4, solid_capstyle="butt", alpha=0.6)
            a.plot([j, j], [t.values[i] - hc, t.values[i] + hc], color="k", lw=1)
            a.plot(j, t.values[i], "o", color=c, ms=5)
        a.set_xticks(range(len(rs)))
        a.set_xticklabels([r.method for r in rs])
        a.set_xlim(-0.7, len(rs) - 0.3)
        a.set_title(name, fontsize="small")
        a.grid(True, axis="y", alpha=0.3)
    if names:
        t0 = rs[0].table
        fig.suptitle(f"{rs[0].model}: estimates with {t0.confidence:.0%} intervals "
                     f"(thick: {t0.cov_type}, thin: conventional)", fontsize="small")
    return fig


def _is_bias(name: str) -> bool:
    import re

    return re.search(r"_0(_s\d+)?$", name) is not None
