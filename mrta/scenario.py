"""Teams and episode scenarios: who is poor, hidden factors, poses, task streams.

A :class:`Team` is fixed for one experiment cell (mu, n_poor). A :class:`Scenario` is one
episode's random world (initial poses, task targets, per-task execution factors), drawn
from its own generator so that run k of every strategy sees the same world (common random
numbers).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrta.config import Config
from mrta.motion.base import Fault, MotionParams, Task, WorldSpec
from mrta.motion.degradation import FactorChange, RobotSchedule


@dataclass(frozen=True)
class Team:
    """true_factors: (n_robots,) hidden mean cost factor f_i (1.0 for good robots);
    poor: sorted ids of the poor performers."""

    true_factors: np.ndarray
    poor: tuple[int, ...]

    @property
    def n_robots(self) -> int:
        return int(self.true_factors.shape[0])


def make_team(cfg: Config, mu: float, n_poor: int, rng: np.random.Generator) -> Team:
    """Choose ``n_poor`` robots at random and give each f_i ~ N(mu, factor_sigma)."""
    n = cfg.team.n_robots
    if not 0 <= n_poor <= n:
        raise ValueError(f"n_poor={n_poor} outside [0, {n}]")
    poor = tuple(sorted(int(i) for i in rng.choice(n, size=n_poor, replace=False)))
    factors = np.ones(n)
    if n_poor:
        draws = rng.normal(mu, cfg.team.factor_sigma, size=n_poor)
        factors[list(poor)] = np.maximum(draws, cfg.team.min_factor)
    return Team(true_factors=factors, poor=poor)


@dataclass(frozen=True)
class Scenario:
    """One episode's world.

    initial_poses: (n_robots, 3) as (x m, y m, yaw rad); tasks: in announcement order
    (time, then auctioneer); factor_table: (n_robots, n_tasks) per-task execution factors.
    """

    initial_poses: np.ndarray
    tasks: tuple[Task, ...]
    factor_table: np.ndarray
    faults: tuple[Fault, ...] = ()
    schedules: tuple[RobotSchedule, ...] = ()
    clock_offset: float = 0.0  # s: where this episode starts on the schedules' clock

    def world(self, cfg: Config, time_cap: float = float("inf")) -> WorldSpec:
        motion = MotionParams(cfg.robot.speed, cfg.robot.turn_rate, cfg.robot.count_rotation)
        return WorldSpec(self.initial_poses, self.factor_table, cfg.arena.size, motion,
                         self.faults, time_cap, self.schedules, self.clock_offset)

    def true_factor(self, robot: int, base: float, t: float) -> float:
        """Robot's mean factor at episode time ``t`` s (``base`` = its drawn f_i)."""
        for s in self.schedules:
            if s.robot == robot:
                return s.factor(self.clock_offset + t)
        return base


def team_schedules(cfg: Config, team: Team) -> tuple[RobotSchedule, ...]:
    """``team.degradation`` as one schedule per robot that has changes."""
    by_robot: dict[int, list[FactorChange]] = {}
    for d in sorted(cfg.team.degradation, key=lambda d: (d.robot, d.start)):
        by_robot.setdefault(d.robot, []).append(FactorChange(d.kind, d.start, d.end, d.to))
    return tuple(RobotSchedule(r, float(team.true_factors[r]), tuple(ch))
                 for r, ch in sorted(by_robot.items()))


def make_scenario(cfg: Config, team: Team, rng: np.random.Generator,
                  faults: tuple[Fault, ...] = ()) -> Scenario:
    """Draw poses, the task streams and the per-task factors of every robot.

    Auctioneer i announces its k-th task at ``(k + 1) * interval + i * interval / n``
    (the offset only with ``tasks.stagger``). Per-task factors are drawn for every
    (robot, task) pair, so whoever executes a task, the draw is the same across strategies.
    """
    n, size = team.n_robots, cfg.arena.size
    k = cfg.tasks.per_robot
    xy = rng.uniform(0.0, size, size=(n, 2))
    yaw = rng.uniform(-np.pi, np.pi, size=(n, 1))
    poses = np.hstack([xy, yaw])
    targets = rng.uniform(0.0, size, size=(n, k, 2))
    interval = cfg.tasks.interval
    entries = []
    for i in range(n):
        offset = i * interval / n if cfg.tasks.stagger else 0.0
        for j in range(k):
            entries.append(((j + 1) * interval + offset, i, j))
    entries.sort()
    tasks = tuple(
        Task(tid, i, float(targets[i, j, 0]), float(targets[i, j, 1]), cfg.tasks.dwell, t)
        for tid, (t, i, j) in enumerate(entries)
    )
    noise = rng.normal(0.0, cfg.team.task_factor_sigma, size=(n, len(tasks)))
    table = np.ones((n, len(tasks)))
    for i in team.poor:
        table[i] = np.maximum(team.true_factors[i] + noise[i], cfg.team.min_factor)
    return Scenario(poses, tasks, table, faults, team_schedules(cfg, team))
