"""Pure waypoint controller for a differential-drive robot (no PyBullet).

Behaviour per leg, mirroring the nominal estimator: turn in place toward the target while
the heading error is large, then drive with proportional heading correction, slowing down
inside ``slow_radius`` of the target. A per-task ``factor`` f >= 1 divides every speed
limit (cruise speed, turn rate, wheel speed), so a poor performer is slow in the physics.

Units: positions m, angles rad, speeds m/s and rad/s, wheel speeds rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mrta.estimator import TWO_PI

_PI = math.pi
_hypot, _atan2 = math.hypot, math.atan2  # module-level names: control runs per robot and update


@dataclass(frozen=True, slots=True)
class DriveGeometry:
    """Wheel radius (m), wheel separation (m) and wheel speed limit (rad/s)."""

    wheel_radius: float
    axle_length: float
    max_wheel_speed: float


@dataclass(frozen=True, slots=True)
class ControllerGains:
    """Waypoint-controller settings.

    speed: cruise speed, m/s; turn_rate: turn-in-place rate, rad/s (the nominal model).
    turn_exit / turn_enter: heading error (rad) below which turning in place ends, and
    above which a driving robot stops to turn again (hysteresis).
    turn_settle: yaw rate (rad/s, the body's gyro) above which turning in place goes on
    even inside ``turn_exit``: the turn must settle before the robot drives off. A robot
    whose motors cannot brake its turn quickly (torque-limited, loaded, slipping) would
    otherwise start driving while still rotating, and while both wheels are torque-
    saturated accelerating forward nothing stops that rotation. A nominal robot tracks
    ``k_turn * turn_exit`` = 0.24 rad/s there and waits about 0.06 s per leg for it.
    k_turn, k_heading: proportional gains (1/s) while turning / driving.
    slow_radius: distance (m) inside which speed falls linearly with distance, down to
    ``min_speed_fraction`` of the cruise speed.
    """

    speed: float = 1.0
    turn_rate: float = 1.0
    turn_exit: float = 0.03
    turn_settle: float = 0.15
    turn_enter: float = 0.6
    k_turn: float = 8.0
    k_heading: float = 4.0
    slow_radius: float = 0.4
    min_speed_fraction: float = 0.25


#: One controller output: (left rad/s, right rad/s, turning, distance m, heading error rad).
#: A plain tuple: the controller runs once per robot per control step.
Command = tuple[float, float, bool, float, float]


def unicycle_to_wheels(
    v: float, w: float, geom: DriveGeometry, max_wheel: float
) -> tuple[float, float]:
    """Body speeds (v m/s, w rad/s) -> (left, right) wheel speeds in rad/s, scaled down
    together (keeping the turn radius) so neither exceeds ``max_wheel`` rad/s."""
    half = 0.5 * w * geom.axle_length
    left = (v - half) / geom.wheel_radius
    right = (v + half) / geom.wheel_radius
    peak = max(abs(left), abs(right))
    if peak > max_wheel:
        s = max_wheel / peak
        left *= s
        right *= s
    return left, right


def control(
    x: float,
    y: float,
    yaw: float,
    tx: float,
    ty: float,
    turning: bool,
    factor: float,
    gains: ControllerGains,
    geom: DriveGeometry,
    yaw_rate: float = 0.0,
) -> Command:
    """One control update from the measured pose (x, y, yaw) toward target (tx, ty).

    ``turning`` is the mode of the previous update (True at the start of a leg);
    ``factor`` >= 1 divides the speed and wheel-speed limits; ``yaw_rate`` is the measured
    yaw rate (rad/s; read only while turning). Arrival is decided by the caller from the
    returned distance.
    """
    dx = tx - x
    dy = ty - y
    dist = _hypot(dx, dy)
    err = (_atan2(dy, dx) - yaw + _PI) % TWO_PI - _PI  # wrap_angle, inlined
    aerr = err if err > 0.0 else -err  # abs(err); -0.0 gives 0.0 as abs does
    inv = 1.0 / factor
    w_max = gains.turn_rate * inv
    if turning:
        turning = aerr > gains.turn_exit or abs(yaw_rate) > gains.turn_settle
    elif aerr > gains.turn_enter:
        turning = True
    if turning:
        v = 0.0
        w = gains.k_turn * aerr * inv
        if not w < w_max:  # min(w_max, w), exactly (ties and NaN give w_max)
            w = w_max
        if err < 0.0:
            w = -w
    else:
        frac = dist / gains.slow_radius
        if frac > 1.0:
            frac = 1.0
        elif frac < gains.min_speed_fraction:
            frac = gains.min_speed_fraction
        v = gains.speed * inv * frac
        w = gains.k_heading * err * inv
        if w > w_max:
            w = w_max
        elif w < -w_max:
            w = -w_max
    # unicycle_to_wheels, inlined (this runs once per robot per control step)
    half = 0.5 * w * geom.axle_length
    r = geom.wheel_radius
    left = (v - half) / r
    right = (v + half) / r
    max_wheel = geom.max_wheel_speed * inv
    peak = left if left > -left else -left
    if right > peak or -right > peak:
        peak = right if right > -right else -right
    if peak > max_wheel:
        k = max_wheel / peak
        left *= k
        right *= k
    return left, right, turning, dist, err


def reads_yaw_rate(x: float, y: float, yaw: float, tx: float, ty: float,
                   gains: ControllerGains) -> bool:
    """True when :func:`control` of a robot turning in place at pose (x, y, yaw) toward
    (tx, ty) depends on its ``yaw_rate``: only once the heading error is within
    ``gains.turn_exit`` (before, the turn goes on whatever the rate). When False the
    caller need not measure the rate: ``control`` gives the same result with 0.0."""
    aerr = abs((_atan2(ty - y, tx - x) - yaw + _PI) % TWO_PI - _PI)  # as in control
    return not aerr > gains.turn_exit


def nominal_progress(distance: float, heading_error: float, gains: ControllerGains) -> float:
    """Nominal time left on the motion part of a leg (s): the stall detector's progress
    measure (turn + drive, as in the shared estimator)."""
    return distance / gains.speed + abs(heading_error) / gains.turn_rate
