"""Resume, refusal of a different config, worker-count independence, SIGKILL and Ctrl-C."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import write_config
from process_helpers import children, start_times, wait_dead

import mrta.experiment.runner as runner
from mrta.config import load_config
from mrta.errors import MrtaError
from mrta.experiment.stats import paired_difference

linux_only = pytest.mark.skipif(not Path("/proc/self/task").exists(), reason="needs /proc")

OUTPUTS = ("runs.csv", "summary.json", "learned_factors.json", "learning_trace.csv")


def _same_outputs(a: Path, b: Path) -> None:
    for name in OUTPUTS:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def _count_runs(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    done: list[int] = []
    real = runner.run_job

    def counting(job: runner.Job) -> list:
        done.extend(job.runs)
        return real(job)

    monkeypatch.setattr(runner, "run_job", counting)
    return done


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An uninterrupted serial sweep of the tiny config."""
    folder = tmp_path_factory.mktemp("ref")
    cfg = load_config(write_config(folder))
    runner.run_experiment(cfg, folder / "out", workers=1, progress=False)
    return folder / "out"


def test_worker_count_does_not_change_outputs(tiny_yaml: Path, tmp_path: Path, reference: Path) -> None:
    runner.run_experiment(load_config(tiny_yaml), tmp_path / "w2", workers=2, progress=False)
    _same_outputs(reference, tmp_path / "w2")


def test_resume_skips_finished_runs(tiny_yaml: Path, tmp_path: Path, reference: Path,
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = load_config(tiny_yaml)
    out = tmp_path / "out"
    runner.run_experiment(cfg, out, workers=1, progress=False)
    lines = (out / "runs.jsonl").read_bytes().splitlines(keepends=True)
    (out / "runs.jsonl").write_bytes(b"".join(lines[:-5]))  # as if the last 5 were lost
    lost = sorted(json.loads(x)["run"] for x in lines[-5:])
    done = _count_runs(monkeypatch)
    runner.run_experiment(cfg, out, workers=1, progress=False)
    assert sorted(done) == lost
    _same_outputs(reference, out)
    done.clear()
    runner.run_experiment(cfg, out, workers=1, progress=False)  # nothing left to do
    assert done == []
    assert len((out / "runs.jsonl").read_bytes().splitlines()) == len(lines)


def test_different_config_is_refused(tmp_path: Path, reference: Path) -> None:
    other = load_config(write_config(tmp_path, n_poor=[1]))  # (a larger runs would extend)
    before = (reference / "runs.jsonl").read_bytes()
    with pytest.raises(MrtaError, match="holds results of a different config"):
        runner.run_experiment(other, reference, workers=1, progress=False)
    assert (reference / "runs.jsonl").read_bytes() == before


def test_a_folder_written_before_a_new_config_key_resumes(tiny_yaml: Path, tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """A config.yaml without keys added since (here experiment.learners and .models) is the
    same config with their defaults: the folder resumes; a real difference is still refused."""
    import yaml

    cfg = load_config(tiny_yaml)
    out = tmp_path / "out"
    runner.run_experiment(cfg, out, workers=1, progress=False)
    stored = yaml.safe_load((out / "config.yaml").read_text())
    del stored["experiment"]["learners"], stored["experiment"]["models"]
    (out / "config.yaml").write_text(yaml.safe_dump(stored))
    done = _count_runs(monkeypatch)
    runner.run_experiment(cfg, out, workers=1, progress=False)  # nothing left to do
    assert done == []
    stored["experiment"]["n_poor"] = [2]
    (out / "config.yaml").write_text(yaml.safe_dump(stored))
    with pytest.raises(MrtaError, match="holds results of a different config"):
        runner.run_experiment(cfg, out, workers=1, progress=False)


def test_corrupt_store_stops_the_sweep(tiny_yaml: Path, tmp_path: Path) -> None:
    cfg = load_config(tiny_yaml)
    out = tmp_path / "out"
    runner.run_experiment(cfg, out, workers=1, progress=False)
    raw = (out / "runs.jsonl").read_bytes().replace(b'"strategy"', b'"strat', 1)
    (out / "runs.jsonl").write_bytes(raw)
    with pytest.raises(MrtaError, match="line 1 is corrupt"):
        runner.run_experiment(cfg, out, workers=1, progress=False)
    assert (out / "runs.jsonl").read_bytes() == raw


def test_summary_paired_matches_runs_csv(reference: Path) -> None:
    rows = list(csv.DictReader((reference / "runs.csv").open()))
    summary = json.loads((reference / "summary.json").read_text())
    assert summary["paired"]
    for p in summary["paired"]:
        sel = {s: {int(r["run"]): float(r["score"]) for r in rows if float(r["mu"]) == p["mu"]
                   and int(r["n_poor"]) == p["n_poor"] and r["strategy"] == s}
               for s in ("policy_learner", "naive")}
        assert p == {**p, **paired_difference(sel["policy_learner"], sel["naive"])}
        assert p["runs"] == 6


def _start(args: list[str], out: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "mrta.cli", "run", *args, "--out", str(out), "--no-progress"],
        start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
        # the shell of a CI job may leave SIGINT ignored; a terminal user's process has it
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _wait_lines(path: Path, proc: subprocess.Popen, minimum: int, timeout: float = 300) -> int:
    """Wait for ``minimum`` lines; ``timeout`` (s) is a hang guard, not a speed check."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        n = path.read_bytes().count(b"\n") if path.exists() else 0
        if n >= minimum:
            return n
        assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
        time.sleep(0.01)
    raise AssertionError(f"{path}: fewer than {minimum} lines after {timeout} s")


def test_sigkill_then_resume_is_byte_identical(tmp_path: Path) -> None:
    yaml_path = write_config(tmp_path, runs=50)  # 200 runs in 8 jobs of 25
    ref, out = tmp_path / "ref", tmp_path / "out"
    runner.run_experiment(load_config(yaml_path), ref, workers=2, progress=False)
    proc = _start([str(yaml_path), "--workers", "2"], out)
    seen = _wait_lines(out / "runs.jsonl", proc, 1)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=120)
    kept = (out / "runs.jsonl").read_bytes().count(b"\n")
    assert seen <= kept < 200, "the sweep finished before it was killed"
    assert not (out / "summary.json").exists()
    rc = subprocess.run([sys.executable, "-m", "mrta.cli", "-q", "run", str(yaml_path),
                         "--out", str(out), "--workers", "2", "--no-progress"], timeout=120).returncode
    assert rc == 0
    assert (out / "summary.json").read_bytes() == (ref / "summary.json").read_bytes()
    assert (out / "runs.csv").read_bytes() == (ref / "runs.csv").read_bytes()


@linux_only
def test_ctrl_c_stops_pool_cleanly_and_says_how_to_resume(tmp_path: Path) -> None:
    """Ctrl-C mid-sweep: exit 130 with the resume hint, a partial store of whole lines,
    and no pool worker left running (no wall-clock bound: only hang guards)."""
    yaml_path = write_config(tmp_path, runs=120)
    out = tmp_path / "out"
    proc = _start([str(yaml_path), "--workers", "2"], out)
    _wait_lines(out / "runs.jsonl", proc, 1)
    workers = start_times(children(proc.pid))
    assert len(workers) == 2
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole group
    try:
        _, err = proc.communicate(timeout=120)  # hang guard only
        assert proc.returncode == 130, err
        assert "run the same command again" in err
        assert "Traceback" not in err
        rows = (out / "runs.jsonl").read_bytes()
        assert rows.endswith(b"\n") and 0 < rows.count(b"\n") < 480
        assert not wait_dead(workers, hang_guard=60.0), "pool workers outlived the Ctrl-C"
    finally:  # leave no process behind when this fails
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        for pid in wait_dead(workers, hang_guard=0.0):
            os.kill(pid, signal.SIGKILL)
