"""Direct tests of the kinematic backend through the MotionBackend protocol (no engine)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrta.estimator import leg_time
from mrta.motion.base import Completion, Failure, Fault, MotionBackend, MotionParams, Task, WorldSpec
from mrta.motion.kinematic import KinematicBackend

MOTION = MotionParams(speed=2.0, turn_rate=0.5, count_rotation=True)


def world(poses: list[tuple[float, float, float]], factors: list[list[float]],
          faults: tuple[Fault, ...] = (), motion: MotionParams = MOTION) -> KinematicBackend:
    b = KinematicBackend()
    b.reset(WorldSpec(np.asarray(poses, dtype=float), np.asarray(factors, dtype=float), 50.0,
                      motion, faults))
    return b


def test_protocol() -> None:
    assert isinstance(KinematicBackend(), MotionBackend) and KinematicBackend.name == "kinematic"


@pytest.mark.parametrize("factor", [1.0, 2.5])
def test_one_leg_takes_factor_times_the_estimate_turn_drive_dwell(factor: float) -> None:
    b = world([(0.0, 0.0, 0.0)], [[factor]])
    task = Task(0, 0, 0.0, 10.0, 3.0, 0.0)  # straight up: turn pi/2 first
    b.assign(0, task, 0)
    turn, drive, dwell = (math.pi / 2) / 0.5, 10.0 / 2.0, 3.0
    est, yaw = leg_time(0.0, 0.0, 0.0, 0.0, 10.0, 3.0, MOTION)
    assert est == pytest.approx(turn + drive + dwell) and yaw == pytest.approx(math.pi / 2)
    assert b.nominal_remaining(0) == pytest.approx(est)
    # mid-turn: in place, heading halfway
    b.advance_to(factor * turn / 2)
    x, y, th = b.pose_list()[0]
    assert (x, y) == (0.0, 0.0) and th == pytest.approx(math.pi / 4)
    assert b.nominal_remaining(0) == pytest.approx(est - turn / 2)
    # mid-drive: halfway along the straight line
    b.advance_to(factor * (turn + drive / 2))
    assert b.pose_list()[0] == pytest.approx((0.0, 5.0, math.pi / 2))
    # dwelling on the target
    b.advance_to(factor * (turn + drive + dwell / 2))
    assert b.pose_list()[0] == pytest.approx((0.0, 10.0, math.pi / 2))
    assert not b.is_idle() and b.next_event_time() == pytest.approx(factor * est)
    events = b.run_until_idle(1e6)
    assert events == [Completion(pytest.approx(factor * est), 0, 0)]  # type: ignore[arg-type]
    assert b.is_idle() and b.nominal_remaining(0) == 0.0
    assert b.time == pytest.approx(factor * est)


def test_no_rotation_cost_when_count_rotation_is_off() -> None:
    b = world([(0.0, 0.0, 0.0)], [[1.0]], motion=MotionParams(2.0, 0.5, count_rotation=False))
    b.assign(0, Task(0, 0, 0.0, 10.0, 0.0, 0.0), 0)
    assert [e.time for e in b.run_until_idle(100.0)] == [pytest.approx(5.0)]


def test_list_is_executed_in_order_with_mid_list_insertion() -> None:
    b = world([(0.0, 0.0, 0.0)], [[1.0, 1.0, 1.0]], motion=MotionParams(1.0, 1.0, False))
    b.assign(0, Task(0, 0, 4.0, 0.0, 0.0, 0.0), 0)   # done at 4
    b.assign(0, Task(1, 0, 4.0, 6.0, 0.0, 0.0), 1)
    b.assign(0, Task(2, 0, 4.0, 3.0, 0.0, 0.0), 1)   # inserted before task 1: 4 -> 7 -> 10
    with pytest.raises((ValueError, IndexError)):
        b.assign(0, Task(3, 0, 1.0, 1.0, 0.0, 0.0), 0)  # the task under way is never displaced
    events = b.run_until_idle(100.0)
    assert [(e.task_id, e.time) for e in events] == [(0, 4.0), (2, 7.0), (1, 10.0)]


def test_events_of_several_robots_come_in_time_order_and_idle_time_jumps() -> None:
    b = world([(0.0, 0.0, 0.0), (0.0, 5.0, 0.0)], [[1.0, 1.0], [1.0, 1.0]],
              motion=MotionParams(1.0, 1.0, False))
    assert b.advance_to(3.0) == [] and b.time == 3.0 and b.is_idle()
    b.assign(0, Task(0, 0, 9.0, 0.0, 0.0, 3.0), 0)  # done at 12
    b.assign(1, Task(1, 1, 2.0, 5.0, 0.0, 3.0), 0)  # done at 5
    assert b.advance_to(20.0) == [Completion(5.0, 1, 1), Completion(12.0, 0, 0)]
    assert b.time == 20.0


def test_fault_stops_the_robot_where_it_is_and_returns_its_list() -> None:
    b = world([(0.0, 0.0, 0.0), (10.0, 10.0, 0.0)], [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]],
              faults=(Fault(0, 3.0),), motion=MotionParams(1.0, 1.0, False))
    b.assign(0, Task(0, 0, 10.0, 0.0, 0.0, 0.0), 0)
    b.assign(0, Task(1, 0, 10.0, 5.0, 0.0, 0.0), 1)
    b.assign(1, Task(2, 1, 10.0, 12.0, 0.0, 0.0), 0)  # done at 2
    events = b.advance_to(50.0)  # stops at the fault
    assert events == [Completion(2.0, 1, 2), Failure(3.0, 0, "disable", (0, 1))]
    assert b.time == 3.0 and b.pose_list()[0] == pytest.approx((3.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="failed"):
        b.assign(0, Task(3, 0, 1.0, 1.0, 0.0, 3.0), 0)
    assert b.is_idle() and b.advance_to(50.0) == [] and b.time == 50.0


def test_run_until_idle_stops_at_the_cap() -> None:
    b = world([(0.0, 0.0, 0.0)], [[1.0]], motion=MotionParams(1.0, 1.0, False))
    b.assign(0, Task(0, 0, 30.0, 0.0, 0.0, 0.0), 0)
    assert b.run_until_idle(10.0) == [] and b.time == 10.0 and not b.is_idle()
    assert b.positions()[0] == pytest.approx([10.0, 0.0])
    assert b.nominal_remaining(0) == pytest.approx(20.0)


def test_reset_starts_a_new_episode() -> None:
    b = world([(0.0, 0.0, 0.0)], [[1.0]], motion=MotionParams(1.0, 1.0, False))
    b.assign(0, Task(0, 0, 5.0, 0.0, 0.0, 0.0), 0)
    b.run_until_idle(100.0)
    b.reset(WorldSpec(np.array([[1.0, 2.0, 0.5]]), np.ones((1, 1)), 50.0, MOTION))
    assert b.time == 0.0 and b.is_idle() and b.pose_list() == [(1.0, 2.0, 0.5)]
    assert b.poses().shape == (1, 3)
