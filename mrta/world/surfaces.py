"""Ground surfaces: the floor and zones of other surfaces (listed or generated).

Each surface has a rolling-resistance coefficient ``c_rr`` (resisting force ``C_rr N`` at
a wheel of normal force ``N``) and a tyre friction coefficient ``friction`` (traction
limit ``mu N``). Presets (:data:`SURFACE_PRESETS`; sources in docs/physics.md):

========  =====  ========  ================================================================
surface   c_rr   friction  source
========  =====  ========  ================================================================
concrete  0.015  0.75      c_rr: upper end of 0.010-0.015, tyres on concrete (Engineering
                           ToolBox "Rolling Resistance"); mu: dry concrete (Noon 1994)
carpet    0.027  0.75      c_rr: concrete + 0.0118, carpet over linoleum (Hoffman et al.
                           2003); mu: assumed as concrete (no published value used)
gravel    0.05   0.35      c_rr: loose worn gravel 0.04 (Carvill 1993), wet loose gravel
                           0.06 (Marks' handbook); mu: gravel and dirt road (Noon 1994)
grass     0.08   0.20      c_rr: medium hard soil 0.08 (Carvill 1993); mu: wet grassy field
                           (Noon 1994)
========  =====  ========  ================================================================

Zones are boxes (``length`` x ``width`` m, rotated by ``yaw``) or discs (``radius``);
where zones overlap the later one wins. :class:`Ground` answers "which surface is under
(x, y)" from a raster of :data:`CELL` m cells (one list lookup: it runs per wheel per
control step). Pure: no PyBullet, no drawing.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import shapely
from shapely.geometry import Point, Polygon

from mrta.config import SURFACE_KINDS, ArenaConfig, ConfigError
from mrta.rng import layout_generator

CELL = 0.25  # m: raster cell of the surface lookup
MAX_ZONES = 2000  # guard on the number of generated zones


class Surface(NamedTuple):
    """A ground surface: its name, rolling-resistance coefficient and tyre friction."""

    name: str
    c_rr: float
    friction: float


SURFACE_PRESETS: dict[str, Surface] = {
    "concrete": Surface("concrete", 0.015, 0.75),
    "carpet": Surface("carpet", 0.027, 0.75),
    "gravel": Surface("gravel", 0.05, 0.35),
    "grass": Surface("grass", 0.08, 0.20),
}
assert tuple(SURFACE_PRESETS) == SURFACE_KINDS


class SurfaceZone(NamedTuple):
    """One zone: ``kind`` "box" or "disc", centre (x, y) m, full extents (size_x, size_y)
    m (a disc's diameter twice), ``yaw`` rad and its :class:`Surface`."""

    kind: str
    x: float
    y: float
    size_x: float
    size_y: float
    yaw: float
    surface: Surface

    def polygon(self) -> Polygon:
        """The zone's outline."""
        if self.kind == "disc":
            return Point(self.x, self.y).buffer(0.5 * self.size_x, quad_segs=16)
        hx, hy = 0.5 * self.size_x, 0.5 * self.size_y
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return Polygon([(self.x + c * u - s * v, self.y + s * u + c * v)
                        for u, v in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))])

    @property
    def area(self) -> float:
        """Zone area, m^2."""
        if self.kind == "disc":
            return math.pi * (0.5 * self.size_x) ** 2
        return self.size_x * self.size_y


def surface_of(name: str, c_rr: float | None = None, friction: float | None = None) -> Surface:
    """The preset ``name`` with optional overrides of its coefficients."""
    base = SURFACE_PRESETS[name]
    return Surface(name, base.c_rr if c_rr is None else c_rr,
                   base.friction if friction is None else friction)


def listed_zones(arena: ArenaConfig) -> list[SurfaceZone]:
    """The zones listed under ``arena.surfaces.zones``."""
    out = []
    for z in arena.surfaces.zones:
        surf = surface_of(z.surface, z.c_rr, z.friction)
        if z.kind == "disc":
            out.append(SurfaceZone("disc", z.x, z.y, 2 * z.radius, 2 * z.radius, 0.0, surf))
        else:
            out.append(SurfaceZone("box", z.x, z.y, z.length, z.width, z.yaw, surf))
    return out


def generate_zones(arena: ArenaConfig, rng: np.random.Generator) -> list[SurfaceZone]:
    """Boxes and discs drawn until their summed area reaches ``density`` x the arena area:
    kind 50/50, surface uniform over ``kinds``, sides / diameter uniform in
    [size_min, size_max] m, box yaw uniform in [0, pi), centres uniform in the arena."""
    sc, size = arena.surfaces, arena.size
    goal = sc.density * size * size
    out: list[SurfaceZone] = []
    covered = 0.0
    while covered < goal and len(out) < MAX_ZONES:
        disc = bool(rng.random() < 0.5)
        name = sc.kinds[int(rng.integers(len(sc.kinds)))]
        a, b = (float(v) for v in rng.uniform(sc.size_min, sc.size_max, size=2))
        yaw = float(rng.uniform(0.0, math.pi))
        x, y = (float(v) for v in rng.uniform(0.0, size, size=2))
        zone = (SurfaceZone("disc", x, y, a, a, 0.0, surface_of(name)) if disc
                else SurfaceZone("box", x, y, a, b, yaw, surface_of(name)))
        out.append(zone)
        covered += zone.area
    return out


class Ground:
    """The floor plus zones, with a raster lookup of the surface under a point.

    ``surfaces[0]`` is the floor; :meth:`index` gives the index into ``surfaces`` of the
    surface at (x, y) m (the floor outside the arena).
    """

    def __init__(self, floor: Surface, zones: tuple[SurfaceZone, ...], arena_size: float) -> None:
        self.floor = floor
        self.zones = zones
        self.arena_size = arena_size
        self.surfaces: tuple[Surface, ...] = (floor, *(z.surface for z in zones))
        n = max(1, math.ceil(arena_size / CELL))
        self._n = n
        grid = np.zeros((n, n), dtype=np.int32)
        if zones:
            centres = (np.arange(n) + 0.5) * CELL
            xx, yy = np.meshgrid(centres, centres)  # grid[row = y cell, col = x cell]
            for k, zone in enumerate(zones, start=1):
                inside = shapely.contains_xy(zone.polygon(), xx, yy)
                grid[inside] = k
        self._grid: list[list[int]] = grid.tolist()
        # per cell: its surface when the cell and its 8 neighbours are inside the raster and
        # all the same surface, else -1 (then every point within CELL m of a point in the
        # cell lies on that surface)
        flat = np.full((n, n), -1, dtype=np.int32)
        if n >= 3:
            inner = grid[1:-1, 1:-1]
            same = np.ones_like(inner, dtype=bool)
            for di in (-1, 0, 1):
                for dj in (-1, 0, 1):
                    same &= grid[1 + di:n - 1 + di, 1 + dj:n - 1 + dj] == inner
            flat[1:-1, 1:-1] = np.where(same, inner, -1)
        self._flat: list[list[int]] = flat.tolist()

    @property
    def cells(self) -> np.ndarray:
        """The raster: index into :attr:`surfaces` per cell, shape (n, n) [y cell, x cell]."""
        return np.asarray(self._grid)

    @property
    def uniform(self) -> bool:
        """True when there are no zones (the floor everywhere)."""
        return not self.zones

    def index(self, x: float, y: float) -> int:
        """Index into :attr:`surfaces` of the surface under (x, y) m."""
        n = self._n
        i, j = int(y / CELL), int(x / CELL)
        if 0 <= i < n and 0 <= j < n and x >= 0.0 and y >= 0.0:
            return self._grid[i][j]
        return 0

    def flat_cell(self, x: float, y: float, half: float,
                  ahead: float) -> tuple[int, int, int] | None:
        """(row, column, surface index) of the raster cell of (x, y) m when that cell and
        its 8 neighbours are one surface and a robot's wheels (``half`` m to each side)
        and caster (``ahead`` m in front) lie within one cell of the centre: then every
        pose with its centre in this cell, any heading, has that surface under all three
        points. None otherwise (look the points up, :meth:`points`)."""
        if half < CELL and -CELL < ahead < CELL and x >= 0.0 and y >= 0.0:
            i, j = int(y / CELL), int(x / CELL)
            if i < self._n and j < self._n:
                k = self._flat[i][j]
                if k >= 0:
                    return i, j, k
        return None

    def points(self, x: float, y: float, c: float, s: float, half: float,
               ahead: float) -> tuple[int, int, int]:
        """:meth:`index` of the left wheel, the right wheel and the caster of a robot whose
        axle centre is at (x, y) m heading (cos, sin) = (c, s)."""
        index = self.index
        return (index(x - s * half, y + c * half), index(x + s * half, y - c * half),
                index(x + c * ahead, y + s * ahead))

    def under(self, x: float, y: float, c: float, s: float, half: float,
              ahead: float) -> tuple[int, int, int]:
        """Indices into :attr:`surfaces` under (left wheel, right wheel, caster) of a robot
        whose axle centre is at (x, y) m heading (cos, sin) = (c, s), its wheels ``half`` m
        to each side and its caster ``ahead`` m in front: :meth:`index` of the three points
        (one lookup when :meth:`flat_cell` answers)."""
        cell = self.flat_cell(x, y, half, ahead)
        if cell is not None:
            k = cell[2]
            return k, k, k
        return self.points(x, y, c, s, half, ahead)

    def share(self) -> dict[str, float]:
        """Fraction of the arena area under each surface name (from the raster)."""
        grid = self.cells
        out: dict[str, float] = {}
        for k, surf in enumerate(self.surfaces):
            out[surf.name] = out.get(surf.name, 0.0) + float(np.mean(grid == k))
        return out


_GROUNDS: dict[str, Ground] = {}
_GROUNDS_LIMIT = 8


def make_ground(seed: int, arena: ArenaConfig) -> Ground:
    """The ground of an experiment: ``arena.floor`` plus listed and generated zones
    (generated from the generator keyed ``(seed, "world", "surfaces")``, or for
    ``arena.layout`` k > 0 a held-out map's, :func:`mrta.rng.layout_generator`); built once
    per process and map."""
    key = repr((seed, arena.size, arena.floor, arena.surfaces, arena.layout))
    ground = _GROUNDS.get(key)
    if ground is None:
        if len(_GROUNDS) >= _GROUNDS_LIMIT:
            _GROUNDS.clear()
        ground = _GROUNDS[key] = _build_ground(seed, arena)
    return ground


def _build_ground(seed: int, arena: ArenaConfig) -> Ground:
    zones = listed_zones(arena)
    if arena.surfaces.density > 0.0:
        zones += generate_zones(arena, layout_generator(seed, arena.layout, "surfaces"))
    for z in zones:
        if z.kind not in ("box", "disc"):  # pragma: no cover - config choices guard it
            raise ConfigError(f"arena.surfaces: unknown zone kind {z.kind!r}")
    return Ground(SURFACE_PRESETS[arena.floor], tuple(zones), arena.size)
