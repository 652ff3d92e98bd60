"""Each physical profile moves the measured actual / nominal ratio the expected way.

One physics world, all robots at once on the same seeded calibration legs (collisions
off): a nominal robot and one robot per profile value.
"""

from __future__ import annotations

import statistics

import pytest

from mrta.config import RobotProfile, config_from_dict
from mrta.experiment.calibration import Leg, drive_legs

CFG = config_from_dict({"arena": {"size": 30.0}, "profiles": {
    "mode": "physical", "calibration": {"legs": 6, "leg_min": 2.0, "leg_max": 12.0}}})
PROFILES = {
    "nominal": None,
    "payload": RobotProfile(1, "payload", 6.0),
    "weak_motor": RobotProfile(2, "weak_motor", 0.035),
    "wheel_small": RobotProfile(3, "wheel_radius", 0.035),
    "wheel_large": RobotProfile(4, "wheel_radius", 0.06),
    "low_traction": RobotProfile(5, "low_traction", 0.1),
    "battery": RobotProfile(6, "battery", 60.0),
    "battery_big": RobotProfile(7, "battery", 1e6),
    "weak_motor_mild": RobotProfile(8, "weak_motor", 0.06),
}


@pytest.fixture(scope="module")
def legs() -> dict[str, list[Leg]]:
    measured = drive_legs(CFG, list(PROFILES.values()))
    out = dict(zip(PROFILES, measured))
    assert all(len(v) == 6 for v in out.values()), {k: len(v) for k, v in out.items()}
    return out


def mean_ratio(legs: list[Leg]) -> float:
    return statistics.fmean(leg.ratio for leg in legs)


def test_nominal_robot_takes_about_its_estimate(legs: dict[str, list[Leg]]) -> None:
    assert 1.0 <= mean_ratio(legs["nominal"]) < 1.05


def test_payload_is_slower_under_the_torque_limit(legs: dict[str, list[Leg]]) -> None:
    assert mean_ratio(legs["payload"]) > mean_ratio(legs["nominal"]) + 0.01  # 1.039 vs 1.022


def test_weak_motor_is_slower(legs: dict[str, list[Leg]]) -> None:
    weak, mild, nominal = (mean_ratio(legs[k]) for k in ("weak_motor", "weak_motor_mild", "nominal"))
    assert weak > mild + 0.02 and mild > nominal + 0.02  # measured 1.107, 1.054, 1.022
    assert weak > nominal + 0.05


def test_true_wheel_radius_scales_the_motion(legs: dict[str, list[Leg]]) -> None:
    small, large, nominal = (mean_ratio(legs[k]) for k in ("wheel_small", "wheel_large", "nominal"))
    assert small > nominal + 0.15  # 0.035 m wheels believed 0.05 m: 0.7x the speed
    assert large < nominal - 0.05  # 0.06 m wheels: faster than believed


def test_low_traction_is_slower(legs: dict[str, list[Leg]]) -> None:
    assert mean_ratio(legs["low_traction"]) > mean_ratio(legs["nominal"]) + 0.01


def test_battery_slows_the_robot_later_in_the_episode(legs: dict[str, list[Leg]]) -> None:
    bat = legs["battery"]
    first, last = mean_ratio(bat[:2]), mean_ratio(bat[-2:])
    assert last > first + 0.1  # the voltage sags as charge is drawn
    big = mean_ratio(legs["battery_big"])
    assert abs(big - mean_ratio(legs["nominal"])) < 0.03  # a full large battery ~ nominal
