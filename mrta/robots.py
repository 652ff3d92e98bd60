"""Who is on the team: per robot its URDF, drive wheels and nominal motion model.

Pure (no PyBullet): a team is either ``team.n_robots`` robots of the ``robot`` section, or
the groups of ``team.robots`` (a mixed team), each group's missing fields taken from the
``robot`` section. The physics derives each URDF's geometry
(:mod:`mrta.motion.physics.urdf_model`); this module says which robot has which URDF and
with which nominal speed and turn rate it bids.
"""

from __future__ import annotations

import importlib.util
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from mrta.config import WHEEL_RADIUS_MIN_SHARE, Config, ConfigError, WheelsConfig
from mrta.motion.base import MotionParams


@dataclass(frozen=True)
class RobotSpec:
    """One robot: ``urdf`` as configured (resolved by the physics), its wheels, its nominal
    motion model and group index (0 for a single-type team)."""

    urdf: str
    wheels: WheelsConfig
    motion: MotionParams
    group: int = 0


def robot_urdf(cfg: Config) -> str:
    """The ``robot`` section's URDF: ``robot.urdf``, else ``physics.urdf``."""
    return cfg.robot.urdf if cfg.robot.urdf is not None else cfg.physics.urdf


def team_specs(cfg: Config) -> tuple[RobotSpec, ...]:
    """Per robot (id order) its :class:`RobotSpec`."""
    r = cfg.robot
    base = MotionParams(r.speed, r.turn_rate, r.count_rotation)
    if not cfg.team.robots:
        return tuple(RobotSpec(robot_urdf(cfg), r.wheels, base) for _ in range(cfg.team.n_robots))
    out = []
    for k, g in enumerate(cfg.team.robots):
        motion = MotionParams(r.speed if g.speed is None else g.speed,
                              r.turn_rate if g.turn_rate is None else g.turn_rate, r.count_rotation)
        wheels = g.wheels if g.wheels != WheelsConfig() else r.wheels
        spec = RobotSpec(g.urdf if g.urdf is not None else robot_urdf(cfg), wheels, motion, k)
        out.extend([spec] * g.count)
    return tuple(out)


def robot_motion(cfg: Config) -> tuple[MotionParams, ...]:
    """Per robot its nominal motion model for a mixed team; () for a single-type team
    (every robot bids with ``robot.speed`` and ``robot.turn_rate``)."""
    if not cfg.team.robots:
        return ()
    return tuple(s.motion for s in team_specs(cfg))


def project_root() -> Path:
    """The project root: the nearest ancestor of this package holding pyproject.toml or a
    ``models/`` folder (falls back to the directory containing the ``mrta`` package)."""
    here = Path(__file__).resolve()
    for d in here.parents:
        if (d / "pyproject.toml").is_file() or (d / "models").is_dir():
            return d
    return here.parents[1]


def _shipped(urdf: str) -> Path | None:
    """``urdf`` inside pybullet_data (found without importing pybullet)."""
    spec = importlib.util.find_spec("pybullet_data")
    if spec is None or spec.origin is None:
        return None
    path = Path(spec.origin).parent / urdf
    return path if path.is_file() else None


def resolve_urdf(urdf: str, root: Path | None = None) -> Path:
    """Absolute path of a robot URDF: ``urdf`` itself (relative paths from ``root``, default
    :func:`project_root`), else the file of that name shipped with pybullet_data
    (``husky/husky.urdf``). FileNotFoundError naming the path when neither exists."""
    path = Path(urdf).expanduser()
    if not path.is_absolute():
        path = (root if root is not None else project_root()) / path
    if path.is_file():
        return path
    shipped = None if Path(urdf).is_absolute() else _shipped(urdf)
    if shipped is None:
        raise FileNotFoundError(f"robot URDF not found: {path} (nor {urdf} in pybullet_data)")
    return shipped


def urdf_keys(cfg: Config) -> list[tuple[str, str]]:
    """(config key, URDF) of every robot model the config names."""
    key = "robot.urdf" if cfg.robot.urdf is not None else "physics.urdf"
    out = [(key, robot_urdf(cfg))] if not cfg.team.robots or any(
        g.urdf is None for g in cfg.team.robots) else []
    out += [(f"team.robots[{i}].urdf", g.urdf) for i, g in enumerate(cfg.team.robots)
            if g.urdf is not None]
    return out


def check_urdfs(cfg: Config, source: str) -> None:
    """Every URDF of ``cfg`` exists: else a :class:`ConfigError` naming ``source`` and the key."""
    for key, urdf in urdf_keys(cfg):
        try:
            resolve_urdf(urdf)
        except FileNotFoundError as exc:
            raise ConfigError(f"{source}: {key}: {exc}") from None


def urdf_wheel_radius(urdf: Path) -> float:
    """The wheel radius (m) written in the URDF (the radius the controller believes)."""
    root = ET.parse(urdf).getroot()
    for link in root.iter("link"):
        if "wheel" in link.get("name", ""):
            for shape in ("cylinder", "sphere"):
                geom = link.find(f"collision/geometry/{shape}")
                if geom is not None:
                    return float(geom.get("radius", "nan"))
    raise ValueError(f"{urdf}: no wheel link with a cylinder or sphere collision shape")


def wheel_radius_min(cfg: Config) -> float:
    """The smallest plausible true wheel radius (m) of a ``wheel_radius`` profile on the
    robot of ``cfg``: :data:`~mrta.config.WHEEL_RADIUS_MIN_SHARE` x its URDF's radius."""
    return WHEEL_RADIUS_MIN_SHARE * urdf_wheel_radius(resolve_urdf(robot_urdf(cfg)))


def check_profile_values(cfg: Config, source: str) -> None:
    """The ``wheel_radius`` values of physical profiles (``profiles.robots`` and, when values
    are drawn from it, ``profiles.ranges.wheel_radius``) are at least
    :func:`wheel_radius_min`: else a :class:`ConfigError` naming ``source`` and the key.
    With ``profiles.target_ratio`` the drawn values are solved instead (within the bound)."""
    pr = cfg.profiles
    if pr.mode != "physical":
        return
    listed = [r for r in pr.robots if r.profile == "wheel_radius"]
    fixed = [(f"profiles.robots[{pr.robots.index(r)}].value", r.value) for r in listed
             if r.value is not None]
    drawn = pr.target_ratio is None and (
        "wheel_radius" in pr.draw or any(r.value is None for r in listed))
    if not fixed and not drawn:
        return
    try:
        lo = wheel_radius_min(cfg)
    except (FileNotFoundError, ValueError, ET.ParseError) as exc:
        raise ConfigError(f"{source}: profiles: wheel_radius needs the URDF's wheel radius: {exc}") from None
    if drawn:
        fixed.insert(0, ("profiles.ranges.wheel_radius", min(pr.ranges.wheel_radius)))
    for key, value in fixed:
        if value < lo:
            raise ConfigError(f"{source}: {key}: expected a true wheel radius >= {lo:g} m "
                              f"({WHEEL_RADIUS_MIN_SHARE:g} x the URDF's {lo / WHEEL_RADIUS_MIN_SHARE:g} m: "
                              f"a smaller wheel is a different robot), got {value:g}")
