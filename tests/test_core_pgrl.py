"""The PGRL update rule (paper Fig. 1, every case), balance, guards and Fig. 4a behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrta.config import Config, replace
from mrta.learning.pgrl import PGRL, CostFactorLearner, pgrl_adjustment
from mrta.learning.rewards import make_reward
from mrta.reports import learn_curve
from mrta.rng import generator


def test_zero_adjustment_when_unperturbed_beats_both() -> None:
    step = pgrl_adjustment([0.5], [0.9], [0.4], [0.1], 1.0)
    assert step == [0.0]


def test_adjustment_is_plus_minus_difference_normalised_times_eta_and_eps() -> None:
    # one dimension: A/|A| = sign, times eta, times eps
    assert pgrl_adjustment([0.9], [0.5], [0.4], [0.1], 0.5) == pytest.approx([0.05])
    assert pgrl_adjustment([0.2], [0.3], [0.4], [0.1], 0.5) == pytest.approx([-0.05])
    # zero is not strictly better than both (ties with +): the rule still steps
    assert pgrl_adjustment([0.5], [0.5], [0.4], [0.1], 1.0) == pytest.approx([0.1])


def test_multi_dimensional_rule_normalises_over_all_parameters() -> None:
    plus, zero, minus = [0.9, 0.1, 0.5], [0.2, 0.9, 0.3], [0.6, 0.2, 0.5]
    eps, eta = [0.1, 0.2, 0.3], 2.0
    a = np.array([0.9 - 0.6, 0.0, 0.5 - 0.5])  # dim 1 zeroed by the rule
    expected = a / np.linalg.norm(a) * eta * np.array(eps)
    assert pgrl_adjustment(plus, zero, minus, eps, eta) == pytest.approx(expected.tolist())


def test_no_step_when_all_differences_vanish() -> None:
    assert pgrl_adjustment([0.5, 0.5], [0.1, 0.1], [0.5, 0.5], [0.1, 0.1], 1.0) == [0.0, 0.0]


def test_pgrl_iteration_averages_by_perturbation_type() -> None:
    rng = generator(1, "pgrl")
    p = PGRL([1.0, 1.0], [0.1, 0.1], 1.0, 6, rng)
    signs, rewards = [], []
    for _ in range(6):
        s = p.proposal_sign()
        prop = p.proposal()
        assert prop == pytest.approx([1.0 + s[0] * 0.1, 1.0 + s[1] * 0.1])
        r = 2.0 * prop[0] - prop[1]  # reward increases with theta_0, decreases with theta_1
        signs.append(s)
        rewards.append(r)
        done = p.report(r)
    assert done and p.iterations == 1
    sig = np.array(signs)
    for n in range(2):  # balanced: each sign twice per parameter
        assert sorted(sig[:, n].tolist()) == [-1, -1, 0, 0, 1, 1]
    rw = np.array(rewards)
    avg = {v: [rw[sig[:, n] == v].mean() for n in range(2)] for v in (1, 0, -1)}
    expected = pgrl_adjustment(avg[1], avg[0], avg[-1], [0.1, 0.1], 1.0)
    assert p.theta == pytest.approx([1.0 + expected[0], 1.0 + expected[1]])
    assert p.theta[0] > 1.0 and p.theta[1] < 1.0


def test_evaluations_must_be_balanced_multiple_of_three() -> None:
    with pytest.raises(ValueError):
        PGRL([1.0], [0.1], 1.0, 4, generator(0, "x"))


def _learner(seed: int = 0, eps: float = 0.5, eta: float = 0.15) -> CostFactorLearner:
    return CostFactorLearner(1.0, eps, eta, 3, make_reward("gaussian", 1.0), generator(seed, "l"))


def test_perfect_estimator_keeps_theta_exactly_one() -> None:
    lr = _learner()
    for _ in range(500):
        lr.observe(1.0)
    assert lr.theta == 1.0


def test_learner_moves_toward_true_factor() -> None:
    lr = _learner()
    g = generator(0, "obs")
    for _ in range(200):
        lr.observe(float(g.normal(2.0, 0.1)))
    assert abs(lr.theta - 2.0) < 0.15


@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan, 0.0, -3.0, 1e308])
def test_theta_stays_positive_and_finite(bad: float) -> None:
    lr = _learner()
    for k in range(60):
        lr.observe(bad if k % 2 else 1e-300)
        assert math.isfinite(lr.theta) and lr.theta > 0


def test_fig4a_learning_curve(tmp_path) -> None:
    """Paper Fig. 4a: true factor 2, per-task noise 0.1: theta within 0.15 of 2 after at
    most 200 evaluations and stays there; a good robot stays within 1 +/- 0.1."""
    cfg = replace(Config(), **{"experiment.learn_curve_evaluations": 400})
    csv_path, png = learn_curve(cfg, 2.0, tmp_path, ["pgrl"])
    rows = [line.split(",") for line in csv_path.read_text().splitlines()[1:]]
    poor = [(int(e), float(t)) for e, t, r, *_ in rows if r == "0"]
    good = [float(t) for e, t, r, *_ in rows if r == "1"]
    assert len(poor) == 400 and png.exists()
    assert all(abs(t - 2.0) <= 0.15 for e, t in poor if e >= 200)
    assert good and all(abs(t - 1.0) <= 0.1 for t in good)
