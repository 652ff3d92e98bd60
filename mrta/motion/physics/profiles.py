"""Physical robot profiles and resistive loads applied to PyBullet bodies.

Every body (:func:`apply_profile`) gets the documented loads of docs/physics.md: rolling
resistance at each wheel (a resisting torque ``C_rr N r``, ``N`` the wheel's static normal
force from the body's mass distribution, folded into the motor's torque limit by
:class:`~mrta.motion.physics.motor.WheelDrive`: Bullet's own contact rolling friction
gives that torque too but makes torque-limited robots depend on the step, 9.7 % against
1 % without it), gearbox friction (viscous as joint damping, Coulomb folded into the
torque limit like rolling resistance), caster friction (sliding friction
``caster_c_rr C_rr``: a swivel caster resisting with ``C_rr N`` in any direction), and
PyBullet's default numerical damping removed. The surface under each wheel and the caster
sets ``C_rr`` and the tyre friction (:func:`set_contacts`). Each profile (see
:class:`mrta.config.RobotProfile`) changes one documented physical parameter; none is a
time multiplier, and the robot's bid keeps coming from the shared nominal estimator:

- ``payload``: ``value`` kg added to the chassis mass (inertia scaled with the mass): more
  normal force, so more rolling resistance, and slower acceleration and turns.
- ``weak_motor``: the motor driver's current limit gives ``value`` N m instead of the URDF's.
- ``wheel_radius``: the wheels' true radius is ``value`` m (the caster is moved so the
  chassis stays level); the controller still converts speeds with the believed URDF radius.
- ``low_traction``: tyre friction coefficient ``value`` on the default floor (scaled on
  other surfaces by their friction over the default floor's).
- ``battery``: the motors run from a linear battery of capacity ``value`` A s.
- ``tyre``: the tyres' rolling-resistance coefficient on the default floor is ``value``
  (worn or under-inflated); every surface's ``C_rr`` is scaled by value / default c_rr.
- ``aged_battery``: a battery of state of health ``value``: capacity ``value`` x
  ``drivetrain.battery_capacity`` and internal resistance ``R0 (1 + 2.5 (1 - value))``.
- ``hot_motor``: a dragging gearbox (dried or contaminated lubricant, a worn bearing): its
  Coulomb friction per wheel is ``value`` N m instead of ``drivetrain.coulomb_friction``.
  The motor carries that torque's current all the time it turns, the winding heats with
  ``I^2 R`` through the two-node thermal model of
  :class:`~mrta.motion.physics.motor.Thermal` (datasheet constants in ``drivetrain``),
  its resistance rises, the torque at speed falls; at rest it cools and recovers.

A plugin adds a profile through entry-point group ``mrta.profiles`` (:class:`ProfilePlugin`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import pybullet as p

from mrta.config import DrivetrainConfig, RobotProfile
from mrta.motion.physics.diffbot import RobotModel
from mrta.motion.physics.motor import (
    DCMotor,
    LinearBattery,
    Thermal,
    WheelDrive,
    rolling_resistance_torque,
)
from mrta.names import PROFILE_KINDS
from mrta.registry import plugin
from mrta.robots import urdf_wheel_radius
from mrta.world.surfaces import SURFACE_PRESETS, Surface

#: the default floor the profiles' values refer to (tyre c_rr, low_traction friction)
DEFAULT_FLOOR = SURFACE_PRESETS["concrete"]
AGED_RESISTANCE_GROWTH = 2.5  # internal resistance R0 (1 + 2.5 (1 - state of health))


@dataclass
class BodyState:
    """What the backend keeps per robot body: wheel torque limits last sent (left, right)
    in N m, the axle height when standing (m, the true wheel radius), the drivetrain, the
    tyres' scales of the surface's c_rr and friction, the true wheel radius (m) and the
    surface index under (left wheel, right wheel, caster); normal: each wheel's static
    normal force, N."""

    forces: list[float]
    height: float
    drive: WheelDrive
    crr_scale: float = 1.0
    mu_scale: float = 1.0
    radius: float = 0.05
    normal: float = 0.0
    contact: list[int] = dataclasses.field(default_factory=lambda: [-1, -1, -1])


def body_urdf(urdf: Path, profile: RobotProfile | None) -> Path:
    """The URDF to load for a robot: ``urdf`` itself, or for ``wheel_radius`` a variant
    (cached in the temp folder) with wheels of the true radius and the caster moved up
    or down by the radius change."""
    if profile is None or profile.profile != "wheel_radius":
        return urdf
    assert profile.value is not None
    radius = float(profile.value)
    tree = ET.parse(urdf)
    root = tree.getroot()
    shift = urdf_wheel_radius(urdf) - radius
    for link in root.iter("link"):
        if "wheel" in link.get("name", ""):
            for geom in (*link.iter("cylinder"), *link.iter("sphere")):
                geom.set("radius", f"{radius:.6g}")
    for joint in root.iter("joint"):
        origin = joint.find("origin")
        if "caster" in joint.get("name", "") and origin is not None:
            x, y, z = (float(v) for v in origin.get("xyz", "0 0 0").split())
            origin.set("xyz", f"{x:.6g} {y:.6g} {z + shift:.6g}")
    text = ET.tostring(root, encoding="unicode")
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    folder = Path(tempfile.gettempdir()) / "mrta_urdf"
    folder.mkdir(exist_ok=True)
    out = folder / f"{urdf.stem}_r{radius:.4f}_{digest}.urdf"
    if not out.exists():
        tmp = out.with_suffix(f".{digest}.tmp")
        tmp.write_text(text, encoding="utf-8")
        tmp.replace(out)  # atomic: parallel workers may write the same file
    return out


def make_drive(model: RobotModel, profile: RobotProfile | None, dc: DrivetrainConfig) -> WheelDrive:
    """The drivetrain of a body: the configured motor with the URDF's current limit (or
    ``weak_motor``'s), on a battery or the fixed supply; ``hot_motor``'s gearbox drags
    (Coulomb friction ``value``) and its winding temperature is integrated."""
    kind = profile.profile if profile is not None else None
    value = float(profile.value) if profile is not None and profile.value is not None else 0.0
    limit = value if kind == "weak_motor" else model.max_torque
    motor = DCMotor(kt=dc.kt, ke=dc.ke, resistance=dc.resistance, max_torque=limit)
    battery = None
    if kind == "battery":
        battery = LinearBattery(capacity=value, resistance=dc.battery_resistance)
    elif kind == "aged_battery":
        battery = LinearBattery(capacity=value * dc.battery_capacity,
                                resistance=dc.battery_resistance
                                * (1.0 + AGED_RESISTANCE_GROWTH * (1.0 - value)))
    thermal, coulomb = None, dc.coulomb_friction
    if kind == "hot_motor":
        coulomb = value
        thermal = Thermal(dc.winding_housing_resistance, dc.housing_ambient_resistance,
                          dc.winding_time_constant, dc.motor_time_constant, dc.ambient)
    soc = profile.soc if profile is not None and profile.soc is not None else 1.0
    return WheelDrive(motor, dc.supply_voltage, battery, thermal, coulomb,
                      dc.viscous_friction, dc.electronics_current, soc)


def apply_profile(cid: int, body: int, model: RobotModel, profile: RobotProfile | None,
                  height: float, drivetrain: DrivetrainConfig | None = None) -> BodyState:
    """Give the loaded ``body`` its loads and change it as ``profile`` says; ``model`` is
    the body's own model (its true geometry), ``height`` its axle height standing (m).
    The contact coefficients follow with :func:`set_contacts`."""
    dc = drivetrain or DrivetrainConfig()
    for link in model.links:  # the documented loads replace PyBullet's numerical damping
        p.changeDynamics(body, link, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
    for j in model.drive_joints or model.wheel_joints:
        p.changeDynamics(body, j, jointDamping=dc.viscous_friction, physicsClientId=cid)
    drive = make_drive(model, profile, dc)
    state = BodyState([drive.motor.max_torque] * 2, height, drive,
                      radius=model.geometry.wheel_radius)
    if profile is None:
        return state
    assert profile.value is not None, "profile values are drawn before the physics"
    value = float(profile.value)
    kind = profile.profile
    if kind == "payload":
        info = p.getDynamicsInfo(body, -1, physicsClientId=cid)
        mass, inertia = float(info[0]), info[2]
        scale = (mass + value) / mass
        p.changeDynamics(body, -1, mass=mass + value,
                         localInertiaDiagonal=[float(i) * scale for i in inertia],
                         physicsClientId=cid)
    elif kind == "low_traction":
        state.mu_scale = value / DEFAULT_FLOOR.friction
    elif kind == "tyre":
        state.crr_scale = value / DEFAULT_FLOOR.c_rr
    elif kind not in PROFILE_KINDS:  # a plugin (wheel_radius is in the URDF variant)
        before = list(state.forces)
        profile_plugin(kind).apply(cid, body, model, value, state)
        if state.forces != before:  # it set the wheels' torque limit: the motor's current limit
            state.drive.set_current_limit(min(state.forces))
    state.normal = wheel_normal_force(cid, body, model)
    return state


def wheel_normal_force(cid: int, body: int, model: RobotModel, gravity: float = 9.81) -> float:
    """Static normal force (N) on each drive wheel standing on flat ground: the moment
    balance of the links' masses about the axle, the caster carrying ``M g x_com / x_c``."""
    masses, moment = 0.0, 0.0
    for link in model.links:
        info = p.getDynamicsInfo(body, link, physicsClientId=cid)
        m = float(info[0])
        if link == -1:
            x = model.com_offset[0]
        elif link == model.caster[0]:
            x = model.caster[1]
        else:
            x = 0.0  # the wheels sit on the axle
        masses += m
        moment += m * x
    caster = moment / model.caster[1] if model.caster[0] >= 0 and model.caster[1] else 0.0
    n = len(model.drive_joints)
    return 0.5 * gravity * (masses - caster) if n <= 2 else gravity * (masses - caster) / n


class ProfilePlugin(Protocol):
    """What a plugin registers in entry-point group ``mrta.profiles``: the draw range and
    the plausibility bound of its ``value`` (in its own unit), and how it changes a body."""

    value_range: tuple[float, float]
    value_max: float

    def apply(self, cid: int, body: int, model: RobotModel, value: float, state: BodyState) -> None:
        """Change the loaded ``body`` of physics client ``cid``: its dynamics (PyBullet
        calls with ``physicsClientId=cid``) and/or ``state.forces`` (the wheels' torque
        limit, N m: it becomes the motor's current limit) or ``state.drive`` / ``state.crr_scale``;
        ``model`` is the body's geometry."""
        ...


def profile_plugin(kind: str) -> ProfilePlugin:
    """The installed plugin profile ``kind``; KeyError naming the installed ones otherwise."""
    return plugin("profile", kind)  # type: ignore[no-any-return]


def set_contacts(cid: int, body: int, model: RobotModel, state: BodyState,
                 surfaces: tuple[Surface, ...], under: tuple[int, int, int],
                 caster_c_rr: float) -> None:
    """Set the contact coefficients of the wheels and the caster for the surfaces
    ``surfaces[under[k]]`` under (left wheel, right wheel, caster); only what changed.
    The ground has friction 1, so Bullet's combined friction (the product) is the link's
    own. A wheel's rolling resistance ``C_rr N r`` goes to the drive's torque limit."""
    contact = state.contact
    for k, link in enumerate((*model.wheel_joints, model.caster[0])):
        idx = under[k]
        if contact[k] == idx or link < 0:
            continue
        contact[k] = idx
        surf = surfaces[idx]
        if k < 2:
            for wheel in (link, *model.drive_joints[2 + k::2]):  # a skid-steer's side turns as one
                p.changeDynamics(body, wheel, lateralFriction=surf.friction * state.mu_scale,
                                 physicsClientId=cid)
            state.drive.rolling[k] = rolling_resistance_torque(
                surf.c_rr * state.crr_scale, state.normal, state.radius)
        else:
            p.changeDynamics(body, link, lateralFriction=surf.c_rr * caster_c_rr,
                             physicsClientId=cid)
