"""Shortest paths around inflated obstacles: a visibility graph built once per world.

Obstacles are grown by the robot radius plus a margin (:func:`~mrta.world.obstacles.footprint`),
subtracted from the arena square to give the free space (shapely), and the graph joins every
pair of convex obstacle corners that see each other inside the free space. All-pairs shortest
paths between corners are computed once (scipy ``csgraph``); a query joins the start and the
goal to the corners they see and picks the best pair. Paths are exact shortest paths on the
polygonal map (they touch the corners of the inflated polygons).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence

import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path
from shapely.geometry import Point
from shapely.geometry.polygon import orient
from shapely.ops import nearest_points

from mrta.world.obstacles import Obstacle, arena_box, footprint

log = logging.getLogger(__name__)

Waypoint = tuple[float, float]
_CACHE_LIMIT = 200_000


class PathPlanner:
    """Waypoint paths in the square arena [0, arena_size]^2 m around ``obstacles`` grown by
    ``inflate`` m.

    :meth:`path` returns the waypoints after the start, ending at the goal; a goal in sight
    gives ``((gx, gy),)``. Starts or goals inside the grown obstacles (a robot pushed there)
    first go to the nearest free point. Deterministic; results are cached per (start, goal).
    """

    def __init__(self, obstacles: Sequence[Obstacle], arena_size: float, inflate: float) -> None:
        self.obstacles = tuple(obstacles)
        self.inflate = inflate
        grown = shapely.union_all([footprint(o, inflate) for o in self.obstacles])
        self.blocked = grown
        free = arena_box(arena_size).difference(grown)
        self.free = free
        shapely.prepare(free)
        shapely.prepare(grown)
        self.nodes = _convex_corners(free)  # (V, 2)
        self._cache: dict[tuple[float, float, float, float], tuple[Waypoint, ...]] = {}
        v = len(self.nodes)
        self._dist = np.zeros((v, v))
        self._pred = np.full((v, v), -9999, dtype=np.int32)
        if v:
            i, j = np.triu_indices(v, k=1)
            seg = shapely.linestrings(np.stack([self.nodes[i], self.nodes[j]], axis=1))
            ok = shapely.covers(free, seg)
            i, j = i[ok], j[ok]
            w = np.hypot(*(self.nodes[i] - self.nodes[j]).T)
            graph = csr_matrix((np.concatenate([w, w]), (np.concatenate([i, j]),
                                                         np.concatenate([j, i]))), shape=(v, v))
            self._dist, self._pred = shortest_path(graph, directed=False, return_predecessors=True)
        log.debug("planner: %d obstacles, %d corners", len(self.obstacles), v)

    # -- queries ------------------------------------------------------------------------
    def clear(self, ax: float, ay: float, bx: float, by: float) -> bool:
        """True when the straight segment from (ax, ay) to (bx, by) stays in free space."""
        return bool(shapely.covers(self.free, shapely.linestrings([(ax, ay), (bx, by)])))

    def path(self, sx: float, sy: float, gx: float, gy: float) -> tuple[Waypoint, ...]:
        """Waypoints (m) from (sx, sy) to (gx, gy): the shortest path in free space."""
        key = (sx, sy, gx, gy)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        out = self._plan(sx, sy, gx, gy)
        if len(self._cache) >= _CACHE_LIMIT:
            self._cache.clear()
        self._cache[key] = out
        return out

    def _plan(self, sx: float, sy: float, gx: float, gy: float) -> tuple[Waypoint, ...]:
        goal = (gx, gy)
        if self.clear(sx, sy, gx, gy):
            return (goal,)
        head: list[Waypoint] = []
        tail: list[Waypoint] = [goal]
        s, g = self._free_point(sx, sy), self._free_point(gx, gy)
        if s != (sx, sy):
            head.append(s)
        if g != goal:
            tail.insert(0, g)
        if self.clear(s[0], s[1], g[0], g[1]):
            return _dedupe(head + tail)
        v = len(self.nodes)
        if not v:
            return (goal,)
        d_s = self._sight(s)
        d_g = self._sight(g)
        total = d_s[:, None] + self._dist + d_g[None, :]
        k = int(np.argmin(total))
        i, j = divmod(k, v)
        if not math.isfinite(total[i, j]):
            log.warning("no path from (%.2f, %.2f) to (%.2f, %.2f): straight line", sx, sy, gx, gy)
            return (goal,)
        corners = [j]
        while corners[-1] != i:
            corners.append(int(self._pred[i, corners[-1]]))
        middle = [(float(self.nodes[c, 0]), float(self.nodes[c, 1])) for c in reversed(corners)]
        return _dedupe(head + middle + tail)

    def _sight(self, p: Waypoint) -> np.ndarray:
        """Distance (m) from ``p`` to every corner it sees; inf where blocked. Shape (V,)."""
        seg = shapely.linestrings(np.stack([np.broadcast_to(p, self.nodes.shape), self.nodes],
                                           axis=1))
        d = np.hypot(self.nodes[:, 0] - p[0], self.nodes[:, 1] - p[1])
        return np.where(shapely.covers(self.free, seg), d, np.inf)

    def _free_point(self, x: float, y: float) -> Waypoint:
        """(x, y) itself when in free space, else the nearest free point (nudged 1 mm in)."""
        pt = Point(x, y)
        if shapely.covers(self.free, pt):
            return (x, y)
        near = nearest_points(self.free, pt)[0]
        dx, dy = near.x - x, near.y - y
        d = math.hypot(dx, dy) or 1.0
        cand = (near.x + 1e-3 * dx / d, near.y + 1e-3 * dy / d)
        if shapely.covers(self.free, Point(cand)):
            return cand
        return (float(near.x), float(near.y))


def _convex_corners(free: shapely.Geometry) -> np.ndarray:
    """Vertices of the free space where it turns right (the convex corners of obstacles and
    reflex corners of the arena): the only vertices a shortest path can bend at. Shape (V, 2)."""
    polys = list(getattr(free, "geoms", [free]))
    out: list[np.ndarray] = []
    for poly in polys:
        if poly.is_empty or poly.geom_type != "Polygon":
            continue
        poly = orient(poly, 1.0)  # exterior ccw, holes cw: free space on the left of each edge
        for ring in [poly.exterior, *poly.interiors]:
            pts = np.asarray(ring.coords)[:-1]
            if len(pts) < 3:
                continue
            prev = np.roll(pts, 1, axis=0)
            nxt = np.roll(pts, -1, axis=0)
            a, b = pts - prev, nxt - pts
            cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
            out.append(pts[cross < -1e-12])
    return np.concatenate(out) if out else np.zeros((0, 2))


def _dedupe(points: list[Waypoint]) -> tuple[Waypoint, ...]:
    out: list[Waypoint] = []
    for p in points:
        if not out or math.hypot(p[0] - out[-1][0], p[1] - out[-1][1]) > 1e-9:
            out.append(p)
    return tuple(out)


def path_length(sx: float, sy: float, path: Sequence[Waypoint]) -> float:
    """Length (m) of the polyline from (sx, sy) through ``path``."""
    total, x, y = 0.0, sx, sy
    for wx, wy in path:
        total += math.hypot(wx - x, wy - y)
        x, y = wx, wy
    return total
