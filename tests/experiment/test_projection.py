"""``mrta bench --experiment``: a sweep's wall time projected from a sample."""

from __future__ import annotations

from pathlib import Path

import pytest

from mrta.config import load_config
from mrta.experiment.projection import project_experiment, schedule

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
    assert many["projected_wall_s"] > few["projected_wall_s"]
    assert many["core_hours"] * 3600 == pytest.approx(many["projected_wall_s_cpu"], rel=1e-9)
