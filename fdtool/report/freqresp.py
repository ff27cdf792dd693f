"""``fdtool freqresp``: frequency responses of a log's outputs to its inputs, written as tables and Bode plots.

The one writer of ``freqresp.csv``, ``freqresp.json`` and ``bode_<output>_<input>.png``; the
responses themselves are :func:`fdtool.dsp.freqresp.frequency_response`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import json

import numpy as np
import pandas as pd

from ..aircraft import load_aircraft
from ..atomic import atomic_directory
from ..channels import apply_mapping
from ..dsp.freqresp import default_frequencies, frequency_response
from ..errors import ConfigError, EstimationError, ReaderError
from ..io import read


@dataclass(frozen=True)
class FrequencyResponseRun:
    """What :func:`frequency_response_file` did.

    Attributes
    ----------
    response : FrequencyResponse
    out_dir : Path
    segment : (float, float)
        Time range analysed, s.
    rate_hz : float
    """

    response: Any
    out_dir: Path
    segment: tuple[float, float]
    rate_hz: float

    def summary(self) -> str:
        """A few lines: the range, the windows, per pair the band with coherence ≥ 0.6."""
        fr = self.response
        lines = [f"{self.segment[0]:.2f}-{self.segment[1]:.2f} s at {self.rate_hz:g} Hz, windows "
                 + ", ".join(f"{w:.3g}" for w in fr.window_s) + " s"]
        for j, o in enumerate(fr.outputs):
            for i, u in enumerate(fr.inputs):
                g = fr.coherence[:, j] if fr.H.shape[2] == 1 else fr.partial_coherence[:, j, i]
                good = fr.frequency_hz[np.nan_to_num(g) >= 0.6]
                band = f"{good.min():.3g}-{good.max():.3g} Hz" if good.size else "none"
                lines.append(f"  {o}/{u}: coherence >= 0.6 over {band} ({good.size} of {fr.frequency_hz.size} "
                             f"frequencies)")
        return "\n".join(lines)


def frequency_response_file(path: Any, inputs: Sequence[str], outputs: Sequence[str], out_dir: Any,
                            aircraft: Any = None, segment: tuple[float, float] | None = None,
                            rate_hz: float | None = None, window_s: Sequence[float] | None = None,
                            freq_min_hz: float | None = None, freq_max_hz: float | None = None, n_freq: int = 200,
                            overlap: float = 0.8, overwrite: bool = False, figures: bool = True,
                            dpi: int = 100) -> FrequencyResponseRun:
    """Read a log, compute the frequency responses of ``outputs`` to ``inputs`` and write them.

    Parameters
    ----------
    path : str or Path
        Flight log (any format :func:`fdtool.read` knows).
    inputs, outputs : sequence of str
        Canonical channels (``de``; ``q``, ``alpha``).  Several inputs: every response is
        conditioned on all of them (partial coherence).
    out_dir : str or Path
        Output folder (written atomically; must not exist unless ``overwrite``): ``freqresp.csv``
        (one row per frequency and pair: magnitude dB, phase deg, coherence, random errors),
        ``freqresp.json`` and ``bode_<output>_<input>.png``.
    aircraft : str, Path or AircraftConfig, optional
        Channel map; without it the log's channels must carry canonical names.
    segment : (float, float), optional
        Time range, s (default: the whole flight).
    rate_hz : float, optional
        Analysis rate, Hz (default: the fastest input's or output's rate).
    window_s : sequence of float, optional
        Window lengths, s (default: five from half the range down).
    freq_min_hz, freq_max_hz : float, optional
        Band (default: two periods of the longest window to 40 % of the sample rate).
    n_freq : int
        Log-spaced frequencies.
    overlap : float
        Window overlap.
    overwrite, figures : bool
    dpi : int

    Returns
    -------
    FrequencyResponseRun

    Raises
    ------
    FdtoolError
        Missing file or channel, bad settings, a record too short.
    """
    out = Path(out_dir)
    if out.exists() and not overwrite:
        raise ConfigError(f"{out} exists; use --overwrite to replace it")
    if not inputs or not outputs:
        raise ConfigError("give at least one --input and one --output channel")
    p = Path(path)
    if not p.exists():
        raise ReaderError(f"{p}: no such file")
    raw = read(p)
    ac = load_aircraft(aircraft) if aircraft is not None else None
    mapped = apply_mapping(raw, ac) if ac is not None else apply_mapping(raw)
    missing = [c for c in (*inputs, *outputs) if c not in mapped]
    if missing:
        raise EstimationError(f"{p}: no channel(s) {', '.join(missing)} after mapping "
                              f"(have: {', '.join(mapped.names)})")
    rate = rate_hz if rate_hz else float(round(max(mapped[c].rate_hz for c in (*inputs, *outputs)), 6))
    flight = mapped.resample(rate, names=list(dict.fromkeys((*inputs, *outputs))))
    t0, t1 = segment if segment else (float(flight.t_start), float(flight.t_end))
    seg = flight.slice(t0 - 1e-6, t1 + 1e-6)
    if seg.time.size < 16:
        raise EstimationError(f"{p}: segment {t0:g}-{t1:g} s holds {seg.time.size} samples at {rate:g} Hz")
    x = np.column_stack([seg.values(c) for c in inputs])
    y = np.column_stack([seg.values(c) for c in outputs])
    dt = 1.0 / rate
    dur = seg.time.size * dt
    wins = list(window_s) if window_s else None
    if freq_min_hz is None and freq_max_hz is None:
        freqs = None
    else:
        base = default_frequencies(dur, dt, n=n_freq, window_s=wins)
        lo = freq_min_hz if freq_min_hz is not None else float(base[0])
        hi = freq_max_hz if freq_max_hz is not None else float(base[-1])
        if not 0 < lo < hi:
            raise ConfigError(f"--fmin/--fmax {lo}/{hi}: need 0 < fmin < fmax")
        freqs = np.geomspace(lo, hi, n_freq)
    fr = frequency_response(x, y, dt, freqs, wins, overlap, tuple(inputs), tuple(outputs))
    rows = []
    em95, ep95 = fr.bounds(0.95)
    mag, ph = fr.magnitude_db, fr.phase_deg
    for j, o in enumerate(outputs):
        for i, u in enumerate(inputs):
            for m, f in enumerate(fr.frequency_hz):
                rows.append({"output": o, "input": u, "frequency_hz": f, "magnitude_db": mag[m, j, i],
                             "phase_deg": ph[m, j, i], "coherence": fr.coherence[m, j],
                             "partial_coherence": fr.partial_coherence[m, j, i],
                             "magnitude_error": fr.magnitude_error[m, j, i],
                             "phase_error_deg": float(np.degrees(fr.phase_error[m, j, i])),
                             "magnitude_ci95": em95[m, j, i], "phase_ci95_deg": float(np.degrees(ep95[m, j, i])),
                             "n_averages": fr.n_averages[m], "window_s": fr.window_used[m]})
    doc = {"input": str(p), "input_sha256": raw.meta.get("sha256"), "segment": [t0, t1], "rate_hz": rate,
           "overlap": overlap, **fr.to_dict()}
    with atomic_directory(out, overwrite=overwrite) as tmp:
        pd.DataFrame(rows).to_csv(tmp / "freqresp.csv", index=False)
        (tmp / "freqresp.json").write_text(json.dumps(doc, allow_nan=True, default=float) + "\n", encoding="utf-8")
        if figures:
            import matplotlib.pyplot as plt

            from ..plotting.freqresp import plot_bode

            for o in outputs:
                for u in inputs:
                    fig = plot_bode(fr, o, u)
                    fig.savefig(tmp / f"bode_{o}_{u}.png", dpi=dpi)
                    plt.close(fig)
    return FrequencyResponseRun(fr, out, (t0, t1), rate)
