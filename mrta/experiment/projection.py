"""``mrta bench --experiment CONFIG [--runs N]``: what a whole sweep will cost, before it runs.

Measures a sample of the sweep's own episodes on this machine's cores, in a process pool
like ``mrta run``: for every cell one learning episode (scaled to the phase's
``learning.learning_auctions`` by announced tasks) and ``samples`` evaluation episodes of
every strategy. Evaluation episodes of ``policy_learner`` are played with the cell's true
factors as the learned policy (a trained policy's stand-in: its allocation is what the
sweep will see). The sweep is then replayed as the runner schedules it (learning phases on
the pool, then one job per chunk of runs, each taken by the next free worker) with the
measured durations:

- ``projected_wall_s``: wall seconds of the whole sweep at N runs per cell and strategy on
  ``workers`` processes (episode wall times measured under the current load);
- ``projected_wall_s_cpu``: the same from CPU seconds (a machine nobody else uses);
- ``core_hours``: CPU hours of the whole sweep (what a cluster would bill);
- ``calibration_s``: wall seconds of the calibrate stage, measured (physical profiles; it
  runs once before the sweep and is included in ``projected_wall_s``);
- ``validation`` (physics configs): the same projection for ``mrta validate-physics``
  CONFIG: learning phases on both backends (a kinematic learning episode is sampled too),
  then every strategy on physics with ``policy_learner`` once per learning backend, one
  job per run, scheduled as the validation does.
"""

from __future__ import annotations

import logging
import math
import statistics
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

from mrta.config import Config, replace
from mrta.experiment.executors import make_executor
from mrta.experiment.protocol import Cell, LearnedFactors, cells, evaluation_run, learning_phase
from mrta.experiment.runner import chunk_size, default_workers
from mrta.experiment.stages import calibrate_stage, team_stage
from mrta.experiment.variants import learn_keys, variant_list
from mrta.motion.backends import make_backend
from mrta.scenario import Team

log = logging.getLogger(__name__)

LEARN = "learning"
LEARN_KINEMATIC = "learning@kinematic"  # the validation's second learning backend
RAY_ADVICE_H = 4.0  # projected wall hours beyond which the report suggests Ray


def _stand_in(cfg: Config, cell: Cell, team: Team) -> LearnedFactors:
    """The cell's true factors as a learned policy (shape of the configured scope)."""
    f = [float(x) for x in team.true_factors]
    policy: list[Any] = f if cfg.learning.scope == "centralized" else [list(f) for _ in f]
    return LearnedFactors(cell, f, policy, f, 0, 0)


def sample_episode(args: tuple[Config, Cell, str, int, Team]) -> dict[str, Any]:
    """Time one episode of the sweep in this process: (cfg, cell, strategy or LEARN, run,
    the cell's team).

    Returns wall and CPU seconds, and for LEARN the tasks the episode announced."""
    cfg, cell, what, run, team = args
    c0, w0 = time.process_time(), time.perf_counter()
    if what in (LEARN, LEARN_KINEMATIC):
        if what == LEARN_KINEMATIC:
            cfg = replace(cfg, backend="kinematic")
        per_episode = cfg.team.n_robots * cfg.tasks.per_robot
        one = replace(cfg, **{"learning.learning_auctions": per_episode})
        tasks = learning_phase(one, cell, team=team).auctions
    else:
        backend = make_backend(cfg.backend, cfg)
        try:
            tasks = evaluation_run(cfg, cell, team, _stand_in(cfg, cell, team), what, run, backend).tasks_total
        finally:
            backend.close()
    return {"cell": (cell.mu, cell.n_poor), "what": what, "run": run, "tasks": tasks,
            "wall_s": time.perf_counter() - w0, "cpu_s": time.process_time() - c0}


def schedule(durations: list[float], workers: int) -> float:
    """Makespan (s) of jobs taken in order by the next free of ``workers`` workers."""
    free = [0.0] * max(1, workers)
    for d in durations:
        i = min(range(len(free)), key=free.__getitem__)
        free[i] += d
    return max(free, default=0.0)


def project_experiment(cfg: Config, runs: int | None = None, workers: int | None = None,
                       samples: int = 1, source: str = "",
                       calibration: Path | None = None) -> dict[str, Any]:
    """Sample the sweep of ``cfg`` and project it to ``runs`` runs per cell and strategy
    (default: the config's) on ``workers`` processes (default: as ``mrta run``).
    ``calibration``: a calibration.json made for ``cfg`` to read instead of calibrating
    (``calibration_s`` is then the time to read it; the report names the file)."""
    runs = runs or cfg.experiment.runs
    workers = workers or cfg.experiment.workers or default_workers()
    grid = cells(cfg)
    strategies = list(cfg.experiment.strategies)
    c0 = time.perf_counter()
    teams = team_stage(cfg, calibrate_stage(cfg, given=calibration))
    calibration_s = time.perf_counter() - c0 if cfg.profiles.mode == "physical" else 0.0
    validates = cfg.backend == "physics"
    items: list[tuple[Config, Cell, str, int, Team]] = [(cfg, c, LEARN, 0, teams[c]) for c in grid]
    if validates:
        items += [(cfg, c, LEARN_KINEMATIC, 0, teams[c]) for c in grid]
    items += [(cfg, c, s, k, teams[c]) for c in grid for s in strategies for k in range(samples)]
    t0 = time.perf_counter()
    with make_executor("local", workers) as ex:
        measured = list(ex.map_unordered(sample_episode, items))
    sample_wall = time.perf_counter() - t0
    per_job: dict[tuple[tuple[float, int], str], list[dict[str, Any]]] = defaultdict(list)
    for m in measured:
        per_job[(tuple(m["cell"]), m["what"])].append(m)
    out: dict[str, Any] = {"experiment": source or cfg.name, "backend": cfg.backend,
                           "runs": runs, "workers": workers, "cells": len(grid),
                           "strategies": strategies, "episodes_sampled": len(measured),
                           "sample_wall_s": sample_wall, "calibration_s": calibration_s,
                           "calibration_given": None if calibration is None else str(calibration),
                           **_project(cfg, per_job, runs, workers, calibration_s)}
    by_runs = {n: _project(cfg, per_job, n, workers, calibration_s)
               for n in sorted({1, 10, 100, runs, cfg.experiment.runs})}
    out["projected_wall_s_by_runs"] = {str(n): p["projected_wall_s"] for n, p in by_runs.items()}
    out["projected_wall_s_cpu_by_runs"] = {str(n): p["projected_wall_s_cpu"]
                                           for n, p in by_runs.items()}
    if validates:
        out["validation"] = _project_validation(cfg, per_job, runs, workers, calibration_s)
    hours = out["projected_wall_s"] / 3600.0
    out["advice"] = (f"about {hours:.1f} h on {workers} local worker(s)"
                     + ("; consider --executor ray on more cores" if hours > RAY_ADVICE_H else ""))
    log.info("projection of %s: %.0f s wall (%.0f s from cpu), %.2f core-hours", out["experiment"],
             out["projected_wall_s"], out["projected_wall_s_cpu"], out["core_hours"])
    return out


def _project(cfg: Config, per_job: dict[tuple[tuple[float, int], str], list[dict[str, Any]]],
             runs: int, workers: int, calibration_s: float = 0.0) -> dict[str, Any]:
    """Replay the sweep at ``runs`` runs per cell and strategy with the sampled durations
    (after ``calibration_s`` of calibration)."""
    grid, strategies = cells(cfg), list(cfg.experiment.strategies)
    scale = cfg.learning.learning_auctions
    chunk = chunk_size(cfg, len(grid) * len(strategies) * runs, workers)
    out: dict[str, Any] = {}
    for key in ("wall_s", "cpu_s"):
        learn = []
        for c in grid:
            m = per_job[((c.mu, c.n_poor), LEARN)][0]
            learn.append(m[key] * scale / max(m["tasks"], 1))
        evals = []
        for c in grid:
            for s in strategies:
                mean = statistics.fmean(m[key] for m in per_job[((c.mu, c.n_poor), s)])
                evals += [mean * min(chunk, runs - i) for i in range(0, runs, chunk)]
        wall = calibration_s + schedule(learn, workers) + schedule(evals, workers)
        if not math.isfinite(wall):  # pragma: no cover - defensive
            raise RuntimeError("projection failed: a sampled episode took no finite time")
        if key == "wall_s":
            out["projected_wall_s"] = wall
            out["learning_s_per_cell"] = statistics.fmean(learn)
            out["episode_s_by_strategy"] = {
                s: statistics.fmean(m[key] for c in grid for m in per_job[((c.mu, c.n_poor), s)])
                for s in strategies}
        else:
            out["projected_wall_s_cpu"] = wall
            out["core_hours"] = (calibration_s + sum(learn) + sum(evals)) / 3600.0
    return out


def _learn_s(cfg: Config, m: dict[str, Any], key: str) -> float:
    """A learning phase's seconds from its sampled episode (scaled by announced tasks)."""
    return float(m[key]) * cfg.learning.learning_auctions / max(int(m["tasks"]), 1)


def _project_validation(cfg: Config, per_job: dict[tuple[tuple[float, int], str], list[dict[str, Any]]],
                        runs: int, workers: int, calibration_s: float) -> dict[str, Any]:
    """Replay ``mrta validate-physics`` at ``runs`` runs per cell and variant
    (:func:`~mrta.experiment.variants.variant_list`): first one learning phase per learner,
    model and backend (physics ones first; every one timed by the sampled learning episode
    of its backend) beside the runs that need no learned factors, then every learner
    variant (timed by the sampled ``policy_learner`` episode; ``known_state`` of either
    family by the sampled ``known_state`` episode), in the validation's job order."""
    grid = cells(cfg)
    vlist = variant_list(cfg)
    keys = learn_keys(cfg)
    out: dict[str, Any] = {"command": "mrta validate-physics", "runs": runs,
                           "variants": [v.name for v in vlist], "learning_phases": len(keys) * len(grid)}
    for key in ("wall_s", "cpu_s"):
        first: list[float] = []
        for place, _, _ in keys:
            what = LEARN if place == cfg.backend else LEARN_KINEMATIC
            first += [_learn_s(cfg, per_job[((c.mu, c.n_poor), what)][0], key) for c in grid]
        second: list[float] = []
        for c in grid:
            for v in vlist:
                mean = statistics.fmean(m[key] for m in per_job[((c.mu, c.n_poor), v.strategy)])
                (second if v.learns else first).extend([mean] * runs)
        wall = calibration_s + schedule(first, workers) + schedule(second, workers)
        if key == "wall_s":
            out["projected_wall_s"] = wall
        else:
            out["projected_wall_s_cpu"] = wall
            out["core_hours"] = (calibration_s + sum(first) + sum(second)) / 3600.0
    return out
