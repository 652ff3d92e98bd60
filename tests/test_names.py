"""The built-in name lists of mrta.names are the registries' names, and the config validates
names without importing the implementations."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import pytest

from mrta import names, registry
from mrta.auction.plan import RobotPlan
from mrta.auction.strategies import STRATEGIES
from mrta.config import PROFILE_VALUE_MAX, ProfileRanges
from mrta.learning.drift import DETECTORS
from mrta.learning.estimators import LEARNERS
from mrta.learning.rewards import REWARD_SHAPES
from mrta.motion.backends import BACKENDS
from mrta.motion.base import MotionParams, Task


@pytest.mark.parametrize("declared,registry_names", [
    (names.STRATEGIES, tuple(STRATEGIES)),
    (names.LEARNERS, tuple(LEARNERS)),
    (names.CHANGE_DETECTORS, tuple(DETECTORS)),
    (names.REWARD_SHAPES, tuple(REWARD_SHAPES)),
    (names.BACKENDS, tuple(BACKENDS)),
    (names.PROFILE_KINDS, tuple(f.name for f in dataclasses.fields(ProfileRanges))),
    (names.PROFILE_KINDS, tuple(PROFILE_VALUE_MAX)),
], ids=["strategies", "learners", "detectors", "rewards", "backends", "profile_ranges",
        "profile_bounds"])
def test_names_are_the_registries(declared: tuple[str, ...], registry_names: tuple[str, ...]) -> None:
    assert declared == registry_names


def test_every_insertion_rule_is_implemented() -> None:
    plan = RobotPlan(MotionParams())
    for k in range(3):
        plan.insert(Task(k, 0, 5.0 * k, 1.0, 0.0, 0.0), k, (0.0, 0.0, 0.0))
    for rule in names.INSERTION_RULES:
        plan.bid(Task(9, 0, 2.0, 2.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0), insertion=rule)
    with pytest.raises(KeyError, match="unknown insertion rule 'bogus'"):
        plan.bid(Task(9, 0, 2.0, 2.0, 0.0, 0.0), 0.0, (0.0, 0.0, 0.0), insertion="bogus")


def test_a_registry_that_differs_from_its_names_fails_at_import() -> None:
    with pytest.raises(RuntimeError, match="the strategy registry .* differs from mrta.names"):
        registry.builtin({**STRATEGIES, "extra": STRATEGIES["naive"]}, names.STRATEGIES, "strategy")


def test_validating_a_config_imports_no_implementation() -> None:
    code = ("import sys; from mrta.config import load_config; "
            "load_config('tests/fixtures/tiny.yaml'); "
            "print(' '.join(sorted(m for m in sys.modules if m.startswith('mrta'))))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    config_parts = {"mrta.config", "mrta.config.fields", "mrta.config.world", "mrta.config.run",
                    "mrta.config.checks", "mrta.config.loading"}
    assert set(loaded) == {"mrta", "mrta.errors", "mrta.names", "mrta.registry"} | config_parts
