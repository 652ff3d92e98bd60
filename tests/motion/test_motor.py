"""Pure drivetrain laws (no PyBullet): motor line, gearbox friction, rolling resistance,
winding heating, battery current and the per-robot drive that combines them."""

from __future__ import annotations

import numpy as np
import pytest

from mrta.motion.physics.motor import (
    DCMotor,
    LinearBattery,
    Thermal,
    WheelDrive,
    battery_current,
    gearbox_friction,
    rolling_resistance_torque,
    thermal_step,
    winding_resistance,
)


def test_motor_torque_speed_line() -> None:
    m = DCMotor(kt=0.4, ke=0.4, resistance=8.0, max_torque=10.0)
    # tau = (Kt/R)(V - Ke*omega) while driving forward
    assert m.torque_limit(12.0, 20.0, 25.0) == pytest.approx(0.05 * (12.0 - 8.0))
    assert m.torque_limit(12.0, 30.0, 35.0) == pytest.approx(0.0)  # no-load speed V/Ke
    assert m.torque_limit(6.0, 20.0, 25.0) == 0.0  # beyond the no-load speed: nothing
    # braking: the driver reverses the voltage, back-EMF adds
    assert m.torque_limit(12.0, 20.0, 0.0) == pytest.approx(0.05 * (12.0 + 8.0))
    assert DCMotor(max_torque=0.25).torque_limit(12.0, 0.0, 5.0) == 0.25  # current limit
    assert m.current(0.2) == pytest.approx(0.5)
    # a hotter winding (higher R) gives less torque at speed
    assert m.torque_limit(12.0, 20.0, 25.0, resistance=12.0) == pytest.approx(0.4 / 12.0 * 4.0)


def test_resistive_laws() -> None:
    assert rolling_resistance_torque(0.02, 12.0, 0.05) == pytest.approx(0.012)
    assert gearbox_friction(20.0, 0.01, 2e-4) == pytest.approx(0.014)
    assert gearbox_friction(-20.0, 0.01, 2e-4) == pytest.approx(-0.014)
    assert gearbox_friction(0.0, 0.01, 2e-4) == 0.0
    assert winding_resistance(8.0, 120.0) == pytest.approx(8.0 * (1.0 + 0.0039 * 100.0))
    assert battery_current(24.0, 12.0, 1.0) == pytest.approx(3.0)
    assert battery_current(-5.0, 12.0, 1.0) == pytest.approx(1.0)  # no regeneration


def test_thermal_step_is_the_two_node_model() -> None:
    """The exact step agrees with the matrix exponential of the winding-housing-ambient
    network, reaches the datasheet steady state heat (R_wh + R_ha) and cools back."""
    from scipy.linalg import expm

    th = Thermal()  # maxon RE 25: 3.1 K/W, 14 K/W, 12 s, 612 s
    a, c_h = 1.0 / th.tau_w, th.tau_m / th.r_ha
    conduction = np.array([[-a, a], [1.0 / (c_h * th.r_wh), -1.0 / (c_h * th.r_wh) - 1.0 / th.tau_m]])
    steady = np.array([2.0 * (th.r_wh + th.r_ha), 2.0 * th.r_ha])
    start = np.array([5.0, 1.0])
    for dt in (0.03, 10.0, 300.0):
        expected = 20.0 + steady + expm(conduction * dt) @ (start - steady)
        assert thermal_step(25.0, 21.0, 2.0, th, dt) == pytest.approx(tuple(expected), rel=1e-9)
    w, h = thermal_step(20.0, 20.0, 2.0, th, 1.0e5)
    assert (w, h) == pytest.approx((20.0 + 2.0 * 17.1, 20.0 + 2.0 * 14.0))
    assert thermal_step(w, h, 0.0, th, 1.0e5) == pytest.approx((20.0, 20.0))


def test_linear_battery_voltage() -> None:
    b = LinearBattery(capacity=100.0, e0=5.0, e1=7.0, resistance=0.2)
    assert b.voltage(0.0, 0.0) == pytest.approx(12.0)
    assert b.voltage(50.0, 0.0) == pytest.approx(8.5)
    assert b.voltage(100.0, 0.0) == pytest.approx(5.0)
    assert b.voltage(500.0, 0.0) == pytest.approx(5.0)  # clipped at empty
    assert b.voltage(0.0, 5.0) == pytest.approx(11.0)  # internal resistance sag r*i


def test_battery_drains_faster_under_load() -> None:
    """Battery current is electrical power over voltage: a wheel that has to push a load
    (more torque at the same speed) draws more charge."""
    def drawn(torque: float) -> float:
        drive = WheelDrive(DCMotor(), battery=LinearBattery(capacity=1000.0), electronics_current=0.5)
        for k in range(1, 101):
            drive.update((20.0, 20.0), (torque, torque), (20.0, 20.0), float(k))
        return drive.charge

    light, loaded = drawn(0.01), drawn(0.1)
    assert light > 50.0  # the electronics alone: 0.5 A for 100 s
    assert loaded > light * 1.5


def test_initial_state_of_charge() -> None:
    drive = WheelDrive(DCMotor(), battery=LinearBattery(capacity=100.0), soc=0.5)
    assert drive.voltage == pytest.approx(5.0 + 3.5 - 0.2 * drive.current)
    drive.set_soc(1.0)
    assert drive.charge == 0.0


def test_heating_motor_torque_falls_during_driving_and_recovers_at_rest() -> None:
    """hot_motor's law with its real constants (datasheet thermal model, the default
    motor): a gearbox dragging with 0.2 N m per wheel makes the motor carry ~0.5 A while it
    cruises, the winding heats, the torque at speed falls; at rest it cools and recovers.
    The healthy gearbox (0.012 N m) on the same drive hardly warms."""
    def cruise(coulomb: float, seconds: float) -> WheelDrive:
        drive = WheelDrive(DCMotor(), thermal=Thermal(), coulomb=coulomb)
        viscous = 3.2e-4 * 20.0  # what the physics' motor applies at 20 rad/s (joint damping)
        for k in range(1, int(seconds / 0.1) + 1):
            drive.update((20.0, 20.0), (viscous, viscous), (20.0, 20.0), 0.1 * k)
        return drive

    def at_speed(drive: WheelDrive) -> float:  # the motor's torque at 20 rad/s now, N m
        return drive.motor.torque_limit(12.0, 20.0, 25.0, drive.resistance)

    cold = at_speed(WheelDrive(DCMotor(), thermal=Thermal(), coulomb=0.2))
    healthy = cruise(0.012, 600.0)
    assert healthy.temperature < 20.5  # measured 20.2 C
    dragging = cruise(0.2, 600.0)  # ten minutes of cruising
    assert dragging.temperature > 40.0 and dragging.housing > 33.0  # measured 45.7 / 38.7 C
    assert at_speed(dragging) < 0.95 * cold  # measured 0.182 against 0.200 N m
    t = 600.0
    for _ in range(60):  # an hour at rest
        t += 60.0
        dragging.update((0.0, 0.0), (0.0, 0.0), (0.0, 0.0), t)
    assert dragging.temperature == pytest.approx(20.0, abs=0.5)
    assert at_speed(dragging) == pytest.approx(cold, rel=0.01)


def test_coulomb_friction_is_folded_into_the_torque_limit() -> None:
    drive = WheelDrive(DCMotor(), coulomb=0.01)
    line = DCMotor().torque_limit(12.0, 20.0, 25.0)
    assert drive.limits(20.0, 25.0) == pytest.approx(line - 0.01)  # driving: friction costs
    assert drive.limits(20.0, 0.0) == pytest.approx(0.25 + 0.01)  # braking: it helps
    assert drive.motor_torque(20.0, 0.05) == pytest.approx(0.06)


def test_a_resistance_above_the_motor_torque_brakes_the_wheel() -> None:
    """When the resisting torques exceed what the motor gives, the limit handed to the
    velocity motor is negative (the wheel is braked toward rest with that torque), below
    the knee speed and above it, instead of 0 (a wheel rolling free)."""
    drive = WheelDrive(DCMotor(max_torque=0.03), coulomb=0.01)
    drive.rolling = [0.03, 0.005]  # left wheel on grass, right on the floor
    left, right = drive.pair_flat_limits(20.0, 20.0, 20.0, 20.0)
    assert left == pytest.approx(0.03 - 0.04) and right == pytest.approx(0.03 - 0.015)
    # above the knee (28.5 rad/s): the line gives 0.02 N m at 29 rad/s
    assert drive.limits(29.0, 29.0, 0) == pytest.approx(0.02 - 0.04)
    assert drive.limits(29.0, 29.0, 1) == pytest.approx(0.02 - 0.015)


def test_a_motor_stalled_against_a_resistance_draws_its_stall_current_and_heats() -> None:
    """A wheel its motor pushes but cannot turn (a weak or hot motor on grass: the
    resistance beats the motor, the wheel is braked, the physics applies the brake) stalls
    the motor at its current limit: the battery delivers the stall current's I^2 R and the
    winding heats. Commanded to stand, the same wheel draws nothing; a wheel at rest pushing
    against a lesser resistance (e.g. an obstacle) delivers what the physics applied plus
    the resistance it overcomes first."""
    def stuck(target: float, seconds: float = 30.0) -> WheelDrive:
        drive = WheelDrive(DCMotor(), thermal=Thermal(), coulomb=0.22,
                           battery=LinearBattery(capacity=7200.0), electronics_current=1.0)
        drive.rolling = [0.06, 0.06]  # 0.28 N m against a 0.25 N m current limit: braked
        assert drive.limits(0.0, target) < 0.0 or target == 0.0
        for k in range(1, int(seconds * 60) + 1):
            drive.update((0.0, 0.0), (0.0, 0.0), (target, target), k / 60.0)
        return drive

    pushing, standing = stuck(20.0), stuck(0.0)
    stall = 0.25 / 0.4  # A per motor at the current limit
    power = 2.0 * stall * stall * pushing.resistance
    assert pushing.current == pytest.approx(power / pushing.voltage + 1.0, rel=0.02)  # ~1.56 A
    assert pushing.temperature > 28.0  # measured 29.9 C after 30 s
    assert standing.current == pytest.approx(1.0) and standing.temperature == pytest.approx(20.0)
    assert stuck(-20.0).current == pytest.approx(pushing.current)  # either direction
    free = WheelDrive(DCMotor(), coulomb=0.05)
    assert free.motor_torque(0.0, 0.1, 0, 20.0) == pytest.approx(0.15)  # pushing a wall
    assert free.motor_torque(0.0, 0.1, 0, 0.0) == pytest.approx(0.1)  # holding at rest
