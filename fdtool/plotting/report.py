"""Report figures that the stage owners' plotting modules do not provide.

* :func:`plot_model_fit` — measured versus modelled output and residuals of one fit
  (time domain), or magnitude and phase of the measured and modelled transforms
  (frequency domain);
* :func:`plot_estimates` — every parameter of one model with its confidence interval,
  the methods side by side (and the truth when known);
* :func:`plot_estimate_history` — recursive estimate histories ± σ;
* :func:`plot_campaign` — one derivative across the flights of a campaign.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

METHOD_COLOURS = {"ee": "#1f77b4", "fd": "#d62728"}


def plot_model_fit(result: Any, ax: Any = None) -> Figure:
    """Measured vs modelled output of one fit, with the residuals below.

    Parameters
    ----------
    result : EstimationResult
        Needs ``measured`` and ``modelled``; ``time`` (s) for the time domain or
        ``frequency_hz`` (Hz) with complex arrays for the frequency domain.
    ax : Axes, optional
        Draw only the measured/modelled panel into this axes.
    """
    meas = np.asarray(result.measured)
    mod = np.asarray(result.modelled)
    label = f"{result.model} ({result.method})"
    if np.iscomplexobj(meas) or np.iscomplexobj(mod):
        return _plot_fd(result, meas.astype(complex), mod.astype(complex), ax)
    x = np.asarray(result.time) if result.time is not None else np.arange(meas.size, dtype=float)
    if ax is not None:
        fig, axes = ax.figure, [ax]
    else:
        fig, a = plt.subplots(2, 1, sharex=True, figsize=(10, 4.2), gridspec_kw={"height_ratios": [2, 1]})
        axes = list(a)
    # the fit concatenates segments: break the line at gaps so segments are not joined
    gap = np.r_[False, np.diff(x) > 5 * np.median(np.diff(x))] if x.size > 2 else np.zeros(x.size, bool)
    xs = np.where(gap, np.nan, x)
    axes[0].plot(xs, meas, ".", ms=1.5, color="0.3", label="measured")
    axes[0].plot(xs, np.where(gap, np.nan, mod), lw=1.0, color=METHOD_COLOURS.get(result.method, "C0"),
                 label="model")
    r2 = result.fit.get("r2") if hasattr(result, "fit") else None
    axes[0].set_title(label + (f", R² = {float(r2):.3f}" if r2 is not None else ""), fontsize=9)
    axes[0].legend(fontsize=7, loc="upper right")
    axes[0].set_ylabel(result.model, fontsize=8)
    axes[0].grid(True, lw=0.3)
    if len(axes) > 1:
        res = meas - mod
        axes[1].plot(xs, np.where(gap, np.nan, res), lw=0.6, color="0.2")
        axes[1].axhline(0, color="k", lw=0.5)
        axes[1].set_ylabel("residual", fontsize=8)
        axes[1].set_xlabel("time [s]" if result.time is not None else "sample")
        axes[1].grid(True, lw=0.3)
    # fixed margins: tight_layout costs more than drawing the figure on a busy machine
    fig.subplots_adjust(left=0.09, right=0.98, top=0.92, bottom=0.12, hspace=0.12)
    return fig


def _plot_fd(result: Any, meas: np.ndarray, mod: np.ndarray, ax: Any) -> Figure:
    f = np.asarray(result.frequency_hz) if result.frequency_hz is not None else np.arange(meas.size, dtype=float)
    if ax is not None:
        fig, axes = ax.figure, [ax]
    else:
        fig, a = plt.subplots(2, 1, sharex=True, figsize=(10, 4.2))
        axes = list(a)
    axes[0].plot(f, np.abs(meas), "o", ms=2.5, color="0.3", label="measured")
    axes[0].plot(f, np.abs(mod), lw=1.0, color=METHOD_COLOURS.get(result.method, "C3"), label="model")
    axes[0].set_ylabel("|transform|", fontsize=8)
    axes[0].set_title(f"{result.model} ({result.method}): magnitude and phase", fontsize=9)
    axes[0].legend(fontsize=7)
    axes[0].grid(True, lw=0.3)
    if len(axes) > 1:
        axes[1].plot(f, np.degrees(np.angle(meas)), "o", ms=2.5, color="0.3")
        axes[1].plot(f, np.degrees(np.angle(mod)), lw=1.0, color=METHOD_COLOURS.get(result.method, "C3"))
        axes[1].set_ylabel("phase [deg]", fontsize=8)
        axes[1].set_xlabel("frequency [Hz]")
        axes[1].grid(True, lw=0.3)
    fig.subplots_adjust(left=0.09, right=0.98, top=0.92, bottom=0.12, hspace=0.12)
    return fig


def plot_estimates(results: Sequence[Any], truth: Mapping[str, float] | None = None, ax: Any = None) -> Figure:
    """Estimates with their confidence intervals, the methods side by side, one panel per parameter.

    Parameters differ by orders of magnitude (a bias next to a damping derivative),
    so each gets its own panel and scale.

    Parameters
    ----------
    results : sequence of EstimationResult
        Results of one model by one or several methods.
    truth : mapping, optional
        Known values by parameter name (simulation truth), drawn as dashed lines.
    ax : Axes, optional
        Draw all parameters into this one axes (shared scale) instead of panels.
    """
    names: list[str] = []
    for r in results:
        for n in r.table.names:
            if n not in names:
                names.append(n)
    k = max(1, len(results))
    if ax is not None:
        fig, axes = ax.figure, None
    else:
        ncol = min(4, max(1, len(names)))
        nrow = int(np.ceil(len(names) / ncol)) if names else 1
        fig, a = plt.subplots(nrow, ncol, figsize=(2.6 * ncol, 2.1 * nrow + 0.6), squeeze=False)
        axes = list(a.ravel())
        for extra in axes[len(names):]:
            extra.set_visible(False)
    for i, n in enumerate(names):
        a = ax if axes is None else axes[i]
        x0 = float(i) if axes is None else 0.0
        for j, r in enumerate(results):
            t = r.table
            if n not in t:
                continue
            q = t.index(n)
            lo, hi = t.conf_int()[q]
            off = x0 + (j - (k - 1) / 2) * 0.3
            a.errorbar([off], [t.values[q]], yerr=[[t.values[q] - lo], [hi - t.values[q]]], fmt="o", ms=4,
                       capsize=3, color=METHOD_COLOURS.get(r.method, f"C{j}"),
                       label=f"{r.method} ({t.confidence:.0%} CI, {t.cov_type} σ)")
        if truth and n in truth and truth[n] is not None:
            a.hlines(float(truth[n]), x0 - 0.4, x0 + 0.4, color="k", lw=1.2, ls="--", label="truth")
        if axes is not None:
            a.set_title(n, fontsize=9)
            a.set_xticks([])
            a.set_xlim(-0.6, 0.6)
            a.tick_params(labelsize=7)
            a.ticklabel_format(axis="y", useOffset=False)
            a.grid(True, axis="y", lw=0.3)
    if axes is None:
        ax.set_xticks(np.arange(len(names)))
        ax.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
    first = ax if axes is None else (axes[0] if names else None)
    if first is not None:
        h, lab = first.get_legend_handles_labels()
        uniq = dict(zip(lab, h))
        fig.legend(list(uniq.values()), list(uniq.keys()), loc="lower center", ncol=len(uniq), fontsize=7,
                   frameon=False)
    model = results[0].model if results else ""
    fig.suptitle(f"{model}: estimates with intervals", fontsize=10, y=0.995)
    h_in = fig.get_figheight()
    fig.subplots_adjust(left=0.08, right=0.98, top=1 - 0.55 / h_in, bottom=0.35 / h_in, wspace=0.6, hspace=0.5)
    return fig


def plot_estimate_history(history: Mapping[str, Any], truth: Mapping[str, float] | None = None,
                          ax: Any = None) -> Figure:
    """Recursive estimate histories with ±σ bands.

    Parameters
    ----------
    history : mapping
        ``time`` (s, length m), ``values`` and ``stderr`` (m × p), ``names`` (p).
    truth : mapping, optional
        Known values by name.
    """
    t = np.asarray(history["time"], dtype=float)
    vals = np.atleast_2d(np.asarray(history["values"], dtype=float))
    se = np.atleast_2d(np.asarray(history["stderr"], dtype=float))
    if vals.shape[0] != t.size:
        vals, se = vals.T, se.T
    names = list(history.get("names", [f"θ{i}" for i in range(vals.shape[1])]))
    p = len(names)
    if ax is not None:
        fig, axes = ax.figure, [ax] * p
    else:
        fig, a = plt.subplots(p, 1, sharex=True, figsize=(10, 1.5 * p + 0.8), squeeze=False)
        axes = list(a[:, 0])
    for i, (a, n) in enumerate(zip(axes, names)):
        a.plot(t, vals[:, i], lw=1.0, label=n)
        a.fill_between(t, vals[:, i] - se[:, i], vals[:, i] + se[:, i], alpha=0.25, lw=0)
        if truth and n in truth:
            a.axhline(float(truth[n]), color="k", lw=0.8, ls="--")
        a.set_ylabel(n, fontsize=8)
        a.grid(True, lw=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("Recursive frequency-domain estimates ± σ", fontsize=10)
    fig.subplots_adjust(left=0.1, right=0.98, top=0.93, bottom=0.08, hspace=0.15)
    return fig


def plot_campaign(rows: Sequence[Mapping[str, Any]], parameter: str, condition: str | None = None,
                  ax: Any = None) -> Figure:
    """One derivative across flights, with intervals, against a flight condition.

    Parameters
    ----------
    rows : sequence of mapping
        Rows of ``summary.csv`` for ``parameter``: ``flight_id``, ``method``, ``value``,
        ``ci_low``, ``ci_high`` and the condition column.
    parameter : str
        Derivative name (title).
    condition : str, optional
        Column to use as abscissa (``V_mps``, ``alpha_deg``); flights in order otherwise.
    """
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 3.2))
    else:
        fig = ax.figure
    flights = sorted({str(r["flight_id"]) for r in rows})
    methods = sorted({str(r["method"]) for r in rows})
    for j, m in enumerate(methods):
        sel = [r for r in rows if str(r["method"]) == m]
        if condition:
            x = np.array([float(r[condition]) for r in sel])
        else:
            x = np.array([flights.index(str(r["flight_id"])) for r in sel], dtype=float) + 0.15 * (j - 0.5)
        v = np.array([float(r["value"]) for r in sel])
        lo = np.array([float(r["ci_low"]) for r in sel])
        hi = np.array([float(r["ci_high"]) for r in sel])
        ax.errorbar(x, v, yerr=np.vstack([v - lo, hi - v]), fmt="o", ms=4, capsize=3,
                    color=METHOD_COLOURS.get(m, f"C{j}"), label=m)
    if not condition:
        ax.set_xticks(np.arange(len(flights)))
        ax.set_xticklabels(flights, rotation=40, ha="right", fontsize=7)
    else:
        ax.set_xlabel(condition)
    ax.set_title(f"{parameter} across flights (95 % intervals)", fontsize=9)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7)
    fig.subplots_adjust(left=0.09, right=0.98, top=0.9, bottom=0.3 if not condition else 0.16)
    return fig
