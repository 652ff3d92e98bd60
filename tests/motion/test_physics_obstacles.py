"""Physics: robots follow planned waypoints around static obstacles to their targets."""

from __future__ import annotations

import numpy as np
from shapely.geometry import Point

from mrta.config import config_from_dict
from mrta.episode import run_episode
from mrta.motion.base import Task
from mrta.motion.physics import PhysicsBackend
from mrta.scenario import Scenario, Team
from mrta.world import make_world
from mrta.world.obstacles import exact_shape

WALL = {"kind": "box", "x": 8.0, "y": 6.0, "length": 0.6, "width": 7.0}
CYL = {"kind": "cylinder", "x": 4.0, "y": 3.0, "radius": 0.8}
CFG = config_from_dict({"backend": "physics", "arena": {"size": 12.0, "obstacles": {
    "shapes": [WALL, CYL]}}, "team": {"n_robots": 2}, "auction": {"comm_range": None},
    "tasks": {"dwell": 1.0}, "physics": {"stall_time": 5.0}, "experiment": {"n_poor": [0]}})
POSES = np.array([[2.0, 6.0, 0.0], [2.0, 1.0, 0.0]])
TASKS = (Task(0, 0, 11.0, 6.0, 1.0, 0.5), Task(1, 1, 6.5, 4.5, 1.0, 1.0),
         Task(2, 0, 2.0, 8.0, 1.0, 1.5))


def test_physics_reaches_targets_around_obstacles() -> None:
    world = make_world(CFG)
    assert world is not None
    scenario = Scenario(POSES, TASKS, np.ones((2, len(TASKS))))

    class Poses:
        pose_sample_dt = 0.2
        seen: list = []

        def __getattr__(self, name):
            return lambda *a, **k: None

        def on_poses(self, t, poses):
            self.seen.append(poses.copy())

        def on_completion(self, rec):  # where the robot is when its task completes
            x, y, _ = backend.pose_list()[rec.robot]
            task = TASKS[rec.task_id]
            self.misses.append(float(np.hypot(x - task.x, y - task.y)))

    obs = Poses()
    obs.misses = []
    backend = PhysicsBackend(CFG.physics)
    try:
        res = run_episode(CFG, scenario, Team(np.ones(2), ()), "naive", backend, observers=[obs])
    finally:
        backend.close()
    assert res.tasks_completed == len(TASKS) and res.robot_failures == 0
    assert len(obs.misses) == len(TASKS) and max(obs.misses) <= CFG.physics.arrival_tolerance
    samples = np.concatenate(obs.seen)
    # the leg to (11, 6) is blocked by the wall: the robot went round one of its ends
    assert (np.abs(samples[:, 1] - 6.0) > 3.5).any()
    shapes = [exact_shape(o) for o in world.obstacles]
    # axle centres never closer to an obstacle than the chassis half-width (0.11 m)
    gaps = [min(s.distance(Point(x, y)) for s in shapes) for x, y, _ in samples]
    assert min(gaps) > 0.11
    # the bids priced the detour: actual / bid of these good robots near 1, not 1.5+
    ratios = [c.actual / c.raw_bid for c in res.completions]
    assert max(ratios) < 1.15, ratios
