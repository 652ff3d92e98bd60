"""The score-all fast path (one whole iteration per observation, no block drawn) must move
theta exactly as scoring every proposal of a drawn block through PGRL.report does."""

from __future__ import annotations

import pytest

from mrta.learning.pgrl import PGRL, CostFactorLearner
from mrta.learning.rewards import make_reward
from mrta.rng import generator


@pytest.mark.parametrize("evaluations", [3, 6, 9])
@pytest.mark.parametrize("shape", ["gaussian", "triangular"])
def test_fast_path_equals_scoring_every_proposal(evaluations: int, shape: str) -> None:
    reward = make_reward(shape, 1.0)
    bounds = (0.05, 3.0)  # low enough that the +eps proposal is clipped near the top
    fast = CostFactorLearner(1.0, 0.5, 0.15, evaluations, reward, generator(0, "fast"),
                             theta_min=bounds[0], theta_max=bounds[1], score_all=True)
    ref = PGRL([1.0], [0.5], 0.15, evaluations, generator(0, "ref"), bounds=bounds)
    draws = generator(1, "ratios").lognormal(mean=0.9, sigma=0.4, size=400)
    moved = 0
    for i, ratio in enumerate(draws):
        if i == 200:  # a detected change: both jump to the same theta
            fast.restart(0.4)
            ref.theta, ref._rewards = [0.4], []
            ref._start_iteration()
        before = fast.theta
        fast.observe(float(ratio))
        for prop in list(ref._proposals):
            ref.report(reward(float(ratio) / prop[0]))
        assert fast.theta == ref.theta[0], f"observation {i}"
        moved += fast.theta != before
    assert moved > 20  # theta really moved (the comparison is not between two constants)
    assert fast._pgrl.iterations == ref.iterations
