"""The per-robot state of the physics backend: mode, leg, recovery, drive and read caches
(no PyBullet calls here: the body is a PyBullet id the backend reads and commands)."""

from __future__ import annotations

import math

from mrta.motion.base import Task
from mrta.motion.physics import diffbot, profiles
from mrta.motion.physics import recovery as rec
from mrta.motion.physics.controller import ControllerGains

IDLE, WAIT, DRIVE, DEAD = 0, 1, 2, 3  # a robot's mode: no task, at rest until wait_until, driving, failed
TIME_EPS = 1e-9  # s: times closer than this are the same time


class Bot:
    """Mutable per-robot state (pose is always measured from PyBullet)."""

    __slots__ = ("body", "queue", "mode", "turning", "factor", "wait_until", "pending",
                 "best", "best_t", "disabled", "cmd", "last", "tx", "ty", "t_arrival", "state",
                 "profiled", "path", "wp", "rest", "disturbed", "omega", "stale", "tracking",
                 "recoveries", "phases", "phase", "phase_until", "held", "model", "joints",
                 "drive_joints", "gains", "inv_speed", "inv_turn", "js", "js_at", "placed",
                 "flat_cell", "geom", "ox", "oy", "pose", "pose_at", "stateful")

    def __init__(self, body: int, state: profiles.BodyState, profiled: bool,
                 model: diffbot.RobotModel) -> None:
        self.body = body
        self.model = model  # what the controller believes (the URDF's geometry)
        self.geom = model.geometry
        self.ox, self.oy = model.com_offset[0], model.com_offset[1]  # m: base CoM off the axle
        self.joints = list(model.wheel_joints)  # (left, right): the encoders
        self.drive_joints = list(model.drive_joints or model.wheel_joints)
        self.gains = ControllerGains()  # the robot's nominal speed and turn rate (reset)
        self.inv_speed = self.inv_turn = 1.0  # 1 / gains.speed (s/m), 1 / gains.turn_rate (s/rad)
        self.state = state  # physical profile: torque limits, axle height, battery
        self.stateful = state.drive.stateful  # its drivetrain's state changes with time
        self.profiled = profiled  # physical team: the body makes it slow, never its factor
        self.queue: list[Task] = []
        self.mode = IDLE
        self.turning = True
        self.factor = 1.0
        self.wait_until = 0.0  # s: at rest until then (dwell end or assignment time)
        self.pending = False  # a dwell is under way; its task completes at wait_until
        self.best = math.inf  # best nominal progress measure of this leg, s
        self.best_t = 0.0  # when it was reached, s
        self.disabled = False
        self.cmd = [0.0, 0.0]  # reused wheel-speed list, rad/s
        self.last = (math.nan, math.nan)  # last wheel speeds sent, rad/s
        self.tx = self.ty = 0.0  # current waypoint (the target on a straight leg), m
        self.t_arrival = 0.0
        self.path: tuple[tuple[float, float], ...] = ()  # waypoints of the leg, m
        self.wp = 0  # index of the current waypoint in path
        self.rest = 0.0  # nominal drive time (s) of the path after the current waypoint
        self.disturbed = False  # a fault moved the body: the detectors always watch it
        self.omega = (0.0, 0.0)  # wheel speeds measured at the last drive update, rad/s
        self.stale = False  # the torque limits of the last command changed: re-send
        self.tracking = False  # both wheels were within TRACK_EPS of the command last read
        self.recoveries = 0  # recoveries on the leg under way
        self.phases: list[tuple[int, float, float, float]] = []  # recovery phases still to run
        self.phase = rec.NONE  # recovery phase under way
        self.phase_until = 0.0  # s: its end
        self.held = False  # believes it has arrived, is not there, has no fix: stands
        # wheel joint states (left, right angle rad; speed rad/s; applied torque N m) read
        # at physics step js_at (-1: none): one read per step serves every user
        self.js = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        self.js_at = -1
        # (x, y, cos yaw, sin yaw) of the axle at the last contact update (None: none yet);
        # the surfaces under a robot that has not moved at all are the same
        self.placed: tuple[float, float, float, float] | None = None
        # (row, column) of the raster cell of the ground the axle centre was in at the last
        # contact update, when that cell and its neighbours are one surface and the contacts
        # are set to it (None: otherwise): while the centre stays in it nothing can change
        self.flat_cell: tuple[int, int] | None = None
        # the axle pose (x m, y m, yaw rad) read at physics step pose_at (-1: none): the
        # body cannot move without a step, a placement or a fault, which clear it
        self.pose = (0.0, 0.0, 0.0)
        self.pose_at = -1
