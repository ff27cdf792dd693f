"""Figures of parameter estimation: measured vs modelled output, residuals, estimates with intervals."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ..estimation.results import is_bias_parameter

#: colour of each estimation method in every figure
METHOD_COLOURS = {"ee": "tab:blue", "fd": "tab:orange"}


def _segments_of(result: Any) -> list[slice]:
    """Row ranges of each segment in the result's stacked time series."""
    sl = getattr(result, "segment_slices", ()) or None
    if sl:
        return [slice(a, b) for a, b in sl]
    n = 0 if result.measured is None else len(result.measured)
    return [slice(0, n)]


def _one_ax(ax: Any, figsize: tuple[float, float]) -> tuple[Figure, Any]:
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
        return fig, ax
    return ax.figure, ax


def worst_segments(residuals: np.ndarray, slices: Sequence[slice], k: int) -> list[int]:
    """Indices of the ``k`` segments with the largest residual RMS, in time order.

    A report cannot show every maneuver of a long flight; the worst-fitted ones are
    the evidence a reviewer needs (the others fit at least as well).  Ties keep the
    earlier segment, so the choice is reproducible.
    """
    if len(slices) <= k:
        return list(range(len(slices)))
    rms = [float(np.sqrt(np.mean(np.abs(residuals[s]) ** 2))) if s.stop > s.start else 0.0 for s in slices]
    order = sorted(range(len(slices)), key=lambda i: (-rms[i], i))[:k]
    return sorted(order)


#: most maneuvers one fit figure shows (the worst-fitted ones; see :func:`worst_segments`)
MAX_SEGMENTS_SHOWN = 6


def plot_fit(result: Any, ax: Any = None, max_segments: int = MAX_SEGMENTS_SHOWN) -> Figure:
    """Measured and modelled output of one result, with the residuals below.

    Time domain (``ee``): the segments are drawn one after the other on a joined
    time axis (dotted lines mark the joins, labelled with each segment's start in
    flight time), so a long flight's short maneuvers stay readable; at most
    ``max_segments`` are shown, the worst-fitted ones (the title says how many).
    Frequency domain (``fd``): magnitudes of the output's and model's transforms.

    Parameters
    ----------
    result : EstimationResult
    ax : matplotlib Axes, optional
        Draw only the measured/modelled panel into this axes; a new figure with a
        residual panel when omitted.
    max_segments : int
        Most segments drawn (time domain).

    Returns
    -------
    Figure
    """
    unit = getattr(result, "output_unit", "")
    if ax is None and result.time is not None and result.measured is not None \
            and not np.iscomplexobj(result.measured):
        fig, (ax, ax_res) = plt.subplots(2, 1, sharex=True, figsize=(10.0, 4.2),
                                         gridspec_kw={"height_ratios": [2, 1]})
    else:
        fig, ax = _one_ax(ax, (8.0, 3.0))
        ax_res = None
    if result.measured is None or result.modelled is None:
        ax.text(0.5, 0.5, "no fitted data", ha="center", transform=ax.transAxes)
        return fig
    shown_note = ""
    if result.time is not None and not np.iscomplexobj(result.measured):
        meas, mod, t = np.asarray(result.measured), np.asarray(result.modelled), np.asarray(result.time)
        slices = _segments_of(result)
        keep = worst_segments(meas - mod, slices, max_segments)
        if len(keep) < len(slices):
            shown_note = f", the {len(keep)} worst-fitted of {len(slices)} maneuvers"
        x0 = 0.0
        for j, i in enumerate(keep):
            s = slices[i]
            x = t[s] - t[s][0] + x0
            ax.plot(x, meas[s], color="k", lw=1.0, label="measured" if j == 0 else None)
            ax.plot(x, mod[s], color=METHOD_COLOURS.get(result.method, "tab:red"), lw=1.0, ls="--",
                    label="model" if j == 0 else None)
            if ax_res is not None:
                ax_res.plot(x, meas[s] - mod[s], color="0.2", lw=0.7)
            if len(keep) > 1:
                for a in (ax, ax_res) if ax_res is not None else (ax,):
                    a.axvline(x0, color="0.6", lw=0.6, ls=":")
                ax.text(x0, 1.0, f" t={t[s][0]:.1f} s", transform=ax.get_xaxis_transform(), fontsize=6,
                        va="top", ha="left", color="0.4")
            x0 = float(x[-1]) + (float(t[1] - t[0]) if t.size > 1 else 0.0)
        xlabel = "time in the maneuvers shown, joined (s)" if len(keep) > 1 else "time from segment start (s)"
        (ax_res if ax_res is not None else ax).set_xlabel(xlabel)
        if ax_res is not None:
            ax_res.axhline(0.0, color="0.5", lw=0.5)
            ax_res.set_ylabel("residual", fontsize="small")
            ax_res.grid(True, alpha=0.3)
    else:
        f = np.asarray(result.frequency_hz) if result.frequency_hz is not None else np.arange(len(result.measured))
        m = np.abs(np.asarray(result.measured))
        y = np.abs(np.asarray(result.modelled))
        k = len(f)
        for i in range(0, len(m), k):  # segments are tiled along the frequency axis
            ax.plot(f, m[i:i + k], "k.", ms=3, label="measured" if i == 0 else None)
            ax.plot(f, y[i:i + k], color=METHOD_COLOURS.get(result.method, "tab:red"), lw=1.0,
                    label="model" if i == 0 else None)
        ax.set_xlabel("frequency (Hz)")
        unit = f"|·| ({unit}·s)" if unit else "|·|"
    r2 = result.fit.get("r2") if result.fit else None
    ax.set_title(f"{result.model} ({result.method})" + (f", R² = {r2:.3f}" if r2 is not None else "") + shown_note,
                 fontsize="medium")
    ax.set_ylabel(f"{result.model} ({unit})" if unit else result.model)
    ax.legend(loc="lower right", fontsize="small")
    ax.grid(True, alpha=0.3)
    if ax_res is not None:
        fig.subplots_adjust(left=0.09, right=0.98, top=0.92, bottom=0.12, hspace=0.12)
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
            axs[0].plot(f, np.abs(res[i:i + k]), ".", ms=3, color=METHOD_COLOURS.get(result.method, "k"))
        axs[0].set_xlabel("frequency (Hz)")
        axs[1].set_visible(False)
    else:
        segs = _segments_of(result)
        t = result.time if result.time is not None else np.arange(len(res))
        for s in segs:
            axs[0].plot(t[s], res[s], lw=0.8, color=METHOD_COLOURS.get(result.method, "k"))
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


def plot_estimates(results: Sequence[Any] | Any, ax: Any = None,
                   truth: Mapping[str, float] | None = None) -> Figure:
    """Estimates with their intervals, methods side by side, one panel per parameter.

    Parameters
    ----------
    results : EstimationResult or sequence of them
        Results of one model (e.g. its ``ee`` and ``fd`` fits); biases are left out.
    ax : sequence of Axes, optional
        One per parameter.
    truth : mapping, optional
        Known values by parameter name (simulation truth), drawn as dashed black lines.

    Returns
    -------
    Figure
        Each panel shows the estimate and its interval (thick: the interval the table
        uses; thin: from the conventional standard error) for every method.
    """
    rs = [results] if hasattr(results, "table") else list(results)
    names: list[str] = []
    for r in rs:
        names += [n for n in r.table.names if n not in names and not is_bias_parameter(n)]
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
            c = METHOD_COLOURS.get(r.method, f"C{j}")
            a.plot([j, j], ci, color=c, lw=4, solid_capstyle="butt", alpha=0.6)
            a.plot([j, j], [t.values[i] - hc, t.values[i] + hc], color="k", lw=1)
            a.plot(j, t.values[i], "o", color=c, ms=5)
        if truth and truth.get(name) is not None:
            a.axhline(float(truth[name]), color="k", lw=1.0, ls="--")
        a.set_xticks(range(len(rs)))
        a.set_xticklabels([r.method for r in rs])
        a.set_xlim(-0.7, len(rs) - 0.3)
        a.set_title(name, fontsize="small")
        a.grid(True, axis="y", alpha=0.3)
        a.yaxis.set_major_locator(MaxNLocator(5))
        a.tick_params(axis="y", labelsize="x-small")
    if names:
        t0 = rs[0].table
        fig.suptitle(f"{rs[0].model}: estimates with {t0.confidence:.0%} intervals "
                     f"(thick: {t0.cov_type}, thin: conventional" + ("; dashed: truth)" if truth else ")"),
                     fontsize="small")
    if ax is None:
        h_in = fig.get_figheight()
        fig.subplots_adjust(left=0.1, right=0.98, top=1 - 0.65 / h_in, bottom=0.35 / h_in, wspace=0.7,
                            hspace=0.55)
    return fig
