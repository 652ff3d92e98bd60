"""Record types the episode engine hands out: episode start, auctions, completions, result.

Plain data (no behaviour beyond formatting); observers (:mod:`mrta.observers`), the
engine (:mod:`mrta.episode`) and the experiment layer all import them from here. Times
in s, positions in m, headings in rad.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from mrta.motion.base import Task

if TYPE_CHECKING:  # pragma: no cover
    from mrta.world.obstacles import Obstacle
    from mrta.world.surfaces import SurfaceZone


@dataclass(frozen=True)
class EpisodeStart:
    """Static facts of an episode.

    initial_poses: (n_robots, 3) as (x m, y m, yaw rad); true_factors: (n_robots,) hidden
    mean cost factor f_i; tasks: every task of the episode in announcement order;
    obstacles: the static obstacles (kind "box" / "cylinder", centre x, y m, full extents
    size_x, size_y m along the body axes, yaw rad, height m; see :mod:`mrta.world.obstacles`);
    surfaces: the zones of other ground surfaces (:mod:`mrta.world.surfaces`).
    """

    strategy: str
    backend: str
    arena_size: float
    initial_poses: np.ndarray
    true_factors: np.ndarray
    tasks: tuple[Task, ...]
    comm_range: float | None
    robot_radius: float = 0.2
    obstacles: tuple[Obstacle, ...] = ()
    surfaces: tuple[SurfaceZone, ...] = ()


@dataclass(frozen=True)
class AuctionRecord:
    """One auction at ``time`` s: who could bid, what they bid and who won.

    raw_bids / adjusted_bids are keyed by robot id, in s; winner is None when nobody was
    in range and alive (the task is then reported failed). ``reauction`` marks a task
    re-offered after its robot failed.
    """

    time: float
    task: Task
    auctioneer: int
    bidders: tuple[int, ...]
    raw_bids: dict[int, float]
    adjusted_bids: dict[int, float]
    winner: int | None
    reauction: bool = False


@dataclass(slots=True)
class CompletionRecord:
    """Task ``task_id`` finished by ``robot`` at ``time`` s.

    actual: award-to-completion time (s); raw_bid: the robot's own bid (s); adjusted_bid:
    the bid the auctioneer used (s); ratio = actual / raw_bid (award to completion over
    the bid: under cheapest insertion it also charges the tasks put in front of this one).
    leg_actual / leg_nominal: the robot's own execution of this task's leg, from the start
    of the leg (the previous completion, or the award when it was idle) to completion, and
    the nominal estimate of that leg (s; NaN when unknown); ``leg_ratio`` = their ratio is
    the signal the learner sees (paper Fig. 3) and the in-episode ratio of the reports.
    leg_components: that leg's nominal (drive, turn, dwell) s when the episode prices phase
    models (``learning.model: phases``), else None.
    """

    time: float
    robot: int
    task_id: int
    origin: int
    actual: float
    raw_bid: float
    adjusted_bid: float
    reward: float
    leg_actual: float = float("nan")
    leg_nominal: float = float("nan")
    leg_components: tuple[float, float, float] | None = None

    @property
    def ratio(self) -> float:
        return self.actual / self.raw_bid if self.raw_bid > 0 else 1.0

    @property
    def leg_ratio(self) -> float:
        """leg_actual / leg_nominal (NaN when the leg is unknown)."""
        return self.leg_actual / self.leg_nominal if self.leg_nominal > 0 else float("nan")


@dataclass
class EpisodeResult:
    """Outcome of one episode. Costs and times in s; per-robot lists have n_robots entries."""

    strategy: str
    backend: str
    score: float
    total_cost: float
    total_reward: float
    tasks_total: int
    tasks_completed: int
    tasks_failed: int
    auctions: int
    reauctions: int
    robot_failures: int
    sim_time: float
    robot_costs: list[float]
    robot_tasks: list[int]
    thetas: list[float]
    assignments: dict[int, int] = field(default_factory=dict)
    completions: list[CompletionRecord] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """JSON-ready dict without the per-task records."""
        d = asdict(self)
        d.pop("completions")
        d["assignments"] = {str(k): v for k, v in sorted(self.assignments.items())}
        return d
