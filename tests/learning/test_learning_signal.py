"""The learning signal measures the robot's own execution of a task, for every insertion
rule (issue 10, item 1), and the PGRL dead zone on a noise-free stream (item 2)."""

from __future__ import annotations

import numpy as np
import pytest

from mrta.config import Config, replace
from mrta.experiment.learners import dead_zone, dead_zone_exact
from mrta.experiment.protocol import Cell, learning_phase
from mrta.learning.pgrl import CostFactorLearner
from mrta.learning.rewards import make_reward
from mrta.rng import generator


def _within(true: list[float], learned: list[float]) -> list[bool]:
    """Within 10 % of f_i (within 0.1 for good robots)."""
    return [abs(t - f) <= (0.1 if f == 1.0 else 0.1 * f) for f, t in zip(true, learned)]


@pytest.mark.parametrize("cell", [Cell(3.0, 2), Cell(3.0, 3)])
def test_cheapest_insertion_learns_every_factor(cell: Cell) -> None:
    """Under cheapest insertion a task inserted in front of a queued one delays it; the
    award->completion signal blamed that on the robot (good robots learned 1.3-1.4). The
    leg signal does not: every learned factor is within 10 % of f_i."""
    cfg = replace(Config(), **{"auction.insertion": "cheapest"})
    lf = learning_phase(cfg, cell)
    assert all(_within(lf.true_factors, lf.team_view)), (lf.true_factors, lf.team_view)
    good = [t for f, t in zip(lf.true_factors, lf.team_view) if f == 1.0]
    assert good == [1.0] * len(good)  # a perfect estimator never moves its learner


def _noise_free(f: float, score_all: bool, theta0: float = 1.0, n: int = 900) -> list[float]:
    lr = CostFactorLearner(theta0, 0.5, 0.15, 3, make_reward("gaussian", 1.0),
                           generator(0, "dead-zone", f), score_all=score_all)
    out = []
    for _ in range(n):
        lr.observe(f)
        out.append(lr.theta)
    return out


@pytest.mark.parametrize("score_all", [False, True])
@pytest.mark.parametrize(("f", "stall"), [(2.0, 1.825), (3.0, 2.800)])
def test_pgrl_stalls_in_its_dead_zone_on_a_noise_free_stream(f: float, stall: float,
                                                              score_all: bool) -> None:
    """eps 0.5, eta 0.15: theta climbs in steps of 0.075 from 1 and stops for ever at the
    first grid point inside the dead zone [t1, t2] (f = 2: [1.781, 2.281]); it never gets
    within 5 % of f."""
    lo, hi = dead_zone_exact(f, 0.5)
    th = _noise_free(f, score_all)
    assert th[-1] == pytest.approx(stall)
    assert lo <= stall <= hi and stall - 0.075 < lo
    first = next(i for i, x in enumerate(th) if x == pytest.approx(stall))
    assert all(x == pytest.approx(stall) for x in th[first:])
    assert max(abs(x - f) for x in th) > 0.05 * f


def test_dead_zone_bounds_and_what_moves() -> None:
    """Closed form = grid search; a theta just outside the zone moves, one inside does not."""
    lo, hi = dead_zone_exact(2.0, 0.5)
    assert (lo, hi) == pytest.approx((1.7808, 2.2808), abs=1e-4)
    glo, ghi = dead_zone(2.0, 0.5, make_reward("gaussian", 1.0), n=2401)
    assert glo == pytest.approx(lo, abs=2e-3) and ghi == pytest.approx(hi, abs=2e-3)
    assert _noise_free(2.0, False, theta0=lo - 0.02, n=30)[-1] > lo - 0.02
    assert _noise_free(2.0, False, theta0=hi + 0.02, n=30)[-1] < hi + 0.02
    assert _noise_free(2.0, False, theta0=hi - 0.02, n=30)[-1] == hi - 0.02
    # the zone is about eps wide: it grows with eps
    assert np.diff([np.subtract(*dead_zone_exact(2.0, e)[::-1]) for e in (0.1, 0.3, 0.5, 1.0)]).min() > 0


@pytest.mark.parametrize(("sharing", "all_within"), [("gossip", True), ("none", False)])
def test_per_auctioneer_learners_need_sharing_to_report_every_factor(sharing: str,
                                                                     all_within: bool) -> None:
    """mu 3, 4 poor, 1000 auctions: per-auctioneer learners alone leave some robot's
    evidence-weighted factor more than 10 % off; with gossip over the comm graph every
    robot's reported factor is within 10 % of f_i."""
    cfg = replace(Config(), **{"learning.scope": "per_auctioneer", "learning.sharing": sharing})
    lf = learning_phase(cfg, Cell(3.0, 4))
    assert all(_within(lf.true_factors, lf.team_view)) is all_within, (lf.true_factors, lf.team_view)
