"""Maneuver detection, input-type recognition and rating over a whole flight.

A window *passes* (seed 002 §2.1.3, Table 2.5) when

1. a control of the axis was moved: input SNR ≥ ``snr_usable``;
2. the aircraft responded: response SNR ≥ ``snr_usable`` (the seed's α / β
   signal-to-noise test with the trim removed);
3. the response's Fourier content lies around the aircraft's modes: the
   fraction of the response's excess power inside ``band_hz`` reaches
   ``power_threshold`` (eqs. 2.12, 2.25–2.26);
4. the regressor correlations are not random: their rate of change stays
   below ``corr_rate_max`` (in trim the "correlations" are those of sensor
   noise and jump from window to window; in a maneuver they are steady).

A maneuver is a run of windows in which a control moved that holds at least
one passing window.  Inside it the samples where a control departs from its
trim give the boundaries (one segment per cluster of control activity closer
than ``merge_gap_s``).  The trim is the smaller excursion of two references: a
running median over ``trim_s`` (a long pulse is not a trim change) and the
run's edge levels with a least-absolute-deviation change point between them (a
retrim or a surface stuck in mid-flight is not a maneuver).  Controls and
activity clusters much smaller than the largest concurrent input (any axis,
``incidental_ratio``, ``min_input_deg``) are a pilot's corrections, not inputs.
An input flown for several identical periods (a multisine) is cut into one
segment per period.  Each segment is then rated on its own samples (not on
windows): SNR, largest regressor |r|, condition number and effective rank of
the regressor correlation matrix, band content, and the standard errors an
equation-error fit of the default model could reach there.
"""

from __future__ import annotations

import dataclasses

import math
import warnings
from typing import Any, Iterable, Sequence

import numpy as np

from ..errors import ConfigError, DataQualityWarning
from ..flight import FlightData
from ..settings import ManeuverSettings
from ..vocabulary import CONTROLS, Segment
from .axes import AXIS_SPECS, LATERAL, LONGITUDINAL, AxisSpec  # noqa: F401 - the axes detection scans
from .features import WindowFeatures, window_features
from .inputs import classify_input, input_pulses  # noqa: F401 - re-exported (fdtool.maneuvers)
from .rating import predicted_stderr, rate_segment  # noqa: F401 - re-exported
from .view import FlightView, check_settings, running_trim, true_runs  # noqa: F401 - re-exported

# ---------------------------------------------------------------------------
# detection
# ---------------------------------------------------------------------------
def scan_axis(view: FlightView, spec: AxisSpec, s: ManeuverSettings) -> "WindowFeatures | None":
    """Window features of one axis over the whole flight.

    Returns
    -------
    WindowFeatures or None
        ``None`` when the axis has no control or no response logged, or the
        flight is shorter than two steps.
    """
    responses = [c for c in spec.responses if view.has(c)]
    inputs = [c for c in spec.inputs if view.has(c)]
    regs = [c for c in spec.regressors if view.has(c)]
    if not responses or not inputs:
        return None
    names = list(dict.fromkeys([*responses, *inputs, *regs]))
    if view.t.size < 2 * max(1, int(round(s.step_s * view.fs))):
        return None
    return window_features(
        {c: view.x(c) for c in names}, view.fs, responses, inputs, regs, s.window_s, s.step_s, s.band_hz,
        t0=float(view.t[0]), snr_excited=s.snr_usable, noise={c: view.noise(c) for c in names}, trim_s=s.trim_s,
    )


def passing_windows(feats: "WindowFeatures", s: ManeuverSettings) -> np.ndarray:
    """Boolean per window: the four tests of the module docstring (SNR of input and response, band power, correlation rate)."""
    return ((feats.input_snr >= s.snr_usable) & (feats.response_snr >= s.snr_usable)
            & (feats.band_fraction >= s.power_threshold) & (feats.corr_rate <= s.corr_rate_max))



def excursions(view: FlightView, names: Sequence[str], i0: int, i1: int, s: ManeuverSettings) -> dict[str, np.ndarray]:
    """|control − trim| over ``i0:i1``, the smaller of two trims' excursions.

    The running median (:func:`running_trim`, ``trim_s``) keeps a long pulse
    from passing for a trim change.  The other trim comes from the span's
    edges (in trim: a window passes as soon as any of the input is in it):
    the first half second's median before, the last half second's after, with
    the change at the least-absolute-deviation change point; it follows a
    retrim or a surface stuck in mid-flight, which the running median of a
    short flight cannot.  A sample is away from trim only when it is away from both.
    """
    out = {}
    edge = max(2, int(round(0.5 * view.fs)))
    for c in names:
        x = view.x(c)
        if i1 - i0 < 2 * edge:
            continue
        seg = x[i0:i1]
        e_run = np.abs(seg - view.trim(c, s.trim_s)[i0:i1])
        out[c] = np.minimum(e_run, np.abs(seg - edge_trim(seg, edge)))
    return out


def edge_trim(seg: np.ndarray, edge: int) -> np.ndarray:
    """Trim over a span from its edges: one level before a change point, another after.

    Parameters
    ----------
    seg : numpy.ndarray
        Control samples over the span.
    edge : int
        Samples at each end taken as in trim.

    Returns
    -------
    numpy.ndarray
        Trim at every sample: the median of the first ``edge`` samples up to
        the change point τ, of the last ``edge`` after it; τ minimises
        Σ|x − before| (t < τ) + Σ|x − after| (t ≥ τ) (a single change point in
        one pass of cumulative sums).
    """
    before = float(np.median(seg[:edge]))
    after = float(np.median(seg[-edge:]))
    if before == after:
        return np.full(seg.size, before)
    cb = np.concatenate([[0.0], np.cumsum(np.abs(seg - before))])
    ca = np.concatenate([[0.0], np.cumsum(np.abs(seg - after))])
    cost = cb + (ca[-1] - ca)                 # change point at τ = 0..n
    tau = int(np.argmin(cost))
    return np.where(np.arange(seg.size) < tau, before, after)


def repeat_period(U: np.ndarray, fs: float, min_period_s: float, min_corr: float = 0.9) -> int | None:
    """Period (samples) of an input made of two or more identical repeats, else None.

    The normalised autocorrelation of the mean-removed, unit-variance signals
    (columns of ``U``, summed: the period at which *all* of them repeat, which
    for orthogonal multisines is the record length T, not the shorter period
    of one axis's harmonics) is searched over lags from ``min_period_s`` to
    half the length; a peak of at least ``min_corr`` at a lag that divides the
    length into a whole number of periods (within 5 %) marks a repeated input,
    such as a multisine flown for several periods.
    """
    U = np.asarray(U, dtype=np.float64)
    if U.ndim == 1:
        U = U[:, None]
    n = U.shape[0]
    lo = int(round(min_period_s * fs))
    if n < 2 * max(lo, 4):
        return None
    D = U - U.mean(axis=0)
    sd = D.std(axis=0)
    D = D[:, sd > 0] / sd[sd > 0]
    if D.shape[1] == 0:
        return None
    F = np.fft.rfft(D, 2 * n, axis=0)
    ac = np.fft.irfft(np.abs(F) ** 2, 2 * n, axis=0)[:n].sum(axis=1)
    e = np.concatenate([[0.0], np.cumsum((D * D).sum(axis=1))])
    lags = np.arange(lo, n // 2 + 1)
    e1 = e[n - lags]                   # energy of the first n − L samples
    e2 = e[n] - e[lags]                # energy of the last n − L samples
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.where((e1 > 0) & (e2 > 0), ac[lags] / np.sqrt(e1 * e2), 0.0)
    if r.size == 0:
        return None
    # the longest lag that is (nearly) as good as the best: a period, not a sub-period of one axis
    good = np.flatnonzero(r >= max(min_corr, float(r.max()) - 0.02))
    for j in good[::-1]:
        L = int(lags[j])
        k = n / L
        if round(k) >= 2 and abs(k - round(k)) <= 0.05 * round(k):
            return L
    return None


def deliberate_inputs(view: FlightView, inputs: Sequence[str], i0: int, i1: int,
                      s: ManeuverSettings) -> tuple[list[str], dict[str, float]]:
    """The controls of an axis that were moved on purpose over ``i0:i1``.

    A pilot holding the other axes steady moves those controls too, and their
    noise is so small that the SNR alone calls every correction an input.  A
    control counts only when its peak excursion from trim reaches
    ``min_input_deg`` and ``incidental_ratio`` × the largest peak excursion of
    any control (either axis) over the same span.

    Returns
    -------
    kept : list of str
    peaks : dict of str to float
        Peak excursion of every control logged, rad.
    """
    every = [c for c in CONTROLS if view.has(c)]
    exc = excursions(view, every, i0, i1, s)
    peaks = {c: float(d.max()) for c, d in exc.items()}
    ref = max(peaks.values(), default=0.0)
    floor = max(math.radians(s.min_input_deg), s.incidental_ratio * ref)
    kept = [c for c in inputs if peaks.get(c, 0.0) >= floor and peaks[c] > s.snr_usable * view.noise(c)]
    return kept, peaks


def activity_clusters(view: FlightView, inputs: Sequence[str], i0: int, i1: int, s: ManeuverSettings) -> list[tuple[int, int]]:
    """Index ranges inside ``i0:i1`` where a control departs from its trim.

    A sample is active when a control differs from its trim (a running median
    over ``trim_s``, :func:`running_trim`) by more than
    ``max(snr_usable σ, activity_level × peak)``.  Active samples closer than
    ``merge_gap_s`` are one cluster.
    """
    act = np.zeros(i1 - i0, dtype=bool)
    exc = excursions(view, inputs, i0, i1, s)
    for c, d in exc.items():
        thr = max(s.snr_usable * view.noise(c), s.activity_level * float(d.max()))
        if d.max() <= s.snr_usable * view.noise(c):
            continue
        act |= d > thr
    gap = int(round(s.merge_gap_s * view.fs))
    out: list[list[int]] = []
    for a, b in true_runs(act):
        if out and a - out[-1][1] <= gap:
            out[-1][1] = b
        else:
            out.append([a, b])
    # a cluster much smaller than the span's main input is a correction before
    # or after it (same rule as between controls: deliberate_inputs)
    if out and exc:
        peak = [max(float(d[a:b].max()) for d in exc.values()) for a, b in out]
        floor = max(math.radians(s.min_input_deg), s.incidental_ratio * max(peak))
        out = [ab for ab, pk in zip(out, peak) if pk >= floor]
    return [(i0 + a, i0 + b) for a, b in out]


def split_repeats(view: FlightView, inputs: Sequence[str], a: int, b: int, s: ManeuverSettings) -> list[tuple[int, int]]:
    """One range per period when the input is a multisine (or sweep) flown several times over."""
    if (b - a) < 2 * int(round(s.window_s * view.fs)):
        return [(a, b)]  # too short to hold two periods
    movers, peaks = deliberate_inputs(view, CONTROLS, a, b, s)
    own = [c for c in inputs if c in peaks]
    if not own:
        return [(a, b)]
    main = max(own, key=lambda c: peaks[c])
    u = view.x(main)[a:b]
    # every control moved on purpose here, of either axis: orthogonal multisines repeat together
    movers = movers or [main]
    L = repeat_period(np.column_stack([view.x(c)[a:b] for c in movers]), view.fs, s.window_s)
    if L is None:
        return [(a, b)]
    # only a period that is a whole input by itself is a maneuver (not one cycle of a sinusoid)
    kind, _ = classify_input(u[:L], view.fs, float(np.median(u)))
    if kind not in ("multisine", "sweep"):
        return [(a, b)]
    k = int(round((b - a) / L))
    edges = [a + round(j * (b - a) / k) for j in range(k + 1)]
    return list(zip(edges[:-1], edges[1:]))


def detect_maneuvers(flight: FlightData, aircraft: Any = None, settings: ManeuverSettings | None = None) -> list[Segment]:
    """Find and rate the maneuvers of a whole flight.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight (after :func:`fdtool.apply_mapping` and
        :meth:`FlightData.resample`); uses ``alpha q az de`` (longitudinal) and
        ``beta p r ay da dr`` (lateral) where present, plus ``V qbar rho h``
        and ``qdot pdot rdot`` for the standard errors.
    aircraft : AircraftConfig, optional
        Geometry, mass and inertia for the predicted standard errors.
    settings : ManeuverSettings, optional
        Tuning parameters; when ``settings.segments`` is non-empty those ranges
        are returned (rated) instead of detected ones.

    Returns
    -------
    list of Segment
        In time order (longitudinal before lateral at equal start).
    """
    s = check_settings(flight, settings)
    if s.segments:
        return manual_segments(s.segments, flight, aircraft, s)
    view = FlightView(flight, s.band_hz)
    segs: list[Segment] = []
    for spec in AXIS_SPECS:
        feats = scan_axis(view, spec, s)
        if feats is None:
            continue
        view.adopt_trims(feats, s.trim_s)
        ok = passing_windows(feats, s)
        # a maneuver is a run of windows in which a control moved that holds at
        # least one passing window; taking the whole run (not only the passing
        # windows) keeps the parts of an input whose response is weak and puts
        # the run's edges in trim, where the activity search takes its trim from
        moved = feats.input_snr >= s.snr_usable
        step_n = max(1, int(round(feats.step_s * view.fs)))
        win_n = int(round(feats.window_s * view.fs))
        gap_n = int(round(s.merge_gap_s * view.fs))
        spans: list[list[int]] = []
        for a, b in true_runs(moved):
            if not ok[a:b].any():
                continue
            lo, hi = a * step_n, min((b - 1) * step_n + win_n, view.t.size)
            if spans and lo - spans[-1][1] <= gap_n:
                spans[-1][1] = max(spans[-1][1], hi)
            else:
                spans.append([lo, hi])
        inputs = [c for c in spec.inputs if view.has(c)]
        pre = int(round(s.pad_s * view.fs))
        for lo, hi in spans:
            kept, _ = deliberate_inputs(view, inputs, lo, hi, s)
            if not kept:
                continue
            margin = max(2, int(round(1.0 * view.fs)))
            pieces = []
            for a, b in activity_clusters(view, kept, lo, hi, s):
                # which controls were flown is decided per maneuver, not per span: a
                # span may hold an aileron input and, later, a rudder one
                here, _ = deliberate_inputs(view, kept, max(lo, a - margin), min(hi, b + margin), s)
                if not here:
                    continue
                sub = [(a, b)] if here == kept else \
                    activity_clusters(view, here, max(lo, a - margin), min(hi, b + margin), s)
                for a1, b1 in sub:
                    pieces.extend((x, y, tuple(here)) for x, y in split_repeats(view, here, a1, b1, s))
            for a, b, here in pieces:
                a2, b2 = max(0, a - pre), min(view.t.size, b + pre)
                if (b2 - a2) / view.fs < s.min_duration_s - 0.5 / view.fs:  # half a sample of slack
                    continue
                seg = rate_segment(view, aircraft, spec, a2, b2, s, controls=here)
                if seg.controls:  # no control reached the SNR threshold over the segment itself
                    segs.append(seg)
    segs.sort(key=lambda g: (g.t_start, g.axis != "longitudinal"))
    return segs


def parse_ranges(ranges: Iterable[Any]) -> list[tuple[float, float]]:
    """Check manual ranges: pairs (start, end) of finite seconds with start < end."""
    out = []
    for r in ranges:
        try:
            a, b = (float(v) for v in r)
        except (TypeError, ValueError):
            raise ConfigError(f"segment {r!r} must be a pair (start, end) of seconds") from None
        if not (math.isfinite(a) and math.isfinite(b)) or not b > a:
            raise ConfigError(f"segment {a:g}:{b:g}: end must be after start (seconds from the flight start)")
        out.append((a, b))
    return out


def manual_segments(ranges: Iterable[Any], flight: FlightData, aircraft: Any = None,
                    settings: ManeuverSettings | None = None, axes: Sequence[str] = ()) -> list[Segment]:
    """Segments for user-given time ranges, rated like detected ones.

    Parameters
    ----------
    ranges : iterable of (float, float)
        ``(start, end)`` in s on the flight's time base (s from the flight start).
    flight : FlightData
        Uniform canonical flight.
    aircraft : AircraftConfig, optional
        For the predicted standard errors.
    settings : ManeuverSettings, optional
        Thresholds of the rating.
    axes : sequence of str, optional
        Per range, the axis the user assigned it to (``longitudinal``, ``lateral``; ``""``:
        none, the segment is for every model).  An assigned segment is rated on its axis and
        carries ``evidence["assigned_axes"]``.

    Returns
    -------
    list of Segment
        ``kind="manual"``, one per range, on the axis of the control with the
        largest excursion from trim (longitudinal when no control is logged);
        ``controls`` as in detection (:func:`deliberate_inputs`).
        A range reaching past the flight is clipped with a warning; one wholly
        outside it is a :class:`ConfigError`.
    """
    s = check_settings(flight, settings if settings is not None else ManeuverSettings())
    view = FlightView(flight, s.band_hz)
    t = view.t
    out = []
    axes = list(axes)
    for k, (a, b) in enumerate(parse_ranges(ranges)):
        assigned = axes[k] if k < len(axes) else ""
        if b <= t[0] or a >= t[-1]:
            raise ConfigError(f"segment {a:g}:{b:g} s lies outside the flight ({t[0]:g} to {t[-1]:g} s)")
        if a < t[0] or b > t[-1]:
            warnings.warn(f"segment {a:g}:{b:g} s clipped to the flight ({t[0]:g} to {t[-1]:g} s)",
                          DataQualityWarning, stacklevel=2)
        i0 = int(np.searchsorted(t, a, side="left"))
        i1 = int(np.searchsorted(t, b, side="right"))
        if i1 - i0 < 4:
            raise ConfigError(f"segment {a:g}:{b:g} s holds fewer than 4 samples")
        # the axis whose control made the largest excursion (rad): the SNR would
        # favour whichever control happens to have the least noise
        best, kept = LONGITUDINAL, None
        _, peaks = deliberate_inputs(view, CONTROLS, i0, i1, s)
        if peaks:
            top = max(peaks, key=lambda c: peaks[c])
            best = next(sp for sp in AXIS_SPECS if top in sp.inputs)
            kept = deliberate_inputs(view, best.inputs, i0, i1, s)[0]
        if assigned:
            best = next(sp for sp in AXIS_SPECS if sp.name == assigned)
            kept = deliberate_inputs(view, best.inputs, i0, i1, s)[0]
        seg = rate_segment(view, aircraft, best, i0, i1, s, kind="manual", controls=kept)
        if assigned:
            seg = dataclasses.replace(seg, evidence={**dict(seg.evidence), "assigned_axes": [assigned]})
        out.append(seg)
    return out
