"""``fdtool compat`` as a library call: read, map, resample, reconstruct, write the outputs."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any, Mapping, Sequence

from ..aircraft import AircraftConfig, load_aircraft
from ..channels import apply_mapping
from ..errors import ConfigError, MappingError, ReaderError
from ..io.atomic import atomic_directory
from ..settings import Settings
from ..version import __version__
from .parameters import INPUTS
from .reconstruct import reconstruct
from .result import CompatibilityResult

#: files written into the output folder
OUTPUT_FILES = ("compat.json", "compat.csv", "compat_outputs.png", "compat_residuals.png")


def compat_file(
    path: str | Path,
    aircraft: str | Path | AircraftConfig,
    out_dir: str | Path,
    settings: Settings | None = None,
    segments: Sequence[tuple[float, float]] = (),
    rate_hz: float | None = None,
    overwrite: bool = False,
    figures: bool = True,
    read_options: Mapping[str, Any] | None = None,
) -> CompatibilityResult:
    """Run the data-compatibility check on a log file and write ``compat.json``, ``compat.csv`` and plots.

    Parameters
    ----------
    path : str or Path
        Flight log (any format :func:`fdtool.read` knows).
    aircraft : str, Path or AircraftConfig
        Aircraft config: channel map and sensor positions.
    out_dir : str or Path
        Output folder, written atomically; it must not exist unless ``overwrite``.
    settings : Settings, optional
        Analysis settings (``resample`` and ``compat`` sections are used).
    segments : sequence of (float, float)
        Time ranges, s from the flight start, each with its own initial states; the whole
        flight when empty.
    rate_hz : float, optional
        Analysis sample rate, Hz; by default ``settings.resample.rate_hz``, else the log's
        own samples when every channel shares one uniform time base, else the fastest
        input channel's rate (capped at ``max_rate_hz``).
    overwrite : bool
        Replace an existing ``out_dir``.
    figures : bool
        Write the PNG figures.
    read_options : mapping, optional
        Options of the log's reader (:func:`fdtool.read`), e.g. ``{"dt": 0.0249}`` to time a
        matrix's rows at a fixed interval, as a legacy analysis did.

    Returns
    -------
    CompatibilityResult
    """
    from .. import read

    settings = settings or Settings()
    out_dir = Path(out_dir)
    if out_dir.exists() and not overwrite:
        raise ConfigError(f"{out_dir} exists; use --overwrite to replace it")
    ac = load_aircraft(aircraft)
    p = Path(path)
    if not p.exists():
        raise ReaderError(f"{p}: no such file")
    opts = dict(read_options or {})
    try:
        raw = read(p, **opts)
    except TypeError as e:
        if not opts or "keyword" not in str(e):
            raise
        raise ReaderError(f"{p}: reader option(s) {', '.join(sorted(opts))} not known to the reader of this "
                          f"format ({e})") from None
    mapped = apply_mapping(raw, ac, required=INPUTS)
    if rate_hz is None or rate_hz <= 0:
        rate_hz = settings.resample.rate_hz
    if (not rate_hz or rate_hz <= 0) and mapped.is_uniform and 1.0 / mapped.dt <= settings.resample.max_rate_hz:
        # every channel on one uniform time base already (a legacy matrix, a simulation): analyse the
        # samples as they are; interpolating them onto a rounded rate would move every sample a little
        # and can drop the last one
        flight, rate_hz = mapped, 1.0 / mapped.dt
    else:
        if not rate_hz or rate_hz <= 0:
            rates = [mapped[c].rate_hz for c in INPUTS if mapped[c].samples > 1]
            if not rates:
                raise MappingError(f"{p}: cannot tell the sample rate of the input channels")
            rate_hz = float(round(min(max(rates), settings.resample.max_rate_hz), 6))
        flight = mapped.resample(rate_hz, method=settings.resample.method, band_hz=settings.resample.band_hz)
    res = reconstruct(flight, ac, settings.compat, segments=list(segments) or None)
    d = res.to_dict()
    d["provenance"] = {"fdtool_version": __version__, "input": str(p), "input_sha256": raw.meta.get("sha256"),
                       "read_options": dict(read_options or {}),
                       "aircraft": ac.name, "settings_hash": settings.hash(), "rate_hz": rate_hz,
                       "history": [h.to_dict() for h in res.corrected.history]}
    buf = io.StringIO()
    res.table.to_csv(buf, index=False)
    with atomic_directory(out_dir, overwrite=overwrite) as tmp:
        (tmp / "compat.json").write_text(json.dumps(d, indent=2, default=str) + "\n", encoding="utf-8")
        (tmp / "compat.csv").write_text(buf.getvalue(), encoding="utf-8")
        if figures:
            import matplotlib.pyplot as plt

            from ..plotting.compat import plot_compat, plot_compat_residuals

            for name, fn in (("compat_outputs.png", plot_compat), ("compat_residuals.png", plot_compat_residuals)):
                fig = fn(res)
                fig.savefig(tmp / name, dpi=settings.report.dpi)
                plt.close(fig)
    return res
