"""Static obstacle bodies in PyBullet, built from :class:`mrta.world.Obstacle` shapes."""

from __future__ import annotations

from collections.abc import Sequence

import pybullet as p

from mrta.motion.physics.client import GROUP_ROBOT, GROUP_STATIC
from mrta.world.obstacles import Obstacle

COLOR = (0.55, 0.45, 0.35, 1.0)


def build_obstacles(cid: int, obstacles: Sequence[Obstacle]) -> list[int]:
    """One fixed (mass 0) body per obstacle, standing on the ground, in the static collision
    group; returns the body ids."""
    ids = []
    for ob in obstacles:
        h = ob.height
        if ob.kind == "cylinder":
            r = 0.5 * ob.size_x
            shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=h,
                                           physicsClientId=cid)
            visual = p.createVisualShape(p.GEOM_CYLINDER, radius=r, length=h, rgbaColor=COLOR,
                                         physicsClientId=cid)
        else:
            half = (0.5 * ob.size_x, 0.5 * ob.size_y, 0.5 * h)
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=cid)
            visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=COLOR,
                                         physicsClientId=cid)
        orn = p.getQuaternionFromEuler((0.0, 0.0, ob.yaw))
        body = p.createMultiBody(0.0, shape, visual, (ob.x, ob.y, 0.5 * h), orn,
                                 physicsClientId=cid)
        p.setCollisionFilterGroupMask(body, -1, GROUP_STATIC, GROUP_STATIC | GROUP_ROBOT,
                                      physicsClientId=cid)
        ids.append(body)
    return ids
