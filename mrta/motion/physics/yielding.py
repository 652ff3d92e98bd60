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

A target occupied by another robot's body (one standing, dwelling or dead within two agent
radii of it) cannot be reached within the arrival tolerance while ORCA keeps the robots
apart: :meth:`Yielding.occupied` then counts the leg as arrived within two agent radii plus
the tolerance (the robot observes from beside the occupant) instead of stalling.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import pybullet as p

from mrta.motion.avoidance import OrcaAvoidance, OrcaParams, omni_to_diff
from mrta.motion.physics.controller import ControllerGains, DriveGeometry, unicycle_to_wheels
from mrta.world.obstacles import Obstacle

Command = tuple[float, float]


class Yielding:
    """ORCA for the ``bodies`` of one PyBullet client ``cid``.

    control_dt: s between control updates; radius: robot footprint radius, m (ORCA adds
    ``margin`` m); obstacles: static obstacles ORCA keeps clear of.
    """

    def __init__(self, cid: int, bodies: Sequence[int], com_offset: tuple[float, float],
                 gains: ControllerGains, geom: DriveGeometry, control_dt: float,
                 radius: float, obstacles: Sequence[Obstacle] = (), margin: float = 0.05,
                 period: float = 0.1) -> None:
        self.cid = cid
        self.bodies = list(bodies)
        self.ox, self.oy = com_offset
        self.gains, self.geom = gains, geom
        params = OrcaParams(radius=radius + margin)
        self.every = max(1, round(period / control_dt))  # control updates per ORCA update
        self._tick = self.every - 1  # the first update runs ORCA
        self._held: dict[int, Command] = {}  # ORCA's commands, held between its updates
        self.orca = OrcaAvoidance(len(self.bodies), gains.speed, control_dt * self.every,
                                  obstacles, params)
        self.params = params
        self.engaged = [False] * len(self.bodies)  # per robot: ORCA drove it last update
        self.xy: list[tuple[float, float]] = []  # positions at the last update, m
        self.updates = 0  # ORCA steps taken (for benchmarks)

    def apply(self, commands: dict[int, Command], targets: dict[int, tuple[float, float, float]]
              ) -> tuple[dict[int, Command], list[int]]:
        """Replace the commands of crowded driving robots.

        commands: controller wheel speeds (rad/s) per driving robot; targets: per driving
        robot its current waypoint (x, y) m and factor f (speed limits divided by f).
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
        poses: list[tuple[float, float, float]] = []
        for body in self.bodies:
            pos, (qx, qy, qz, qw) = get_pose(body, physicsClientId=cid)
            yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            c, s = math.cos(yaw), math.sin(yaw)
            poses.append((pos[0] - c * self.ox + s * self.oy, pos[1] - s * self.ox - c * self.oy,
                          yaw))
        xy = [(x, y) for x, y, _ in poses]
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
            lin, _ = get_vel(body, physicsClientId=cid)
            vel.append((lin[0], lin[1]))
            if i in targets:
                tx, ty, f = targets[i]
                dx, dy = tx - xy[i][0], ty - xy[i][1]
                d = math.hypot(dx, dy)
                frac = min(1.0, max(g.min_speed_fraction, d / g.slow_radius))
                v = g.speed / f * frac / d if d > 1e-9 else 0.0
                pref.append((dx * v, dy * v))
            else:
                pref.append((0.0, 0.0))
        new = self.orca.velocities(xy, vel, pref)
        self.updates += 1
        out = dict(commands)
        for i, is_crowded in enumerate(crowded):
            if not is_crowded:
                continue
            f = targets[i][2]
            v, w = omni_to_diff(new[i][0], new[i][1], poses[i][2], g.turn_rate / f,
                                self.params.guarantee_time, self.params.min_speed)
            out[i] = unicycle_to_wheels(min(v, g.speed / f), w, self.geom,
                                        self.geom.max_wheel_speed / f)
            self._held[i] = out[i]
        return out, left_orca

    def occupied(self, robot: int, tx: float, ty: float, dist: float, tol: float) -> bool:
        """True when ``robot``, ``dist`` m from its final target (tx, ty), is within two
        agent radii plus ``tol`` of it and another robot stands within two agent radii of
        the target (positions of the last update)."""
        reach = 2.0 * self.params.radius
        if dist > reach + tol or not self.xy:
            return False
        r2 = reach * reach
        for j, (x, y) in enumerate(self.xy):
            if j != robot and (x - tx) ** 2 + (y - ty) ** 2 < r2:
                return True
        return False
