"""Path planner: paths clear of the inflated obstacles, exact shortest on a known map."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely.geometry import LineString

from mrta.config import config_from_dict
from mrta.rng import generator
from mrta.world import make_world
from mrta.world.obstacles import Obstacle, exact_shape, generate
from mrta.world.planner import PathPlanner, path_length

BOX = Obstacle("box", 5.0, 5.0, 2.0, 2.0)  # the square [4, 6]^2 m


def test_shortest_path_around_a_square_has_the_known_length() -> None:
    # inflated by 0.5 m: the square [3.5, 6.5]^2; from (1, 5) to (9, 5) the path bends at
    # two corners of one side: 2 * hypot(2.5, 1.5) + 3 m
    planner = PathPlanner([BOX], 10.0, 0.5)
    path = planner.path(1.0, 5.0, 9.0, 5.0)
    assert path_length(1.0, 5.0, path) == pytest.approx(2 * math.hypot(2.5, 1.5) + 3.0, abs=1e-9)
    assert len(path) == 3 and path[-1] == (9.0, 5.0)
    ys = {round(p[1], 9) for p in path[:2]}
    assert ys in ({6.5}, {3.5})  # both corners on the same side (either side is shortest)


def test_path_around_a_long_wall_prefers_the_short_way() -> None:
    # a wall from y = 1 to y = 7 at x = 5: going over the top end (y = 7.5) is shorter than
    # under the bottom (y = 0.5) for a start and goal at y = 6
    wall = Obstacle("box", 5.0, 4.0, 0.4, 6.0)
    planner = PathPlanner([wall], 10.0, 0.3)
    path = planner.path(2.0, 6.0, 8.0, 6.0)
    assert all(p[1] >= 6.0 for p in path)
    top = 7.0 + 0.3
    expected = 2 * math.hypot(3.0 - 0.5, top - 6.0) + 1.0
    assert path_length(2.0, 6.0, path) == pytest.approx(expected, abs=1e-9)


def test_goal_in_sight_is_a_straight_leg() -> None:
    planner = PathPlanner([BOX], 10.0, 0.5)
    assert planner.path(1.0, 1.0, 9.0, 1.0) == ((9.0, 1.0),)


def test_random_map_paths_stay_clear_of_inflated_obstacles() -> None:
    cfg = config_from_dict({"arena": {"size": 30.0, "obstacles": {"density": 0.08}}})
    obstacles = generate(cfg.arena, generator(3, "world", "obstacles"))
    inflate = 0.4
    planner = PathPlanner(obstacles, 30.0, inflate)
    exact = shapely.union_all([exact_shape(o) for o in obstacles])
    rng = np.random.default_rng(5)
    bent = 0
    for sx, sy, gx, gy in rng.uniform(0.0, 30.0, size=(60, 4)):
        if exact.buffer(inflate).contains(shapely.Point(sx, sy)) or \
                exact.buffer(inflate).contains(shapely.Point(gx, gy)):
            continue
        path = planner.path(sx, sy, gx, gy)
        bent += len(path) > 1
        line = LineString([(sx, sy), *path])
        assert line.distance(exact) >= inflate - 1e-6
        assert path[-1] == (gx, gy)
        # never longer than needed by much: at least the straight distance
        assert path_length(sx, sy, path) >= math.hypot(gx - sx, gy - sy) - 1e-9
    assert bent >= 10  # the map really blocks straight lines


def test_start_inside_an_inflated_obstacle_first_leaves_it() -> None:
    planner = PathPlanner([BOX], 10.0, 0.5)
    path = planner.path(3.8, 5.0, 9.0, 5.0)  # 0.2 m from the box: inside the inflation
    assert path[0][0] < 3.5 + 1e-6  # the nearest free point, on the left side
    assert path[-1] == (9.0, 5.0)


def test_world_is_deterministic_in_the_seed_and_none_when_empty() -> None:
    data = {"arena": {"obstacles": {"density": 0.05}}}
    a = make_world(config_from_dict({**data, "seed": 1}))
    b = make_world(config_from_dict({**data, "seed": 1}))
    c = make_world(config_from_dict({**data, "seed": 2}))
    assert a is not None and b is not None and c is not None
    assert a.obstacles == b.obstacles and a.obstacles != c.obstacles
    covered = sum(o.area for o in a.obstacles)
    assert 0.05 * 2500 <= covered < 0.05 * 2500 + 9.0 * 1.0001
    assert make_world(config_from_dict({})) is None


def test_lengths_match_extremitypathfinder_on_a_random_map() -> None:
    """An independent exact visibility-graph planner gives the same shortest lengths."""
    from extremitypathfinder import PolygonEnvironment
    from shapely.geometry.polygon import orient

    cfg = config_from_dict({"arena": {"size": 30.0, "obstacles": {"density": 0.08}}})
    planner = PathPlanner(generate(cfg.arena, generator(3, "world", "obstacles")), 30.0, 0.4)
    free = orient(planner.free, 1.0)
    assert free.geom_type == "Polygon" and len(free.interiors) >= 5
    env = PolygonEnvironment()
    env.store([tuple(c) for c in free.exterior.coords][:-1],
              [[tuple(c) for c in ring.coords][:-1] for ring in free.interiors])
    env.prepare()
    rng = np.random.default_rng(1)
    checked = 0
    for sx, sy, gx, gy in rng.uniform(0.0, 30.0, size=(60, 4)):
        if planner.blocked.contains(shapely.Point(sx, sy)) or \
                planner.blocked.contains(shapely.Point(gx, gy)):
            continue
        _, expected = env.find_shortest_path((sx, sy), (gx, gy))
        got = path_length(sx, sy, planner.path(sx, sy, gx, gy))
        assert got == pytest.approx(expected, abs=1e-9)
        checked += 1
    assert checked >= 40
