"""Teams and episode scenarios: who is poor, hidden factors, poses, task streams.

A :class:`Team` is fixed for one experiment cell (mu, n_poor). A :class:`Scenario` is one
episode's random world (initial poses, task targets, per-task execution factors), drawn
from its own generator so that run k of every strategy sees the same world (common random
numbers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from mrta.config import Config, ConfigError, RobotProfile, profile_range
from mrta.config import replace as replace_config
from mrta.errors import MrtaError
from mrta.factor_table import FactorTable
from mrta.motion.base import Fault, MotionParams, Task, WorldSpec
from mrta.motion.degradation import FactorChange, RobotSchedule
from mrta.names import BATTERY_KINDS
from mrta.robots import robot_motion
from mrta.world import World, make_world
from mrta.world.surfaces import make_ground

MAX_REDRAWS = 10_000  # per point, before giving up on a crowded map
EXACT_STREAM_MAX_ENTRIES = 1_000_000
"""Factor tables (n_robots x n_tasks entries) up to this size draw the per-task noise from
the scenario's sequential stream (every experiment config, the paper's 6-robot teams);
larger ones draw each entry on demand, keyed by (robot, task): see :func:`_task_factors`."""


@dataclass(frozen=True)
class Team:
    """true_factors: (n_robots,) hidden mean cost factor f_i (1.0 for good robots; with
    physical profiles every robot's calibrated ratio, see :class:`Calibration`);
    poor: sorted ids of the poor performers; profiles: per robot its physical profile or
    None (empty for the paper's factor robots). phases: (n_robots, 3) per robot the factors
    on its (drive, turn, dwell) time relative to f_i (``team.phase_models``; None: 1 each),
    so its true phase model is f_i x phases_i; scalar_oracle: (n_robots,) the calibrated
    scalar of each robot when it differs from f_i (a phase robot: its mean ratio on the
    calibration legs; None: f_i)."""

    true_factors: np.ndarray
    poor: tuple[int, ...]
    profiles: tuple[RobotProfile | None, ...] = field(default=())
    phases: np.ndarray | None = None
    scalar_oracle: np.ndarray | None = None

    def phase_models(self) -> np.ndarray:
        """(n_robots, 3) the true phase model of every robot: f_i x its phase factors."""
        rel = np.ones((self.n_robots, 3)) if self.phases is None else self.phases
        return self.true_factors[:, None] * rel

    def oracle(self, model: str) -> np.ndarray:
        """What ``known_state`` knows: the phase models (n, 3) for ``model`` ``phases``,
        else the calibrated scalars (n,)."""
        if model == "phases":
            return self.phase_models()
        return self.true_factors if self.scalar_oracle is None else self.scalar_oracle

    @property
    def physical(self) -> bool:
        """True when the robots are degraded by physical profiles, not a factor."""
        return bool(self.profiles)

    @property
    def n_robots(self) -> int:
        return int(self.true_factors.shape[0])


Key = tuple[float, int]
ProfileKey = tuple[str, float | None] | None


class Calibration:
    """The calibrated actual / nominal ratio of every robot of each cell's physical team:
    the artifact of the calibration stage (``calibration.json``, written by
    :mod:`mrta.experiment.stages`). Team building reads it; it never drives robots.

    ``teams[(mu, n_poor)]`` = (per robot its profile as (name, value) or None for the
    nominal body, per robot its ratio: +inf when it failed on any calibration leg);
    ``targets[(mu, n_poor)]``: per robot its target ratio (None: value drawn or nominal);
    ``failed[(mu, n_poor)]``: robot -> "reason after k legs"; ``source`` names where it
    came from (errors); ``phases[(mu, n_poor)]``: per robot its calibrated phase model
    (drive, turn, dwell), when every robot of the cell has one (``phase_fit`` in
    calibration.json)."""

    def __init__(self, teams: dict[Key, tuple[tuple[ProfileKey, ...], tuple[float, ...]]],
                 source: str = "calibration", targets: dict[Key, tuple[float | None, ...]] | None = None,
                 failed: dict[Key, dict[int, str]] | None = None,
                 phases: dict[Key, list[list[float]]] | None = None) -> None:
        self.teams, self.source = teams, source
        self.targets = targets or {}
        self.failed = failed or {}
        self.phases = phases or {}

    @classmethod
    def from_doc(cls, doc: Any, source: str = "calibration.json") -> Calibration:
        """Parse calibration.json's content; :class:`MrtaError` naming ``source`` when it is
        not one."""
        try:
            teams, targets, failed, phases = {}, {}, {}, {}
            for c in doc["cells"]:
                profiles, ratios, wanted, why = [], [], [], {}
                fits = [e.get("phase_fit") for e in c["robots"]]
                if fits and all(f is not None for f in fits):
                    phases[(float(c["mu"]), int(c["n_poor"]))] = [[float(x) for x in f] for f in fits]
                for i, e in enumerate(c["robots"]):
                    prof = dict(e["profile"])
                    name = prof.pop("profile")
                    profiles.append(None if name == "nominal" else (str(name), *prof.values()))
                    ratio = e["ratio_mean"]  # null (or NaN): failed on a calibration leg
                    ratios.append(math.inf if ratio is None else float(ratio))
                    wanted.append(e.get("target_ratio"))
                    if e.get("failed"):
                        why[i] = f"{e['failed']['reason']} after {e['failed']['after_legs']} legs"
                key = (float(c["mu"]), int(c["n_poor"]))
                teams[key] = (tuple(profiles), tuple(ratios))
                targets[key], failed[key] = tuple(wanted), why
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise MrtaError(f"{source}: not a calibration file of 'mrta calibrate' "
                            f"({exc.__class__.__name__}: {exc})") from None
        return cls(teams, source, targets, failed, phases)  # type: ignore[arg-type]

    def phase_fits(self, mu: float, n_poor: int) -> np.ndarray | None:
        """(n_robots, 3) the calibrated phase model (drive, turn, dwell factors) of each
        robot of cell (mu, n_poor), None when the calibration holds none (older files)."""
        fits = self.phases.get((float(mu), int(n_poor)))
        return None if fits is None else np.asarray(fits, dtype=float)

    def _entry(self, mu: float, n_poor: int) -> tuple[tuple[ProfileKey, ...], tuple[float, ...]]:
        entry = self.teams.get((float(mu), int(n_poor)))
        if entry is None:
            raise MrtaError(f"{self.source}: no calibration of cell mu={mu:g}, n_poor={n_poor}; "
                            "calibrate this config again ('mrta calibrate')")
        return entry

    def solved_profiles(self, mu: float, n_poor: int, draws: tuple[ProfileDraw, ...],
                        fixed: dict[int, RobotProfile], n_robots: int) -> tuple[RobotProfile | None, ...]:
        """With ``profiles.target_ratio``: the team's profiles as the calibration solved
        them for the poor robots ``draws``; :class:`MrtaError` when it was made for other
        robots or targets."""
        entry = self._entry(mu, n_poor)
        targets = self.targets.get((float(mu), int(n_poor)), ())
        poor = {d.robot: d for d in draws}
        same = len(entry[0]) == n_robots and all(
            (entry[0][i] is None) == (i not in poor) for i in range(n_robots)) and all(
            (targets[d.robot] if d.robot < len(targets) else None) == d.target for d in draws)
        if not same:
            raise MrtaError(f"{self.source}: calibrated another team for cell mu={mu:g}, "
                            f"n_poor={n_poor} (other robots or target ratios); calibrate this "
                            "config again ('mrta calibrate')")
        out: list[RobotProfile | None] = [None] * n_robots
        for i in poor:
            name, value = entry[0][i]  # type: ignore[misc]
            out[i] = replace(fixed.get(i, RobotProfile(robot=i, profile=name)), profile=name, value=value)
        return tuple(out)

    def ratios(self, mu: float, n_poor: int, profiles: tuple[RobotProfile | None, ...]) -> np.ndarray:
        """(n_robots,) calibrated ratios of the team of cell (mu, n_poor) with ``profiles``.
        :class:`MrtaError` when the calibration holds no such cell, was made for another
        team, or a robot failed on any calibration leg (it has no finite true factor: the
        mean of the legs it finished would make a robot that cannot finish look mild, and
        1.0 would make the worst robot look perfect)."""
        entry = self._entry(mu, n_poor)
        expected = tuple(None if p is None else (p.profile, p.value) for p in profiles)
        if entry[0] != expected:
            raise MrtaError(f"{self.source}: calibrated another team for cell mu={mu:g}, "
                            f"n_poor={n_poor} (other profiles or robots); calibrate this config "
                            "again ('mrta calibrate')")
        factors = np.array(entry[1], dtype=float)
        stuck = [i for i, f in enumerate(factors) if not math.isfinite(f)]
        if stuck:
            i = stuck[0]
            prof = entry[0][i]
            what = "nominal" if prof is None else f"{prof[0]} {prof[1]:.4g}"
            why = self.failed.get((float(mu), int(n_poor)), {}).get(i, "failed on its first leg")
            raise MrtaError(f"{self.source}: robot {i} of cell mu={mu:g}, n_poor={n_poor} "
                            f"cannot move ({what}): it did not finish its calibration ({why}), so it has no "
                            f"true factor; a milder profile value or target")
        return factors


def make_team(cfg: Config, mu: float, n_poor: int, rng: np.random.Generator,
              calibration: Calibration | None = None) -> Team:
    """Choose ``n_poor`` robots at random and give each f_i ~ N(mu, factor_sigma), or with
    ``profiles.mode: physical`` a physical profile (:func:`draw_profiles`) and, as its true
    factor, its ratio from ``calibration`` (required then: building a team never runs
    physics; :class:`MrtaError` without one)."""
    n = cfg.team.n_robots
    if not 0 <= n_poor <= n:
        raise ValueError(f"n_poor={n_poor} outside [0, {n}]")
    if cfg.profiles.mode == "physical":
        drawn = draw_poor(cfg, n_poor, rng)
        profiles = draw_profiles_of(cfg, drawn)
        if calibration is None:
            raise MrtaError(f"profiles.mode physical: the team of cell mu={mu:g}, n_poor={n_poor} "
                            "needs a calibration (calibration.json of 'mrta calibrate', or the "
                            "experiment's calibrate stage); building a team never drives robots")
        if cfg.profiles.target_ratio is not None:
            profiles = calibration.solved_profiles(mu, n_poor, drawn, {r.robot: r for r in cfg.profiles.robots}, n)
        poor = tuple(i for i, prof in enumerate(profiles) if prof is not None)
        ratios = calibration.ratios(mu, n_poor, profiles)
        fits = calibration.phase_fits(mu, n_poor)
        return Team(ratios, poor, profiles,
                    phases=None if fits is None else fits / ratios[:, None])
    poor = tuple(sorted(int(i) for i in rng.choice(n, size=n_poor, replace=False)))
    factors = np.ones(n)
    if n_poor:
        draws = rng.normal(mu, cfg.team.factor_sigma, size=n_poor)
        factors[list(poor)] = np.maximum(draws, cfg.team.min_factor)
    if cfg.team.phase_models:
        phases = np.ones((n, 3))
        for pm in cfg.team.phase_models:
            phases[pm.robot] = (pm.drive, pm.turn, pm.dwell)
        return Team(true_factors=factors, poor=poor, phases=phases)
    return Team(true_factors=factors, poor=poor)


@dataclass(frozen=True)
class ProfileDraw:
    """One poor robot as drawn from the seed: ``robot``, its ``kinds`` in order of
    preference (the first is its profile when values come from ``profiles.ranges``), and
    either a ``value`` (fixed or drawn from the ranges) or, with ``profiles.target_ratio``,
    the calibrated ratio ``target`` its value is solved for; ``fixed``: a robot of
    ``profiles.robots`` (its kind cannot change)."""

    robot: int
    kinds: tuple[str, ...]
    value: float | None
    target: float | None
    fixed: bool = False


def draw_poor(cfg: Config, n_poor: int, rng: np.random.Generator) -> tuple[ProfileDraw, ...]:
    """The ``n_poor`` poor robots in index order: the robots of ``profiles.robots`` with
    their fixed profiles, the others chosen at random; their kinds cycle through a
    shuffled ``profiles.draw`` (robot j of the chosen prefers the kinds from position j
    on, so up to len(draw) robots get distinct profiles), each value uniform in
    ``profiles.ranges.<profile>`` unless fixed, or with ``profiles.target_ratio`` a target
    uniform in it instead (one draw per robot either way, so the stream is the same)."""
    pr, n = cfg.profiles, cfg.team.n_robots
    fixed = {r.robot: r for r in pr.robots}
    others = [i for i in range(n) if i not in fixed]
    chosen = [int(i) for i in rng.choice(others, size=n_poor - len(fixed), replace=False)]
    kinds = [pr.draw[int(k)] for k in rng.permutation(len(pr.draw))]
    order: dict[int, tuple[str, ...]] = {
        i: tuple(kinds[(j + m) % len(kinds)] for m in range(len(kinds)))
        for j, i in enumerate(sorted(chosen))}
    order.update({i: (r.profile,) for i, r in fixed.items()})
    out = []
    for i in sorted(order):
        given = fixed[i].value if i in fixed else None
        value = target = None
        if given is not None:  # keep the stream the same whether or not a value is fixed
            rng.uniform()
            value = float(given)
        elif pr.target_ratio is not None:
            t_lo, t_hi = pr.target_ratio
            target = float(rng.uniform(t_lo, t_hi))
        else:
            lo, hi = profile_range(pr, order[i][0])
            value = float(rng.uniform(lo, hi))
        out.append(ProfileDraw(i, order[i], value, target, i in fixed))
    return tuple(out)


def draw_profiles(cfg: Config, n_poor: int, rng: np.random.Generator) -> tuple[RobotProfile | None, ...]:
    """Per robot its physical profile (None: the nominal body), ``n_poor`` of them degraded
    (:func:`draw_poor`). With ``profiles.target_ratio`` a robot whose value is to be
    solved has value None here and its first preferred kind (who is poor and where it
    starts are right; its profile comes from the calibration, :meth:`Calibration.profiles`)."""
    return draw_profiles_of(cfg, draw_poor(cfg, n_poor, rng))


def draw_profiles_of(cfg: Config, draws: tuple[ProfileDraw, ...]) -> tuple[RobotProfile | None, ...]:
    """:func:`draw_profiles` of the poor robots ``draws``."""
    fixed = {r.robot: r for r in cfg.profiles.robots}
    profiles: list[RobotProfile | None] = [None] * cfg.team.n_robots
    for d in draws:
        base = fixed.get(d.robot, RobotProfile(robot=d.robot, profile=d.kinds[0]))
        profiles[d.robot] = replace(base, value=d.value)
    return tuple(profiles)


@dataclass(frozen=True)
class Scenario:
    """One episode's world.

    initial_poses: (n_robots, 3) as (x m, y m, yaw rad); tasks: in announcement order
    (time, then auctioneer); factor_table: (n_robots, n_tasks) per-task execution factors
    (:class:`~mrta.factor_table.FactorTable`).
    """

    initial_poses: np.ndarray
    tasks: tuple[Task, ...]
    factor_table: FactorTable
    faults: tuple[Fault, ...] = ()
    profiles: tuple[RobotProfile | None, ...] = ()
    schedules: tuple[RobotSchedule, ...] = ()
    clock_offset: float = 0.0  # s: where this episode starts on the schedules' clock
    phases: np.ndarray | None = None  # (n_robots, 3) factor robots' phase factors

    def world(self, cfg: Config, time_cap: float = float("inf")) -> WorldSpec:
        motion = MotionParams(cfg.robot.speed, cfg.robot.turn_rate, cfg.robot.count_rotation)
        ground = make_ground(cfg.seed, cfg.arena) if cfg.arena.layout else None  # a held-out layout
        return WorldSpec(self.initial_poses, self.factor_table, cfg.arena.size, motion,
                         self.faults, time_cap, self.profiles, self.schedules, self.clock_offset,
                         world=make_world(cfg), knows_map=cfg.robot.knows_map, ground=ground,
                         phases=self.phases, robot_motion=robot_motion(cfg))

    def true_factor(self, robot: int, base: float, t: float) -> float:
        """Robot's mean factor at episode time ``t`` s (``base`` = its drawn f_i)."""
        for s in self.schedules:
            if s.robot == robot:
                return s.factor(self.clock_offset + t)
        return base


LEARNING_LAYOUT = 1  # arena.layout of the learning phase with arena.layouts: held_out
FIRST_RUN_LAYOUT = 2  # arena.layout of evaluation run 0 (run k: 2 + k)


def phase_config(cfg: Config, run: int | None = None) -> Config:
    """``cfg`` with the obstacle and surface layout of the learning phase (``run`` None) or
    of evaluation run ``run``: with ``arena.layouts: held_out`` a layout of its own
    (:data:`LEARNING_LAYOUT`, :data:`FIRST_RUN_LAYOUT` + run: the same for every cell and,
    run by run, for every strategy), else ``cfg`` itself (one map)."""
    if cfg.arena.layouts != "held_out":
        return cfg
    layout = LEARNING_LAYOUT if run is None else FIRST_RUN_LAYOUT + run
    return replace_config(cfg, **{"arena.layout": layout})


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
    offsets = [i * interval / n if cfg.tasks.stagger else 0.0 for i in range(n)]
    entries = sorted([((j + 1) * interval + offsets[i], i, j) for i in range(n) for j in range(k)])
    xy_list = targets.tolist()  # Python floats, the same values as float(targets[i, j, 0])
    dwell = cfg.tasks.dwell
    new = tuple.__new__  # Task(...) without the generated __new__'s frame (one per task)
    tasks = tuple(new(Task, (tid, i, xy_list[i][j][0], xy_list[i][j][1], dwell, t))
                  for tid, (t, i, j) in enumerate(entries))
    world = make_world(cfg)
    if world is not None or cfg.physics.robot_collisions:  # after every draw above
        poses, tasks = _respect_world(cfg, world, poses, tasks, rng)
    if team.physical:  # every robot runs its calibrated model (the physics ignores it):
        # the calibrated scalar, or with learning.model phases the calibrated phase model
        table = FactorTable(team.true_factors, len(tasks))
        phases = team.phases if cfg.learning.model == "phases" else None
        return Scenario(poses, tasks, table, faults, episode_profiles(cfg, team.profiles, rng),
                        team_schedules(cfg, team), phases=phases)
    return Scenario(poses, tasks, _task_factors(cfg, team, len(tasks), rng), faults,
                    schedules=team_schedules(cfg, team), phases=team.phases)


def episode_profiles(cfg: Config, profiles: tuple[RobotProfile | None, ...],
                     rng: np.random.Generator) -> tuple[RobotProfile | None, ...]:
    """The team's profiles for one episode: a battery robot without a fixed ``soc`` starts
    at a state of charge uniform in ``profiles.initial_soc`` (drawn after every other
    draw of the episode, so nothing else moves)."""
    lo, hi = cfg.profiles.initial_soc
    out = []
    for prof in profiles:
        if prof is not None and prof.profile in BATTERY_KINDS and prof.soc is None:
            prof = replace(prof, soc=float(rng.uniform(lo, hi)) if hi > lo else float(lo))
        out.append(prof)
    return tuple(out)


def _task_factors(cfg: Config, team: Team, n_tasks: int, rng: np.random.Generator) -> FactorTable:
    """The poor robots' per-task factors max(f_i + N(0, task_factor_sigma), min_factor).

    Up to :data:`EXACT_STREAM_MAX_ENTRIES` table entries: row i is the i-th block of
    ``n_tasks`` draws of ``rng`` (the same stream as one (n_robots, n_tasks) draw; rows
    after the last poor robot are never drawn, good robots' rows are drawn and dropped).
    Larger tables: each entry is a counter-based draw keyed by one word of ``rng`` and
    (robot, task) (:func:`mrta.rng.counter_normal`), made when a backend first reads it —
    equally distributed, not the same values as the sequential stream."""
    n, sigma, floor = team.n_robots, cfg.team.task_factor_sigma, cfg.team.min_factor
    poor = set(team.poor)
    if n * n_tasks > EXACT_STREAM_MAX_ENTRIES:
        entropy = int(rng.integers(0, 2 ** 63))
        return FactorTable(np.ones(n), n_tasks, keyed={i: float(team.true_factors[i]) for i in poor},
                           sigma=sigma, floor=floor, entropy=entropy)
    rows: dict[int, np.ndarray] = {}
    skipped = np.empty(n_tasks)
    for i in range(max(poor, default=-1) + 1):
        if i in poor:
            noise = rng.normal(0.0, sigma, size=n_tasks)
            rows[i] = np.maximum(team.true_factors[i] + noise, floor)
        else:  # the same draws as rng.normal(0.0, sigma, n_tasks), not kept
            rng.standard_normal(out=skipped)
    return FactorTable(np.ones(n), n_tasks, rows=rows)


def _respect_world(cfg: Config, world: World | None, poses: np.ndarray,
                   tasks: tuple[Task, ...], rng: np.random.Generator
                   ) -> tuple[np.ndarray, tuple[Task, ...]]:
    """Redraw (after every other draw, so an empty arena's stream is untouched) start poses
    and targets closer than ``arena.obstacles.clearance`` m to an obstacle, and start
    positions closer than 2 ``robot.radius`` + ``arena.obstacles.margin`` m to an earlier
    robot (so bodies never start overlapping). Deterministic in ``rng``."""
    size = cfg.arena.size
    spacing = 2.0 * cfg.robot.radius + cfg.arena.obstacles.margin

    def ok(x: float, y: float) -> bool:
        return world is None or world.allowed(x, y)

    def draw(accept: object) -> tuple[float, float]:
        for _ in range(MAX_REDRAWS):
            x, y = (float(v) for v in rng.uniform(0.0, size, size=2))
            if accept(x, y):  # type: ignore[operator]
                return x, y
        raise ConfigError(f"arena.obstacles: expected room for every start pose and target "
                          f"at least arena.obstacles.clearance ({cfg.arena.obstacles.clearance:g} m) "
                          f"from the obstacles and start poses {spacing:g} m apart; found no "
                          f"place in {MAX_REDRAWS} draws (fewer or smaller obstacles, a larger "
                          f"arena.size or fewer team.n_robots)")

    poses = poses.copy()
    for i in range(poses.shape[0]):
        def free(x: float, y: float, i: int = i) -> bool:
            return ok(x, y) and all(math.hypot(x - poses[k, 0], y - poses[k, 1]) >= spacing
                                    for k in range(i))
        if not free(float(poses[i, 0]), float(poses[i, 1])):
            poses[i, 0], poses[i, 1] = draw(free)
    out = []
    for t in tasks:
        if not ok(t.x, t.y):
            x, y = draw(ok)
            t = t._replace(x=x, y=y)
        out.append(t)
    return poses, tuple(out)
