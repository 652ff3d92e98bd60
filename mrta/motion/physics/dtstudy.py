"""``mrta bench --dt-study``: how completion times depend on the physics step and solver.

For every robot type the physics offers (the paper's cost-factor robots: factor 1 = good,
2 and 3 = the poor performers' means of Fig. 5; and every physical profile at the middle
of its configured range), a fixed scenario (``N_ROBOTS`` robots, each driving ``N_TASKS``
random waypoints with a dwell, all of that type) runs in each of ``WORLDS`` (the empty
arena, and the same arena with ``OBSTACLES`` around which the legs are planned) at every
(dt, solver iterations) of the grid; each run's completion times (s) are compared with the
reference run at dt = 1/240 s and ``REF_ITERATIONS`` solver iterations. Reported per
configuration and type: the largest relative difference |t - t_ref| / t_ref over the tasks
of both worlds (``max_rel_diff``; per world in ``max_rel_diff_by_world``), and the bare
stepping cost (CPU s per simulated s of ``COST_ROBOTS`` driving robots).

The recommended ``physics.dt`` is the largest dt within ``TOLERANCE`` for every factor
robot at the configured ``solver_iterations``; ``recommended_profile_dt`` the same for the
physical profiles (``physics.profile_dt`` at ``profile_solver_iterations``; None when no dt
coarser than 1/240 s is). ``recommended_iterations`` / ``recommended_profile_iterations``:
the fewest iterations of the grid within ``TOLERANCE`` at the configured dt / profile dt.
All are read from rows with the controller at every step; the configured rows
(``physics.dt`` and ``physics.profile_dt`` with their iterations and ``control_every``)
are studied too.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mrta.config import PROFILE_KINDS, Config, PhysicsConfig, RobotProfile
from mrta.motion.base import Completion, Task, WorldSpec
from mrta.motion.physics.backend import PhysicsBackend
from mrta.motion.physics.bench import FINE_DT, bare_steps_per_s, random_world
from mrta.world import Obstacle, World

log = logging.getLogger(__name__)

DTS = (1 / 240, 1 / 120, 1 / 60, 1 / 45, 1 / 40, 1 / 30)  # s
ITERATIONS = (6, 8, 10, 20)
REF_ITERATIONS = 10  # solver iterations of the reference run at dt = 1/240 s
FACTORS = (1.0, 2.0, 3.0)  # factor robots: good, and the poor performers' means of Fig. 5
TOLERANCE = 0.01  # largest relative completion-time difference from dt = 1/240 s
N_ROBOTS, N_TASKS, ARENA, DWELL, SEED = 3, 4, 16.0, 5.0, 3
COST_ROBOTS, COST_SECONDS = 6, 10.0
WORLDS = ("empty", "obstacles")
#: The obstacle world: a wall-like box in the middle, a cylinder and a turned box (m, rad).
OBSTACLES = (Obstacle("box", 8.0, 8.0, 4.0, 1.0), Obstacle("cylinder", 4.5, 11.0, 2.0, 2.0),
             Obstacle("box", 11.5, 4.5, 1.0, 3.0, 0.5))


#: A robot type: (name, cost factor, physical profile or None).
RobotType = tuple[str, float, RobotProfile | None]


def robot_types(cfg: Config, factors: Sequence[float] = FACTORS) -> list[RobotType]:
    """The factor robots, then one robot per physical profile (middle of its range)."""
    types: list[RobotType] = [(f"factor {f:g}", f, None) for f in factors]
    for kind in PROFILE_KINDS:
        lo, hi = getattr(cfg.profiles.ranges, kind)
        types.append((kind, 1.0, RobotProfile(0, kind, 0.5 * (lo + hi))))
    return types


def obstacle_world(config: Config) -> World:
    """The study's obstacle map, inflated and kept clear as ``config`` says."""
    ob = config.arena.obstacles
    return World(OBSTACLES, ARENA, config.robot.radius + ob.margin, ob.clearance)


def _scenario(world_kind: str, config: Config | None) -> tuple[WorldSpec, list[list[Task]]]:
    """The study scenario in the empty arena, or with the obstacle map: every start pose
    and target that is too close to an obstacle re-drawn (seeded) until it is clear."""
    world, lists = random_world(N_ROBOTS, N_TASKS, ARENA, seed=SEED, dwell=DWELL)
    if world_kind == "empty":
        return world, lists
    if world_kind != "obstacles":
        raise ValueError(f"unknown study world {world_kind!r} (valid: {', '.join(WORLDS)})")
    assert config is not None
    geo = obstacle_world(config)
    rng = np.random.default_rng((SEED, 1))

    def clear(x: float, y: float, lo: float) -> tuple[float, float]:
        while not geo.allowed(x, y):
            x, y = (float(v) for v in rng.uniform(lo, ARENA - lo, 2))
        return x, y

    poses = np.array(world.initial_poses, dtype=float)
    for pose in poses:
        pose[0], pose[1] = clear(float(pose[0]), float(pose[1]), 2.0)
    lists = [[t._replace(x=xy[0], y=xy[1]) for t in tasks
              for xy in [clear(t.x, t.y, 1.0)]] for tasks in lists]
    return dataclasses.replace(world, initial_poses=poses, world=geo), lists


def completion_times(cfg: PhysicsConfig, kind: RobotType, root: Path | None = None,
                     world_kind: str = "empty", config: Config | None = None) -> dict[int, float]:
    """Completion time (s) of every task of the study scenario in ``world_kind`` (the
    obstacle world needs the ``config`` for its inflation), all robots of ``kind``."""
    _, factor, profile = kind
    world, lists = _scenario(world_kind, config)
    profs = tuple(dataclasses.replace(profile, robot=i) for i in range(N_ROBOTS)) if profile else ()
    world = dataclasses.replace(world, factor_table=np.full_like(world.factor_table, factor),
                                profiles=profs)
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
        steps = max(1, round(COST_SECONDS / cfg.dt))
        cpu_steps_per_s, _ = bare_steps_per_s(backend, world, steps)
        return steps / cpu_steps_per_s / COST_SECONDS
    finally:
        backend.close()


def dt_study(config: Config, dts: Sequence[float] = DTS,
             iterations: Sequence[int] = ITERATIONS, types: Sequence[RobotType] | None = None,
             root: Path | None = None, worlds: Sequence[str] = WORLDS) -> dict[str, Any]:
    """Run the grid (module docstring) for ``types`` (default :func:`robot_types`) in
    ``worlds``; returns rows and the recommended dt (s)."""
    cfg = config.physics
    kinds = list(types) if types is not None else robot_types(config)
    ref_cfg = dataclasses.replace(cfg, dt=FINE_DT, profile_dt=FINE_DT, control_every=1,
                                  solver_iterations=REF_ITERATIONS,
                                  profile_solver_iterations=REF_ITERATIONS)
    refs = {(k[0], w): completion_times(ref_cfg, k, root, w, config) for k in kinds for w in worlds}
    grid = [(dt, its, 1) for dt in dts for its in iterations]
    if cfg.control_every != 1:  # the configured controller rate, at the configured dt(s)
        for conf in dict.fromkeys(((cfg.dt, cfg.solver_iterations),
                                   (cfg.profile_dt, cfg.profile_solver_iterations))):
            grid.append((*conf, cfg.control_every))
    rows = []
    for dt, its, every in grid:
        c = dataclasses.replace(cfg, dt=dt, profile_dt=dt, solver_iterations=its,
                                profile_solver_iterations=its, control_every=every)
        by_world: dict[str, dict[str, float]] = {w: {} for w in worlds}
        for kind in kinds:
            name = kind[0]
            for w in worlds:
                ref = refs[(name, w)]
                got = ref if c == ref_cfg else completion_times(c, kind, root, w, config)
                if set(got) != set(ref) or not ref:
                    by_world[w][name] = float("inf")  # a task not completed at this dt
                    continue
                by_world[w][name] = max(abs(got[k] - ref[k]) / ref[k] for k in ref)
        diffs = {k[0]: max(by_world[w][k[0]] for w in worlds) for k in kinds}
        row: dict[str, Any] = {"dt": dt, "steps_per_s": round(1.0 / dt), "solver_iterations": its,
               "control_every": every, "max_rel_diff": diffs, "max_rel_diff_by_world": by_world,
               "worst": max(diffs.values()), "cpu_s_per_sim_s": stepping_cost(c, root)}
        log.info("dt 1/%d, %d iterations, control every %d: worst %.4f, %.4f cpu s per "
                 "sim s", row["steps_per_s"], its, every, row["worst"], row["cpu_s_per_sim_s"])
        rows.append(row)
    factor_names = [k[0] for k in kinds if k[2] is None]
    profile_names = [k[0] for k in kinds if k[2] is not None]
    return {"reference_dt": FINE_DT, "reference_iterations": REF_ITERATIONS,
            "tolerance": TOLERANCE, "types": [k[0] for k in kinds],
            "scenario": {"robots": N_ROBOTS, "tasks_each": N_TASKS, "arena_m": ARENA,
                         "dwell_s": DWELL, "seed": SEED, "worlds": list(worlds),
                         "obstacles": [ob._asdict() for ob in OBSTACLES]},
            "rows": rows, "recommended_dt": _largest_ok(rows, factor_names, cfg.solver_iterations),
            "recommended_profile_dt": _largest_ok(rows, profile_names,
                                                  cfg.profile_solver_iterations),
            "recommended_iterations": _fewest_ok(rows, factor_names, cfg.dt),
            "recommended_profile_iterations": _fewest_ok(rows, profile_names, cfg.profile_dt),
            "configured_dt": cfg.dt, "configured_profile_dt": cfg.profile_dt,
            "configured_iterations": cfg.solver_iterations,
            "configured_profile_iterations": cfg.profile_solver_iterations,
            "configured_control_every": cfg.control_every,
            "configured_within_tolerance": {
                **{n: d <= TOLERANCE for n, d in _configured_row(
                    rows, cfg.dt, cfg.solver_iterations, cfg.control_every)["max_rel_diff"].items()
                   if n in factor_names},
                **{n: d <= TOLERANCE for n, d in _configured_row(
                    rows, cfg.profile_dt, cfg.profile_solver_iterations,
                    cfg.control_every)["max_rel_diff"].items()
                   if n in profile_names}}}


def _configured_row(rows: list[dict[str, Any]], dt: float, iterations: int,
                    every: int) -> dict[str, Any]:
    """The row of ``dt`` s at ``iterations`` and controller every ``every`` steps."""
    for r in rows:
        if (r["dt"], r["solver_iterations"], r["control_every"]) == (dt, iterations, every):
            return r
    return {"max_rel_diff": {}}


def _fewest_ok(rows: list[dict[str, Any]], names: list[str], dt: float) -> int | None:
    """Fewest solver iterations within TOLERANCE for every type in ``names`` at ``dt`` s
    (controller at every step; None when none is, or there are no such types)."""
    if not names:
        return None
    ok = [r["solver_iterations"] for r in rows if r["dt"] == dt and r["control_every"] == 1
          and all(r["max_rel_diff"][n] <= TOLERANCE for n in names)]
    return min(ok, default=None)


def _largest_ok(rows: list[dict[str, Any]], names: list[str], iterations: int) -> float | None:
    """Largest dt (s) within TOLERANCE for every type in ``names`` at ``iterations``
    (None when no dt coarser than the reference is, or there are no such types)."""
    if not names:
        return None
    ok = [r["dt"] for r in rows if r["solver_iterations"] == iterations and r["dt"] > FINE_DT
          and r["control_every"] == 1 and all(r["max_rel_diff"][n] <= TOLERANCE for n in names)]
    return max(ok, default=None)


def dt_table(doc: dict[str, Any]) -> str:
    """The study as a Markdown table (for the README)."""
    fs = doc["types"]
    head = ("| dt (s) | solver iterations | control every | " + " | ".join(fs)
            + " | CPU s per sim s (6 robots) |")
    lines = [head, "|" + "---|" * (len(fs) + 4)]
    for r in doc["rows"]:
        cells = " | ".join(f"{100 * r['max_rel_diff'][f]:.2f} %" for f in fs)
        lines.append(f"| 1/{r['steps_per_s']} | {r['solver_iterations']} | {r['control_every']} | {cells} | "
                     f"{r['cpu_s_per_sim_s']:.4f} |")
    return "\n".join(lines)
