"""What a path names, before anything opens it: the one check behind every input file fdtool reads.

Opening a named pipe waits for a writer for ever and reading ``/dev/zero`` never ends,
so logs, configs and baselines are checked to be regular files first; and a symbolic
link loop is named as such (``Path.exists`` says False for it, which reads as
"not found").
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from .errors import FdtoolError

_SPECIAL = ((stat.S_ISFIFO, "named pipe (FIFO)"), (stat.S_ISCHR, "character device"),
            (stat.S_ISBLK, "block device"), (stat.S_ISSOCK, "socket"))


def checked_stat(path: str | Path, error: type[FdtoolError], what: str = "") -> os.stat_result:
    """``os.stat(path)`` (links followed), or ``error`` with one line naming the path and why.

    Parameters
    ----------
    path : path
    error : FdtoolError subclass
        Raised on failure (ReaderError for logs, ConfigError for configs).
    what : str
        Put before the path in messages ("aircraft config file").

    Raises
    ------
    FdtoolError
        ``error``: no such file, broken symbolic link, symbolic link loop, no access.
    """
    p = Path(path)
    head = f"{what} {p}" if what else str(p)
    try:
        return os.stat(p)
    except FileNotFoundError:
        if os.path.islink(p):
            raise error(f"{head}: broken symbolic link (points to {os.readlink(p)})") from None
        raise error(f"{head}: no such file") from None
    except OSError as e:
        if e.errno == errno.ELOOP:
            raise error(f"{head}: symbolic link loop (too many levels of symbolic links)") from None
        raise error(f"{head}: {e.strerror or e}") from None


def special_kind(st: os.stat_result) -> str:
    """"" for a regular file or a folder, else what it is ("named pipe (FIFO)", "character device")."""
    if stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode):
        return ""
    return next((what for test, what in _SPECIAL if test(st.st_mode)), "special file")
