"""Tiny experiment configs (a sweep takes about a second) and helpers."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

TINY = {
    "name": "tiny",
    "seed": 3,
    "tasks": {"per_robot": 10},
    "learning": {"learning_auctions": 60},
    "experiment": {"mus": [2.0], "n_poor": [2, 3], "strategies": ["naive", "policy_learner"],
                   "runs": 6},
}


def write_config(folder: Path, name: str = "tiny.yaml", **experiment: object) -> Path:
    """A tiny config YAML in ``folder``; ``experiment`` keys override TINY's."""
    doc = {**TINY, "experiment": {**TINY["experiment"], **experiment}}
    path = folder / name
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


@pytest.fixture
def tiny_yaml(tmp_path: Path) -> Path:
    return write_config(tmp_path)

