"""The registry of log formats: fdtool's own and those other packages add through entry points.

A format is a :class:`Format`: its name, file suffixes, its own sniffing of a file's
first bytes, and its reader (and writer) as ``"module:function"``, imported on use.
fdtool's formats are listed here (:data:`BUILTIN`) and declared in its ``pyproject.toml``
under ``[project.entry-points."fdtool.readers"]``; a third-party package adds a format
the same way::

    # pyproject.toml of package "fdtool-fake"
    [project.entry-points."fdtool.readers"]
    fake = "fdtool_fake:FORMAT"

    # fdtool_fake.py
    from fdtool.io.registry import Format
    FORMAT = Format("fake", suffixes=(".fake",), reader="fdtool_fake:read_fake", magic=(b"FAKE1",))

The reader takes ``(path, **options)`` and returns a :class:`~fdtool.flight.FlightData`
(:func:`fdtool.io.build_flight` assembles one from :class:`fdtool.io.RawChannel` s);
:func:`fdtool.io.conformance.check_reader` checks it keeps fdtool's reader contract.
A plugin cannot replace one of fdtool's own formats (it is ignored, with a warning).
"""

from __future__ import annotations

import importlib
import warnings
from dataclasses import dataclass
from importlib import metadata
from typing import Any, Callable

from ..errors import DataQualityWarning, ReaderError

#: entry-point group of log formats
GROUP = "fdtool.readers"


@dataclass(frozen=True)
class Format:
    """One log format.

    Attributes
    ----------
    name : str
        Format name (``format=`` of :func:`fdtool.read` / :func:`fdtool.io.write`).
    suffixes : tuple of str
        File suffixes (lowercase, with the dot).
    reader : str
        ``"module:function"`` of the reader ``(path, **options) -> FlightData``.
    writer : str or None
        ``"module:function"`` of the writer ``(flight, path, **options) -> Path``, if any.
    magic : tuple of bytes
        Possible first bytes of a file (the default sniffing).
    sniff : str or None
        ``"module:function"`` of a sniffer ``(head: bytes) -> bool`` (the first 4096
        bytes of a file) for formats without a fixed magic; used after ``magic``.
    sniff_order : int
        Formats are sniffed in increasing order (fdtool's binary formats 0, plugins 50
        by default, the text fallbacks CSV 90 and ASCII 95).
    """

    name: str
    suffixes: tuple[str, ...]
    reader: str
    writer: str | None = None
    magic: tuple[bytes, ...] = ()
    sniff: str | None = None
    sniff_order: int = 50

    def load(self, target: str) -> Callable[..., Any]:
        """The function ``"module:function"`` names (the reader, writer or sniffer)."""
        mod, _, attr = target.partition(":")
        try:
            return getattr(importlib.import_module(mod), attr)
        except (ImportError, AttributeError) as e:
            raise ReaderError(f"format {self.name!r}: cannot load {target} ({type(e).__name__}: {e})") from None

    def sniffs(self, head: bytes) -> bool:
        """Whether the first bytes of a file look like this format."""
        if any(head.startswith(m) for m in self.magic):
            return True
        return bool(self.sniff) and bool(self.load(self.sniff)(head))


#: fdtool's own formats
BUILTIN: dict[str, Format] = {f.name: f for f in (
    Format("mcap", (".mcap",), "fdtool.io.mcap:read_mcap", "fdtool.io.mcap:write_mcap", (b"\x89MCAP",), sniff_order=0),
    Format("parquet", (".parquet", ".pq"), "fdtool.io.parquet:read_parquet", "fdtool.io.parquet:write_parquet",
           (b"PAR1",), sniff_order=0),
    Format("ulog", (".ulg", ".ulog"), "fdtool.io.ulog:read_ulog", None, (b"ULog\x01\x12\x35",), sniff_order=0),
    Format("dataflash", (".bin",), "fdtool.io.dataflash:read_dataflash", None, (b"\xa3\x95\x80",), sniff_order=0),
    Format("csv", (".csv", ".tsv", ".txt"), "fdtool.io.csv:read_csv", "fdtool.io.csv:write_csv",
           sniff="fdtool.io.registry:sniff_delimited", sniff_order=90),
    # legacy analysis data (SIDPAC, FVSysID): MATLAB v5 matrices and whitespace ASCII tables
    Format("mat", (".mat",), "fdtool.io.matlab:read_mat", None, (b"MATLAB 5.0 MAT-file",), sniff_order=0),
    Format("ascii", (".asc",), "fdtool.io.ascii:read_ascii", None, sniff="fdtool.io.ascii:sniff_ascii",
           sniff_order=95),
)}

MCAP, PARQUET, ULOG, DATAFLASH, CSV, MAT, ASCII = (BUILTIN[n] for n in
                                                   ("mcap", "parquet", "ulog", "dataflash", "csv", "mat", "ascii"))


def sniff_delimited(head: bytes) -> bool:
    """Text whose first line holds a delimiter (``,`` tab ``;``): a CSV/TSV."""
    try:
        first = head[:64].decode("utf-8").splitlines()[0] if head else ""
    except UnicodeDecodeError:
        return False
    return any(d in first for d in (",", "\t", ";"))


_cache: dict[str, Format] | None = None


def formats(refresh: bool = False) -> dict[str, Format]:
    """Every known format by name: fdtool's own, then those of installed plugins (entry points).

    Parameters
    ----------
    refresh : bool
        Look the entry points up again (after installing a plugin in this process).
    """
    global _cache
    if _cache is None or refresh:
        out = dict(BUILTIN)
        for ep in sorted(metadata.entry_points(group=GROUP), key=lambda e: e.name):
            try:
                fmt = ep.load()
            except Exception as e:  # a broken plugin must not break reading the other formats
                warnings.warn(f"log format plugin {ep.name!r} ({ep.value}) cannot be loaded: "
                              f"{type(e).__name__}: {e}", DataQualityWarning, stacklevel=2)
                continue
            if not isinstance(fmt, Format) or fmt.name != ep.name:
                warnings.warn(f"log format plugin {ep.name!r} ({ep.value}) is not a fdtool.io.registry.Format "
                              f"named {ep.name!r}; ignored", DataQualityWarning, stacklevel=2)
                continue
            if ep.name in BUILTIN:
                if fmt is not BUILTIN[ep.name]:  # fdtool's own declaration loads the same object
                    warnings.warn(f"log format plugin {ep.name!r} ({ep.value}) would replace fdtool's own "
                                  f"format; ignored", DataQualityWarning, stacklevel=2)
                continue
            out[ep.name] = fmt
        _cache = out
    return dict(_cache)


def sniff(head: bytes) -> str | None:
    """The name of the first format (in ``sniff_order``) whose sniffing recognises ``head``, or None."""
    for fmt in sorted(formats().values(), key=lambda f: f.sniff_order):
        if fmt.sniffs(head):
            return fmt.name
    return None


__all__ = ["BUILTIN", "Format", "GROUP", "formats", "sniff", "sniff_delimited"]
