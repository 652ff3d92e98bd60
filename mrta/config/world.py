"""Config sections of the world and the robots: team, arena (obstacles, surfaces), robot
(odometry, recovery) and tasks."""

from __future__ import annotations

from dataclasses import dataclass, field

from mrta.config.fields import (
    _f,
)
from mrta.names import (
    DEGRADATION_KINDS,
    LAYOUT_MODES,
    LOCALIZATION_MODES,
    OBSTACLE_KINDS,
    SURFACE_KINDS,
    ZONE_KINDS,
)


@dataclass(frozen=True)
class DegradationConfig:
    """One change of a robot's mean factor over episode time (s), applied in order of
    ``start``: ``step`` jumps to ``to`` at ``start``; ``ramp`` goes linearly from the
    factor at ``start`` to ``to`` at ``end``; ``recovery`` returns the same way (a step
    when ``end`` <= ``start``) to the robot's drawn factor f_i."""

    robot: int = _f(0, lo=0, doc="index of the robot whose factor changes")
    kind: str = _f("step", choices=DEGRADATION_KINDS, doc="shape of the change: step, ramp or recovery")
    start: float = _f(0.0, lo=0.0, doc="when the change begins (episode time), s")
    end: float = _f(0.0, lo=0.0, doc="end of a ramp or recovery (episode time), s")
    to: float = _f(1.0, lo=0.0, lo_open=True, doc="factor reached (step, ramp)")


@dataclass(frozen=True)
class PhaseModelConfig:
    """A robot whose true time is a phase model (kinematic backend, factor robots): each
    phase of a leg takes its nominal time x that phase's factor (x the robot's per-task
    factor), so its actual leg time is factor x (drive x drive time + turn x turn time +
    dwell x dwell time)."""

    robot: int = _f(0, lo=0, doc="robot index")
    drive: float = _f(1.0, lo=0.0, lo_open=True, doc="factor on the nominal driving time")
    turn: float = _f(1.0, lo=0.0, lo_open=True, doc="factor on the nominal turning time")
    dwell: float = _f(1.0, lo=0.0, lo_open=True, doc="factor on the nominal dwell time")


@dataclass(frozen=True)
class WheelsConfig:
    """The URDF's drive wheels and the limits it may lack (docs/robots.md). Empty lists:
    the revolute joints whose names contain ``left`` / ``right``."""

    left: list[str] = _f([], doc="joint names of the left drive wheels (two or more: "
                         "skid-steer); empty: found by name")
    right: list[str] = _f([], doc="joint names of the right drive wheels; empty: found by name")
    max_speed: float | None = _f(None, lo=0.0, lo_open=True,
                                 doc="wheel speed limit (null: the URDF's, else 1.5 x speed / "
                                 "wheel radius), rad/s")
    max_torque: float | None = _f(None, lo=0.0, lo_open=True,
                                  doc="wheel torque (current) limit (null: the URDF's effort, "
                                  "else the traction limit on the default floor), N m")


@dataclass(frozen=True)
class RobotGroup:
    """One group of a mixed team (``team.robots``): ``count`` robots of one URDF, each
    bidding with its own nominal model (null fields: the ``robot`` section's)."""

    urdf: str | None = _f(None, doc="robot model (as robot.urdf); null: robot.urdf")
    count: int = _f(1, lo=1, doc="robots of this group")
    speed: float | None = _f(None, lo=0.0, lo_open=True, doc="nominal speed (null: robot.speed), m/s")
    turn_rate: float | None = _f(None, lo=0.0, lo_open=True,
                                 doc="nominal turn-in-place rate (null: robot.turn_rate), rad/s")
    wheels: WheelsConfig = field(default_factory=WheelsConfig)


@dataclass(frozen=True)
class TeamConfig:
    """Team: size and how poor performers are drawn (f_i ~ N(mu, factor_sigma))."""

    n_robots: int = _f(6, lo=1, doc="robots on the team")
    factor_sigma: float = _f(0.1, lo=0.0, doc="std of a poor performer's mean factor f_i")
    task_factor_sigma: float = _f(0.1, lo=0.0, doc="std of the per-task factor around f_i")
    min_factor: float = _f(0.1, lo=0.0, lo_open=True, doc="lower clip of any drawn factor")
    degradation: list[DegradationConfig] = _f([], doc="factor schedules (kinematic backend)")
    phase_models: list[PhaseModelConfig] = _f([], doc="robots whose true time is a phase "
                                              "model (kinematic backend)")
    robots: list[RobotGroup] = _f([], doc="mixed team: groups of robots in id order, counts "
                                  "summing to n_robots; empty: n_robots robots of the robot section")


@dataclass(frozen=True)
class ObstacleShape:
    """One listed obstacle: a box (``length`` x ``width`` m, rotated by ``yaw`` rad) or a
    cylinder (``radius`` m), centred at (``x``, ``y``) m, ``height`` m tall."""

    kind: str = _f("box", choices=OBSTACLE_KINDS, doc="box (length x width, yawed) or cylinder (radius)")
    x: float = _f(0.0, doc="centre x, m")
    y: float = _f(0.0, doc="centre y, m")
    length: float = _f(1.0, lo=0.0, lo_open=True, doc="box: extent along its yawed x axis, m")
    width: float = _f(1.0, lo=0.0, lo_open=True, doc="box: extent along its yawed y axis, m")
    radius: float = _f(0.5, lo=0.0, lo_open=True, doc="cylinder: radius, m")
    yaw: float = _f(0.0, doc="box: rotation about z, rad")
    height: float = _f(0.5, lo=0.0, lo_open=True, doc="height (drawing and physics only), m")


@dataclass(frozen=True)
class ObstaclesConfig:
    """Static obstacles: listed ``shapes`` plus, with ``density`` > 0, boxes and cylinders
    generated from the experiment seed (one map per experiment)."""

    shapes: list[ObstacleShape] = _f([], doc="listed obstacles")
    density: float = _f(0.0, lo=0.0, hi=0.4, doc="generated: fraction of the arena area covered")
    size_min: float = _f(0.5, lo=0.0, lo_open=True, doc="generated: smallest side / diameter, m")
    size_max: float = _f(3.0, lo=0.0, lo_open=True, doc="generated: largest side / diameter, m")
    margin: float = _f(0.15, lo=0.0, doc="planning inflation beyond robot.radius, m")
    clearance: float = _f(0.6, lo=0.0, lo_open=True,
                          doc="least distance from a target or start pose to an obstacle, m")


@dataclass(frozen=True)
class SurfaceZoneConfig:
    """One listed surface zone: a box (``length`` x ``width`` m, rotated by ``yaw`` rad)
    or a disc (``radius`` m) centred at (``x``, ``y``) m, of surface ``surface`` (a preset;
    ``c_rr`` / ``friction`` override its coefficients)."""

    kind: str = _f("box", choices=ZONE_KINDS, doc="zone shape: box or disc")
    x: float = _f(0.0, doc="centre x, m")
    y: float = _f(0.0, doc="centre y, m")
    length: float = _f(4.0, lo=0.0, lo_open=True, doc="box: extent along its yawed x axis, m")
    width: float = _f(4.0, lo=0.0, lo_open=True, doc="box: extent along its yawed y axis, m")
    radius: float = _f(2.0, lo=0.0, lo_open=True, doc="disc: radius, m")
    yaw: float = _f(0.0, doc="box: rotation about z, rad")
    surface: str = _f("grass", choices=SURFACE_KINDS, doc="surface preset")
    c_rr: float | None = _f(None, lo=0.0, hi=0.5, doc="rolling-resistance coefficient; null = preset")
    friction: float | None = _f(None, lo=0.0, lo_open=True, hi=3.0,
                                doc="tyre friction coefficient; null = preset")


@dataclass(frozen=True)
class SurfacesConfig:
    """Zones of other surfaces on the floor (physics only; the bids do not know them):
    listed ``zones`` plus, with ``density`` > 0, boxes and discs generated from the
    experiment seed with surfaces drawn from ``kinds``. ``planner_weight`` > 0 makes the
    planner prefer hard floor (docs/navigation.md); 0 (default) weighs path length only."""

    zones: list[SurfaceZoneConfig] = _f([], doc="listed zones")
    density: float = _f(0.0, lo=0.0, hi=1.0, doc="generated: fraction of the arena area covered")
    kinds: list[str] = _f(["carpet", "gravel", "grass"], choices=SURFACE_KINDS,
                          doc="generated: surfaces drawn (uniformly)")
    size_min: float = _f(2.0, lo=0.0, lo_open=True, doc="generated: smallest side / diameter, m")
    size_max: float = _f(8.0, lo=0.0, lo_open=True, doc="generated: largest side / diameter, m")
    planner_weight: float = _f(0.0, lo=0.0, doc="planner: a metre on a surface costs 1 + "
                               "planner_weight (c_rr / floor c_rr - 1); 0 = length only (off), "
                               "1 = rolling-resistance work (dimensionless)")


@dataclass(frozen=True)
class ArenaConfig:
    """The square arena the robots work in: its size, walls and static obstacles."""

    size: float = _f(50.0, lo=0.0, lo_open=True, doc="side of the square arena, m")
    walls: bool = _f(False, doc="physics: build walls around the arena")
    obstacles: ObstaclesConfig = field(default_factory=ObstaclesConfig)
    floor: str = _f("concrete", choices=SURFACE_KINDS,
                    doc="surface of the floor outside the zones (the default hard floor)")
    surfaces: SurfacesConfig = field(default_factory=SurfacesConfig)
    layouts: str = _f("shared", choices=LAYOUT_MODES,
                      doc="shared: one layout of generated obstacles and zones for the whole "
                          "experiment; held_out: the learning phase and each evaluation run get "
                          "their own layout from the same distribution (validated where not learned)")
    layout: int = _f(0, lo=0, doc="which layout of the seed the generated obstacles and zones "
                     "come from: 0 = the experiment's map; with layouts held_out set per phase "
                     "(1 = learning) and run (2 + k = evaluation run k)")


@dataclass(frozen=True)
class OdometryConfig:
    """Wheel odometry of a physics robot (``robot.localization`` odometry / odometry_fix):
    encoders integrated with the believed wheel radius and track; with ``odometry_fix`` a
    periodic absolute fix (a beacon or a map match) with Gaussian noise."""

    encoder_noise: float = _f(0.0, lo=0.0, hi=1.0, doc="std of each encoder increment, as a "
                              "fraction of the increment (dimensionless)")
    fix_period: float = _f(5.0, lo=0.0, lo_open=True, doc="odometry_fix: s between absolute fixes")
    fix_noise: float = _f(0.05, lo=0.0, doc="odometry_fix: std of a fix's x and y, m")
    fix_heading_noise: float = _f(0.02, lo=0.0, doc="odometry_fix: std of a fix's heading, rad")
    arrival_check: float = _f(0.35, lo=0.0, doc="a task completes only with the true position "
                              "within the acceptance radius (arrival tolerance, or beside an "
                              "occupied target) plus this, m")


@dataclass(frozen=True)
class RecoveryConfig:
    """What a physics robot without progress does before it fails (as nav2's recovery
    behaviours): back up, spin, wait, then re-plan; it fails after ``max_recoveries`` of
    them on one leg."""

    max_recoveries: int = _f(3, lo=0, doc="recoveries per leg before the robot fails "
                             "(0: fail at the first stall)")
    backup_distance: float = _f(0.3, lo=0.0, doc="BackUp: distance driven backwards, m")
    backup_speed: float = _f(0.15, lo=0.0, lo_open=True, doc="BackUp: speed, m/s")
    spin_angle: float = _f(0.8, lo=0.0, doc="Spin: angle turned in place, rad")
    wait_time: float = _f(2.0, lo=0.0, doc="Wait: s standing still before the re-plan")


@dataclass(frozen=True)
class RobotConfig:
    """Nominal motion model every robot bids with, and (physics) how it localizes and
    recovers."""

    speed: float = _f(1.0, lo=0.0, lo_open=True, doc="nominal speed, m/s")
    turn_rate: float = _f(1.0, lo=0.0, lo_open=True, doc="nominal turn-in-place rate, rad/s")
    count_rotation: bool = _f(True, doc="estimator counts turn-in-place time")
    radius: float = _f(0.25, lo=0.0, lo_open=True,
                       doc="footprint radius, m (obstacle inflation, avoidance, spacing)")
    knows_map: bool = _f(True, doc="bids on the planned path (false: the straight line)")
    localization: str = _f("ground_truth", choices=LOCALIZATION_MODES,
                           doc="physics: pose the controller drives on (true pose, wheel "
                           "odometry, odometry with periodic absolute fixes)")
    odometry: OdometryConfig = field(default_factory=OdometryConfig)
    recovery: RecoveryConfig = field(default_factory=RecoveryConfig)
    urdf: str | None = _f(None, doc="robot model: a path (relative to the project root) or a "
                          "file of pybullet_data (husky/husky.urdf); null: physics.urdf")
    wheels: WheelsConfig = field(default_factory=WheelsConfig)


@dataclass(frozen=True)
class TaskConfig:
    """Each auctioneer's task stream: visit a uniform random target and observe there."""

    per_robot: int = _f(50, lo=1, doc="tasks announced by each robot's auctioneer")
    interval: float = _f(30.0, lo=0.0, lo_open=True, doc="time between one auctioneer's tasks, s")
    dwell: float = _f(5.0, lo=0.0, doc="observation time at the target, s")
    reward: float = _f(1.0, lo=0.0, doc="reward paid to the originator per completed task")
    stagger: bool = _f(True, doc="offset auctioneer i's stream by i*interval/n_robots")

