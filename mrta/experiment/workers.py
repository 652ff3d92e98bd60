"""What every local pool worker does first: ignore Ctrl-C (the parent terminates us) and
die with the parent, so a ``kill -9`` of ``mrta run`` leaves no orphan computing on.

Linux: ``prctl(PR_SET_PDEATHSIG, SIGKILL)``; everywhere: a daemon thread that exits the
worker once its parent is gone (polled every ``WATCH_INTERVAL`` s). The start method of
the pool is ``fork`` on Linux and ``spawn`` elsewhere; ``MRTA_START_METHOD`` (``fork``,
``spawn`` or ``forkserver``) overrides it.
"""

from __future__ import annotations

import ctypes
import logging
import multiprocessing as mp
import os
import signal
import sys
import threading
from multiprocessing.context import BaseContext

from mrta.errors import MrtaError

log = logging.getLogger(__name__)

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
WATCH_INTERVAL = 0.5  # s
START_METHODS = ("fork", "spawn", "forkserver")


def pool_context() -> BaseContext:
    """The multiprocessing context of local pools (see the module docstring)."""
    method = os.environ.get("MRTA_START_METHOD") or ("fork" if sys.platform.startswith("linux")
                                                     else "spawn")
    if method not in START_METHODS or method not in mp.get_all_start_methods():
        valid = [m for m in START_METHODS if m in mp.get_all_start_methods()]
        raise MrtaError(f"MRTA_START_METHOD: {method!r} is not a start method here; valid: "
                        f"{', '.join(valid)}")
    return mp.get_context(method)


def _set_parent_death_signal() -> bool:
    """Ask the Linux kernel to SIGKILL this process when its parent dies."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return int(libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)) == 0
    except (OSError, AttributeError):  # pragma: no cover - no libc prctl
        return False


def _watch_parent(parent: int) -> None:
    stop = threading.Event()
    while not stop.wait(WATCH_INTERVAL):
        if os.getppid() != parent:
            os._exit(1)


def init_worker(parent: int) -> None:
    """Pool initializer; ``parent`` is the pid of the process that owns the pool."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # not the parent's SIGTERM-as-Ctrl-C
    _set_parent_death_signal()
    if os.getppid() != parent:  # the parent died before the line above took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), name="mrta-parent-watch",
                     daemon=True).start()
