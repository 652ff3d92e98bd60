"""Scaling bench: growth-order fit and a tiny run that writes its files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mrta.config import Config, replace
from mrta.experiment.scaling import growth_order, scaling_bench, scaling_table


def test_growth_order_recovers_a_power_law() -> None:
    sizes = [6, 12, 25, 50, 100]
    assert growth_order(sizes, [3e-4 * s**2 for s in sizes]) == pytest.approx(2.0)
    assert growth_order(sizes, [0.5 * s for s in sizes]) == pytest.approx(1.0)


def test_tiny_scaling_bench_writes_json_and_png(tmp_path: Path) -> None:
    cfg = replace(Config(), **{"tasks.per_robot": 5})
    doc = scaling_bench(cfg, tmp_path, density_sizes=[6, 12], team_sizes=[3, 6],
                        tasks_per_robot=[5, 10], physics_team_sizes=[])
    assert [s["name"] for s in doc["series"]] == ["constant_density", "kinematic_n_robots",
                                                 "kinematic_tasks_per_robot"]
    dense = doc["series"][0]
    assert [(p["n_robots"], p["tasks_each"], p["tasks"]) for p in dense["points"]] == [
        (6, 50, 300), (12, 50, 600)]
    assert dense["points"][1]["arena_m"] == pytest.approx(50.0 * 2 ** 0.5)  # area x 2
    assert all(p["seconds"] > 0 for s in doc["series"] for p in s["points"])
    assert all(isinstance(s["exponent"], float) for s in doc["series"])
    assert doc["series"][1]["points"][1]["tasks"] == 30
    assert json.loads((tmp_path / "scaling.json").read_text())["series"][2]["points"][0]["tasks"] == 30
    assert (tmp_path / "scaling.png").stat().st_size > 1000
    assert "slope" in scaling_table(doc)
