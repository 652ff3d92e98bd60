"""What users tripped over: default folder per backend, extending a sweep, no flag silently
ignored or capped, option names that say what they take."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_cli_errors import EPISODE, TINY, assert_one_line_error, run_cli

import mrta.bench as bench
import mrta.experiment.runner as runner
from mrta.cli import default_out
from mrta.config import load_config, replace


def test_default_results_folder_includes_the_backend(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str],
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = load_config(TINY)
    assert default_out(cfg) == Path("results/tiny/kinematic")
    assert default_out(replace(cfg, backend="physics")) == Path("results/tiny/physics")
    monkeypatch.chdir(tmp_path)
    rc, _, err = run_cli(["run", TINY, "--no-progress"], capsys)
    assert rc == 0, err
    assert json.loads((tmp_path / "results/tiny/kinematic/summary.json").read_text())[
        "backend"] == "kinematic"


def _count_runs(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, int]]:
    done: list[tuple[str, int]] = []
    real = runner.run_job

    def counting(job: runner.Job) -> list:
        done.extend((job.strategy, k) for k in job.runs)
        return real(job)

    monkeypatch.setattr(runner, "run_job", counting)
    return done


def test_larger_runs_extends_the_sweep_with_only_the_new_runs(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    out, fresh = tmp_path / "out", tmp_path / "fresh"
    assert run_cli(["run", TINY, "--out", str(fresh), "--runs", "4", "--no-progress"], capsys)[0] == 0
    assert run_cli(["run", TINY, "--out", str(out), "--no-progress"], capsys)[0] == 0  # 2 runs
    first = (out / "runs.jsonl").read_bytes()
    done = _count_runs(monkeypatch)
    rc, _, err = run_cli(["run", TINY, "--out", str(out), "--runs", "4", "--no-progress"], capsys)
    assert rc == 0, err
    assert sorted(done) == [(s, k) for s in ("naive", "policy_learner") for k in (2, 3)]
    assert (out / "runs.jsonl").read_bytes().startswith(first)  # nothing rewritten
    for name in ("runs.csv", "summary.json", "learned_factors.json", "config.yaml"):
        assert (out / name).read_bytes() == (fresh / name).read_bytes(), name


def test_smaller_runs_is_refused_and_nothing_changes(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert run_cli(["run", TINY, "--out", str(out), "--runs", "3", "--no-progress"], capsys)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    rc, _, err = run_cli(["run", TINY, "--out", str(out), "--runs", "2", "--no-progress"], capsys)
    assert_one_line_error(rc, err, str(out), "holds a sweep of 3 runs", "--runs 2 would report a subset")
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    rc, _, err = run_cli(["run", TINY, "--out", str(out), "--runs", "4", "--seed", "9",
                          "--no-progress"], capsys)
    assert_one_line_error(rc, err, "holds results of a different config")  # runs + another key


@pytest.mark.parametrize("args,expected", [
    (["run", TINY, "--record", "2"], "--record: renamed --record-runs N"),
    (["bench", "--record"], "--record: renamed --with-recording"),
    (["validate-physics", TINY, "--backend", "kinematic"],
     "--backend: not an option here: validate-physics always learns on kinematic and on physics"),
    (["bench", "--episodes", "0"], "--episodes: expected an integer >= 1, got 0"),
])
def test_old_or_meaningless_flags_are_one_line_errors(args: list[str], expected: str,
                                                      capsys: pytest.CaptureFixture[str],
                                                      tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    rc, _, err = run_cli(args, capsys)
    assert_one_line_error(rc, err, expected)
    assert list(tmp_path.iterdir()) == []


def test_bench_episodes_are_used_as_given_on_physics(monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    calls: list[tuple[str, int]] = []

    def fake_time(cfg, episodes):  # type: ignore[no-untyped-def]
        calls.append((cfg.backend, episodes))
        return {"ms_per_episode": 1.0}

    monkeypatch.setattr(bench, "time_episodes", fake_time)
    monkeypatch.setattr("mrta.motion.physics.bench.bench_physics", lambda cfg: {})
    for args in (["--backend", "physics", "--episodes", "7"], ["--backend", "physics"], []):
        rc, out, err = run_cli(["bench", *args, "--json"], capsys)
        assert rc == 0, err
    assert calls == [("physics", 7), ("physics", 3), ("kinematic", 30)]


def test_episode_record_still_takes_a_path(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    rrd = tmp_path / "one.rrd"
    rc, _, err = run_cli([*EPISODE, "--strategy", "naive", "--record", str(rrd)], capsys)
    assert rc == 0, err
    assert rrd.stat().st_size > 0
