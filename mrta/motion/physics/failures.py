"""Recovery and failure of the physics backend's robots: a robot without progress runs the
recovery phases of :mod:`~mrta.motion.physics.recovery` and re-plans; after its last
recovery, or at a hard fault, it fails: its tasks are lost, its body becomes an obstacle of
the planner (the driving robots re-plan around it); injected faults act on the bodies.
:class:`Recovering` is the base of :class:`~mrta.motion.physics.backend.PhysicsBackend`,
which sets the attributes it declares.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path

import pybullet as p

from mrta.config import ObstaclesConfig, RobotConfig
from mrta.motion.base import Event, Failure, Fault, WorldSpec
from mrta.motion.physics import diffbot, profiles
from mrta.motion.physics import recovery as rec
from mrta.motion.physics.bodies import BodyAccess
from mrta.motion.physics.bot import DEAD, DRIVE, TIME_EPS, Bot
from mrta.motion.physics.footprint import body_box
from mrta.motion.physics.waypoints import path_remaining, plan_leg
from mrta.world import Obstacle, PathPlanner

log = logging.getLogger(__name__)

RECOVERY_SENSING = 2.5  # m: robots this close are obstacles of the re-plan after a recovery


class Recovering(BodyAccess):
    """Recovery, failure and injected faults (see the module doc)."""

    robot: RobotConfig
    planner: PathPlanner | None
    recoveries: int
    failures_on: list[str]
    urdf: Path
    _urdfs: list[Path]
    _radius: float
    _world: WorldSpec | None
    _busy: int
    _driving: int

    def _start_recovery(self, i: int, bot: Bot, t: float) -> None:
        """No progress: start recovery number ``bot.recoveries + 1`` of this leg."""
        bot.recoveries += 1
        self.recoveries += 1
        bot.phases = rec.phase_plan(self.robot.recovery, bot.gains.turn_rate, bot.recoveries,
                                    bot.factor, i / len(self._bots))
        log.info("robot %d recovers at %.3f s (%d of %d on this leg)", i, t, bot.recoveries,
                 self.robot.recovery.max_recoveries)
        self._next_phase(bot, t)

    def _next_phase(self, bot: Bot, t: float) -> None:
        """Run the next recovery phase (open loop, timed), or end the recovery."""
        if not bot.phases:
            bot.phase = rec.NONE
            return
        bot.phase, duration, v, w = bot.phases.pop(0)
        bot.phase_until = t + duration
        left, right = rec.phase_wheels(v, w, bot.model.geometry, bot.factor)
        self._send(bot, left, right)

    def _recovery_step(self, i: int, bot: Bot, t: float,
                       pose: tuple[float, float, float]) -> None:
        """A control update of a recovering robot: next phase when due; after the last one
        re-plan the leg from the believed ``pose`` and restart the progress watch."""
        if t + TIME_EPS < bot.phase_until:
            return
        self._next_phase(bot, t)
        if bot.phase == rec.NONE:
            self._send(bot, 0.0, 0.0)
            near = [self._body_obstacle(j) for j, other in enumerate(self._bots) if j != i and
                    math.dist(self._pose(j)[:2], pose[:2]) < RECOVERY_SENSING]
            self._replan(bot, pose, self._base_planner().with_obstacles(near) if near else None)
            bot.turning, bot.held = True, False
            bot.best, bot.best_t = math.inf, t

    def _replan(self, bot: Bot, pose: tuple[float, float, float],
                planner: PathPlanner | None = None) -> None:
        """Plan the rest of the leg under way from ``pose`` (the believed one), on
        ``planner`` (default: the episode's, with the failed robots' bodies)."""
        task = bot.queue[0]
        bot.path = plan_leg(planner or self.planner, pose, task.x, task.y)
        bot.wp = 0
        bot.tx, bot.ty = bot.path[0]
        bot.rest = path_remaining(bot.path, 0, 1.0 / bot.gains.speed)

    def _fail(self, i: int, t: float, reason: str, events: list[Event]) -> bool:
        bot = self._bots[i]
        lost = tuple(task.task_id for task in bot.queue)
        if bot.queue:
            self._busy -= 1
        bot.queue.clear()
        if bot.mode == DRIVE:
            self._driving -= 1
        bot.mode = DEAD
        bot.phase, bot.phases = rec.NONE, []
        self._send(bot, 0.0, 0.0)
        diffbot.allow_sleep(self._cid, bot.body, True)
        where = self._surfaces_under(bot)
        self.failures_on.append(where)
        log.info("robot %d failed at %.3f s (%s) on %s, %d tasks lost", i, t, reason, where, len(lost))
        events.append(Failure(t, i, reason, lost))
        if reason != "left_arena":
            self._add_body_obstacle(i)
        return True

    def _surfaces_under(self, bot: Bot) -> str:
        """The surfaces under a robot's wheels and caster, e.g. ``concrete`` or
        ``concrete+grass`` (the floor's name before the robot first touched ground)."""
        surfaces = self.ground.surfaces if self.ground is not None else (profiles.DEFAULT_FLOOR,)
        names = {surfaces[k].name for k in bot.state.contact if 0 <= k < len(surfaces)}
        return "+".join(sorted(names)) or surfaces[0].name

    def _body_obstacle(self, i: int) -> Obstacle:
        """Robot ``i``'s body as a box obstacle: its collision-shape box at its true pose."""
        x, y, yaw = self._pose(i)
        x0, x1, y0, y1 = body_box(str(self._urdfs[i] if self._urdfs else self.urdf))
        mx, my = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        c, s = math.cos(yaw), math.sin(yaw)
        return Obstacle("box", x + c * mx - s * my, y + s * mx + c * my, x1 - x0, y1 - y0, yaw,
                        0.3)

    def _base_planner(self) -> PathPlanner:
        """The episode's planner (an empty arena's, made on first use)."""
        if self.planner is None:
            assert self._world is not None
            inflate = self._radius + ObstaclesConfig().margin
            self.planner = PathPlanner((), self._world.arena_size, inflate)
        return self.planner

    def _add_body_obstacle(self, i: int) -> None:
        """The failed robot ``i``'s body (its collision-shape box, true pose) becomes an
        obstacle of the planner; driving robots re-plan around it (ORCA knows it already:
        a failed robot stands)."""
        self.planner = self._base_planner().with_obstacles((self._body_obstacle(i),))
        for j, bot in enumerate(self._bots):
            if bot.mode == DRIVE and bot.queue and bot.phase == rec.NONE:
                self._replan(bot, self._believed(j))

    def _inject(self, fault: Fault) -> None:
        """Apply an injected fault to the physics; the detectors find its effect."""
        bot = self._bots[fault.robot]
        if bot.mode == DEAD:
            return
        assert self._world is not None and self.model is not None
        cid = self._cid
        diffbot.allow_sleep(cid, bot.body, False)  # the fault acts on an awake body
        bot.disturbed = True
        bot.js_at = bot.pose_at = -1
        x, y, yaw = self._pose(fault.robot)
        if fault.kind == "disable":
            self._send(bot, 0.0, 0.0)
            bot.disabled = True
        elif fault.kind == "tip":
            pos, _ = p.getBasePositionAndOrientation(bot.body, physicsClientId=cid)
            orn = p.getQuaternionFromEuler((math.pi / 2, 0.0, yaw))
            p.resetBasePositionAndOrientation(bot.body, (pos[0], pos[1], 0.15), orn,
                                              physicsClientId=cid)
            bot.pose_at = -1
        elif fault.kind == "push_out":
            out = -(self.cfg.arena_margin + 2.0)
            self._place(bot, out, y, yaw)
        log.info("fault %s injected on robot %d at %.3f s", fault.kind, fault.robot, fault.time)
