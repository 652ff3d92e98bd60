"""Localization of a physics robot: the pose its controller drives on (pure: no PyBullet).

``robot.localization`` (:data:`mrta.names.LOCALIZATION_MODES`):

- ``ground_truth``: the true axle pose (the paper's configs; no estimate is kept).
- ``odometry``: dead reckoning from the wheel encoders, integrated with the *believed*
  wheel radius and track (the URDF's), so a worn or wrong wheel, slip or a push corrupts
  the estimate and nothing corrects it (UMBmark's E_d / E_b errors). Optional encoder noise:
  each increment is multiplied by ``1 + encoder_noise * N(0, 1)``.
- ``odometry_fix``: odometry plus an absolute fix every ``fix_period`` s (a beacon or a map
  match): the estimate is set to the true pose plus Gaussian noise (``fix_noise`` m in x and
  y, ``fix_heading_noise`` rad in heading). A robot that believes it has arrived but is not
  there takes a fix at once (a map match at the target) and drives on.

Every draw comes from the episode's generator (:mod:`mrta.rng`). Units: m, rad, rad of
wheel rotation.
"""

from __future__ import annotations

import math

import numpy as np

from mrta.config import OdometryConfig
from mrta.estimator import TWO_PI, wrap_angle
from mrta.names import LOCALIZATION_MODES

__all__ = ["LOCALIZATION_MODES", "Odometry"]

Pose = tuple[float, float, float]
NORMALS_BLOCK = 512  # standard normals drawn from the generator at a time


class _Normals:
    """Standard normal draws of ``rng`` in order, drawn ``NORMALS_BLOCK`` at a time: the
    same sequence as drawing them one call at a time (the generator fills an array
    element by element), at a fraction of the per-call cost."""

    __slots__ = ("rng", "_buf", "_k")

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self._buf: list[float] = []
        self._k = 0

    def take(self, n: int) -> list[float]:
        """The next ``n`` draws."""
        k = self._k
        if k + n > len(self._buf):
            rest = self._buf[k:]
            self._buf = rest + self.rng.standard_normal(NORMALS_BLOCK).tolist()
            k = 0
        self._k = k + n
        return self._buf[k:k + n]

    def pair(self) -> tuple[float, float]:
        """The next 2 draws (:meth:`take` of 2 without the list)."""
        k, buf = self._k, self._buf
        if k + 2 > len(buf):
            a, b = self.take(2)
            return a, b
        self._k = k + 2
        return buf[k], buf[k + 1]


class Odometry:
    """Pose estimates of ``n`` robots from wheel encoder angles (rad).

    mode: ``odometry`` or ``odometry_fix``; radius, track: the believed wheel radius and
    wheel separation, m; rng: the episode's generator for encoder and fix noise.
    """

    def __init__(self, n: int, mode: str, cfg: OdometryConfig, radius: float, track: float,
                 rng: np.random.Generator) -> None:
        if mode not in LOCALIZATION_MODES[1:]:
            raise ValueError(f"odometry needs mode odometry or odometry_fix, not {mode!r}")
        self.fixes = mode == "odometry_fix"
        self.cfg, self.radius, self.track, self.rng = cfg, radius, track, rng
        self._normals = _Normals(rng)
        self.pose: list[Pose] = [(0.0, 0.0, 0.0)] * n
        self._angles: list[tuple[float, float]] = [(0.0, 0.0)] * n
        self._next_fix = [math.inf] * n
        self.fix_count = 0  # absolute fixes taken (for tests and studies)

    def start(self, i: int, pose: Pose, angles: tuple[float, float], t: float) -> None:
        """Robot ``i`` starts the episode at the known ``pose`` with encoder ``angles``."""
        self.pose[i] = pose
        self._angles[i] = angles
        self._next_fix[i] = t + self.cfg.fix_period if self.fixes else math.inf

    def update(self, i: int, angles: tuple[float, float], t: float, true_pose: Pose) -> Pose:
        """Integrate the encoder ``angles`` (left, right) rad read at ``t`` s; with fixes,
        take the periodic fix from ``true_pose`` when due. Returns the estimate."""
        return self.advance(i, angles[0], angles[1], t, *true_pose)

    def advance(self, i: int, left: float, right: float, t: float, x: float, y: float,
                yaw: float) -> Pose:
        """:meth:`update` with the encoder angles (rad) and the true pose (m, m, rad) as
        plain floats (the control loop's call, once per robot and update)."""
        l0, r0 = self._angles[i]
        self._angles[i] = (left, right)
        radius = self.radius
        dl, dr = (left - l0) * radius, (right - r0) * radius
        noise = self.cfg.encoder_noise
        if noise > 0.0 and (dl != 0.0 or dr != 0.0):
            e0, e1 = self._normals.pair()
            dl *= 1.0 + noise * e0
            dr *= 1.0 + noise * e1
        ox, oy, oyaw = self.pose[i]
        ds, dth = 0.5 * (dl + dr), (dr - dl) / self.track
        mid = oyaw + 0.5 * dth
        pose = (ox + ds * math.cos(mid), oy + ds * math.sin(mid),
                (oyaw + dth + math.pi) % TWO_PI - math.pi)  # wrap_angle, inlined
        self.pose[i] = pose
        if t >= self._next_fix[i]:
            pose = self.fix(i, (x, y, yaw), t)
        return pose

    def fix(self, i: int, true_pose: Pose, t: float) -> Pose:
        """An absolute fix now (odometry_fix only; otherwise the estimate stays): true pose
        plus noise. The next periodic fix is ``fix_period`` s later."""
        if not self.fixes:
            return self.pose[i]
        c = self.cfg
        e0, e1, e2 = self._normals.take(3)
        x, y, yaw = true_pose
        self.pose[i] = (x + c.fix_noise * e0, y + c.fix_noise * e1,
                        wrap_angle(yaw + c.fix_heading_noise * e2))
        self._next_fix[i] = t + c.fix_period
        self.fix_count += 1
        return self.pose[i]
