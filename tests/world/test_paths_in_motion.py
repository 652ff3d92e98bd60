"""The estimator bids the planned path, the kinematic backend drives it, scenarios keep
targets clear of obstacles, and obstacle config errors are one-liners."""

from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point

from mrta.auction.plan import RobotPlan
from mrta.config import ConfigError, config_from_dict
from mrta.episode import run_episode
from mrta.estimator import leg_model, leg_time, path_time
from mrta.motion.base import MotionParams, Task
from mrta.motion.kinematic import KinematicBackend
from mrta.rng import generator
from mrta.scenario import Scenario, Team, make_scenario, make_team
from mrta.world import make_world

WALL = {"kind": "box", "x": 10.0, "y": 10.0, "length": 1.0, "width": 8.0}
DATA = {"arena": {"size": 20.0, "obstacles": {"shapes": [WALL]}}, "team": {"n_robots": 1},
        "auction": {"comm_range": None}, "tasks": {"dwell": 2.0}, "experiment": {"n_poor": [0]}}
MOTION = MotionParams()
START = (4.0, 10.0, 0.5)
TASK = Task(0, 0, 16.0, 10.0, 2.0, 0.0)  # behind the wall


def _world():
    world = make_world(config_from_dict(DATA))
    assert world is not None
    return world


def test_bid_is_the_planned_path_time_not_the_straight_line() -> None:
    world = _world()
    path = world.path(START[0], START[1], TASK.x, TASK.y)
    assert len(path) == 3  # around one end of the wall
    planned, _ = path_time(*START, path, TASK.dwell, MOTION)
    straight, _ = leg_time(*START, TASK.x, TASK.y, TASK.dwell, MOTION)
    bid = RobotPlan(MOTION, leg_model(world)).bid(TASK, 0.0, START)
    assert bid.seconds == pytest.approx(planned, abs=1e-12)
    assert planned > straight + 2.0  # the detour and its turns cost seconds
    # a robot without the map bids the straight line
    blind = RobotPlan(MOTION, leg_model(world, knows_map=False)).bid(TASK, 0.0, START)
    assert blind.seconds == pytest.approx(straight, abs=1e-12)


def test_path_time_counts_a_turn_at_every_waypoint() -> None:
    # square corner: 2 m east, then 2 m north; start heading east: one quarter turn
    t, yaw = path_time(0.0, 0.0, 0.0, [(2.0, 0.0), (2.0, 2.0)], 1.0, MOTION)
    assert t == pytest.approx(4.0 + 1.0 + math.pi / 2)
    assert yaw == pytest.approx(math.pi / 2)


def _single_robot_run(knows_map: bool):
    cfg = config_from_dict({**DATA, "robot": {"knows_map": knows_map}})
    scenario = Scenario(np.array([START]), (TASK,), np.ones((1, 1)))

    class Poses:
        pose_sample_dt = 0.25
        seen: list = []

        def __getattr__(self, name):
            return lambda *a, **k: None

        def on_poses(self, t, poses):
            self.seen.append((t, poses[0].copy()))

    obs = Poses()
    res = run_episode(cfg, scenario, Team(np.ones(1), ()), "naive", KinematicBackend(),
                      observers=[obs])
    return res, obs.seen


def test_kinematic_backend_drives_the_planned_path_and_takes_the_bid() -> None:
    world = _world()
    res, seen = _single_robot_run(knows_map=True)
    path = world.path(START[0], START[1], TASK.x, TASK.y)
    line = LineString([START[:2], *path])
    assert len(seen) > 20
    for _, (x, y, _yaw) in seen:
        assert line.distance(Point(x, y)) < 1e-9  # on the planned polyline
        assert not world.planner.blocked.contains(Point(x, y))
    (rec,) = res.completions
    assert rec.actual == pytest.approx(rec.raw_bid, abs=1e-9)  # a good robot takes its bid
    # without the map it still drives the path, so it takes longer than it bid
    res_blind, _ = _single_robot_run(knows_map=False)
    (blind,) = res_blind.completions
    assert blind.actual == pytest.approx(rec.actual, abs=1e-9)
    assert blind.actual / blind.raw_bid > 1.1


def test_scenario_keeps_targets_and_poses_clear_and_is_deterministic() -> None:
    cfg = config_from_dict({"arena": {"size": 30.0, "obstacles": {"density": 0.12}},
                            "tasks": {"per_robot": 30}})
    world = make_world(cfg)
    assert world is not None
    team = make_team(cfg, 2.0, 2, generator(0, "team"))
    a = make_scenario(cfg, team, generator(0, "s"))
    b = make_scenario(cfg, team, generator(0, "s"))
    assert a.tasks == b.tasks and np.array_equal(a.initial_poses, b.initial_poses)
    points = [(t.x, t.y) for t in a.tasks] + [tuple(p[:2]) for p in a.initial_poses]
    assert all(world.allowed(x, y) for x, y in points)
    # the plain draw would have put some inside the clearance region: redraws happened
    empty = config_from_dict({"arena": {"size": 30.0}, "tasks": {"per_robot": 30}})
    raw = make_scenario(empty, team, generator(0, "s"))
    assert sum(not world.allowed(t.x, t.y) for t in raw.tasks) > 0
    kept = [ta == tb for ta, tb in zip(a.tasks, raw.tasks, strict=True)]
    assert sum(kept) > len(kept) // 2  # only the offending targets moved
    poses = a.initial_poses
    gaps = [math.dist(poses[i, :2], poses[j, :2]) for i in range(6) for j in range(i)]
    assert min(gaps) >= 2 * cfg.robot.radius + cfg.arena.obstacles.margin


@pytest.mark.parametrize("change, message", [
    ({"shapes": [{"kind": "sphere"}]}, "arena.obstacles.shapes[0].kind: 'sphere' is not one of"),
    ({"shapes": [{"kind": "box", "x": 60.0, "y": 1.0}]}, "arena.obstacles.shapes[0]: expected a centre"),
    ({"shapes": [{"kind": "cylinder", "radius": -1.0}]}, "arena.obstacles.shapes[0].radius: expected"),
    ({"shapes": [{"kind": "box", "colour": 1}]}, "arena.obstacles.shapes[0].colour: unknown key"),
    ({"shapes": {"kind": "box"}}, "arena.obstacles.shapes: expected a list"),
    ({"density": 0.9}, "arena.obstacles.density: expected a value <= 0.4"),
    ({"clearance": 0.3}, "arena.obstacles.clearance: expected a value > robot.radius"),
    ({"size_min": 4.0}, "arena.obstacles.size_min: expected a value <="),
])
def test_obstacle_config_errors_name_the_key(change: dict, message: str) -> None:
    with pytest.raises(ConfigError) as err:
        config_from_dict({"arena": {"obstacles": change}}, "x.yaml")
    text = str(err.value)
    assert text.startswith("x.yaml: ") and message in text and "\n" not in text
