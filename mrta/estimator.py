"""The shared nominal travel-time estimator (pure functions, no state).

A robot's nominal model of one leg: turn in place toward the target at ``turn_rate``
rad/s (when rotation is counted), drive straight at ``speed`` m/s, then observe for
``dwell`` s. Both motion backends and the bidders use these functions, so a good robot's
bid is exactly what the kinematic backend executes.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from mrta.motion.base import MotionParams

TWO_PI = 2.0 * math.pi


def wrap_angle(a: float) -> float:
    """Wrap an angle (rad) into [-pi, pi)."""
    return (a + math.pi) % TWO_PI - math.pi


def leg_time(
    x: float, y: float, yaw: float, tx: float, ty: float, dwell: float, motion: MotionParams
) -> tuple[float, float]:
    """Nominal time (s) of one leg from pose (x, y, yaw) to target (tx, ty) plus dwell.

    Returns ``(seconds, arrival_yaw)``; arrival_yaw is the heading of the leg (rad), or
    ``yaw`` unchanged when the target coincides with the start.
    """
    dx = tx - x
    dy = ty - y
    dist = math.hypot(dx, dy)
    if dist < 1e-9:
        return dwell, yaw
    bearing = math.atan2(dy, dx)
    t = dist / motion.speed + dwell
    if motion.count_rotation:
        t += abs(wrap_angle(bearing - yaw)) / motion.turn_rate
    return t, bearing


def route_legs(
    x: float,
    y: float,
    yaw: float,
    targets: Iterable[tuple[float, float, float]],
    motion: MotionParams,
) -> list[float]:
    """Nominal time (s) of each leg of a route through ``targets`` = (x, y, dwell) from
    pose (x, y, yaw); one entry per target."""
    out: list[float] = []
    for tx, ty, dwell in targets:
        t, yaw = leg_time(x, y, yaw, tx, ty, dwell, motion)
        out.append(t)
        x, y = tx, ty
    return out


def remaining_leg_time(
    x: float,
    y: float,
    yaw: float,
    tx: float,
    ty: float,
    dwell_left: float,
    motion: MotionParams,
    arrival_tolerance: float = 0.0,
) -> float:
    """Nominal time (s) a robot at (x, y, yaw) believes is left on a task at (tx, ty) with
    ``dwell_left`` s of observation still to do. Within ``arrival_tolerance`` m of the
    target only the dwell is left."""
    if math.hypot(tx - x, ty - y) <= arrival_tolerance:
        return dwell_left
    return leg_time(x, y, yaw, tx, ty, dwell_left, motion)[0]
