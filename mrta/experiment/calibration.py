"""Calibration: what "true factor" means for a physically degraded robot.

``mrta calibrate CONFIG`` drives every robot of a team over the same seeded set of legs in
the physics, all robots at once in an empty arena (no obstacles, robot collisions off), and
measures per leg ``ratio = actual / nominal``: actual is the time from handing the robot
the leg to the end of its dwell (s), nominal is the shared estimator's time for that leg
from the pose the robot had when it got the leg (turn + drive + dwell, s) — exactly what a
bid would say.

Legs (``profiles.calibration``): robot i's legs come from the generator
("calibrate", i), the same for every team, so profiles are compared on equal legs. Leg k
starts at the previous planned target, turns by an angle uniform in [-turn_max, turn_max]
rad and runs a length uniform in [leg_min, leg_max] m (both re-drawn until the target is at
least 1 m inside the arena); every leg ends with a dwell of ``tasks.dwell`` s. Robots start
at the arena centre heading +x.

The calibrated scalar of a robot is ``ratio_mean``, the mean per-leg ratio: the single
scalar with the least mean squared error on the ratio, which is the quantity the learner
observes (its reward is a function of observed ratio / theta). It is the robot's
``true_factor`` (known_state's oracle) and what the kinematic backend runs it as.

A robot that fails on a leg stops there; its entry records ``failed`` (after how many
legs, why). **A robot that does not finish every calibration leg has no true factor**:
its ``ratio_mean`` is null (``cannot_move`` true; the mean of the legs it did finish is
kept as ``ratio_completed``, for the record only), and no team is built with it
(:meth:`mrta.scenario.Calibration.ratios` refuses it with a one-line error naming the
robot, its profile and value: counting the finished legs would make a robot that cannot
finish look mild, counting it as 1.0 would make it look perfect). Battery robots are
calibrated at the midpoint of ``profiles.initial_soc``.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mrta.config import Config, ConfigError, RobotProfile, calibration_leg_max, config_to_dict, replace
from mrta.estimator import leg_time, wrap_angle
from mrta.experiment.store import atomic_write
from mrta.motion.backends import make_backend
from mrta.motion.base import Completion, Failure, MotionParams, Task, WorldSpec
from mrta.names import BATTERY_KINDS
from mrta.rng import generator

log = logging.getLogger(__name__)

LEG_DRAWS = 1000  # draws of a leg before a cornered robot is an error
ADVANCE_S = 0.5  # s of physics per poll for completions (hand-over delay, not measured)


@dataclass(frozen=True)
class Leg:
    """One measured leg: straight length (m) and turn (rad) from the robot's real start
    pose, nominal and actual time (s), their ratio, and when it started (s)."""

    length: float
    turn: float
    nominal: float
    actual: float
    start: float

    @property
    def ratio(self) -> float:
        return self.actual / self.nominal


def leg_targets(cfg: Config, robot: int) -> list[tuple[float, float]]:
    """Planned targets (x, y) m of robot ``robot``'s calibration legs (see module doc)."""
    cal, size, leg_max = cfg.profiles.calibration, cfg.arena.size, calibration_leg_max(cfg)
    rng = generator(cfg.seed, "calibrate", robot)
    x = y = size / 2.0
    heading = 0.0
    out = []
    for k in range(cal.legs):
        for _attempt in range(LEG_DRAWS):
            turn = float(rng.uniform(-cal.turn_max, cal.turn_max))
            length = float(rng.uniform(cal.leg_min, leg_max))
            tx, ty = x + length * math.cos(heading + turn), y + length * math.sin(heading + turn)
            if 1.0 <= tx <= size - 1.0 and 1.0 <= ty <= size - 1.0:
                break
        else:  # cornered: the turns allowed point out of the arena
            raise ConfigError(f"profiles.calibration: leg {k + 1} of {cal.legs} of robot {robot} "
                              f"does not fit 1 m inside the arena (arena.size {size:g} m) in "
                              f"{LEG_DRAWS} draws; a larger turn_max (3.1416 turns any way), a "
                              f"smaller leg_min or fewer legs")
        out.append((tx, ty))
        x, y, heading = tx, ty, heading + turn
    return out


def drive_legs(cfg: Config, profiles: Sequence[RobotProfile | None],
               failures: dict[int, tuple[int, str]] | None = None,
               leg_sets: Sequence[int] | None = None) -> list[list[Leg]]:
    """Drive each robot (one per entry of ``profiles``; None = nominal body) over its legs
    in one physics world; returns the measured legs per robot (a robot that fails stops;
    ``failures``, if given, gets robot -> (legs completed, reason)). ``leg_sets``: per
    robot, whose legs it drives (default its own index; all 0 = the same legs for all)."""

    lo, hi = cfg.profiles.initial_soc
    profiles = [replace(pr, soc=0.5 * (lo + hi))
                if pr is not None and pr.profile in BATTERY_KINDS and pr.soc is None else pr
                for pr in profiles]

    n, dwell = len(profiles), cfg.tasks.dwell
    # the body alone: an empty arena (the WorldSpec below has no obstacles), no robot
    # collisions, no avoidance
    pcfg = replace(cfg, **{"physics.robot_collisions": False, "physics.avoidance": "none",
                           "arena.walls": False})
    motion = MotionParams(cfg.robot.speed, cfg.robot.turn_rate, cfg.robot.count_rotation)
    sets = list(range(n)) if leg_sets is None else list(leg_sets)
    targets = [leg_targets(cfg, sets[i]) for i in range(n)]
    legs_n = cfg.profiles.calibration.legs
    centre = cfg.arena.size / 2.0
    poses = np.array([[centre, centre, 0.0]] * n)
    world = WorldSpec(poses, np.ones((n, n * legs_n)), cfg.arena.size, motion,
                      profiles=tuple(profiles) if any(profiles) else (None,) * n)
    backend = make_backend("physics", pcfg)
    measured: list[list[Leg]] = [[] for _ in range(n)]
    given: dict[int, tuple[float, float, float]] = {}  # robot -> (start s, nominal s, turn)
    try:
        backend.reset(world)

        def give(robot: int) -> None:
            k = len(measured[robot])
            x, y, yaw = backend.pose_list()[robot]
            tx, ty = targets[robot][k]
            nominal, bearing = leg_time(x, y, yaw, tx, ty, dwell, motion)
            turn = wrap_angle(bearing - yaw)
            given[robot] = (backend.time, nominal, turn)
            backend.assign(robot, Task(robot * legs_n + k, robot, tx, ty, dwell, backend.time), 0)

        for r in range(n):
            give(r)
        while given:
            for ev in backend.advance_to(backend.time + ADVANCE_S):
                r = ev.robot
                if isinstance(ev, Failure):
                    log.warning("calibration: robot %d failed (%s) after %d legs", r, ev.reason,
                                len(measured[r]))
                    given.pop(r, None)
                    if failures is not None:
                        failures[r] = (len(measured[r]), ev.reason)
                    continue
                assert isinstance(ev, Completion)
                start, nominal, turn = given.pop(r)
                length = _leg_length(measured[r], targets[r], centre)
                measured[r].append(Leg(length, abs(turn), nominal, ev.time - start, start))
                if len(measured[r]) < legs_n:
                    give(r)
    finally:
        backend.close()
    return measured


def _leg_length(done: list[Leg], targets: list[tuple[float, float]], centre: float) -> float:
    """Planned length (m) of the next leg: from the previous target (or the centre)."""
    k = len(done)
    x0, y0 = targets[k - 1] if k else (centre, centre)
    x1, y1 = targets[k]
    return math.hypot(x1 - x0, y1 - y0)


def _stats(values: list[float]) -> tuple[float, float]:
    if not values:
        return math.nan, math.nan
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else 0.0


PHASE_FLOOR = 1.0  # no phase factor below this: see phase_fit
PHASE_FIT = ("lsq_linear", PHASE_FLOOR)  # how phase_fit fits (part of a saved calibration's key)


def phase_fit(cfg: Config, legs: Sequence[Leg]) -> list[float] | None:
    """The calibrated phase model (drive, turn, dwell factors) of a robot's measured legs:
    the least-squares fit of ratio = g . u over the legs with every factor at least
    :data:`PHASE_FLOOR` (:func:`scipy.optimize.lsq_linear`), u the leg's (drive, turn,
    dwell) share of its nominal time (turn = |turn| / turn_rate, dwell = ``tasks.dwell``,
    drive the rest), the vector version of ``ratio_mean``. The bound: the controller caps
    wheel speed and turn rate at the nominal model's and the dwell is a fixed time, so no
    phase of a robot is faster than nominal; without it, calibration legs whose turn
    share is small and moves with their length price turning at a negative factor
    (measured: -0.43 and -4.4 for two robots of experiments/realistic.yaml). A component
    no leg has (no turns) gets ``ratio_mean``; None without legs."""
    from scipy.optimize import lsq_linear  # lazy: only calibration fits phase models

    if not legs:
        return None
    m = cfg.robot
    turn = [leg.turn / m.turn_rate if m.count_rotation else 0.0 for leg in legs]
    u = np.array([[leg.nominal - t - cfg.tasks.dwell, t, cfg.tasks.dwell] for leg, t in zip(legs, turn)])
    u = u / u.sum(axis=1, keepdims=True)
    ratios = np.array([leg.ratio for leg in legs])
    present = u.max(axis=0) > 1e-9
    g = np.full(3, max(float(ratios.mean()), PHASE_FLOOR))
    g[present] = lsq_linear(u[:, present], ratios, bounds=(PHASE_FLOOR, np.inf)).x
    return [float(x) for x in g]


def summarize_robot(cfg: Config, robot: int, profile: RobotProfile | None, legs: list[Leg],
                    failed: tuple[int, str] | None = None) -> dict[str, Any]:
    """One robot's calibration.json entry (``failed``: legs completed and the reason; a
    failed robot's ``ratio_mean`` is null, see the module doc)."""
    cal = cfg.profiles.calibration
    ratios = [leg.ratio for leg in legs]
    mean, std = _stats(ratios)
    edges = np.linspace(cal.leg_min, calibration_leg_max(cfg), cal.bins + 1)
    by_leg = []
    for b in range(cal.bins):
        lo, hi = float(edges[b]), float(edges[b + 1])
        sel = [leg.ratio for leg in legs if lo <= leg.length < hi or (b == cal.bins - 1 and leg.length == hi)]
        m, s = _stats(sel)
        by_leg.append({"leg_min_m": lo, "leg_max_m": hi, "ratio_mean": m, "ratio_std": s, "n": len(sel)})
    half = len(ratios) // 2
    cannot_move = not legs or failed is not None
    return {"robot": robot, "profile": _profile_doc(profile),
            "ratio_mean": None if cannot_move else mean, "ratio_std": None if cannot_move else std,
            "ratio_completed": mean if legs else None,
            "n": len(ratios), "cannot_move": cannot_move,
            "failed": None if failed is None else {"after_legs": failed[0], "reason": failed[1]},
            "ratio_by_leg": by_leg,
            "ratio_first_half": _stats(ratios[:half])[0], "ratio_second_half": _stats(ratios[half:])[0],
            "phase_fit": None if cannot_move else phase_fit(cfg, legs),
            "legs": [{"length_m": leg.length, "turn_rad": leg.turn, "nominal_s": leg.nominal,
                      "actual_s": leg.actual, "start_s": leg.start, "ratio": leg.ratio} for leg in legs]}


_UNITS = {"payload": "payload_kg", "weak_motor": "max_torque_nm", "wheel_radius": "wheel_radius_m",
          "low_traction": "friction", "battery": "capacity_as", "tyre": "c_rr",
          "aged_battery": "state_of_health", "hot_motor": "gearbox_friction_nm"}


def _profile_doc(profile: RobotProfile | None) -> dict[str, Any]:
    if profile is None:
        return {"profile": "nominal"}
    return {"profile": profile.profile, _UNITS[profile.profile]: profile.value}


def calibrate(cfg: Config, profiles: Sequence[RobotProfile | None]) -> list[dict[str, Any]]:
    """Calibration entries (one per robot) of a physical team with ``profiles``."""
    failures: dict[int, tuple[int, str]] = {}
    legs = drive_legs(cfg, profiles, failures)
    return [summarize_robot(cfg, i, prof, legs[i], failures.get(i))
            for i, prof in enumerate(profiles)]


def calibration_fingerprint(cfg: Config) -> str:
    """SHA-256 of what calibration depends on (seed, arena, robot, dwell, physics,
    profiles; not the backend, strategies or runs): a saved calibration.json is reused
    only by a config with the same fingerprint."""
    key = json.dumps([cfg.seed, config_to_dict(cfg.arena), config_to_dict(cfg.robot), cfg.tasks.dwell,
                      config_to_dict(cfg.physics), config_to_dict(cfg.profiles)])
    return hashlib.sha256(key.encode()).hexdigest()


def write_calibration(out: Path, doc: dict[str, Any]) -> Path:
    """Write ``calibration.json`` into ``out``."""
    path = out / "calibration.json"
    atomic_write(path, json.dumps(doc, indent=1) + "\n")
    return path
