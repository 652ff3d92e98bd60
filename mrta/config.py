"""Typed configuration: frozen dataclasses, YAML loading with validation, and dumping.

Every number of the scenario, the learner and the experiment lives here. Loading checks
every key against the schema: unknown keys get a did-you-mean, wrong types and
out-of-range values name the file, the key path and what is expected
(:class:`ConfigError`, which the CLI turns into a one-line message and exit code 2).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import re
import reprlib
import types
import typing
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mrta.errors import MrtaError
from mrta.names import (
    AVOIDANCE_METHODS,
    BACKENDS,
    COST_MODELS,
    DEGRADATION_KINDS,
    ENV_ACTION_MODES,
    FAILED_AUCTIONEER_RULES,
    INSERTION_RULES,
    LAYOUT_MODES,
    LEARNER_SCOPES,
    LOCALIZATION_MODES,
    OBSTACLE_KINDS,
    PROFILE_KINDS,
    PROFILE_MODES,
    SHARING,
    SURFACE_KINDS,
    ZONE_KINDS,
)
from mrta.registry import Choices, plugin

# Pluggable kinds: the built-in names of mrta.names plus the installed plugins' names,
# resolved on first use (mrta.registry); every other choice list is a plain tuple.
STRATEGIES = Choices("strategy")
LEARNERS = Choices("learner")
REWARD_SHAPES = Choices("reward shape")
CHANGE_DETECTORS = Choices("change detector")
PROFILES = Choices("profile")
#: Physical plausibility bound of each profile's ``value`` (the diffbot weighs 2.5 kg, has
#: 0.05 m wheels and 0.25 N m per wheel): payload kg, torque N m, radius m, friction
#: coefficient, battery capacity A s, tyre rolling-resistance coefficient, battery state
#: of health (remaining capacity fraction), hot_motor's gearbox friction N m (a seized
#: gearbox: 10x the current limit, like weak_motor).
PROFILE_VALUE_MAX = {"payload": 25.0, "weak_motor": 2.5, "wheel_radius": 0.5,
                     "low_traction": 3.0, "battery": 1.0e6, "tyre": 0.5, "aged_battery": 1.0,
                     "hot_motor": 2.5}
#: m between a generated obstacle's centre and the arena edge, beyond its half diagonal
OBSTACLE_EDGE_CLEARANCE = 1.5
#: profiles.calibration.leg_max when null: this share of arena.size (30 m in the default 50 m)
LEG_MAX_ARENA_SHARE = 0.6
#: the longest calibration leg allowed: this share of arena.size
LEG_MAX_ARENA_LIMIT = 0.9


class ConfigError(MrtaError, ValueError):
    """A config problem, phrased for a one-line message: ``FILE: key.path: what is wrong``."""


def _spec(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
          choices: Sequence[str] | None = None, doc: str = "") -> dict[str, Any]:
    return {"lo": lo, "hi": hi, "lo_open": lo_open, "choices": choices, "doc": doc}


def _f(default: Any, **spec: Any) -> Any:
    if isinstance(default, (list, dict)):
        return field(default_factory=lambda: type(default)(default), metadata=_spec(**spec))
    return field(default=default, metadata=_spec(**spec))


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


@dataclass(frozen=True)
class AuctionConfig:
    """Who hears an auction, how a bid is computed, and who auctions a failed robot's tasks."""

    comm_range: float | None = _f(30.0, lo=0.0, doc="reach of an auction from its auctioneer (null = unlimited), m")
    insertion: str = _f("append", choices=INSERTION_RULES, doc="O1 append or cheapest insertion")
    failed_auctioneer: str = _f(
        "last_position", choices=FAILED_AUCTIONEER_RULES,
        doc="who auctions the tasks of a failed robot's stream: last_position (it still "
            "does, from where it stopped), handover (the nearest live teammate), hold (nobody: "
            "they count as failed)")


@dataclass(frozen=True)
class RewardConfig:
    """Fig. 4b: maps an observed cost factor c to a reward that peaks (=1) at c = 1."""

    shape: str = _f("gaussian", choices=REWARD_SHAPES, doc="reward curve of the observed cost factor")
    width: float = _f(1.0, lo=0.0, lo_open=True, doc="width of the peak")


@dataclass(frozen=True)
class ChangeDetectionConfig:
    """CUSUM on ln(observed ratio / theta) (:mod:`mrta.learning.drift`)."""

    method: str = _f("none", choices=CHANGE_DETECTORS, doc="change detector: none or cusum")
    slack: float = _f(0.05, lo=0.0, doc="k, ln units: drift tolerated without evidence")
    threshold: float = _f(0.5, lo=0.0, lo_open=True, doc="h, ln units: alarm level")


@dataclass(frozen=True)
class LearningConfig:
    """PGRL (paper Fig. 1) settings and the learn -> evaluate protocol."""

    initial_theta: float = _f(1.0, lo=0.0, lo_open=True, doc="theta_0, every learner's starting cost factor")
    epsilon: float = _f(0.5, lo=0.0, lo_open=True, doc="perturbation size during learning")
    eta: float = _f(0.15, lo=0.0, lo_open=True, doc="global step size (policy step = eta * epsilon)")
    evaluations_per_iteration: int = _f(3, lo=3, doc="T; a multiple of 3 (balanced +/0/-)")
    eval_epsilon: float = _f(0.1, lo=0.0, lo_open=True, doc="reduced epsilon online in evaluation")
    learning_auctions: int = _f(1000, lo=0, doc="auctions in the learning phase")
    scope: str = _f("centralized", choices=LEARNER_SCOPES,
                    doc="one learner per teammate (centralized) or per (auctioneer, teammate)")
    learner: str = _f("pgrl", choices=LEARNERS, doc="cost-factor learner (mrta.learning.estimators)")
    score_all_proposals: bool = _f(True, doc="pgrl: score every proposal on each observation")
    half_life: float = _f(20.0, lo=0.0, lo_open=True,
                          doc="observations; ewma weight and bayes evidence halve over it")
    bayes_sigma: float = _f(0.1, lo=0.0, lo_open=True, doc="bayes: std of ln(observed ratio)")
    bayes_prior_sigma: float = _f(1.0, lo=0.0, lo_open=True,
                                  doc="bayes: prior std of ln(theta) around ln(theta_0)")
    model: str = _f("scalar", choices=COST_MODELS,
                    doc="scalar: one factor per teammate; phases: one per component of the "
                        "nominal estimate (drive, turn, dwell)")
    sharing: str = _f("none", choices=SHARING,
                      doc="per_auctioneer: gossip feeds each observation to auctioneers in range")
    change_detection: ChangeDetectionConfig = field(default_factory=ChangeDetectionConfig)
    theta_min: float = _f(0.05, lo=0.0, lo_open=True, doc="guard: theta is clipped to this")
    theta_max: float = _f(100.0, lo=0.0, lo_open=True, doc="guard: theta is clipped to this")
    reward: RewardConfig = field(default_factory=RewardConfig)


@dataclass(frozen=True)
class DrivetrainConfig:
    """Every wheel's DC motor, gearbox and supply (docs/physics.md has the laws and the
    sources of the defaults). The current limit is the URDF's joint effort (N m)."""

    supply_voltage: float = _f(12.0, lo=0.0, lo_open=True, doc="fixed supply of robots without a battery, V")
    kt: float = _f(0.4, lo=0.0, lo_open=True, doc="torque constant at the wheel, N m/A")
    ke: float = _f(0.4, lo=0.0, lo_open=True, doc="back-EMF constant at the wheel, V s/rad")
    resistance: float = _f(8.0, lo=0.0, lo_open=True, doc="winding resistance at 20 C, ohm")
    coulomb_friction: float = _f(0.012, lo=0.0, doc="gearbox Coulomb friction per wheel, N m")
    viscous_friction: float = _f(3.2e-4, lo=0.0, doc="gearbox viscous friction per wheel, N m s/rad")
    caster_c_rr: float = _f(1.0, lo=0.0, doc="caster resistance as a multiple of the surface's c_rr")
    electronics_current: float = _f(1.0, lo=0.0, doc="battery robots: computer and sensors, A")
    battery_capacity: float = _f(800.0, lo=0.0, lo_open=True,
                                 doc="aged_battery: capacity of the new battery, A s")
    battery_resistance: float = _f(0.2, lo=0.0, doc="battery internal resistance when new, ohm")
    winding_housing_resistance: float = _f(3.1, lo=0.0, lo_open=True,
                                           doc="hot_motor: thermal resistance winding-housing, K/W")
    housing_ambient_resistance: float = _f(14.0, lo=0.0, lo_open=True,
                                           doc="hot_motor: thermal resistance housing-ambient, K/W")
    winding_time_constant: float = _f(12.0, lo=0.0, lo_open=True,
                                      doc="hot_motor: thermal time constant of the winding, s")
    motor_time_constant: float = _f(612.0, lo=0.0, lo_open=True,
                                    doc="hot_motor: thermal time constant of the motor, s")
    ambient: float = _f(20.0, doc="hot_motor: ambient temperature, C")


@dataclass(frozen=True)
class PhysicsConfig:
    """PyBullet backend settings (used with ``backend: physics``)."""

    dt: float = _f(1.0 / 40.0, lo=0.0, lo_open=True, hi=0.1,
                   doc="physics time step, s (factor robots; see mrta bench --dt-study)")
    profile_dt: float = _f(1.0 / 60.0, lo=0.0, lo_open=True, hi=0.1,
                           doc="physics time step for teams with physical profiles, s")
    control_every: int = _f(2, lo=1, doc="physics steps per controller update (20 Hz at dt 1/40)")
    solver_iterations: int = _f(8, lo=1, doc="constraint-solver iterations per step (factor "
                                "robots; see mrta bench --dt-study)")
    profile_solver_iterations: int = _f(10, lo=1, doc="solver iterations for teams with "
                                        "physical profiles")
    urdf: str = _f("models/diffbot.urdf", doc="robot model, relative to the project root or absolute")
    arrival_tolerance: float = _f(0.15, lo=0.0, lo_open=True, doc="distance to a target that counts as arrived, m")
    robot_collisions: bool = _f(False, doc="robots collide with each other")
    avoidance: str = _f("none", choices=AVOIDANCE_METHODS,
                        doc="local robot-robot avoidance: none or orca (pyrvo)")
    stall_time: float = _f(20.0, lo=0.0, lo_open=True,
                          doc="s without progress -> a recovery (robot.recovery), s")
    time_cap_factor: float = _f(10.0, lo=1.0, doc="episode cap = factor * last announcement time")
    gui: bool = _f(False, doc="open the PyBullet GUI (needs a display)")
    tip_angle: float = _f(1.0, lo=0.0, lo_open=True, hi=3.1416,
                          doc="rad of roll/pitch beyond which a robot counts as tipped over")
    arena_margin: float = _f(1.0, lo=0.0, doc="m outside the arena before a robot has left it")
    drivetrain: DrivetrainConfig = field(default_factory=DrivetrainConfig)


@dataclass(frozen=True)
class RobotProfile:
    """One robot's physical degradation: a documented parameter of its body or motors.

    ``value`` (its unit depends on ``profile``): payload = extra mass on the chassis, kg;
    weak_motor = wheel torque limit, N m; wheel_radius = the true wheel radius, m (the
    controller keeps the believed URDF radius); low_traction = tyre friction coefficient;
    battery = battery capacity, A s (DC motors on a linear battery); tyre = the tyres'
    rolling-resistance coefficient on the default floor (worn or under-inflated; scales
    every surface's c_rr); aged_battery = state of health, the remaining capacity fraction
    of ``physics.drivetrain.battery_capacity`` (internal resistance grows as it fades);
    hot_motor = a dragging gearbox's Coulomb friction per wheel, N m (instead of
    ``physics.drivetrain.coulomb_friction``: the motor carries more current, its winding
    heats, its resistance rises, torque at speed falls; it recovers at rest). null = drawn from
    ``profiles.ranges``.
    """

    robot: int = _f(0, lo=0, doc="robot index")
    profile: str = _f("payload", choices=PROFILES, doc="which physical parameter differs")
    value: float | None = _f(None, lo=0.0, lo_open=True, doc="the profile's parameter (see above)")
    soc: float | None = _f(None, lo=0.0, lo_open=True, hi=1.0,
                           doc="battery kinds: initial state of charge; null = drawn per "
                               "episode from profiles.initial_soc")


@dataclass(frozen=True)
class ProfileRanges:
    """Uniform ranges [lo, hi] a drawn profile's ``value`` comes from."""

    payload: list[float] = _f([5.0, 7.0], lo=0.0, lo_open=True, doc="kg on the chassis")
    weak_motor: list[float] = _f([0.035, 0.05], lo=0.0, lo_open=True, doc="wheel torque limit, N m")
    wheel_radius: list[float] = _f([0.032, 0.04], lo=0.0, lo_open=True, doc="true wheel radius, m")
    low_traction: list[float] = _f([0.09, 0.12], lo=0.0, lo_open=True, doc="tyre friction coefficient")
    battery: list[float] = _f([300.0, 800.0], lo=0.0, lo_open=True, doc="battery capacity, A s")
    tyre: list[float] = _f([0.05, 0.08], lo=0.0, lo_open=True, doc="tyre c_rr on the default floor")
    aged_battery: list[float] = _f([0.4, 0.6], lo=0.0, lo_open=True,
                                   doc="state of health (remaining capacity fraction)")
    hot_motor: list[float] = _f([0.16, 0.2], lo=0.0, lo_open=True,
                                doc="dragging gearbox's Coulomb friction per wheel, N m")


@dataclass(frozen=True)
class CalibrationConfig:
    """``mrta calibrate`` legs: lengths uniform in [leg_min, leg_max] m, turn angles uniform
    in [-turn_max, turn_max] rad (re-drawn until the target is inside the arena), then dwell
    ``tasks.dwell`` s; ratio bins of equal width over [leg_min, leg_max]."""

    legs: int = _f(40, lo=1, doc="legs per robot")
    leg_min: float = _f(1.0, lo=0.0, lo_open=True, doc="shortest calibration leg, m")
    leg_max: float | None = _f(None, lo=0.0, lo_open=True,
                               doc="longest calibration leg; null = 0.6 x arena.size (30 m in the "
                                   "default 50 m arena); at most 0.9 x arena.size, m")
    turn_max: float = _f(3.1416, lo=0.0, hi=3.1416, doc="largest turn before a calibration leg, rad")
    bins: int = _f(4, lo=1, doc="leg-length bins of ratio_by_leg")
    solve_legs: int = _f(8, lo=1, doc="with profiles.target_ratio: legs (the first of robot 0's "
                         "calibration legs) each solver evaluation drives")


@dataclass(frozen=True)
class ProfilesConfig:
    """How poor performers are made: ``factor`` (the paper: f_i ~ N(mu, factor_sigma), a
    time multiplier) or ``physical`` (each poor robot gets a physical profile drawn from
    ``draw``; mu is then unused and its true factor is the calibrated ratio)."""

    mode: str = _f("factor", choices=PROFILE_MODES,
                   doc="factor: time multiplier f_i (the paper); physical: a degraded body")
    draw: list[str] = _f(list(PROFILE_KINDS), choices=PROFILES,
                         doc="profiles drawn for the poor robots (shuffled, cycled)")
    robots: list[RobotProfile] = _f([], doc="fixed profiles of listed robots (count as poor)")
    ranges: ProfileRanges = field(default_factory=ProfileRanges)
    initial_soc: list[float] = _f([1.0, 1.0], lo=0.0, lo_open=True, hi=1.0,
                                  doc="battery kinds: initial state of charge drawn uniformly in "
                                      "[lo, hi] per episode (calibration uses the midpoint)")
    calibration: CalibrationConfig = field(default_factory=CalibrationConfig)
    target_ratio: list[float] | None = _f(None, lo=1.0, lo_open=True,
                                          doc="physical mode: calibrated ratio [lo, hi]; each drawn "
                                              "robot's target is uniform in it and its profile's value "
                                              "is solved for it (instead of profiles.ranges); null = "
                                              "values from profiles.ranges")


@dataclass(frozen=True)
class ExperimentConfig:
    """The sweep: cells (mu, n_poor), strategies compared in each, runs per cell and strategy."""

    mus: list[float] = _f([2.0, 3.0], doc="poor performers' mean factors (profiles.mode factor; "
                          "unused with physical: one cell per n_poor)")
    n_poor: list[int] = _f([2, 3, 4], doc="numbers of poor performers")
    strategies: list[str] = _f(list(STRATEGIES.builtin), choices=STRATEGIES,
                               doc="allocation strategies compared")
    runs: int = _f(100, lo=1, doc="evaluation runs per cell and strategy")
    learners: list[str] = _f([], choices=LEARNERS, doc="validate-physics: the learners whose "
                             "policies are compared (empty: learning.learner alone)")
    models: list[str] = _f([], choices=COST_MODELS, doc="validate-physics: the cost models "
                           "compared, each learner's and known_state's (empty: learning.model alone)")
    workers: int | None = _f(None, lo=1, doc="processes; null = all cores")
    learn_curve_factor: float = _f(2.0, lo=0.0, lo_open=True, doc="Fig. 4a true factor")
    learn_curve_evaluations: int = _f(400, lo=1, doc="Fig. 4a evaluations of the poor robot")


@dataclass(frozen=True)
class EnvConfig:
    """The multi-agent PettingZoo environment (:mod:`mrta.env`): which cell and evaluation
    run an episode plays, what an agent decides and how much history it observes."""

    action_mode: str = _f("factors", choices=ENV_ACTION_MODES,
                          doc="factors: a cost factor per bidder (Box); winner: the winning "
                              "bidder (Discrete, masked)")
    mu: float | None = _f(None, lo=0.0, lo_open=True,
                          doc="poor performers' mean factor (null: the first of experiment.mus)")
    n_poor: int | None = _f(None, lo=0, doc="poor performers (null: the first of experiment.n_poor)")
    run: int = _f(0, lo=0, doc="evaluation run reset(seed=...) plays (reset() plays the next)")
    ratio_history: int = _f(8, lo=1, doc="observed ratios per teammate in an observation")
    list_slots: int = _f(16, lo=1, doc="own task-list entries in an observation")


@dataclass(frozen=True)
class Config:
    """A whole experiment: one YAML file, every section optional (defaults below)."""

    name: str = _f("mrta", doc="names the output folder")
    seed: int = _f(0, lo=0, doc="the one seed every random draw derives from")
    backend: str = _f("kinematic", choices=BACKENDS, doc="motion model: kinematic (event-driven) or physics (PyBullet)")
    team: TeamConfig = field(default_factory=TeamConfig)
    arena: ArenaConfig = field(default_factory=ArenaConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    tasks: TaskConfig = field(default_factory=TaskConfig)
    auction: AuctionConfig = field(default_factory=AuctionConfig)
    learning: LearningConfig = field(default_factory=LearningConfig)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    profiles: ProfilesConfig = field(default_factory=ProfilesConfig)
    experiment: ExperimentConfig = field(default_factory=ExperimentConfig)
    env: EnvConfig = field(default_factory=EnvConfig)


# ---------------------------------------------------------------------------------------
# Loading and validation
# ---------------------------------------------------------------------------------------

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxstring, _REPR.maxother = 2, 4, 4, 60, 60


def _show(value: Any) -> str:
    """A bounded repr for messages (a value may be a huge or deeply aliased YAML node)."""
    text = _REPR.repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _type_name(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        parts = [a for a in typing.get_args(tp) if a is not type(None)]
        return " or ".join(_type_name(a) for a in parts) + " or null"
    if origin is list:
        (inner,) = typing.get_args(tp)
        return f"a list of {_type_name(inner)}"
    if dataclasses.is_dataclass(tp):
        return "a mapping"
    return {int: "an integer", float: "a number", bool: "true/false", str: "a string"}.get(
        tp, str(tp))


def _coerce(value: Any, tp: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        return _coerce(value, inner[0], where)
    if origin is list:
        (inner,) = typing.get_args(tp)
        if not isinstance(value, list):
            raise ConfigError(f"{where}: expected {_type_name(tp)}, got {_show(value)}")
        if dataclasses.is_dataclass(inner):
            return [_build(inner, v, f"{where}[{i}]") for i, v in enumerate(value)]  # type: ignore[arg-type]
        return [_coerce(v, inner, f"{where}[{i}]") for i, v in enumerate(value)]
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true/false, got {_show(value)}")
        return value
    if tp is int:
        if isinstance(value, float) and value.is_integer():  # 1e3, 2.5E+4: a whole number
            value = int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {_show(value)}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{where}: expected a number, got {_show(value)}")
        try:
            number = float(value)
        except OverflowError:
            raise ConfigError(f"{where}: expected a finite number, got an integer of "
                              f"{len(str(value))} digits") from None
        if not math.isfinite(number):
            raise ConfigError(f"{where}: expected a finite number, got {value!r}")
        return number
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {_show(value)}")
        return value
    raise ConfigError(f"{where}: unsupported type {tp}")  # pragma: no cover


def _check_range(value: Any, meta: dict[str, Any], where: str) -> None:
    if value is None:
        return
    items = value if isinstance(value, list) else [value]
    for v in items:
        choices = meta.get("choices")
        if choices and v not in choices:
            near = difflib.get_close_matches(str(v), choices, n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise ConfigError(f"{where}: {_show(v)} is not one of {', '.join(choices)}{hint}")
        lo, hi = meta.get("lo"), meta.get("hi")
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            if lo is not None and (v <= lo if meta.get("lo_open") else v < lo):
                op = ">" if meta.get("lo_open") else ">="
                raise ConfigError(f"{where}: expected a value {op} {lo:g}, got {v!r}")
            if hi is not None and v > hi:
                raise ConfigError(f"{where}: expected a value <= {hi:g}, got {v!r}")


def _build(cls: type, data: Any, where: str) -> Any:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{where or 'top level'}: expected a mapping, got {_show(data)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        key_text = key if isinstance(key, str) and key.isprintable() else _show(key)  # one line
        path = f"{where}.{key_text}" if where else key_text
        if not isinstance(key, str) or key not in fields:
            near = difflib.get_close_matches(str(key), list(fields), n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ConfigError(f"{path}: unknown key{hint} (valid: {', '.join(fields)})")
        tp = hints[key]
        if dataclasses.is_dataclass(tp):
            kwargs[key] = _build(tp, value, path)  # type: ignore[arg-type]
        else:
            v = _coerce(value, tp, path)
            _check_range(v, dict(fields[key].metadata), path)
            kwargs[key] = v
    return cls(**kwargs)


def _cross_checks(cfg: Config) -> None:
    """Constraints between keys."""
    if not cfg.name.strip() or cfg.name in (".", "..") or any(c in cfg.name for c in "/\\"):
        raise ConfigError(f"name: expected a folder name without '/' or '\\', got {cfg.name!r}")
    lr = cfg.learning
    if lr.evaluations_per_iteration % 3:
        raise ConfigError("learning.evaluations_per_iteration: expected a multiple of 3 "
                          f"(balanced +eps/0/-eps), got {lr.evaluations_per_iteration}")
    if lr.theta_min >= lr.theta_max:
        raise ConfigError(f"learning.theta_min: expected a value below learning.theta_max "
                          f"({lr.theta_max:g}), got {lr.theta_min:g}")
    if not lr.theta_min <= lr.initial_theta <= lr.theta_max:
        raise ConfigError(f"learning.initial_theta: expected a value in [learning.theta_min, "
                          f"learning.theta_max] = [{lr.theta_min:g}, {lr.theta_max:g}], "
                          f"got {lr.initial_theta:g}")
    _check_obstacles(cfg)
    _check_surfaces(cfg)
    _check_groups(cfg)
    for i, d in enumerate(cfg.team.degradation):
        where = f"team.degradation[{i}]"
        if d.robot >= cfg.team.n_robots:
            raise ConfigError(f"{where}.robot: expected a robot id < team.n_robots "
                              f"({cfg.team.n_robots}), got {d.robot}")
        if d.kind == "ramp" and d.end <= d.start:
            raise ConfigError(f"{where}.end: expected a time after start ({d.start:g} s) for a "
                              f"ramp, got {d.end:g}")
    if cfg.team.degradation and cfg.backend != "kinematic":
        raise ConfigError(f"team.degradation: supported on the kinematic backend only, got "
                          f"backend {cfg.backend!r}")
    for i, pm in enumerate(cfg.team.phase_models):
        if pm.robot >= cfg.team.n_robots:
            raise ConfigError(f"team.phase_models[{i}].robot: expected a robot id < "
                              f"team.n_robots ({cfg.team.n_robots}), got {pm.robot}")
    if cfg.team.phase_models and (cfg.backend != "kinematic" or cfg.profiles.mode != "factor"):
        raise ConfigError("team.phase_models: supported on the kinematic backend with factor "
                          f"robots only, got backend {cfg.backend!r}, profiles.mode "
                          f"{cfg.profiles.mode!r}")
    if lr.sharing != "none" and lr.scope != "per_auctioneer":
        raise ConfigError(f"learning.sharing: {lr.sharing!r} needs learning.scope "
                          f"'per_auctioneer' (a centralized learner shares everything), got "
                          f"{lr.scope!r}")
    ex = cfg.experiment
    for key in ("mus", "n_poor", "strategies"):
        items = getattr(ex, key)
        if key == "mus" and cfg.profiles.mode == "physical":
            continue  # unused: the true factors are the calibrated ratios
        if not items:
            raise ConfigError(f"experiment.{key}: expected a non-empty list")
        if len(set(items)) != len(items):
            raise ConfigError(f"experiment.{key}: expected distinct values, got {_show(items)}")
    negative = [k for k in ex.n_poor if k < 0]
    if negative:
        raise ConfigError(f"experiment.n_poor: expected counts >= 0, got {negative[0]}")
    too_many = [k for k in ex.n_poor if k > cfg.team.n_robots]
    if too_many:
        raise ConfigError(f"experiment.n_poor: expected counts <= team.n_robots "
                          f"({cfg.team.n_robots}), got {too_many[0]} poor performers")
    bad_mu = [m for m in ex.mus if m <= 0]
    if bad_mu:
        raise ConfigError(f"experiment.mus: expected factors > 0, got {bad_mu[0]:g}")
    if cfg.env.n_poor is not None and cfg.env.n_poor > cfg.team.n_robots:
        raise ConfigError(f"env.n_poor: expected a count <= team.n_robots ({cfg.team.n_robots}), "
                          f"got {cfg.env.n_poor}")
    if cfg.env.mu is not None and cfg.profiles.mode == "physical":
        raise ConfigError(f"env.mu: not used with profiles.mode physical (the true factors are "
                          f"the calibrated ratios), got {cfg.env.mu:g}; leave it null")
    _check_profiles(cfg)


def _check_groups(cfg: Config) -> None:
    groups = cfg.team.robots
    if not groups:
        return
    total = sum(g.count for g in groups)
    if total != cfg.team.n_robots:
        raise ConfigError(f"team.robots: expected counts summing to team.n_robots "
                          f"({cfg.team.n_robots}), got {total}")
    if cfg.profiles.mode == "physical":
        raise ConfigError("team.robots: mixed teams with profiles.mode physical are not "
                          "supported yet; expected profiles.mode factor")
    if cfg.physics.avoidance != "none":
        raise ConfigError(f"team.robots: mixed teams with physics.avoidance "
                          f"{cfg.physics.avoidance!r} are not supported yet; expected none")
    if cfg.robot.localization != "ground_truth":
        raise ConfigError(f"team.robots: mixed teams with robot.localization "
                          f"{cfg.robot.localization!r} are not supported yet; expected ground_truth")


def _check_profiles(cfg: Config) -> None:
    pr = cfg.profiles
    for kind in PROFILE_KINDS:
        lohi = getattr(pr.ranges, kind)
        if len(lohi) != 2 or lohi[0] > lohi[1]:
            raise ConfigError(f"profiles.ranges.{kind}: expected [lo, hi] with lo <= hi, "
                              f"got {_show(lohi)}")
        if lohi[1] > PROFILE_VALUE_MAX[kind]:
            raise ConfigError(f"profiles.ranges.{kind}: expected values <= "
                              f"{PROFILE_VALUE_MAX[kind]:g} (physical range), got {_show(lohi)}")
    if not pr.draw:
        raise ConfigError("profiles.draw: expected a non-empty list")
    tr = pr.target_ratio
    if tr is not None and (len(tr) != 2 or tr[0] > tr[1]):
        raise ConfigError(f"profiles.target_ratio: expected [lo, hi] with lo <= hi, got {_show(tr)}")
    if tr is not None and pr.mode != "physical":
        raise ConfigError("profiles.target_ratio: target ratios need profiles.mode: physical")
    soc = pr.initial_soc
    if len(soc) != 2 or soc[0] > soc[1]:
        raise ConfigError(f"profiles.initial_soc: expected [lo, hi] with lo <= hi, got {_show(soc)}")
    for i, r in enumerate(pr.robots):
        if r.value is not None and r.value > profile_value_max(r.profile):
            raise ConfigError(f"profiles.robots[{i}].value: expected a value <= "
                              f"{profile_value_max(r.profile):g} for {r.profile} (physical "
                              f"range), got {r.value:g}")
    ids = [r.robot for r in pr.robots]
    if len(set(ids)) != len(ids):
        raise ConfigError(f"profiles.robots: expected each robot at most once, got {_show(ids)}")
    if any(i >= cfg.team.n_robots for i in ids):
        raise ConfigError(f"profiles.robots: expected robot indices < team.n_robots "
                          f"({cfg.team.n_robots}), got {max(ids)}")
    if pr.robots and pr.mode != "physical":
        raise ConfigError("profiles.robots: fixed profiles need profiles.mode: physical")
    if pr.mode == "physical":
        low = [k for k in cfg.experiment.n_poor if k < len(ids)]
        if low:
            raise ConfigError(f"experiment.n_poor: expected counts >= len(profiles.robots) "
                              f"({len(ids)}), got {low[0]}")
    leg_min, leg_max = pr.calibration.leg_min, calibration_leg_max(cfg)
    rule = "" if pr.calibration.leg_max is not None else f" = {LEG_MAX_ARENA_SHARE:g} x arena.size"
    if leg_min > leg_max:
        raise ConfigError(f"profiles.calibration.leg_min: expected a value <= leg_max "
                          f"({leg_max:g}{rule}), got {leg_min:g}")
    if pr.mode == "physical" and leg_max > LEG_MAX_ARENA_LIMIT * cfg.arena.size:
        raise ConfigError(f"profiles.calibration.leg_max: expected a value <= "
                          f"{LEG_MAX_ARENA_LIMIT:g} x arena.size "
                          f"({LEG_MAX_ARENA_LIMIT * cfg.arena.size:g}), got {leg_max:g}")
    if pr.mode == "physical" and leg_min > cfg.arena.size / 2.0 - 1.0:
        raise ConfigError(f"profiles.calibration.leg_min: expected a value <= arena.size / 2 - 1 m "
                          f"({cfg.arena.size / 2.0 - 1.0:g}: the first leg starts at the centre and "
                          f"ends 1 m inside the arena), got {leg_min:g}")


def profile_value_max(kind: str) -> float:
    """The physical plausibility bound of profile ``kind``'s value (a plugin's
    ``value_max``)."""
    return PROFILE_VALUE_MAX[kind] if kind in PROFILE_VALUE_MAX else float(plugin("profile", kind).value_max)


def profile_range(profiles: ProfilesConfig, kind: str) -> tuple[float, float]:
    """[lo, hi] a drawn profile's value comes from: ``profiles.ranges.<kind>``, or a plugin
    profile's ``value_range``."""
    if kind in PROFILE_VALUE_MAX:
        lo, hi = getattr(profiles.ranges, kind)
    else:
        lo, hi = plugin("profile", kind).value_range
    return float(lo), float(hi)


def calibration_leg_max(cfg: Config) -> float:
    """``profiles.calibration.leg_max`` (m); null follows the arena:
    :data:`LEG_MAX_ARENA_SHARE` x ``arena.size``."""
    given = cfg.profiles.calibration.leg_max
    return LEG_MAX_ARENA_SHARE * cfg.arena.size if given is None else given


def _check_surfaces(cfg: Config) -> None:
    sc, size = cfg.arena.surfaces, cfg.arena.size
    if sc.size_min > sc.size_max:
        raise ConfigError(f"arena.surfaces.size_min: expected a value <= arena.surfaces.size_max "
                          f"({sc.size_max:g}), got {sc.size_min:g}")
    if sc.density > 0.0 and not sc.kinds:
        raise ConfigError("arena.surfaces.kinds: expected a non-empty list for generated zones")
    for i, z in enumerate(sc.zones):
        if not (0.0 <= z.x <= size and 0.0 <= z.y <= size):
            raise ConfigError(f"arena.surfaces.zones[{i}]: expected a centre inside the arena "
                              f"[0, {size:g}] m, got ({z.x:g}, {z.y:g})")


def _check_obstacles(cfg: Config) -> None:
    ob, size = cfg.arena.obstacles, cfg.arena.size
    if ob.size_min > ob.size_max:
        raise ConfigError(f"arena.obstacles.size_min: expected a value <= "
                          f"arena.obstacles.size_max ({ob.size_max:g}), got {ob.size_min:g}")
    inflate = cfg.robot.radius + ob.margin
    if ob.clearance <= inflate:
        raise ConfigError(f"arena.obstacles.clearance: expected a value > robot.radius + "
                          f"arena.obstacles.margin ({inflate:g} m), got {ob.clearance:g}")
    room = size - 2.0 * OBSTACLE_EDGE_CLEARANCE  # m left for a generated obstacle's diagonal
    if ob.density > 0.0 and math.sqrt(2.0) * ob.size_max >= room:
        raise ConfigError(f"arena.obstacles.size_max: expected a value < (arena.size - 2 x "
                          f"{OBSTACLE_EDGE_CLEARANCE:g} m) / sqrt(2) = {max(room, 0.0) / math.sqrt(2.0):.3g} m "
                          f"for generated obstacles (arena.obstacles.density > 0) in an arena of "
                          f"{size:g} m, got {ob.size_max:g}")
    for i, sh in enumerate(ob.shapes):
        if not (0.0 <= sh.x <= size and 0.0 <= sh.y <= size):
            raise ConfigError(f"arena.obstacles.shapes[{i}]: expected a centre inside the arena "
                              f"[0, {size:g}] m, got ({sh.x:g}, {sh.y:g})")


def config_from_dict(data: Any, source: str = "<dict>") -> Config:
    """Build and validate a :class:`Config`; errors are prefixed with ``source``."""
    try:
        cfg = _build(Config, data, "")
        _cross_checks(cfg)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    return cfg


class _Loader(yaml.SafeLoader):
    """SafeLoader that rejects a key given twice in one mapping (PyYAML keeps the last) and
    merge keys (``<<:``, which would let a later key silently override a merged one)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                raise yaml.constructor.ConstructorError(
                    None, None, "merge keys ('<<') are not supported; write each key out once",
                    key_node.start_mark)
            key = self.construct_object(key_node, deep=deep)  # type: ignore[no-untyped-call]
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:  # unhashable: the base class reports it
                continue
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {_show(key)}", key_node.start_mark)
        return super().construct_mapping(node, deep=deep)


# YAML 1.1 (PyYAML) reads 1e-3, 2.5E+4 and 1.5e3 as text: as YAML 1.2 does, any decimal
# with an exponent is a number (a dot and a signed exponent are not required)
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def parse_value(text: str) -> Any:
    """One YAML value as the config loader reads it (``--set KEY=VALUE``): numbers in
    scientific notation are numbers; :class:`yaml.YAMLError` when it is not YAML."""
    return yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)


def load_config(path: str | Path) -> Config:
    """Read a YAML config file. Raises :class:`ConfigError` with file, key and expectation."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{p}: config file not found") from None
    except IsADirectoryError:
        raise ConfigError(f"{p}: is a directory, expected a YAML file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read config ({exc.__class__.__name__}: {exc})") from None
    try:
        data = yaml.load(text, Loader=_Loader)  # noqa: S506 (a SafeLoader subclass)
    except RecursionError:
        raise ConfigError(f"{p}: malformed YAML: nested too deeply") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ConfigError(f"{p}: malformed YAML{at}: {problem}") from None
    if data is None:
        raise ConfigError(f"{p}: the file is empty; expected a YAML mapping of settings")
    return config_from_dict(data, str(p))


def config_to_dict(cfg: Any) -> dict[str, Any]:
    """Plain-data form of a config (for YAML/JSON dumps and hashing)."""
    return dataclasses.asdict(cfg)


def dump_config(cfg: Config) -> str:
    """The resolved config as YAML text (every default spelled out)."""
    return yaml.safe_dump(config_to_dict(cfg), sort_keys=False)


def replace(cfg: Any, **changes: Any) -> Any:
    """``dataclasses.replace`` that accepts dotted paths, e.g. ``replace(cfg, **{"team.n_robots": 3})``."""
    direct: dict[str, Any] = {}
    nested: dict[str, dict[str, Any]] = {}
    for key, value in changes.items():
        head, _, rest = key.partition(".")
        if rest:
            nested.setdefault(head, {})[rest] = value
        else:
            direct[head] = value
    for head, sub in nested.items():
        direct[head] = replace(getattr(cfg, head), **sub)
    return dataclasses.replace(cfg, **direct)
