"""Reads and commands of the physics backend's robot bodies: true and believed poses, wheel
joint states (cached per physics step), wheel-speed commands with the drivetrain's torque
limits, the drivetrain's state (battery, heating), the surfaces under the wheels and
placement. :class:`BodyAccess` is the base of
:class:`~mrta.motion.physics.backend.PhysicsBackend`, which sets the attributes it declares.
"""

from __future__ import annotations

import dataclasses

import pybullet as p

from mrta.config import PhysicsConfig
from mrta.motion.physics import diffbot, profiles
from mrta.motion.physics.bot import DRIVE, Bot
from mrta.motion.physics.motor import WheelDrive
from mrta.motion.physics.odometry import Odometry
from mrta.world.surfaces import Ground

COMMAND_EPS = 0.02  # rad/s (1 mm/s at the rim): smaller wheel-speed changes are not re-sent
FORCE_EPS = 1e-3  # N m: smaller changes of a wheel's torque limit are not re-sent
TRACK_EPS = 0.05  # rad/s: a wheel this close to its command is tracking it (the default
#                   motor's line moves by 1e-3 N m = FORCE_EPS over 0.05 rad/s)


class BodyAccess:
    """The bodies' reads and commands (see the module doc)."""

    cfg: PhysicsConfig
    ground: Ground | None
    odometry: Odometry | None
    model: diffbot.RobotModel | None
    steps: int
    _cid: int
    _bots: list[Bot]

    def _pose(self, robot: int) -> tuple[float, float, float]:
        """The true axle pose (x m, y m, yaw rad) of ``robot`` now, read from PyBullet once
        per physics step (see :attr:`Bot.pose_at`)."""
        bot = self._bots[robot]
        if bot.pose_at == self.steps:
            return bot.pose
        pos, orn = p.getBasePositionAndOrientation(bot.body, self._cid)
        x, y, yaw, _ = diffbot.axle_pose(pos, orn, bot.model.com_offset)
        bot.pose, bot.pose_at = (x, y, yaw), self.steps
        return bot.pose

    def _believed(self, i: int) -> tuple[float, float, float]:
        """The pose robot ``i`` believes it has (its odometry, or the true pose)."""
        if self.odometry is None:
            return self._pose(i)
        return self.odometry.pose[i]

    def _joint_states(self, bot: Bot) -> tuple[float, float, float, float, float, float]:
        """The wheels of ``bot`` now: (left, right) angles rad, (left, right) speeds rad/s,
        (left, right) applied torques N m; read from PyBullet once per physics step (the
        state cannot change without a step, a placement or a fault, which clear it)."""
        if bot.js_at != self.steps:
            return self._read_joints(bot)
        return bot.js

    def _read_joints(self, bot: Bot) -> tuple[float, float, float, float, float, float]:
        """Read the wheels of ``bot`` from PyBullet now into its cache (see
        :meth:`_joint_states`, which callers use unless they checked the cache)."""
        (ql, wl, _, tl), (qr, wr, _, tr) = p.getJointStates(bot.body, bot.joints, self._cid)
        bot.js, bot.js_at = (ql, qr, wl, wr, tl, tr), self.steps
        return bot.js

    def _wheel_angles(self, i: int) -> tuple[float, float]:
        """The wheel encoders of robot ``i``: (left, right) joint angles, rad."""
        js = self._joint_states(self._bots[i])
        return js[0], js[1]

    def _send(self, bot: Bot, left: float, right: float) -> None:
        """Command wheel speeds (rad/s) with the drivetrain's torque limits toward them."""
        if bot.disabled:
            left = right = 0.0
        cmd = bot.cmd
        cmd[0], cmd[1] = left, right
        drive, forces = bot.state.drive, bot.state.forces
        knee = drive.knee
        if -knee <= left <= knee and -knee <= right <= knee:  # the flat part of the line
            pl, pr = bot.last
            forces[0], forces[1] = drive.pair_flat_limits(pl, pr, left, right)
        else:  # the limit depends on the wheel's speed now
            if self.model is not None:
                js = self._joint_states(bot)
                bot.omega = (js[2], js[3])
            wl, wr = bot.omega
            forces[0], forces[1] = drive.pair_limits(wl, wr, left, right)
        bot.last = (left, right)
        bot.stale = bot.tracking = False
        if self.model is None:
            return
        fl, fr = forces[0], forces[1]
        if fl < 0.0 or fr < 0.0:  # the resistance beats the motor: that wheel is braked
            diffbot.drive(self._cid, bot.body, bot.drive_joints,
                          [left if fl >= 0.0 else 0.0, right if fr >= 0.0 else 0.0],
                          [fl if fl >= 0.0 else -fl, fr if fr >= 0.0 else -fr])
        else:
            diffbot.drive(self._cid, bot.body, bot.drive_joints, cmd, forces)

    def _update_drive(self, bot: Bot, t: float) -> None:
        """Measure the wheels, advance the drivetrain (battery, heating) to ``t`` s and mark
        the command stale when its torque limits moved by more than FORCE_EPS; a robot
        that is not driving gets them at once (its command does not change). A fixed-supply
        drive commanded below its knee speed has nothing to update (see :meth:`_send`), nor
        one whose wheels track an unchanged command (their limits were evaluated at it)."""
        drive = bot.state.drive
        if not drive.stateful:
            knee, (left, right) = drive.knee, bot.last
            if bot.tracking or (-knee <= left <= knee and -knee <= right <= knee):
                return
        self._drive_law(bot, t, drive)

    def _drive_law(self, bot: Bot, t: float, drive: WheelDrive) -> None:
        """:meth:`_update_drive` past its early exits (``drive`` is ``bot.state.drive``)."""
        js = self._joint_states(bot)
        wl, wr = js[2], js[3]
        bot.omega = (wl, wr)
        last = bot.last
        if drive.stateful:
            left, right = drive.update(bot.omega, (js[4], js[5]), last, t)
        else:
            left, right = drive.pair_limits(wl, wr, last[0], last[1])
            bot.tracking = -TRACK_EPS < wl - last[0] < TRACK_EPS and \
                -TRACK_EPS < wr - last[1] < TRACK_EPS
        forces = bot.state.forces
        if abs(left - forces[0]) > FORCE_EPS or abs(right - forces[1]) > FORCE_EPS:
            bot.stale = True
            if bot.mode != DRIVE and not bot.disabled:
                self._send(bot, bot.last[0], bot.last[1])

    def _rest_drive(self, bot: Bot, t: float) -> None:
        """A robot at rest, not watched: its drivetrain advances at zero wheel speed and
        torque (the battery feeds the electronics, the motor cools)."""
        bot.omega = (0.0, 0.0)
        left, right = bot.state.drive.update(bot.omega, (0.0, 0.0), bot.last, t)
        forces = bot.state.forces
        if (abs(left - forces[0]) > FORCE_EPS or abs(right - forces[1]) > FORCE_EPS) \
                and not bot.disabled:
            self._send(bot, bot.last[0], bot.last[1])

    def _set_contacts(self, bot: Bot, x: float, y: float, c: float, s: float) -> None:
        """Contact coefficients for the surfaces under the wheels and the caster of a robot
        whose axle centre is at (x, y) m heading (cos, sin) = (c, s)."""
        model = bot.model
        ground = self.ground
        half = 0.5 * model.geometry.axle_length
        cell = None
        if ground is None or ground.uniform:
            under = (0, 0, 0)
        else:
            cell = ground.flat_cell(x, y, half, model.caster[1])
            under = ground.points(x, y, c, s, half, model.caster[1]) if cell is None else \
                (cell[2], cell[2], cell[2])
        contact = bot.state.contact
        if under[0] != contact[0] or under[1] != contact[1] or under[2] != contact[2]:
            # the load changed: re-evaluate the limits (a command below the knee speed has
            # a limit that does not depend on the wheel speed: re-sent even if unchanged)
            bot.tracking = False
            bot.stale = True
            surfaces = ground.surfaces if ground is not None else (profiles.DEFAULT_FLOOR,)
            profiles.set_contacts(self._cid, bot.body, model, bot.state, surfaces, under,
                                  self.cfg.drivetrain.caster_c_rr)
        # in a one-surface cell whose surface the contacts have (a link without contact
        # keeps -1), every pose with the centre in the cell needs no update
        bot.flat_cell = None if cell is None or tuple(contact) != under else (cell[0], cell[1])

    def _place(self, bot: Bot, x: float, y: float, yaw: float) -> None:
        """Put a robot's axle centre at (x, y) m, heading yaw rad, on its own wheels."""
        model = dataclasses.replace(bot.model, height=bot.state.height)
        diffbot.place_robot(self._cid, bot.body, model, x, y, yaw)
        bot.js_at, bot.pose_at, bot.placed, bot.flat_cell = -1, -1, None, None
