"""Throughput paths change nothing: the range index gives the bidders of a full scan; the
learning phase builds no team arrays per completion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrta.auction.auctioneer import robots_in_range
from mrta.auction.range_index import RangeIndex
from mrta.config import Config, replace
from mrta.episode import run_episode
from mrta.experiment.protocol import Cell, cell_team
from mrta.motion.kinematic import KinematicBackend
from mrta.rng import generator
from mrta.scenario import make_scenario


def test_moving_robots_same_bidders_as_a_full_scan() -> None:
    rng = np.random.default_rng(3)
    n, speed = 300, 1.5
    p0 = rng.uniform(0, 400, (n, 2))
    heading = rng.uniform(-math.pi, math.pi, n)
    v = speed * rng.uniform(0, 1, (n, 1)) * np.column_stack([np.cos(heading), np.sin(heading)])
    alive = [bool(a) for a in rng.uniform(0, 1, n) > 0.1]
    index = RangeIndex(30.0, speed)
    t = 0.0
    for _ in range(400):
        t += float(rng.uniform(0, 0.5))
        poses = [(float(x), float(y), 0.0) for x, y in p0 + v * t]
        a = int(rng.integers(n))
        got, seen = index.in_range(a, t, alive, poses.__getitem__, poses.copy)
        assert got == robots_in_range(a, poses, alive, 30.0)
        assert all(seen[r] == poses[r] for r in got)
    assert 1 < index.rebuilds < 400  # the tree is reused between rebuilds


@pytest.mark.parametrize("mu", [2.0, 0.4])
def test_episode_with_the_index_equals_the_scan(mu: float) -> None:
    """A team spread wider than the comm range: the index must change nothing (mu 0.4:
    the "poor" robots are the fastest, so the speed bound grows when their legs start)."""
    cfg = replace(Config(), **{"team.n_robots": 40, "arena.size": 150.0, "tasks.per_robot": 6})
    cell = Cell(mu, 10)
    team = cell_team(cfg, cell)
    results = []
    for use_index in (True, False):
        backend = KinematicBackend()
        if not use_index:
            backend.speed_bound = lambda: None  # type: ignore[method-assign]
        scenario = make_scenario(cfg, team, generator(cfg.seed, "range-test"))
        res = run_episode(cfg, scenario, team, "naive", backend)
        results.append((res.assignments, res.score, res.robot_costs))
    assert results[0] == results[1]
    assert len(set(results[0][0].values())) > 10  # many winners: the range mattered


def test_learning_phase_builds_no_team_arrays_per_completion(monkeypatch) -> None:
    """A theta trace hears every learner update, but nobody computes the team's view or
    the team cost per completion for it."""
    from mrta.episode.ledger import Ledger
    from mrta.experiment.protocol import ThetaTrace
    from mrta.learning.bank import LearnerBank

    calls = {"team_view": 0, "total_cost": 0}
    view, cost = LearnerBank.team_view, Ledger.total_cost

    def counted_view(self):  # type: ignore[no-untyped-def]
        calls["team_view"] += 1
        return view(self)

    def counted_cost(self, t):  # type: ignore[no-untyped-def]
        calls["total_cost"] += 1
        return cost(self, t)

    monkeypatch.setattr(LearnerBank, "team_view", counted_view)
    monkeypatch.setattr(Ledger, "total_cost", counted_cost)
    cfg = replace(Config(), **{"tasks.per_robot": 10})
    team = cell_team(cfg, Cell(2.0, 3))
    bank = LearnerBank(cfg.learning, team.n_robots, generator(0, "bank"))
    trace = ThetaTrace(team.n_robots)
    scenario = make_scenario(cfg, team, generator(cfg.seed, "learn-test"))
    res = run_episode(cfg, scenario, team, "policy_learner", KinematicBackend(), bank, [trace])
    assert len(trace.rows) > 30 and res.tasks_completed == 60
    assert calls == {"team_view": 1, "total_cost": 0}  # once, for the final thetas
    last = {r: th for r, _, th in trace.rows}
    assert all(last[r] == bank.team_view()[r] for r in last)  # the trace saw the same thetas


def test_kinematic_speed_bound_is_the_fastest_leg_so_far() -> None:
    from mrta.motion.base import MotionParams, Task, WorldSpec

    b = KinematicBackend()
    table = np.array([[1.0, 1.0], [0.25, 0.5]])
    b.reset(WorldSpec(np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]]), table, 50.0, MotionParams(2.0)))
    assert b.speed_bound() == 0.0  # nobody moves before a leg starts
    b.assign(0, Task(0, 0, 10.0, 0.0, 0.0, 0.0), 0)
    assert b.speed_bound() == 2.0
    b.assign(1, Task(1, 1, 5.0, 9.0, 0.0, 0.0), 0)
    assert b.speed_bound() == 4.0  # robot 1 drives task 1 at 2 / 0.5 m/s


def _episode_parts(n_robots: int = 6) -> tuple[Config, object, object, KinematicBackend]:
    cfg = replace(Config(), **{"team.n_robots": n_robots, "tasks.per_robot": 10})
    team = cell_team(cfg, Cell(2.0, 2))
    scenario = make_scenario(cfg, team, generator(cfg.seed, "gc", 0))
    return cfg, team, scenario, KinematicBackend()


@pytest.mark.parametrize("strategy", ["policy_learner", "naive"])
def test_an_episode_leaves_no_reference_cycles(strategy: str) -> None:
    """The engine pauses the cyclic collector during an episode: that is only free if an
    episode leaves nothing for it (reference counting frees every object)."""
    import gc

    from mrta.learning.bank import LearnerBank

    cfg, team, scenario, backend = _episode_parts()
    bank = (LearnerBank(cfg.learning, 6, generator(cfg.seed, "gc", "learner"))
            if strategy == "policy_learner" else None)
    gc.collect()
    gc.disable()
    try:
        run_episode(cfg, scenario, team, strategy, backend, bank)  # type: ignore[arg-type]
        assert gc.collect() == 0
    finally:
        gc.enable()


def test_the_cyclic_collector_is_paused_in_an_episode_and_restored_after() -> None:
    import gc

    from mrta.observers import EpisodeObserver

    seen: list[bool] = []

    class Probe(EpisodeObserver):
        def on_announce(self, time: float, task: object) -> None:
            seen.append(gc.isenabled())
            if len(seen) == 3 and fail:
                raise RuntimeError("observer failed")

    cfg, team, scenario, backend = _episode_parts()
    assert gc.isenabled()
    fail = False
    run_episode(cfg, scenario, team, "naive", backend, None, [Probe()])  # type: ignore[arg-type]
    assert seen and not any(seen) and gc.isenabled()
    fail, seen[:] = True, []
    with pytest.raises(RuntimeError):
        run_episode(cfg, scenario, team, "naive", backend, None, [Probe()])  # type: ignore[arg-type]
    assert gc.isenabled()  # restored after an exception too
    gc.disable()
    try:
        run_episode(cfg, scenario, team, "naive", backend)  # type: ignore[arg-type]
        assert not gc.isenabled()  # a caller's disabled collector stays disabled
    finally:
        gc.enable()
