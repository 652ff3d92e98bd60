"""The engine's outside decisions (Engine.decisions, what mrta.env drives): a decider that
applies a strategy's rule plays exactly the strategy's episode, failures and re-auctions
included."""

from __future__ import annotations

import numpy as np
import pytest

from mrta.auction.auctioneer import choose_winner
from mrta.auction.strategies import make_strategy
from mrta.config import Config, replace
from mrta.episode import run_episode
from mrta.episode.engine import Auction, start_episode
from mrta.experiment.cells import Cell
from mrta.experiment.protocol import cell_team
from mrta.motion.base import Event, Failure, Fault
from mrta.motion.kinematic import KinematicBackend
from mrta.observers import AuctionRecord, EpisodeObserver
from mrta.records import EpisodeResult
from mrta.rng import generator
from mrta.scenario import Scenario, Team, make_scenario


class _Log(EpisodeObserver):
    """Every auction and pose sample, in the order the engine emits them."""

    pose_sample_dt = 7.0

    def __init__(self) -> None:
        self.rows: list[tuple[object, ...]] = []

    def on_auction(self, record: AuctionRecord) -> None:
        self.rows.append(("auction", record.time, record.task.task_id, record.auctioneer,
                          record.bidders, record.winner, record.reauction))

    def on_poses(self, time: float, poses: np.ndarray) -> None:
        self.rows.append(("poses", time, poses.round(9).tolist()))


class _TogetherFailing(KinematicBackend):
    """Kinematic motion whose robots failing at one instant come in one batch of events
    (as two failures of one physics control step do): the engine must pause after the
    first and book the second after the re-auctions. ``merged``: batches so built."""

    merged = 0

    def advance_to(self, t: float) -> list[Event]:
        events = super().advance_to(t)
        while (events and isinstance(events[-1], Failure) and self._faults
               and self._faults[0].time == events[-1].time):
            events += super().advance_to(t)
            type(self).merged += 1
        return events


def _decided_outside(cfg: Config, scenario: Scenario, team: Team, strategy: str,
                     observers: list[EpisodeObserver],
                     backend: type[KinematicBackend] = KinematicBackend,
                     ) -> tuple[EpisodeResult, list[Auction]]:
    """The episode with ``strategy``'s rule applied by an outside decider."""
    strat = make_strategy(strategy, team.true_factors)
    engine, tasks, cap = start_episode(cfg, scenario, team, strat, backend(), None, observers)
    seen: list[Auction] = []
    decisions = engine.decisions(tasks, cap)
    try:
        auction = next(decisions)
        while True:
            seen.append(auction)
            winner, adjusted = choose_winner(auction.auctioneer, auction.raw, strat.adjust)
            assert winner is not None
            auction = decisions.send((winner, adjusted))
    except StopIteration:
        pass
    return engine.finish(tasks, [1.0] * team.n_robots), seen


def _same(a: EpisodeResult, b: EpisodeResult) -> None:
    assert (a.score, a.total_cost, a.reauctions, a.robot_failures, a.tasks_failed) == \
           (b.score, b.total_cost, b.reauctions, b.robot_failures, b.tasks_failed)
    assert a.completions == b.completions and a.assignments == b.assignments


@pytest.mark.parametrize("rule", ["last_position", "handover", "hold"])
def test_outside_decisions_replay_the_strategy_through_failures(rule: str) -> None:
    cfg = replace(Config(), **{"auction.failed_auctioneer": rule, "tasks.per_robot": 20})
    cell = Cell(2.0, 2)
    team = cell_team(cfg, cell)
    # two robots fail at the same instant, one when a pose sample (every 7 s) and an
    # announcement (every 5 s) fall due (210 s), one later
    faults = (Fault(1, 200.0), Fault(3, 200.0), Fault(5, 210.0), Fault(2, 401.0))
    scenario = make_scenario(cfg, team, generator(cfg.seed, "run", cell.mu, cell.n_poor, 1),
                             faults=faults)
    for strategy in ("naive", "known_state"):
        plain_log, env_log = _Log(), _Log()
        plain = run_episode(cfg, scenario, team, strategy, KinematicBackend(), None, [plain_log])
        outside, auctions = _decided_outside(cfg, scenario, team, strategy, [env_log])
        _same(plain, outside)
        assert plain.reauctions > 0  # the pause at a failure was exercised
        assert any(a.reauction for a in auctions)
        assert env_log.rows == plain_log.rows  # same auctions and pose samples, same order


def test_a_winner_that_did_not_bid_is_refused() -> None:
    cfg = replace(Config(), **{"tasks.per_robot": 2, "auction.comm_range": 1.0})
    cell = Cell(2.0, 2)
    team = cell_team(cfg, cell)
    scenario = make_scenario(cfg, team, generator(cfg.seed, "run", cell.mu, cell.n_poor, 0))
    engine, tasks, cap = start_episode(cfg, scenario, team, make_strategy("naive", team.true_factors),
                                       KinematicBackend())
    decisions = engine.decisions(tasks, cap)
    auction = next(decisions)
    outsider = next(r for r in range(team.n_robots) if r not in auction.bidders)
    with pytest.raises(ValueError, match=f"winner {outsider} is not a bidder"):
        decisions.send((outsider, {}))


def test_a_strategy_without_auctions_has_nothing_to_decide() -> None:
    cfg = replace(Config(), **{"tasks.per_robot": 2})
    team = cell_team(cfg, Cell(2.0, 2))
    scenario = make_scenario(cfg, team, generator(cfg.seed, "run", 2.0, 2, 0))
    engine, tasks, cap = start_episode(cfg, scenario, team,
                                       make_strategy("no_cooperation", team.true_factors),
                                       KinematicBackend())
    with pytest.raises(ValueError, match="does not auction"):
        next(engine.decisions(tasks, cap))


def test_outside_decisions_book_the_rest_of_a_batch_after_a_failure() -> None:
    cfg = replace(Config(), **{"tasks.per_robot": 20})
    cell = Cell(2.0, 2)
    team = cell_team(cfg, cell)
    scenario = make_scenario(cfg, team, generator(cfg.seed, "run", cell.mu, cell.n_poor, 1),
                             faults=(Fault(1, 200.0), Fault(4, 200.0)))
    plain_log, env_log = _Log(), _Log()
    _TogetherFailing.merged = 0
    plain = run_episode(cfg, scenario, team, "naive", _TogetherFailing(), None, [plain_log])
    outside, _ = _decided_outside(cfg, scenario, team, "naive", [env_log], _TogetherFailing)
    assert _TogetherFailing.merged == 2  # one batch with two failures in each episode
    _same(plain, outside)
    assert plain.reauctions > 0 and plain.robot_failures == 2
    assert env_log.rows == plain_log.rows


def test_robots_failing_in_one_batch_take_none_of_each_others_tasks() -> None:
    """Two robots failing in one batch of events (one physics control step): the first
    one's tasks are re-auctioned while the second has not been booked yet; it must not win
    them (it could not take them: the episode used to stop with an error)."""
    cfg = replace(Config(), **{"tasks.per_robot": 20})
    cell = Cell(2.0, 2)
    team = cell_team(cfg, cell)
    merged = _TogetherFailing.merged
    for run, (a, b) in enumerate(((1, 3), (0, 2), (4, 5), (3, 1))):
        faults = (Fault(a, 200.0), Fault(b, 200.0))
        scenario = make_scenario(cfg, team, generator(cfg.seed, "run", cell.mu, cell.n_poor, run),
                                 faults=faults)
        res = run_episode(cfg, scenario, team, "naive", _TogetherFailing(), None)
        assert res.robot_failures == 2 and res.reauctions > 0
        assert res.tasks_completed + res.tasks_failed == res.tasks_total
        assert not [c for c in res.completions if c.robot in (a, b) and c.time > 200.0]
    assert _TogetherFailing.merged > merged  # the failures did come in one batch
