"""Pure tests of the waypoint controller (no PyBullet)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrta.estimator import wrap_angle as wrap
from mrta.motion.physics.controller import (
    ControllerGains,
    DriveGeometry,
    control,
    nominal_progress,
    unicycle_to_wheels,
)

GEOM = DriveGeometry(wheel_radius=0.05, axle_length=0.26, max_wheel_speed=30.0)
GAINS = ControllerGains(speed=1.0, turn_rate=1.0)


def _body(left: float, right: float) -> tuple[float, float]:
    """Wheel speeds (rad/s) -> (v m/s, w rad/s)."""
    r, b = GEOM.wheel_radius, GEOM.axle_length
    return r * (left + right) / 2, r * (right - left) / b


def test_wrap() -> None:
    assert wrap(0.0) == 0.0
    assert wrap(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert -math.pi <= wrap(math.pi) < math.pi


def test_unicycle_to_wheels_straight_spin_and_saturation() -> None:
    assert unicycle_to_wheels(1.0, 0.0, GEOM, 30.0) == pytest.approx((20.0, 20.0))
    left, right = unicycle_to_wheels(0.0, 1.0, GEOM, 30.0)
    assert left == pytest.approx(-right) and right > 0
    left, right = unicycle_to_wheels(2.0, 1.0, GEOM, 30.0)  # too fast: scaled down
    assert max(abs(left), abs(right)) == pytest.approx(30.0)
    assert left / right == pytest.approx((2.0 - 0.13) / (2.0 + 0.13))


def test_large_heading_error_turns_in_place_at_turn_rate() -> None:
    left, right, turning, dist, err = control(0, 0, 0, 0, 5, True, 1.0, GAINS, GEOM)
    v, w = _body(left, right)
    assert turning and v == pytest.approx(0.0) and w == pytest.approx(1.0)
    assert dist == pytest.approx(5.0) and err == pytest.approx(math.pi / 2)
    left, right, turning, *_ = control(0, 0, 0, 0, -5, True, 1.0, GAINS, GEOM)
    assert _body(left, right)[1] == pytest.approx(-1.0)


def test_aligned_drives_at_cruise_speed_and_slows_near_target() -> None:
    left, right, turning, *_ = control(0, 0, 0, 10, 0, True, 1.0, GAINS, GEOM)
    assert not turning and _body(left, right) == pytest.approx((1.0, 0.0))
    near = _body(*control(0, 0, 0, 0.2, 0, False, 1.0, GAINS, GEOM)[:2])[0]
    nearer = _body(*control(0, 0, 0, 0.05, 0, False, 1.0, GAINS, GEOM)[:2])[0]
    assert 0 < nearer < near < 1.0
    assert nearer == pytest.approx(GAINS.min_speed_fraction)


def test_factor_divides_every_speed_limit() -> None:
    v1, _ = _body(*control(0, 0, 0, 10, 0, False, 1.0, GAINS, GEOM)[:2])
    v2, _ = _body(*control(0, 0, 0, 10, 0, False, 2.0, GAINS, GEOM)[:2])
    assert v2 == pytest.approx(v1 / 2)
    _, w3 = _body(*control(0, 0, 0, 0, 5, True, 3.0, GAINS, GEOM)[:2])
    assert w3 == pytest.approx(1.0 / 3)


def test_hysteresis_between_turning_and_driving() -> None:
    # moderate error while driving: keep driving with a correction toward the target
    left, right, turning, *_ = control(0, 0, 0.3, 10, 0, False, 1.0, GAINS, GEOM)
    v, w = _body(left, right)
    assert not turning and v > 0 and w < 0
    # the same error at the start of a leg: turn in place first
    assert control(0, 0, 0.3, 10, 0, True, 1.0, GAINS, GEOM)[2]
    # a large error while driving: stop and turn
    assert control(0, 0, 1.0, 10, 0, False, 1.0, GAINS, GEOM)[2]


def test_turning_in_place_waits_for_the_turn_to_settle() -> None:
    # heading within turn_exit, but the body still rotates faster than turn_settle (a robot
    # that cannot brake its turn): keep turning (and so braking), drive off once it settles
    err = 0.5 * GAINS.turn_exit
    fast = GAINS.turn_settle * 2.0
    left, right, turning, _, _ = control(0, 0, -err, 5, 0, True, 1.0, GAINS, GEOM, fast)
    assert turning and _body(left, right)[0] == pytest.approx(0.0)
    for rate in (GAINS.turn_settle * 0.5, -GAINS.turn_settle * 0.5):
        _, _, turning, _, _ = control(0, 0, -err, 5, 0, True, 1.0, GAINS, GEOM, rate)
        assert not turning
    # a driving robot never reads the yaw rate (mode switches only on turn_enter)
    _, _, turning, _, _ = control(0, 0, -err, 5, 0, False, 1.0, GAINS, GEOM, fast)
    assert not turning


def test_nominal_progress_matches_estimator_terms() -> None:
    assert nominal_progress(3.0, -0.5, ControllerGains(speed=2.0, turn_rate=0.5)) == 2.5


def _simulate(x: float, y: float, yaw: float, tx: float, ty: float, factor: float,
              dt: float = 0.02, tol: float = 0.15) -> tuple[float, float, float]:
    """Integrate the ideal unicycle under the controller; returns (distance, time, yaw)."""
    turning, t = True, 0.0
    while t < 200.0:
        left, right, turning, dist, _ = control(x, y, yaw, tx, ty, turning, factor, GAINS, GEOM)
        if dist <= tol:
            return dist, t, yaw
        v, w = _body(left, right)
        x += v * math.cos(yaw) * dt
        y += v * math.sin(yaw) * dt
        yaw += w * dt
        t += dt
    return math.hypot(tx - x, ty - y), t, yaw


def test_controller_reaches_random_targets_on_an_ideal_unicycle() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        x, y, tx, ty = rng.uniform(0, 20, 4)
        yaw = rng.uniform(-math.pi, math.pi)
        dist, t, _ = _simulate(x, y, yaw, tx, ty, factor=1.0)
        assert dist <= 0.15
        nominal = math.hypot(tx - x, ty - y) + abs(wrap(math.atan2(ty - y, tx - x) - yaw))
        assert t < 1.1 * nominal + 0.5
