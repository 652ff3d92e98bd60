"""Episode engine: score accounting, learning phase, determinism of whole experiments."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrta.config import Config, replace
from mrta.episode import run_episode
from mrta.experiment.protocol import Cell, cell_team, cells, learning_phase
from mrta.experiment.runner import run_experiment
from mrta.motion.base import Task
from mrta.motion.kinematic import KinematicBackend
from mrta.scenario import Scenario, Team


def _scenario(poses, tasks, factors) -> Scenario:
    return Scenario(np.array(poses, dtype=float), tuple(tasks), np.array(factors, dtype=float))


def _cfg(**kw) -> Config:
    base = {"robot.count_rotation": False, "tasks.dwell": 0.0, "auction.comm_range": None}
    base.update(kw)
    return replace(Config(), **base)


def test_cost_counts_only_busy_time_and_score_is_reward_over_cost() -> None:
    cfg = _cfg(**{"team.n_robots": 1})
    team = Team(np.array([1.0]), ())
    # 10 m away at t=1 -> done at 11; idle until t=20; 5 m -> done at 25
    tasks = [Task(0, 0, 10.0, 0.0, 0.0, 1.0), Task(1, 0, 10.0, 5.0, 0.0, 20.0)]
    sc = _scenario([[0.0, 0.0, 0.0]], tasks, [[1.0, 1.0]])
    res = run_episode(cfg, sc, team, "naive", KinematicBackend())
    assert res.total_cost == pytest.approx(10.0 + 5.0)
    assert res.score == pytest.approx(2.0 / 15.0)
    assert res.tasks_completed == 2 and res.tasks_failed == 0
    assert [c.actual for c in res.completions] == pytest.approx([10.0, 5.0])


def test_poor_performer_takes_factor_times_its_bid() -> None:
    cfg = _cfg(**{"team.n_robots": 1, "tasks.dwell": 2.0, "robot.count_rotation": True})
    team = Team(np.array([2.5]), (0,))
    tasks = [Task(0, 0, 0.0, 10.0, 2.0, 1.0), Task(1, 0, 10.0, 10.0, 2.0, 2.0)]
    sc = _scenario([[0.0, 0.0, 0.0]], tasks, [[2.5, 2.5]])
    res = run_episode(cfg, sc, team, "naive", KinematicBackend())
    for rec in res.completions:
        assert rec.ratio == pytest.approx(2.5)


def test_busy_robot_cost_runs_continuously_through_its_list() -> None:
    cfg = _cfg(**{"team.n_robots": 1})
    team = Team(np.array([1.0]), ())
    tasks = [Task(0, 0, 10.0, 0.0, 0.0, 1.0), Task(1, 0, 20.0, 0.0, 0.0, 2.0)]
    sc = _scenario([[0.0, 0.0, 0.0]], tasks, [[1.0, 1.0]])
    res = run_episode(cfg, sc, team, "naive", KinematicBackend())
    assert res.total_cost == pytest.approx(20.0)  # busy from t=1 to t=21
    # second bid: 9 s left on the first task + 10 s leg
    assert res.completions[1].raw_bid == pytest.approx(19.0)


def test_auction_goes_to_cheaper_robot_and_oracle_avoids_poor_one() -> None:
    cfg = _cfg(**{"team.n_robots": 2})
    team = Team(np.array([3.0, 1.0]), (0,))
    # robot 0 is 4 m from the target, robot 1 is 8 m away: naive picks 0, oracle picks 1
    tasks = [Task(0, 0, 4.0, 0.0, 0.0, 1.0)]
    sc = _scenario([[0.0, 0.0, 0.0], [12.0, 0.0, math.pi]], tasks, [[3.0], [1.0]])
    assert run_episode(cfg, sc, team, "naive", KinematicBackend()).assignments == {0: 0}
    assert run_episode(cfg, sc, team, "known_state", KinematicBackend()).assignments == {0: 1}
    nc = run_episode(cfg, sc, team, "no_cooperation", KinematicBackend())
    assert nc.assignments == {0: 0} and nc.auctions == 0


def test_no_cooperation_keeps_every_task_with_its_originator(cfg: Config) -> None:
    from mrta.experiment.protocol import evaluation_run

    cell = Cell(2.0, 3)
    team = cell_team(cfg, cell)
    lf = learning_phase(replace(cfg, **{"learning.learning_auctions": 0}), cell)
    res = evaluation_run(cfg, cell, team, lf, "no_cooperation", 0, KinematicBackend())
    from mrta.experiment.protocol import make_scenario
    from mrta.rng import generator

    sc = make_scenario(cfg, team, generator(cfg.seed, "run", 2.0, 3, 0))
    assert all(res.assignments[t.task_id] == t.origin for t in sc.tasks)
    assert res.tasks_completed == cfg.team.n_robots * cfg.tasks.per_robot


def test_learning_phase_recovers_factors_in_every_cell(cfg: Config) -> None:
    """After 1000 auctions: poor performers within 10% of f_i, good robots within 0.1."""
    for cell in cells(cfg):
        lf = learning_phase(cfg, cell)
        assert lf.auctions == cfg.learning.learning_auctions
        for f, th in zip(lf.true_factors, lf.team_view):
            if f == 1.0:
                assert abs(th - 1.0) <= 0.1, (cell, f, th)
            else:
                assert abs(th - f) <= 0.1 * f, (cell, f, th)


def test_per_auctioneer_scope_learns_too(cfg: Config) -> None:
    c = replace(cfg, **{"learning.scope": "per_auctioneer", "learning.learning_auctions": 3000})
    lf = learning_phase(c, Cell(2.0, 2))
    assert np.asarray(lf.policy).shape == (6, 6)
    for f, th in zip(lf.true_factors, lf.team_view):
        assert abs(th - f) <= 0.2 * f


def test_same_seed_gives_byte_identical_outputs(tmp_path, small_cfg: Config) -> None:
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    run_experiment(small_cfg, a, workers=1, progress=False)
    run_experiment(small_cfg, b, workers=2, progress=False)
    for name in ("runs.csv", "summary.json", "learned_factors.json"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    run_experiment(replace(small_cfg, seed=1), c, workers=1, progress=False)
    assert (a / "runs.csv").read_bytes() != (c / "runs.csv").read_bytes()


class _WorldSpy(KinematicBackend):
    """Keeps every world it is reset to (initial poses, per-task factor table)."""

    def __init__(self) -> None:
        super().__init__()
        self.worlds: list = []

    def reset(self, world) -> None:  # type: ignore[no-untyped-def]
        self.worlds.append(world)
        super().reset(world)


def test_common_random_numbers_across_strategies(small_cfg: Config) -> None:
    """Run k of every strategy sees the same world: initial poses, task targets and
    announcement times, per-task factors; a different run sees another world."""
    from mrta.experiment.protocol import evaluation_run
    from mrta.observers import EpisodeObserver

    class Starts(EpisodeObserver):
        def __init__(self) -> None:
            self.starts: list = []

        def on_start(self, start) -> None:  # type: ignore[no-untyped-def]
            self.starts.append(start)

    cell = Cell(2.0, 2)
    team = cell_team(small_cfg, cell)
    lf = learning_phase(small_cfg, cell)
    seen = {}
    for strategy in small_cfg.experiment.strategies:
        for run in (0, 1):
            spy, starts = _WorldSpy(), Starts()
            evaluation_run(small_cfg, cell, team, lf, strategy, run, spy, [starts])
            (world,), (start,) = spy.worlds, starts.starts
            seen[strategy, run] = (world.initial_poses, world.factor_table,
                                   [(t.task_id, t.origin, t.x, t.y, t.announce_time)
                                    for t in start.tasks])
    assert len(small_cfg.experiment.strategies) == 4
    for run in (0, 1):
        ref_poses, ref_table, ref_tasks = seen["naive", run]
        assert np.any(np.asarray(ref_table) != 1.0)  # the poor robots' per-task factors are drawn
        for strategy in small_cfg.experiment.strategies:
            poses, table, tasks = seen[strategy, run]
            assert np.array_equal(poses, ref_poses), strategy
            assert np.array_equal(table, ref_table), strategy
            assert tasks == ref_tasks, strategy
    assert not np.array_equal(seen["naive", 0][0], seen["naive", 1][0])
    assert not np.array_equal(seen["naive", 0][1], seen["naive", 1][1])
