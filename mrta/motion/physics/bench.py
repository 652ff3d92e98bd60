"""Speed and accuracy benchmark of the PyBullet backend.

``bench_physics(cfg)`` reports the real-time factor of an episode-like workload (robots
driving random waypoint lists), the share of wall time spent in bare physics stepping,
and how much completion times move between the configured dt and dt = 1/240 s.
"""

from __future__ import annotations

import dataclasses
import logging
import statistics
import time
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from mrta.config import Config, PhysicsConfig
from mrta.motion.base import Completion, MotionParams, Task, WorldSpec
from mrta.motion.physics.backend import PhysicsBackend

log = logging.getLogger(__name__)

FINE_DT = 1.0 / 240.0  # s


def random_world(n_robots: int, n_tasks_each: int, arena: float, seed: int,
                 dwell: float = 1.0) -> tuple[WorldSpec, list[list[Task]]]:
    """A world of good robots (factor 1) at random poses and a random waypoint list per
    robot (``n_tasks_each`` tasks of ``dwell`` s inside an ``arena`` m square)."""
    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(2, arena - 2, (n_robots, 2)),
                             rng.uniform(-np.pi, np.pi, n_robots)])
    n_tasks = n_robots * n_tasks_each
    world = WorldSpec(poses, np.ones((n_robots, n_tasks)), arena, MotionParams())
    xy = rng.uniform(1, arena - 1, (n_tasks, 2))
    lists = [[Task(r * n_tasks_each + k, r, float(xy[r * n_tasks_each + k, 0]),
                   float(xy[r * n_tasks_each + k, 1]), dwell, 0.0)
              for k in range(n_tasks_each)] for r in range(n_robots)]
    return world, lists


def _load(backend: PhysicsBackend, world: WorldSpec, lists: list[list[Task]]) -> None:
    backend.reset(world)
    for r, tasks in enumerate(lists):
        for k, task in enumerate(tasks):
            backend.assign(r, task, k)


def bare_steps_per_s(backend: PhysicsBackend, world: WorldSpec, steps: int) -> tuple[float, float]:
    """(CPU, wall) steps/s of a bare loop on the same world and settings: wheels commanded
    once, no controller, no bookkeeping."""
    backend.reset(world)
    cid = backend._cid  # noqa: SLF001 - same client, same settings
    assert backend.model is not None
    joints, forces = list(backend.model.wheel_joints), [backend.model.max_torque] * 2
    for k, bot in enumerate(backend._bots):  # noqa: SLF001
        p.setJointMotorControlArray(bot.body, joints, p.VELOCITY_CONTROL,
                                    targetVelocities=[12.0 + k % 3, 14.0],
                                    forces=forces, physicsClientId=cid)
    step = p.stepSimulation
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(steps):
        step(physicsClientId=cid)
    return steps / (time.process_time() - c0), steps / (time.perf_counter() - w0)


class StepTimer:
    """Within ``with``: seconds spent inside ``pybullet.stepSimulation``, as wall time
    (``seconds``) and as CPU time of the calling thread (``cpu_seconds``)."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self.cpu_seconds = 0.0

    def __enter__(self) -> StepTimer:
        self._orig = p.stepSimulation
        clock, cpu, orig = time.perf_counter, time.thread_time, self._orig

        def timed(*args: Any, **kwargs: Any) -> Any:
            t0, c0 = clock(), cpu()
            out = orig(*args, **kwargs)
            self.seconds += clock() - t0
            self.cpu_seconds += cpu() - c0
            return out

        p.stepSimulation = timed
        return self

    def __exit__(self, *exc: object) -> None:
        p.stepSimulation = self._orig


def completion_times(cfg: PhysicsConfig, root: Path | None = None) -> dict[int, float]:
    """Completion time (s) of every task of a fixed 3-robot scenario."""
    world, lists = random_world(3, 3, 12.0, seed=7, dwell=2.0)
    backend = PhysicsBackend(cfg, root=root)
    try:
        _load(backend, world, lists)
        events = backend.run_until_idle(600.0)
    finally:
        backend.close()
    return {e.task_id: e.time for e in events if isinstance(e, Completion)}


def bench_physics(cfg: PhysicsConfig | Config, n_robots: int = 6, seconds: float = 60.0,
                  repeats: int = 5, seed: int = 0, root: Path | None = None) -> dict[str, Any]:
    """Benchmark the backend with ``cfg`` (a PhysicsConfig, or a Config whose ``physics``
    section is used), medians over ``repeats``.

    Returns real_time_factor (simulated s per wall s; an episode-like workload of
    ``n_robots`` robots driving random waypoint lists for ``seconds`` s) and
    real_time_factor_cpu (per CPU s of this process),
    backend_steps_per_s and bare_steps_per_s (per CPU s of this process, robust to other
    load on the machine), physics_share (the share of the loop's wall time spent inside
    ``stepSimulation``, timed around every call), physics_share_steps (backend / bare steps
    per s, both measured in this call: a different figure once resting robots sleep, as
    their steps cost less than the bare loop's six driving robots; _wall: from wall time),
    dt and fine_dt (s), dt_max_rel_diff and
    dt_max_abs_diff (s): completion times of a fixed scenario at dt vs fine_dt = 1/240 s.
    """
    if isinstance(cfg, Config):
        cfg = cfg.physics
    world, lists = random_world(n_robots, 20, 20.0, seed)
    backend = PhysicsBackend(cfg, root=root)
    rtf, rtf_cpu, own, bare, own_w, bare_w, inside = [], [], [], [], [], [], []
    try:
        for _ in range(repeats):
            _load(backend, world, lists)
            timer = StepTimer()
            c0, w0 = time.process_time(), time.perf_counter()
            with timer:
                backend.advance_to(seconds)
            cpu, wall = time.process_time() - c0, time.perf_counter() - w0
            inside.append(timer.seconds / wall)
            steps = max(backend.steps, 1)
            rtf.append(seconds / wall)
            rtf_cpu.append(seconds / cpu)
            own.append(steps / cpu)
            own_w.append(steps / wall)
            b_cpu, b_wall = bare_steps_per_s(backend, world, steps)
            bare.append(b_cpu)
            bare_w.append(b_wall)
    finally:
        backend.close()
    coarse = completion_times(cfg, root)
    fine = completion_times(dataclasses.replace(cfg, dt=FINE_DT), root)
    common = sorted(set(coarse) & set(fine))
    rel = [abs(coarse[k] - fine[k]) / fine[k] for k in common]
    ab = [abs(coarse[k] - fine[k]) for k in common]
    own_med, bare_med = statistics.median(own), statistics.median(bare)
    out = {
        "physics_share": statistics.median(inside),
        "physics_share_steps": own_med / bare_med,
        "n_robots": n_robots,
        "seconds": seconds,
        "real_time_factor": statistics.median(rtf),
        "real_time_factor_cpu": statistics.median(rtf_cpu),
        "backend_steps_per_s": own_med,
        "bare_steps_per_s": bare_med,
        "physics_share_steps_wall": statistics.median(own_w) / statistics.median(bare_w),
        "dt": cfg.dt,
        "fine_dt": FINE_DT,
        "dt_tasks_compared": len(common),
        "dt_tasks_missing": len(set(coarse) ^ set(fine)),
        "dt_max_rel_diff": max(rel, default=float("nan")),
        "dt_max_abs_diff": max(ab, default=float("nan")),
    }
    log.info("bench_physics: %s", out)
    return out
