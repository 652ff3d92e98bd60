"""Static obstacles: listed in the config or generated from a density and the seed.

An :class:`Obstacle` is the one documented form every consumer reads (planner, physics,
recorder): ``kind`` ("box" or "cylinder"), centre ``(x, y)`` m, full extents
``(size_x, size_y)`` m along the body's own axes (a cylinder's diameter twice), ``yaw`` rad
(rotation about z, 0 for cylinders) and ``height`` m. Pure: no PyBullet, no drawing.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import shapely
from shapely.geometry import Point, Polygon, box

from mrta.config import OBSTACLE_EDGE_CLEARANCE, ArenaConfig, ConfigError

GENERATED_HEIGHT = 0.5  # m
EDGE_CLEARANCE = OBSTACLE_EDGE_CLEARANCE  # m between a generated obstacle and the arena edge
MAX_GENERATED = 2000  # guard on the number of generated obstacles


class Obstacle(NamedTuple):
    """One static obstacle (see the module docstring for units and conventions)."""

    kind: str
    x: float
    y: float
    size_x: float
    size_y: float
    yaw: float = 0.0
    height: float = GENERATED_HEIGHT

    @property
    def area(self) -> float:
        """Footprint area, m^2."""
        if self.kind == "cylinder":
            return math.pi * (0.5 * self.size_x) ** 2
        return self.size_x * self.size_y


def footprint(ob: Obstacle, inflate: float = 0.0) -> Polygon:
    """The obstacle's footprint grown by ``inflate`` m, as a polygon that contains the true
    grown shape (a box stays a box with mitred corners; a cylinder becomes a regular
    polygon circumscribing the circle)."""
    if ob.kind == "cylinder":
        r = 0.5 * ob.size_x + inflate
        n = 8 if r < 2.0 else 12
        rc = r / math.cos(math.pi / n)  # circumscribed: the edges stay outside the circle
        angles = np.arange(n) * (2.0 * math.pi / n)
        return Polygon(np.column_stack([ob.x + rc * np.cos(angles), ob.y + rc * np.sin(angles)]))
    hx, hy = 0.5 * ob.size_x + inflate, 0.5 * ob.size_y + inflate
    c, s = math.cos(ob.yaw), math.sin(ob.yaw)
    corners = [(ob.x + c * u - s * v, ob.y + s * u + c * v)
               for u, v in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]
    return Polygon(corners)


def exact_shape(ob: Obstacle) -> shapely.Geometry:
    """The true footprint (a cylinder as a fine circle), for distance checks."""
    if ob.kind == "cylinder":
        return Point(ob.x, ob.y).buffer(0.5 * ob.size_x, quad_segs=16)
    return footprint(ob)


def listed(arena: ArenaConfig) -> list[Obstacle]:
    """The obstacles listed under ``arena.obstacles.shapes``."""
    out = []
    for sh in arena.obstacles.shapes:
        if sh.kind == "cylinder":
            out.append(Obstacle("cylinder", sh.x, sh.y, 2 * sh.radius, 2 * sh.radius, 0.0, sh.height))
        else:
            out.append(Obstacle("box", sh.x, sh.y, sh.length, sh.width, sh.yaw, sh.height))
    return out


def generate(arena: ArenaConfig, rng: np.random.Generator) -> list[Obstacle]:
    """Boxes and cylinders drawn until their summed footprint reaches ``density`` x the
    arena area: kind 50/50; a cylinder's diameter and a box's sides uniform in
    [size_min, size_max] m; box yaw uniform in [0, pi); centres uniform, at least
    ``EDGE_CLEARANCE`` m plus the obstacle's half size from the edge (the arena must be
    large enough)."""
    ob, size = arena.obstacles, arena.size
    goal = ob.density * size * size
    out: list[Obstacle] = []
    covered = 0.0
    while covered < goal and len(out) < MAX_GENERATED:
        cylinder = bool(rng.random() < 0.5)
        a, b = rng.uniform(ob.size_min, ob.size_max, size=2)
        yaw = float(rng.uniform(0.0, math.pi))
        half = 0.5 * math.hypot(a, b)
        lo, hi = EDGE_CLEARANCE + half, size - EDGE_CLEARANCE - half
        if hi <= lo:
            raise ConfigError(f"arena.obstacles.size_max: expected obstacles that fit the arena "
                              f"({size:g} m, {EDGE_CLEARANCE:g} m from each edge), got "
                              f"{ob.size_max:g}")
        x, y = (float(v) for v in rng.uniform(lo, hi, size=2))
        if cylinder:
            o = Obstacle("cylinder", x, y, float(a), float(a), 0.0)
        else:
            o = Obstacle("box", x, y, float(a), float(b), yaw)
        out.append(o)
        covered += o.area
    return out


def clearance_region(obstacles: list[Obstacle] | tuple[Obstacle, ...],
                     clearance: float) -> shapely.Geometry:
    """Union of every obstacle grown by ``clearance`` m: where no target or start pose may
    lie. Empty geometry for no obstacles."""
    if not obstacles:
        return shapely.GeometryCollection()
    return shapely.union_all([exact_shape(o).buffer(clearance, quad_segs=8) for o in obstacles])


def arena_box(size: float) -> Polygon:
    """The square arena [0, size]^2 m as a polygon."""
    return box(0.0, 0.0, size, size)
