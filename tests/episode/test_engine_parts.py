"""The engine's parts on their own: ledger accounting, the allocation step, the composite
observer (each without running an episode)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrta.auction.strategies import make_strategy
from mrta.episode.allocation import Allocation
from mrta.episode.dispatch import CompositeObserver
from mrta.episode.ledger import Ledger
from mrta.motion.base import MotionParams, Task, WorldSpec
from mrta.motion.kinematic import KinematicBackend
from mrta.observers import EpisodeObserver
from mrta.records import CompletionRecord


def test_ledger_charges_busy_time_only_and_scores_reward_over_cost() -> None:
    led = Ledger(2, reward=3.0)
    led.award(0, 0, (1.0, 4.0, 4.0, 1), was_idle=True)
    led.award(1, 0, (2.0, 6.0, 6.0, 1), was_idle=False)  # already busy: clock keeps running
    assert led.total_cost(3.0) == pytest.approx(2.0)
    rec, award = led.complete(5.0, 0, 0, origin=1, list_empty=False)
    assert (rec.actual, rec.raw_bid, award[3]) == (4.0, 4.0, 1)
    led.complete(9.0, 0, 1, origin=1, list_empty=True)  # clock stops at 9
    led.close_all(20.0)  # idle robots add nothing
    assert led.robot_costs == [8.0, 0.0]
    assert led.robot_tasks == [2, 0]
    assert led.score() == pytest.approx(6.0 / 8.0)
    with pytest.raises(RuntimeError, match="completed twice"):
        led.complete(10.0, 0, 1, origin=1, list_empty=True)


def test_ledger_score_is_nan_when_nobody_worked() -> None:
    assert math.isnan(Ledger(3, reward=1.0).score())


def _allocation(strategy: str, factors: list[float], comm_range: float | None = None):
    motion = MotionParams(speed=1.0, turn_rate=1.0, count_rotation=False)
    poses = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [20.0, 0.0, 0.0]])
    backend = KinematicBackend()
    backend.reset(WorldSpec(poses, np.ones((3, 4)), 30.0, motion))
    strat = make_strategy(strategy, np.array(factors))
    return Allocation(3, motion, strat, backend, comm_range, "append"), backend


def test_allocation_nearest_wins_naive_but_known_state_avoids_the_poor_robot() -> None:
    task = Task(0, 0, 9.0, 0.0, 0.0, 0.0)  # 1 m from robot 1, 9 m from 0, 11 m from 2
    alloc, _ = _allocation("naive", [1.0, 5.0, 1.0])
    auctioneer, bidders, _, raw, adjusted, winner, _ = alloc.offer(task)
    assert auctioneer == 0
    assert bidders == [0, 1, 2] and winner == 1
    assert raw == pytest.approx({0: 9.0, 1: 1.0, 2: 11.0}) and adjusted == raw
    alloc, _ = _allocation("known_state", [1.0, 20.0, 1.0])
    _, _, _, raw, adjusted, winner, _ = alloc.offer(task)
    assert winner == 0 and adjusted[1] == pytest.approx(20.0 * raw[1])
    assert alloc.auctions == 1 and not alloc.plans[0].tasks  # offer changes no list


def test_allocation_comm_range_dead_robots_and_failures() -> None:
    task = Task(0, 0, 9.0, 0.0, 0.0, 0.0)
    alloc, backend = _allocation("naive", [1.0, 1.0, 1.0], comm_range=15.0)
    assert alloc.offer(task)[1] == [0, 1]  # robot 2 is 20 m away
    _, _, bids, _, _, winner, poses = alloc.offer(task)
    assert winner == 1
    assert alloc.assign(task, 1, bids[1], poses[1]) is True
    assert [t.task_id for t in alloc.plans[1].tasks] == [0]
    with pytest.raises(RuntimeError, match="plan had"):
        alloc.fail(1, (7,))
    alloc, _ = _allocation("naive", [1.0, 1.0, 1.0])
    alloc.assign(task, 1, alloc.offer(task)[2][1], backend.pose_list()[1])
    assert [t.task_id for t in alloc.fail(1, (0,))] == [0]
    assert alloc.offer(task)[1] == [0, 2] and alloc.offer(task)[5] == 0


class _Log(EpisodeObserver):
    def __init__(self, name: str, log: list, dt: float | None = None) -> None:
        self.name, self.log, self.pose_sample_dt = name, log, dt

    def on_queue(self, time: float, robot: int, length: int) -> None:
        self.log.append((self.name, "queue", robot, length))

    def on_completion(self, record: CompletionRecord) -> None:
        self.log.append((self.name, "completion", record.task_id))

    def on_score(self, time: float, total_cost: float, total_reward: float) -> None:
        self.log.append((self.name, "score", total_cost, total_reward))


def test_composite_fans_out_in_order_and_takes_the_finest_pose_grid() -> None:
    log: list = []
    comp = CompositeObserver([_Log("a", log, 0.5), _Log("b", log), _Log("c", log, 0.2)])
    assert comp.pose_sample_dt == 0.2
    led = Ledger(1, reward=2.0)
    led.award(4, 0, (0.0, 1.0, 1.0, 0), was_idle=True)
    rec, _ = led.complete(3.0, 0, 4, origin=0, list_empty=True)
    comp.completed(rec, led, 0, None)
    assert log == [(n, ev, *rest) for ev, *rest in
                   [("completion", 4), ("score", 3.0, 2.0), ("queue", 0, 0)]
                   for n in "abc"]
    assert CompositeObserver([]).pose_sample_dt is None
