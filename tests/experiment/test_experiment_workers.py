"""Pool workers die with their parent and never hold the folder lock; spawn start method."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest
from conftest import write_config
from process_helpers import children, start_times, wait_dead

import mrta.experiment.executors as executors
import mrta.experiment.runner as runner
from mrta.config import load_config
from mrta.errors import MrtaError
from mrta.experiment.store import RunStore
from mrta.experiment.workers import pool_context

linux_only = pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc")


@linux_only
def test_sigkill_of_the_parent_alone_then_resume_one_second_later(tmp_path: Path) -> None:
    """kill -9 of 'mrta run' only (not its process group): its workers die, the lock is
    free, and the same command 1 s later resumes to byte-identical outputs."""
    yaml_path = write_config(tmp_path, runs=60)  # 240 runs; a few seconds on 2 workers
    ref, out = tmp_path / "ref", tmp_path / "out"
    runner.run_experiment(load_config(yaml_path), ref, workers=2, progress=False)
    cmd = [sys.executable, "-m", "mrta.cli", "-q", "run", str(yaml_path), "--out", str(out),
           "--workers", "2", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    store = out / "runs.jsonl"
    end = time.monotonic() + 300  # hang guard only, never a speed check
    while not (store.exists() and store.read_bytes().count(b"\n") >= 1):
        assert proc.poll() is None and time.monotonic() < end, proc.stderr and proc.stderr.read()
        time.sleep(0.01)
    workers = start_times(children(proc.pid))
    assert len(workers) == 2
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=120)
    kept = store.read_bytes().count(b"\n")
    assert kept < 240, "the sweep finished before it was killed"
    try:
        time.sleep(1.0)  # the user's scenario: the same command again 1 s after the kill
        done = subprocess.run(cmd, timeout=300, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr  # not refused by the folder lock
        survivors = wait_dead(workers, hang_guard=60.0)
        assert not survivors, "pool workers outlived their parent"
    finally:  # leave no orphan behind when this fails
        for pid in wait_dead(workers, hang_guard=0.0):
            os.kill(pid, signal.SIGKILL)
    for name in ("runs.csv", "summary.json"):
        assert (out / name).read_bytes() == (ref / name).read_bytes(), name


def test_forked_child_does_not_keep_the_folder_lock(tmp_path: Path) -> None:
    first = RunStore(tmp_path)
    first.lock()
    ready_r, ready_w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child just lives on for a while, as an orphaned worker would
        os.write(ready_w, b"x")
        time.sleep(3)
        os._exit(0)
    os.read(ready_r, 1)  # the child is past its at-fork hooks
    os.close(ready_r)
    os.close(ready_w)
    try:
        first.close()
        second = RunStore(tmp_path)
        second.lock()  # refused on a flock the child inherited
        second.close()
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)


def test_pool_runs_with_spawn_start_method(tiny_yaml: Path, tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    runner.run_experiment(load_config(tiny_yaml), tmp_path / "fork", workers=1, progress=False)
    methods: list[str] = []

    class Spy(ProcessPoolExecutor):
        def __init__(self, *args, mp_context, **kw) -> None:  # type: ignore[no-untyped-def]
            methods.append(mp_context.get_start_method())
            super().__init__(*args, mp_context=mp_context, **kw)

    monkeypatch.setattr(executors, "ProcessPoolExecutor", Spy)
    monkeypatch.setenv("MRTA_START_METHOD", "spawn")
    runner.run_experiment(load_config(tiny_yaml), tmp_path / "spawn", workers=2, progress=False)
    assert methods == ["spawn"]  # one pool for the learning phase and the runs
    for name in ("runs.csv", "summary.json", "learned_factors.json"):
        assert (tmp_path / "spawn" / name).read_bytes() == (tmp_path / "fork" / name).read_bytes()


def test_unknown_start_method_is_one_line_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MRTA_START_METHOD", "thread")
    with pytest.raises(MrtaError, match="MRTA_START_METHOD: 'thread' is not a start method"):
        pool_context()
