"""Typed configuration: frozen dataclasses, YAML loading with validation, and dumping.

Every number of the scenario, the learner and the experiment lives here. Loading checks
every key against the schema: unknown keys get a did-you-mean, wrong types and
out-of-range values name the file, the key path and what is expected
(:class:`ConfigError`, which the CLI turns into a one-line message and exit code 2).

The package: :mod:`~mrta.config.fields` (the error type, field specs, plausibility
constants), :mod:`~mrta.config.world` and :mod:`~mrta.config.run` (the sections),
:mod:`~mrta.config.checks` (validation), :mod:`~mrta.config.loading` (YAML in and out).
Import from ``mrta.config``; the submodules are its layout, not its interface.
"""

from __future__ import annotations

from mrta.config.checks import calibration_leg_max, profile_range, profile_value_max
from mrta.config.fields import (
    CHANGE_DETECTORS,
    LEARNERS,
    LEG_MAX_ARENA_LIMIT,
    LEG_MAX_ARENA_SHARE,
    OBSTACLE_EDGE_CLEARANCE,
    PROFILE_VALUE_MAX,
    PROFILES,
    REWARD_SHAPES,
    STRATEGIES,
    WHEEL_RADIUS_MIN_SHARE,
    ConfigError,
)
from mrta.config.loading import (
    config_from_dict,
    config_to_dict,
    dump_config,
    load_config,
    parse_value,
    replace,
)
from mrta.config.run import (
    AuctionConfig,
    CalibrationConfig,
    ChangeDetectionConfig,
    Config,
    DrivetrainConfig,
    EnvConfig,
    ExperimentConfig,
    LearningConfig,
    PhysicsConfig,
    ProfileRanges,
    ProfilesConfig,
    RewardConfig,
    RobotProfile,
)
from mrta.config.world import (
    ArenaConfig,
    DegradationConfig,
    ObstaclesConfig,
    ObstacleShape,
    OdometryConfig,
    PhaseModelConfig,
    RecoveryConfig,
    RobotConfig,
    RobotGroup,
    SurfacesConfig,
    SurfaceZoneConfig,
    TaskConfig,
    TeamConfig,
    WheelsConfig,
)
from mrta.names import BACKENDS, PROFILE_KINDS, SURFACE_KINDS

__all__ = [
    "BACKENDS", "CHANGE_DETECTORS", "LEARNERS", "LEG_MAX_ARENA_LIMIT", "LEG_MAX_ARENA_SHARE",
    "OBSTACLE_EDGE_CLEARANCE", "PROFILES", "PROFILE_KINDS", "PROFILE_VALUE_MAX", "REWARD_SHAPES",
    "STRATEGIES", "SURFACE_KINDS", "WHEEL_RADIUS_MIN_SHARE",
    "ArenaConfig", "AuctionConfig", "CalibrationConfig", "ChangeDetectionConfig", "Config",
    "ConfigError", "DegradationConfig", "DrivetrainConfig", "EnvConfig", "ExperimentConfig",
    "LearningConfig", "ObstacleShape", "ObstaclesConfig", "OdometryConfig", "PhaseModelConfig",
    "PhysicsConfig", "ProfileRanges", "ProfilesConfig", "RecoveryConfig", "RewardConfig",
    "RobotConfig", "RobotGroup", "RobotProfile", "SurfaceZoneConfig", "SurfacesConfig",
    "TaskConfig", "TeamConfig", "WheelsConfig",
    "calibration_leg_max", "config_from_dict", "config_to_dict", "dump_config", "load_config",
    "parse_value", "profile_range", "profile_value_max", "replace",
]
