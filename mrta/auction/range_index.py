"""Who is in communication range, without scanning the whole team at every auction.

A :class:`RangeIndex` keeps a KD-tree (``scipy.spatial.cKDTree``) of every robot's
position at the time it was built, t0. No robot moves faster than ``speed_bound`` m/s, so
at time t a robot within ``comm_range`` of the auctioneer's current position was within
``comm_range + speed_bound * (t - t0)`` of it at t0: the tree gives those candidates, and
each candidate's current position decides exactly, with the same arithmetic as
:func:`mrta.auction.auctioneer.robots_in_range` (so the bidders are the same, in id order).
The tree is rebuilt once the margin exceeds ``rebuild_fraction * comm_range``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.spatial import cKDTree

Pose = tuple[float, float, float]
SpeedBound = float | Callable[[], float]


class RangeIndex:
    """comm_range: m; speed_bound: m/s, no robot moves faster; or a callable giving,
    at each query, a bound of every robot's speed since the episode began (it may grow
    over time: :meth:`mrta.motion.kinematic.KinematicBackend.speed_bound`);
    rebuild_fraction: the largest margin, as a fraction of the comm range, before the
    tree is rebuilt (0.25: measured ~5 % faster per auction than 0.5 at 100 and 1,000
    robots, fewer candidates outweigh the rebuilds; the same bidders either way)."""

    def __init__(self, comm_range: float, speed_bound: SpeedBound,
                 rebuild_fraction: float = 0.25) -> None:
        if not (comm_range >= 0.0 and (callable(speed_bound) or speed_bound >= 0.0)):
            raise ValueError("comm_range and speed_bound must be >= 0")
        self.comm_range = comm_range
        self.speed_bound = speed_bound
        self.max_margin = rebuild_fraction * comm_range
        self._tree: cKDTree | None = None
        self._t0 = 0.0
        self.rebuilds = 0

    def in_range(self, auctioneer: int, t: float, alive: Sequence[bool],
                 pose_of: Callable[[int], Pose], all_poses: Callable[[], list[Pose]]
                 ) -> tuple[list[int], dict[int, Pose]]:
        """Alive robots within range of ``auctioneer`` at time ``t`` s (id order; the
        auctioneer itself when alive) and the current pose of each candidate looked at.

        pose_of(robot) -> current pose; all_poses() -> every robot's current pose (used
        to rebuild the tree)."""
        bound = self.speed_bound() if callable(self.speed_bound) else self.speed_bound
        margin = bound * (t - self._t0)
        if self._tree is None or margin > self.max_margin or margin < 0.0:
            xy = np.array([p[:2] for p in all_poses()], dtype=float).reshape(-1, 2)
            self._tree, self._t0, margin = cKDTree(xy), t, 0.0
            self.rebuilds += 1
        me = pose_of(auctioneer)
        ax, ay = me[0], me[1]
        candidates = self._tree.query_ball_point((ax, ay), self.comm_range + margin + 1e-9)
        r2 = self.comm_range * self.comm_range
        poses: dict[int, Pose] = {auctioneer: me}
        out = []
        for i in sorted(candidates):
            if not alive[i]:
                continue
            if i == auctioneer:
                out.append(i)
                continue
            p = poses[i] = pose_of(i)
            if (p[0] - ax) ** 2 + (p[1] - ay) ** 2 <= r2:
                out.append(i)
        if alive[auctioneer] and auctioneer not in out:  # e.g. moved beyond the margin
            out.append(auctioneer)
            out.sort()
        return out, poses
