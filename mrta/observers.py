"""Observer protocol: what the episode engine tells the outside world.

The engine calls these hooks; recorders (Rerun), metrics and tests implement them. The
engine imports nothing of any observer implementation. All times are simulation seconds.
The record types live in :mod:`mrta.records` (re-exported here).
"""

from __future__ import annotations

import numpy as np

from mrta.motion.base import Task
from mrta.records import AuctionRecord, CompletionRecord, EpisodeResult, EpisodeStart

__all__ = ["AuctionRecord", "CompletionRecord", "EpisodeObserver", "EpisodeResult",
           "EpisodeStart"]


class EpisodeObserver:
    """Base class with no-op hooks; override what you need.

    ``pose_sample_dt`` (s): when not None the engine samples every robot's pose on that
    time grid and calls :meth:`on_poses`.
    """

    pose_sample_dt: float | None = None

    def on_start(self, start: EpisodeStart) -> None:
        pass

    def on_announce(self, time: float, task: Task) -> None:
        pass

    def on_auction(self, record: AuctionRecord) -> None:
        pass

    def on_completion(self, record: CompletionRecord) -> None:
        pass

    def on_failure(self, time: float, robot: int, reason: str, task_ids: tuple[int, ...]) -> None:
        pass

    def on_theta(self, time: float, robot: int, theta: float) -> None:
        """Policy (unperturbed) theta of ``robot`` after a learner update."""

    def on_queue(self, time: float, robot: int, length: int) -> None:
        """Task-list length of ``robot`` changed."""

    def on_score(self, time: float, total_cost: float, total_reward: float) -> None:
        """Cumulative team cost (s) and reward after a completion."""

    def on_poses(self, time: float, poses: np.ndarray) -> None:
        """poses: (n_robots, 3) as (x, y, yaw)."""

    def on_end(self, result: EpisodeResult) -> None:
        pass

    def close(self) -> None:
        """Called in a ``finally``: also on exceptions and Ctrl-C."""
