"""Severity chosen by calibration: profiles.target_ratio, the target solver and its rule."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from mrta.config import ConfigError, config_from_dict, replace
from mrta.errors import MrtaError
from mrta.experiment import severity
from mrta.experiment.cells import cells
from mrta.experiment.protocol import cell_team
from mrta.experiment.stages import calibrate_stage, calibration_key, solve_team

DOC = {"name": "targets", "arena": {"size": 20.0}, "team": {"n_robots": 2},
       "tasks": {"per_robot": 2},
       "profiles": {"mode": "physical", "draw": ["wheel_radius"], "target_ratio": [1.5, 1.6],
                    "calibration": {"legs": 3, "leg_min": 1.0, "leg_max": 6.0, "bins": 1,
                                    "solve_legs": 2}},
       "experiment": {"mus": [1.0], "n_poor": [1], "runs": 1}}


class FakeSolver(severity.TargetSolver):
    """The solver on made-up ratio curves instead of physics (``curves[kind](value)``,
    +inf = cannot move)."""

    def __init__(self, cfg, top, curves):  # type: ignore[no-untyped-def]
        super().__init__(cfg, top)
        self.curves, self.own_scale = curves, 1.0

    def ratio(self, kind: str, value: float) -> float:
        key = (kind, float(value))
        self.seen.setdefault(key, self.curves[kind](value))
        return self.seen[key]

    def own_ratio(self, robot: int, kind: str, value: float) -> tuple[float, list]:
        self.own.setdefault((robot, kind, float(value)), (self.curves[kind](value) * self.own_scale, []))
        return self.own[(robot, kind, float(value))]


def graded(value: float) -> float:
    """weak_motor-like: 1.02 at 0.25 N m, rising as the torque limit falls, stalls below 0.02."""
    return math.inf if value < 0.02 else 1.02 + 0.05 / value - 0.2


def cliff(value: float) -> float:
    """payload-like: 1.02 at 0 kg, 1.3 at 12.5 kg, then cannot move at all."""
    return math.inf if value > 12.5 else 1.02 + 0.0224 * value


CURVES = {"weak_motor": graded, "payload": cliff}


def solver(top: float = 3.5) -> FakeSolver:
    return FakeSolver(config_from_dict(DOC), top, CURVES)


def test_the_solver_stays_in_the_movable_part_of_the_bracket() -> None:
    """A target the graded curve reaches before its stall is solved to 1 %, at a value
    that moves; on a curve that jumps from 1.3 to "cannot move" a target of 2 is not
    reachable (the bracket's sign change there is the stall edge, not a root)."""
    s = solver()
    found = s.solve("weak_motor", 2.5)
    assert found is not None and math.isfinite(graded(found["value"]))
    assert found["solve_ratio"] == pytest.approx(2.5, rel=severity.TARGET_TOL)
    assert found["bracket"][0] == 0.25 and graded(found["bracket"][1]) >= 2.5
    assert s.solve("payload", 2.0) is None
    edge, top = s.reach("payload")
    assert 12.0 < edge <= 12.5 and top == pytest.approx(1.02 + 0.0224 * edge)
    assert s.solve("payload", 1.2)["value"] == pytest.approx(8.04, rel=0.02)  # type: ignore[index]


def test_a_robot_gets_the_first_preferred_profile_that_reaches_its_target() -> None:
    cfg = config_from_dict({**DOC, "team": {"n_robots": 4},
                            "profiles": {**DOC["profiles"], "draw": ["payload", "weak_motor"],
                                         "target_ratio": [1.1, 3.0]},
                            "experiment": {"mus": [1.0], "n_poor": [2], "runs": 1}})
    s = FakeSolver(cfg, 3.0, CURVES)
    profiles, solved = solve_team(cfg, cells(cfg)[0], s)
    assert sorted(solved) == [i for i, p in enumerate(profiles) if p is not None]
    for i, rec in solved.items():
        prof = profiles[i]
        assert prof is not None and prof.profile == rec["solve"]["kind"]
        reach = s.reach(prof.profile)[1]
        assert reach >= rec["target_ratio"]
        assert CURVES[prof.profile](prof.value) == pytest.approx(rec["target_ratio"], rel=0.011)
        if rec["target_ratio"] > 1.3:  # payload cannot: weak_motor it is
            assert prof.profile == "weak_motor"


def test_the_value_is_solved_on_the_robots_own_legs() -> None:
    """The shared solve legs decide what a kind can reach; the value is solved on the
    robot's own legs, and a target those legs do not reach is not solved (the next kind
    is tried)."""
    s = solver()
    s.own_scale = 0.75  # own legs: 3/4 of the shared legs' ratio, stall where they stall
    found = s.solve("weak_motor", 2.2)  # the edge's 3.17 on the shared legs is 2.38 on its own
    assert found is not None and found["solve_ratio"] == pytest.approx(2.2, rel=severity.TARGET_TOL)
    s2 = solver(top=3.0)
    s2.own_scale = 0.5
    assert s2.solve("weak_motor", 2.9) is None


def test_a_target_no_profile_reaches_is_a_one_line_error() -> None:
    cfg = config_from_dict({**DOC, "profiles": {**DOC["profiles"], "draw": ["payload"],
                                                "target_ratio": [2.0, 2.5]}})
    with pytest.raises(MrtaError, match=r"profiles.target_ratio: robot \d of cell poor1 drew target "
                                        r"2\.\d+, which no profile .* \(largest ratios on the 2 solve legs: payload 1\.(29|30)\d\)"):
        solve_team(cfg, cells(cfg)[0], FakeSolver(cfg, 2.5, CURVES))


@pytest.mark.parametrize("change, message", [
    ({"target_ratio": [2.0, 1.5]}, "profiles.target_ratio: expected [lo, hi] with lo <= hi"),
    ({"target_ratio": [1.0, 2.0]}, "profiles.target_ratio: expected a value > 1, got 1.0"),
    ({"mode": "factor", "target_ratio": [1.5, 2.0]}, "target ratios need profiles.mode: physical"),
])
def test_target_ratio_is_validated(change: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        config_from_dict({**DOC, "profiles": {**DOC["profiles"], **change}})


def test_the_saved_calibration_is_keyed_by_targets_seed_and_config() -> None:
    cfg = config_from_dict(DOC)
    key = calibration_key(cfg)
    assert calibration_key(config_from_dict(DOC)) == key
    for other in (replace(cfg, **{"profiles.target_ratio": [1.5, 1.7]}), replace(cfg, seed=1),
                  replace(cfg, **{"profiles.calibration.solve_legs": 3}),
                  replace(cfg, **{"profiles.target_ratio": None})):
        assert calibration_key(other) != key


def test_the_saved_calibration_is_keyed_by_the_solver(monkeypatch: pytest.MonkeyPatch) -> None:
    cfg = config_from_dict(DOC)
    key = calibration_key(cfg)
    monkeypatch.setattr(severity, "TARGET_TOL", 0.03)
    assert calibration_key(cfg) != key


def test_the_saved_calibration_is_keyed_by_the_phase_fit(monkeypatch: pytest.MonkeyPatch) -> None:
    """A calibration.json of another phase-fit method (the unbounded one before) is not reused."""
    import mrta.experiment.stages as stages

    for cfg in (config_from_dict(DOC), replace(config_from_dict(DOC), **{"profiles.target_ratio": None})):
        key = calibration_key(cfg)
        monkeypatch.setattr(stages, "PHASE_FIT", ("lstsq", None))
        assert calibration_key(cfg) != key
        monkeypatch.undo()


def test_calibration_solves_the_target_and_the_team_is_built_from_it(tmp_path: Path) -> None:
    """In physics: calibration.json holds the target, the solved value and the achieved
    ratio on the full legs; the team's true factor is the achieved ratio; the same seed
    gives the same file, and the stage reuses it. (On ground truth the controller speeds a
    smaller wheel up to its wheel-speed limit: the plausible 0.03 m wheel reaches ~1.3.)"""
    cfg = config_from_dict({**DOC, "profiles": {**DOC["profiles"], "target_ratio": [1.2, 1.25]}})
    calibration = calibrate_stage(cfg, tmp_path / "a")
    doc = json.loads((tmp_path / "a" / "calibration.json").read_text())
    (robot,) = [e for e in doc["cells"][0]["robots"] if e["target_ratio"] is not None]
    assert 1.2 <= robot["target_ratio"] <= 1.25
    assert robot["solve"]["kind"] == "wheel_radius" and robot["profile"]["wheel_radius_m"] == robot["solve"]["value"]
    assert robot["solve"]["solve_ratio"] == pytest.approx(robot["target_ratio"], rel=severity.TARGET_TOL)
    assert 0.03 <= robot["solve"]["value"] < 0.05 and 1.1 < robot["ratio_mean"] < 1.4
    team = cell_team(cfg, cells(cfg)[0], calibration)
    assert team.true_factors[robot["robot"]] == robot["ratio_mean"]
    assert team.profiles[robot["robot"]].value == robot["solve"]["value"]  # type: ignore[union-attr]
    calibrate_stage(cfg, tmp_path / "b")
    assert (tmp_path / "b" / "calibration.json").read_text() == (tmp_path / "a" / "calibration.json").read_text()


def test_validate_says_the_profiles_are_solved_by_the_calibration(capsys: pytest.CaptureFixture[str],
                                                                 tmp_path: Path) -> None:
    import yaml

    from mrta.cli import main

    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(DOC))
    assert main(["validate", str(path)]) == 0
    assert "solved for a drawn target ratio by the calibration (poor)" in capsys.readouterr().out


def test_the_solver_keeps_a_wheel_radius_to_the_plausible_share_of_the_urdfs() -> None:
    """A smaller wheel always moves, slower the smaller it is (ratio ~ believed / true):
    the solver's bracket ends at 0.6 x the URDF's 0.05 m, so a target beyond that
    wheel's ratio is not reached, though a 0.017 m wheel would give it."""
    def smaller(value: float) -> float:
        return 1.02 * 0.05 / value

    s = FakeSolver(config_from_dict(DOC), 3.5, {"wheel_radius": smaller})
    assert severity.solve_limit("wheel_radius", s.cfg) == pytest.approx(0.03)
    edge, top = s.reach("wheel_radius")
    assert edge == pytest.approx(0.03) and top == pytest.approx(1.7)
    assert s.solve("wheel_radius", 3.0) is None
    found = s.solve("wheel_radius", 1.5)
    assert found is not None and found["value"] == pytest.approx(0.034, rel=severity.TARGET_TOL)


def test_the_sweep_marks_values_beyond_the_plausible_limit() -> None:
    doc = {"floors": ["concrete"], "target": 2.0, "grid": {"wheel_radius": [0.05, 0.02]},
           "limits": {"wheel_radius": 0.03},
           "ratios": {"concrete": {"wheel_radius": [{"ratio": 1.02}, {"ratio": 2.6}]}},
           "severity": {"wheel_radius": {"value": 0.025, "lo": 0.05, "hi": 0.02, "evaluations": [1, 2]}}}
    rows = severity.sweep_table(doc).splitlines()
    assert rows[2] == "| wheel_radius | 0.05 | 1.020 |"
    assert rows[3] == "| wheel_radius | 0.02 (beyond the plausible limit) | 2.600 |"
    assert "beyond the plausible limit 0.03: the target solver does not use it" in severity.severity_table(doc)
