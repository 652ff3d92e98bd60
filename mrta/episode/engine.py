"""The episode engine: task arrivals -> auctions -> awards -> motion -> completions -> learning.

One :func:`run_episode` call plays one scenario with one strategy on one motion backend.
It knows nothing of Rerun or matplotlib: observers (:mod:`mrta.observers`) are handed in
and reached through one :class:`CompositeObserver`. The parts:

- :class:`~mrta.episode.allocation.Allocation`: task lists, bids, winners;
- :class:`~mrta.episode.ledger.Ledger`: cost / reward / score accounting (Sec. IV-A);
- :class:`Engine` (here): simulation time, backend events, pose sampling and learning.

Inversion of control: :meth:`Engine.decisions` plays the same episode as a generator that
yields every auction (:class:`Auction`) to an outside decider and resumes with its choice
(the PettingZoo environment of :mod:`mrta.env` drives it); nothing else differs, so a
decider that applies a strategy's rule reproduces that strategy's episode exactly.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Generator, Iterator, Sequence
from typing import NamedTuple

from mrta.auction.auctioneer import robots_in_range
from mrta.auction.strategies import Strategy, make_strategy
from mrta.config import Config
from mrta.episode.allocation import Allocation, Outcome
from mrta.episode.dispatch import CompositeObserver, Learners
from mrta.episode.ledger import Ledger
from mrta.estimator import Components, leg_model
from mrta.learning.bank import LearnerBank
from mrta.motion.base import Completion, Event, Failure, MotionBackend, Task
from mrta.observers import EpisodeObserver
from mrta.records import EpisodeResult, EpisodeStart
from mrta.scenario import Scenario, Team
from mrta.world import make_world
from mrta.world.surfaces import make_ground


def episode_time_cap(cfg: Config, scenario: Scenario) -> float:
    """Simulation-time cap (s): ``physics.time_cap_factor`` x the last announcement time."""
    last = max((t.announce_time for t in scenario.tasks), default=0.0)
    return cfg.physics.time_cap_factor * max(last, cfg.tasks.interval)


class Auction(NamedTuple):
    """An auction awaiting an outside decision (:meth:`Engine.decisions`): at ``time`` s,
    ``auctioneer`` offers ``task`` (``reauction``: a failed robot's task) to ``bidders``
    (id order, at least one), whose raw bids (s) by robot are ``raw``."""

    time: float
    task: Task
    auctioneer: int
    bidders: tuple[int, ...]
    raw: dict[int, float]
    reauction: bool


Choice = tuple[int, dict[int, float]]
"""An outside decision: the winner (one of the bidders) and the adjusted bids (s) by
robot the auctioneer compared (what the ledger and the records keep)."""


class Engine:
    """Drives one episode: advances the backend, turns its events into ledger entries,
    learner updates and re-auctions, and tells the observers.

    The backend must already be reset to the episode's world.
    """

    def __init__(self, cfg: Config, scenario: Scenario, team: Team, strategy: Strategy,
                 backend: MotionBackend, bank: Learners | None,
                 observers: Sequence[EpisodeObserver]) -> None:
        self.strategy, self.backend, self.bank = strategy, backend, bank
        self.learner_bank = bank if strategy.learns else None  # fed by completions
        self.n_robots = team.n_robots
        self.events = CompositeObserver(observers)
        spec = scenario.world(cfg)
        self.allocation = Allocation(self.n_robots, spec.robot_motion or spec.motion, strategy, backend,
                                     cfg.auction.comm_range, cfg.auction.insertion,
                                     cfg.auction.failed_auctioneer,
                                     leg_model(spec.world, spec.knows_map))
        self.ledger = Ledger(self.n_robots, cfg.tasks.reward)
        self.reauctions = 0
        self.robot_failures = 0
        self.sample_dt = self.events.pose_sample_dt
        self.next_sample = 0.0
        self.t_last = 0.0  # time of the latest announcement or event, s
        self.comm_range = cfg.auction.comm_range
        # each robot's head task leg: (start time s, nominal leg time s), for the learning signal
        self.leg_start: list[tuple[float, float] | None] = [None] * self.n_robots
        self.lost: list[Task] = []  # a failed robot's tasks awaiting re-auction, list order
        self.pausing = False  # decisions() runs: stop at a failure instead of re-auctioning
        self.backlog: list[Event] | None = None  # paused: the batch's events after the failure
        # phase models: each head leg's nominal (drive, turn, dwell) s, and how to price them
        # (also kept on the completion records when the strategy prices phase models)
        self.phase_legs = ((self.learner_bank is not None and self.learner_bank.model == "phases")
                           or strategy.adjust_components is not None)
        self.leg_parts: list[Components | None] = [None] * self.n_robots
        self.components = self.allocation.components
        self.motions = self.allocation.motions  # per robot its nominal motion model

    # -- time ---------------------------------------------------------------------------
    def start(self, start: EpisodeStart) -> None:
        """Tell the observers the episode starts; take the first pose sample at t = 0."""
        self.events.on_start(start)
        if self.sample_dt is not None:
            self._emit_poses()
            self.next_sample = self.sample_dt

    def _emit_poses(self) -> None:
        self.events.on_poses(self.backend.time, self.backend.poses())

    def _sample(self) -> None:
        """Emit the pose sample once its time is reached."""
        if self.backend.time >= self.next_sample:
            self._emit_poses()
            self.next_sample += self.sample_dt  # type: ignore[operator]

    def _book(self, events: list[Event]) -> bool:
        """Handle a batch of backend events in order; a failure's tasks are re-auctioned
        right after it (in :meth:`_fail`). While :meth:`decisions` runs (``pausing``),
        stop after such a failure instead, keep the rest of the batch in ``backlog`` and
        return False: the caller auctions ``lost``, then calls again."""
        handle = self.handle
        if len(events) > 1:
            self._mark_failing(events)
        if not self.pausing:
            for ev in events:
                handle(ev)
            return True
        for i, ev in enumerate(events):
            handle(ev)
            if self.lost:
                self.backlog = events[i + 1:]
                return False
        return True

    def _mark_failing(self, events: list[Event]) -> None:
        """With two or more failures in one batch (one physics control step), every
        robot failing in it is out before its first re-auction: none of them wins a task
        the backend has already failed it without (batches with one failure: unchanged)."""
        failing = [ev.robot for ev in events if isinstance(ev, Failure)]
        if len(failing) > 1:
            alive = self.allocation.alive
            for robot in failing:
                alive[robot] = False

    def _resume(self) -> bool:
        """Finish what a pause left: the backlog's events, then a pose sample now due."""
        events, self.backlog = self.backlog or [], None
        if not self._book(events):
            return False
        if self.sample_dt is not None:
            self._sample()
        return True

    def advance(self, t: float) -> bool:
        """Advance the backend to ``t`` s, handling events (and sampling poses); True once
        there, False at a pause (see :meth:`_book`)."""
        backend = self.backend
        if self.sample_dt is None and not self.pausing:  # the common case: run_episode, no poses
            handle = self.handle
            while backend.time < t:
                events = backend.advance_to(t)
                if len(events) > 1:
                    self._mark_failing(events)
                for ev in events:
                    handle(ev)
            return True
        if self.backlog is not None and not self._resume():
            return False
        book = self._book
        if self.sample_dt is None:
            while backend.time < t:
                if not book(backend.advance_to(t)):
                    return False
            return True
        while backend.time < t:
            if not book(backend.advance_to(min(t, self.next_sample))):
                return False
            self._sample()
        return True

    def drain(self, cap: float) -> bool:
        """Run until every list is empty or the cap (s) is reached; True then, False at a
        pause (see :meth:`_book`)."""
        backend = self.backend
        if self.backlog is not None and not self._resume():
            return False
        if self.sample_dt is None:
            while not backend.is_idle() and backend.time < cap:
                if not self._book(backend.run_until_idle(cap)):
                    return False
            return True
        while not backend.is_idle() and backend.time < cap:
            if not self.advance(min(cap, self.next_sample)):
                return False
        return True

    def announce(self, task: Task) -> None:
        """Run the world up to the task's announcement time, then auction it."""
        self.advance(task.announce_time)
        self._announced(task)
        self.book(task, self.allocation.offer(task))

    def _announced(self, task: Task) -> None:
        """The task is announced now: tell the observers."""
        t = task.announce_time
        if self.events.observers:
            self.events.on_announce(t, task)
        if t > self.t_last:
            self.t_last = t

    # -- events -------------------------------------------------------------------------
    def handle(self, ev: Event) -> None:
        """Book one backend event (completion or failure)."""
        if ev.time > self.t_last:
            self.t_last = ev.time
        if isinstance(ev, Completion):
            self._complete(ev)
        elif isinstance(ev, Failure):
            self._fail(ev)

    def _complete(self, ev: Completion) -> None:
        time, robot, task_id = ev
        plan = self.allocation.plans[robot]
        arrival_yaw = plan.yaws[0] if self.phase_legs else 0.0
        task = plan.pop_head(task_id)
        ledger = self.ledger
        rec, (_, _, _, auctioneer) = ledger.complete(time, robot, task_id, task.origin,
                                                     not plan.tasks)
        leg_start = self.leg_start
        leg = leg_start[robot]
        leg_start[robot] = (time, plan.legs[0]) if plan.tasks else None
        if leg is not None:
            rec.leg_actual, rec.leg_nominal = time - leg[0], leg[1]
        parts = None
        if self.phase_legs:
            parts, head = self.leg_parts[robot], plan.tasks[0] if plan.tasks else None
            self.leg_parts[robot] = None if head is None else self.components(
                task.x, task.y, arrival_yaw, head.x, head.y, head.dwell, self.motions[robot])[0]
            if leg is not None:
                rec.leg_components = parts
        bank = self.learner_bank
        if bank is not None and leg is not None and leg[1] > 0:
            # observed cost factor (paper Fig. 3): the robot's own execution of this task,
            # from the start of its leg to completion, over the nominal estimate of that
            # leg; insertions elsewhere in the queue do not enter it
            near: Sequence[int] = ()
            if bank.shares:
                near = robots_in_range(auctioneer, self.backend.pose_list(),
                                       self.allocation.alive, self.comm_range)
            if parts is None:
                bank.observe(auctioneer, robot, (time - leg[0]) / leg[1], near)
            else:
                bank.observe(auctioneer, robot, (time - leg[0]) / leg[1], near, parts)
        else:
            bank = None
        events = self.events
        if events.observers:
            events.completed(rec, ledger, len(plan), bank)

    def _fail(self, ev: Failure) -> None:
        self.robot_failures += 1
        self.leg_start[ev.robot] = None
        self.leg_parts[ev.robot] = None
        lost = self.allocation.fail(ev.robot, ev.task_ids)
        self.ledger.close_busy(ev.robot, ev.time)
        self.events.on_failure(ev.time, ev.robot, ev.reason, ev.task_ids)
        self.events.on_queue(ev.time, ev.robot, len(self.allocation.plans[ev.robot]))
        for task in lost:
            self.ledger.unassign(task.task_id)
        self.lost.extend(lost)
        if not self.pausing:
            self.reoffer()

    def reoffer(self) -> None:
        """Re-auction the tasks a failure left (``lost``), in list order."""
        while self.lost:
            self.reauctions += 1
            self.offer(self.lost.pop(0), reauction=True)

    # -- allocation ---------------------------------------------------------------------
    def offer(self, task: Task, reauction: bool = False) -> None:
        """Auction ``task`` (:meth:`Allocation.offer`), tell the observers and book the
        award; a task nobody can take counts as failed at the end."""
        self.book(task, self.allocation.offer(task), reauction)

    def book(self, task: Task, outcome: Outcome, reauction: bool = False) -> None:
        """Book an auction's outcome: the award (when somebody won) and the observers."""
        allocation = self.allocation
        auctioneer, _, bids, _, adjusted, winner, poses = outcome
        t = self.backend.time
        queue_length = 0
        if winner is not None:
            bid = bids[winner]
            was_idle = allocation.assign(task, winner, bid, poses[winner])
            plan = allocation.plans[winner]
            if was_idle:
                self.leg_start[winner] = (t, plan.legs[0])
                if self.phase_legs:
                    x, y, yaw = poses[winner]
                    self.leg_parts[winner] = self.components(x, y, yaw, task.x, task.y,
                                                             task.dwell, self.motions[winner])[0]
            self.ledger.award(task.task_id, winner,
                              (t, bid[0], adjusted[winner],
                               task.origin if auctioneer is None else auctioneer), was_idle)
            queue_length = len(plan.tasks)
        events = self.events
        if events.observers:
            events.offered(t, task, outcome, reauction, self.strategy.cooperative, queue_length)

    # -- outside decisions ----------------------------------------------------------------
    def decisions(self, tasks: Sequence[Task], cap: float) -> Generator[Auction, Choice, None]:
        """The episode of :func:`run_episode` with every auction decided outside: yields
        each :class:`Auction` that has bidders (announcements and re-auctions, in the
        order the engine meets them) and resumes with the decider's :class:`Choice`; a
        held task or one nobody can bid for is booked as :meth:`offer` books it. Returns
        when the episode is over (call :meth:`finish`). ValueError for a winner that did
        not bid or a strategy that does not auction."""
        if not self.strategy.cooperative:
            raise ValueError(f"strategy {self.strategy.name!r} does not auction: nothing to decide")
        self.pausing = True
        for task in tasks:
            while not self.advance(task.announce_time):
                yield from self._relisted()
            self._announced(task)
            yield from self._decide(task, False)
        while not self.drain(cap):
            yield from self._relisted()

    def _relisted(self) -> Generator[Auction, Choice, None]:
        while self.lost:
            self.reauctions += 1
            yield from self._decide(self.lost.pop(0), True)

    def _decide(self, task: Task, reauction: bool) -> Generator[Auction, Choice, None]:
        auctioneer, bidders, bids, raw, poses = self.allocation.open(task)
        outcome: Outcome
        if auctioneer is None or not bidders:
            outcome = (auctioneer, bidders, bids, raw, {}, None, poses)
        else:
            winner, adjusted = yield Auction(self.backend.time, task, auctioneer, tuple(bidders),
                                             raw, reauction)
            if winner not in raw:
                raise ValueError(f"auction of task {task.task_id}: winner {winner!r} is not "
                                 f"a bidder (bidders {bidders})")
            outcome = (auctioneer, bidders, bids, raw, adjusted, winner, poses)
        self.book(task, outcome, reauction)

    # -- end ----------------------------------------------------------------------------
    def finish(self, tasks: Sequence[Task], thetas: list[float]) -> EpisodeResult:
        """Close the books: the episode ends when the last list empties (not at a later
        pose sample), or at the cap. Tells the observers and returns the result."""
        backend, ledger = self.backend, self.ledger
        t_end = self.t_last if backend.is_idle() else backend.time
        ledger.close_all(t_end)
        unfinished = {t.task_id for t in tasks} - ledger.done
        result = EpisodeResult(
            strategy=self.strategy.name, backend=backend.name, score=ledger.score(),
            total_cost=sum(ledger.robot_costs), total_reward=ledger.total_reward,
            tasks_total=len(tasks), tasks_completed=len(ledger.done),
            tasks_failed=len(unfinished), auctions=self.allocation.auctions,
            reauctions=self.reauctions, robot_failures=self.robot_failures, sim_time=t_end,
            robot_costs=ledger.robot_costs, robot_tasks=ledger.robot_tasks, thetas=thetas,
            assignments=ledger.assignments, completions=ledger.completions)
        self.events.on_end(result)
        return result


def final_thetas(strategy: Strategy, team: Team, bank: LearnerBank | None) -> list[float]:
    """The factors the strategy ends the episode with, one per robot: learned thetas,
    the true factors (known_state) or 1.0."""
    if bank is not None and strategy.learns:
        return [float(x) for x in bank.team_view()]
    if strategy.name == "known_state":  # the calibrated scalars (phase robots: not f_i)
        return [float(x) for x in team.oracle("scalar")]
    return [1.0] * team.n_robots


@contextlib.contextmanager
def cyclic_gc_paused() -> Iterator[None]:
    """Python's cyclic garbage collector paused inside (its previous state restored after).

    An episode creates no reference cycles (tested: nothing for the collector after an
    episode at 6 and 1,000 robots), so reference counting frees everything and the
    collector's passes only cost time. Its full passes walk every live object, so their
    cost grows with the team: 10-18 % of a 1,000-robot episode, nothing at 10 robots.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def run_episode(cfg: Config, scenario: Scenario, team: Team, strategy: str,
                backend: MotionBackend, bank: LearnerBank | None = None,
                observers: Sequence[EpisodeObserver] = (),
                max_auctions: int | None = None) -> EpisodeResult:
    """Play one episode and return its result (with the cyclic garbage collector paused:
    :func:`cyclic_gc_paused`).

    ``bank`` carries the learners for ``policy_learner`` (updated in place, so a learning
    phase is a sequence of episodes sharing one bank). ``max_auctions`` stops announcing
    after that many tasks (the rest of the stream is dropped, not counted).
    """
    with cyclic_gc_paused():
        return _play(cfg, scenario, team, strategy, backend, bank, observers, max_auctions)


def _play(cfg: Config, scenario: Scenario, team: Team, strategy: str, backend: MotionBackend,
          bank: LearnerBank | None, observers: Sequence[EpisodeObserver],
          max_auctions: int | None) -> EpisodeResult:
    strat = make_strategy(strategy, team.oracle(cfg.learning.model), bank)
    engine, tasks, cap = start_episode(cfg, scenario, team, strat, backend, bank, observers,
                                       max_auctions)
    for task in tasks:
        engine.announce(task)
    engine.drain(cap)
    return engine.finish(tasks, final_thetas(strat, team, bank))


def start_episode(cfg: Config, scenario: Scenario, team: Team, strategy: Strategy,
                  backend: MotionBackend, bank: Learners | None = None,
                  observers: Sequence[EpisodeObserver] = (),
                  max_auctions: int | None = None) -> tuple[Engine, Sequence[Task], float]:
    """Reset ``backend`` to the scenario's world, build the :class:`Engine` and tell the
    observers the episode starts; returns the engine, the tasks to announce and the time
    cap (s). :func:`run_episode` then announces and drains; an outside decider runs
    :meth:`Engine.decisions` instead."""
    tasks = scenario.tasks if max_auctions is None else scenario.tasks[:max_auctions]
    cap = episode_time_cap(cfg, scenario)
    backend.reset(scenario.world(cfg, time_cap=cap))
    engine = Engine(cfg, scenario, team, strategy, backend, bank, observers)
    world = make_world(cfg)
    engine.start(EpisodeStart(strategy.name, backend.name, cfg.arena.size,
                              scenario.initial_poses.copy(), team.true_factors.copy(),
                              tuple(tasks), cfg.auction.comm_range,
                              robot_radius=cfg.robot.radius,
                              obstacles=world.obstacles if world is not None else (),
                              surfaces=make_ground(cfg.seed, cfg.arena).zones))
    return engine, tasks, cap
