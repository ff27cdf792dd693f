"""Channels from a numeric matrix (a column per signal): shared by the MATLAB and ASCII readers.

Legacy flight data (SIDPAC, FVSysID, most lab tools) is a matrix whose columns are
signals and whose rows are samples; one column (usually the first) is the time.
:func:`matrix_channels` turns such a matrix into :class:`RawChannel` objects on one
shared time array, and records the column order in ``columns`` so that a channel map
can refer to a column by its number (``[channels.q] column = 8``).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..errors import ReaderError
from ._common import RawChannel

#: names a time column goes by (compared case-insensitively)
TIME_NAMES = ("time", "t")


def _time_index(names: Sequence[str], M: np.ndarray, time_column: int | str | None, where: str) -> int | None:
    """0-based index of the time column, or None when the rows are to be timed by ``dt``."""
    if time_column is not None:
        if isinstance(time_column, (int, np.integer)) and not isinstance(time_column, bool):
            k = int(time_column)
            if not 1 <= k <= M.shape[1]:
                raise ReaderError(f"{where}: time_column {k} is outside columns 1..{M.shape[1]}")
            return k - 1
        hits = [i for i, n in enumerate(names) if n == str(time_column)]
        if not hits:
            raise ReaderError(f"{where}: time_column {time_column!r} not found (columns: "
                              f"{', '.join(names[:12])}{', ...' if len(names) > 12 else ''})")
        return hits[0]
    for i, n in enumerate(names):
        if n.lower() in TIME_NAMES:
            return i
    # unnamed columns: the first one is the time when it increases (every legacy layout puts it
    # there); anything else must be said, never guessed
    c0 = M[:, 0]
    if M.shape[0] >= 2 and np.all(np.isfinite(c0)) and np.all(np.diff(c0) > 0):
        return 0
    raise ReaderError(f"{where}: cannot tell the time column (column 1 does not increase); "
                      f"give time_column= (1-based number or name) or dt= (s)")


def matrix_channels(
    M: np.ndarray,
    names: Sequence[str],
    units: Sequence[str],
    *,
    where: str,
    time_column: int | str | None = None,
    dt: float | None = None,
    source_prefix: str = "",
) -> tuple[list[RawChannel], dict[str, Any]]:
    """The columns of ``M`` as raw channels sharing one time array.

    Parameters
    ----------
    M : numpy.ndarray
        (N, n) samples, a column per signal.
    names, units : sequence of str
        Name and unit of each column (``units`` may hold ``""``).
    where : str
        File name for error messages.
    time_column : int or str, optional
        1-based column number or name of the time column (s); by default a column named
        ``time``/``t``, else column 1 when it increases.
    dt : float, optional
        Sample interval, s: the rows are then timed ``0, dt, 2 dt, ...`` and every column is a
        signal (no time column).
    source_prefix : str
        Recorded in each channel's ``meta["column_of"]`` (``"fAttasElv1"``) with the column number.

    Returns
    -------
    (list of RawChannel, dict)
        The channels (float seconds) and facts for the reader's meta: ``columns`` (every
        column's name in order, the time column included), ``time_column`` (name or None), ``dt``.

    Raises
    ------
    ReaderError
        Fewer than two rows, a non-numeric matrix, names that are not unique, a bad time column.
    """
    M = np.asarray(M)
    if M.ndim != 2 or M.shape[0] < 2 or M.shape[1] < 1:
        raise ReaderError(f"{where}: need a matrix of at least 2 rows, got shape {M.shape}")
    if not np.issubdtype(M.dtype, np.number) or np.iscomplexobj(M):
        raise ReaderError(f"{where}: the matrix is not real numbers (dtype {M.dtype})")
    M = M.astype(np.float64, copy=False)
    names = [str(n) for n in names]
    if len(names) != M.shape[1] or len(units) != M.shape[1]:
        raise ReaderError(f"{where}: {len(names)} column names for {M.shape[1]} columns")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ReaderError(f"{where}: column names repeat: {', '.join(dup[:6])}")
    if dt is not None:
        if time_column is not None:
            raise ReaderError(f"{where}: give time_column= or dt=, not both")
        try:
            dt = float(dt)
        except (TypeError, ValueError):
            raise ReaderError(f"{where}: dt = {dt!r} is not a number (s)") from None
        if not (np.isfinite(dt) and dt > 0):
            raise ReaderError(f"{where}: dt = {dt!r} must be a positive number (s)")
        ti = None
        t = np.arange(M.shape[0], dtype=np.float64) * dt
    else:
        ti = _time_index(names, M, time_column, where)
        t = np.ascontiguousarray(M[:, ti])
        if not np.all(np.isfinite(t)):
            raise ReaderError(f"{where}: time column {names[ti]!r} holds non-finite values")
    t.setflags(write=False)
    raw = []
    for i, (n, u) in enumerate(zip(names, units)):
        if i == ti:
            continue
        raw.append(RawChannel(n, t, np.ascontiguousarray(M[:, i]), str(u),
                              meta={"column": i + 1, **({"column_of": source_prefix} if source_prefix else {})}))
    info = {"columns": names, "time_column": None if ti is None else names[ti],
            "dt": dt if ti is None else None}
    return raw, info


__all__ = ["matrix_channels", "TIME_NAMES"]
