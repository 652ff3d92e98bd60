"""PyBullet motion backend: diff-drive robots execute their task lists in rigid-body physics.

Semantics mirror :class:`mrta.motion.kinematic.KinematicBackend`: a task completes at
(physics time of arrival within ``arrival_tolerance``) + dwell * factor; a failed robot's
unfinished tasks come back in the :class:`Failure` and the robot is dead afterwards.
Poor performers are slow in the physics: every speed limit is divided by the per-task
factor. Time advances in fixed steps of ``physics.dt`` s with ``physics.solver_iterations``
(``physics.profile_dt`` and ``profile_solver_iterations`` for a team with physical profiles:
torque- and traction-limited driving needs finer steps) with a controller update every
``control_every`` steps; when no robot has a task, or every busy robot dwells and every
robot is at rest, time jumps without stepping. Robots at rest sleep (PyBullet
deactivation: almost free per step); a worker's world is reused across episodes of the
same team size, arena and profiles (robots re-placed, not reloaded).

Failure detectors (run at every control update): stall (no nominal progress toward the
target for ``stall_time`` s: first a recovery, :mod:`~mrta.motion.physics.recovery`; after
``robot.recovery.max_recoveries`` of them on one leg the robot fails), tipped (tilt beyond
``tip_angle`` rad), left the arena (beyond ``arena_margin`` m): hard faults, at once.
Injected faults act on the physics and are found by the detectors: ``disable`` locks the
wheels (-> stalls, recoveries that cannot help, failure), ``tip`` lays the robot on its
side, ``push_out`` moves it outside the arena. A failed robot's body stays where it
stopped: an obstacle for the planner (every later leg is planned around it) and for ORCA.

Localization (``robot.localization``, :mod:`~mrta.motion.physics.odometry`): the controller,
the planner and the robot's own estimates use the believed pose (the true pose with
``ground_truth``); the detectors and the completion of a task use the true pose: a task
completes only when the robot believes it has arrived *and* its true position is within the
acceptance radius plus ``robot.odometry.arrival_check`` of the target.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import math
import zlib
from pathlib import Path

import numpy as np
import pybullet as p

from mrta.config import PhysicsConfig, RobotConfig
from mrta.estimator import path_time, remaining_leg_time
from mrta.motion.avoidance import arena_walls
from mrta.motion.base import Completion, Event, Failure, Fault, Task, WorldSpec, check_index
from mrta.motion.physics import client, diffbot, profiles, urdf_model
from mrta.motion.physics import recovery as rec
from mrta.motion.physics.bodies import COMMAND_EPS, FORCE_EPS, TRACK_EPS
from mrta.motion.physics.bot import DEAD, DRIVE, IDLE, TIME_EPS, WAIT, Bot
from mrta.motion.physics.controller import ControllerGains, control, reads_yaw_rate
from mrta.motion.physics.failures import Recovering
from mrta.motion.physics.obstacles import build_obstacles
from mrta.motion.physics.odometry import Odometry
from mrta.motion.physics.waypoints import path_remaining
from mrta.motion.physics.yielding import MARGIN, Yielding, target_occupied
from mrta.rng import generator
from mrta.robots import RobotSpec
from mrta.world import PathPlanner
from mrta.world.surfaces import CELL, Ground

log = logging.getLogger(__name__)

FAULT_KINDS = ("disable", "tip", "push_out")
PROGRESS_EPS = 0.05  # s of nominal time that count as progress for the stall detector
REST_SPEED = 2e-3  # m/s: a base slower than this (and REST_TURN) is at rest
REST_TURN = 1e-2  # rad/s


class PhysicsBackend(Recovering):
    """:class:`~mrta.motion.base.MotionBackend` on one private PyBullet client.

    physics: the PyBullet settings; arena_walls: build walls around the arena;
    root: directory a relative ``physics.urdf`` is resolved against (default: project root);
    robot_radius: footprint radius, m (``robot.radius``; ORCA's agent size);
    ground: the floor and surface zones (None: the default floor everywhere); robot: the
    robot settings (localization, odometry, recovery; default: ground truth, default
    recovery); seed: the experiment seed (odometry noise, with the initial poses);
    robots: per robot its URDF, wheels and nominal model (a mixed team, :mod:`mrta.robots`;
    empty: every robot is ``robot.urdf`` or ``physics.urdf``).
    Raises FileNotFoundError when the URDF is missing.
    """

    name = "physics"

    def __init__(self, physics: PhysicsConfig, arena_walls: bool = False,
                 root: Path | None = None, robot_radius: float = 0.25,
                 ground: Ground | None = None, robot: RobotConfig | None = None,
                 seed: int = 0, robots: tuple[RobotSpec, ...] = ()) -> None:
        self.cfg = physics
        self.ground = ground
        self.robot = robot or RobotConfig()
        self.seed = seed
        self.odometry: Odometry | None = None  # with robot.localization odometry(_fix)
        self.planner: PathPlanner | None = None  # the world's, plus failed robots' bodies
        self.recoveries = 0  # recoveries started this episode
        self.misses = 0  # believed arrivals where the robot was not there (odometry)
        self.failures_on: list[str] = []  # per failure this episode: the surfaces under the robot
        self._radius = robot_radius
        self.walls = arena_walls
        self.urdf = urdf_model.resolve(self.robot.urdf or physics.urdf, root)
        self.robots = robots
        self._urdfs = [urdf_model.resolve(s.urdf, root) for s in robots]
        self.time = 0.0
        self.steps = 0  # physics steps taken since reset (for benchmarks)
        self.dt = physics.dt  # s: physics.profile_dt for teams with physical profiles
        self.iterations = physics.solver_iterations  # profile_solver_iterations for those
        self._cid = client.connect(physics.gui)
        self._bots: list[Bot] = []
        self._world: WorldSpec | None = None
        self._faults: list[Fault] = []
        self._base = 0.0  # physics time = _base + _n * dt
        self._n = 0
        self._busy = 0  # alive robots with a non-empty task list
        self._driving = 0  # robots in DRIVE mode
        self.skipped = 0.0  # s of physics time skipped while nothing moved
        self._cos_tip = math.cos(physics.tip_angle)
        self.model: diffbot.RobotModel | None = None
        self.gains = ControllerGains()
        self._loaded: tuple | None = None  # (n_robots, arena m, profiles, obstacles) loaded
        self._states0: list[profiles.BodyState] = []  # per body, as loaded
        self.worlds_built = 0  # PyBullet worlds (re)loaded by reset (for tests, benchmarks)
        self._yielding: Yielding | None = None  # ORCA avoidance (physics.avoidance: orca)
        self._rest_unwatched = False  # resting robots' poses are not read (see reset)
        self._loop: tuple = ()  # the control loop's constants (reset)

    # -- life cycle -------------------------------------------------------------------
    def reset(self, world: WorldSpec) -> None:
        for f in world.faults:
            if f.kind not in FAULT_KINDS:
                raise ValueError(f"unknown fault kind {f.kind!r} (valid: {', '.join(FAULT_KINDS)})")
            if not 0 <= f.robot < world.n_robots:
                raise ValueError(f"fault on robot {f.robot}, but the world has {world.n_robots}")
        if world.ground is not None:  # this episode's layout (contacts are re-set below)
            self.ground = world.ground
        self.dt = self.cfg.profile_dt if world.profiles else self.cfg.dt
        self.iterations = (self.cfg.profile_solver_iterations if world.profiles
                           else self.cfg.solver_iterations)
        obstacles = world.world.obstacles if world.world is not None else ()
        bodies = tuple(None if pr is None else dataclasses.replace(pr, soc=None)
                       for pr in world.profiles)  # the initial charge is not the body
        key = (world.n_robots, world.arena_size, bodies, obstacles)
        if self._bots and self._loaded == key:
            self._reuse_world(world)
        else:
            self._build_world(world)
            self._loaded = key
        self._world = world
        m = world.motion
        self.gains = ControllerGains(speed=m.speed, turn_rate=m.turn_rate)
        assert self.model is not None or not self._bots
        for i, bot in enumerate(self._bots):
            mi = world.motion_of(i)
            bot.gains = self.gains if mi == m else ControllerGains(speed=mi.speed,
                                                                   turn_rate=mi.turn_rate)
            bot.inv_speed, bot.inv_turn = 1.0 / bot.gains.speed, 1.0 / bot.gains.turn_rate
            assert bot.model is not None
            g = bot.model.geometry
            if mi.speed / g.wheel_radius > g.max_wheel_speed and (i == 0 or world.robot_motion):
                log.warning("robot %d: nominal speed %.2f m/s exceeds the wheel limit %.2f m/s",
                            i, mi.speed, g.max_wheel_speed * g.wheel_radius)
        self._yielding = self._make_yielding(world)
        # nothing can move a robot standing still with its wheels at 0 when robots do not
        # touch each other: its pose is not read (detectors) until it drives or a fault hits it
        self._rest_unwatched = not self.cfg.robot_collisions and self._yielding is None
        self._faults = sorted(world.faults, key=lambda f: (f.time, f.robot))
        self.time = self._base = 0.0
        self._n = self.steps = self._busy = self._driving = 0
        self.skipped = 0.0
        self.recoveries = self.misses = 0
        self.failures_on = []
        self.planner = world.world.planner if world.world is not None else None
        self.odometry = self._make_odometry(world)
        yielding, cfg = self._yielding, self.cfg
        self._loop = (  # the control loop's constants for this episode (see _control)
            -cfg.arena_margin, world.arena_size + cfg.arena_margin, cfg.arrival_tolerance,
            self._cos_tip, cfg.stall_time, cfg.robot_collisions, self.robot.odometry.arrival_check,
            yielding.reach if yielding is not None else 2.0 * (self._radius + MARGIN),
            self.ground is not None and not self.ground.uniform)

    def _make_odometry(self, world: WorldSpec) -> Odometry | None:
        """Odometry for this episode (None with ground truth): every robot starts at its
        true pose; noise from the generator keyed by the seed and the initial poses."""
        mode = self.robot.localization
        if mode == "ground_truth" or self.model is None:
            return None
        key = zlib.crc32(np.ascontiguousarray(world.initial_poses, dtype=float).tobytes())
        g = self.model.geometry
        odo = Odometry(len(self._bots), mode, self.robot.odometry, g.wheel_radius,
                       g.axle_length, generator(self.seed, "odometry", key))
        for i in range(len(self._bots)):
            odo.start(i, self._pose(i), self._wheel_angles(i), 0.0)
        return odo

    def _build_world(self, world: WorldSpec) -> None:
        """Reset the PyBullet simulation and load the ground, walls and robots."""
        cfg, cid = self.cfg, self._cid
        client.build_static_world(cid, self.dt, self.iterations, world.arena_size,
                                  self.walls, cfg.gui)
        if world.world is not None:
            build_obstacles(cid, world.world.obstacles)
        self._bots = []
        self.model = None
        believed_models: dict[Path, diffbot.RobotModel] = {}
        for i, (x, y, yaw) in enumerate(np.asarray(world.initial_poses, dtype=float)):
            prof = world.profiles[i] if i < len(world.profiles) else None
            urdf = self._urdfs[i] if self._urdfs else self.urdf
            wheels = self.robots[i].wheels if self.robots else self.robot.wheels
            speed = world.motion_of(i).speed
            body = diffbot.load_robot(cid, profiles.body_urdf(urdf, prof))
            own = diffbot.inspect_robot(cid, body, wheels, speed, urdf.name)  # the body's true geometry
            believed = believed_models.get(urdf)
            if believed is None:  # what the controller believes: the URDF's radius
                radius = profiles.urdf_wheel_radius(urdf)
                believed = believed_models[urdf] = dataclasses.replace(
                    own, geometry=dataclasses.replace(own.geometry, wheel_radius=radius),
                    height=radius)
            if self.model is None:
                self.model = believed
            diffbot.set_collision_groups(cid, body, own, cfg.robot_collisions)
            drivetrain = urdf_model.scaled_drivetrain(cfg.drivetrain, own.geometry.max_wheel_speed,
                                                      own.max_torque)
            bot = Bot(body, profiles.apply_profile(cid, body, own, prof, own.height, drivetrain),
                       bool(world.profiles), believed)
            self._place(bot, float(x), float(y), float(yaw))
            self._set_contacts(bot, float(x), float(y), math.cos(yaw), math.sin(yaw))
            self._bots.append(bot)
            self._send(bot, 0.0, 0.0)
        self._states0 = [copy.deepcopy(bot.state) for bot in self._bots]
        self.worlds_built += 1

    def _reuse_world(self, world: WorldSpec) -> None:
        """Same team size, arena and profiles as the loaded world: put the loaded robots
        back at the new initial poses (standing still, wheels at rest, fresh batteries)
        instead of reloading."""
        cid = self._cid
        diffbot.restart_sleep_timers(cid, [bot.body for bot in self._bots])
        bots = []
        for i, (bot, state0, (x, y, yaw)) in enumerate(zip(
                self._bots, self._states0, np.asarray(world.initial_poses, dtype=float))):
            fresh = Bot(bot.body, copy.deepcopy(state0), bot.profiled, bot.model)
            prof = world.profiles[i] if i < len(world.profiles) else None
            if prof is not None and prof.soc is not None:
                fresh.state.drive.set_soc(prof.soc)
            self._place(fresh, float(x), float(y), float(yaw))
            fresh.state.contact = [-1, -1, -1]  # the body keeps the last episode's surfaces
            self._set_contacts(fresh, float(x), float(y), math.cos(yaw), math.sin(yaw))
            diffbot.reset_joints(cid, fresh.body, fresh.model)
            fresh.js_at = -1
            bots.append(fresh)
            self._send(fresh, 0.0, 0.0)
        self._bots = bots

    def close(self) -> None:
        client.disconnect(self._cid)
        self._bots = []
        self._loaded = None

    # -- commands ---------------------------------------------------------------------
    def assign(self, robot: int, task: Task, index: int) -> None:
        bot = self._bots[robot]
        if bot.mode == DEAD:
            raise ValueError(f"robot {robot} has failed and cannot take tasks")
        check_index(bot.queue, index)
        if not bot.queue:
            self._busy += 1
        bot.queue.insert(index, task)
        if bot.mode == IDLE:
            bot.mode, bot.wait_until, bot.pending = WAIT, self.time, False

    # -- simulation -------------------------------------------------------------------
    def advance_to(self, t: float) -> list[Event]:
        return self._advance(t, stop_when_idle=False)

    def run_until_idle(self, t_cap: float) -> list[Event]:
        if self.is_idle():
            return []
        return self._advance(t_cap, stop_when_idle=True)

    def _advance(self, t: float, stop_when_idle: bool) -> list[Event]:
        assert self._world is not None, "call reset(world) first"
        target = min(t, self._world.time_cap)
        events: list[Event] = []
        dt, every, cid = self.dt, self.cfg.control_every, self._cid
        step = p.stepSimulation
        limit = target + TIME_EPS
        while True:
            if not self._busy:
                if stop_when_idle:
                    self.time = max(self.time, self._base + self._n * dt)
                    return _sorted(events)
                nf = self._faults[0].time if self._faults else math.inf
                now = self._base + self._n * dt
                if nf > target:
                    self._jump(max(now, target))
                    break
                self._jump(max(now, nf))
                if self._control(events):
                    return self._stop(events)
                continue
            if self._base + (self._n + 1) * dt > limit:
                break
            if self._n % every == 0:
                if self._control(events):
                    return self._stop(events)
                if not self._driving and self._busy and self._skip_dwells(target):
                    continue
            # step up to the next control update or the target (nothing else can happen
            # in between; with no task left, one step, then the idle branch above)
            base, n, steps, busy = self._base, self._n, self.steps, self._busy
            while True:
                step(cid)
                n += 1
                steps += 1
                if not busy or n % every == 0 or base + (n + 1) * dt > limit:
                    break
            self._n, self.steps = n, steps
        self._finish_dwells(target, events)
        self.time = max(self.time, t)  # beyond world.time_cap the physics stays frozen
        return _sorted(events)

    def _skip_dwells(self, target: float) -> bool:
        """Nothing moves (every busy robot dwells, every robot at rest): move the clock
        to the next dwell end, fault or ``target`` without stepping. True if it jumped."""
        now = self._base + self._n * self.dt
        t_next = min(target, self._faults[0].time if self._faults else math.inf)
        for bot in self._bots:
            if bot.mode == WAIT and bot.queue and bot.wait_until < t_next:
                t_next = bot.wait_until
        if t_next - now < self.dt or not self._at_rest():
            return False
        self._base, self._n = t_next, 0
        self.skipped += t_next - now
        return True

    def _at_rest(self) -> bool:
        """Every alive robot's base slower than REST_SPEED m/s and REST_TURN rad/s."""
        cid, vel = self._cid, p.getBaseVelocity
        for bot in self._bots:
            if bot.mode == DEAD:
                continue
            (vx, vy, vz), (wx, wy, wz) = vel(bot.body, cid)
            if vx * vx + vy * vy + vz * vz > REST_SPEED ** 2 or \
                    wx * wx + wy * wy + wz * wz > REST_TURN ** 2:
                return False
        return True

    def _jump(self, t: float) -> None:
        """Move the clock to ``t`` s without stepping (every robot is at rest)."""
        self._base, self._n = t, 0
        for bot in self._bots:
            if bot.mode == WAIT and not bot.queue:
                bot.mode = IDLE

    def _stop(self, events: list[Event]) -> list[Event]:
        self.time = max(self.time, self._base + self._n * self.dt)
        return _sorted(events)

    def _finish_dwells(self, target: float, events: list[Event]) -> None:
        """Emit completions of dwells that end after the last step but by ``target``."""
        for i, bot in enumerate(self._bots):
            if bot.mode == WAIT and bot.pending and bot.wait_until <= target + TIME_EPS:
                self._complete(i, bot, events)

    def _complete(self, i: int, bot: Bot, events: list[Event]) -> None:
        task = bot.queue.pop(0)
        bot.pending = False
        if not bot.queue:
            self._busy -= 1
        events.append(Completion(bot.wait_until, i, task.task_id))

    def _control(self, events: list[Event]) -> bool:
        """One controller update at the current physics time; True if a robot failed.

        The hot loop of the backend: pose maths is inlined (see :func:`diffbot.axle_pose`
        and :func:`controller.nominal_progress`) and unchanged wheel commands are not re-sent.
        """
        t = self._base + self._n * self.dt
        while self._faults and self._faults[0].time <= t + TIME_EPS:
            self._inject(self._faults.pop(0))
        assert self._world is not None and self.model is not None
        cid, steps, odo, no_phase = self._cid, self.steps, self.odometry, rec.NONE
        lo, hi, tol, cos_tip, stall, collide, check, reach, zones = self._loop
        get_pose, atan2, cos, sin = p.getBasePositionAndOrientation, math.atan2, math.cos, math.sin
        get_vel, get_joints = p.getBaseVelocity, p.getJointStates
        failed = False
        yielding, unwatched = self._yielding, self._rest_unwatched
        # with avoidance the commands are decided after the loop, from each robot's base
        # centre of mass (x, y) m and yaw rad read here
        cmds: dict[int, tuple[float, float]] = {}
        aims: dict[int, tuple[float, float, float]] = {}
        # ORCA acts on this update only when it takes a step or holds the commands of its
        # last one (otherwise the controller's commands are sent as they are, at once)
        due = yielding is not None and yielding.due
        orca = due or (yielding is not None and yielding.holding)
        coms: list[tuple[float, float, float] | None] | None = \
            [None] * len(self._bots) if due else None
        for i, bot in enumerate(self._bots):
            mode = bot.mode
            if mode == DEAD:
                continue
            if unwatched and not bot.disturbed and (
                    mode == IDLE or (mode == WAIT and t + TIME_EPS < bot.wait_until)):
                if bot.stateful:  # at rest: nothing can move it
                    self._rest_drive(bot, t)
                continue
            gains, geom, ox, oy = bot.gains, bot.geom, bot.ox, bot.oy
            pos, (qx, qy, qz, qw) = get_pose(bot.body, cid)
            if 1.0 - 2.0 * (qx * qx + qy * qy) < cos_tip:
                failed = self._fail(i, t, "tipped", events)
                continue
            yaw = atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            if coms is not None:
                coms[i] = (pos[0], pos[1], yaw)
            c, s = cos(yaw), sin(yaw)
            x = pos[0] - c * ox + s * oy
            y = pos[1] - s * ox - c * oy
            if not (lo <= x <= hi and lo <= y <= hi):
                failed = self._fail(i, t, "left_arena", events)
                continue
            if zones:
                cell = bot.flat_cell  # still inside the one-surface cell: nothing changed
                if cell is None or not (x >= 0.0 and y >= 0.0 and int(y / CELL) == cell[0]
                                        and int(x / CELL) == cell[1]):
                    placed = (x, y, c, s)
                    if placed != bot.placed:
                        bot.placed = placed
                        self._set_contacts(bot, x, y, c, s)
            if bot.stateful:
                self._drive_law(bot, t, bot.state.drive)
            elif mode == DRIVE and not bot.tracking:  # (the early exits of _update_drive)
                drive = bot.state.drive
                knee, (left, right) = drive.knee, bot.last
                if not (-knee <= left <= knee and -knee <= right <= knee):
                    # _drive_law of a fixed supply, inlined: limits at the measured speeds;
                    # the command is re-sent below when they moved (it is driving)
                    if bot.js_at == steps:
                        wl, wr = bot.js[2], bot.js[3]
                    else:  # _read_joints, inlined (calls here and below: ~1.5 % slower paper bench)
                        (ql, wl, _, tl), (qr, wr, _, tr) = get_joints(bot.body, bot.joints, cid)
                        bot.js, bot.js_at = (ql, qr, wl, wr, tl, tr), steps
                    bot.omega = (wl, wr)
                    fl, fr = drive.pair_limits(wl, wr, left, right)
                    bot.tracking = -TRACK_EPS < wl - left < TRACK_EPS and \
                        -TRACK_EPS < wr - right < TRACK_EPS
                    forces = bot.state.forces
                    if abs(fl - forces[0]) > FORCE_EPS or abs(fr - forces[1]) > FORCE_EPS:
                        bot.stale = True
            if mode == WAIT:
                if t + TIME_EPS < bot.wait_until:
                    continue
                if bot.pending:
                    self._complete(i, bot, events)
                if not bot.queue:
                    bot.mode = IDLE
                    continue
                if odo is None:
                    ex, ey, eyaw = x, y, yaw
                else:
                    js = self._joint_states(bot)
                    ex, ey, eyaw = odo.advance(i, js[0], js[1], t, x, y, yaw)
                self._start_leg(i, bot, t, (ex, ey, eyaw))
            elif mode == IDLE:
                continue
            elif odo is None:
                ex, ey, eyaw = x, y, yaw
            elif bot.js_at == steps:
                js = bot.js
                ex, ey, eyaw = odo.advance(i, js[0], js[1], t, x, y, yaw)
            else:  # _read_joints, inlined
                (ql, wl, _, tl), (qr, wr, _, tr) = get_joints(bot.body, bot.joints, cid)
                bot.js, bot.js_at = (ql, qr, wl, wr, tl, tr), steps
                ex, ey, eyaw = odo.advance(i, ql, qr, t, x, y, yaw)
            if bot.phase != no_phase:
                self._recovery_step(i, bot, t, (ex, ey, eyaw))
                continue
            # the yaw rate (0 unless turning) is read only when the controller uses it
            spin = bot.turning
            measured = spin and reads_yaw_rate(ex, ey, eyaw, bot.tx, bot.ty, gains)
            wz = get_vel(bot.body, cid)[1][2] if measured else 0.0
            left, right, bot.turning, dist, err = control(
                ex, ey, eyaw, bot.tx, bot.ty, bot.turning, bot.factor, gains, geom, wz)
            if dist <= tol and bot.wp + 1 < len(bot.path):  # next waypoint
                bot.wp += 1
                bot.tx, bot.ty = bot.path[bot.wp]
                bot.rest = path_remaining(bot.path, bot.wp, bot.inv_speed)
                if spin and not measured:
                    wz, measured = get_vel(bot.body, cid)[1][2], True
                left, right, bot.turning, dist, err = control(
                    ex, ey, eyaw, bot.tx, bot.ty, bot.turning, bot.factor, gains, geom, wz)
            hold = False  # believed arrived but not there, no fix to correct it: stand
            if dist <= tol or (collide and bot.wp + 1 == len(bot.path) and dist <= reach + tol
                               and self._occupied(i, bot.tx, bot.ty, reach)):
                accept = tol if dist <= tol else reach + tol  # (> 0: arrival_tolerance > 0)
                if odo is None or math.hypot(bot.tx - x, bot.ty - y) <= accept + check:
                    bot.mode, bot.pending, bot.t_arrival = WAIT, True, t
                    bot.wait_until = t + bot.queue[0].dwell * bot.factor
                    self._send(bot, 0.0, 0.0)
                    self._driving -= 1
                    diffbot.allow_sleep(cid, bot.body, True)  # may sleep once at rest
                    continue
                self.misses += not bot.held
                if odo.fixes:  # a map match at the target: drive on from the fix
                    ex, ey, eyaw = odo.fix(i, (x, y, yaw), t)
                    if spin and not measured:
                        wz, measured = get_vel(bot.body, cid)[1][2], True
                    left, right, bot.turning, dist, err = control(
                        ex, ey, eyaw, bot.tx, bot.ty, True, bot.factor, gains, geom, wz)
                else:
                    left = right = 0.0
                    hold = bot.held = True
            prog = dist * bot.inv_speed + abs(err) * bot.inv_turn + bot.rest  # nominal_progress + path
            if hold:
                prog = bot.best  # standing where it believes the target is: no progress
            if prog < bot.best - PROGRESS_EPS:
                bot.best, bot.best_t = prog, t
            elif t - bot.best_t > stall:
                if bot.recoveries < self.robot.recovery.max_recoveries:
                    self._start_recovery(i, bot, t)
                    continue
                failed = self._fail(i, t, "stall", events)
                continue
            if orca and not hold:
                # ORCA steers in the true frame: the waypoint as the robot's estimate sees it
                cmds[i], aims[i] = (left, right), (bot.tx + x - ex, bot.ty + y - ey, bot.factor)
            elif not bot.disabled:
                last = bot.last
                if abs(left - last[0]) > COMMAND_EPS or abs(right - last[1]) > COMMAND_EPS:
                    self._send(bot, left, right)
                elif bot.stale:
                    self._send(bot, last[0], last[1])
        if orca:  # the standing robots matter only to an ORCA step
            assert yielding is not None
            standing = [b.mode != DRIVE for b in self._bots] if due else None
            self._yield(yielding, cmds, aims, standing, coms)
        elif yielding is not None:
            yielding.skip()
        return failed

    def _occupied(self, i: int, tx: float, ty: float, reach: float) -> bool:
        """Another robot stands (idle, waiting, dwelling, failed) within ``reach`` m of the
        target (tx, ty): true positions (the robot sees the occupant)."""
        standing = [(j, *self._pose(j)[:2]) for j, b in enumerate(self._bots)
                    if j != i and b.mode != DRIVE]
        return target_occupied(i, tx, ty, standing, reach)

    def _make_yielding(self, world: WorldSpec) -> Yielding | None:
        """ORCA for this episode's bodies when ``physics.avoidance`` is ``orca``."""
        if self.cfg.avoidance != "orca" or self.model is None:
            return None
        obstacles = world.world.obstacles if world.world is not None else ()
        radius = self._radius
        walls = arena_walls(world.arena_size, client.WALL_THICKNESS) if self.walls else ()
        return Yielding(self._cid, [b.body for b in self._bots], self.model.com_offset[:2],
                        self.gains, self.model.geometry, self.dt * self.cfg.control_every,
                        radius, obstacles, walls=walls)

    def _yield(self, yielding: Yielding, cmds: dict[int, tuple[float, float]],
               aims: dict[int, tuple[float, float, float]], standing: list[bool] | None,
               coms: list[tuple[float, float, float] | None] | None = None) -> None:
        """Send the wheel commands after ORCA (``standing`` robots are its obstacles;
        ``coms``: the centre-of-mass poses read this step, see :meth:`Yielding.apply`);
        re-plan the legs of robots it let go."""
        out, released = yielding.apply(cmds, aims, standing, coms)
        for i, (left, right) in out.items():
            bot = self._bots[i]
            if not bot.disabled:
                last = bot.last
                if abs(left - last[0]) > COMMAND_EPS or abs(right - last[1]) > COMMAND_EPS:
                    self._send(bot, left, right)
                elif bot.stale:
                    self._send(bot, last[0], last[1])
        if self.planner is None:
            return
        for i in released:
            bot = self._bots[i]
            if bot.mode == DRIVE and bot.queue and bot.phase == rec.NONE:
                self._replan(bot, self._believed(i))

    def _start_leg(self, i: int, bot: Bot, t: float, pose: tuple[float, float, float]) -> None:
        """Start the leg to the head of the task list from the believed ``pose``."""
        assert self._world is not None
        task = bot.queue[0]
        bot.mode, bot.turning, bot.pending = DRIVE, True, False
        self._driving += 1
        bot.factor = 1.0 if bot.profiled else float(self._world.factor_table[i, task.task_id])
        self._replan(bot, pose)
        bot.best, bot.best_t = math.inf, t
        bot.recoveries, bot.phases, bot.phase, bot.held = 0, [], rec.NONE, False
        diffbot.allow_sleep(self._cid, bot.body, False)  # awake while it drives
        if not bot.state.drive.stateful:  # (a stateful drive was updated this period)
            self._update_drive(bot, t)

    # -- queries ----------------------------------------------------------------------
    def pose_list(self) -> list[tuple[float, float, float]]:
        return [self._pose(i) for i in range(len(self._bots))]

    def poses(self) -> np.ndarray:
        return np.array(self.pose_list(), dtype=float).reshape(len(self._bots), 3)

    def positions(self) -> np.ndarray:
        return self.poses()[:, :2]

    def speed_samples(self) -> np.ndarray:
        """(n_robots, 3) forward speeds now, m/s: commanded (wheel commands with the
        believed wheel radius), wheels (measured joint velocities x the body's true wheel
        radius: the rim speed) and body (base velocity along the heading)."""
        assert self.model is not None or not self._bots
        out = np.zeros((len(self._bots), 3))
        for i, bot in enumerate(self._bots):
            r = bot.model.geometry.wheel_radius
            out[i, 0] = 0.5 * r * (bot.last[0] + bot.last[1])
            out[i, 1:] = diffbot.forward_speeds(self._cid, bot.body, bot.joints,
                                                bot.state.height, self._pose(i)[2])
        return out

    def nominal_remaining(self, robot: int) -> float:
        bot = self._bots[robot]
        if not bot.queue:
            return 0.0
        if bot.mode == WAIT and bot.pending:
            return max(0.0, bot.wait_until - self.time) / bot.factor
        assert self._world is not None
        task = bot.queue[0]
        x, y, yaw = self._believed(robot)
        if bot.mode == DRIVE and len(bot.path) > 1 and self._world.knows_map:
            return path_time(x, y, yaw, bot.path[bot.wp:], task.dwell, self._world.motion)[0]
        return remaining_leg_time(x, y, yaw, task.x, task.y, task.dwell, self._world.motion,
                                  self.cfg.arrival_tolerance)

    def is_idle(self) -> bool:
        return self._busy == 0

    def alive(self, robot: int) -> bool:
        """False once the robot has failed."""
        return self._bots[robot].mode != DEAD


def _sorted(events: list[Event]) -> list[Event]:
    if len(events) > 1:
        events.sort(key=lambda e: (e.time, isinstance(e, Failure), e.robot))
    return events
