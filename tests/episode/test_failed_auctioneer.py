"""auction.failed_auctioneer: who auctions the tasks of a failed robot's stream."""

from __future__ import annotations

import numpy as np
import pytest

from mrta.config import Config, ConfigError, config_from_dict, replace
from mrta.episode import run_episode
from mrta.motion.base import Fault, Task
from mrta.motion.kinematic import KinematicBackend
from mrta.observers import AuctionRecord, EpisodeObserver
from mrta.scenario import Scenario, Team


class _Auctions(EpisodeObserver):
    def __init__(self) -> None:
        self.records: list[AuctionRecord] = []

    def on_auction(self, record: AuctionRecord) -> None:
        self.records.append(record)


def _play(rule: str):  # type: ignore[no-untyped-def]
    """Robots at x = 0, 10, 22 m (range 15 m); robot 0 fails at t = 1 s; at t = 2 s its
    stream announces a task at (5, 0). From robot 0's spot only robot 1 is in range; from
    robot 1's, robots 1 and 2 are."""
    cfg = replace(Config(), **{"team.n_robots": 3, "auction.comm_range": 15.0,
                               "auction.failed_auctioneer": rule, "tasks.dwell": 0.0,
                               "robot.count_rotation": False})
    poses = np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0], [22.0, 0.0, 0.0]])
    tasks = (Task(0, 0, 5.0, 0.0, 0.0, 2.0),)
    sc = Scenario(poses, tasks, np.ones((3, 1)), (Fault(0, 1.0),))
    auctions = _Auctions()
    res = run_episode(cfg, sc, Team(np.ones(3), ()), "naive", KinematicBackend(), None, [auctions])
    return res, auctions.records


def test_last_position_default_auctions_from_where_the_robot_stopped() -> None:
    assert Config().auction.failed_auctioneer == "last_position"
    res, (rec,) = _play("last_position")
    assert (rec.auctioneer, rec.bidders, rec.winner) == (0, (1,), 1)
    assert res.tasks_completed == 1 and res.auctions == 1


def test_handover_the_nearest_live_teammate_auctions() -> None:
    res, (rec,) = _play("handover")
    assert (rec.auctioneer, rec.bidders, rec.winner) == (1, (1, 2), 1)
    assert res.tasks_completed == 1 and res.auctions == 1


def test_hold_nobody_auctions_and_the_task_counts_failed() -> None:
    res, records = _play("hold")
    assert records == [] and res.auctions == 0
    assert (res.tasks_completed, res.tasks_failed) == (0, 1)


def test_unknown_rule_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="auction.failed_auctioneer"):
        config_from_dict({"auction": {"failed_auctioneer": "vote"}}, "x.yaml")
