"""mrta calibrate: calibration.json, calibrated scalars as true factors, kinematic stand-in."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from mrta.cli import main
from mrta.config import ConfigError, config_from_dict
from mrta.experiment.calibration import leg_targets
from mrta.experiment.protocol import Cell, cell_team
from mrta.experiment.stages import calibrate_stage
from mrta.rng import generator
from mrta.scenario import make_scenario

DOC = {"name": "cal", "arena": {"size": 20.0}, "team": {"n_robots": 3},
       "tasks": {"per_robot": 2},
       "profiles": {"mode": "physical", "draw": ["wheel_radius"],
                    "calibration": {"legs": 4, "leg_min": 1.0, "leg_max": 9.0, "bins": 2}},
       "experiment": {"mus": [1.0], "n_poor": [1], "runs": 1}}


def test_calibrate_writes_json_and_figure(tmp_path: Path) -> None:
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(yaml.safe_dump(DOC))
    assert main(["-q", "calibrate", str(cfg_path), "--out", str(tmp_path / "a")]) == 0
    doc = json.loads((tmp_path / "a" / "calibration.json").read_text())
    assert (tmp_path / "a" / "calibration.png").stat().st_size > 1000
    (cell,) = doc["cells"]
    assert len(cell["robots"]) == 3 and len(cell["poor"]) == 1
    for e in cell["robots"]:
        assert {"robot", "profile", "ratio_mean", "ratio_std", "n", "ratio_by_leg"} <= set(e)
        assert e["n"] == 4 and sum(b["n"] for b in e["ratio_by_leg"]) == 4
        assert [b["leg_min_m"] for b in e["ratio_by_leg"]] == [1.0, 5.0]
    poor = cell["poor"][0]
    assert cell["robots"][poor]["profile"]["profile"] == "wheel_radius"
    good = [e["ratio_mean"] for e in cell["robots"] if e["robot"] != poor]
    assert cell["robots"][poor]["ratio_mean"] > max(good) + 0.1  # smaller wheels: slower
    # deterministic: same seed, same file
    assert main(["-q", "calibrate", str(cfg_path), "--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "a" / "calibration.json").read_bytes() == (tmp_path / "b" / "calibration.json").read_bytes()


def test_calibrate_refuses_factor_robots(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    cfg_path = tmp_path / "c.yaml"
    cfg_path.write_text(yaml.safe_dump({"name": "x"}))
    assert main(["calibrate", str(cfg_path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mrta: error: profiles.mode: expected 'physical'")


def test_calibrated_scalar_is_the_true_factor_and_the_kinematic_factor() -> None:
    cfg = config_from_dict(DOC)
    team = cell_team(cfg, Cell(1.0, 1), calibrate_stage(cfg))
    (poor,) = team.poor
    assert team.profiles[poor] is not None and team.profiles[poor].profile == "wheel_radius"
    assert team.true_factors[poor] > 1.1 and all(1.0 <= f < 1.06 for i, f in enumerate(team.true_factors)
                                                   if i != poor)
    sc = make_scenario(cfg, team, generator(0, "x"))
    # the kinematic backend runs every robot at its calibrated scalar, no per-task noise
    np.testing.assert_array_equal(sc.factor_table, np.repeat(team.true_factors[:, None], len(sc.tasks), 1))
    assert sc.world(cfg).profiles == team.profiles


def test_legs_follow_the_documented_distribution() -> None:
    cfg = config_from_dict({**DOC, "arena": {"size": 50.0},
                            "profiles": {"mode": "physical", "calibration": {"legs": 200}}})
    pts = np.array([(25.0, 25.0), *leg_targets(cfg, 0)])
    lengths = np.hypot(*np.diff(pts, axis=0).T)
    assert lengths.min() >= 1.0 and lengths.max() <= 30.0
    assert 0.9 <= pts.min() and pts.max() <= 49.0
    assert leg_targets(cfg, 0) == leg_targets(cfg, 0) and leg_targets(cfg, 0) != leg_targets(cfg, 1)


@pytest.mark.parametrize("change, message", [
    ({"robots": [{"robot": 0, "profile": "payloadd"}]}, "profiles.robots[0].profile: 'payloadd' is not one of"),
    ({"robots": [{"robot": 5}]}, "profiles.robots: expected robot indices < team.n_robots (3), got 5"),
    ({"ranges": {"battery": [10.0]}}, "profiles.ranges.battery: expected [lo, hi]"),
    ({"ranges": {"payload": [-1.0, 2.0]}}, "profiles.ranges.payload: expected a value > 0"),
    ({"robots": [{"robot": 0, "value": 0}]}, "profiles.robots[0].value: expected a value > 0"),
    ({"mode": "phys"}, "profiles.mode: 'phys' is not one of factor, physical"),
    ({"calibration": {"leg_max": 30.0}}, "profiles.calibration.leg_max: expected a value <= 0.9 x arena.size"),
    ({"robots": [{"robot": 0}, {"robot": 1}]}, "experiment.n_poor: expected counts >= len(profiles.robots) (2)"),
    ({"ranges": {"tyre": [0.05, 0.9]}}, "profiles.ranges.tyre: expected values <= 0.5 (physical range)"),
    ({"robots": [{"robot": 0, "profile": "aged_battery", "value": 1.5}]},
     "profiles.robots[0].value: expected a value <= 1 for aged_battery"),
    ({"robots": [{"robot": 0, "profile": "hot_motor", "value": 5.0}]},
     "profiles.robots[0].value: expected a value <= 2.5 for hot_motor"),
    ({"robots": [{"robot": 0, "profile": "battery", "soc": 1.5}]},
     "profiles.robots[0].soc: expected a value <= 1"),
    ({"initial_soc": [0.9, 0.5]}, "profiles.initial_soc: expected [lo, hi] with lo <= hi"),
])
def test_profile_keys_are_validated(change: dict, message: str) -> None:
    doc = {**DOC, "profiles": {"mode": "physical", **change}}
    with pytest.raises(ConfigError) as err:
        config_from_dict(doc, "f.yaml")
    assert str(err.value).startswith("f.yaml: " + message), str(err.value)


def test_oracle_share() -> None:
    from mrta.config import Config, config_from_dict
    from mrta.experiment.validation import oracle_share
    from mrta.experiment.variants import variant_list

    sc = {"naive": {"score_mean": 10.0}, "known_state": {"score_mean": 14.0},
          "policy_learner@kinematic": {"score_mean": 13.0}, "policy_learner@physics": {"score_mean": 9.0}}
    short = variant_list(Config())
    assert oracle_share(sc, short) == {"policy_learner@kinematic": 0.75, "policy_learner@physics": -0.25}
    assert oracle_share({"naive": {"score_mean": 1.0}}, short) == {}
    # with both model families, each learner against its family's oracle
    many = variant_list(config_from_dict({"experiment": {"models": ["scalar", "phases"]}}))
    sc = {"naive": {"score_mean": 10.0}, "known_state": {"score_mean": 14.0},
          "known_state+phases": {"score_mean": 12.0},
          "pgrl+scalar@physics": {"score_mean": 13.0}, "pgrl+phases@physics": {"score_mean": 13.0}}
    share = oracle_share(sc, many)
    assert share["pgrl+scalar@physics"] == 0.75 and share["pgrl+phases@physics"] == 1.5


def test_summary_reports_calibrated_true_factor_and_measured_ratio(tmp_path: Path) -> None:
    from mrta.experiment.runner import run_experiment

    doc = {**DOC, "backend": "kinematic", "tasks": {"per_robot": 6},
           "learning": {"learning_auctions": 0}, "experiment": {**DOC["experiment"], "strategies": ["naive"]}}
    cfg = config_from_dict(doc)
    summary = run_experiment(cfg, tmp_path / "o", workers=1, progress=False)
    cal = json.loads((tmp_path / "o" / "calibration.json").read_text())["cells"][0]["robots"]
    assert "ratio_sum" not in (tmp_path / "o" / "runs.csv").read_text()
    for f, e in zip(summary["factors"], cal):
        assert f["true_factor"] == e["ratio_mean"]
        # the kinematic backend runs each robot at its calibrated scalar: measured = scalar
        assert f["completions"] > 0
        assert f["measured_ratio"] == pytest.approx(e["ratio_mean"], rel=1e-6)
    assert [f["poor"] for f in summary["factors"]].count(True) == 1


def test_a_physical_team_without_a_calibration_is_a_clear_error() -> None:
    """Building a team never drives robots: without a calibration it is refused."""
    from mrta.errors import MrtaError

    cfg = config_from_dict(DOC)
    with pytest.raises(MrtaError, match="needs a calibration"):
        cell_team(cfg, Cell(1.0, 1))


def test_team_building_imports_no_physics() -> None:
    """scenario and protocol (team building) import neither pybullet nor the calibration."""
    import subprocess
    import sys

    code = ("import sys, mrta.experiment.protocol, mrta.scenario; "
            "print(sorted(m for m in sys.modules if m == 'pybullet' or m.startswith('mrta.motion.physics') "
            "or m == 'mrta.experiment.calibration'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_calibrate_stage_reuses_a_saved_calibration_and_refuses_another_configs(
        tmp_path: Path, caplog: pytest.LogCaptureFixture, monkeypatch: pytest.MonkeyPatch) -> None:
    import logging

    from mrta.config import replace
    from mrta.errors import MrtaError
    from mrta.experiment import stages

    cfg = config_from_dict(DOC)
    with caplog.at_level(logging.INFO, logger="mrta"):
        first = stages.calibrate_stage(cfg, tmp_path)
    assert "calibrate: driving every robot of 1 cell over 4 legs in physics" in caplog.text
    saved = tmp_path / "calibration.json"
    assert saved.exists()
    monkeypatch.setattr(stages, "run_calibration", lambda *a: pytest.fail("calibrated again"))
    again = stages.calibrate_stage(cfg, tmp_path)
    assert first is not None and again is not None and again.teams == first.teams
    other = replace(cfg, seed=1)  # another team: the saved file does not fit
    with pytest.raises(MrtaError, match="calibrated for another config"):
        stages.calibrate_stage(other, given=saved)


def test_a_robot_that_cannot_move_has_no_true_factor() -> None:
    """A robot that failed on its first calibration leg (ratio null or NaN) is refused,
    not counted as a perfect 1.0."""
    import math

    from mrta.errors import MrtaError
    from mrta.scenario import Calibration, draw_profiles

    cfg = config_from_dict(DOC)
    profiles = draw_profiles(cfg, 1, generator(cfg.seed, "team", 1.0, 1))
    robots = [{"profile": {"profile": "nominal"} if p is None else
               {"profile": p.profile, "value": p.value}, "ratio_mean": 1.02} for p in profiles]
    good = Calibration.from_doc({"cells": [{"mu": 1.0, "n_poor": 1, "robots": robots}]})
    assert list(good.ratios(1.0, 1, profiles)) == [1.02] * 3
    for stuck in (None, math.nan):
        robots[2]["ratio_mean"] = stuck
        bad = Calibration.from_doc({"cells": [{"mu": 1.0, "n_poor": 1, "robots": robots}]})
        with pytest.raises(MrtaError, match="robot 2 of cell mu=1, n_poor=1 cannot move"):
            bad.ratios(1.0, 1, profiles)


def test_a_robot_that_cannot_move_is_recorded_as_such_and_refused() -> None:
    """A robot that fails on its first leg: the calibration entry says "cannot move"
    (ratio null, the failure recorded) and no team is built with it."""
    from mrta.config import RobotProfile
    from mrta.errors import MrtaError
    from mrta.experiment.calibration import calibrate
    from mrta.scenario import Calibration

    cfg = config_from_dict({**DOC, "physics": {"stall_time": 3.0}})
    stuck = RobotProfile(1, "weak_motor", 0.005)  # below the gearbox's Coulomb friction
    entries = calibrate(cfg, [None, stuck])
    assert entries[1]["cannot_move"] and entries[1]["ratio_mean"] is None
    assert entries[1]["failed"]["after_legs"] == 0 and entries[1]["failed"]["reason"] == "stall"
    assert not entries[0]["cannot_move"] and entries[0]["ratio_mean"] > 1.0
    for e in entries:
        e["profile"] = {k: v for k, v in e["profile"].items()}
    doc = {"cells": [{"mu": 1.0, "n_poor": 1, "robots": entries}]}
    with pytest.raises(MrtaError, match="robot 1 of cell .* cannot move"):
        Calibration.from_doc(doc).ratios(1.0, 1, (None, stuck))


@pytest.mark.parametrize("arena, message", [
    ({"floor": "ice"}, "arena.floor: 'ice' is not one of concrete, carpet, gravel, grass"),
    ({"surfaces": {"zones": [{"x": 60.0, "y": 5.0}]}},
     "arena.surfaces.zones[0]: expected a centre inside the arena"),
    ({"surfaces": {"zones": [{"surface": "gras"}]}}, "(did you mean 'grass'?)"),
    ({"surfaces": {"size_min": 9.0, "size_max": 3.0}}, "arena.surfaces.size_min: expected a value <="),
    ({"surfaces": {"density": 0.1, "kinds": []}}, "arena.surfaces.kinds: expected a non-empty list"),
    ({"surfaces": {"zones": [{"c_rr": 0.8}]}}, "arena.surfaces.zones[0].c_rr: expected a value <= 0.5"),
])
def test_surface_keys_are_validated(arena: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=re.escape(message)):
        config_from_dict({"arena": arena}, "s.yaml")


def test_battery_robots_start_each_episode_at_a_drawn_charge() -> None:
    from mrta.config import RobotProfile
    from mrta.scenario import episode_profiles

    cfg = config_from_dict({**DOC, "profiles": {**DOC["profiles"], "initial_soc": [0.5, 0.9]}})
    profs = (None, RobotProfile(1, "battery", 400.0), RobotProfile(2, "payload", 5.0),
             RobotProfile(0, "aged_battery", 0.5, soc=0.7))
    socs = [episode_profiles(cfg, profs, generator(0, "run", k))[1].soc for k in range(20)]
    assert all(0.5 <= s <= 0.9 for s in socs) and len(set(socs)) == 20
    one = episode_profiles(cfg, profs, generator(0, "run", 0))
    assert one[0] is None and one[2] == profs[2] and one[3] == profs[3]  # only unfixed batteries


def test_a_robot_that_fails_mid_calibration_has_no_true_factor() -> None:
    """A robot that stalls after finishing some legs (issue 19: weak_motor counted 1.142
    from 3 finished legs) is refused by name, profile and value, not counted as mild."""
    from mrta.config import RobotProfile
    from mrta.errors import MrtaError
    from mrta.experiment.calibration import Leg, summarize_robot
    from mrta.scenario import Calibration

    cfg = config_from_dict(DOC)
    weak = RobotProfile(1, "weak_motor", 0.03)
    legs = [Leg(5.0, 0.5, 10.0, 11.5, 12.0 * k) for k in range(3)]  # 3 legs at 1.15, then a stall
    entries = [summarize_robot(cfg, 0, None, legs), summarize_robot(cfg, 1, weak, legs, (3, "stall"))]
    assert entries[0]["ratio_mean"] == pytest.approx(1.15)
    assert entries[1]["ratio_mean"] is None and entries[1]["cannot_move"]
    assert entries[1]["failed"] == {"after_legs": 3, "reason": "stall"}
    doc = {"cells": [{"mu": 1.0, "n_poor": 1, "robots": entries}]}
    with pytest.raises(MrtaError, match=r"robot 1 of cell mu=1, n_poor=1 cannot move \(weak_motor "
                                        r"0.03\): .*stall after 3 legs"):
        Calibration.from_doc(doc).ratios(1.0, 1, (None, weak))
