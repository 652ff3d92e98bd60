"""Glue between the experiment layer and its outputs (figures, episode JSON, recordings).

The CLI calls these; the episode engine and the experiment runner never import plotting
or recording code themselves.
"""

from __future__ import annotations

import csv
import json
import logging
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mrta.auction.strategies import uses_learners
from mrta.config import Config, replace
from mrta.errors import MrtaError
from mrta.experiment.protocol import (
    PHYSICAL_MU,
    Cell,
    LearnedFactors,
    cells,
    evaluation_run,
    learning_phase,
)
from mrta.experiment.stages import calibrate_stage, single_cell_team
from mrta.experiment.store import atomic_write
from mrta.motion.backends import make_backend
from mrta.observers import EpisodeObserver
from mrta.records import EpisodeResult
from mrta.registry import names_of
from mrta.scenario import Calibration, Team, team_schedules

log = logging.getLogger(__name__)


def write_figures(cfg: Config, out: Path, summary: dict[str, Any]) -> list[Path]:
    """fig5.png, fig4b.png, fig4a.png (when learning_trace.csv is saved: one panel per cell)
    and validation.png (when validation.json is saved) in ``out``, from saved files only."""
    # local: keeps matplotlib out of start-up
    from mrta.plots import (
        plot_fig5,
        plot_learning_phase,
        plot_oracle_gain,
        plot_reward,
        plot_validation,
        run_title,
    )

    learners = ", ".join(cfg.experiment.learners) if cfg.experiment.learners else cfg.learning.learner
    summary = {**summary, "n_robots": cfg.team.n_robots, "learner": learners}
    paths = [plot_fig5(summary, out / "fig5.png"),
             plot_reward(cfg.learning.reward.shape, cfg.learning.reward.width, out / "fig4b.png")]
    trace_path = out / "learning_trace.csv"
    if trace_path.exists():
        paths.append(plot_learning_phase(learning_panels(trace_path), out / "fig4a.png",
                                         run_title("Learning phase: theta of every robot",
                                                   {**summary, "runs_per_group": None})))
    validation = out / "validation.json"
    if validation.exists():
        try:
            doc = json.loads(validation.read_text(encoding="utf-8"))
        except ValueError:
            raise MrtaError(f"{validation}: corrupt JSON") from None
        paths.append(plot_validation(doc, out / "validation.png",
                                     run_title("Learned cost factors under PyBullet motion", summary)))
        if any(c.get("oracle_gain") for c in doc.get("cells", [])):
            paths.append(plot_oracle_gain(doc, out / "oracle_gain.png",
                                          run_title("Share of the oracle's gain recovered", summary)))
    return paths


def for_people(value: float, digits: int = 4) -> float:
    """``value`` rounded to ``digits`` significant digits, so a learned factor prints like 1.3,
    not 1.2999999999999998 (non-finite values are returned as they are)."""
    if not math.isfinite(value) or value == 0:
        return value
    return float(f"{value:.{digits}g}")


def _score_text(value: float) -> str:
    """A score (reward per s of team cost) in reward per 1000 s, e.g. 0.03302 -> '33.02'."""
    return f"{value * 1e3:.2f}" if math.isfinite(value) else "n/a"


def paired_table(summary: dict[str, Any]) -> str:
    """A console table of a ``summary.json``: per cell every strategy's score (reward per
    1000 s of team cost, mean +- std over the runs) and, where the summary holds one, its
    paired difference to naive over the same runs with the 95 % CI, the relative change and
    the runs it won. Cells are named by what varies (mu is left out for physical profiles)."""
    physical = summary.get("profiles") == "physical"
    paired = {(p["mu"], p["n_poor"], p["a"]): p for p in summary.get("paired", [])
              if p.get("b") == "naive"}
    cells: dict[tuple[float, int], list[dict[str, Any]]] = {}
    for g in summary.get("groups", []):
        cells.setdefault((g["mu"], g["n_poor"]), []).append(g)
    width = max([len(g["strategy"]) for gs in cells.values() for g in gs] + [8])
    lines = ["score = reward per 1000 s of team cost (mean +- std); vs naive: paired difference "
             "over the same runs [95 % CI]"]
    for (mu, n_poor), groups in cells.items():
        name = f"{n_poor} degraded" if physical else f"mu {mu:g}, {n_poor} poor"
        lines.append(f"{name} ({groups[0].get('runs', '?')} runs)")
        for g in groups:
            row = (f"  {g['strategy']:<{width}}  {_score_text(g['score_mean']):>7} +- "
                   f"{_score_text(g['score_std']):<6}")
            p = paired.get((mu, n_poor, g["strategy"]))
            if p is not None:
                lo, hi = p["ci95"]
                ci = (f"[{lo * 1e3:+.2f}, {hi * 1e3:+.2f}]" if math.isfinite(lo) and math.isfinite(hi)
                      else "[n/a: one run]")
                rel = f"{p['relative'] * 100:+.1f} %" if math.isfinite(p["relative"]) else "n/a"
                row += (f"  vs naive {p['mean'] * 1e3:+.2f} {ci}  {rel}, "
                        f"wins {p['wins']}/{p['runs']}")
            lines.append(row.rstrip())
    return "\n".join(lines)


def learning_panels(trace_path: Path) -> list[tuple[str, list[tuple[str, list[int], list[float], float]]]]:
    """learning_trace.csv -> one panel per cell (and backend, learner and model, when the
    file has those columns): (title, [(robot label, evaluations, thetas, true f_i)])."""
    with trace_path.open(encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))

    def key(r: dict[str, str]) -> tuple[str, ...]:
        return (r.get("backend", ""), r.get("learner", ""), r.get("model", ""), r["mu"], r["n_poor"],
                r["robot"])

    panels: dict[tuple[str, ...], list[tuple[str, list[int], list[float], float]]] = {}
    for k in dict.fromkeys(key(r) for r in rows):
        sel = [r for r in rows if key(r) == k]
        f = float(sel[0]["true_factor"])
        panels.setdefault(k[:5], []).append(
            (f"robot {k[5]} (f={f:.2f})", [int(r["evaluation"]) for r in sel],
             [float(r["theta"]) for r in sel], f))
    return [(f"mu={float(mu):g}, {poor} poor" + (f", learned on {b}" if b else "")
             + (f" ({lr} + {m})" if lr else ""),
             sorted(traces, key=lambda t: int(t[0].split()[1])))
            for (b, lr, m, mu, poor), traces in panels.items()]


def _learned_for(cfg: Config, cell: Cell, learned_path: Path | None,
                 learn_backend: str | None, team: Team) -> LearnedFactors:
    if learned_path is None:
        lcfg = replace(cfg, backend=learn_backend) if learn_backend else cfg
        return learning_phase(lcfg, cell, team=team)
    try:
        data = json.loads(learned_path.read_text(encoding="utf-8"))
        found = [LearnedFactors.from_json(d) for d in data["cells"]]
    except FileNotFoundError:
        raise MrtaError(f"{learned_path}: learned-factors file not found") from None
    except (ValueError, KeyError, TypeError) as exc:
        what = f"missing key {exc}" if isinstance(exc, KeyError) else f"{exc.__class__.__name__}: {exc}"
        raise MrtaError(f"{learned_path}: corrupt learned-factors file ({what})") from None
    for lf in found:
        if lf.cell == cell:
            per_auctioneer = isinstance(lf.policy[0], list)
            if len(lf.true_factors) != cfg.team.n_robots or per_auctioneer != (
                    cfg.learning.scope == "per_auctioneer"):
                raise MrtaError(f"{learned_path}: learned for {len(lf.true_factors)} robots "
                                f"({'per_auctioneer' if per_auctioneer else 'centralized'}), but "
                                f"the config has team.n_robots {cfg.team.n_robots} "
                                f"({cfg.learning.scope})")
            return lf
    raise MrtaError(f"{learned_path}: no cell mu={cell.mu:g}, n_poor={cell.n_poor}")


def episode_run(cfg: Config, mu: float | None, n_poor: int, strategy: str, run: int = 0,
                 learned_path: Path | None = None, learn_backend: str | None = None,
                 record: Path | None = None, spawn: int | None = None,
                 connect: str | None = None, wait_record: bool = True,
                 calibration: Calibration | None = None
                 ) -> tuple[Team, LearnedFactors, EpisodeResult]:
    """One evaluation run of a cell (``mrta episode``): its team, the factors its learner
    started from and its result (with every completion record); ``record``
    saves a Rerun recording, ``spawn`` (a port) / ``connect`` (an address) stream it live.
    ``wait_record`` False: return before the writer process has finished the file (a
    batch calls :func:`mrta.recording.drain` after the last one). ``mu`` is None with
    physical profiles (it means nothing there) and required otherwise. ``calibration``: of
    a physical team (default: the cell is calibrated first, said so on the log)."""
    if not 0 <= n_poor <= cfg.team.n_robots:
        raise MrtaError(f"--poor: expected 0..{cfg.team.n_robots} (team.n_robots), got {n_poor}")
    physical = cfg.profiles.mode == "physical"
    if physical and mu is not None:
        raise MrtaError(f"--mu: not used with profiles.mode physical (the true factors are the "
                        f"calibrated ratios), got {mu:g}; leave it out")
    if not physical and mu is None:
        raise MrtaError("--mu: required with profiles.mode factor (the poor performers' mean "
                        "factor)")
    if mu is not None and mu <= 0:
        raise MrtaError(f"--mu: expected a number > 0, got {mu}")
    if run < 0:
        raise MrtaError(f"--run: expected an integer >= 0, got {run}")
    cell = Cell(PHYSICAL_MU, int(n_poor), physical=True) if mu is None else Cell(float(mu), int(n_poor))
    if record is not None and spawn is None and connect is None:
        from mrta.recording import writeproc  # local: keeps rerun out of start-up

        writeproc.start()  # the writer process starts while the robots learn
    team = single_cell_team(cfg, cell, calibration)
    learned = (_learned_for(cfg, cell, learned_path, learn_backend, team) if uses_learners(strategy)
               else LearnedFactors.untrained(cell, team))
    observers: list[EpisodeObserver] = []
    backend = make_backend(cfg.backend, cfg)
    recorder = None
    try:
        if record is not None or spawn is not None or connect is not None:
            from mrta.recording import episode_recorder  # local: keeps rerun out of start-up

            recorder = episode_recorder(cfg, cell, strategy, run, backend, learned,
                                        path=record, spawn=spawn, connect=connect)
            observers.append(recorder)
        res = evaluation_run(cfg, cell, team, learned, strategy, run, backend, observers)
    finally:
        backend.close()
        if recorder is not None:
            recorder.close(wait=wait_record)
    return team, learned, res


def episode_json(cfg: Config, mu: float | None, n_poor: int, strategy: str, run: int = 0,
                 **kw: Any) -> dict[str, Any]:
    """:func:`episode_run` as the JSON-ready dict ``mrta episode`` prints (same keywords)."""
    team, learned, res = episode_run(cfg, mu, n_poor, strategy, run, **kw)
    return episode_doc(cfg, mu, n_poor, strategy, run, team, learned, res)


def episode_doc(cfg: Config, mu: float | None, n_poor: int, strategy: str, run: int, team: Team,
                learned: LearnedFactors, res: EpisodeResult) -> dict[str, Any]:
    """The JSON-ready summary of one episode (no per-task records)."""
    doc = {"mu": mu, "n_poor": n_poor, "run": run, "seed": cfg.seed,
           "true_factors": [float(f) for f in team.true_factors], **res.summary()}
    if uses_learners(strategy):
        doc["learned_factors"] = [for_people(f, 6) for f in learned.team_view]
    doc["thetas"] = [for_people(t, 6) for t in doc.get("thetas", [])]
    return doc


def record_runs(cfg: Config, out: Path, n: int, folder: Path | None = None) -> list[Path]:
    """Record runs 0..n-1 of each cell and strategy to ``folder`` (default
    ``recordings/<cfg.name>/``) as ``<cell>/<strategy>_run<k>.rrd``; policy_learner uses
    ``out/learned_factors.json`` when the experiment saved it. Returns the files written."""
    from mrta.recording import drain  # local: keeps rerun out of start-up

    folder = folder or Path("recordings") / cfg.name
    learned = out / "learned_factors.json"
    calibration = calibrate_stage(cfg, out)  # the experiment's, when it saved one
    paths: list[Path] = []
    for cell in cells(cfg):
        for strategy in cfg.experiment.strategies:
            for k in range(min(n, cfg.experiment.runs)):
                path = folder / cell.label / f"{strategy}_run{k}.rrd"
                episode_json(cfg, None if cell.physical else cell.mu, cell.n_poor, strategy, run=k,
                             learned_path=learned if learned.exists() else None, record=path,
                             wait_record=False,  # written while the next episode runs
                             calibration=calibration)
                paths.append(path)
    drain()  # every file complete (or the first failure as MrtaError)
    log.info("wrote %d recordings in %s", len(paths), folder)
    return paths


def learner_curve(cfg: Config, true_factor: float) -> LearnedFactors:
    """The learning phase behind Fig. 4a with ``cfg.learning.learner``: robot 0 has mean
    factor ``true_factor`` (per-task noise and ``team.degradation`` from config), the rest
    are good; auctions double until robot 0 has ``experiment.learn_curve_evaluations``
    evaluations."""
    n = cfg.team.n_robots
    factors = np.ones(n)
    factors[0] = true_factor
    team = Team(true_factors=factors, poor=(0,) if true_factor != 1.0 else ())
    want = cfg.experiment.learn_curve_evaluations
    auctions = want * n
    while True:
        lcfg = replace(cfg, **{"learning.learning_auctions": auctions})
        lf = learning_phase(lcfg, Cell(float(true_factor), 1), team=team)
        if sum(1 for r, _, _ in lf.trace if r == 0) >= want or auctions > 1000 * want:
            return lf
        auctions *= 2


def learn_curve(cfg: Config, true_factor: float, out: Path,
                learners: Sequence[str] | None = None) -> tuple[Path, Path]:
    """Fig. 4a for each learner (default: every one in the registry, plugins included): theta of robot 0
    (true factor ``true_factor``) and of robot 1 (good) against their evaluations.

    Writes ``learn_curve.csv`` (evaluation, theta, robot, true_factor, learner, time; the
    true factor is the schedule's value when that evaluation was made, s on the phase
    clock) and ``learn_curve.png`` with every learner on one plot."""
    from mrta.plots import plot_learning_curve  # local: keeps matplotlib out of start-up

    valid = names_of("learner")
    names = list(valid) if learners is None else list(learners)
    unknown = [x for x in names if x not in valid]
    if unknown:
        raise MrtaError(f"--learner: {unknown[0]!r} is not one of {', '.join(valid)}")
    n = cfg.team.n_robots
    factors = np.ones(n)
    factors[0] = true_factor
    schedules = {s.robot: s for s in team_schedules(cfg, Team(factors, ()))}
    want = cfg.experiment.learn_curve_evaluations
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise MrtaError(f"{out}: cannot create the output folder ({exc.strerror})") from None
    lines = ["evaluation,theta,robot,true_factor,learner,time"]
    traces = []
    for name in names:
        lf = learner_curve(replace(cfg, **{"learning.learner": name}), true_factor)
        for robot in (0, 1)[:n]:
            sel = [(e, th, t) for (r, e, th), t in zip(lf.trace, lf.trace_times)
                   if r == robot and e <= want]
            truth = [schedules[robot].factor(t) if robot in schedules else float(factors[robot])
                     for _, _, t in sel]
            lines += [f"{e},{th!r},{robot},{f!r},{name},{t!r}" for (e, th, t), f in zip(sel, truth)]
            if sel:
                label = f"{name}: robot {robot}" + (" (good)" if factors[robot] == 1.0 and
                                                     robot not in schedules else "")
                traces.append((label, [e for e, _, _ in sel], [th for _, th, _ in sel], truth))
    csv_path = out / "learn_curve.csv"
    atomic_write(csv_path, "\n".join(lines) + "\n")
    png = plot_learning_curve(traces, out / "learn_curve.png",
                              title=f"Learning the cost factor (true factor {true_factor:g})")
    return csv_path, png

