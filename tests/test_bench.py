"""mrta bench's episode timing (a fake clock: no timed asserts) and its flags."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

import mrta.bench as bench
from mrta.config import Config, replace


def test_time_episodes_reports_median_quartiles_and_real_time_factor(monkeypatch) -> None:
    walls = iter([0.004, 0.008, 0.006, 0.012, 0.002])  # s per episode, in run order
    now = [0.0]
    runs: list[int] = []

    def fake_run(cfg, cell, team, learned, strategy, k, backend, observers=()):
        runs.append(k)
        now[0] += next(walls)
        return SimpleNamespace(sim_time=100.0 * (k + 1))

    monkeypatch.setattr(bench, "evaluation_run", fake_run)
    monkeypatch.setattr(bench, "time", SimpleNamespace(perf_counter=lambda: now[0],
                                                       process_time=lambda: now[0],
                                                       thread_time=lambda: now[0]))
    cfg = replace(Config(), **{"team.n_robots": 3, "tasks.per_robot": 4,
                               "learning.learning_auctions": 20})
    d = bench.time_episodes(cfg, 5)
    assert runs == [0, 1, 2, 3, 4]
    assert d["ms_per_episode"] == pytest.approx(6.0)
    assert (d["ms_per_episode_q1"], d["ms_per_episode_q3"]) == (pytest.approx(3.0),
                                                              pytest.approx(10.0))
    assert d["episodes"] == 5 and d["sim_s_per_episode"] == 300.0
    # sim / wall per episode: 25000, 25000, 50000, 33333, 250000 -> median 33333
    assert d["real_time_factor"] == pytest.approx(100_000.0 / 3)
    assert d["real_time_factor_cpu"] == pytest.approx(100_000.0 / 3)  # same fake clock
    assert "episode_physics_share" not in d  # kinematic: no stepping to time


def test_physics_episodes_report_the_share_of_time_inside_stepping() -> None:
    """The episode-level share is measured on the episodes themselves (the realistic
    world's own stepping, planner, ORCA, auctions), not on the stepping loop."""
    cfg = replace(Config(), **{"team.n_robots": 3, "tasks.per_robot": 2,
                               "learning.learning_auctions": 6, "backend": "physics"})
    d = bench.time_episodes(cfg, 1)
    # a tiny episode (3 robots, 6 tasks) spends only ~0.2-0.4 of its time stepping; the
    # bounds check that the timer ran, not a speed (0 when it is not entered)
    assert 0.02 < d["episode_physics_share"] < 1.0
    assert 0.02 < d["episode_physics_share_cpu"] <= 1.0
    assert (d["episode_dt"], d["episode_solver_iterations"]) == (
        cfg.physics.dt, cfg.physics.solver_iterations)


def test_physics_episodes_of_profiled_teams_report_the_profile_step() -> None:
    from mrta.config import config_from_dict
    from mrta.experiment.protocol import Cell

    cfg = config_from_dict({
        "backend": "physics", "arena": {"size": 20.0}, "team": {"n_robots": 3},
        "tasks": {"per_robot": 2}, "learning": {"learning_auctions": 6},
        "experiment": {"mus": [1.0], "n_poor": [1], "runs": 1},
        "profiles": {"mode": "physical", "draw": ["wheel_radius"],
                     "calibration": {"legs": 2, "leg_min": 1.0, "leg_max": 5.0, "bins": 1}}})
    d = bench.time_episodes(cfg, 1, cell=Cell(1.0, 1))
    assert (d["episode_dt"], d["episode_solver_iterations"]) == (
        cfg.physics.profile_dt, cfg.physics.profile_solver_iterations)
