"""The figures of a flight report, as PNG bytes.

Each figure is drawn by its stage's plotting module (``fdtool.plotting.timeline``,
``.compat``, ``.estimation``, ``.frequency``).  A figure that cannot be drawn
becomes a warning in the report, never a failed flight: the numbers are the
product, the figures the evidence.

Figures are drawn under :data:`REPORT_STYLE`: a title whose position is fixed
spares matplotlib a layout pass over every tick label of every axes, which was a
third of the drawing time of a report.  Drawing is matplotlib's Python and holds
the interpreter, so the figures of a flight are drawn by two forked processes
where that is safe (Linux, the main thread of a process that is not itself a
worker; see :func:`figure_processes`); the PNG bytes are the same either way.
"""

from __future__ import annotations

import base64
import io
import multiprocessing as mp
import re
import threading
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from ..errors import DataQualityWarning  # noqa: E402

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


def _png(fig: Any, dpi: int) -> bytes:
    buf = io.BytesIO()
    # no metadata: the same figure gives the same bytes on every run
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def history_of(result: Any) -> Any:
    """The recursive estimate history a result carries (``extra["history"]``), or None.

    An :class:`fdtool.estimation.recursive.EstimateHistory` (anything with ``names``,
    ``times``, ``values`` and ``stderr``).
    """
    h = (getattr(result, "extra", None) or {}).get("history")
    if h is not None and all(hasattr(h, k) for k in ("names", "times", "values", "stderr")):
        return h
    return None


#: the figure makers of the flight being drawn: forked workers inherit them (closures cannot be pickled)
_MAKERS: list[Callable[[], Any]] = []


def _render(i: int, dpi: int) -> tuple[bytes | None, str]:
    """PNG of ``_MAKERS[i]``, or ``(None, reason)`` when the figure cannot be drawn."""
    try:
        with warnings.catch_warnings(), matplotlib.rc_context(REPORT_STYLE):
            warnings.simplefilter("ignore")  # matplotlib layout chatter is not a data warning
            return _png(_MAKERS[i](), dpi), ""
    except Exception as e:
        plt.close("all")
        return None, f"{type(e).__name__}: {e}"


def figure_processes(requested: int | None = None, n_figures: int = 2) -> int:
    """How many processes draw a report's figures.

    ``requested`` when given (1 = in this process); otherwise 2 when the machine has
    two cores or more, the platform forks, and this is the main thread of a process
    that is not itself a worker (a batch runs flights in parallel already, and forking
    from a threaded or worker process is not safe); else 1.
    """
    if requested is not None:
        return max(1, min(int(requested), n_figures))
    import os

    if (n_figures < 2 or (os.cpu_count() or 1) < 2 or "fork" not in mp.get_all_start_methods()
            or mp.parent_process() is not None or threading.current_thread() is not threading.main_thread()):
        return 1
    return 2


def _render_all(makers: Sequence[Callable[[], Any]], dpi: int, processes: int) -> list[tuple[bytes | None, str]]:
    global _MAKERS
    _MAKERS = list(makers)
    try:
        if processes > 1:
            try:
                with mp.get_context("fork").Pool(processes) as pool:
                    return pool.starmap(_render, [(i, dpi) for i in range(len(_MAKERS))], chunksize=1)
            except (OSError, ValueError) as e:  # no fork here after all: draw them in this process
                warnings.warn(f"figures drawn in one process ({type(e).__name__}: {e})", DataQualityWarning,
                              stacklevel=3)
        return [_render(i, dpi) for i in range(len(_MAKERS))]
    finally:
        _MAKERS = []


def make_figures(outcome: Any, truth: Mapping[str, Any] | None = None, dpi: int = 100,
                 processes: int | None = None) -> list[ReportFigure]:
    """All figures of one flight.

    Parameters
    ----------
    outcome : FlightOutcome
        A successful outcome (``flight``, ``segments``, ``compat``, ``results``).
    truth : mapping, optional
        The simulator's truth (``derivatives`` by name) to draw beside the estimates.
    dpi : int
        Resolution, dots per inch.
    processes : int, optional
        Processes drawing the figures (default: :func:`figure_processes`).
    """
    from ..plotting.compat import plot_compat, plot_compat_residuals
    from ..plotting.estimation import plot_estimates, plot_fit
    from ..plotting.frequency import plot_estimate_history, plot_fd_fit
    from ..plotting.timeline import plot_timeline
    from .truth import comparable_truth

    specs: list[tuple[str, str, str, str]] = []
    makers: list[Callable[[], Any]] = []
    truth_d = comparable_truth(truth, (n for r in outcome.results for n in r.table.names))

    def add(name: str, title: str, caption: str, section: str, make: Callable[[], Any]) -> None:
        specs.append((_safe(name), title, caption, section))
        makers.append(make)

    flight, segs = outcome.flight, list(outcome.segments)
    if flight is not None:
        add("timeline.png", "Time histories with maneuvers marked",
            "Controls, air data, rates, attitude, airspeed and specific forces of the analysed (corrected) "
            "flight; shaded bands are the maneuvers, coloured by rating (numbers as in the maneuver table).",
            "maneuvers", lambda: plot_timeline(flight, segs))

    if outcome.compat is not None:
        add("compat_reconstruction.png", "Data compatibility: measured versus reconstructed",
            "Air data and attitude measured and reconstructed from the kinematic equations with the "
            "estimated instrument errors, over the maneuvers fitted.",
            "compat", lambda: plot_compat(outcome.compat))
        add("compat_residuals.png", "Data compatibility: residuals",
            "Measured minus reconstructed outputs; with the instrument errors removed they should be noise.",
            "compat", lambda: plot_compat_residuals(outcome.compat))

    by_model: dict[str, list[Any]] = {}
    for r in outcome.results:
        by_model.setdefault(r.model, []).append(r)
    for model, rs in by_model.items():
        has_truth = any(n in truth_d for r in rs for n in r.table.names)
        add(f"estimates_{model}.png", f"{model}: estimates with intervals, methods side by side",
            "Each derivative with its confidence interval (thick: the standard error the tables use; thin: "
            "the conventional one); per-maneuver biases are in the tables only."
            + (" Dashed: simulation truth." if has_truth else ""),
            "derivatives", lambda rs=rs: plot_estimates(rs, truth=truth_d or None))
        for r in rs:
            if r.measured is None or r.modelled is None:
                continue
            if r.method == "fd":
                add(f"fit_{model}_{r.method}.png", f"{model} (fd): magnitude and phase of the transforms",
                    "Measured and modelled finite Fourier transforms at the analysis frequencies, per maneuver "
                    "(on long flights the worst-fitted maneuvers).",
                    "derivatives", lambda r=r: plot_fd_fit(r))
            else:
                add(f"fit_{model}_{r.method}.png", f"{model} ({r.method}): measured versus modelled, residuals",
                    "Measured output and the model's prediction over the maneuvers used, joined end to end "
                    "(on long flights the worst-fitted maneuvers); residuals below.",
                    "derivatives", lambda r=r: plot_fit(r))
    for r in outcome.results:
        h = history_of(r)
        if h is None:
            continue
        tr = {n: truth_d[n] for n in h.names if n in truth_d} or None
        seg = (getattr(r, "extra", None) or {}).get("history_segment")
        where = f" from {seg[0]:.1f} s to {seg[1]:.1f} s (the maneuvers of the fit and what lies between)" if seg else ""
        add(f"history_{r.model}_{r.method}.png", f"{r.model}: recursive frequency-domain estimate histories ± σ",
            f"Estimates of the recursive Fourier transform as data accumulate{where}, with ±σ bands "
            "(dashed: truth where known); they should settle on the batch estimate.",
            "history", lambda h=h, tr=tr: plot_estimate_history(h, tr))
    figs: list[ReportFigure] = []
    for (name, title, caption, section), (png, why) in zip(
            specs, _render_all(makers, dpi, figure_processes(processes, len(makers)))):
        if png is None:
            warnings.warn(f"figure {name} could not be drawn: {why}", DataQualityWarning, stacklevel=2)
        else:
            figs.append(ReportFigure(name, title, caption, png, section))
    return figs
