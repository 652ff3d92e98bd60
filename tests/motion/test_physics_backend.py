"""DIRECT-mode integration tests of the PyBullet motion backend."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from mrta.config import Config, PhysicsConfig, RecoveryConfig, RobotConfig
from mrta.estimator import leg_time
from mrta.motion.base import (
    Completion,
    Failure,
    Fault,
    MotionBackend,
    MotionParams,
    Task,
    WorldSpec,
)
from mrta.motion.physics import PhysicsBackend

CFG = PhysicsConfig()
NO_RECOVERY = RobotConfig(recovery=RecoveryConfig(max_recoveries=0))  # fail at the first stall


@pytest.fixture
def backend() -> Iterator[PhysicsBackend]:
    b = PhysicsBackend(CFG)
    yield b
    b.close()


def world(poses: list[tuple[float, float, float]], n_tasks: int, factors: list[float] | None = None,
          size: float = 20.0, faults: tuple[Fault, ...] = (), time_cap: float = math.inf
          ) -> WorldSpec:
    f = np.ones((len(poses), n_tasks))
    if factors is not None:
        f *= np.asarray(factors, dtype=float)[:, None]
    return WorldSpec(np.asarray(poses, dtype=float), f, size, MotionParams(), faults, time_cap)


def completions(events: list) -> dict[int, float]:
    return {e.task_id: e.time for e in events if isinstance(e, Completion)}


def test_protocol_and_missing_urdf(tmp_path: Path) -> None:
    b = PhysicsBackend(CFG)
    try:
        assert isinstance(b, MotionBackend) and b.name == "physics"
    finally:
        b.close()
    with pytest.raises(FileNotFoundError, match="nope.urdf"):
        PhysicsBackend(dataclasses.replace(CFG, urdf="models/nope.urdf"), root=tmp_path)


def test_reaches_random_targets_within_tolerance(backend: PhysicsBackend) -> None:
    rng = np.random.default_rng(11)
    poses = [(float(x), float(y), float(a)) for x, y, a in
             zip(rng.uniform(2, 18, 3), rng.uniform(2, 18, 3), rng.uniform(-3, 3, 3), strict=True)]
    backend.reset(world(poses, 6))
    targets = rng.uniform(1, 19, (6, 2))
    for j, (tx, ty) in enumerate(targets):
        backend.assign(j % 3, Task(j, j % 3, float(tx), float(ty), 1.0, 0.0), j // 3)
    events = backend.run_until_idle(300.0)
    assert sorted(completions(events)) == list(range(6)) and backend.is_idle()
    final = backend.positions()
    for r in range(3):
        last = targets[3 + r]
        assert np.hypot(*(final[r] - last)) <= CFG.arrival_tolerance + 0.05


@pytest.mark.parametrize("dist,yaw,dwell", [(10.0, 0.0, 0.0), (6.0, math.pi / 2, 5.0),
                                            (15.0, -2.0, 2.0)])
def test_good_robot_takes_its_estimate(backend: PhysicsBackend, dist: float, yaw: float,
                                        dwell: float) -> None:
    backend.reset(world([(2.0, 5.0, yaw)], 1))
    est, _ = leg_time(2.0, 5.0, yaw, 2.0 + dist, 5.0, dwell, MotionParams())
    backend.assign(0, Task(0, 0, 2.0 + dist, 5.0, dwell, 0.0), 0)
    t = completions(backend.run_until_idle(100.0))[0]
    # measured +1.3 % .. +3.0 % with the resistive loads (acceleration, the arrival
    # tolerance, the turn against caster friction; +1.1 .. +1.6 % without loads); never faster
    assert 0.0 <= t / est - 1.0 < 0.035


@pytest.mark.parametrize("factor", [2.0, 3.0])
def test_poor_robot_is_slow_in_the_physics(backend: PhysicsBackend, factor: float) -> None:
    backend.reset(world([(2.0, 5.0, 0.5)], 1, factors=[factor]))
    est, _ = leg_time(2.0, 5.0, 0.5, 12.0, 5.0, 5.0, MotionParams())
    backend.assign(0, Task(0, 0, 12.0, 5.0, 5.0, 0.0), 0)
    t = completions(backend.run_until_idle(200.0))[0]
    # measured +1.6 % (f = 2), +2.4 % (f = 3) with the resistive loads (+0.5 % without)
    assert abs(t / (est * factor) - 1.0) < 0.03
    assert backend.nominal_remaining(0) == 0.0


def _episode(b: PhysicsBackend) -> list:
    rng = np.random.default_rng(5)
    b.reset(world([(3.0, 3.0, 0.0), (10.0, 10.0, 1.0), (15.0, 4.0, -2.0)], 6,
                  factors=[1.0, 2.0, 1.0]))
    for j, (tx, ty) in enumerate(rng.uniform(1, 19, (6, 2))):
        b.assign(j % 3, Task(j, j % 3, float(tx), float(ty), 1.0, 0.0), j // 3)
    events = b.advance_to(7.0)
    b.assign(0, Task(5, 0, 5.0, 15.0, 1.0, 7.0), 1)  # re-assign: insert mid-list
    return events + b.run_until_idle(300.0)


def test_deterministic_same_world_same_times(backend: PhysicsBackend) -> None:
    first = _episode(backend)
    again = _episode(backend)  # reset + reload on the same client
    other = PhysicsBackend(CFG)
    try:
        fresh = _episode(other)
    finally:
        other.close()
    assert first == again == fresh
    assert len(completions(first)) == 6


def test_disabled_wheels_are_detected_as_a_stall() -> None:
    cfg = dataclasses.replace(CFG, stall_time=3.0)
    b = PhysicsBackend(cfg, robot=NO_RECOVERY)
    try:
        b.reset(world([(2.0, 2.0, 0.0), (2.0, 8.0, 0.0)], 4, faults=(Fault(0, 2.0, "disable"),)))
        b.assign(0, Task(0, 0, 15.0, 2.0, 1.0, 0.0), 0)
        b.assign(0, Task(1, 0, 15.0, 10.0, 1.0, 0.0), 1)
        b.assign(1, Task(2, 1, 12.0, 8.0, 1.0, 0.0), 0)
        events = b.run_until_idle(100.0)
        fail = events[-1]
        assert isinstance(fail, Failure) and fail.robot == 0 and fail.reason == "stall"
        assert fail.task_ids == (0, 1)
        assert b.failures_on == ["concrete"]  # the surface it stalled on (no zones here)
        assert 2.0 + 3.0 <= fail.time <= 2.0 + 3.0 + 0.5 and b.time == pytest.approx(fail.time)
        x0 = b.positions()[0, 0]
        assert 2.5 < x0 < 5.5  # drove ~2 s, then stopped
        with pytest.raises(ValueError):
            b.assign(0, Task(3, 0, 5.0, 5.0, 1.0, b.time), 0)
        rest = b.run_until_idle(100.0)  # the others carry on; the episode ends
        est, _ = leg_time(2.0, 8.0, 0.0, 12.0, 8.0, 1.0, MotionParams())
        assert completions(rest) == {2: pytest.approx(est, rel=0.03)} and b.is_idle()  # +1.1 %
    finally:
        b.close()


@pytest.mark.parametrize("kind,reason", [("tip", "tipped"), ("push_out", "left_arena")])
def test_tip_and_push_out_are_detected(backend: PhysicsBackend, kind: str, reason: str) -> None:
    backend.reset(world([(2.0, 2.0, 0.0), (2.0, 8.0, 0.0)], 3, faults=(Fault(1, 3.0, kind),)))
    backend.assign(1, Task(0, 1, 15.0, 8.0, 1.0, 0.0), 0)
    backend.assign(1, Task(1, 1, 15.0, 2.0, 1.0, 0.0), 1)
    events = backend.advance_to(50.0)
    assert len(events) == 1 and isinstance(events[0], Failure)
    fail = events[0]
    assert (fail.robot, fail.reason, fail.task_ids) == (1, reason, (0, 1))
    assert 3.0 <= fail.time <= 3.0 + CFG.dt + 1e-9
    assert backend.time == pytest.approx(fail.time)
    assert backend.advance_to(50.0) == [] and backend.time == 50.0


@pytest.mark.parametrize("kind,reason", [("tip", "tipped"), ("push_out", "left_arena")])
def test_faults_on_dwelling_robots_are_detected(backend: PhysicsBackend, kind: str,
                                                reason: str) -> None:
    """A dwelling robot's pose is not read while nothing can move it; a fault on it must
    still be found at once (robot 1 keeps driving, so the world is stepped)."""
    backend.reset(world([(2.0, 2.0, 0.0), (2.0, 8.0, 0.0)], 2, faults=(Fault(0, 20.0, kind),)))
    backend.assign(0, Task(0, 0, 4.0, 2.0, 60.0, 0.0), 0)  # arrives after ~3 s, dwells 60 s
    backend.assign(1, Task(1, 1, 18.0, 18.0, 1.0, 0.0), 0)
    events = backend.advance_to(25.0)
    fails = [e for e in events if isinstance(e, Failure)]
    assert [(f.robot, f.reason, f.task_ids) for f in fails] == [(0, reason, (0,))]
    assert 20.0 <= fails[0].time <= 20.0 + CFG.dt * CFG.control_every + 1e-9


def test_faults_on_idle_robots_and_idle_jump(backend: PhysicsBackend) -> None:
    backend.reset(world([(5.0, 5.0, 0.0)], 1, faults=(Fault(0, 30.0, "tip"),)))
    events = backend.advance_to(20.0)
    assert events == [] and backend.steps == 0 and backend.time == 20.0  # idle: no stepping
    events = backend.advance_to(100.0)
    assert [(e.time, e.reason, e.task_ids) for e in events] == [(30.0, "tipped", ())]


def test_time_cap_is_never_exceeded(backend: PhysicsBackend) -> None:
    backend.reset(world([(2.0, 2.0, 0.0)], 1, time_cap=4.0))
    backend.assign(0, Task(0, 0, 18.0, 2.0, 1.0, 0.0), 0)
    assert backend.advance_to(10.0) == []
    assert backend.steps * CFG.dt <= 4.0 + 1e-9 and backend.time == 10.0
    assert not backend.is_idle()
    assert backend.run_until_idle(60.0) == [] and backend.time == 60.0


def test_nominal_remaining_tracks_the_measured_state(backend: PhysicsBackend) -> None:
    backend.reset(world([(2.0, 2.0, 0.0)], 1))
    backend.assign(0, Task(0, 0, 12.0, 2.0, 4.0, 0.0), 0)
    assert backend.nominal_remaining(0) == pytest.approx(14.0)
    backend.advance_to(5.0)
    assert 8.0 < backend.nominal_remaining(0) < 10.0
    backend.advance_to(12.0)  # arrived at ~10.1 s: dwelling
    assert 1.5 < backend.nominal_remaining(0) < 2.5


def test_robot_collisions_off_and_on() -> None:
    """Two robots swap places head-on along one line (arena walls on)."""
    def swap(collide: bool) -> list:
        b = PhysicsBackend(dataclasses.replace(CFG, robot_collisions=collide, stall_time=5.0),
                           arena_walls=True, robot=NO_RECOVERY)
        try:
            b.reset(world([(3.0, 5.0, 0.0), (13.0, 5.0, math.pi)], 2))
            b.assign(0, Task(0, 0, 13.0, 5.0, 0.0, 0.0), 0)
            b.assign(1, Task(1, 1, 3.0, 5.0, 0.0, 0.0), 0)
            return b.run_until_idle(60.0)
        finally:
            b.close()

    free = swap(False)
    assert sorted(completions(free)) == [0, 1]
    assert all(t < 11.0 for t in completions(free).values())  # passed through each other
    blocked = swap(True)  # no avoidance: they push head-on and stall (two equal robots:
    assert completions(blocked) == {}  # neither wins, both fail)
    assert blocked and all((type(e), e.reason) == (Failure, "stall") for e in blocked)


def test_bench_physics_compares_the_configured_dt_with_the_fine_one() -> None:
    from mrta.motion.physics import bench_physics
    from mrta.motion.physics.bench import FINE_DT

    out = bench_physics(Config(physics=CFG), n_robots=2, seconds=5.0, repeats=1)
    assert (out["n_robots"], out["seconds"], out["dt"], out["fine_dt"]) == (2, 5.0, CFG.dt, FINE_DT)
    assert out["dt_tasks_compared"] == 9 and out["dt_tasks_missing"] == 0  # 3 robots x 3 tasks
    assert 0.0 < out["dt_max_rel_diff"] < 0.02  # two different dts: close, not identical
    same = bench_physics(Config(physics=dataclasses.replace(CFG, dt=FINE_DT)), n_robots=2,
                         seconds=1.0, repeats=1)
    assert same["dt_max_rel_diff"] == 0.0 and same["dt_max_abs_diff"] == 0.0  # deterministic


def test_bad_faults_are_rejected(backend: PhysicsBackend) -> None:
    with pytest.raises(ValueError, match="fault kind"):
        backend.reset(world([(1.0, 1.0, 0.0)], 1, faults=(Fault(0, 1.0, "explode"),)))
    with pytest.raises(ValueError, match="robot 3"):
        backend.reset(world([(1.0, 1.0, 0.0)], 1, faults=(Fault(3, 1.0, "tip"),)))
