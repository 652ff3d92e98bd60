"""The physics hot path's shortcuts give exactly what the plain computations give."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pybullet as p

from mrta.config import ArenaConfig, OdometryConfig, PhysicsConfig, SurfacesConfig
from mrta.estimator import wrap_angle
from mrta.motion.base import MotionParams, Task, WorldSpec
from mrta.motion.physics import PhysicsBackend
from mrta.motion.physics.backend import DRIVE
from mrta.motion.physics.controller import ControllerGains, DriveGeometry, control, reads_yaw_rate
from mrta.motion.physics.diffbot import axle_pose
from mrta.motion.physics.motor import DCMotor, LinearBattery, Thermal, WheelDrive
from mrta.motion.physics.odometry import NORMALS_BLOCK, Odometry, _Normals
from mrta.motion.physics.yielding import Yielding
from mrta.world.surfaces import CELL, make_ground


def test_block_drawn_normals_are_the_generators_sequence() -> None:
    """Draws of 2 and 3 interleaved across several block boundaries: the same numbers, in
    the same order, as one generator call per draw."""
    blocks, direct = _Normals(np.random.default_rng(11)), np.random.default_rng(11)
    sizes = [2, 3, 2, 2, 3] * (NORMALS_BLOCK // 4)
    got = [x for n in sizes for x in blocks.take(n)]
    want = [float(x) for n in sizes for x in direct.standard_normal(n)]
    assert len(got) > 2 * NORMALS_BLOCK
    assert got == want


def test_paired_normals_are_the_generators_sequence() -> None:
    """pair() interleaved with take(3) across block boundaries: the generator's order."""
    blocks, direct = _Normals(np.random.default_rng(4)), np.random.default_rng(4)
    got: list[float] = []
    for k in range(NORMALS_BLOCK):
        got.extend(blocks.pair() if k % 3 else blocks.take(3))
    want = direct.standard_normal(len(got)).tolist()
    assert len(got) > 2 * NORMALS_BLOCK
    assert got == want


def test_odometry_integrates_as_the_plain_formula() -> None:
    """Odometry.advance (the control loop's call) against the dead-reckoning formula written
    out with wrap_angle and one generator call per draw: the same floats, fixes included."""
    cfg = OdometryConfig(encoder_noise=0.02, fix_period=0.5)
    odo = Odometry(2, "odometry_fix", cfg, 0.05, 0.26, np.random.default_rng(9))
    rng, path = np.random.default_rng(9), np.random.default_rng(1)
    pose, angles, next_fix = [(1.0, 2.0, 0.3), (4.0, 1.0, -2.9)], [(0.0, 0.0), (0.5, -0.2)], [0.5, 0.5]
    for i in range(2):
        odo.start(i, pose[i], angles[i], 0.0)
    for step in range(1, 400):
        t = 0.05 * step
        for i in range(2):
            left, right = (a + d for a, d in zip(angles[i], path.uniform(-0.3, 1.0, 2)))
            true = (float(path.uniform(0, 9)), float(path.uniform(0, 9)), float(path.uniform(-3, 3)))
            got = odo.advance(i, left, right, t, *true)
            dl, dr = (left - angles[i][0]) * 0.05, (right - angles[i][1]) * 0.05
            angles[i] = (left, right)
            e = rng.standard_normal(2)
            dl, dr = dl * (1.0 + 0.02 * float(e[0])), dr * (1.0 + 0.02 * float(e[1]))
            x, y, yaw = pose[i]
            ds, dth = 0.5 * (dl + dr), (dr - dl) / 0.26
            pose[i] = (x + ds * math.cos(yaw + 0.5 * dth), y + ds * math.sin(yaw + 0.5 * dth),
                       wrap_angle(yaw + dth))
            if t >= next_fix[i]:
                f = rng.standard_normal(3)
                pose[i] = (true[0] + 0.05 * float(f[0]), true[1] + 0.05 * float(f[1]),
                           wrap_angle(true[2] + 0.02 * float(f[2])))
                next_fix[i] = t + 0.5
            assert got == pose[i]
    assert odo.fix_count > 70  # both robots took fixes (every 0.5 s over 20 s)


def test_pair_limits_are_the_per_wheel_limits() -> None:
    """WheelDrive.pair_limits / pair_flat_limits against limits / flat_limit of each wheel
    (different rolling resistance left and right), on fixed, battery and heating drives,
    over speeds and targets on both sides of the deadband, the knee and the no-load speed."""
    drives = [WheelDrive(DCMotor(), coulomb=0.012),
              WheelDrive(DCMotor(max_torque=0.08), battery=LinearBattery(3600.0), coulomb=0.02, soc=0.4),
              WheelDrive(DCMotor(), thermal=Thermal(), coulomb=0.2)]
    drives[2].temperature = 61.0  # a hot winding
    speeds = [-35.0, -20.0, -0.3, 0.0, 0.2, 0.49, 0.51, 5.0, 17.4, 17.6, 20.0, 29.9, 31.0]
    for drive in drives:
        drive.rolling[0], drive.rolling[1] = 0.011, 0.027
        for wl, wr, tl, tr in itertools.product(speeds, repeat=4):
            assert drive.pair_limits(wl, wr, tl, tr) == (drive.limits(wl, tl, 0), drive.limits(wr, tr, 1))
            assert drive.pair_flat_limits(wl, wr, tl, tr) == (drive.flat_limit(wl, tl, 0),
                                                              drive.flat_limit(wr, tr, 1))


def test_flat_cells_answer_for_every_pose_centred_in_them() -> None:
    """Ground.flat_cell: for every pose whose centre lies in the returned cell, any heading,
    the three points under the robot are that cell's surface (the backend then skips the
    contact update while the centre stays in the cell)."""
    ground = make_ground(3, ArenaConfig(size=15.0, surfaces=SurfacesConfig(density=0.4)))
    rng = np.random.default_rng(6)
    flat = zoned = 0
    for x, y in zip(rng.uniform(-0.5, 15.5, 4000), rng.uniform(-0.5, 15.5, 4000)):
        cell = ground.flat_cell(x, y, 0.13, 0.12)
        if cell is None:
            continue
        i, j, k = cell
        flat += 1
        zoned += k > 0
        for u, v, yaw in zip(rng.uniform(0.0, 1.0, 10), rng.uniform(0.0, 1.0, 10),
                             rng.uniform(-math.pi, math.pi, 10)):
            px, py = (j + u) * CELL, (i + v) * CELL
            assert ground.points(px, py, math.cos(yaw), math.sin(yaw), 0.13, 0.12) == (k, k, k)
    assert flat > 1000 and zoned > 100
    assert ground.flat_cell(-0.1, 3.0, 0.13, 0.12) is None  # outside: looked up point by point
    assert ground.flat_cell(3.0, 3.0, 0.3, 0.12) is None  # wheels beyond the next cell


def test_surfaces_under_a_robot_match_three_point_lookups() -> None:
    """Ground.under (one lookup inside a one-surface neighbourhood) against index() of the
    two wheels and the caster, on random poses over a densely zoned floor and its edge."""
    ground = make_ground(3, ArenaConfig(size=15.0, surfaces=SurfacesConfig(density=0.4)))
    rng = np.random.default_rng(5)
    zoned = 0
    for x, y, yaw in zip(rng.uniform(-0.5, 15.5, 20000), rng.uniform(-0.5, 15.5, 20000),
                         rng.uniform(-math.pi, math.pi, 20000)):
        c, s = math.cos(yaw), math.sin(yaw)
        want = (ground.index(x - s * 0.13, y + c * 0.13), ground.index(x + s * 0.13, y - c * 0.13),
                ground.index(x + c * 0.12, y + s * 0.12))
        assert ground.under(x, y, c, s, 0.13, 0.12) == want
        zoned += len(set(want)) > 1
    assert zoned > 50  # the poses straddle zone borders, where the shortcut must not apply


def _drive_one_robot(backend: PhysicsBackend) -> None:
    """One robot in a 10 m arena, 1 s into a 4 m leg (driving)."""
    backend.reset(WorldSpec(np.array([[5.0, 5.0, 0.0]]), np.ones((1, 1)), 10.0, MotionParams()))
    backend.assign(0, Task(0, 0, 9.0, 5.0, 1.0, 0.0), 0)
    backend.advance_to(1.0)


def test_joint_states_are_read_again_after_a_step() -> None:
    """The once-per-step cache of the wheels' joint states follows the physics: after a
    step it holds what PyBullet reports now, not the previous step's values."""
    backend = PhysicsBackend(PhysicsConfig())
    try:
        _drive_one_robot(backend)  # the wheels turn
        bot = backend._bots[0]  # noqa: SLF001 - the cache under test
        before = backend._joint_states(bot)  # noqa: SLF001
        backend.advance_to(1.0 + 2 * backend.dt)
        (ql, wl, _, tl), (qr, wr, _, tr) = p.getJointStates(
            bot.body, bot.joints, physicsClientId=backend._cid)  # noqa: SLF001
        now = backend._joint_states(bot)  # noqa: SLF001
        assert now == (ql, qr, wl, wr, tl, tr)
        assert now[0] != before[0]  # the wheel turned between the two reads
    finally:
        backend.close()


def test_contacts_follow_the_ground_under_a_driving_robot() -> None:
    """With the flat-cell shortcut, after every control update the contacts of each driving
    robot are the surfaces under its wheels and caster at the pose that update read."""
    ground = make_ground(2, ArenaConfig(size=12.0, surfaces=SurfacesConfig(density=0.5)))
    backend = PhysicsBackend(PhysicsConfig(), ground=ground)
    seen: set[tuple[int, ...]] = set()
    checked = 0

    def control_then_check(events: list) -> bool:
        nonlocal checked
        failed = control(events)
        for i, bot in enumerate(backend._bots):  # noqa: SLF001 - the state under test
            if bot.mode != DRIVE:
                continue
            x, y, yaw = backend._pose(i)  # noqa: SLF001 - no step since the update
            want = ground.under(x, y, math.cos(yaw), math.sin(yaw),
                                0.5 * bot.model.geometry.axle_length, bot.model.caster[1])
            assert tuple(bot.state.contact) == want
            seen.add(want)
            checked += 1
        return failed

    try:
        control = backend._control  # noqa: SLF001
        backend._control = control_then_check  # type: ignore[method-assign]  # noqa: SLF001
        world = WorldSpec(np.array([[1.0, 6.0, 0.0], [6.0, 1.0, 1.5]]), np.ones((2, 2)), 12.0,
                          MotionParams())
        backend.reset(world)
        backend.assign(0, Task(0, 0, 11.0, 6.5, 1.0, 0.0), 0)
        backend.assign(1, Task(1, 1, 6.5, 11.0, 1.0, 0.0), 0)
        backend.run_until_idle(60.0)
    finally:
        backend.close()
    assert checked > 200
    assert len(seen) > 3  # the robots crossed several surfaces


def test_yaw_rate_is_read_only_when_the_controller_uses_it() -> None:
    """Where reads_yaw_rate says no, control() of a turning robot gives the same command
    with the measured yaw rate as with 0.0 (the backend then skips the velocity read);
    heading errors around turn_exit and yaw rates around turn_settle."""
    gains, geom = ControllerGains(), DriveGeometry(0.05, 0.26, 30.0)
    rng = np.random.default_rng(8)
    skipped = used = 0
    for _ in range(20000):
        x, y, yaw = (float(v) for v in rng.uniform(-5.0, 5.0, 3))
        bearing = yaw + float(rng.uniform(-0.1, 0.1))
        d = float(rng.uniform(0.1, 8.0))
        tx, ty = x + d * math.cos(bearing), y + d * math.sin(bearing)
        wz = float(rng.uniform(-1.0, 1.0))
        with_rate = control(x, y, yaw, tx, ty, True, 1.5, gains, geom, wz)
        if reads_yaw_rate(x, y, yaw, tx, ty, gains):
            used += with_rate != control(x, y, yaw, tx, ty, True, 1.5, gains, geom, 0.0)
        else:
            skipped += 1
            assert with_rate == control(x, y, yaw, tx, ty, True, 1.5, gains, geom, 0.0)
    assert skipped > 5000 and used > 1000  # both sides of turn_exit, the rate mattering


def test_poses_are_read_again_after_a_step_or_a_placement() -> None:
    """The once-per-step cache of a robot's axle pose follows the physics: after a step,
    and after a placement without a step, it holds what PyBullet reports now."""
    backend = PhysicsBackend(PhysicsConfig())

    def fresh() -> tuple[float, float, float]:
        pos, orn = p.getBasePositionAndOrientation(bot.body, physicsClientId=backend._cid)  # noqa: SLF001
        x, y, yaw, _ = axle_pose(pos, orn, bot.model.com_offset)
        return x, y, yaw

    try:
        _drive_one_robot(backend)  # the body moves
        bot = backend._bots[0]  # noqa: SLF001 - the cache under test
        before = backend._pose(0)  # noqa: SLF001
        assert before == fresh()
        backend.advance_to(1.0 + 2 * backend.dt)
        now = backend._pose(0)  # noqa: SLF001
        assert now == fresh() and now[0] != before[0]  # it drove on between the two reads
        backend._place(bot, 3.0, 2.0, 1.0)  # noqa: SLF001 - no step
        assert backend._pose(0) == fresh()  # noqa: SLF001
        assert abs(backend._pose(0)[0] - 3.0) < 1e-9  # noqa: SLF001
    finally:
        backend.close()


def _crossing(force_apply: bool) -> tuple[list, list, list[tuple[bool, bool]], int]:
    """Two robots driving through each other with ORCA: (events, final poses, per apply()
    call (due before it, ORCA stepped in it), ORCA steps). ``force_apply``: every update
    goes through apply() (the plain schedule), never the backend's skip()."""
    backend = PhysicsBackend(PhysicsConfig(avoidance="orca", robot_collisions=True))
    calls: list[tuple[bool, bool]] = []
    holding = Yielding.holding
    try:
        world = WorldSpec(np.array([[2.0, 5.0, 0.0], [8.0, 5.1, math.pi]]), np.ones((2, 2)), 10.0,
                          MotionParams())
        backend.reset(world)
        yielding = backend._yielding  # noqa: SLF001 - the schedule under test
        assert yielding is not None
        apply = yielding.apply

        def checked(*args, **kwargs):  # type: ignore[no-untyped-def]
            due = yielding.due
            out = apply(*args, **kwargs)
            calls.append((due, yielding._tick == 0))  # noqa: SLF001 - tick 0: an ORCA step ran
            return out

        yielding.apply = checked  # type: ignore[method-assign]
        if force_apply:
            Yielding.holding = property(lambda self: True)  # type: ignore[assignment, method-assign]
        backend.assign(0, Task(0, 0, 8.0, 5.0, 1.0, 0.0), 0)
        backend.assign(1, Task(1, 1, 2.0, 5.0, 1.0, 0.0), 0)
        events = backend.run_until_idle(60.0)
        return events, backend.pose_list(), calls, yielding.updates
    finally:
        Yielding.holding = holding  # type: ignore[method-assign]
        backend.close()


def test_orca_schedule_shortcuts_are_the_plain_schedule() -> None:
    """Yielding.due (the standing mask is built only then) is True before exactly the
    apply() calls that run an ORCA step, and updates that skip apply() (neither due nor
    holding) give the same run as sending every update through apply()."""
    events, poses, calls, steps = _crossing(False)
    plain_events, plain_poses, plain_calls, plain_steps = _crossing(True)
    assert all(due == stepped for due, stepped in calls + plain_calls)
    assert sum(due for due, _ in plain_calls) > 20 and sum(not due for due, _ in plain_calls) > 40
    assert len(calls) < len(plain_calls)  # the shortcut skipped apply() on some updates
    assert steps == plain_steps > 5  # ORCA engaged while they passed
    assert events == plain_events and poses == plain_poses
