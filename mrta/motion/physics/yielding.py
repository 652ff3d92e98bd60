"""Robots that yield: ORCA wheel commands for physics robots that have company.

Each control update, after the waypoint controller has decided every driving robot's wheel
speeds, :meth:`Yielding.apply` reads every body's measured position and velocity from
PyBullet, and for each driving robot with another robot within ``neighbor_dist`` m replaces
its command by the ORCA velocity (:mod:`mrta.motion.avoidance`) toward its current waypoint,
mapped to (v, omega) and then to wheel speeds under the same limits as the controller.
Robots alone keep the controller's command, so an uncrowded robot drives exactly as
without avoidance. ORCA runs every ``period`` s (0.1 s, a whole number of control updates;
IR-SIM's step) and only while some robot is crowded; the commands it set are held between
its updates.

Robots that stand (idle, dwelling, failed: the ``standing`` mask of :meth:`Yielding.apply`)
are static obstacles for ORCA, so a mover takes the whole avoidance; arena walls are ORCA
obstacles when the physics builds them. Positions and velocities are both the base's
centre of mass (what PyBullet reports; on the diffbot it is the centre of the collision
box, 0.05 m ahead of the axle, so the agent's circle covers the body more tightly than one
around the axle would: every corner lies within 0.24 m of it against 0.27 m of the axle).

A target occupied by another robot's body (one standing, dwelling or failed within two agent
radii of it, never one driving past) cannot be reached within the arrival tolerance while
the robots are kept apart: the backend (:func:`target_occupied`) then lets the leg end
within two agent radii plus the arrival tolerance of the target (0.6 + 0.15 = 0.75 m with
the defaults; the robot observes from beside the occupant) instead of stalling.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import pybullet as p

from mrta.motion.avoidance import OrcaAvoidance, OrcaParams, omni_to_diff
from mrta.motion.physics.controller import ControllerGains, DriveGeometry, unicycle_to_wheels
from mrta.world.obstacles import Obstacle

Command = tuple[float, float]
MARGIN = 0.05  # m: ORCA's safety margin beyond the footprint radius


class Yielding:
    """ORCA for the ``bodies`` of one PyBullet client ``cid``.

    control_dt: s between control updates; radius: robot footprint radius, m (ORCA adds
    ``margin`` m); obstacles: static obstacles ORCA keeps clear of; walls: the arena
    walls (when built).
    """

    def __init__(self, cid: int, bodies: Sequence[int], com_offset: tuple[float, float],
                 gains: ControllerGains, geom: DriveGeometry, control_dt: float,
                 radius: float, obstacles: Sequence[Obstacle] = (), margin: float = MARGIN,
                 period: float = 0.1, walls: Sequence[Obstacle] = ()) -> None:
        self.cid = cid
        self.bodies = list(bodies)
        self.ox, self.oy = com_offset
        self.gains, self.geom = gains, geom
        params = OrcaParams(radius=radius + margin)
        self.every = max(1, round(period / control_dt))  # control updates per ORCA update
        self._tick = self.every - 1  # the first update runs ORCA
        self._held: dict[int, Command] = {}  # ORCA's commands, held between its updates
        self.orca = OrcaAvoidance(len(self.bodies), gains.speed, control_dt * self.every,
                                  obstacles, params, walls)
        self.params = params
        self.engaged = [False] * len(self.bodies)  # per robot: ORCA drove it last update
        self.xy: list[tuple[float, float]] = []  # positions at the last update, m
        self.updates = 0  # ORCA steps taken (for benchmarks)

    def apply(self, commands: dict[int, Command], targets: dict[int, tuple[float, float, float]],
              standing: Sequence[bool] | None = None,
              poses: Sequence[tuple[float, float, float] | None] | None = None,
              ) -> tuple[dict[int, Command], list[int]]:
        """Replace the commands of crowded driving robots.

        commands: controller wheel speeds (rad/s) per driving robot; targets: per driving
        robot its current waypoint (x, y) m and factor f (speed limits divided by f);
        standing: per robot, True when it stands (idle, dwelling, failed): an obstacle;
        poses: per robot its base's centre of mass (x, y) m and yaw rad as already read
        from PyBullet at this step, or None (read here).
        Returns the (possibly replaced) commands and the robots that just left ORCA (their
        caller may re-plan from where ORCA put them).
        """
        self._tick += 1
        if self._tick < self.every:  # between ORCA updates: hold its commands
            if not self._held:
                return commands, []
            out = dict(commands)
            for i, cmd in self._held.items():
                if i in out:
                    out[i] = cmd
            return out, []
        self._tick = 0
        cid, get_pose, get_vel = self.cid, p.getBasePositionAndOrientation, p.getBaseVelocity
        known = poses if poses is not None else [None] * len(self.bodies)
        com: list[tuple[float, float, float]] = []
        for body, pose in zip(self.bodies, known):  # the base's centre of mass: ORCA's point
            if pose is None:
                pos, (qx, qy, qz, qw) = get_pose(body, cid)
                yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
                pose = (pos[0], pos[1], yaw)
            com.append(pose)
        xy = [(x, y) for x, y, _ in com]
        self.xy = xy
        active = [i in commands for i in range(len(self.bodies))]
        crowded = self.orca.crowded(xy, active)
        left_orca = [i for i, was in enumerate(self.engaged) if was and not crowded[i]]
        self.engaged = crowded
        self._held = {}
        if not any(crowded):
            return commands, left_orca
        g = self.gains
        vel, pref = [], []
        for i, body in enumerate(self.bodies):
            lin, _ = get_vel(body, cid)
            vel.append((lin[0], lin[1]))  # the centre of mass's, as the position
            if i in targets:
                tx, ty, f = targets[i]
                dx, dy = tx - xy[i][0], ty - xy[i][1]
                d = math.hypot(dx, dy)
                frac = min(1.0, max(g.min_speed_fraction, d / g.slow_radius))
                v = g.speed / f * frac / d if d > 1e-9 else 0.0
                pref.append((dx * v, dy * v))
            else:
                pref.append((0.0, 0.0))
        new = self.orca.velocities(xy, vel, pref, standing)
        self.updates += 1
        out = dict(commands)
        for i, is_crowded in enumerate(crowded):
            if not is_crowded:
                continue
            f = targets[i][2]
            v, w = omni_to_diff(new[i][0], new[i][1], com[i][2], g.turn_rate / f,
                                self.params.guarantee_time, self.params.min_speed)
            out[i] = unicycle_to_wheels(min(v, g.speed / f), w, self.geom,
                                        self.geom.max_wheel_speed / f)
            self._held[i] = out[i]
        return out, left_orca

    def skip(self) -> None:
        """:meth:`apply` of an update that neither runs an ORCA step (not :attr:`due`) nor
        holds commands (not :attr:`holding`): it would return the commands unchanged and
        release no robot; only the schedule advances."""
        self._tick += 1

    @property
    def holding(self) -> bool:
        """True while ORCA's commands of its last step are held (some robot was crowded)."""
        return bool(self._held)

    @property
    def due(self) -> bool:
        """True when the next :meth:`apply` runs an ORCA step (the only one that uses its
        ``standing`` mask; the others hold the commands of the last step)."""
        return self._tick + 1 >= self.every

    @property
    def reach(self) -> float:
        """m: two agent radii, the distance at which ORCA keeps two robot centres."""
        return 2.0 * self.params.radius


def target_occupied(robot: int, tx: float, ty: float, standing: Sequence[tuple[int, float, float]],
                    reach: float) -> bool:
    """True when a robot other than ``robot`` in ``standing`` (index, x m, y m: the robots
    that stand, dwell or failed) is within ``reach`` m of the target (tx, ty)."""
    r2 = reach * reach
    return any(j != robot and (x - tx) ** 2 + (y - ty) ** 2 < r2 for j, x, y in standing)
