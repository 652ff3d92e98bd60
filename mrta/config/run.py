"""Config sections of the market, the learner, the physics, the profiles and the
experiment, and the root :class:`Config`."""

from __future__ import annotations

from dataclasses import dataclass, field

from mrta.config.fields import (
    CHANGE_DETECTORS,
    LEARNERS,
    PROFILES,
    REWARD_SHAPES,
    STRATEGIES,
    _f,
)
from mrta.config.world import (
    ArenaConfig,
    RobotConfig,
    TaskConfig,
    TeamConfig,
)
from mrta.names import (
    AVOIDANCE_METHODS,
    BACKENDS,
    COST_MODELS,
    ENV_ACTION_MODES,
    FAILED_AUCTIONEER_RULES,
    INSERTION_RULES,
    LEARNER_SCOPES,
    PROFILE_KINDS,
    PROFILE_MODES,
    SHARING,
)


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
    weak_motor = wheel torque limit, N m; wheel_radius = the true wheel radius, m, at least
    ``WHEEL_RADIUS_MIN_SHARE`` (0.6) x the URDF's (the controller keeps the believed URDF
    radius); low_traction = tyre friction coefficient;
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
    wheel_radius: list[float] = _f([0.032, 0.04], lo=0.0, lo_open=True,
                                   doc="true wheel radius, m (at least 0.6 x the URDF's)")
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


