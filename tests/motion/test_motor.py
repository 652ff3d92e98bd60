"""Pure DC-motor and linear-battery laws (no PyBullet stepping)."""

from __future__ import annotations

import pytest

from mrta.motion.physics.motor import BatteryDrive, DCMotor, LinearBattery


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


def test_linear_battery_voltage() -> None:
    b = LinearBattery(capacity=100.0, e0=5.0, e1=7.0, resistance=0.2)
    assert b.voltage(0.0, 0.0) == pytest.approx(12.0)
    assert b.voltage(50.0, 0.0) == pytest.approx(8.5)
    assert b.voltage(100.0, 0.0) == pytest.approx(5.0)
    assert b.voltage(500.0, 0.0) == pytest.approx(5.0)  # clipped at empty
    assert b.voltage(0.0, 5.0) == pytest.approx(11.0)  # internal resistance sag r*i


def test_battery_drive_loses_torque_as_charge_is_drawn() -> None:
    drive = BatteryDrive(LinearBattery(capacity=100.0), electronics_current=1.0)
    fresh = drive.update((20.0, 20.0), (0.0, 0.0), (20.0, 20.0), 0.0)
    assert fresh[0] > 0.1
    for _ in range(100):  # 100 s at ~1 A
        late = drive.update((15.0, 15.0), (0.0, 0.0), (20.0, 20.0), 1.0)
    assert drive.charge == pytest.approx(100.0, rel=0.01)
    assert drive.voltage < 6.0
    assert late[0] == 0.0 and late[1] == 0.0  # 15 rad/s is above V/Ke at ~5 V
