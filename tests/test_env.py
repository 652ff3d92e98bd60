"""mrta.env: the PettingZoo ParallelEnv of the auction (docs/rl.md)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence
from pettingzoo.test import parallel_api_test, parallel_seed_test

import mrta.env
from mrta import api
from mrta.config import Config, replace
from mrta.env.policies import BidRule, PGRLInTheLoop, RandomPolicy, play
from mrta.errors import MrtaError

SHORT = {"tasks.per_robot": 12, "learning.learning_auctions": 150}  # a quick episode


@pytest.mark.parametrize("mode", ["factors", "winner"])
def test_parallel_api_test_passes_without_warnings(mode: str) -> None:
    env = mrta.env.parallel_env(action_mode=mode, **SHORT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # "Live agent was not given ..." and the like fail
        parallel_api_test(env, num_cycles=400)


def test_parallel_seed_test_passes() -> None:
    parallel_seed_test(lambda: mrta.env.parallel_env(**SHORT))


def _trace(env: mrta.env.AuctionEnv, seed: int) -> list[object]:
    """Everything a masked random policy's episode returns, step by step."""
    observations, infos = env.reset(seed=seed)
    policy = RandomPolicy(env, seed=7)
    out: list[object] = [observations, infos]
    while env.agents:
        out.append(env.step(policy(observations, infos)))
        observations, infos = out[-1][0], out[-1][4]  # type: ignore[index]
    return out


def test_winner_mode_is_deterministic_under_its_seed() -> None:
    """The seed test for the masked Discrete mode (parallel_seed_test samples without the
    mask, which a winner action must respect)."""
    a = _trace(mrta.env.parallel_env(action_mode="winner", **SHORT), 3)
    b = _trace(mrta.env.parallel_env(action_mode="winner", **SHORT), 3)
    c = _trace(mrta.env.parallel_env(action_mode="winner", **SHORT), 4)
    assert data_equivalence(a, b)
    assert not data_equivalence(a, c)


@pytest.mark.parametrize("mode", ["factors", "winner"])
def test_observations_lie_in_their_spaces_and_one_agent_decides(mode: str) -> None:
    env = mrta.env.parallel_env(action_mode=mode, **SHORT)
    observations, infos = env.reset(seed=1)
    policy = RandomPolicy(env, seed=1)
    steps = 0
    while env.agents:
        for agent, obs in observations.items():
            assert env.observation_space(agent).contains(obs), agent
        assert sum(o["deciding"][0] for o in observations.values()) == 1
        decider = next(o for o in observations.values() if o["deciding"][0])
        assert decider["bidders"].sum() >= 1 and decider["bids"][decider["bidders"] == 1].min() > 0
        observations, _, _, _, infos = env.step(policy(observations, infos))
        steps += 1
    assert steps == env.result.auctions == 12 * env.n  # one step per auction


def test_pgrl_in_the_loop_scores_as_mrta_episode_of_the_same_seed() -> None:
    """The env adds no behaviour: the project's PGRL learners driving the env score what
    ``mrta episode --strategy policy_learner`` prints for the same seed and run."""
    shorter = {"tasks.per_robot": 25, "learning.learning_auctions": 400}
    env = mrta.env.parallel_env("experiments/fig5.yaml", run=1, n_poor=3, mu=3.0, **shorter)
    result, returns = play(env, PGRLInTheLoop, seed=4)
    cli = subprocess.run([sys.executable, "-m", "mrta", "episode", "experiments/fig5.yaml",
                          "--seed", "4", "--run", "1", "--mu", "3", "--poor", "3",
                          "--strategy", "policy_learner",
                          *(f"--set={k}={v}" for k, v in shorter.items())],
                         capture_output=True, text=True, check=True)
    printed = json.loads(cli.stdout)
    assert result.score == printed["score"]
    assert sum(returns.values()) == pytest.approx(printed["score"], rel=1e-12)


@pytest.mark.parametrize("mode", ["factors", "winner"])
def test_bid_rules_replay_naive_and_known_state(mode: str) -> None:
    cfg = replace(Config(), **SHORT)
    env = mrta.env.parallel_env(cfg, action_mode=mode)
    naive, _ = play(env, lambda e: BidRule(e, np.ones(e.n)), seed=2)
    oracle, _ = play(env, lambda e: BidRule(e, e.team.true_factors), seed=2)
    seeded = replace(cfg, seed=2)
    expect_naive = api.run_episode(seeded, 2.0, 2, "naive").result
    expect_oracle = api.run_episode(seeded, 2.0, 2, "known_state").result
    assert (naive.score, naive.completions[-1].time) == (expect_naive.score, expect_naive.completions[-1].time)
    assert oracle.score == expect_oracle.score
    assert oracle.score != naive.score  # the two rules do allocate differently here


def test_rewards_are_each_agents_task_reward_over_the_team_cost() -> None:
    """With the time cap at the last announcement, tasks are left over (the episode is
    truncated) and each agent's reward counts its own completed tasks."""
    env = mrta.env.parallel_env(**SHORT, **{"physics.time_cap_factor": 1.0})
    observations, infos = env.reset(seed=5)
    policy = RandomPolicy(env, seed=5)
    returns = dict.fromkeys(env.agents, 0.0)
    while env.agents:
        observations, rewards, terminations, truncations, infos = env.step(policy(observations, infos))
        for agent, reward in rewards.items():
            returns[agent] += reward
    result = env.result
    assert result is not None and result.tasks_failed > 0
    assert all(truncations.values()) and not any(terminations.values())
    own = [sum(c.reward for c in result.completions if c.origin == i) for i in range(env.n)]
    assert [returns[mrta.env.agent_name(i)] for i in range(env.n)] == \
           pytest.approx([r / result.total_cost for r in own], rel=1e-12)
    assert sum(returns.values()) == pytest.approx(result.score, rel=1e-12)
    assert len({round(r, 12) for r in returns.values()}) > 1  # per agent here, not one number


def test_reset_without_a_seed_plays_the_next_run() -> None:
    cfg = replace(Config(), **SHORT)
    env = mrta.env.parallel_env(cfg)
    first, _ = play(env, lambda e: BidRule(e, np.ones(e.n)), seed=6)
    second, _ = play(env, lambda e: BidRule(e, np.ones(e.n)))
    assert env.run == 1
    assert first.score == api.run_episode(replace(cfg, seed=6), 2.0, 2, "naive", run=0).result.score
    assert second.score == api.run_episode(replace(cfg, seed=6), 2.0, 2, "naive", run=1).result.score


def test_infos_feed_every_learning_signal_to_the_awarding_agent() -> None:
    env = mrta.env.parallel_env(**SHORT)
    observations, infos = env.reset(seed=0)
    policy = RandomPolicy(env, seed=0)
    fed: list[tuple[int, int, int, float, tuple[int, ...]]] = []
    while env.agents:
        for agent, info in infos.items():
            assert all(mrta.env.agent_name(e[1]) == agent for e in info["feedback"])
            fed += info["feedback"]
        observations, _, _, _, infos = env.step(policy(observations, infos))
    fed += [e for info in infos.values() for e in info["feedback"]]
    assert sorted(e[0] for e in fed) == list(range(len(fed)))  # each once, seq 0..N-1
    assert len(fed) == env.result.tasks_completed and all(e[3] > 0 for e in fed)


def test_a_bad_action_is_a_one_line_error() -> None:
    env = mrta.env.parallel_env(action_mode="winner", auction__comm_range=5.0, **SHORT)
    observations, _ = env.reset(seed=0)
    agent, obs = next((a, o) for a, o in observations.items() if o["deciding"][0])
    outsider = int(np.flatnonzero(obs["action_mask"] == 0)[0])
    with pytest.raises(ValueError, match=f"{agent}: action {outsider} is not a bidder"):
        env.step({agent: outsider})
    with pytest.raises(ValueError, match=f"no action for {agent}"):
        env.step({})
    env = mrta.env.parallel_env(**SHORT)
    observations, _ = env.reset(seed=0)
    agent, obs = next((a, o) for a, o in observations.items() if o["deciding"][0])
    bidder = int(np.flatnonzero(obs["bidders"])[0])
    factors = np.ones(env.n)
    factors[bidder] = -1.0
    with pytest.raises(ValueError, match=f"cost factor of bidder {bidder} must be a positive"):
        env.step({agent: factors})


def test_overrides_are_read_as_set_reads_them() -> None:
    env = mrta.env.parallel_env("experiments/fig5.yaml", seed=3, action_mode="winner",
                                auction__comm_range="null", **{"tasks.per_robot": "7"})
    assert (env.cfg.seed, env.mode, env.cfg.auction.comm_range, env.cfg.tasks.per_robot) == \
           (3, "winner", None, 7)
    with pytest.raises(MrtaError, match="experiments/fig5.yaml .*env.action_mode: 'bogus' is not one of"):
        mrta.env.parallel_env("experiments/fig5.yaml", action_mode="bogus")
    with pytest.raises(MrtaError, match="nonsense: unknown key"):
        mrta.env.parallel_env(nonsense=1)
    # a cost model the agents' one factor per teammate cannot express is refused, not ignored
    with pytest.raises(MrtaError, match="learning.model: the environment's agents set one cost factor"):
        mrta.env.parallel_env(**{"learning.model": "phases"})


@pytest.mark.slow
def test_physics_backend_plays_the_same_episode_as_mrta_episode() -> None:
    cfg = replace(Config(), **{"backend": "physics", "team.n_robots": 3, "tasks.per_robot": 3,
                               "experiment.n_poor": [1]})
    env = mrta.env.parallel_env(cfg, action_mode="winner")
    result, _ = play(env, lambda e: BidRule(e, np.ones(e.n)), seed=0)
    env.close()
    expect = api.run_episode(cfg, 2.0, 1, "naive").result
    assert result.backend == "physics" and result.tasks_completed == 9
    assert result.score == expect.score and not math.isnan(result.score)


def test_the_docs_page_lists_every_observation_key_with_its_shape() -> None:
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "rl.md").read_text(encoding="utf-8")
    env = mrta.env.parallel_env(action_mode="winner", **SHORT)
    space = env.observation_space(env.possible_agents[0])
    assert set(space.spaces) == set(mrta.env.FIELDS)
    for key, text in mrta.env.FIELDS.items():
        shape = text[:text.index(")") + 1]
        assert f"| `{key}` | {shape} |" in page, key
