"""MATLAB v5 ``.mat`` files: a data matrix (SIDPAC ``fdata``, FVSysID ``fAttas*``) or named vectors.

What a file holds decides how it is read:

* **a data matrix** (a 2-D numeric variable of several columns): its columns become channels,
  named by the layout (:mod:`fdtool.io.layouts`; ``layout="sidpac"``, ``"harv"``,
  ``"attas"``...), by SIDPAC's ``varlab`` labels when the file carries them, or ``col<k>``.
  Which matrix: ``variable=``, else the only one, else one called ``fdata*`` or named
  after the file (FVSysID's ``fAttasElv1.mat`` holds ``fAttasElv1``).
* **named vectors** (``v``, ``alpha``, ``q``... of one length, no data matrix): each vector
  is a channel of its own name; the time is the vector ``t`` or ``time``, or ``dt=``.

Scalars and strings of the file (``sarea``, ``cbar``, ``dt``, ``mass``...) are kept in
``meta["mat"]["scalars"]``; the other variables are listed in ``meta["mat"]["variables"]``.
The column order is in ``meta["columns"]`` for channel maps by column number.
The file is parsed by fdtool's own bounds-checked reader (:mod:`fdtool.io.mat5`; scipy's
compiled one crashes the process on some corrupt files).  MATLAB v7.3 files are HDF5,
which it does not read: the error says so.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import DataQualityWarning, ReaderError
from ..flight import FlightData
from ._common import build_flight, require_file, sha256_file
from .layouts import column_names
from .matrix import TIME_NAMES, matrix_channels

_VARLAB = re.compile(r"^\s*\*?\s*(?P<name>[^()]*?)\s*(\((?P<unit>[^)]*)\))?\s*$")
#: SIDPAC varlab spellings that differ from fdtool's unit names
_VARLAB_UNITS = {"sec": "s", "ft/sec": "ft/s", "deg/sec": "deg/s", "deg/sec2": "deg/s^2", "lbf/ft2": "psf",
                 "slug/ft3": "slug/ft^3", "slug-ft2": "slug*ft^2", "ft2": "ft^2"}


def _load(path: Path) -> dict[str, Any]:
    """The file's variables (:func:`fdtool.io.mat5.read_mat5`; described-only ones as ``Unread``)."""
    from .mat5 import read_mat5

    return read_mat5(path)


def _is_matrix(v: Any) -> bool:
    return isinstance(v, np.ndarray) and v.ndim == 2 and min(v.shape) >= 2 and v.dtype.kind in "fiu"


def _is_vector(v: Any) -> bool:
    return isinstance(v, np.ndarray) and v.ndim == 2 and min(v.shape) == 1 and max(v.shape) >= 2 \
        and v.dtype.kind in "fiu"


def _scalar(v: Any) -> Any:
    """A JSON-ready scalar or string of a MATLAB variable, or None."""
    if not isinstance(v, np.ndarray):
        return None
    if v.dtype.kind in "fiub" and v.size == 1:
        x = v.reshape(-1)[0]
        return bool(x) if v.dtype.kind == "b" else (int(x) if v.dtype.kind in "iu" else float(x))
    if v.dtype.kind == "U" and v.size == 1:
        return str(v.reshape(-1)[0]).strip()
    return None


def varlab_columns(labels: Any, n_columns: int) -> tuple[list[str], list[str]] | None:
    """Names and units from SIDPAC's ``varlab`` (``'* airspeed   (ft/sec)  '``), or None if unusable.

    Blank labels become ``col<k>``; a label's spaces become underscores (``meas  ax`` →
    ``meas_ax``); labels that repeat keep the first and number the others.
    """
    labels = [str(x) for x in np.asarray(labels).reshape(-1)]
    if len(labels) < n_columns:
        return None
    names, units, seen = [], [], set()
    for k, lab in enumerate(labels[:n_columns], start=1):
        m = _VARLAB.match(lab)
        name = "_".join((m.group("name") if m else "").split()) or f"col{k}"
        if name in seen:
            name = f"{name}_{k}"
        seen.add(name)
        unit = (m.group("unit") or "").strip() if m else ""
        names.append(name)
        units.append(_VARLAB_UNITS.get(unit.lower(), unit))
    return names, units


def _choose_matrix(d: dict[str, Any], path: Path, variable: str | None) -> str | None:
    if variable is not None:
        if variable not in d:
            raise ReaderError(f"{path}: no variable {variable!r} (variables: {', '.join(sorted(d))})")
        if not (_is_matrix(d[variable]) or _is_vector(d[variable])):
            raise ReaderError(f"{path}: variable {variable!r} is not a numeric matrix "
                              f"(shape {getattr(d[variable], 'shape', '?')})")
        return variable
    mats = [k for k, v in d.items() if _is_matrix(v)]
    if len(mats) == 1:
        return mats[0]
    for k in mats:
        if k == path.stem or k.startswith("fdata"):
            return k
    if mats and not any(_is_vector(v) for v in d.values()):
        raise ReaderError(f"{path}: several data matrices ({', '.join(mats)}); choose one with variable=")
    return None


def read_mat(
    path: str | Path,
    variable: str | None = None,
    layout: str | None = None,
    time_column: int | str | None = None,
    dt: float | None = None,
) -> FlightData:
    """Read a MATLAB v5 ``.mat`` flight.

    Parameters
    ----------
    path : str or Path
        The file.
    variable : str, optional
        The data matrix to read (by default the only one, or ``fdata*``, or the one named after
        the file); without a matrix the file's vectors are read.
    layout : str, optional
        Column layout of the matrix (a key of :data:`fdtool.io.layouts.LAYOUTS`); by default the
        file's ``varlab`` labels when present, else ``col1``, ``col2``...
    time_column : int or str, optional
        1-based column number or name of the time (s); by default the layout's, a column or
        vector named ``time``/``t``, else column 1 when it increases.
    dt : float, optional
        Sample interval (s) when no column holds the time.

    Returns
    -------
    FlightData
        Channels in the file's units (as the layout or labels give them; ``""`` when unknown),
        times in s from the first sample; ``meta["columns"]`` lists the column names in order,
        ``meta["mat"]`` the variable read, the scalars and the other variables.

    Raises
    ------
    ReaderError
        Not a v5 file, no usable matrix or vectors, an unknown layout, a bad time column.
    """
    path = require_file(Path(path))
    d = _load(path)
    if not d:
        raise ReaderError(f"{path}: the .mat file holds no variables")
    where = str(path)
    key = _choose_matrix(d, path, variable)
    scalars = {k: s for k, v in d.items() if (s := _scalar(v)) is not None}
    if key is not None:
        M = np.asarray(d[key])
        if M.shape[0] == 1 and M.shape[1] > 1 and _is_vector(M):
            M = M.T
        if layout is None and "varlab" in d:
            nu = varlab_columns(d["varlab"], M.shape[1])
            names, units = nu if nu is not None else column_names(M.shape[1], None, where)
        else:
            names, units = column_names(M.shape[1], layout, where)
        raw, info = matrix_channels(M, names, units, where=f"{where} ({key})", time_column=time_column, dt=dt,
                                    source_prefix=key)
    else:
        vecs = {k: np.asarray(v, dtype=np.float64).reshape(-1) for k, v in d.items() if _is_vector(v)}
        if not vecs:
            raise ReaderError(f"{path}: no numeric matrix or vectors to read (variables: {', '.join(sorted(d))})")
        # the vectors of the most common length are the signals; the rest are parameters
        lengths = [v.size for v in vecs.values()]
        n = max(set(lengths), key=lambda m: (lengths.count(m), m))
        names = [k for k, v in vecs.items() if v.size == n]
        other = sorted(k for k, v in vecs.items() if v.size != n)
        if other:
            warnings.warn(f"{path}: vectors of other lengths than {n} not read as channels: {', '.join(other[:8])}",
                          DataQualityWarning, stacklevel=2)
        if time_column is None and dt is None and not any(k.lower() in TIME_NAMES for k in names):
            raise ReaderError(f"{path}: no time vector (t or time) among {', '.join(names[:12])}; give dt= (s)")
        M = np.column_stack([vecs[k] for k in names])
        raw, info = matrix_channels(M, names, [""] * len(names), where=where, time_column=time_column, dt=dt)
        key = ""
    extras = {"variable": key, "layout": layout or ("varlab" if key and "varlab" in d else None),
              "scalars": scalars, "variables": {k: list(getattr(v, "shape", ())) for k, v in d.items()},
              "time_column": info["time_column"], "dt": info["dt"]}
    fl = build_flight(raw, fmt="mat", path=path, sha256=sha256_file(path), time_unit="s",
                      extras=extras, options={"variable": variable, "layout": layout,
                                              "time_column": time_column, "dt": dt})
    return fl.with_meta(columns=list(info["columns"]))


__all__ = ["read_mat", "varlab_columns"]
