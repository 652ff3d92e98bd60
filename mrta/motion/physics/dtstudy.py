"""``mrta bench --dt-study``: how completion times depend on the physics step and solver.

For every robot type the physics offers (the paper's cost-factor robots: factor 1 = good,
2 and 3 = the poor performers' means of Fig. 5), a fixed scenario (``N_ROBOTS`` robots, each
driving ``N_TASKS`` random waypoints with a dwell, all of that type) runs at every
(dt, solver iterations) of the grid; each run's completion times (s) are compared with the
reference run at dt = 1/240 s and the configured solver iterations. Reported per
configuration and type: the largest relative difference |t - t_ref| / t_ref over the tasks,
and the bare stepping cost (CPU s per simulated s of ``COST_ROBOTS`` driving robots).

The recommended default is the largest dt whose configurations stay within ``TOLERANCE``
for every type at the configured solver iterations.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as p

from mrta.config import PhysicsConfig
from mrta.motion.base import Completion
from mrta.motion.physics.backend import PhysicsBackend
from mrta.motion.physics.bench import FINE_DT, random_world

log = logging.getLogger(__name__)

DTS = (1 / 240, 1 / 120, 1 / 60, 1 / 45, 1 / 40, 1 / 30)  # s
ITERATIONS = (10, 20)
FACTORS = (1.0, 2.0, 3.0)  # robot types: good, and the poor performers' means of Fig. 5
TOLERANCE = 0.01  # largest relative completion-time difference from dt = 1/240 s
N_ROBOTS, N_TASKS, ARENA, DWELL, SEED = 3, 4, 16.0, 5.0, 3
COST_ROBOTS, COST_SECONDS = 6, 10.0


def completion_times(cfg: PhysicsConfig, factor: float, root: Path | None = None) -> dict[int, float]:
    """Completion time (s) of every task of the study scenario, all robots of ``factor``."""
    world, lists = random_world(N_ROBOTS, N_TASKS, ARENA, seed=SEED, dwell=DWELL)
    world = dataclasses.replace(world, factor_table=np.full_like(world.factor_table, factor))
    backend = PhysicsBackend(cfg, root=root)
    try:
        backend.reset(world)
        for r, tasks in enumerate(lists):
            for k, task in enumerate(tasks):
                backend.assign(r, task, k)
        events = backend.run_until_idle(5000.0)
    finally:
        backend.close()
    return {e.task_id: e.time for e in events if isinstance(e, Completion)}


def stepping_cost(cfg: PhysicsConfig, root: Path | None = None) -> float:
    """CPU s per simulated s of bare stepping, ``COST_ROBOTS`` robots driving."""
    world, _ = random_world(COST_ROBOTS, 1, ARENA, seed=SEED)
    backend = PhysicsBackend(cfg, root=root)
    try:
        backend.reset(world)
        cid = backend._cid  # noqa: SLF001 - same client, same settings
        assert backend.model is not None
        joints, forces = list(backend.model.wheel_joints), [backend.model.max_torque] * 2
        for k, bot in enumerate(backend._bots):  # noqa: SLF001
            p.setJointMotorControlArray(bot.body, joints, p.VELOCITY_CONTROL,
                                        targetVelocities=[12.0 + k % 3, 14.0], forces=forces,
                                        physicsClientId=cid)
        steps = max(1, round(COST_SECONDS / cfg.dt))
        c0 = time.process_time()
        for _ in range(steps):
            p.stepSimulation(physicsClientId=cid)
        return (time.process_time() - c0) / COST_SECONDS
    finally:
        backend.close()


def dt_study(cfg: PhysicsConfig, dts: Sequence[float] = DTS,
             iterations: Sequence[int] = ITERATIONS, factors: Sequence[float] = FACTORS,
             root: Path | None = None) -> dict[str, Any]:
    """Run the grid (module docstring); returns rows and the recommended dt (s)."""
    ref_cfg = dataclasses.replace(cfg, dt=FINE_DT)
    refs = {f: completion_times(ref_cfg, f, root) for f in factors}
    rows = []
    for dt in dts:
        for its in iterations:
            c = dataclasses.replace(cfg, dt=dt, solver_iterations=its)
            diffs: dict[str, float] = {}
            for f in factors:
                got, ref = completion_times(c, f, root), refs[f]
                if set(got) != set(ref):
                    diffs[f"{f:g}"] = float("inf")  # a task not completed at this dt
                    continue
                diffs[f"{f:g}"] = max(abs(got[k] - ref[k]) / ref[k] for k in ref)
            row: dict[str, Any] = {"dt": dt, "steps_per_s": round(1.0 / dt), "solver_iterations": its,
                   "max_rel_diff": diffs, "worst": max(diffs.values()),
                   "cpu_s_per_sim_s": stepping_cost(c, root)}
            log.info("dt 1/%d, %d iterations: worst %.4f, %.4f cpu s per sim s",
                     row["steps_per_s"], its, row["worst"], row["cpu_s_per_sim_s"])
            rows.append(row)
    ok = [r["dt"] for r in rows
          if r["solver_iterations"] == cfg.solver_iterations and r["worst"] <= TOLERANCE]
    return {"reference_dt": FINE_DT, "reference_iterations": cfg.solver_iterations,
            "tolerance": TOLERANCE, "factors": list(factors),
            "scenario": {"robots": N_ROBOTS, "tasks_each": N_TASKS, "arena_m": ARENA,
                         "dwell_s": DWELL, "seed": SEED, "world": "empty"},
            "rows": rows, "recommended_dt": max(ok, default=None),
            "configured_dt": cfg.dt}


def dt_table(doc: dict[str, Any]) -> str:
    """The study as a Markdown table (for the README)."""
    fs = [f"{f:g}" for f in doc["factors"]]
    head = ("| dt (s) | solver iterations | " + " | ".join(f"factor {f}" for f in fs)
            + " | CPU s per sim s (6 robots) |")
    lines = [head, "|" + "---|" * (len(fs) + 3)]
    for r in doc["rows"]:
        cells = " | ".join(f"{100 * r['max_rel_diff'][f]:.2f} %" for f in fs)
        lines.append(f"| 1/{r['steps_per_s']} | {r['solver_iterations']} | {cells} | "
                     f"{r['cpu_s_per_sim_s']:.4f} |")
    return "\n".join(lines)
