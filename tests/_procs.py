"""Processes seen through Linux /proc, for the kill tests."""

from __future__ import annotations

from pathlib import Path

HAVE_PROC = Path("/proc/self/task").is_dir()


def children(pid: int) -> list[int]:
    """The child processes of ``pid`` (empty when it has none or is gone)."""
    try:
        return [int(x) for x in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def running(pid: int) -> bool:
    """True while ``pid`` exists and is not a zombie (a dead child nobody has reaped yet)."""
    try:
        return "State:\tZ" not in Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
