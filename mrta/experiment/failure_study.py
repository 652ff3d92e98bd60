"""Recoveries, robot failures and lost tasks per strategy in a physics world.

Plays ``--runs`` evaluation episodes per cell of a config (``experiment.n_poor`` cells, the
runs of :func:`~mrta.experiment.protocol.evaluation_run`: the same worlds for every strategy,
common random numbers) for every strategy of ``experiment.strategies`` on the physics
backend, and reports per strategy, over all episodes of all cells: recoveries, robot
failures, tasks lost (never completed) and re-auctions per episode, mean with a 95 %
confidence interval (t), and the paired difference of robot failures against ``naive``;
and who failed (degraded or nominal robots) against how much the degraded robots did (tasks
completed, busy time), their exposure.
``policy_learner`` starts from theta learned on the kinematic backend (calibrated scalars,
same obstacles and planner), as ``mrta validate-physics``'s ``policy_learner@kinematic``.

    mrta failure-study CONFIG [--runs N] [--workers W] [--strategies S ...] [--json PATH]
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mrta.config import Config, replace
from mrta.experiment.executors import make_executor
from mrta.experiment.protocol import (
    Cell,
    LearnedFactors,
    cells,
    evaluation_run,
    learning_phase,
)
from mrta.experiment.stages import calibrate_stage, team_stage
from mrta.experiment.stats import mean_std, paired_difference, t_quantile_975
from mrta.motion.backends import make_backend
from mrta.scenario import Team

log = logging.getLogger(__name__)

METRICS = ("recoveries", "robot_failures", "failures_on_zones", "tasks_lost", "reauctions", "misses",
           "degraded_failures", "nominal_failures", "degraded_tasks", "degraded_busy_s",
           "degraded_leg_nominal_s")
#: who failed and how much the degraded robots did (their exposure): absent from rows of
#: studies run before they were counted
EXPOSURE = METRICS[6:]
#: the mean nominal time of the degraded robots' completed legs, s (NaN: none completed)
LEG_METRIC = "degraded_leg_nominal_s"


@dataclass(frozen=True)
class _Job:
    cfg: Config
    cell: Cell
    team: Team
    strategy: str
    run: int
    learned: LearnedFactors | None


def _episode(job: _Job) -> dict[str, Any]:
    """One physics evaluation episode; its counts."""
    cfg = replace(job.cfg, backend="physics")
    team = job.team
    poor = set(team.poor)
    learned = job.learned or LearnedFactors.untrained(job.cell, team)
    backend = make_backend("physics", cfg)
    t0 = time.perf_counter()
    try:
        res = evaluation_run(cfg, job.cell, team, learned, job.strategy, job.run, backend)
        recoveries, misses = backend.recoveries, backend.misses  # type: ignore[attr-defined]
        floor = cfg.arena.floor
        on_zones = sum(w != floor for w in backend.failures_on)  # type: ignore[attr-defined]
        failed = [not backend.alive(i)  # type: ignore[attr-defined]
                  for i in range(len(res.robot_tasks))]
    finally:
        backend.close()
    return {"n_poor": job.cell.n_poor, "strategy": job.strategy, "run": job.run,
            "recoveries": recoveries, "robot_failures": res.robot_failures,
            "failures_on_zones": on_zones,
            "tasks_lost": res.tasks_failed, "reauctions": res.reauctions, "misses": misses,
            "degraded_failures": sum(failed[i] for i in poor),
            "nominal_failures": sum(f for i, f in enumerate(failed) if i not in poor),
            "degraded_tasks": sum(res.robot_tasks[i] for i in poor),
            "degraded_busy_s": sum(res.robot_costs[i] for i in poor),
            "degraded_leg_nominal_s": mean_std(c.leg_nominal for c in res.completions  # s, NaN: none
                                               if c.robot in poor and math.isfinite(c.leg_nominal))[0],
            "score": res.score, "sim_time": res.sim_time, "wall_s": time.perf_counter() - t0}


def _ci(values: list[float]) -> tuple[float, float, float]:
    """Mean and its 95 % t interval."""
    m, s = mean_std(values)
    half = t_quantile_975(len(values) - 1) * s / math.sqrt(len(values)) if len(values) > 1 else math.nan
    return m, m - half, m + half


def study(cfg: Config, runs: int, workers: int = 1, rows_out: Path | None = None,
          calibration: Path | None = None) -> list[dict[str, Any]]:
    """Every (cell, strategy, run) episode; one row each (also appended to ``rows_out``,
    one JSON line per episode as it ends, when given). ``calibration``: a calibration.json
    made for ``cfg`` to read instead of calibrating."""

    cfg = replace(cfg, **{"experiment.runs": runs})
    teams = team_stage(cfg, calibrate_stage(cfg, given=calibration))
    learned: dict[Cell, LearnedFactors] = {}
    if "policy_learner" in cfg.experiment.strategies:
        for cell in cells(cfg):
            learned[cell] = learning_phase(replace(cfg, backend="kinematic"), cell, team=teams[cell])
    # run-major: an interrupted study has every cell and strategy equally often
    jobs = [_Job(cfg, cell, teams[cell], s, k, learned.get(cell) if s == "policy_learner" else None)
            for k in range(runs) for cell in cells(cfg) for s in cfg.experiment.strategies]
    rows = []
    t0 = time.perf_counter()
    with make_executor("local", workers, None) as ex:
        for row in ex.map_unordered(_episode, jobs):
            rows.append(row)
            elapsed = time.perf_counter() - t0
            log.info("failure study: %d of %d episodes (%s, run %d: %d failures), %.0f s, about "
                     "%.0f s to go", len(rows), len(jobs), row["strategy"], row["run"],
                     row["robot_failures"], elapsed, elapsed * (len(jobs) - len(rows)) / len(rows))
            if rows_out is not None:
                with rows_out.open("a", encoding="utf-8") as f:
                    f.write(json.dumps(row) + "\n")
    return sorted(rows, key=lambda r: (r["n_poor"], r["run"], r["strategy"]))


def summarize(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per strategy: each metric's mean and 95 % CI per episode; robot failures minus
    naive's, paired over (cell, run)."""
    out: dict[str, dict[str, Any]] = {}
    by = {s: [r for r in rows if r["strategy"] == s] for s in dict.fromkeys(r["strategy"] for r in rows)}
    naive = {(r["n_poor"], r["run"]): float(r["robot_failures"]) for r in by.get("naive", [])}
    for s, rs in by.items():
        out[s] = {"episodes": len(rs), **{m: _ci([float(r.get(m, math.nan)) for r in rs]) for m in METRICS}}
        # an episode in which no degraded robot completed a leg has no leg time: left out
        legs = [float(r.get(LEG_METRIC, math.nan)) for r in rs]
        out[s][LEG_METRIC] = _ci([v for v in legs if not math.isnan(v)])
        out[s]["episodes_with_degraded_legs"] = sum(not math.isnan(v) for v in legs)
        if naive and s != "naive":
            mine = {(r["n_poor"], r["run"]): float(r["robot_failures"]) for r in rs}
            keys = sorted(set(mine) & set(naive))
            index = {k: i for i, k in enumerate(keys)}
            out[s]["failures_minus_naive"] = paired_difference(
                {index[k]: mine[k] for k in keys}, {index[k]: naive[k] for k in keys})
        out[s]["sim_time_mean"] = float(np.mean([r["sim_time"] for r in rs]))
    return out


def report(summary: dict[str, dict[str, Any]]) -> str:
    """The per-strategy table (Markdown), and the exposure table when the rows have it."""
    def cell(v: tuple[float, float, float], digits: int = 2) -> str:
        return f"{v[0]:.{digits}f} [{v[1]:.{digits}f}, {v[2]:.{digits}f}]"

    lines = ["| strategy | episodes | recoveries / episode | robot failures / episode | "
             "failures minus naive (paired) | failures on a surface zone / episode | tasks lost / "
             "episode | re-auctions / episode | missed arrivals / episode |",
             "|---|---|---|---|---|---|---|---|---|"]
    for s, d in summary.items():
        diff = d.get("failures_minus_naive")
        dtxt = "–" if diff is None else (f"{diff['mean']:+.2f} [{diff['ci95'][0]:+.2f}, "
                                         f"{diff['ci95'][1]:+.2f}]")
        lines.append(f"| {s} | {d['episodes']} | {cell(d['recoveries'])} | "
                     f"{cell(d['robot_failures'])} | {dtxt} | {cell(d['failures_on_zones'])} | "
                     f"{cell(d['tasks_lost'])} | "
                     f"{cell(d['reauctions'])} | {cell(d['misses'])} |")
    if any(not math.isnan(d[m][0]) for d in summary.values() for m in EXPOSURE):
        lines += ["", "| strategy | failures of degraded robots / episode | failures of nominal robots "
                  "/ episode | tasks completed by degraded robots / episode | degraded robots' busy "
                  "time / episode, s | nominal time of their completed legs, s |", "|---|---|---|---|---|---|"]
        for s, d in summary.items():
            n, episodes = d.get("episodes_with_degraded_legs", d["episodes"]), d["episodes"]
            over = "" if n == episodes else f" ({n} of {episodes} episodes: none in the others)"
            lines.append(f"| {s} | {cell(d['degraded_failures'])} | {cell(d['nominal_failures'])} | "
                         f"{cell(d['degraded_tasks'])} | {cell(d['degraded_busy_s'], 0)} | "
                         f"{cell(d[LEG_METRIC], 1)}{over} |")
    return "\n".join(lines)
