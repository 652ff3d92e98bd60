"""``mrta bench --experiment``: a sweep's wall time projected from a sample."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import Any

import pytest

from mrta.config import load_config, replace
from mrta.experiment.projection import LEARN, _project, project_experiment, schedule
from mrta.experiment.protocol import cells

TINY = Path(__file__).resolve().parents[1] / "fixtures" / "tiny.yaml"


def test_schedule_is_list_scheduling() -> None:
    assert schedule([3.0, 1.0, 1.0, 1.0], 2) == 3.0
    assert schedule([1.0] * 5, 2) == 3.0
    assert schedule([2.0, 2.0], 1) == 4.0


def test_projection_scales_with_runs_and_counts_the_sample() -> None:
    cfg = load_config(TINY)
    few = project_experiment(cfg, runs=2, workers=1)
    many = project_experiment(cfg, runs=200, workers=1)
    # one learning episode per cell + one sampled episode per (cell, strategy)
    assert few["episodes_sampled"] == many["episodes_sampled"] == 1 + 2
    per_run = sum(many["episode_s_by_strategy"].values())
    assert many["projected_wall_s"] > 50 * per_run  # 200 runs of each strategy, 1 worker
    assert many["core_hours"] * 3600 == pytest.approx(many["projected_wall_s_cpu"], rel=1e-9)


def test_projection_grows_with_the_runs_by_the_sampled_episode_time() -> None:
    """The replay itself on fixed sampled durations (two separate samplings' wall times
    differ by more than the small config's extra runs): on one worker, every extra run of
    every (cell, strategy) adds its sampled episode time."""
    cfg = load_config(TINY)
    episode = {"wall_s": 0.5, "cpu_s": 0.4, "tasks": 10}
    per_job: defaultdict[tuple[tuple[float, int], str], list[dict[str, Any]]] = defaultdict(list)
    for c in cells(cfg):
        per_job[((c.mu, c.n_poor), LEARN)].append({**episode, "wall_s": 2.0, "cpu_s": 2.0})
        for s in cfg.experiment.strategies:
            per_job[((c.mu, c.n_poor), s)].append(episode)
    few, many = _project(cfg, per_job, 2, 1), _project(cfg, per_job, 200, 1)
    jobs = len(cells(cfg)) * len(cfg.experiment.strategies)
    assert many["projected_wall_s"] - few["projected_wall_s"] == pytest.approx(198 * jobs * 0.5)
    assert many["projected_wall_s_cpu"] - few["projected_wall_s_cpu"] == pytest.approx(198 * jobs * 0.4)


def test_physics_projection_also_projects_the_validation() -> None:
    cfg = replace(load_config(TINY), backend="physics")
    doc = project_experiment(cfg, runs=10, workers=1)
    v = doc["validation"]
    # the validation learns on kinematic too and plays policy_learner once per learning
    # backend: on one worker its CPU time is the sweep's plus those two
    assert doc["episodes_sampled"] == 2 + 2
    assert v["core_hours"] * 3600 == pytest.approx(v["projected_wall_s_cpu"], rel=1e-9)
    extra = v["projected_wall_s"] - doc["projected_wall_s"]  # one worker: sums of wall s
    assert extra > 10 * 0.5 * doc["episode_s_by_strategy"]["policy_learner"]
    kinematic = project_experiment(load_config(TINY), runs=10, workers=1)
    assert "validation" not in kinematic
