"""The figures of a flight report, as PNG bytes.

Each figure is drawn by its stage's plotting module (``fdtool.plotting.timeline``,
``.compat``, ``.estimation``, ``.frequency``).  A figure that cannot be drawn
becomes a warning in the report, never a failed flight: the numbers are the
product, the figures the evidence.

Figures are drawn under :data:`REPORT_STYLE`: a title whose position is fixed
spares matplotlib a layout pass over every tick label of every axes, which was a
third of the drawing time of a report.  Drawing is matplotlib's Python and holds
the interpreter, so the figures of a flight are drawn by two forked processes
where that is safe (:mod:`fdtool.parallel`); the PNG bytes are the same either way.
"""

from __future__ import annotations

import base64
import functools
import io
import re
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import matplotlib
import matplotlib.pyplot as plt

from ..errors import DataQualityWarning
from ..parallel import fork_start, local_processes

#: matplotlib settings of every report figure (see the module notes)
REPORT_STYLE = {"axes.titley": 1.0, "axes.titlepad": 4.0}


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
        Report section it belongs to (``maneuvers``, ``compat``, or ``model:<name>``: the section of one
        model, whose table, residuals and histories are shown together).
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


def _png(fig: Any, dpi: int) -> bytes:
    buf = io.BytesIO()
    # no metadata: the same figure gives the same bytes on every run
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def _render(make: Callable[[], Any], dpi: int) -> tuple[bytes | None, str]:
    """PNG of the figure ``make()`` draws, or ``(None, reason)`` when it cannot be drawn."""
    try:
        with warnings.catch_warnings(), matplotlib.rc_context(REPORT_STYLE):
            warnings.simplefilter("ignore")  # matplotlib layout chatter is not a data warning
            return _png(make(), dpi), ""
    except Exception as e:
        plt.close("all")
        return None, f"{type(e).__name__}: {e}"


def _flight_figures(flight: Any, segs: Sequence[Any], compat: Any) -> list[tuple[tuple[str, str, str, str],
                                                                            Callable[[], Any]]]:
    """The figures of the flight itself (time histories, data compatibility): ``((name, title, caption,
    section), make)`` each.  They need no estimate, so they can be drawn while estimation runs."""
    from ..plotting.compat import plot_compat, plot_compat_residuals
    from ..plotting.timeline import plot_timeline

    out: list[tuple[tuple[str, str, str, str], Callable[[], Any]]] = []
    if flight is not None:
        out.append((("timeline.png", "Time histories with maneuvers marked",
                     "Controls, air data, rates, attitude, airspeed and specific forces of the analysed "
                     "(corrected) flight; shaded bands are the maneuvers, coloured by rating (numbers as in the "
                     "maneuver table).", "maneuvers"), lambda: plot_timeline(flight, segs)))
    if compat is not None:
        out.append((("compat_reconstruction.png", "Data compatibility: measured versus reconstructed",
                     "Air data and attitude measured and reconstructed from the kinematic equations with the "
                     "estimated instrument errors, over the maneuvers fitted.", "compat"),
                    lambda: plot_compat(compat)))
        out.append((("compat_residuals.png", "Data compatibility: residuals",
                     "Measured minus reconstructed outputs; with the instrument errors removed they should be "
                     "noise.", "compat"), lambda: plot_compat_residuals(compat)))
    return out


def _model_based_figures(r: Any) -> list[tuple[tuple[str, str, str, str], Callable[[], Any]]]:
    """The figures of one model-based result (``oe``, ``fdoe``, ``tf``): ``((name, title, caption, section), make)``."""
    from ..plotting.freqresp import plot_convergence, plot_model_fit, plot_prediction, plot_whiteness

    tag = f"{r.model}_{r.method}"
    out: list[tuple[tuple[str, str, str, str], Callable[[], Any]]] = []
    if r.time is not None:
        out.append(((f"fit_{tag}.png", f"{r.model} ({r.method}): measured and model outputs",
                     "Every fitted output measured (black) and simulated by the identified model (dashed), the "
                     "maneuvers joined end to end.", "derivatives"), lambda: plot_model_fit(r)))
        out.append(((f"whiteness_{tag}.png", f"{r.model} ({r.method}): residual autocorrelation",
                     "Autocorrelation of each output's residuals with the 95 % band of white noise (±1.96/√N) and "
                     "the Ljung–Box p-value; coloured residuals are why the corrected σ exceeds the Cramér–Rao "
                     "bound.", "derivatives"), lambda: plot_whiteness(r)))
    else:
        out.append(((f"fit_{tag}.png", f"{r.model} ({r.method}): frequency response, measured and model",
                     "Magnitude and phase of the measured frequency response with its random-error band and "
                     "coherence, and the identified model's response.", "derivatives"), lambda: plot_model_fit(r)))
    for k, pred in enumerate((r.extra or {}).get("predictions", ()), 1):
        out.append(((f"prediction_{tag}_{k}.png", f"{r.model} ({r.method}): prediction of {pred.maneuver} (not fitted)",
                     "A maneuver held out of the fit (verify in the model's [fit] table) predicted with the fitted "
                     "parameters, its initial states and own biases re-estimated; Theil's U per output (below 0.3: "
                     "good).", "derivatives"), lambda pred=pred: plot_prediction(pred)))
    out.append(((f"convergence_{tag}.png", f"{r.model} ({r.method}): convergence",
                 "Likelihood cost at each iteration of the Gauss–Newton / Levenberg–Marquardt search.",
                 "derivatives"), lambda: plot_convergence(r)))
    return out


def start_flight_figures(flight: Any, segments: Sequence[Any], compat: Any, dpi: int = 100) -> "StartedFigures":
    """Start drawing the time-history and compatibility figures in a forked worker and return at once.

    The pipeline calls this once the flight is corrected and its maneuvers found, then
    estimates the derivatives on this core while the worker draws; :func:`make_figures`
    collects the images (``early=``).  Where forking is not safe they are drawn when
    collected, in this process.
    """
    jobs = _flight_figures(flight, list(segments), compat)
    return StartedFigures([spec for spec, _ in jobs],
                          fork_start(functools.partial(_render, dpi=dpi), [make for _, make in jobs], workers=1))


def make_figures(outcome: Any, truth: Mapping[str, Any] | None = None, dpi: int = 100,
                 processes: int | None = None, history: Callable[[Any], Any] | None = None,
                 early: "StartedFigures | None" = None, chord_m: float | None = None,
                 histories_ready: Callable[[], None] | None = None) -> list[ReportFigure]:
    """All figures of one flight (:func:`start_figures`, then waiting for them)."""
    return start_figures(outcome, truth, dpi, processes, history, early, chord_m, histories_ready).get()


class StartedFigures:
    """Figures being drawn (:func:`start_figures`); :meth:`get` waits for them.

    ``pending`` draws every figure but those at ``later`` (indices into ``specs``, the
    ones waiting for their estimate histories); ``start_later()`` starts those and
    returns their pending jobs.
    """

    def __init__(self, specs: list[tuple[str, str, str, str]], pending: Any,
                 early: "StartedFigures | None" = None, later: Sequence[int] = (),
                 start_later: Callable[[], Any] | None = None) -> None:
        self._specs, self._pending, self._early = specs, pending, early
        self._later_idx = list(later)
        self._now = sorted(set(range(len(specs))) - set(self._later_idx))
        self._start_later = start_later
        self._later: Any = None

    def cancel(self) -> None:
        """Stop drawing (the outputs are not wanted any more)."""
        self._pending.cancel()
        if self._later is not None:
            self._later.cancel()
        if self._early is not None:
            self._early.cancel()

    def get(self) -> list[ReportFigure]:
        """The figures, in report order; one that could not be drawn is a warning."""
        # the figures started earlier (the flight's own) come first, as in the report
        figs: list[ReportFigure] = self._early.get() if self._early is not None else []
        if self._later_idx:
            assert self._start_later is not None
            self._later = self._start_later()  # started while the others are still being drawn
        outs: list[Any] = [None] * len(self._specs)
        for i, o in zip(self._now, self._pending.get()):
            outs[i] = o
        if self._later is not None:
            for i, o in zip(self._later_idx, self._later.get()):
                outs[i] = o
        for (name, title, caption, section), (png, why) in zip(self._specs, outs):
            if png is None:
                warnings.warn(f"figure {name} could not be drawn: {why}", DataQualityWarning, stacklevel=2)
            else:
                figs.append(ReportFigure(name, title, caption, png, section))
        return figs


def start_figures(outcome: Any, truth: Mapping[str, Any] | None = None, dpi: int = 100,
                  processes: int | None = None, history: Callable[[Any], Any] | None = None,
                  early: "StartedFigures | None" = None, chord_m: float | None = None,
                  histories_ready: Callable[[], None] | None = None) -> StartedFigures:
    """Start drawing all figures of one flight and return at once (the caller writes the tables meanwhile).

    Parameters
    ----------
    outcome : FlightOutcome
        A successful outcome (``flight``, ``segments``, ``compat``, ``results``).
    truth : mapping, optional
        The simulator's truth (``derivatives`` by name) to draw beside the estimates.
    dpi : int
        Resolution, dots per inch.
    processes : int, optional
        Processes drawing the figures (default: :func:`fdtool.parallel.local_processes`).
    history : callable, optional
        ``history(result)`` -> the estimate history of a frequency-domain result
        (:func:`fdtool.estimation.history.estimate_history`), computed in the figure's job.
    early : StartedFigures, optional
        The time-history and compatibility figures, started by :func:`start_flight_figures`
        while the derivatives were being estimated.
    chord_m : float, optional
        Mean aerodynamic chord, m, for the truth's α̇ folding (:func:`fdtool.report.truth.comparable_truth`).
    histories_ready : callable, optional
        Waits until ``history`` can answer at once (the pipeline computes the histories in
        a worker during estimation): the history figures are started after it returns,
        the others at once, so they do not wait for the histories.
    """
    from ..plotting.estimation import plot_estimates, plot_fit
    from ..plotting.frequency import plot_estimate_history, plot_fd_fit
    from ..plotting.residuals import plot_residual_whiteness
    from .truth import comparable_truth

    specs: list[tuple[str, str, str, str]] = []
    makers: list[Callable[[], Any]] = []
    waits: list[bool] = []  # drawn only once histories_ready() has returned
    truth_d = comparable_truth(truth, (n for r in outcome.results for n in r.table.names), chord_m)

    def add(name: str, title: str, caption: str, section: str, make: Callable[[], Any],
            wait: bool = False) -> None:
        specs.append((_safe(name), title, caption, section))
        makers.append(make)
        waits.append(wait and histories_ready is not None)

    if early is None:
        for spec, make in _flight_figures(outcome.flight, list(outcome.segments), outcome.compat):
            add(*spec, make)

    by_model: dict[str, list[Any]] = {}
    for r in outcome.results:
        by_model.setdefault(r.model, []).append(r)
    for model, rs in by_model.items():
        has_truth = any(n in truth_d for r in rs for n in r.table.names)
        add(f"estimates_{model}.png", f"{model}: estimates with intervals, methods side by side",
            "Each derivative with its confidence interval (thick: the standard error the tables use; thin: "
            "the conventional one); per-maneuver biases are in the tables only."
            + (" Dashed: simulation truth." if has_truth else ""),
            f"model:{model}", lambda rs=rs: plot_estimates(rs, truth=truth_d or None))
        for r in rs:
            if r.measured is None or r.modelled is None:
                continue
            if "model_fit" in (r.extra or {}):  # oe, fdoe, tf: outputs (or Bode), whiteness, convergence
                for spec, make in _model_based_figures(r):
                    add(*spec, make)
                continue
            if r.method == "fd":
                add(f"fit_{model}_{r.method}.png", f"{model} (fd): magnitude and phase of the transforms",
                    "Measured and modelled finite Fourier transforms at the analysis frequencies, per maneuver "
                    "(on long flights the worst-fitted maneuvers).",
                    f"model:{model}", lambda r=r: plot_fd_fit(r))
            else:
                add(f"fit_{model}_{r.method}.png", f"{model} ({r.method}): measured versus modelled, residuals",
                    "Measured output and the model's prediction over the maneuvers used, joined end to end "
                    "(on long flights the worst-fitted maneuvers); residuals below.",
                    f"model:{model}", lambda r=r: plot_fit(r))
                add(f"residuals_{model}_{r.method}.png", f"{model} ({r.method}): residuals per maneuver and "
                    "their autocorrelation",
                    "Top: measured minus modelled output of each maneuver (on long flights the worst-fitted). "
                    "Bottom: the residuals' autocorrelation with the ±1.96/√N bounds of white noise (grey); "
                    "lags in the shaded band are those the whiteness rule tests. Autocorrelation outside the "
                    "bounds there is structure the model does not explain.",
                    f"model:{model}", lambda r=r: plot_residual_whiteness(r))
    for r in outcome.results:
        if history is None or not r.has_history:
            continue
        tr = {n: truth_d[n] for n in r.table.names if n in truth_d} or None
        draw = (lambda r=r, tr=tr: plot_estimate_history(history(r), tr))
        add(f"history_{r.model}_{r.method}.png", f"{r.model}: recursive frequency-domain estimate histories ± σ",
            "Estimates of the recursive Fourier transform as data accumulate, from the first maneuver of the "
            "fit over the maneuvers and what lies between (the time axis shows the span), with ±σ bands "
            "(dashed: truth where known); they should settle on the batch estimate.",
            f"model:{r.model}", draw, wait=True)
    render = functools.partial(_render, dpi=dpi)
    now = [i for i, w in enumerate(waits) if not w]
    later = [i for i, w in enumerate(waits) if w]

    def start(idx: Sequence[int]) -> Any:
        # two background workers where that is safe; otherwise drawn in this process when collected
        n = local_processes(processes, len(idx))
        return fork_start(render, [makers[i] for i in idx], workers=n if n > 1 else 0)

    def start_later() -> Any:
        assert histories_ready is not None
        histories_ready()
        return start(later)

    return StartedFigures(specs, start(now), early, later, start_later)
