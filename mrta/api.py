"""The Python API of mrta: what a notebook or a script needs, and what the CLI calls.

    import mrta

    cfg = mrta.load_config("experiments/fig5.yaml", ["experiment.runs=5", "learning.learner=ewma"])
    result = mrta.run_experiment(cfg, "results/demo")   # the folder `mrta run` writes
    result.summary["paired"]                            # learner vs naive, paired 95 % CI
    episode = mrta.run_episode(cfg, mu=2.0, n_poor=3, strategy="naive")
    episode.records[0].ratio                            # actual / bid of the first completion

Every function validates its input as the command line does and raises
:class:`~mrta.errors.MrtaError` (a :class:`~mrta.config.ConfigError` for config keys) with a
one-line message naming the file, the key and what is expected.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from mrta.config import Config, config_from_dict, config_to_dict, parse_value
from mrta.config import load_config as _read_config
from mrta.errors import MrtaError
from mrta.experiment.store import RunStore, run_key

if TYPE_CHECKING:  # types only: the engine (numpy, scipy, shapely) loads on first use
    from mrta.experiment.protocol import LearnedFactors, Team
    from mrta.records import CompletionRecord, EpisodeResult

Override = str | tuple[str, Any]
"""``"key.path=VALUE"`` (VALUE read as YAML, like ``--set``) or ``(key.path, value)``."""


def load_config(path: str | Path, overrides: Iterable[Override] | Mapping[str, Any] = ()) -> Config:
    """Read a YAML config file and apply ``overrides`` (:func:`override`), validated like
    the file itself."""
    cfg = override(_read_config(path), overrides, str(path))
    check_robots(cfg, str(path))
    return cfg


def check_robots(cfg: Config, source: str = "<config>") -> None:
    """Every URDF of ``cfg`` exists (:class:`~mrta.config.ConfigError` naming ``source`` and
    the key otherwise), physical ``wheel_radius`` profiles are plausible for it
    (:func:`~mrta.robots.check_profile_values`) and, on the physics backend or for a mixed
    team, it is a supported differential-drive robot (the one-line
    :class:`~mrta.motion.physics.urdf_model.RobotModelError` naming the joint or link)."""
    from mrta.robots import check_profile_values, check_urdfs

    check_urdfs(cfg, source)
    check_profile_values(cfg, source)
    if cfg.backend == "physics" or cfg.team.robots:
        robot_models(cfg, source)


def robot_models(cfg: Config, source: str = "<config>") -> list[tuple[str, Any]]:
    """(group label, derived :class:`~mrta.motion.physics.urdf_model.NominalModel`) of each
    robot type of ``cfg`` (one per group of a mixed team), errors prefixed by ``source``."""
    from mrta.motion.physics import urdf_model  # lazy: keeps pybullet out of start-up
    from mrta.robots import resolve_urdf, team_specs

    out: list[tuple[str, Any]] = []
    seen = set()
    for spec in team_specs(cfg):
        key = (spec.urdf, spec.wheels, spec.motion.speed)
        if str(key) in seen:
            continue
        seen.add(str(key))
        try:
            model = urdf_model.derive(resolve_urdf(spec.urdf), spec.wheels, spec.motion.speed)
        except urdf_model.RobotModelError as exc:
            raise urdf_model.RobotModelError(f"{source}: {exc}") from None
        out.append((f"group {spec.group}" if cfg.team.robots else "robot", model))
    return out


def override(cfg: Config, overrides: Iterable[Override] | Mapping[str, Any],
             source: str = "<config>") -> Config:
    """``cfg`` with ``overrides`` applied in order (``"learning.learner=ewma"`` strings, or
    (key, value) pairs, or a mapping of key paths to values); the result is validated like
    a config file (errors name ``source`` "(with --set)")."""
    items = list(overrides.items()) if isinstance(overrides, Mapping) else list(overrides)
    if not items:
        return cfg
    data = config_to_dict(cfg)
    for item in items:
        key, value = _split(item)
        node = data
        parts = key.split(".")
        for part in parts[:-1]:
            nxt = node.get(part) if isinstance(node, dict) else None
            if not isinstance(nxt, dict):
                raise MrtaError(f"--set: {key}: {part!r} is not a section of the config")
            node = nxt
        node[parts[-1]] = value
    return config_from_dict(data, f"{source} (with --set)")


def _split(item: Override) -> tuple[str, Any]:
    if not isinstance(item, str):
        key, value = item
        if not isinstance(key, str) or not key.strip():
            raise MrtaError(f"--set: expected a key path, got {key!r}")
        return key.strip(), value
    key, sep, text = item.partition("=")
    if not sep or not key.strip():
        raise MrtaError(f"--set: expected KEY=VALUE (e.g. learning.learner=ewma), got {item!r}")

    try:
        return key.strip(), parse_value(text)
    except yaml.YAMLError:
        raise MrtaError(f"--set {key}: the value is not valid YAML: {text!r}") from None


def default_out(cfg: Config) -> Path:
    """Default results folder of ``run``: ``results/<config name>/<backend>/`` (a physics
    sweep of a config never collides with its kinematic one)."""
    return Path("results") / cfg.name / cfg.backend


@dataclass
class ExperimentResult:
    """What :func:`run_experiment` wrote into ``out``: ``summary`` (summary.json: groups,
    paired learner-vs-naive differences, factors), ``runs`` (runs.csv's rows: one dict per
    evaluation run, sorted), ``learned`` (learned_factors.json's cells) and ``figures``."""

    out: Path
    summary: dict[str, Any]
    runs: list[dict[str, Any]]
    learned: list[dict[str, Any]]
    figures: list[Path] = field(default_factory=list)
    recordings: list[Path] = field(default_factory=list)

    @property
    def nan_runs(self) -> int:
        """Runs whose score is NaN (nobody was ever busy: the run has no cost to divide by)."""
        return sum(1 for r in self.runs if not math.isfinite(float(r["score"])))


def run_experiment(cfg: Config, out: str | Path | None = None, *, workers: int | None = None,
                   executor: str = "local", address: str | None = None, progress: bool = False,
                   figures: bool = True, calibration: str | Path | None = None,
                   record_runs: int = 0, recordings: str | Path | None = None,
                   record_summary: str | Path | None = None) -> ExperimentResult:
    """Run (or resume) the whole experiment of ``cfg`` into ``out`` (default
    :func:`default_out`), exactly as ``mrta run``: stages calibrate (physical profiles;
    ``calibration`` a calibration.json to use), learn, evaluate, report; then the figures,
    ``record_runs`` recorded runs of each cell and strategy (into ``recordings``) and a
    sweep recording at ``record_summary`` (.rrd)."""
    from mrta.experiment.runner import (
        run_experiment as run,
    )  # lazy: help(mrta) loads no numpy, scipy, shapely
    from mrta.reports import write_figures  # lazy: help(mrta) loads no numpy, scipy, shapely

    if record_runs < 0:
        raise MrtaError(f"--record-runs: expected an integer >= 0, got {record_runs}")
    if record_summary is not None:
        check_writable_file("--record-summary", Path(record_summary))
    folder = Path(out) if out is not None else default_out(cfg)
    summary = run(cfg, folder, workers=workers, executor=executor, address=address, progress=progress,
                  calibration=Path(calibration) if calibration is not None else None)
    result = ExperimentResult(folder, summary, _plain_rows(RunStore(folder).load().values()),
                              json.loads((folder / "learned_factors.json").read_text(encoding="utf-8"))["cells"])
    if figures:
        result.figures = write_figures(cfg, folder, summary)
    if record_runs:
        from mrta.reports import record_runs as record  # lazy: help(mrta) loads no numpy, scipy, shapely

        result.recordings = record(cfg, folder, record_runs, Path(recordings) if recordings else None)
    if record_summary is not None:
        from mrta.recording import record_summary as record_sweep  # lazy: help(mrta) loads no rerun

        result.recordings.append(record_sweep(cfg, folder, Path(record_summary)))
    return result


def validate_physics(cfg: Config, out: str | Path | None = None, *, workers: int | None = None,
                     executor: str = "local", address: str | None = None,
                     figures: bool = True, calibration: str | Path | None = None) -> dict[str, Any]:
    """Learn on kinematic and on physics, evaluate on physics (``mrta validate-physics``)
    into ``out`` (default ``results/<config name>/``; ``calibration``: a calibration.json
    to use instead of calibrating); returns validation.json's content (per cell: learned
    factors against measured ratios, scores per variant, oracle gains, causes)."""
    from mrta.experiment.runner import load_results  # lazy: help(mrta) loads no numpy, scipy, shapely
    from mrta.experiment.validation import run_validation  # lazy: help(mrta) loads no numpy, scipy, shapely
    from mrta.reports import write_figures  # lazy: help(mrta) loads no numpy, scipy, shapely

    folder = Path(out) if out is not None else Path("results") / cfg.name
    doc = run_validation(cfg, folder, workers=workers, executor=executor, address=address,
                         calibration=Path(calibration) if calibration is not None else None)
    if figures:
        _, summary = load_results(folder)
        write_figures(cfg, folder, summary)
    return doc


def _plain_rows(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:

    return [{k: v for k, v in r.items() if not k.startswith("ratio_")} for r in sorted(rows, key=run_key)]


def check_writable_file(flag: str, path: Path) -> None:
    """Refuse, before any work, an output file that cannot be written: a directory, below a
    file, or in a folder (the nearest existing one) without write permission."""

    if path.is_dir():
        raise MrtaError(f"{flag} {path}: is a directory, expected a file path")
    parent = path.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise MrtaError(f"{flag} {path}: {parent} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise MrtaError(f"{flag} {path}: folder {parent} is not writable")


@dataclass
class Episode:
    """One evaluation run (:func:`run_episode`): ``result`` (score, costs, per-robot
    lists), ``records`` (one per completed task: actual time, bids, ratio), ``team`` (who
    is poor, true factors), ``learned`` (the factors its learner started from), ``doc``
    (what ``mrta episode`` prints) and ``recording`` (the .rrd path, when recorded)."""

    result: EpisodeResult
    team: Team
    learned: LearnedFactors
    doc: dict[str, Any]
    recording: Path | None = None

    @property
    def records(self) -> list[CompletionRecord]:
        return self.result.completions


def run_episode(cfg: Config, mu: float | None, n_poor: int, strategy: str, run: int = 0, *,
                learned: str | Path | None = None, learn_backend: str | None = None,
                record: str | Path | None = None, calibration: str | Path | None = None,
                spawn: int | None = None, connect: str | None = None) -> Episode:
    """Evaluation run ``run`` of cell (``mu``, ``n_poor``) with ``strategy``, as
    ``mrta episode`` (``mu`` None with physical profiles, where it means nothing). ``policy_learner`` starts from ``learned`` (a learned_factors.json)
    or from a learning phase on ``learn_backend`` (default the config's); ``record`` saves a
    Rerun recording (.rrd), ``spawn`` / ``connect`` stream it to a viewer; ``calibration``
    (physical profiles): a calibration.json, else the cell is calibrated first."""
    from mrta.reports import episode_doc, episode_run  # lazy: help(mrta) loads no numpy, scipy, shapely

    cal = None
    if calibration is not None and cfg.profiles.mode == "physical":
        from mrta.experiment.stages import load_calibration  # lazy: help(mrta) loads no numpy, scipy, shapely

        cal = load_calibration(cfg, Path(calibration))
    path = Path(record) if record is not None else None
    team, start, res = episode_run(cfg, mu, n_poor, strategy, run=run,
                                   learned_path=Path(learned) if learned is not None else None,
                                   learn_backend=learn_backend, record=path, spawn=spawn,
                                   connect=connect, calibration=cal)
    return Episode(res, team, start, episode_doc(cfg, mu, n_poor, strategy, run, team, start, res), path)


def calibrate(cfg: Config, out: str | Path | None = None, figure: bool = True) -> dict[str, Any]:
    """Drive every robot of every cell's physical team over the calibration legs in physics
    (``profiles.mode: physical``), as ``mrta calibrate``; with ``out``, write
    calibration.json (and calibration.png when ``figure``) there. Returns the calibration."""
    from mrta.experiment.stages import run_calibration  # lazy: help(mrta) loads no numpy, scipy, shapely

    folder = Path(out) if out is not None else None
    doc = run_calibration(cfg, folder)
    if folder is not None and figure:
        from mrta.plots import plot_calibration  # lazy: help(mrta) loads no matplotlib, numpy

        plot_calibration(doc, folder / "calibration.png")
    return doc


def validate(cfg: Config) -> dict[str, Any]:
    """Build what ``cfg`` describes without running it (the world, the first cell's team,
    its evaluation run 0 and, with physical profiles, the calibration legs; no physics, no
    episode) and describe it: ``cells``, ``team``,
    ``world``, ``robot`` (the nominal model every robot bids with) and ``tasks``. Raises
    :class:`~mrta.config.ConfigError` when a config that validates cannot be placed."""
    from mrta.experiment.protocol import (
        cells,
        check_buildable,
    )  # lazy: help(mrta) loads no numpy, scipy, shapely
    from mrta.world import make_world  # lazy: help(mrta) loads no numpy, scipy, shapely

    team = check_buildable(cfg)
    if cfg.profiles.mode == "physical":  # every calibration leg fits in the arena
        from mrta.experiment.calibration import leg_targets  # lazy: help(mrta) loads no numpy, scipy, shapely

        for robot in range(cfg.team.n_robots):
            leg_targets(cfg, robot)
    grid = cells(cfg)
    world = make_world(cfg)
    obstacles = world.obstacles if world is not None else ()
    ob = cfg.arena.obstacles
    first = grid[0]
    robots = []
    for i in range(team.n_robots):
        entry: dict[str, Any] = {"robot": i, "poor": i in team.poor}
        if team.physical:
            prof = team.profiles[i]
            entry["profile"] = "nominal" if prof is None else prof.profile
            if prof is not None and prof.value is None:  # profiles.target_ratio
                entry["profile"] = "profile and value solved for a drawn target ratio by the calibration"
            elif prof is not None:
                entry["value"] = prof.value
                entry["unit"] = PROFILE_UNITS.get(prof.profile, "")
        else:
            entry["true_factor"] = float(team.true_factors[i])
        robots.append(entry)
    from mrta.world.surfaces import make_ground  # lazy: help(mrta) loads no numpy, scipy, shapely

    ground = make_ground(cfg.seed, cfg.arena)
    shares = {k: v for k, v in ground.share().items() if k != ground.floor.name and v > 0.0}
    surfaces = (f"floor {ground.floor.name}, {len(ground.zones)} zones (" +
                ", ".join(f"{k} {100 * v:.1f} %" for k, v in sorted(shares.items())) + " of the area)"
                if ground.zones else None)
    r = cfg.robot
    return {
        "name": cfg.name, "backend": cfg.backend, "seed": cfg.seed,
        "cells": [c.label for c in grid], "strategies": list(cfg.experiment.strategies),
        "runs": cfg.experiment.runs,
        "team": {"n_robots": team.n_robots, "profiles": cfg.profiles.mode,
                 "first_cell": first.label, "poor": list(team.poor), "robots": robots,
                 "groups": [f"{g.count} x {g.urdf or 'robot.urdf'}, {g.speed or r.speed:g} m/s, "
                            f"turns {g.turn_rate or r.turn_rate:g} rad/s" for g in cfg.team.robots]},
        "world": {"arena_m": cfg.arena.size, "walls": cfg.arena.walls,
                  "obstacles": len(obstacles), "obstacles_listed": len(ob.shapes),
                  "obstacles_generated": len(obstacles) - len(ob.shapes),
                  "obstacle_area_share": sum(o.area for o in obstacles) / cfg.arena.size ** 2,
                  **({"surfaces": surfaces} if surfaces else {})},
        "robot": {"speed_m_s": r.speed, "turn_rate_rad_s": r.turn_rate, "radius_m": r.radius,
                  "count_rotation": r.count_rotation, "knows_map": r.knows_map,
                  **({"urdf": cfg.physics.urdf} if cfg.backend == "physics" else {})},
        "tasks": {"per_robot": cfg.tasks.per_robot, "per_episode": cfg.tasks.per_robot * team.n_robots,
                  "interval_s": cfg.tasks.interval, "dwell_s": cfg.tasks.dwell},
        "robot_models": [{"label": label, "description": model.describe()}
                         for label, model in robot_models(cfg)],
    }


PROFILE_UNITS = {"payload": "kg", "weak_motor": "N m", "wheel_radius": "m", "low_traction": "",
                 "battery": "A s", "tyre": "c_rr", "aged_battery": "state of health",
                 "hot_motor": "N m"}
"""Unit of each physical profile's value (see :class:`~mrta.config.RobotProfile`)."""


def replay(path: str | Path) -> int:
    """Open a .rrd recording in the Rerun viewer (``mrta replay``); exit code. A file that
    is not a Rerun recording is refused before any viewer or display is looked for."""

    p = Path(path)
    if p.is_file():
        with p.open("rb") as fh:
            head = fh.read(4)
        if head != RRD_MAGIC:
            raise MrtaError(f"{p}: not a Rerun recording (expected a .rrd file, which starts "
                            f"with {RRD_MAGIC.decode()}; got {head!r})")
    from mrta.recording import replay as open_viewer  # lazy: help(mrta) loads no rerun

    return open_viewer(p)


RRD_MAGIC = b"RRF2"
"""The first bytes of every .rrd file the pinned Rerun SDK writes."""
