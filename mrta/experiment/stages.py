"""The stages of an experiment, in order; each reads the artifacts of the ones before it.

1. **calibrate** (:func:`calibrate_stage`, physical profiles only): with
   ``profiles.target_ratio`` first solve every poor robot's profile value for its drawn
   target (:func:`solve_team`), then drive every robot of every cell's team over seeded
   legs in physics; artifact ``calibration.json`` (:class:`~mrta.scenario.Calibration`).
   Reused from the results folder when it was made for the same config
   (:func:`calibration_key`: seed, world, robot, profiles with their targets, and the
   target solver's brackets and tolerances).
2. **teams** (:func:`team_stage`): every cell's fixed team, drawn from the seed, its
   physical robots' true factors read from the calibration (never computed here).
3. **learn** (:func:`mrta.experiment.runner.learn_stage`): the learning phase per cell;
   artifacts ``learned_factors.json`` and ``learning_trace.csv``.
4. **evaluate** (:func:`mrta.experiment.runner.evaluate_stage`): every (cell, strategy,
   run); artifact ``runs.jsonl``.
5. **report** (:func:`mrta.experiment.runner.report_stage`): ``runs.csv`` and
   ``summary.json`` from the stored runs.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from pathlib import Path
from typing import Any

from mrta.config import Config, RobotProfile, calibration_leg_max, replace
from mrta.errors import MrtaError
from mrta.experiment import severity
from mrta.experiment.calibration import (
    PHASE_FIT,
    calibration_fingerprint,
    drive_legs,
    summarize_robot,
    write_calibration,
)
from mrta.experiment.cells import Cell, cells
from mrta.experiment.folder import prepare_out_dir
from mrta.experiment.protocol import cell_team
from mrta.rng import generator
from mrta.scenario import Calibration, Team, draw_poor, draw_profiles_of

log = logging.getLogger(__name__)

CALIBRATION_FILE = "calibration.json"


def load_calibration(cfg: Config, path: Path) -> Calibration:
    """Read a calibration.json made for ``cfg``; :class:`MrtaError` naming ``path`` when it
    is missing, not a calibration, or made for another config."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise MrtaError(f"{path}: calibration file not found") from None
    except (OSError, ValueError) as exc:
        raise MrtaError(f"{path}: not a calibration file ({exc.__class__.__name__})") from None
    stamp = doc.get("fingerprint") if isinstance(doc, dict) else None
    if stamp != calibration_key(cfg):
        raise MrtaError(f"{path}: calibrated for another config (seed, arena, robot, "
                        "tasks.dwell, physics or profiles differ); calibrate this one again")
    return Calibration.from_doc(doc, str(path))


def calibration_key(cfg: Config) -> str:
    """What a saved calibration.json must match: the config's
    :func:`~mrta.experiment.calibration.calibration_fingerprint`, how the phase fit is made
    (:data:`~mrta.experiment.calibration.PHASE_FIT`: files of the unbounded fit are not
    reused) and, with ``profiles.target_ratio``, the target solver's brackets and tolerances."""
    base = hashlib.sha256(json.dumps([calibration_fingerprint(cfg), PHASE_FIT]).encode()).hexdigest()
    if cfg.profiles.target_ratio is None:
        return base
    solver = json.dumps([base, severity.NOMINAL_VALUE, severity.FALLING_LIMIT, severity.TARGET_TOL,
                         severity.EDGE_TOL, severity.EDGE_STEPS,
                         {k: severity.solve_limit(k, cfg) for k in cfg.profiles.draw if k in severity.NOMINAL_VALUE}])
    return hashlib.sha256(solver.encode()).hexdigest()


def solve_team(cfg: Config, cell: Cell, solver: severity.TargetSolver | None
               ) -> tuple[tuple[RobotProfile | None, ...], dict[int, dict[str, Any]]]:
    """The team of ``cell`` with its drawn profiles; with ``profiles.target_ratio`` each poor
    robot's profile is the first of its preferred kinds (:func:`~mrta.scenario.draw_poor`)
    whose movable bracket reaches its target, its value solved by ``solver``; returns the
    profiles and per solved robot its target and solve record (with its ``legs``: the
    solver's evaluation at the solved value is the robot's calibration). :class:`MrtaError`
    (one line naming the target and the kinds' largest ratios) when no kind reaches it."""
    draws = draw_poor(cfg, cell.n_poor, generator(cfg.seed, "team", cell.mu, cell.n_poor))
    profiles = list(draw_profiles_of(cfg, draws))
    solved: dict[int, dict[str, Any]] = {}
    for d in draws:
        if d.target is None:
            continue
        assert solver is not None
        started = time.perf_counter()
        passed: list[str] = []  # preferred kinds that do not reach the target
        found = None
        for kind in d.kinds:
            found = solver.solve(kind, d.target, d.robot)
            if found is not None:
                break
            passed.append(kind)
        if found is None:
            raise MrtaError(f"profiles.target_ratio: robot {d.robot} of cell {cell.label} drew target "
                            f"{d.target:.3f}, which no profile it may get reaches in its physical "
                            f"range (largest ratios on the {solver.legs} solve legs: "
                            f"{solver.maxima(d.kinds)}); a lower target_ratio or other profiles.draw")
        prof = profiles[d.robot]
        assert prof is not None
        profiles[d.robot] = replace(prof, profile=found["kind"], value=found["value"])
        solved[d.robot] = {"target_ratio": d.target, "solve": {**found, "kinds_not_reaching": passed}}
        log.info("calibrate %s robot %d: target %.3f -> %s %.5g (ratio %.3f on its %d calibration legs, "
                 "%d evaluations on them, %.0f s)", cell.label, d.robot, d.target, found["kind"],
                 found["value"], found["solve_ratio"], len(found["legs"]), found["evaluations"],
                 time.perf_counter() - started)
    return tuple(profiles), solved


def cell_entries(cfg: Config, profiles: tuple[RobotProfile | None, ...],
                 solved: dict[int, dict[str, Any]]) -> list[dict[str, Any]]:
    """calibration.json entries of a team: the solved robots from their solver evaluation
    (alone on their own legs), the others driven together in one world."""
    others = [i for i in range(len(profiles)) if i not in solved]
    failures: dict[int, tuple[int, str]] = {}
    legs = drive_legs(cfg, [profiles[i] for i in others], failures, leg_sets=others) if others else []
    entries: dict[int, dict[str, Any]] = {
        i: {**summarize_robot(cfg, i, profiles[i], legs[j], failures.get(j)),
            "target_ratio": None, "solve": None} for j, i in enumerate(others)}
    for i, rec in solved.items():
        solve = {k: v for k, v in rec["solve"].items() if k != "legs"}
        entries[i] = {**summarize_robot(cfg, i, profiles[i], rec["solve"]["legs"]),
                      "target_ratio": rec["target_ratio"], "solve": solve, "calibrated": "alone"}
    return [entries[i] for i in range(len(profiles))]


def run_calibration(cfg: Config, out: Path | None = None) -> dict[str, Any]:
    """Calibrate the team of every cell of ``cfg`` (``profiles.mode: physical``) in physics,
    solving the target ratios first (:func:`solve_team`); write ``calibration.json`` into
    ``out`` (when given) and return its content. Each robot's entry holds its
    ``target_ratio`` and ``solve`` record (null without targets) and, as ``ratio_mean``,
    the ratio achieved on all its calibration legs."""
    if cfg.profiles.mode != "physical":
        raise MrtaError("profiles.mode: expected 'physical' for 'mrta calibrate' (factor "
                        "robots are slow by construction: their ratio is f_i)")
    if out is not None:
        prepare_out_dir(out)
    cal, targets = cfg.profiles.calibration, cfg.profiles.target_ratio
    doc: dict[str, Any] = {
        "name": cfg.name, "seed": cfg.seed, "fingerprint": calibration_key(cfg),
        "legs": {"per_robot": cal.legs, "leg_min_m": cal.leg_min,
                 "leg_max_m": calibration_leg_max(cfg),
                 "turn_max_rad": cal.turn_max, "dwell_s": cfg.tasks.dwell,
                 "length": "uniform", "turn": "uniform"},
        "target_ratio": targets, "cells": []}
    solver = severity.TargetSolver(cfg, targets[1]) if targets is not None else None
    for cell in cells(cfg):
        profiles, solved = solve_team(cfg, cell, solver)
        entries = cell_entries(cfg, profiles, solved)
        doc["cells"].append({"mu": cell.mu, "n_poor": cell.n_poor,
                             "poor": [i for i, p in enumerate(profiles) if p is not None],
                             "robots": entries})
        log.info("calibrated %s: %s", cell.label,
                 ", ".join(f"{e['robot']}:{e['profile']['profile']}="
                           f"{'cannot move' if e['cannot_move'] else format(e['ratio_mean'], '.3f')}"
                           for e in entries))
    if solver is not None:
        doc["solver"] = {"solve_legs": solver.legs, "target_tol": severity.TARGET_TOL,
                         "reach": {k: {"value": v, "ratio": r} for k, (v, r) in solver.reaches.items()},
                         "evaluations_on_solve_legs": len(solver.seen),
                         "evaluations_on_own_legs": len(solver.own)}
    if out is not None:
        write_calibration(out, doc)
    return doc


def calibrate_stage(cfg: Config, out: Path | None = None, given: Path | None = None) -> Calibration | None:
    """The calibrate stage: None for factor teams (nothing to calibrate). With physical
    profiles the calibration ``given`` (a calibration.json path), else ``out``'s
    calibration.json when it was made for ``cfg``, else a new one computed in physics
    (said so on the log) and written into ``out`` (when given)."""
    if cfg.profiles.mode != "physical":
        return None
    if given is not None:
        log.info("calibrate: reading %s", given)
        return load_calibration(cfg, given)
    saved = out / CALIBRATION_FILE if out is not None else None
    if saved is not None and saved.exists():
        try:
            calibration = load_calibration(cfg, saved)
        except MrtaError as exc:
            log.info("calibrate: not reusing %s (%s)", saved, exc)
        else:
            log.info("calibrate: reusing %s", saved)
            return calibration
    n = len(cells(cfg))
    log.info("calibrate: driving every robot of %d cell%s over %d legs in physics "
             "(profiles.mode: physical)%s", n, "s" * (n != 1), cfg.profiles.calibration.legs,
             f"; writing {saved}" if saved is not None else "")
    doc = run_calibration(cfg, out)
    return Calibration.from_doc(doc, str(saved) if saved is not None else "calibration")


def team_stage(cfg: Config, calibration: Calibration | None) -> dict[Cell, Team]:
    """Every cell's fixed team (physical robots' true factors from ``calibration``)."""
    return {c: cell_team(cfg, c, calibration) for c in cells(cfg)}


def single_cell_team(cfg: Config, cell: Cell, calibration: Calibration | None = None) -> Team:
    """One cell's team for a one-cell tool (``mrta episode``, bench, drift): physical
    robots read ``calibration`` or, without one, this cell is calibrated here as an explicit
    calibrate stage (said so on the log; nothing written)."""
    if calibration is None and cfg.profiles.mode == "physical":
        one = replace(cfg, **{"experiment.mus": [cell.mu], "experiment.n_poor": [cell.n_poor]})
        calibration = calibrate_stage(one)
    return cell_team(cfg, cell, calibration)
