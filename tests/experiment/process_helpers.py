"""Linux /proc helpers for the tests that check pool workers die (hang guards only)."""

from __future__ import annotations

import time
from pathlib import Path


def children(pid: int) -> set[int]:
    """Pids of the direct children of ``pid`` (Linux /proc)."""
    out: set[int] = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        out.update(int(x) for x in (task / "children").read_text().split())
    return out


def _stat(pid: int) -> list[str] | None:
    """Fields 3.. of /proc/PID/stat (state first), None once the pid is gone."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (FileNotFoundError, ProcessLookupError):
        return None


def start_times(pids: set[int]) -> dict[int, str]:
    """pid -> start time (clock ticks since boot): tells a process from a later one that
    reuses its pid."""
    return {p: f[19] for p in pids if (f := _stat(p)) is not None}


def alive(pid: int, started: str | None = None) -> bool:
    """True while ``pid`` exists, is not a zombie and (if given) started at ``started``."""
    f = _stat(pid)
    return f is not None and f[0] != "Z" and (started is None or f[19] == started)


def wait_dead(procs: dict[int, str], hang_guard: float = 120.0) -> set[int]:
    """Poll until none of ``procs`` (from :func:`start_times`) is alive; returns the
    survivors (empty unless the generous ``hang_guard`` in s ran out: a hang guard, not a
    speed check)."""
    end = time.monotonic() + hang_guard
    while (left := {p for p, t in procs.items() if alive(p, t)}) and time.monotonic() < end:
        time.sleep(0.05)
    return left
