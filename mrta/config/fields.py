"""Config building blocks: the error type, field specs (range, choices, doc) and the
plausibility constants the sections and checks share."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import field
from typing import Any

from mrta.errors import MrtaError
from mrta.registry import Choices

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
#: The smallest plausible true wheel radius of a ``wheel_radius`` profile, as a share of the
#: URDF's (believed) radius: a wrong or worn wheel, not a different robot. On the shipped
#: diffbot (0.05 m wheels, chassis bottom 0.01 m below the axle) 0.6 leaves half the
#: ground clearance (0.02 of 0.04 m); the default drawn range [0.032, 0.04] m lies above it.
WHEEL_RADIUS_MIN_SHARE = 0.6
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

