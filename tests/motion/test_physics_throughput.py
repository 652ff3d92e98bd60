"""Physics throughput features keep the physics: sleeping, dwell skipping, world reuse."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mrta.config import PhysicsConfig
from mrta.estimator import leg_time
from mrta.motion.base import Completion, MotionParams, Task, WorldSpec
from mrta.motion.physics import PhysicsBackend

CFG = PhysicsConfig()


def world(poses: list[tuple[float, float, float]], n_tasks: int) -> WorldSpec:
    return WorldSpec(np.asarray(poses, dtype=float), np.ones((len(poses), n_tasks)), 20.0,
                     MotionParams())


def test_a_robot_asleep_after_a_long_rest_still_drives() -> None:
    b = PhysicsBackend(CFG)
    try:
        b.reset(world([(2.0, 2.0, 0.0), (10.0, 10.0, 0.0)], 2))
        b.assign(1, Task(0, 1, 12.0, 10.0, 30.0, 0.0), 0)  # keeps the world stepping
        b.advance_to(20.0)  # robot 0 has rested (and slept) for 20 s
        b.assign(0, Task(1, 0, 8.0, 2.0, 1.0, 20.0), 0)
        done = {e.task_id: e.time for e in b.run_until_idle(200.0) if isinstance(e, Completion)}
        est, _ = leg_time(2.0, 2.0, 0.0, 8.0, 2.0, 1.0, MotionParams())
        assert 1 in done and done[1] - 20.0 == pytest.approx(est, rel=0.1)
    finally:
        b.close()


def test_no_steps_while_every_busy_robot_dwells() -> None:
    b = PhysicsBackend(CFG)
    try:
        b.reset(world([(2.0, 2.0, 0.0)], 2))
        b.assign(0, Task(0, 0, 6.0, 2.0, 100.0, 0.0), 0)  # 4 m, then a 100 s dwell
        b.assign(0, Task(1, 0, 6.0, 6.0, 1.0, 0.0), 1)
        events = b.run_until_idle(500.0)
        t = {e.task_id: e.time for e in events if isinstance(e, Completion)}
        arrival = t[0] - 100.0
        assert 3.5 < arrival < 6.0  # the dwell is counted in full, from the arrival
        assert b.skipped > 90.0  # most of the dwell was skipped, not stepped
        assert b.steps * CFG.dt < t[1] - 90.0
        est, _ = leg_time(6.0, 2.0, 0.0, 6.0, 6.0, 1.0, MotionParams())
        assert t[1] - t[0] == pytest.approx(est, rel=0.1)  # the next leg runs normally
    finally:
        b.close()


def _episode(b: PhysicsBackend, seed: int) -> list:
    rng = np.random.default_rng(seed)
    poses = [(float(x), float(y), float(a)) for x, y, a in
             zip(rng.uniform(2, 18, 3), rng.uniform(2, 18, 3), rng.uniform(-3, 3, 3), strict=True)]
    b.reset(world(poses, 6))
    for j, (tx, ty) in enumerate(rng.uniform(1, 19, (6, 2))):
        b.assign(j % 3, Task(j, j % 3, float(tx), float(ty), 2.0, 0.0), j // 3)
    return b.run_until_idle(300.0)


def test_reused_world_gives_the_fresh_world_results() -> None:
    """A worker's world is reused across episodes (not reloaded), and an episode's result
    does not depend on the episodes that ran before it on the same world."""
    fresh = {}
    for seed in (1, 2):
        b = PhysicsBackend(CFG)
        try:
            fresh[seed] = _episode(b, seed)
        finally:
            b.close()
    b = PhysicsBackend(CFG)
    try:
        reused = [_episode(b, 1), _episode(b, 2), _episode(b, 1)]
        assert b.worlds_built == 1
    finally:
        b.close()
    assert reused == [fresh[1], fresh[2], fresh[1]]
    assert all(math.isfinite(e.time) for e in fresh[2]) and len(fresh[2]) == 6


def test_dt_study_flags_a_coarse_step_and_recommends_a_fine_one() -> None:
    from mrta.config import Config
    from mrta.motion.physics.dtstudy import dt_study, dt_table

    cfg = Config()
    cfg = dataclasses.replace(cfg, physics=dataclasses.replace(cfg.physics, dt=1 / 60,
                                                               solver_iterations=10))
    doc = dt_study(cfg, dts=(1 / 240, 1 / 120, 1 / 60, 1 / 8), iterations=(2, 10, 20),
                   types=[("factor 1", 1.0, None)])
    worst = {(round(1 / r["dt"]), r["solver_iterations"], r["control_every"]): r["worst"]
             for r in doc["rows"]}
    assert worst[(240, 10, 1)] == 0.0  # the reference itself
    assert 0.0 < worst[(60, 10, 1)] <= 0.01 < worst[(8, 10, 1)]
    assert worst[(120, 10, 1)] <= 0.01
    assert doc["recommended_dt"] == pytest.approx(1 / 60)  # the largest within 1 %
    assert doc["recommended_profile_dt"] is None  # no profile types studied
    assert worst[(60, 2, 1)] > 0.01  # too few iterations: off even at a fine step
    assert doc["recommended_iterations"] == 10  # the fewest within 1 % at dt 1/60
    assert (60, 10, 2) in worst  # the configured dt and controller rate are always studied
    assert "| 1/8 | 10 | 1 |" in dt_table(doc)


def test_dt_study_obstacle_world_keeps_poses_and_targets_clear() -> None:
    from mrta.config import Config
    from mrta.motion.physics.dtstudy import _scenario

    empty, empty_lists = _scenario("empty", None)
    spec, lists = _scenario("obstacles", Config())
    assert spec.world is not None and empty.world is None
    points = [(float(x), float(y)) for x, y, _ in spec.initial_poses]
    points += [(t.x, t.y) for tasks in lists for t in tasks]
    assert all(spec.world.allowed(x, y) for x, y in points)
    before = [(float(x), float(y)) for x, y, _ in empty.initial_poses]
    before += [(t.x, t.y) for tasks in empty_lists for t in tasks]
    moved = sum(a != b for a, b in zip(points, before))
    assert 0 < moved < len(points)  # only the points too close to an obstacle were re-drawn


@pytest.mark.parametrize("kind", [
    pytest.param("weak_motor", marks=pytest.mark.xfail(
        strict=True, reason="open: with the resistive loads one weak_motor leg (0.0425 N m) "
                            "takes 16 % less time at dt 1/60 s with control at 30 Hz than at "
                            "1/240 s (within 0.9 % with control every step: the control rate, "
                            "not the step)")),
    "payload",
])
def test_torque_limited_profiles_converge_at_profile_dt(kind: str) -> None:
    """The configured profile step (with its controller rate) gives the completion times of
    dt 1/240 s within 1 % for the torque-limited profiles (they stuck in turns for seconds,
    depending on the step, before the robot model was fixed)."""
    from mrta.config import Config
    from mrta.motion.physics.bench import FINE_DT
    from mrta.motion.physics.dtstudy import completion_times, robot_types

    cfg = Config()
    robot = next(t for t in robot_types(cfg) if t[0] == kind)
    fine = dataclasses.replace(cfg.physics, dt=FINE_DT, profile_dt=FINE_DT, control_every=1)
    ref = completion_times(fine, robot)
    got = completion_times(cfg.physics, robot)
    assert set(got) == set(ref) and len(ref) == 12
    assert max(abs(got[k] - ref[k]) / ref[k] for k in ref) < 0.01


def test_factor_and_profile_teams_step_with_their_own_dt_and_solver_iterations() -> None:
    """Factor teams: physics.dt and solver_iterations; teams with physical profiles:
    profile_dt and profile_solver_iterations (read back from PyBullet)."""
    import pybullet as p

    from mrta.config import RobotProfile

    cfg = dataclasses.replace(PhysicsConfig(), solver_iterations=5, profile_solver_iterations=13)
    poses = np.array([[2.0, 2.0, 0.0], [4.0, 4.0, 0.0]])
    plain = WorldSpec(poses, np.ones((2, 2)), 10.0, MotionParams())
    profiled = dataclasses.replace(plain, profiles=(RobotProfile(0, "payload", 1.0),))
    b = PhysicsBackend(cfg)
    try:
        got = []
        for world in (plain, profiled, plain):
            b.reset(world)
            params = p.getPhysicsEngineParameters(physicsClientId=b._cid)  # noqa: SLF001
            got.append((params["numSolverIterations"], params["fixedTimeStep"]))
    finally:
        b.close()
    assert got == [(5, cfg.dt), (13, cfg.profile_dt), (5, cfg.dt)]
