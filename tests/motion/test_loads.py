"""The resistive loads, the drivetrain and the surfaces acting through the PyBullet physics."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

from mrta.config import (
    Config,
    PhysicsConfig,
    RecoveryConfig,
    RobotConfig,
    RobotProfile,
    config_from_dict,
)
from mrta.motion.base import Completion, Failure, MotionParams, Task, WorldSpec
from mrta.motion.physics import PhysicsBackend
from mrta.motion.physics.client import project_root
from mrta.world.surfaces import CELL, Ground, SurfaceZone, make_ground, surface_of

SIZE = 50.0


def uniform_ground(c_rr: float) -> Ground:
    """The whole arena under one zone of rolling-resistance coefficient ``c_rr``."""
    cfg = config_from_dict({"arena": {"size": SIZE, "surfaces": {"zones": [
        {"kind": "box", "x": SIZE / 2, "y": SIZE / 2, "length": 2 * SIZE, "width": 2 * SIZE,
         "surface": "concrete", "c_rr": c_rr}]}}})
    return make_ground(0, cfg.arena)


def drive(physics: PhysicsConfig, profile: RobotProfile | None, ground: Ground | None,
          length: float, dwell: float = 0.0) -> tuple[float, PhysicsBackend]:
    """Time (s) one robot takes for a straight leg of ``length`` m (plus dwell); the
    backend is returned open (for its drivetrain state) and must be closed."""
    b = PhysicsBackend(physics, ground=ground)
    spec = WorldSpec(np.array([[5.0, SIZE / 2, 0.0]]), np.ones((1, 1)), SIZE, MotionParams(),
                     profiles=(profile,))
    b.reset(spec)
    b.assign(0, Task(0, 0, 5.0 + length, SIZE / 2, dwell, 0.0), 0)
    events = b.run_until_idle(600.0)
    (done,) = [e for e in events if isinstance(e, Completion)]
    return done.time, b


def heavy_urdf(tmp_path: Path, mass: float) -> str:
    """The diffbot with a chassis of ``mass`` kg (inertia scaled with it)."""
    text = (project_root() / "models" / "diffbot.urdf").read_text()
    scale = mass / 2.0

    def inertia(m: re.Match[str]) -> str:
        return f'{m.group(1)}="{float(m.group(2)) * scale:.6g}"'

    head, rest = text.split('<link name="left_wheel">', 1)
    head = head.replace('<mass value="2.0"/>', f'<mass value="{mass}"/>')
    head = re.sub(r'(i[xyz]{2})="([0-9.]+)"', inertia, head)
    out = tmp_path / f"heavy{mass:g}.urdf"
    out.write_text(head + '<link name="left_wheel">' + rest)
    return str(out)


def test_ground_lookup_and_zone_order() -> None:
    grass, gravel = surface_of("grass"), surface_of("gravel")
    zones = (SurfaceZone("box", 10.0, 10.0, 4.0, 4.0, 0.0, grass),
             SurfaceZone("disc", 12.0, 10.0, 2.0, 2.0, 0.0, gravel))  # later zone wins
    g = Ground(surface_of("concrete"), zones, 20.0)
    assert g.surfaces[g.index(9.0, 10.0)] == grass
    assert g.surfaces[g.index(12.0, 10.0)] == gravel
    assert g.index(3.0, 3.0) == 0 and g.index(-1.0, 5.0) == 0 and g.index(25.0, 5.0) == 0
    share = g.share()
    assert share["grass"] == pytest.approx((16.0 - np.pi / 2) / 400.0, abs=4 * CELL / 20.0)


def test_generated_zones_follow_the_seed_and_density() -> None:
    cfg = config_from_dict({"arena": {"surfaces": {"density": 0.2}}})
    a, b = make_ground(0, cfg.arena), make_ground(0, cfg.arena)
    assert a.zones == b.zones and a.zones != make_ground(1, cfg.arena).zones
    assert sum(z.area for z in a.zones) >= 0.2 * 50.0 ** 2
    assert {z.surface.name for z in a.zones} <= {"carpet", "gravel", "grass"}


def test_rolling_resistance_slows_a_torque_limited_robot_more_on_a_longer_leg() -> None:
    """A robot whose motor line binds at cruise (a battery at 30 % charge: ~7 V, no-load
    speed below the nominal 20 rad/s) loses top speed to rolling resistance, so its extra
    time grows with the leg: not an acceleration cost paid once per leg. (The caster's
    friction, which scales with c_rr too, is off: the wheels' law alone.)"""
    base = Config().physics
    physics = dataclasses.replace(base, drivetrain=dataclasses.replace(base.drivetrain,
                                                                       caster_c_rr=0.0))
    low = RobotProfile(0, "battery", 5000.0, soc=0.3)
    extra = []
    for length in (4.0, 24.0):
        times = []
        for c_rr in (0.0, 0.06):
            t, b = drive(physics, low, uniform_ground(c_rr), length)
            b.close()
            times.append(t)
        extra.append(times[1] - times[0])
    short, long_ = extra
    assert short > 0.0
    assert long_ > 3.0 * short  # measured 0.37 s and 2.33 s


def test_battery_drains_faster_under_payload(tmp_path: Path) -> None:
    """Battery current is motor power over voltage plus electronics: the same leg on a
    robot 15 kg heavier (more rolling resistance, more torque to accelerate) draws more."""
    physics = Config().physics
    profile = RobotProfile(0, "battery", 2000.0)
    drawn = []
    for urdf in (physics.urdf, heavy_urdf(tmp_path, 17.0)):
        _, b = drive(dataclasses.replace(physics, urdf=urdf), profile, None, 20.0)
        drawn.append(b._bots[0].state.drive.charge)  # noqa: SLF001
        b.close()
    light, heavy = drawn
    assert heavy > light * 1.15  # measured 22.4 vs 30.0 A s (electronics alone ~20 A s)


def test_heating_motor_loses_torque_while_driving_and_recovers_at_rest() -> None:
    """hot_motor as configured (a gearbox dragging with 0.2 N m per wheel, the datasheet
    thermal constants): driving 40 m legs back and forth heats the winding and lowers the
    motor's torque at speed; a long dwell at rest cools it back."""
    b = PhysicsBackend(Config().physics)
    try:
        spec = WorldSpec(np.array([[5.0, SIZE / 2, 0.0]]), np.ones((1, 1)), SIZE, MotionParams(),
                         profiles=(RobotProfile(0, "hot_motor", 0.2),))
        b.reset(spec)
        drive_ = b._bots[0].state.drive  # noqa: SLF001
        cold = drive_.motor.torque_limit(12.0, 20.0, 25.0, drive_.resistance)
        for k in range(4):  # about 180 s of driving
            b.assign(0, Task(k, 0, 45.0 if k % 2 == 0 else 5.0, SIZE / 2, 0.0, 0.0), 0)
            assert any(isinstance(e, Completion) for e in b.run_until_idle(1000.0))
        hot_t = drive_.temperature
        hot = drive_.motor.torque_limit(12.0, 20.0, 25.0, drive_.resistance)
        b.assign(0, Task(4, 0, 45.0, SIZE / 2, 3000.0, 0.0), 0)  # one more leg, then 3000 s at rest
        b.run_until_idle(4000.0)
        rested_t = drive_.temperature
    finally:
        b.close()
    assert hot_t > 30.0 and hot < 0.97 * cold  # measured 34.7 C, 0.189 against 0.200 N m
    assert rested_t < 20.0 + 0.2 * (hot_t - 20.0)


def test_recording_draws_each_surface_as_flat_shapes() -> None:
    from mrta.recording.writers import Box, Cylinder, surface_shapes

    grass, gravel = surface_of("grass"), surface_of("gravel")
    zones = (SurfaceZone("box", 10.0, 10.0, 4.0, 2.0, 0.5, grass),
             SurfaceZone("disc", 12.0, 10.0, 3.0, 3.0, 0.0, gravel),
             SurfaceZone("disc", 2.0, 3.0, 1.0, 1.0, 0.0, grass))
    shapes = surface_shapes(zones)
    assert sorted(shapes) == ["grass", "gravel"] and len(shapes["grass"]) == 2
    box, disc = shapes["grass"]
    assert isinstance(box, Box) and box.half[:2] == (2.0, 1.0) and box.yaw == 0.5
    assert isinstance(disc, Cylinder) and disc.radius == 0.5 and disc.height < 0.01


def test_a_robot_too_weak_for_a_zone_stops_at_its_edge() -> None:
    """A weak motor (0.031 N m: enough for the concrete floor's rolling resistance and
    gearbox friction, ~0.018 N m per wheel, not for grass's, ~0.043 N m) driving straight
    from the floor into grass is braked by the resistance within a metre or so of the
    edge (a wheel its motor cannot turn is braked: it does not roll free) and stalls there;
    its limits are re-evaluated when the surface under it changes
    although its command (below the knee speed) does not."""
    cfg = config_from_dict({"arena": {"size": 30.0, "surfaces": {"zones": [
        {"kind": "box", "x": 15.0, "y": 15.0, "length": 4.0, "width": 6.0,
         "surface": "grass"}]}}})  # grass from x = 13 m to 17 m
    physics = dataclasses.replace(Config().physics, stall_time=3.0)
    b = PhysicsBackend(physics, ground=make_ground(0, cfg.arena),
                       robot=RobotConfig(recovery=RecoveryConfig(max_recoveries=0)))
    try:
        b.reset(WorldSpec(np.array([[5.0, 15.0, 0.0]]), np.ones((1, 1)), 30.0, MotionParams(),
                          profiles=(RobotProfile(0, "weak_motor", 0.031),)))
        b.assign(0, Task(0, 0, 25.0, 15.0, 0.0, 0.0), 0)
        (event,) = b.run_until_idle(120.0)
        x = b._pose(0)[0]
    finally:
        b.close()
    assert isinstance(event, Failure) and event.reason == "stall"
    # measured 13.91 m; 14.39 m when such a wheel rolled free (limit 0), 24.9 m (crossed)
    # when the limits kept the floor's resistance
    assert 13.0 < x < 14.15
