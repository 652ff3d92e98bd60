"""The episode engine: task arrivals -> auctions -> awards -> motion -> completions -> learning.

One :func:`run_episode` call plays one scenario with one strategy on one motion backend.
It knows nothing of Rerun or matplotlib: observers (:mod:`mrta.observers`) are handed in.

Accounting (paper Sec. IV-A): a robot accumulates cost (s) only while its task list is not
empty; each completed task pays its originator ``tasks.reward``; the score is total
reward / total team cost.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from mrta.auction.auctioneer import choose_winner, robots_in_range
from mrta.auction.plan import Bid, RobotPlan
from mrta.auction.strategies import Strategy, make_strategy
from mrta.config import Config
from mrta.learning.bank import LearnerBank
from mrta.motion.base import Completion, Event, Failure, MotionBackend, Task
from mrta.observers import AuctionRecord, CompletionRecord, EpisodeObserver, EpisodeStart
from mrta.scenario import Scenario, Team


@dataclass
class EpisodeResult:
    """Outcome of one episode. Costs and times in s; per-robot lists have n_robots entries."""

    strategy: str
    backend: str
    score: float
    total_cost: float
    total_reward: float
    tasks_total: int
    tasks_completed: int
    tasks_failed: int
    auctions: int
    reauctions: int
    robot_failures: int
    sim_time: float
    robot_costs: list[float]
    robot_tasks: list[int]
    thetas: list[float]
    assignments: dict[int, int] = field(default_factory=dict)
    completions: list[CompletionRecord] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """JSON-ready dict without the per-task records."""
        d = asdict(self)
        d.pop("completions")
        d["assignments"] = {str(k): v for k, v in sorted(self.assignments.items())}
        return d


def episode_time_cap(cfg: Config, scenario: Scenario) -> float:
    """Simulation-time cap (s): ``physics.time_cap_factor`` x the last announcement time."""
    last = max((t.announce_time for t in scenario.tasks), default=0.0)
    return cfg.physics.time_cap_factor * max(last, cfg.tasks.interval)


class _Engine:
    def __init__(self, cfg: Config, scenario: Scenario, team: Team, strategy: Strategy,
                 backend: MotionBackend, bank: LearnerBank | None,
                 observers: Sequence[EpisodeObserver]) -> None:
        self.cfg, self.scenario, self.strategy, self.backend = cfg, scenario, strategy, backend
        self.bank, self.observers = bank, list(observers)
        self.n = team.n_robots
        motion = scenario.world(cfg).motion
        self.plans = [RobotPlan(motion) for _ in range(self.n)]
        self.alive = [True] * self.n
        self.busy_since: list[float | None] = [None] * self.n
        self.robot_costs = [0.0] * self.n
        self.robot_tasks = [0] * self.n
        self.awards: dict[int, tuple[float, float, float, int]] = {}  # task -> (t, raw, adj, auctioneer)
        # the head task's leg of each robot: (start time s, nominal leg time s) -> learning signal
        self.leg_start: list[tuple[float, float] | None] = [None] * self.n
        self.assignments: dict[int, int] = {}
        self.completions: list[CompletionRecord] = []
        self.done: set[int] = set()
        self.total_reward = 0.0
        self.auctions = 0
        self.reauctions = 0
        self.robot_failures = 0
        dts = [o.pose_sample_dt for o in self.observers if o.pose_sample_dt]
        self.sample_dt = min(dts) if dts else None
        self.next_sample = 0.0
        self.insertion = cfg.auction.insertion
        self.t_last = 0.0  # time of the latest announcement or event, s

    # -- time ---------------------------------------------------------------------------
    def _emit_poses(self) -> None:
        poses = self.backend.poses()
        for o in self.observers:
            o.on_poses(self.backend.time, poses)

    def advance(self, t: float) -> None:
        """Advance the backend to ``t`` s, handling events (and sampling poses)."""
        while self.backend.time < t:
            stop = t
            if self.sample_dt is not None:
                stop = min(t, self.next_sample)
            for ev in self.backend.advance_to(stop):
                self.handle(ev)
            if self.sample_dt is not None and self.backend.time >= self.next_sample:
                self._emit_poses()
                self.next_sample += self.sample_dt

    def drain(self, cap: float) -> None:
        """Run until every list is empty or the cap (s) is reached."""
        if self.sample_dt is None:
            while not self.backend.is_idle() and self.backend.time < cap:
                for ev in self.backend.run_until_idle(cap):
                    self.handle(ev)
            return
        while not self.backend.is_idle() and self.backend.time < cap:
            self.advance(min(cap, self.next_sample))

    # -- events -------------------------------------------------------------------------
    def handle(self, ev: Event) -> None:
        if ev.time > self.t_last:
            self.t_last = ev.time
        if isinstance(ev, Completion):
            self._complete(ev)
        elif isinstance(ev, Failure):
            self._fail(ev)

    def _queue_changed(self, t: float, robot: int) -> None:
        for o in self.observers:
            o.on_queue(t, robot, len(self.plans[robot]))

    def _complete(self, ev: Completion) -> None:
        plan = self.plans[ev.robot]
        task = plan.pop_head(ev.task_id)
        if ev.task_id in self.done:
            raise RuntimeError(f"task {ev.task_id} completed twice")
        self.done.add(ev.task_id)
        t_award, raw, adj, auctioneer = self.awards[ev.task_id]
        actual = ev.time - t_award
        leg = self.leg_start[ev.robot]
        observed = (ev.time - leg[0]) / leg[1] if leg is not None and leg[1] > 0 else float("nan")
        self.leg_start[ev.robot] = (ev.time, plan.legs[0]) if plan.tasks else None
        reward = self.cfg.tasks.reward
        self.total_reward += reward
        self.robot_tasks[ev.robot] += 1
        if not self.plans[ev.robot].tasks:
            self._close_busy(ev.robot, ev.time)
        rec = CompletionRecord(ev.time, ev.robot, ev.task_id, task.origin, actual, raw, adj, reward)
        self.completions.append(rec)
        if self.strategy.learns and self.bank is not None:
            # observed cost factor (paper Fig. 3): the robot's own execution of this task,
            # from the start of its leg to completion, over the nominal estimate of that leg
            near: Sequence[int] = ()
            if self.bank.shares:
                near = robots_in_range(auctioneer, self.backend.pose_list(), self.alive,
                                       self.cfg.auction.comm_range)
            self.bank.observe(auctioneer, ev.robot, observed, near)
            theta = self.bank.team_view()[ev.robot] if self.observers else 0.0
            for o in self.observers:
                o.on_theta(ev.time, ev.robot, float(theta))
        for o in self.observers:
            o.on_completion(rec)
            o.on_score(ev.time, self.total_cost(ev.time), self.total_reward)
        if self.observers:
            self._queue_changed(ev.time, ev.robot)

    def _close_busy(self, robot: int, t: float) -> None:
        since = self.busy_since[robot]
        if since is not None:
            self.robot_costs[robot] += t - since
            self.busy_since[robot] = None

    def total_cost(self, t: float) -> float:
        """Team cost (s) accumulated up to time t."""
        open_ = sum(t - s for s in self.busy_since if s is not None)
        return sum(self.robot_costs) + open_

    def _fail(self, ev: Failure) -> None:
        self.alive[ev.robot] = False
        self.robot_failures += 1
        self.leg_start[ev.robot] = None
        lost = self.plans[ev.robot].clear()
        if [t.task_id for t in lost] != list(ev.task_ids):
            raise RuntimeError(f"robot {ev.robot} failed with {ev.task_ids}, plan had "
                               f"{[t.task_id for t in lost]}")
        self._close_busy(ev.robot, ev.time)
        for o in self.observers:
            o.on_failure(ev.time, ev.robot, ev.reason, ev.task_ids)
        self._queue_changed(ev.time, ev.robot)
        for task in lost:
            self.assignments.pop(task.task_id, None)
            self.reauctions += 1
            self.offer(task, reauction=True)

    # -- allocation ---------------------------------------------------------------------
    def _award(self, task: Task, robot: int, bid: Bid, adj: float, auctioneer: int,
               pose: tuple[float, float, float]) -> None:
        t = self.backend.time
        plan = self.plans[robot]
        if not plan.tasks:
            self.busy_since[robot] = t
        plan.insert(task, bid.position, pose, bid)
        if len(plan.tasks) == 1:
            self.leg_start[robot] = (t, plan.legs[0])
        self.backend.assign(robot, task, bid.position)
        self.awards[task.task_id] = (t, bid.seconds, adj, auctioneer)
        self.assignments[task.task_id] = robot
        if self.observers:
            self._queue_changed(t, robot)

    def offer(self, task: Task, reauction: bool = False) -> None:
        """Auction ``task`` (or hand it to its originator under no_cooperation): every
        robot in range bids with its own nominal model (:meth:`RobotPlan.bid`), the
        strategy adjusts, the minimum adjusted bid wins (:func:`choose_winner`)."""
        origin = task.origin
        poses = self.backend.pose_list()
        cooperative = self.strategy.cooperative
        if cooperative:
            bidders = robots_in_range(origin, poses, self.alive, self.cfg.auction.comm_range)
            self.auctions += 1
        else:
            bidders = [origin] if self.alive[origin] else []
        plans, backend, insertion = self.plans, self.backend, self.insertion
        bids: dict[int, Bid] = {}
        for r in bidders:
            plan = plans[r]
            remaining = backend.nominal_remaining(r) if plan.tasks else 0.0
            bids[r] = plan.bid(task, remaining, poses[r], insertion)
        raw = {r: b.seconds for r, b in bids.items()}
        if cooperative:
            winner, adjusted = choose_winner(origin, raw, self.strategy.adjust)
        else:
            winner, adjusted = (bidders[0] if bidders else None), raw
        if self.observers and cooperative:
            rec = AuctionRecord(backend.time, task, origin, tuple(bidders), raw, adjusted, winner,
                                reauction)
            for o in self.observers:
                o.on_auction(rec)
        if winner is None:  # nobody alive in range: the task counts as failed at the end
            return
        self._award(task, winner, bids[winner], adjusted[winner], origin, poses[winner])


def run_episode(cfg: Config, scenario: Scenario, team: Team, strategy: str,
                backend: MotionBackend, bank: LearnerBank | None = None,
                observers: Sequence[EpisodeObserver] = (),
                max_auctions: int | None = None) -> EpisodeResult:
    """Play one episode and return its result.

    ``bank`` carries the learners for ``policy_learner`` (updated in place, so a learning
    phase is a sequence of episodes sharing one bank). ``max_auctions`` stops announcing
    after that many tasks (the rest of the stream is dropped, not counted).
    """
    strat = make_strategy(strategy, team.true_factors, bank)
    tasks = scenario.tasks if max_auctions is None else scenario.tasks[:max_auctions]
    cap = episode_time_cap(cfg, scenario)
    backend.reset(scenario.world(cfg, time_cap=cap))
    eng = _Engine(cfg, scenario, team, strat, backend, bank, observers)
    start = EpisodeStart(strategy, backend.name, cfg.arena.size, scenario.initial_poses.copy(),
                         team.true_factors.copy(), tuple(tasks), cfg.auction.comm_range)
    for o in eng.observers:
        o.on_start(start)
    if eng.sample_dt is not None:
        eng._emit_poses()
        eng.next_sample = eng.sample_dt
    for task in tasks:
        eng.advance(task.announce_time)
        for o in eng.observers:
            o.on_announce(task.announce_time, task)
        eng.t_last = max(eng.t_last, task.announce_time)
        eng.offer(task)
    eng.drain(cap)
    # the episode ends when the last list empties (not at a later pose sample), or at the cap
    t_end = eng.t_last if backend.is_idle() else backend.time
    for r in range(eng.n):
        eng._close_busy(r, t_end)
    unfinished = {t.task_id for t in tasks} - eng.done
    total_cost = sum(eng.robot_costs)
    if bank is not None and strat.learns:
        thetas = [float(x) for x in bank.team_view()]
    elif strategy == "known_state":
        thetas = [float(x) for x in team.true_factors]
    else:
        thetas = [1.0] * eng.n
    result = EpisodeResult(
        strategy=strategy, backend=backend.name,
        score=eng.total_reward / total_cost if total_cost > 0 else math.nan,
        total_cost=total_cost, total_reward=eng.total_reward, tasks_total=len(tasks),
        tasks_completed=len(eng.done), tasks_failed=len(unfinished), auctions=eng.auctions,
        reauctions=eng.reauctions, robot_failures=eng.robot_failures, sim_time=t_end,
        robot_costs=eng.robot_costs, robot_tasks=eng.robot_tasks, thetas=thetas,
        assignments=eng.assignments, completions=eng.completions)
    for o in eng.observers:
        o.on_end(result)
    return result
