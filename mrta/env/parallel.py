"""The auction as a PettingZoo ``ParallelEnv``: the agents are the robots' auctioneers.

One ``step`` is one auction. The episode is the engine's own (:meth:`Engine.decisions`):
the env adds no behaviour, it hands the auction to the agent that runs it and resumes the
engine with that agent's decision. docs/rl.md describes the spaces, the rewards and
seeding.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from mrta import api
from mrta.auction.auctioneer import choose_winner
from mrta.auction.strategies import Strategy
from mrta.config import Config, ConfigError, EnvConfig, parse_value, replace
from mrta.env.observe import Feedback, Observation, Observer
from mrta.episode.engine import Auction, Choice, Engine, start_episode
from mrta.experiment.cells import PHYSICAL_MU, Cell
from mrta.experiment.stages import single_cell_team
from mrta.motion.backends import make_backend
from mrta.motion.base import MotionBackend, Task
from mrta.records import EpisodeResult
from mrta.rng import generator
from mrta.scenario import Team, make_scenario

Action = np.ndarray | int


def agent_name(robot: int) -> str:
    """The agent id of robot ``robot``'s auctioneer."""
    return f"auctioneer_{robot}"


def env_cell(cfg: Config) -> Cell:
    """The cell an env episode plays: ``env.mu`` / ``env.n_poor``, each defaulting to the
    first of ``experiment.mus`` / ``experiment.n_poor`` (one cell per n_poor with physical
    profiles, as ``mrta episode``)."""
    n_poor = cfg.env.n_poor if cfg.env.n_poor is not None else cfg.experiment.n_poor[0]
    if cfg.profiles.mode == "physical":
        return Cell(PHYSICAL_MU, int(n_poor), physical=True)
    mu = cfg.env.mu if cfg.env.mu is not None else cfg.experiment.mus[0]
    return Cell(float(mu), int(n_poor))


def _decided_outside(auctioneer: int, robot: int, bid: float) -> float:
    raise RuntimeError("the environment's auctions are decided by its agents")


class AuctionEnv(ParallelEnv[str, Observation, Action]):
    """Market-based task allocation (paper Sec. III) with the auctioneers as agents.

    Each step one auction waits for a decision: the agent whose observation has
    ``deciding`` 1 decides it, the other agents' actions are ignored. ``action_mode``
    ``factors``: a Box (n,) of cost factors, one per robot (only the bidders' are used;
    the least raw bid x factor wins, ties to the lowest id, as paper Fig. 2);
    ``winner``: Discrete(n), the winning robot, with the bidders as ``action_mask``.
    Rewards are 0 until the episode ends; then agent i gets R_i / C, the reward of the
    tasks its auctioneer originated over the team's cost (s), so the agents' rewards sum
    to the episode's score (paper Sec. IV-A).
    """

    metadata = {"name": "mrta_auction_v0", "render_modes": [], "is_parallelizable": True}

    def __init__(self, cfg: Config) -> None:
        if cfg.learning.model != "scalar":
            raise ConfigError(f"learning.model: the environment's agents set one cost factor per "
                              f"teammate (scalar); got {cfg.learning.model!r}")
        self.cfg = cfg
        self.render_mode = None
        self.n = cfg.team.n_robots
        self.mode = cfg.env.action_mode
        self.cell = env_cell(cfg)
        self.possible_agents = [agent_name(i) for i in range(self.n)]
        self.agents: list[str] = []
        self._observer = Observer(cfg)
        self._observation_spaces = {a: self._observer.space() for a in self.possible_agents}
        lr = cfg.learning
        self._action_spaces: dict[str, spaces.Space[Any]] = {
            a: (spaces.Discrete(self.n) if self.mode == "winner" else
                spaces.Box(lr.theta_min, lr.theta_max, (self.n,), np.float64))
            for a in self.possible_agents}
        self.current_seed, self.run = cfg.seed, cfg.env.run
        self.episode_config = cfg
        self.team: Team | None = None
        self.result: EpisodeResult | None = None
        self._teams: dict[int, Team] = {}
        self._backend: MotionBackend | None = None
        self._backend_seed: int | None = None
        self._played = False
        self._auction: Auction | None = None

    # -- spaces -------------------------------------------------------------------------
    def observation_space(self, agent: str) -> spaces.Space[Any]:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space[Any]:
        return self._action_spaces[agent]

    # -- episode ------------------------------------------------------------------------
    def reset(self, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, Observation], dict[str, dict[str, Any]]]:
        """``reset(seed=s)``: evaluation run ``env.run`` of seed s, the episode ``mrta
        episode --seed s --run RUN`` plays; ``reset()``: the config's seed at first, then
        the next run of the same seed. ``options`` are not used."""
        if seed is not None:
            if int(seed) < 0:
                raise ValueError(f"reset: expected a seed >= 0, got {seed}")
            self.current_seed, self.run = int(seed), self.cfg.env.run
        elif self._played:
            self.run += 1
        self._played = True
        cfg = self.episode_config = replace(self.cfg, seed=self.current_seed)
        cell = self.cell
        if self.current_seed not in self._teams:
            self._teams[self.current_seed] = single_cell_team(cfg, cell)
        team = self.team = self._teams[self.current_seed]
        scenario = make_scenario(cfg, team, generator(cfg.seed, "run", cell.mu, cell.n_poor, self.run))
        self._feedback = Feedback(self.n, cfg.env.ratio_history)
        strategy = Strategy(f"env_{self.mode}", cooperative=True, learns=True, adjust=_decided_outside)
        engine, tasks, cap = start_episode(cfg, scenario, team, strategy, self._backend_for(cfg),
                                           self._feedback)
        self._engine: Engine = engine
        self._tasks: tuple[Task, ...] = tuple(tasks)
        self._decisions = engine.decisions(tasks, cap)
        self._booked = 0  # completions already counted into the agents' rewards
        self._task_reward = [0.0] * self.n
        self.result = None
        self.agents = list(self.possible_agents)
        self._auction = self._resume(None)
        return self._observations(), self._infos()

    def step(self, actions: dict[str, Action]) -> tuple[
            dict[str, Observation], dict[str, float], dict[str, bool], dict[str, bool],
            dict[str, dict[str, Any]]]:
        """Decide the waiting auction with its auctioneer's action and run the engine to
        the next auction (or the end of the episode)."""
        if not self.agents:
            raise RuntimeError("step: the episode is over; call reset()")
        if self._auction is not None:
            agent = agent_name(self._auction.auctioneer)
            if agent not in actions:
                raise ValueError(f"step: no action for {agent}, the agent that decides this auction")
            self._auction = self._resume(self._choice(self._auction, actions[agent]))
        observations, infos = self._observations(), self._infos()
        live = list(self.agents)
        rewards = dict.fromkeys(live, 0.0)
        over = self._auction is None
        truncated = False
        if over:
            result = self.result = self._engine.finish(self._tasks, [1.0] * self.n)
            truncated = not self._engine.backend.is_idle()  # stopped at the time cap
            cost = result.total_cost
            for i, a in enumerate(live):
                rewards[a] = self._task_reward[i] / cost if cost > 0 else 0.0
                infos[a]["score"] = result.score
            self.agents = []
        terminations = dict.fromkeys(live, over and not truncated)
        truncations = dict.fromkeys(live, truncated)
        return observations, rewards, terminations, truncations, infos

    def _resume(self, choice: Choice | None) -> Auction | None:
        """Run the engine to its next auction (None: the episode is over)."""
        try:
            return next(self._decisions) if choice is None else self._decisions.send(choice)
        except StopIteration:
            return None

    def _choice(self, auction: Auction, action: Action) -> Choice:
        """The engine's :data:`Choice` for ``auction`` from its auctioneer's action."""
        agent, raw = agent_name(auction.auctioneer), auction.raw
        if self.mode == "winner":
            winner = int(np.asarray(action).reshape(()))
            if winner not in raw:
                raise ValueError(f"{agent}: action {winner} is not a bidder of this auction "
                                 f"(bidders {list(auction.bidders)}: the action_mask)")
            return winner, dict(raw)
        factors = np.asarray(action, dtype=np.float64)
        if factors.shape != (self.n,):
            raise ValueError(f"{agent}: expected {self.n} cost factors, got shape {factors.shape}")
        f = factors.tolist()
        bad = [r for r in auction.bidders if not (math.isfinite(f[r]) and f[r] > 0)]
        if bad:
            raise ValueError(f"{agent}: the cost factor of bidder {bad[0]} must be a positive "
                             f"finite number, got {f[bad[0]]}")
        best, adjusted = choose_winner(auction.auctioneer, raw, lambda a, r, b: b * f[r])
        assert best is not None  # an auction has bidders
        return best, adjusted

    def _backend_for(self, cfg: Config) -> MotionBackend:
        """The motion backend, rebuilt when the seed changes (physics draws its ground
        and noise from it)."""
        if self._backend is None or self._backend_seed != cfg.seed:
            self.close()
            self._backend, self._backend_seed = make_backend(cfg.backend, cfg), cfg.seed
        return self._backend

    # -- what the agents see ------------------------------------------------------------
    def _observations(self) -> dict[str, Observation]:
        return {agent_name(i): self._observer.observe(i, self._engine, self._feedback, self._auction)
                for i in range(self.n) if agent_name(i) in self.agents}

    def _infos(self) -> dict[str, dict[str, Any]]:
        """Per agent: ``feedback``, the observed cost factors of the tasks it awarded that
        completed since the last step, as (seq, auctioneer, robot, ratio, neighbours)
        tuples (seq orders them over the episode); ``task_reward``, the reward of the
        completed tasks it originated so far; ``cost_s``, its robot's busy time so far
        (s); ``time_s``, the simulation time (s)."""
        engine = self._engine
        ledger = engine.ledger
        for rec in ledger.completions[self._booked:]:
            self._task_reward[rec.origin] += rec.reward
        self._booked = len(ledger.completions)
        now = engine.backend.time
        feedback = self._feedback.take(self.n)
        infos: dict[str, dict[str, Any]] = {}
        for i in range(self.n):
            since = ledger.busy_since[i]
            cost = ledger.robot_costs[i] + (now - since if since is not None else 0.0)
            infos[agent_name(i)] = {"feedback": feedback[i], "task_reward": self._task_reward[i],
                                    "cost_s": cost, "time_s": now}
        return {a: infos[a] for a in self.agents}

    def render(self) -> None:
        """No rendering: record an episode with ``mrta episode --record`` instead."""
        return None

    def close(self) -> None:
        if self._backend is not None:
            self._backend.close()
            self._backend = None


def parallel_env(config: str | Path | Config | None = None, **overrides: Any) -> AuctionEnv:
    """The environment of ``config`` (a YAML path, a :class:`~mrta.config.Config`, or None
    for the defaults) with ``overrides`` applied as ``--set`` applies them: a key path
    (``**{"auction.comm_range": 20}``, or ``auction__comm_range=20``), a top-level key
    (``seed=3``) or a key of the ``env`` section (``action_mode="winner"``); a string
    value is read as YAML, like ``--set``'s. Bad keys or values raise
    :class:`~mrta.errors.MrtaError` (one line naming the key)."""
    source = str(config) if isinstance(config, (str, Path)) else "<config>"
    if config is None:
        cfg = Config()
    elif isinstance(config, Config):
        cfg = config
    else:
        cfg = api.load_config(config)
    top, env_keys = set(Config.__dataclass_fields__), set(EnvConfig.__dataclass_fields__)
    items = []
    for key, value in overrides.items():
        path = key.replace("__", ".")
        if path not in top and path in env_keys:
            path = f"env.{path}"
        items.append((path, parse_value(value) if isinstance(value, str) else value))
    return AuctionEnv(api.override(cfg, items, source))
