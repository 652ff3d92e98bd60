"""The validation's variants (learner x model x place), its per-cause verdict, the
non-negative phase fit and the projection of a many-variant validation."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from mrta.cli import main
from mrta.config import Config, RobotProfile, config_from_dict, load_config, replace
from mrta.experiment.calibration import PHASE_FLOOR, Leg, phase_fit
from mrta.experiment.projection import LEARN, LEARN_KINEMATIC, _project_validation, schedule
from mrta.experiment.variants import cause_table, leg_errors, oracle_of, variant_list
from mrta.records import CompletionRecord, EpisodeResult
from mrta.rng import generator
from mrta.scenario import Team, make_scenario

TINY = Path(__file__).resolve().parents[1] / "fixtures" / "tiny.yaml"
MANY = {"experiment": {"strategies": ["naive", "policy_learner", "known_state"],
                       "learners": ["pgrl", "running_mean"], "models": ["scalar", "phases"]}}


def test_variants_cross_learners_models_and_places() -> None:
    cfg = config_from_dict(MANY, "x.yaml")
    names = [v.name for v in variant_list(cfg)]
    assert names == ["naive", "pgrl+scalar@kinematic", "pgrl+scalar@physics", "pgrl+phases@kinematic",
                     "pgrl+phases@physics", "running_mean+scalar@kinematic", "running_mean+scalar@physics",
                     "running_mean+phases@kinematic", "running_mean+phases@physics", "known_state",
                     "known_state+phases"]
    by = {v.name: v for v in variant_list(cfg)}
    # each learner variant is measured against the oracle of its own family
    assert oracle_of(by["pgrl+phases@physics"], names) == "known_state+phases"
    assert oracle_of(by["running_mean+scalar@kinematic"], names) == "known_state"
    run = by["running_mean+phases@physics"].eval_config(cfg)
    assert (run.backend, run.learning.learner, run.learning.model) == ("physics", "running_mean", "phases")
    # without the lists: the first validation's names, the config's learner and model
    legacy = [v.name for v in variant_list(Config())]
    assert "policy_learner@kinematic" in legacy and "known_state+phases" not in legacy
    with pytest.raises(Exception, match="experiment.models"):
        config_from_dict({"experiment": {"models": ["vector"]}}, "x.yaml")


def _team() -> Team:
    """Robot 0 weak_motor (true time: 1 x drive + 6 x turn, which its scalar 1.8 prices
    badly), robot 1 nominal (true time = nominal)."""
    profiles = (RobotProfile(0, "weak_motor", 0.03), None)
    return Team(np.array([1.8, 1.0]), (0,), profiles,
                phases=np.array([[1.0, 6.0, 1.0], [1.0, 1.0, 1.0]]) / np.array([[1.8], [1.0]]))


def _result(rng: np.random.Generator, legs: int = 6) -> EpisodeResult:
    recs = []
    for _ in range(legs):
        for robot, g in ((0, (1.0, 6.0, 1.0)), (1, (1.0, 1.0, 1.0))):
            c = (float(rng.uniform(2, 20)), float(rng.uniform(0, 3)), 1.0)
            rec = CompletionRecord(0.0, robot, 0, robot, 1.0, 1.0, 1.0, 1.0)
            rec.leg_nominal = sum(c)
            rec.leg_actual = float(np.dot(g, c)) * float(rng.normal(1.0, 0.02))
            rec.leg_components = c
            recs.append(rec)
    return EpisodeResult("known_state", "physics", 0.0, 0.0, 0.0, 0, 0, 0, 0, 0, 0, 0.0, [], [], [],
                         completions=recs)


def test_the_cause_table_says_where_a_scalar_falls_short() -> None:
    team, rng = _team(), np.random.default_rng(4)
    rows = [{"strategy": "known_state+phases", "run": k, **leg_errors(_result(rng), team)} for k in range(12)]
    causes = {e["cause"]: e for e in cause_table(rows, team, seed=1)}
    weak = causes["weak_motor"]
    assert weak["robots"] == [0] and weak["runs"] == 12 and weak["legs"] == 72
    # the phase model is the truth up to 2 % noise; the scalar 1.8 misprices the turns
    assert weak["rms_phases_s"] < 0.2 * weak["rms_scalar_s"] < weak["rms_naive_s"]
    lo, hi = weak["share_ci95"]
    assert 0.0 < lo <= weak["share"] <= hi < 0.9
    assert weak["scalar_suffices"] == "no"
    # the nominal robot: neither model gains anything over its (exact) nominal estimate
    assert causes["nominal"]["scalar_suffices"].startswith("n/a")
    # a robot whose truth is a scalar: the scalar recovers all of the phase model's gain
    scalar_team = Team(np.array([1.8, 1.0]), (0,), team.profiles, phases=np.ones((2, 3)))
    rows = []
    for k in range(12):
        res = _result(rng)
        for rec in res.completions:
            if rec.robot == 0:
                rec.leg_actual = 1.8 * rec.leg_nominal * float(rng.normal(1.0, 0.02))
        rows.append({"strategy": "known_state+phases", "run": k, **leg_errors(res, scalar_team)})
    weak = {e["cause"]: e for e in cause_table(rows, scalar_team, seed=1)}["weak_motor"]
    assert weak["share"] == pytest.approx(1.0, abs=1e-9) and weak["scalar_suffices"] == "yes"


def test_episodes_without_phase_components_give_no_leg_errors() -> None:
    res = _result(np.random.default_rng(0))
    for rec in res.completions:
        rec.leg_components = None
    assert leg_errors(res, _team()) == {}
    # a validation without phase pricing has no legs to judge: said so, not "no better"
    causes = cause_table([{"strategy": "naive", "run": 0}], _team())
    assert {e["scalar_suffices"] for e in causes} == {"n/a (no legs with phase components)"}


def test_the_phase_fit_prices_no_phase_faster_than_nominal() -> None:
    """Legs whose turn share moves against their ratio: an unconstrained least-squares
    fit prices turning at a negative factor; the calibrated phase model at no less than
    nominal (PHASE_FLOOR)."""
    cfg = Config()
    rng = np.random.default_rng(2)
    legs = []
    for _ in range(24):
        d, t = float(rng.uniform(5, 25)), float(rng.uniform(0.0, 3.0))
        nominal = d + t + cfg.tasks.dwell
        actual = 2.0 * d + 0.2 * t + 1.0 * cfg.tasks.dwell - 0.6 * t * (1 + rng.normal(0, 0.05))
        legs.append(Leg(d * cfg.robot.speed, t * cfg.robot.turn_rate, nominal, actual, 0.0))
    u = np.array([[leg.nominal - leg.turn / cfg.robot.turn_rate - cfg.tasks.dwell,
                   leg.turn / cfg.robot.turn_rate, cfg.tasks.dwell] for leg in legs])
    u /= u.sum(axis=1, keepdims=True)
    free = np.linalg.lstsq(u, [leg.ratio for leg in legs], rcond=None)[0]
    assert free.min() < 0  # the data would need a negative turn factor
    g = phase_fit(cfg, legs)
    assert g is not None and min(g) == pytest.approx(PHASE_FLOOR) and g[0] > 1.5


def test_kinematic_runs_a_physical_team_on_its_calibrated_model_of_the_family() -> None:
    cfg = replace(load_config(TINY), **{"profiles.mode": "physical"})
    team = Team(np.array([2.0, 1.0, 1.0]), (0,), (RobotProfile(0, "weak_motor", 0.03), None, None),
                phases=np.array([[1.5, 0.5, 0.4], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]))
    rng = lambda: generator(cfg.seed, "run", 2.0, 1, 0)  # noqa: E731
    assert make_scenario(cfg, team, rng()).phases is None
    phases = make_scenario(replace(cfg, **{"learning.model": "phases"}), team, rng()).phases
    assert phases is not None and np.array_equal(phases, team.phases)


def test_a_many_variant_validation_learns_and_evaluates_each(tmp_path: Path) -> None:
    doc = yaml.safe_load(TINY.read_text())
    doc.update(backend="physics", team={"n_robots": 3}, tasks={"per_robot": 2},
               learning={"learning_auctions": 6})
    doc["experiment"].update(MANY["experiment"], runs=2, workers=2)
    path = tmp_path / "v.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    out = tmp_path / "out"
    assert main(["-q", "validate-physics", str(path), "--out", str(out)]) == 0
    v = json.loads((out / "validation.json").read_text())
    (cell,) = v["cells"]
    names = [x.name for x in variant_list(load_config(path))]
    assert set(cell["scores"]) == set(names) and all(s["runs"] == 2 for s in cell["scores"].values())
    assert {g["oracle"] for g in cell["oracle_gain"].values()} == {"known_state", "known_state+phases"}
    assert len(cell["oracle_gain"]) == 8
    learned = json.loads((out / "learned_factors.json").read_text())["cells"]
    assert sorted((d["backend"], d["learner"], d.get("model", "scalar")) for d in learned) == sorted(
        (b, lr, m) for b in ("kinematic", "physics") for lr in ("pgrl", "running_mean")
        for m in ("scalar", "phases"))
    # the phase learners' policies carry 3 factors per robot
    assert all(len(p) == 3 for d in learned if d.get("model") == "phases" for p in d["policy"])
    rows = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    priced = {r["strategy"] for r in rows if r.get("leg_err_n")}
    assert "known_state+phases" in priced and "naive" not in priced
    assert "leg_err_n" not in (out / "runs.csv").read_text()
    # learned factors of other learners are refused before anything runs
    doc["experiment"]["learners"] = ["pgrl"]
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    (tmp_path / "out2").mkdir()
    (tmp_path / "out2" / "learned_factors.json").write_text((out / "learned_factors.json").read_text())
    assert main(["-q", "validate-physics", str(path), "--out", str(tmp_path / "out2")]) == 2
    assert not (tmp_path / "out2" / "runs.jsonl").exists() or not (tmp_path / "out2" / "runs.jsonl").read_text()


def test_the_projection_counts_every_learning_phase_and_variant() -> None:
    cfg = replace(config_from_dict(MANY, "x.yaml"), backend="physics",
                  **{"experiment.mus": [2.0], "experiment.n_poor": [1]})
    cell = (2.0, 1)
    per = cfg.learning.learning_auctions
    per_job = {(cell, LEARN): [{"wall_s": 10.0, "cpu_s": 10.0, "tasks": per}],
               (cell, LEARN_KINEMATIC): [{"wall_s": 1.0, "cpu_s": 1.0, "tasks": per}],
               (cell, "naive"): [{"wall_s": 2.0, "cpu_s": 2.0}],
               (cell, "policy_learner"): [{"wall_s": 3.0, "cpu_s": 3.0}],
               (cell, "known_state"): [{"wall_s": 5.0, "cpu_s": 5.0}]}
    v = _project_validation(cfg, per_job, runs=4, workers=1, calibration_s=7.0)
    # 4 learning phases per backend; naive, 2 oracles and 8 learner variants x 4 runs
    expect = 7.0 + 4 * (10.0 + 1.0) + 4 * (2.0 + 2 * 5.0 + 8 * 3.0)
    assert v["learning_phases"] == 8 and len(v["variants"]) == 11
    assert v["projected_wall_s"] == pytest.approx(expect)
    assert v["core_hours"] * 3600 == pytest.approx(expect)
    assert math.isfinite(v["projected_wall_s_cpu"])
    # on 2 workers: the learning phases (physics first) with the runs that need no learned
    # factors, then the learner variants, each batch list-scheduled in the validation's order
    per_job[(cell, "naive")] = [{"wall_s": 7.0, "cpu_s": 7.0}]
    per_job[(cell, "known_state")] = [{"wall_s": 20.0, "cpu_s": 20.0}]
    two = _project_validation(cfg, per_job, runs=1, workers=2, calibration_s=0.0)
    first = [10.0] * 4 + [1.0] * 4 + [7.0, 20.0, 20.0]
    assert two["projected_wall_s"] == pytest.approx(schedule(first, 2) + schedule([3.0] * 8, 2))
    assert two["projected_wall_s"] != pytest.approx(schedule(first + [3.0] * 8, 2))


def test_fig4a_panels_keep_each_learner_and_model_apart(tmp_path: Path) -> None:
    from mrta.reports import learning_panels

    trace = tmp_path / "learning_trace.csv"
    rows = ["backend,learner,model,mu,n_poor,robot,evaluation,theta,true_factor"]
    for learner, model, theta in (("pgrl", "scalar", 1.5), ("running_mean", "phases", 3.0)):
        rows += [f"physics,{learner},{model},1.0,4,0,{e},{theta},3.2" for e in (1, 2)]
    trace.write_text("\n".join(rows) + "\n")
    panels = learning_panels(trace)
    assert [title for title, _ in panels] == ["mu=1, 4 poor, learned on physics (pgrl + scalar)",
                                              "mu=1, 4 poor, learned on physics (running_mean + phases)"]
    assert [traces[0][2] for _, traces in panels] == [[1.5, 1.5], [3.0, 3.0]]
