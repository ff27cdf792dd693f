"""Figures of the model-based methods: Bode plots with coherence, output-error fits, predictions, whiteness.

One function per figure, ``plot_x(obj, ax=None) -> Figure``; :func:`model_fit_figures`
lists the figures of one ``oe``/``fdoe``/``tf`` result for ``fdtool estimate``.
"""

from __future__ import annotations

from typing import Any, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

__all__ = ["plot_bode", "plot_model_fit", "plot_prediction", "plot_whiteness", "plot_convergence",
           "model_fit_figures"]

_MODEL_COLOUR = "tab:red"


def _axes(ax: Any, n: int, figsize: tuple[float, float], sharex: bool = True) -> tuple[Figure, list[Any]]:
    if ax is None:
        fig, axs = plt.subplots(n, 1, sharex=sharex, figsize=figsize, squeeze=False)
        return fig, list(axs[:, 0])
    axs = list(ax) if isinstance(ax, (list, tuple, np.ndarray)) else [ax]
    if len(axs) < n:
        raise ValueError(f"this figure needs {n} axes, got {len(axs)}")
    return axs[0].figure, axs[:n]


def plot_bode(fr: Any, output: str | None = None, input: str | None = None,  # noqa: A002
              model: Any = None, ax: Sequence[Any] | None = None, confidence: float = 0.95,
              title: str | None = None) -> Figure:
    """Magnitude (dB), phase (deg) and coherence of one frequency response, with its random-error band.

    Parameters
    ----------
    fr : FrequencyResponse
        :func:`fdtool.dsp.freqresp.frequency_response`.
    output, input : str, optional
        The pair (default: the first of each).
    model : array_like or EstimationResult, optional
        A model response at ``fr.frequency_hz`` (complex, output units per input unit), or a
        frequency-domain fit whose ``extra["model_response"]`` is drawn.
    ax : three matplotlib Axes, optional
    confidence : float
        Level of the random-error band (Student t, :meth:`FrequencyResponse.bounds`).
    title : str, optional

    Returns
    -------
    Figure
    """
    j, i = fr.index(output or fr.outputs[0], input or fr.inputs[0])
    fig, (am, ap, ac) = _axes(ax, 3, (7.5, 7.0))
    f = fr.frequency_hz
    H = fr.H[:, j, i]
    ok = np.isfinite(H)
    mag = 20 * np.log10(np.abs(np.where(ok, H, np.nan)))
    ph = np.full(f.size, np.nan)
    if np.any(ok):
        ph[ok] = np.degrees(np.unwrap(np.angle(H[ok])))
    em, ep = fr.bounds(confidence)
    em, ep = em[:, j, i], np.degrees(ep[:, j, i])
    am.semilogx(f, mag, color="k", lw=1.0, label="measured")
    # where the coherence is near zero the error is unbounded: draw at most ±20 dB and ±180°
    # (a band that wide says "no information here" as well as an infinite one)
    lo = 20 * np.log10(np.clip(1.0 - em, 0.1, None)) + mag
    hi = 20 * np.log10(np.clip(1.0 + em, None, 10.0)) + mag
    am.fill_between(f, lo, hi, color="0.75", alpha=0.6, lw=0, label=f"{confidence:.0%} random error")
    ap.semilogx(f, ph, color="k", lw=1.0)
    ep = np.minimum(ep, 180.0)
    ap.fill_between(f, ph - ep, ph + ep, color="0.75", alpha=0.6, lw=0)
    g = fr.coherence[:, j] if fr.H.shape[2] == 1 else fr.partial_coherence[:, j, i]
    ac.semilogx(f, g, color="k", lw=1.0, label="coherence" if fr.H.shape[2] == 1 else "partial coherence")
    ac.axhline(0.6, color="0.5", lw=0.6, ls=":", label="0.6 (CIFER's guideline)")
    Hm = None
    if model is not None:
        Hm = np.asarray(model.extra.get("model_response")) if hasattr(model, "extra") else np.asarray(model)
        if Hm.ndim == 3:
            Hm = Hm[:, j, i]
        if Hm.shape == f.shape:
            am.semilogx(f, 20 * np.log10(np.abs(Hm)), color=_MODEL_COLOUR, lw=1.2, ls="--", label="model")
            phm = np.degrees(np.unwrap(np.angle(Hm)))
            if np.any(ok):  # the same branch of the phase as the measurement
                phm += 360.0 * np.round(np.nanmedian(ph[ok] - phm[ok]) / 360.0)
            ap.semilogx(f, phm, color=_MODEL_COLOUR, lw=1.2, ls="--")
    am.set_ylabel("magnitude (dB)")
    ap.set_ylabel("phase (deg)")
    ac.set_ylabel("γ²")
    ac.set_ylim(0, 1.05)
    ac.set_xlabel("frequency (Hz)")
    for a in (am, ap, ac):
        a.grid(True, which="both", alpha=0.3)
    am.legend(fontsize="small", loc="best")
    ac.legend(fontsize="small", loc="lower left")
    am.set_title(title or f"{fr.outputs[j]} / {fr.inputs[i]}", fontsize="medium")
    fig.tight_layout()
    return fig


def plot_model_fit(result: Any, ax: Sequence[Any] | None = None) -> Figure:
    """Measured and modelled outputs of an output-error fit, one panel per output, maneuvers joined.

    A frequency-domain result (``fdoe``, ``tf``) is drawn as the Bode plot of its measured
    frequency response against the model (:func:`plot_bode`).

    Parameters
    ----------
    result : EstimationResult
    ax : sequence of matplotlib Axes, optional
        One per output.
    """
    if result.time is None:
        fr = (result.extra or {}).get("frequency_response")
        if fr is None:
            fig, a = plt.subplots()
            a.text(0.5, 0.5, "no measured frequency response", ha="center", transform=a.transAxes)
            return fig
        return plot_bode(fr, model=result, ax=ax, title=f"{result.model} ({result.method}): measured vs model")
    outs = list((result.extra or {}).get("outputs") or [f"y{j}" for j in range(np.shape(result.measured)[1])])
    fit = (result.extra or {}).get("model_fit")
    units = list(getattr(fit, "output_units", ()) or [""] * len(outs))
    z, y, t = np.asarray(result.measured), np.asarray(result.modelled), np.asarray(result.time)
    fig, axs = _axes(ax, len(outs), (9.0, 1.6 * len(outs) + 0.8))
    slices = [slice(a, b) for a, b in (result.segment_slices or [(0, len(t))])]
    x0 = 0.0
    for k, s in enumerate(slices):
        x = t[s] - t[s][0] + x0
        for jj, a in enumerate(axs):
            a.plot(x, z[s, jj], color="k", lw=0.8, label="measured" if k == 0 else None)
            a.plot(x, y[s, jj], color=_MODEL_COLOUR, lw=1.0, ls="--", label="model" if k == 0 else None)
            if k:
                a.axvline(x0, color="0.6", lw=0.6, ls=":")
        x0 = float(x[-1]) + (float(t[1] - t[0]) if t.size > 1 else 0.0)
    for jj, a in enumerate(axs):
        a.set_ylabel(f"{outs[jj]}" + (f" ({units[jj]})" if jj < len(units) and units[jj] else ""), fontsize="small")
        a.grid(True, alpha=0.3)
    axs[0].legend(fontsize="small", loc="upper right")
    axs[-1].set_xlabel("time in the maneuvers, joined (s)" if len(slices) > 1 else "time from maneuver start (s)")
    axs[0].set_title(f"{result.model} ({result.method}): measured and model outputs", fontsize="medium")
    fig.tight_layout()
    return fig


def plot_prediction(prediction: Any, ax: Sequence[Any] | None = None) -> Figure:
    """Measured and predicted outputs of a maneuver not used in the fit, with Theil's U per output.

    Parameters
    ----------
    prediction : Prediction
        :func:`fdtool.estimation.verify.predict_maneuver`.
    ax : sequence of matplotlib Axes, optional
    """
    n = len(prediction.outputs)
    fig, axs = _axes(ax, n, (9.0, 1.6 * n + 0.8))
    t = prediction.time - prediction.time[0]
    for j, a in enumerate(axs):
        a.plot(t, prediction.measured[:, j], color="k", lw=0.8, label="measured")
        a.plot(t, prediction.predicted[:, j], color="tab:green", lw=1.0, ls="--", label="prediction")
        a.set_ylabel(prediction.outputs[j], fontsize="small")
        a.text(0.99, 0.95, f"U = {prediction.theil[j]:.3f}", transform=a.transAxes, ha="right", va="top",
               fontsize="small")
        a.grid(True, alpha=0.3)
    axs[0].legend(fontsize="small", loc="upper left")
    axs[-1].set_xlabel("time from maneuver start (s)")
    axs[0].set_title(f"{prediction.model}: prediction of {prediction.maneuver or 'a maneuver'} (not fitted)",
                     fontsize="medium")
    fig.tight_layout()
    return fig


def plot_whiteness(result: Any, ax: Sequence[Any] | None = None) -> Figure:
    """Residual autocorrelation of each output with the ±1.96/√N band and the Ljung–Box p-value."""
    fit = (result.extra or {}).get("model_fit")
    wh = list(getattr(fit, "whiteness", ()) or ())
    if not wh:
        fig, a = plt.subplots()
        a.text(0.5, 0.5, "no residual whiteness (frequency-domain fit)", ha="center", transform=a.transAxes)
        return fig
    fig, axs = _axes(ax, len(wh), (7.0, 1.3 * len(wh) + 0.8))
    for a, w in zip(axs, wh):
        a.vlines(w.lags, 0, w.acf, color="k", lw=1.2)
        a.axhline(0, color="0.5", lw=0.5)
        a.axhspan(-w.bound, w.bound, color="0.85", lw=0)
        a.set_ylabel(w.output, fontsize="small")
        a.text(0.99, 0.92, f"Ljung–Box p = {w.p_value:.2g}", transform=a.transAxes, ha="right", va="top",
               fontsize="small")
        a.set_ylim(-1.05, 1.05)
    axs[-1].set_xlabel("lag (samples)")
    axs[0].set_title(f"{result.model} ({result.method}): residual autocorrelation, 95 % band of white noise",
                     fontsize="medium")
    fig.tight_layout()
    return fig


def plot_convergence(result: Any, ax: Any = None) -> Figure:
    """The likelihood cost over the iterations of a model-based fit."""
    fit = (result.extra or {}).get("model_fit")
    hist = list(getattr(fit, "history", ()) or ())
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.0, 3.0))
    else:
        fig = ax.figure
    it = [h["iteration"] for h in hist]
    ax.plot(it, [h["cost"] for h in hist], "o-", color="k", ms=3)
    ax.set_xlabel("iteration")
    ax.set_ylabel("cost")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"{result.model} ({result.method}): {getattr(fit, 'message', '')}", fontsize="small")
    fig.tight_layout()
    return fig


def model_fit_figures(result: Any) -> list[tuple[str, Figure]]:
    """The figures of one model-based result as ``(suffix, Figure)``: fit, whiteness (time domain), convergence."""
    figs = [("fit", plot_model_fit(result))]
    if result.time is not None:
        figs.append(("whiteness", plot_whiteness(result)))
    figs.append(("convergence", plot_convergence(result)))
    return figs
