"""fdtool.io.atomic: result folders published without replacement, locked, and swept when left over."""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import time
from pathlib import Path

import pytest

from fdtool.errors import OutputError, OutputExistsError
from fdtool.io.atomic import (
    FolderLock,
    atomic_directory,
    atomic_write_text,
    check_writable,
    lock_path,
    rename_noreplace,
    replace_directory,
    sweep_stale,
)


def _write(folder: Path, text: str) -> None:
    (folder / "result.txt").write_text(text)


def test_publishes_complete_folder_and_never_replaces(tmp_path: Path) -> None:
    dest = tmp_path / "f1"
    with atomic_directory(dest) as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".f1.") and tmp.name.endswith(".tmp")
        _write(tmp, "first")
        assert not dest.exists()  # nothing in place until the block is done
    assert (dest / "result.txt").read_text() == "first"
    with pytest.raises(OutputExistsError, match="exists; use --overwrite"):
        with atomic_directory(dest) as tmp:
            pytest.fail("the block must not run when the folder exists")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f1"]  # no temporary folder, no lock left


def test_folder_appearing_during_the_work_is_not_replaced(tmp_path: Path) -> None:
    """Another writer (one that does not lock) creates the folder while this one works: publication
    fails and the other's results stay as they are."""
    dest = tmp_path / "f1"
    with pytest.raises(OutputExistsError):
        with atomic_directory(dest) as tmp:
            _write(tmp, "mine")
            dest.mkdir()
            _write(dest, "theirs")
    assert (dest / "result.txt").read_text() == "theirs"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f1"]


def test_overwrite_swaps_atomically_and_removes_the_old(tmp_path: Path) -> None:
    dest = tmp_path / "f1"
    dest.mkdir()
    _write(dest, "old")
    (dest / "stale.png").write_text("x")
    with atomic_directory(dest, overwrite=True) as tmp:
        _write(tmp, "new")
        assert (dest / "result.txt").read_text() == "old"  # the old results stay until the new are done
    assert sorted(p.name for p in dest.iterdir()) == ["result.txt"] and (dest / "result.txt").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f1"]


def test_overwrite_refuses_a_file_or_a_link(tmp_path: Path) -> None:
    (tmp_path / "elsewhere").mkdir()
    _write(tmp_path / "elsewhere", "keep")
    (tmp_path / "f1").symlink_to(tmp_path / "elsewhere")
    (tmp_path / "f2").write_text("a file")
    for name in ("f1", "f2"):
        with pytest.raises(OutputError, match="not a results folder"):
            with atomic_directory(tmp_path / name, overwrite=True):
                pass
    assert (tmp_path / "elsewhere" / "result.txt").read_text() == "keep" and (tmp_path / "f2").read_text() == "a file"


def test_failed_block_leaves_nothing(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError):
        with atomic_directory(tmp_path / "f1") as tmp:
            _write(tmp, "half")
            raise RuntimeError("the report failed")
    assert list(tmp_path.iterdir()) == []


def test_rename_noreplace_and_replace_directory(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    with pytest.raises(FileExistsError):
        rename_noreplace(a, b)  # even onto an empty folder (os.rename would replace it)
    (tmp_path / "c").write_text("x")
    with pytest.raises(FileExistsError):
        rename_noreplace(a, tmp_path / "c")
    rename_noreplace(a, tmp_path / "d")
    assert (tmp_path / "d").is_dir() and not a.exists()
    _write(tmp_path / "d", "new")
    replace_directory(tmp_path / "d", b)
    assert (b / "result.txt").read_text() == "new" and not (tmp_path / "d").exists()


def _hold_lock(path: str, ready, release) -> None:  # noqa: ANN001
    lock = FolderLock(path).acquire()
    ready.set()
    release.wait(30)
    lock.release()


def test_lock_excludes_other_processes_and_names_the_holder(tmp_path: Path) -> None:
    ctx = mp.get_context("fork")
    ready, release = ctx.Event(), ctx.Event()
    p = ctx.Process(target=_hold_lock, args=(str(tmp_path / "f1"), ready, release))
    p.start()
    try:
        assert ready.wait(30)
        with pytest.raises(OutputError, match=rf"another fdtool run \(pid {p.pid}\) is writing"):
            FolderLock(tmp_path / "f1").acquire(wait_s=0.2)
        with pytest.raises(OutputError, match="another fdtool run"):
            with atomic_directory(tmp_path / "f1"):
                pass
        assert FolderLock(tmp_path / "f2").try_acquire()  # another flight's lock is free
    finally:
        release.set()
        p.join(30)
    with FolderLock(tmp_path / "f1") as lock:  # free again once its holder let go
        assert lock.held and lock_path(tmp_path / "f1").exists()
    assert not lock_path(tmp_path / "f1").exists()  # removed on release


def test_lock_of_a_killed_process_is_free(tmp_path: Path) -> None:
    ctx = mp.get_context("fork")
    ready, release = ctx.Event(), ctx.Event()
    p = ctx.Process(target=_hold_lock, args=(str(tmp_path / "f1"), ready, release))
    p.start()
    assert ready.wait(30)
    os.kill(p.pid, signal.SIGKILL)
    p.join(30)
    assert lock_path(tmp_path / "f1").exists()  # the file stays, the lock went with the process
    assert FolderLock(tmp_path / "f1").acquire(wait_s=0).held


def test_forked_copy_of_a_lock_does_not_release_it(tmp_path: Path) -> None:
    lock = FolderLock(tmp_path / "f1").acquire()
    pid = os.fork()
    if pid == 0:  # the child's copy goes away with the child
        lock.release()
        os._exit(0)
    os.waitpid(pid, 0)
    assert not FolderLock(tmp_path / "f1").try_acquire()  # still held here
    lock.release()


def _age(path: Path, seconds: float) -> None:
    t = time.time() - seconds
    os.utime(path, (t, t), follow_symlinks=False)


def test_sweep_removes_only_provably_stale_leftovers(tmp_path: Path) -> None:
    old_tmp = tmp_path / ".f1.abcd1234.tmp"      # a killed run's: old, its lock free
    old_swap = tmp_path / ".f2.abcd1234.old"     # an interrupted replacement's
    fresh = tmp_path / ".f3.abcd1234.tmp"        # too young: a writer that does not lock may own it
    locked = tmp_path / ".f4.abcd1234.tmp"       # old, but a live process holds its lock
    other = tmp_path / ".notes.tmp"              # not fdtool's pattern
    link = tmp_path / ".f5.abcd1234.tmp"         # fdtool's pattern, but a link: never followed
    for d in (old_tmp, old_swap, fresh, locked, other):
        d.mkdir()
        (d / "x").write_text("x")
    (tmp_path / "target").mkdir()
    link.symlink_to(tmp_path / "target")
    (tmp_path / "f1").mkdir()  # a published result
    stale_lock = lock_path(tmp_path / "f6")
    stale_lock.write_text("12345\n")
    for p in (old_tmp, old_swap, locked, other, link, stale_lock):
        _age(p, 3600)
    holder = FolderLock(tmp_path / "f4").acquire()
    _age(lock_path(tmp_path / "f4"), 3600)
    try:
        removed = sweep_stale(tmp_path, min_age_s=60)
    finally:
        holder.release()
    assert sorted(p.name for p in removed) == sorted([old_tmp.name, old_swap.name, stale_lock.name])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [fresh.name, locked.name, other.name, link.name, "target", "f1"])
    assert sweep_stale(tmp_path / "missing") == []


def test_sweep_by_name_without_age(tmp_path: Path) -> None:
    for n in ("a", "b"):
        (tmp_path / f".{n}.abcd1234.tmp").mkdir()
    assert [p.name for p in sweep_stale(tmp_path, min_age_s=0, names={"a"})] == [".a.abcd1234.tmp"]
    assert [p.name for p in tmp_path.iterdir()] == [".b.abcd1234.tmp"]


def test_check_writable(tmp_path: Path) -> None:
    assert check_writable(tmp_path / "new" / "deeper").is_dir()
    assert list((tmp_path / "new" / "deeper").iterdir()) == []  # the probe is gone
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="exists and is not a folder"):
        check_writable(tmp_path / "file")
    with pytest.raises(OutputError, match="--out .*cannot write results"):
        check_writable(tmp_path / "file" / "below")


def test_write_errors_are_output_errors(tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    import errno

    def full(*a, **k):  # noqa: ANN002, ANN003
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(OutputError, match=r"a\.txt: not written: No space left on device"):
        atomic_write_text(tmp_path / "a.txt", "x")
    assert list(tmp_path.iterdir()) == []  # the temporary file went too
