"""Where a flight's results go: the flight-id rule, confinement to ``--out``, the results root.

Every flight's results are the folder ``OUT/<flight id>/``.  A flight id comes
from the log (its file name, or an id stored in the file), so it is made safe
before it becomes a folder name (:func:`safe_flight_id`), and the folder it names
is checked, after resolving symbolic links, to be a direct child of ``OUT``
(:func:`flight_folder`).  Before any analysis the results root is created,
checked writable and swept of what killed runs left (:func:`prepare_results_root`).
The publication itself (lock, rename that cannot replace) is
:func:`fdtool.atomic.atomic_directory`.
"""

from __future__ import annotations

import os
import unicodedata
from pathlib import Path

from .errors import OutputError
from .atomic import STALE_AFTER_S, check_writable, sweep_stale

#: the id of a flight whose name leaves nothing usable
DEFAULT_FLIGHT_ID = "flight"
#: longest flight id, bytes of UTF-8: a file name has at most 255, and the temporary folder
#: ``.<id>.XXXXXXXX.tmp`` adds 14
MAX_ID_BYTES = 200


def safe_flight_id(name: object) -> str:
    """The results-folder name of a flight id.

    The rule: every path separator (``/``, ``\\``) and control character
    (Unicode category Cc: U+0000-U+001F, U+007F-U+009F) becomes ``_``; leading
    dots and surrounding white space are removed (so the name is never hidden,
    ``.`` or ``..``); a name longer than :data:`MAX_ID_BYTES` bytes of UTF-8 is cut
    there; an empty result is :data:`DEFAULT_FLIGHT_ID`.  Ordinary ids (letters,
    digits, ``_ - .`` and spaces inside) are unchanged.

    Parameters
    ----------
    name : object
        The id as read (``str()`` is taken; None is empty).

    Returns
    -------
    str
    """
    s = "" if name is None else str(name)
    s = "".join("_" if ch in "/\\" or unicodedata.category(ch) == "Cc" else ch for ch in s)
    s = s.strip().lstrip(".").strip()
    b = s.encode("utf-8", errors="replace")
    if len(b) > MAX_ID_BYTES:
        s = b[:MAX_ID_BYTES].decode("utf-8", errors="ignore").rstrip()
    return s or DEFAULT_FLIGHT_ID


def flight_folder(out_root: str | Path, flight_id: str) -> Path:
    """``out_root/flight_id``, checked to stay a direct child of ``out_root``.

    Parameters
    ----------
    out_root : path
        The results root (``--out``).
    flight_id : str
        A flight id (:func:`safe_flight_id` is applied).

    Returns
    -------
    Path
        The flight's results folder (it need not exist).

    Raises
    ------
    OutputError
        The folder, once symbolic links are resolved, is not ``out_root/<id>``
        (a link pointing elsewhere, or to another flight's folder).
    """
    root = Path(out_root)
    fid = safe_flight_id(flight_id)
    dest = root / fid
    real_root = os.path.realpath(root)
    real = os.path.realpath(dest)
    if os.path.dirname(real) != real_root or os.path.basename(real) != fid:
        raise OutputError(f"{dest}: resolves to {real}, not a folder directly in --out {root}; "
                          f"fdtool writes only there (remove the link)")
    return dest


def prepare_results_root(out_root: str | Path, stale_after_s: float = STALE_AFTER_S) -> list[Path]:
    """Create the results root, check it can be written, and sweep leftovers of killed runs.

    Parameters
    ----------
    out_root : path
        The results root (``--out``).
    stale_after_s : float
        Age, s, above which an unlocked temporary folder is a leftover
        (:func:`fdtool.atomic.sweep_stale`).

    Returns
    -------
    list of Path
        The leftovers removed.

    Raises
    ------
    OutputError
        The root cannot be created or written (read-only, full, permission denied).
    """
    check_writable(out_root)
    return sweep_stale(out_root, stale_after_s)


__all__ = ["DEFAULT_FLIGHT_ID", "MAX_ID_BYTES", "OutputError", "flight_folder", "prepare_results_root",
           "safe_flight_id"]
