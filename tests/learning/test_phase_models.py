"""Phase cost models (``learning.model: phases``): the estimator's components, noise-free
convergence of every learner in both models, the phase oracle, kinematic phase robots end
to end and the calibrated phase fit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrta.auction.plan import RobotPlan
from mrta.auction.strategies import make_strategy
from mrta.config import Config, ConfigError, LearningConfig, config_from_dict, replace
from mrta.estimator import bid_components, leg_components, leg_time, path_components, path_time
from mrta.experiment.calibration import Leg, phase_fit
from mrta.experiment.learners import dead_zone_exact
from mrta.experiment.protocol import (
    Cell,
    LearnedFactors,
    cell_team,
    evaluation_run,
    learning_phase,
    result_row,
)
from mrta.learning.estimators import LEARNERS, make_learner
from mrta.learning.phases import make_phase_learner
from mrta.motion.backends import make_backend
from mrta.motion.base import MotionParams, Task
from mrta.rng import generator

MOTION = MotionParams(1.0, 1.0, True)
TRUE_PHASES = np.array([1.4, 2.5, 0.8])  # factors on drive, turn, dwell time


def _legs(n: int, seed: int = 0) -> np.ndarray:
    """(n, 3) synthetic leg components (drive, turn, dwell) s, each phase a fair share."""
    rng = generator(seed, "synthetic legs")
    return np.column_stack([rng.uniform(1, 10, n), rng.uniform(0, 6, n), rng.uniform(1, 10, n)])


def test_leg_and_path_components_sum_to_the_nominal_time() -> None:
    (d, t, w), yaw = leg_components(1.0, 2.0, 0.3, 7.0, -1.0, 5.0, MOTION)
    assert (d, t, w) == pytest.approx((math.hypot(6.0, 3.0), abs(math.atan2(-3.0, 6.0) - 0.3), 5.0))
    assert (d + t + w, yaw) == pytest.approx(leg_time(1.0, 2.0, 0.3, 7.0, -1.0, 5.0, MOTION))
    path = [(3.0, 4.0), (6.0, 0.0), (6.0, 5.0)]
    comps, yaw = path_components(0.0, 0.0, 0.0, path, 2.0, MOTION)
    assert (sum(comps), yaw) == pytest.approx(path_time(0.0, 0.0, 0.0, path, 2.0, MOTION))
    assert comps[0] == pytest.approx(5.0 + 5.0 + 5.0) and comps[2] == 2.0


@pytest.mark.parametrize("insertion", ["append", "cheapest"])
def test_bid_components_sum_to_the_bid(insertion: str) -> None:
    """Every bid of a robot with a list splits into (drive, turn, dwell) that sum to it:
    the task under way in the proportions of what is left of its leg."""
    plan = RobotPlan(MOTION)
    rng = generator(0, "bids")
    pose = (10.0, 10.0, 0.0)
    for k in range(4):
        task = Task(k, 0, *rng.uniform(0, 40, 2).tolist(), 5.0, 0.0)
        plan.insert(task, len(plan), pose)
    remaining = 0.6 * plan.legs[0]
    for k in range(4, 30):
        task = Task(k, 0, *rng.uniform(0, 40, 2).tolist(), 5.0, 0.0)
        bid = plan.bid(task, remaining, pose, insertion)
        comps = bid_components(leg_components, plan.tasks, plan.yaws, pose, remaining, task,
                               bid.position, MOTION)
        assert sum(comps) == pytest.approx(bid.seconds, rel=1e-12), (k, bid)
        assert min(comps) >= 0.0


def _feed_scalar(name: str, f: float, n: int, eps: float) -> float:
    lr = make_learner(replace(LearningConfig(), learner=name), 1.0, eps, generator(0, "s", name))
    for _ in range(n):
        lr.observe(f)
    return lr.theta


def _feed_phases(name: str, n: int, eps: float) -> tuple[np.ndarray, float]:
    """The learned vector after ``n`` noise-free legs, and its median relative error in
    predicting 500 other legs."""
    lr = make_phase_learner(replace(LearningConfig(), learner=name), [1.0, 1.0, 1.0], eps,
                            generator(0, "p", name))
    for c in _legs(n):
        lr.observe(float(TRUE_PHASES @ c / c.sum()), components=c)
    held_out = _legs(500, seed=1)
    pred = np.array([lr.predict(c) for c in held_out])
    return lr.vector, float(np.median(np.abs(pred / (held_out @ TRUE_PHASES) - 1.0)))


@pytest.mark.parametrize("name", list(LEARNERS))
def test_every_scalar_learner_converges_noise_free(name: str) -> None:
    """The scalar model (f, f, f) on a noise-free stream f = 2: the estimators exactly; PGRL
    (eps = 0.1, the evaluation epsilon) stops inside its dead zone, [1.95, 2.05]."""
    theta = _feed_scalar(name, 2.0, 600, 0.1)
    if name == "pgrl":
        lo, hi = dead_zone_exact(2.0, 0.1)
        assert lo - 1e-9 <= theta <= hi + 1e-9, theta
    else:
        assert theta == pytest.approx(2.0, rel=1e-3 if name == "bayes" else 1e-9)


@pytest.mark.parametrize("name", list(LEARNERS))
def test_every_phase_learner_converges_to_a_known_phase_model_noise_free(name: str) -> None:
    """The phase model (1.4, 2.5, 0.8) from 2000 noise-free synthetic legs: the least-squares
    learners exactly (running_mean, ewma: 1e-9; bayes: its prior N(1, 1) forgotten, 1e-6);
    PGRL (eps = 0.1: steps of 0.015) to within 0.3 on each factor, predicting other legs
    within 3 % (median). PGRL's is the weaker claim: its step has a fixed length, so it
    keeps circling the model (measured over 10 seeds: largest component error 0.03-0.25)."""
    vector, pred_err = _feed_phases(name, 2000, 0.1)
    if name == "pgrl":
        assert np.abs(vector - TRUE_PHASES).max() < 0.3, vector
        assert pred_err < 0.03
    else:
        assert vector == pytest.approx(TRUE_PHASES, abs=1e-6 if name == "bayes" else 1e-9)
        assert pred_err < 1e-6


def test_the_phase_oracle_prices_each_component() -> None:
    g = np.array([[1.0, 1.0, 1.0], [1.5, 3.0, 2.0]])
    ks = make_strategy("known_state", g)
    assert ks.adjust_components is not None
    assert ks.adjust_components(0, 1, (10.0, 2.0, 5.0)) == pytest.approx(15.0 + 6.0 + 10.0)
    scalar = make_strategy("known_state", np.array([1.0, 2.0]))
    assert scalar.adjust_components is None and scalar.adjust(0, 1, 17.0) == 34.0


def _phase_cfg(learner: str) -> Config:
    return config_from_dict({
        "team": {"task_factor_sigma": 0.0,
                 "phase_models": [{"robot": 1, "drive": 1.0, "turn": 3.0, "dwell": 2.0}]},
        "learning": {"model": "phases", "learner": learner, "learning_auctions": 300},
        "experiment": {"mus": [2.0], "n_poor": [0]}})


def test_kinematic_phase_robots_teach_the_phase_learners_their_model() -> None:
    """End to end on the kinematic backend: robot 1 turns 3x and dwells 2x slower than its
    model (no per-task noise); a running-mean (least-squares) phase learner learns (1, 3, 2)
    for it and (1, 1, 1) for the others from the legs of a learning phase."""
    cfg = _phase_cfg("running_mean")
    lf = learning_phase(cfg, Cell(2.0, 0), team=cell_team(cfg, Cell(2.0, 0)))
    policy = np.asarray(lf.policy)
    assert policy.shape == (6, 3) and lf.model == "phases"
    assert policy[1] == pytest.approx([1.0, 3.0, 2.0], abs=1e-6)
    assert np.delete(policy, 1, axis=0) == pytest.approx(np.ones((5, 3)), abs=1e-6)
    back = LearnedFactors.from_json(lf.to_json())
    assert back.policy == lf.policy and back.model == "phases"


def test_phase_robots_get_a_calibrated_scalar_and_a_phase_oracle() -> None:
    cfg = _phase_cfg("pgrl")
    team = cell_team(cfg, Cell(2.0, 0))
    assert team.oracle("phases")[1] == pytest.approx([1.0, 3.0, 2.0])
    scalar = team.oracle("scalar")
    assert scalar[0] == 1.0 and 1.0 < scalar[1] < 3.0  # its mean ratio on the calibration legs


def test_phase_robots_write_plain_numbers() -> None:
    """runs.csv gets Python floats from a phase team's episode (numpy scalars would be
    written as 'np.float64(...)')."""
    cfg = _phase_cfg("running_mean")
    cell = Cell(2.0, 0)
    team = cell_team(cfg, cell)
    res = evaluation_run(cfg, cell, team, LearnedFactors.untrained(cell, team), "known_state", 0,
                         make_backend("kinematic", cfg))
    row = result_row(cfg, cell, "known_state", 0, res)
    assert all(type(row[k]) is float for k in ("score", "total_cost", "sim_time")), row


def test_phase_models_are_validated() -> None:
    with pytest.raises(ConfigError, match=r"team.phase_models\[0\].robot"):
        config_from_dict({"team": {"phase_models": [{"robot": 9}]}}, "x.yaml")
    with pytest.raises(ConfigError, match="kinematic backend with factor robots only"):
        config_from_dict({"backend": "physics", "team": {"phase_models": [{"robot": 0}]}}, "x.yaml")
    with pytest.raises(ConfigError, match="model"):
        config_from_dict({"learning": {"model": "vector"}}, "x.yaml")


def test_the_calibrated_phase_fit_recovers_a_phase_model() -> None:
    """Synthetic calibration legs (no physics): actual = g . components exactly (every
    factor at least nominal, as a physical robot's are: see PHASE_FLOOR)."""
    cfg = Config()
    true = np.array([1.4, 2.5, 1.3])
    legs = []
    for d, t, _ in _legs(12).tolist():
        comps = np.array([d, t, cfg.tasks.dwell])
        legs.append(Leg(d * cfg.robot.speed, t * cfg.robot.turn_rate, float(comps.sum()),
                        float(true @ comps), 0.0))
    assert phase_fit(cfg, legs) == pytest.approx(true.tolist(), abs=1e-9)
    assert phase_fit(cfg, []) is None
