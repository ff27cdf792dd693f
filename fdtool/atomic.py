"""Atomic file and directory writes: nothing half-written is ever left in place, nothing replaced silently.

Files are written to a hidden temporary file beside the target and renamed onto it.

Directories (a flight's results) are written into a hidden temporary folder
``.NAME.XXXXXXXX.tmp`` beside the target while this process holds the lock of
``NAME`` (:class:`FolderLock`), then published by a rename that cannot replace
anything (Linux ``renameat2(RENAME_NOREPLACE)``) or, when replacing was asked
for, by an atomic exchange of the two folders (``RENAME_EXCHANGE``: the target
is never missing, and the old results are deleted only once the new ones are in
place).  The lock is an ``flock`` on ``.NAME.lock``: the kernel drops it when its
process dies, however it dies, so a lock that cannot be taken proves a live
writer, and a temporary folder whose lock can be taken is left over from a
killed run (:func:`sweep_stale`).
"""

from __future__ import annotations

import ctypes
import errno
import os
import re
import shutil
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Collection, Iterator

from .errors import OutputError, OutputExistsError, os_error

try:  # POSIX; elsewhere FolderLock falls back to an exclusive-create lock file
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

#: a leftover temporary folder is swept only when it is older than this, s (besides its lock
#: being free): a guard for writers that do not lock (an fdtool from before the locks)
STALE_AFTER_S = 60.0
#: how long :meth:`FolderLock.acquire` waits for a lock by default, s: long enough to ride out
#: another process's sweep (it holds a lock for milliseconds), short enough to fail fast when
#: another run is writing the same flight
LOCK_WAIT_S = 1.0
#: less free space than this in a results folder is refused before the analysis, bytes
MIN_FREE_BYTES = 1 << 20

#: the names of temporary and replaced folders (``tempfile.mkdtemp`` adds 8 characters of
#: ``[a-z0-9_]``) and of lock files; group ``name`` is the folder they belong to
_LEFTOVER = re.compile(r"^\.(?P<name>.+)\.[a-z0-9_]{8}\.(?:tmp|old)$")
_LOCKFILE = re.compile(r"^\.(?P<name>.+)\.lock$")
#: the probe file of :func:`check_writable` (it lives for milliseconds)
_PROBE_PREFIX = ".fdtool-write-check."
_PROBE = re.compile(r"^\.fdtool-write-check\.[a-z0-9_]{8}\.tmp$")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _publish(tmp: str | Path, mode: int = 0o666) -> None:
    # mkstemp/mkdtemp create private (0600/0700) entries; results are meant to be read by
    # others as any file the user writes would be, so apply the umask as open() does.
    os.chmod(tmp, mode & ~_umask())


def atomic_write_bytes(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    Raises
    ------
    OutputError
        The file cannot be written (no space, read-only file system, permission denied).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as e:
        raise OutputError(os_error(e, f"{path}: not written")) from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        _publish(tmp)
        os.replace(tmp, path)
    except OSError as e:
        raise OutputError(os_error(e, f"{path}: not written")) from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (see :func:`atomic_write_bytes`)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


@contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` when the block succeeds.

    For writers that want a file name (pyarrow, matplotlib, the MCAP writer).  An
    operating-system error of the rename is an :class:`OutputError`.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + "".join(path.suffixes), dir=path.parent)
        os.close(fd)
    except OSError as e:
        raise OutputError(os_error(e, f"{path}: not written")) from None
    try:
        yield Path(tmp)
        try:
            if os.path.exists(tmp):
                _publish(tmp)
            os.replace(tmp, path)
        except OSError as e:
            raise OutputError(os_error(e, f"{path}: not written")) from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


# -- renames that never replace ------------------------------------------------------------------------

_RENAME_NOREPLACE = 1
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
_renameat2_fn: object = None  # None: not looked up yet; False: not available


def _renameat2(src: Path, dst: Path, flags: int) -> bool:
    """Linux ``renameat2``; False when the system or the file system does not offer it."""
    global _renameat2_fn
    if not sys.platform.startswith("linux"):
        return False
    if _renameat2_fn is None:
        try:
            _renameat2_fn = getattr(ctypes.CDLL(None, use_errno=True), "renameat2")
        except (OSError, AttributeError):  # an old C library
            _renameat2_fn = False
    if _renameat2_fn is False:
        return False
    fn = _renameat2_fn
    if fn(_AT_FDCWD, os.fsencode(str(src)), _AT_FDCWD, os.fsencode(str(dst)), flags) == 0:  # type: ignore[operator]
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, getattr(errno, "ENOTSUP", errno.EINVAL)):
        return False  # a file system without the flag (some network and FUSE ones)
    raise OSError(err, os.strerror(err), str(src), None, str(dst))


def rename_noreplace(src: str | Path, dst: str | Path) -> None:
    """Rename ``src`` to ``dst``, failing if ``dst`` exists (a file, folder or link).

    Atomic where Linux ``renameat2(RENAME_NOREPLACE)`` works; elsewhere an existence
    check and a rename (a rename onto a non-empty folder fails on every POSIX system,
    and writers of fdtool's folders hold their :class:`FolderLock`).

    Raises
    ------
    FileExistsError
        ``dst`` exists.
    """
    src, dst = Path(src), Path(dst)
    try:
        if _renameat2(src, dst, _RENAME_NOREPLACE):
            return
    except OSError as e:
        if e.errno == errno.EEXIST:
            raise FileExistsError(errno.EEXIST, "File exists", str(dst)) from None
        raise
    if os.path.lexists(dst):
        raise FileExistsError(errno.EEXIST, "File exists", str(dst))
    try:
        os.rename(src, dst)
    except OSError as e:
        if e.errno in (errno.EEXIST, errno.ENOTEMPTY):
            raise FileExistsError(errno.EEXIST, "File exists", str(dst)) from None
        raise


def replace_directory(src: str | Path, dst: str | Path) -> None:
    """Put folder ``src`` in place of folder ``dst`` and delete the old ``dst``.

    An atomic exchange where Linux ``renameat2(RENAME_EXCHANGE)`` works (``dst``
    always exists, and a crash leaves the old results in the hidden temporary folder,
    which :func:`sweep_stale` removes); elsewhere the old folder is first renamed to
    a hidden ``.NAME.XXXXXXXX.old`` beside it (and put back if the second rename fails).
    """
    src, dst = Path(src), Path(dst)
    if _renameat2(src, dst, _RENAME_EXCHANGE):
        shutil.rmtree(src, ignore_errors=True)  # now the old results
        return
    old = Path(tempfile.mkdtemp(prefix=f".{dst.name}.", suffix=".old", dir=dst.parent))
    os.rmdir(old)
    os.rename(dst, old)
    try:
        os.rename(src, dst)
    except OSError:
        os.rename(old, dst)
        raise
    shutil.rmtree(old, ignore_errors=True)


# -- locks ---------------------------------------------------------------------------------------------


def lock_path(path: str | Path) -> Path:
    """The lock file of folder ``path``: ``.NAME.lock`` beside it."""
    p = Path(path)
    return p.parent / f".{p.name}.lock"


class FolderLock:
    """An exclusive lock on the name of a results folder, held by this process.

    ``fcntl.flock`` on the lock file :func:`lock_path` (created on acquire and
    removed on release).  The kernel releases it when the holding process and the
    children it forked have all ended, however they ended: a lock that cannot be
    taken proves a live writer.  The file holds the holder's pid (for messages).

    Parameters
    ----------
    path : path
        The folder the lock protects (it need not exist).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.file = lock_path(self.path)
        self._fd: int | None = None
        self._pid = 0  # the process that took it (a forked child's copy must not release it)

    @property
    def held(self) -> bool:
        """True while this object holds the lock."""
        return self._fd is not None

    def holder(self) -> str:
        """The pid written in the lock file ("" when unknown)."""
        try:
            return self.file.read_text(errors="replace").strip()[:20]
        except OSError:
            return ""

    def try_acquire(self) -> bool:
        """Take the lock if it is free (no waiting); True when taken.

        Raises
        ------
        OutputError
            The lock file cannot be created (read-only folder, permission denied).
        """
        if self._fd is not None:
            return True
        while True:
            try:
                fd = os.open(self.file, os.O_RDWR | os.O_CREAT | getattr(os, "O_CLOEXEC", 0), 0o644)
            except OSError as e:
                raise OutputError(os_error(e, f"{self.path}: cannot lock the results folder")) from None
            if fcntl is None:  # pragma: no cover - Windows: an exclusive open of a second name
                os.close(fd)
                return self._try_exclusive_create()
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as e:
                os.close(fd)
                if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    return False
                raise OutputError(os_error(e, f"{self.path}: cannot lock the results folder")) from None
            # the previous holder may have removed the file between our open and our flock:
            # then we hold a lock on a file nobody else will open; take the current one
            try:
                st, cur = os.fstat(fd), os.stat(self.file)
                same = (st.st_dev, st.st_ino) == (cur.st_dev, cur.st_ino)
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError:  # the pid is a courtesy for messages; the lock is what counts
            pass
        self._fd, self._pid = fd, os.getpid()
        return True

    def _try_exclusive_create(self) -> bool:  # pragma: no cover - Windows
        excl = self.file.with_name(self.file.name + ".excl")
        try:
            fd = os.open(excl, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
        except FileExistsError:
            return False
        self._fd, self._pid = fd, os.getpid()
        return True

    def acquire(self, wait_s: float = LOCK_WAIT_S) -> "FolderLock":
        """Take the lock, waiting up to ``wait_s`` seconds.

        Raises
        ------
        OutputError
            Another process holds it (the message names the folder and the holder's
            pid), or the lock file cannot be created.
        """
        deadline = time.monotonic() + max(0.0, wait_s)
        while not self.try_acquire():
            if time.monotonic() >= deadline:
                who = self.holder()
                raise OutputError(f"{self.path}: another fdtool run{f' (pid {who})' if who else ''} is writing "
                                  f"these results; wait for it to finish or use another --out")
            time.sleep(0.05)
        return self

    def release(self) -> None:
        """Remove the lock file and release the lock (no-op when not held)."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        if self._pid != os.getpid():  # a forked copy: the lock is its parent's, leave it
            os.close(fd)
            return
        try:
            if fcntl is None:  # pragma: no cover - Windows
                os.close(fd)
                os.unlink(self.file.with_name(self.file.name + ".excl"))
                return
            # unlink while still holding it: a process that opens the name afterwards gets a
            # new file (and the lock); one that opened the old file rechecks the name
            try:
                os.unlink(self.file)
            except OSError:
                pass
            fcntl.flock(fd, fcntl.LOCK_UN)  # for the forked children that share this open file too
        finally:
            os.close(fd)

    def __enter__(self) -> "FolderLock":
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()

    def __del__(self) -> None:  # a lock must never outlive its object
        try:
            self.release()
        except Exception:
            pass


# -- result folders -------------------------------------------------------------------------------------


@contextmanager
def atomic_directory(path: Path, overwrite: bool = False, lock: FolderLock | None = None) -> Iterator[Path]:
    """Yield a temporary directory beside ``path``; move it into place when the block succeeds.

    Parameters
    ----------
    path : Path
        Final directory.
    overwrite : bool
        Replace an existing directory at ``path`` (atomically: see
        :func:`replace_directory`); otherwise an existing ``path`` is an
        :class:`OutputExistsError`, checked both before the block and at the moment
        of publication (a rename that cannot replace).
    lock : FolderLock, optional
        The lock of ``path``, already held by the caller (who took it before its
        analysis); when None it is taken here for the duration of the block.

    Raises
    ------
    OutputExistsError
        ``path`` exists and ``overwrite`` is False.
    OutputError
        Another run is writing ``path``; ``path`` is not a folder (or is a symbolic
        link) and cannot be replaced; an operating-system error while writing (no
        space, read-only file system, permission denied).  Nothing is left behind.
    """
    path = Path(path)
    own = lock is None
    if own:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise OutputError(os_error(e, f"{path}: not written")) from None
        lock = FolderLock(path).acquire()
    tmp: Path | None = None
    try:
        _check_replaceable(path, overwrite)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
        except OSError as e:
            raise OutputError(os_error(e, f"{path}: not written")) from None
        try:
            yield tmp
            _publish(tmp, 0o777)
            # checked again now: the folder may have appeared during the work (written by a
            # process that does not lock, or by hand); with overwrite the exchange is atomic
            _check_replaceable(path, overwrite)
            if overwrite and os.path.lexists(path):
                replace_directory(tmp, path)
            else:
                rename_noreplace(tmp, path)
        except FileExistsError:
            raise OutputExistsError(f"{path} exists; use --overwrite to replace it") from None
        except OSError as e:
            raise OutputError(os_error(e, f"{path}: not written").replace(str(tmp), str(path))) from None
        except OutputError as e:  # a file of the block: name it as it would have been published
            if type(e) is OutputError and str(tmp) in str(e):
                raise OutputError(str(e).replace(str(tmp), str(path))) from None
            raise
    finally:
        if tmp is not None and os.path.lexists(tmp):
            shutil.rmtree(tmp, ignore_errors=True)
        if own:
            lock.release()


def _check_replaceable(path: Path, overwrite: bool) -> None:
    if not os.path.lexists(path):
        return
    if not overwrite:
        raise OutputExistsError(f"{path} exists; use --overwrite to replace it")
    if path.is_symlink() or not path.is_dir():
        raise OutputError(f"{path} exists and is not a results folder (a file or a symbolic link); "
                          f"fdtool replaces only folders, remove it yourself if it should go")


def sweep_stale(root: str | Path, min_age_s: float = STALE_AFTER_S, names: Collection[str] | None = None) -> list[Path]:
    """Remove the temporary folders (and lock files) that killed runs left in ``root``.

    A hidden ``.NAME.XXXXXXXX.tmp`` (or ``.old``) folder is removed when it is provably
    stale: its modification time is older than ``min_age_s`` **and** the lock of
    ``NAME`` can be taken (no live process holds it; the kernel drops a dead
    process's lock).  The lock is held while the folder is removed.  Lock files
    older than ``min_age_s`` that no process holds are removed too, and so are the
    write probes of :func:`check_writable` older than ``min_age_s``.  Nothing else
    is touched (not even a folder of that pattern that is a symbolic link).

    Parameters
    ----------
    root : path
        The folder to sweep (a results root).
    min_age_s : float
        Minimum age, s (0 when the caller knows the writer is dead, e.g. a batch whose
        worker was killed; the lock is still checked).
    names : collection of str, optional
        Only the leftovers of these folder names.

    Returns
    -------
    list of Path
        What was removed.
    """
    root = Path(root)
    removed: list[Path] = []
    now = time.time()
    try:
        entries = list(os.scandir(root))
    except OSError:  # no results folder yet, or unreadable: nothing to sweep
        return removed
    for e in sorted(entries, key=lambda e: e.name):
        m = _LEFTOVER.match(e.name)
        if m and names is not None and m["name"] not in names:
            continue
        try:
            if not m or not e.is_dir(follow_symlinks=False) or now - e.stat(follow_symlinks=False).st_mtime < min_age_s:
                continue
        except OSError:
            continue
        lock = FolderLock(root / m["name"])
        try:
            if not lock.try_acquire():
                continue  # a live run is writing it
            shutil.rmtree(e.path, ignore_errors=True)
            removed.append(Path(e.path))
        except OutputError:
            continue
        finally:
            lock.release()
    for e in sorted(entries, key=lambda e: e.name):
        m = _LOCKFILE.match(e.name)
        if m and names is not None and m["name"] not in names:
            continue
        try:
            if (not m or not e.is_file(follow_symlinks=False)
                    or now - e.stat(follow_symlinks=False).st_mtime < min_age_s):
                continue
        except OSError:
            continue
        lock = FolderLock(root / m["name"])
        try:
            if lock.try_acquire():
                removed.append(Path(e.path))  # removed by the release below
        except OutputError:
            continue
        finally:
            lock.release()
    for e in entries:  # write probes of check_writable whose process was killed in those milliseconds
        try:
            if (names is None and _PROBE.match(e.name) and e.is_file(follow_symlinks=False)
                    and now - e.stat(follow_symlinks=False).st_mtime >= min_age_s):
                os.unlink(e.path)
                removed.append(Path(e.path))
        except OSError:
            continue
    return removed


def check_writable(folder: str | Path, what: str = "--out") -> Path:
    """Create ``folder`` if needed and check that a file can be written in it.

    A small file is written, flushed to disk and removed, and the free space must be
    at least :data:`MIN_FREE_BYTES`, so that a read-only, full or forbidden results
    folder is reported before an analysis rather than after it.

    Raises
    ------
    OutputError
        One line naming ``what``, the folder and the reason.
    """
    folder = Path(folder)
    if os.path.lexists(folder) and not folder.is_dir():
        raise OutputError(f"{what} {folder}: exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=_PROBE_PREFIX, suffix=".tmp", dir=folder)
        try:
            os.write(fd, b"fdtool\n")
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(probe)
        st = os.statvfs(folder) if hasattr(os, "statvfs") else None
    except OSError as e:
        raise OutputError(os_error(e, f"{what} {folder}: cannot write results")) from None
    if st is not None and st.f_bavail * st.f_frsize < MIN_FREE_BYTES:
        free = st.f_bavail * st.f_frsize
        raise OutputError(f"{what} {folder}: cannot write results: only {free // 1024} KiB free "
                          f"(at least {MIN_FREE_BYTES // 1024} KiB needed)")
    return folder
