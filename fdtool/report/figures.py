"""The figures of a flight report, as PNG bytes.

The stage owners' plotting functions are used when their modules provide them
(``fdtool.plotting.maneuvers``, ``.compat``, ``.estimation``, ``.frequency``); the
report's own ones (:mod:`fdtool.plotting.report`, :mod:`fdtool.plotting.timeline`)
are the fallback.  A figure that cannot be drawn becomes a warning in the report,
never a failed flight: the numbers are the product, the figures the evidence.
"""

from __future__ import annotations

import base64
import importlib
import io
import re
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..errors import DataQualityWarning  # noqa: E402


@dataclass(frozen=True)
class ReportFigure:
    """One figure of the report.

    Attributes
    ----------
    name : str
        File name under ``figures/`` (``timeline.png``).
    title, caption : str
        Shown above / below the figure in the report.
    png : bytes
        The image.
    section : str
        Report section it belongs to (``maneuvers``, ``compat``, ``derivatives``, ``history``).
    """

    name: str
    title: str
    caption: str
    png: bytes
    section: str

    @property
    def data_uri(self) -> str:
        """``data:image/png;base64,...`` for embedding in the HTML."""
        return "data:image/png;base64," + base64.b64encode(self.png).decode("ascii")


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def _external(module: str, names: Sequence[str]) -> Callable[..., Any] | None:
    """The first of ``names`` that ``fdtool.plotting.<module>`` defines, or None."""
    try:
        mod = importlib.import_module(f"fdtool.plotting.{module}")
    except ImportError:
        return None
    for n in names:
        fn = getattr(mod, n, None)
        if callable(fn):
            return fn
    return None


def _png(fig: Any, dpi: int) -> bytes:
    buf = io.BytesIO()
    # no metadata: the same figure gives the same bytes on every run
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def _draw(preferred: Callable[..., Any] | None, fallback: Callable[..., Any], *args: Any, **kw: Any) -> Any:
    """Call the stage owner's plot, falling back to the report's own when theirs fails."""
    if preferred is not None:
        try:
            fig = preferred(*args, **kw)
            if fig is not None and hasattr(fig, "savefig"):
                return fig
        except Exception:  # their plot does not take this input: use ours, say nothing
            plt.close("all")
    return fallback(*args, **kw)


def history_of(result: Any) -> Any:
    """The recursive estimate history a result carries (``extra["history"]``), or None.

    Either an :class:`fdtool.estimation.recursive.EstimateHistory` or a mapping with
    ``time``, ``values``, ``stderr``, ``names``.
    """
    extra = getattr(result, "extra", None) or {}
    h = extra.get("history")
    if h is None:
        return None
    if isinstance(h, Mapping) and "time" in h and "values" in h:
        return h
    if hasattr(h, "times") and hasattr(h, "values") and hasattr(h, "stderr"):
        return h
    return None


def _history_mapping(h: Any) -> Mapping[str, Any]:
    """A history as the mapping :func:`fdtool.plotting.report.plot_estimate_history` takes."""
    if isinstance(h, Mapping):
        return h
    return {"time": h.times, "values": h.values, "stderr": h.stderr, "names": list(h.names)}


def make_figures(outcome: Any, truth: Mapping[str, Any] | None = None, dpi: int = 100) -> list[ReportFigure]:
    """All figures of one flight.

    Parameters
    ----------
    outcome : FlightOutcome
        A successful outcome (``flight``, ``segments``, ``compat``, ``results``).
    truth : mapping, optional
        The simulator's truth (``derivatives`` by name) to draw beside the estimates.
    dpi : int
        Resolution.
    """
    from ..plotting.report import plot_estimate_history, plot_estimates, plot_model_fit
    from ..plotting.timeline import plot_timeline

    figs: list[ReportFigure] = []
    from .truth import comparable_truth

    truth_d = comparable_truth(truth, (n for r in outcome.results for n in r.table.names))

    def add(name: str, title: str, caption: str, section: str, make: Callable[[], Any]) -> None:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # matplotlib layout chatter is not a data warning
                fig = make()
            figs.append(ReportFigure(_safe(name), title, caption, _png(fig, dpi), section))
        except Exception as e:
            plt.close("all")
            warnings.warn(f"figure {name} could not be drawn: {type(e).__name__}: {e}", DataQualityWarning,
                          stacklevel=2)

    flight, segs = outcome.flight, list(outcome.segments)
    if flight is not None:
        add("timeline.png", "Time histories with maneuvers marked",
            "Controls, air data, rates, attitude, airspeed and specific forces of the analysed (corrected) "
            "flight; shaded bands are the maneuvers, coloured by rating (numbers as in the maneuver table).",
            "maneuvers", lambda: plot_timeline(flight, segs))

    if outcome.compat is not None:
        recon = _external("compat", ("plot_compat", "plot_reconstruction"))
        if recon is not None:
            add("compat_reconstruction.png", "Data compatibility: measured versus reconstructed",
                "Air data and attitude measured and reconstructed from the kinematic equations with the "
                "estimated instrument errors, over the maneuvers fitted.",
                "compat", lambda: recon(outcome.compat))
        resid = _external("compat", ("plot_compat_residuals", "plot_residuals"))
        add("compat_residuals.png", "Data compatibility: residuals",
            "Measured minus reconstructed outputs; with the instrument errors removed they should be noise.",
            "compat", lambda: _draw(resid, _plot_compat_fallback, outcome.compat))

    fit_theirs = _external("estimation", ("plot_fit", "plot_model_fit", "plot_measured_modelled"))
    fd_theirs = _external("frequency", ("plot_fd_fit",))
    hist_theirs = _external("frequency", ("plot_estimate_history",))
    by_model: dict[str, list[Any]] = {}
    for r in outcome.results:
        by_model.setdefault(r.model, []).append(r)
    for model, rs in by_model.items():
        add(f"estimates_{model}.png", f"{model}: estimates with intervals, methods side by side",
            "Each parameter with its confidence interval (the standard error the tables call 'used'); "
            + ("black bars: simulation truth." if any(n in truth_d for r in rs for n in r.table.names) else ""),
            "derivatives", lambda rs=rs: plot_estimates(rs, truth=truth_d or None))
        for r in rs:
            if r.measured is None or r.modelled is None:
                continue
            if r.method == "fd":
                add(f"fit_{model}_{r.method}.png", f"{model} (fd): magnitude and phase of the transforms",
                    "Measured and modelled finite Fourier transforms at the analysis frequencies.",
                    "derivatives", lambda r=r: _draw(fd_theirs, plot_model_fit, r))
            else:
                add(f"fit_{model}_{r.method}.png", f"{model} ({r.method}): measured versus modelled, residuals",
                    "Measured output and the model's prediction over the maneuvers used; residuals below.",
                    "derivatives", lambda r=r: _draw(fit_theirs, plot_model_fit, r))
    for r in outcome.results:
        h = history_of(r)
        if h is None:
            continue
        names = list(_history_mapping(h).get("names", ()))
        tr = {n: truth_d[n] for n in names if n in truth_d} or None
        seg = (getattr(r, "extra", None) or {}).get("history_segment")
        where = f" from {seg[0]:.1f} s to {seg[1]:.1f} s (the maneuvers of the fit and what lies between)" if seg else ""
        add(f"history_{r.model}_{r.method}.png", f"{r.model}: recursive frequency-domain estimate histories ± σ",
            f"Estimates of the recursive Fourier transform as data accumulate{where}, with ±σ bands "
            "(dashed: truth where known); they should settle on the batch estimate.",
            "history", lambda h=h, tr=tr: _draw(hist_theirs, lambda hh, t: plot_estimate_history(_history_mapping(hh), t),
                                                h, tr))
    return figs


def _plot_compat_fallback(compat: Any) -> Any:
    """Residual statistics of the compatibility fit per output (when the compat module has no plot)."""
    import numpy as np

    res = getattr(compat, "residuals", None)
    if hasattr(res, "to_dict") and not isinstance(res, Mapping):
        res = res.to_dict(orient="index") if hasattr(res, "index") else res.to_dict()
    if not isinstance(res, Mapping) or not res:
        raise ValueError("the compatibility result has no residual statistics")
    names = list(res)
    rms = [float((res[n] or {}).get("rms", np.nan)) if isinstance(res[n], Mapping) else float(res[n]) for n in names]
    mean = [float((res[n] or {}).get("mean", np.nan)) if isinstance(res[n], Mapping) else np.nan for n in names]
    fig, ax = plt.subplots(figsize=(6, 3))
    x = np.arange(len(names))
    ax.bar(x - 0.2, rms, 0.4, label="rms")
    ax.bar(x + 0.2, mean, 0.4, label="mean")
    ax.set_xticks(x)
    ax.set_xticklabels(names)
    ax.set_title("Compatibility residuals per output (SI units)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, axis="y", lw=0.3)
    fig.subplots_adjust(left=0.12, right=0.98, top=0.9, bottom=0.15)
    return fig
