"""Inputs that validated but meant nothing: empty experiments, numbers in scientific
notation, NaN scores, replaying a file that is no recording, a full disk."""

from __future__ import annotations

import errno
import json
import math
import os
from pathlib import Path

import pytest
import yaml
from test_cli_errors import TINY, assert_one_line_error, run_cli

from mrta.config import ConfigError, config_from_dict, load_config

# -- empty experiments ----------------------------------------------------------------

def test_an_experiment_without_tasks_is_refused_at_validation(tmp_path: Path,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    """tasks.per_robot 0 ran and reported NaN scores with exit 0."""
    cfg = tmp_path / "c.yaml"
    data = yaml.safe_load(Path(TINY).read_text())
    cfg.write_text(yaml.safe_dump({**data, "tasks": {"per_robot": 0}}))
    rc, _, err = run_cli(["validate", str(cfg)], capsys)
    assert_one_line_error(rc, err, "tasks.per_robot: expected a value >= 1, got 0")
    rc, _, err = run_cli(["run", TINY, "--set", "tasks.per_robot=0", "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(rc, err, "tasks.per_robot: expected a value >= 1, got 0")
    assert not (tmp_path / "o").exists()


# -- scientific notation --------------------------------------------------------------

def test_numbers_in_scientific_notation_are_numbers_in_a_file(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("arena: {size: 4e1}\nlearning: {eta: 1.5E-1, epsilon: 5e-1}\n"
                    "experiment: {runs: 1e1}\nphysics: {dt: 2.5e-2}\n")
    cfg = load_config(path)
    assert (cfg.arena.size, cfg.learning.eta, cfg.learning.epsilon) == (40.0, 0.15, 0.5)
    assert cfg.experiment.runs == 10 and isinstance(cfg.experiment.runs, int)
    assert cfg.physics.dt == 0.025


def test_numbers_in_scientific_notation_are_numbers_in_set(capsys: pytest.CaptureFixture[str]) -> None:
    rc, out, err = run_cli(["validate", TINY, "--set", "arena.size=2.5E+1",
                            "--set", "learning.eta=1e-1"], capsys)
    assert rc == 0, err
    assert "arena 25 x 25 m" in out


def test_a_fractional_count_is_still_refused() -> None:
    with pytest.raises(ConfigError, match="experiment.runs: expected an integer, got 2.5"):
        config_from_dict({"experiment": {"runs": 2.5e0}})


# -- NaN scores -----------------------------------------------------------------------

def test_a_run_that_scores_nan_does_not_exit_0(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    """Every result is written, then one line says how many runs scored NaN, exit 2."""
    from mrta.experiment import runner

    real = runner.run_job

    def nan_naive(job: runner.Job) -> list[dict]:
        rows = real(job)
        return [{**r, "score": math.nan} if r["strategy"] == "naive" else r for r in rows]

    monkeypatch.setattr(runner, "run_job", nan_naive)
    out = tmp_path / "o"
    rc, _, err = run_cli(["run", TINY, "--out", str(out), "--no-progress"], capsys)
    assert_one_line_error(rc, err, str(out), "2 of 4 runs scored NaN")
    assert (out / "summary.json").exists() and (out / "fig5.png").exists()


# -- replay ---------------------------------------------------------------------------

def test_replay_of_a_file_that_is_no_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """A one-line error before any display is looked for (it said "no display", exit 0)."""
    from mrta.recording import viewer

    monkeypatch.setattr(viewer, "has_display", lambda: pytest.fail("looked for a display"))
    for name, data in (("notes.rrd", b"hello"), ("empty.rrd", b""), ("c.yaml", b"name: x\n")):
        (tmp_path / name).write_bytes(data)
        rc, _, err = run_cli(["replay", str(tmp_path / name)], capsys)
        assert_one_line_error(rc, err, str(tmp_path / name), "not a Rerun recording")


def test_replay_of_a_recording_goes_on_to_the_viewer(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    from mrta.recording import viewer

    rec = tmp_path / "x.rrd"
    rec.write_bytes(b"RRF2" + bytes(16))
    monkeypatch.setattr(viewer, "has_display", lambda: False)
    rc, _, err = run_cli(["replay", str(rec)], capsys)
    assert rc == 0, err


# -- full disk ------------------------------------------------------------------------

def _full_disk_on(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    """``os.fsync`` of the temporary file of ``name`` fails with ENOSPC."""
    real = os.fsync

    def fsync(fd: int) -> None:
        if os.path.basename(os.readlink(f"/proc/self/fd/{fd}")).startswith(f".{name}.tmp"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)


def test_a_full_disk_names_the_file_and_leaves_no_temporary_file(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "o"
    _full_disk_on(monkeypatch, "learning_trace.csv")
    rc, _, err = run_cli(["run", TINY, "--out", str(out), "--no-progress"], capsys)
    assert_one_line_error(rc, err, f"{out / 'learning_trace.csv'}: No space left on device")
    assert not [p.name for p in out.iterdir() if ".tmp" in p.name]
    monkeypatch.undo()  # space again: the same command resumes and finishes
    rc, _, err = run_cli(["run", TINY, "--out", str(out), "--no-progress"], capsys)
    assert rc == 0, err
    assert json.loads((out / "summary.json").read_text())["runs_per_group"] == 2
    assert not [p.name for p in out.iterdir() if ".tmp" in p.name]


def test_a_failed_atomic_write_keeps_the_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from mrta.experiment.store import atomic_write

    path = tmp_path / "summary.json"
    path.write_text("old")
    _full_disk_on(monkeypatch, "summary.json")
    with pytest.raises(OSError) as exc:
        atomic_write(path, "new")
    assert exc.value.filename == str(path) and exc.value.errno == errno.ENOSPC
    assert path.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


# -- calibration legs that cannot be driven -------------------------------------------

PHYSICAL = ["--set", "profiles.mode=physical", "--set", "arena.size=20",
            "--set", "profiles.calibration.leg_max=9"]


def test_a_first_leg_longer_than_the_arena_allows_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    rc, _, err = run_cli(["validate", TINY, *PHYSICAL, "--set", "profiles.calibration.leg_min=9.2",
                          "--set", "profiles.calibration.leg_max=9.5"],
                         capsys)
    assert_one_line_error(rc, err, "profiles.calibration.leg_min: expected a value <= arena.size / 2 - 1 m")


def test_legs_cornered_by_turn_max_are_one_line_errors(tmp_path: Path,
                                                       capsys: pytest.CaptureFixture[str]) -> None:
    """A turn_max below pi can trap a robot's legs against the edge: mrta validate says so
    and mrta run stops with one line (it raised a RuntimeError traceback)."""
    cornered = [*PHYSICAL, "--set", "profiles.calibration.turn_max=1", "--set",
                "profiles.calibration.legs=40"]
    rc, _, err = run_cli(["validate", TINY, *cornered], capsys)
    assert_one_line_error(rc, err, "profiles.calibration: leg ", "does not fit 1 m inside the arena")
    rc, _, err = run_cli(["run", TINY, *cornered, "--out", str(tmp_path / "o"), "--no-progress"], capsys)
    assert_one_line_error(rc, err, "profiles.calibration: leg ")
    rc, out, err = run_cli(["validate", TINY, *PHYSICAL], capsys)
    assert rc == 0 and "physical profiles" in out, err


def test_an_episode_that_scores_nan_does_not_exit_0(capsys: pytest.CaptureFixture[str],
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """The JSON is printed, then one line, exit 2."""
    import dataclasses

    from mrta import reports

    real = reports.evaluation_run
    monkeypatch.setattr(reports, "evaluation_run",
                        lambda *a, **k: dataclasses.replace(real(*a, **k), score=math.nan))
    rc, out, err = run_cli(["episode", TINY, "--mu", "2", "--poor", "1", "--strategy", "naive"], capsys)
    assert_one_line_error(rc, err, "the episode scored NaN")
    assert math.isnan(json.loads(out)["score"])


def test_a_drift_study_that_scores_nan_does_not_exit_0(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    import dataclasses

    from mrta.experiment import drift

    real = drift.run_episode
    monkeypatch.setattr(drift, "run_episode",
                        lambda *a, **k: dataclasses.replace(real(*a, **k), score=math.nan))
    rc, _, err = run_cli(["drift", TINY, "--set", "team.degradation=[{robot: 0, kind: step, start: 30, to: 3}]",
                          "--set", "experiment.runs=1", "--out", str(tmp_path / "d")], capsys)
    assert_one_line_error(rc, err, "scored NaN", "naive")
    assert (tmp_path / "d" / "drift.json").exists()


# -- implausible profile values -------------------------------------------------------

@pytest.mark.parametrize("profiles, key", [
    ({"ranges": {"wheel_radius": [0.02, 0.04]}}, "profiles.ranges.wheel_radius"),
    ({"robots": [{"robot": 1, "profile": "wheel_radius", "value": 0.014}]}, "profiles.robots[0].value"),
    ({"draw": ["payload"], "ranges": {"wheel_radius": [0.02, 0.04]},
      "robots": [{"robot": 1, "profile": "wheel_radius"}]}, "profiles.ranges.wheel_radius"),
])
def test_a_wheel_a_fraction_of_the_urdfs_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                   profiles: dict, key: str) -> None:
    """A 0.014 m wheel on the 0.05 m diffbot validated (the realistic team had one): the
    chassis rides 4 mm above the floor; a wrong wheel is at least 0.6 of the URDF's."""
    cfg = tmp_path / "c.yaml"
    data = yaml.safe_load(Path(TINY).read_text())
    cfg.write_text(yaml.safe_dump({**data, "profiles": {"mode": "physical", **profiles}}))
    rc, _, err = run_cli(["validate", str(cfg)], capsys)
    assert_one_line_error(rc, err, f"{key}: expected a true wheel radius >= 0.03 m (0.6 x the URDF's 0.05 m")


def test_a_plausible_wheel_and_solved_severities_validate(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    """The default range [0.032, 0.04] m passes, and with profiles.target_ratio the range is
    not used (the solver keeps to the limit itself), so it is not checked."""
    data = yaml.safe_load(Path(TINY).read_text())
    for profiles in ({}, {"ranges": {"wheel_radius": [0.01, 0.04]}, "target_ratio": [1.5, 2.0]}):
        cfg = tmp_path / "c.yaml"
        cfg.write_text(yaml.safe_dump({**data, "profiles": {"mode": "physical", **profiles}}))
        rc, _, err = run_cli(["validate", str(cfg)], capsys)
        assert rc == 0, err
