"""Cost, reward and score accounting of one episode (paper Sec. IV-A).

A robot accumulates cost (s) only while its task list is not empty; each completed task
pays its originator ``reward``; the score is total reward / total team cost. The ledger
knows nothing of auctions, motion or observers: the engine tells it what happened.
"""

from __future__ import annotations

import math

from mrta.records import CompletionRecord

Award = tuple[float, float, float, int]
"""What the ledger remembers of an award (a plain tuple: hot path): time (s), the
winner's raw bid (s), the adjusted bid the auctioneer used (s), the auctioneer's id."""


class Ledger:
    """Per-robot busy time, per-task awards and completions of an ``n_robots`` team.

    robot_costs / robot_tasks: (n_robots,) closed busy time (s) / completed tasks;
    assignments: task id -> robot currently holding it; completions in time order.
    """

    def __init__(self, n_robots: int, reward: float) -> None:
        self.reward = reward
        self.busy_since: list[float | None] = [None] * n_robots
        self.robot_costs = [0.0] * n_robots
        self.robot_tasks = [0] * n_robots
        self.awards: dict[int, Award] = {}
        self.assignments: dict[int, int] = {}
        self.completions: list[CompletionRecord] = []
        self.done: set[int] = set()
        self.total_reward = 0.0

    def award(self, task_id: int, robot: int, award: Award, was_idle: bool) -> None:
        """``robot`` won ``task_id``; its busy time starts now if its list was empty."""
        if was_idle:
            self.busy_since[robot] = award[0]
        self.awards[task_id] = award
        self.assignments[task_id] = robot

    def complete(self, time: float, robot: int, task_id: int, origin: int,
                 list_empty: bool) -> tuple[CompletionRecord, Award]:
        """Book a completion at ``time`` s; returns its record and the award behind it.

        Raises RuntimeError when the task was already completed."""
        if task_id in self.done:
            raise RuntimeError(f"task {task_id} completed twice")
        self.done.add(task_id)
        award = self.awards[task_id]
        t_award, raw, adjusted, _ = award
        self.total_reward += self.reward
        self.robot_tasks[robot] += 1
        if list_empty:
            self.close_busy(robot, time)
        rec = CompletionRecord(time, robot, task_id, origin, time - t_award, raw, adjusted,
                               self.reward)
        self.completions.append(rec)
        return rec, award

    def unassign(self, task_id: int) -> None:
        """The robot holding ``task_id`` failed: the task is up for re-auction."""
        self.assignments.pop(task_id, None)

    def close_busy(self, robot: int, t: float) -> None:
        """Stop ``robot``'s cost clock at ``t`` s (no-op when it is idle)."""
        since = self.busy_since[robot]
        if since is not None:
            self.robot_costs[robot] += t - since
            self.busy_since[robot] = None

    def close_all(self, t: float) -> None:
        """End of episode at ``t`` s: stop every cost clock."""
        for robot in range(len(self.busy_since)):
            self.close_busy(robot, t)

    def total_cost(self, t: float) -> float:
        """Team cost (s) accumulated up to time ``t`` s (open clocks included)."""
        open_ = sum(t - s for s in self.busy_since if s is not None)
        return sum(self.robot_costs) + open_

    def score(self) -> float:
        """Total reward / closed team cost; NaN when nobody was ever busy."""
        total_cost = sum(self.robot_costs)
        return self.total_reward / total_cost if total_cost > 0 else math.nan
