"""Do factors learned on the kinematic model hold under realistic (PyBullet) motion?

For every cell of the config and every learner and cost model compared
(``experiment.learners``, ``experiment.models``; :mod:`mrta.experiment.variants`):
(a) learn on the kinematic backend (the robots run their calibrated model: the calibrated
scalar, or the calibrated phase model), (b) learn on the physics backend (same team, same
learning worlds); then evaluate on physics, with common random numbers, every strategy,
``known_state`` once per model family and ``policy_learner`` started from each learned
policy (variants such as ``pgrl+phases@kinematic``; with one learner and model the short
names ``policy_learner@kinematic`` and ``policy_learner@physics``).
Per robot it reports the true f_i, theta learned on each backend and the actual/estimated
ratio of each task's own leg (``CompletionRecord.leg_ratio``, what the learner sees)
measured in the physics evaluation runs, pooled over
every run and variant; per variant the Fig. 5 score and paired differences against naive.

Outputs in the results folder (``mrta validate-physics``; ``mrta plot`` redraws figures):
  config.yaml, runs.jsonl (resumable), runs.csv, learned_factors.json, learning_trace.csv,
  validation.json, validation.csv, oracle_gain.md (share of the oracle's gain recovered per
  learner variant, paired bootstrap 95 % CIs; per physical cause whether the calibrated
  scalar predicts the legs nearly as well as the calibrated phase model), summary.json,
  validation.png, oracle_gain.png, fig5.png, fig4a.png, fig4b.png
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mrta.config import Config, replace
from mrta.errors import MrtaError
from mrta.experiment.executors import make_executor
from mrta.experiment.folder import open_results
from mrta.experiment.protocol import (
    Cell,
    LearnedFactors,
    cells,
    evaluation_run,
    learning_phase,
    result_row,
)
from mrta.experiment.runner import default_workers, measured_ratios
from mrta.experiment.stages import calibrate_stage, team_stage
from mrta.experiment.stats import mean_std, oracle_gain, paired_difference
from mrta.experiment.store import atomic_write, rows_to_csv, run_key
from mrta.experiment.variants import (
    EVAL_BACKEND,
    LEARN_BACKENDS,
    Variant,
    cause_table,
    compared,
    learn_keys,
    leg_errors,
    oracle_of,
    variant_list,
)
from mrta.motion.backends import make_backend
from mrta.scenario import Team

log = logging.getLogger(__name__)

__all__ = ["EVAL_BACKEND", "LEARN_BACKENDS", "run_validation", "summarize_validation", "variants"]

LearnKey = tuple[str, str, str]  # (place = learning backend, learner, model)
Learned = dict[tuple[LearnKey, Cell], LearnedFactors]


@dataclass(frozen=True)
class _Learn:
    cfg: Config
    cell: Cell
    key: LearnKey
    team: Team


@dataclass(frozen=True)
class _Eval:
    cfg: Config
    cell: Cell
    variant: Variant
    learned: LearnedFactors | None
    run: int
    team: Team


def variants(cfg: Config) -> list[str]:
    """Names of the evaluated variants (:func:`~mrta.experiment.variants.variant_list`)."""
    return [v.name for v in variant_list(cfg)]


def _job(job: _Learn | _Eval) -> tuple[str, Any]:
    """One learning phase or one physics evaluation run (executed in a worker)."""
    if isinstance(job, _Learn):
        place, learner, model = job.key
        cfg = replace(job.cfg, **{"backend": place, "learning.learner": learner, "learning.model": model})
        return "learn", (job.key, learning_phase(cfg, job.cell, team=job.team))
    v = job.variant
    cfg = v.eval_config(job.cfg)
    team = job.team
    learned = job.learned or LearnedFactors.untrained(job.cell, team)
    backend = make_backend(EVAL_BACKEND, cfg)
    try:
        res = evaluation_run(cfg, job.cell, team, learned, v.strategy, job.run, backend)
    finally:
        backend.close()
    return "eval", {**result_row(cfg, job.cell, v.name, job.run, res), **leg_errors(res, team)}


def _eval_jobs(cfg: Config, learned: Learned, done: set, need_learned: bool,
               teams: dict[Cell, Team]) -> list[_Eval]:
    jobs = []
    for cell in cells(cfg):
        for v in variant_list(cfg):
            if v.learns != need_learned:
                continue
            lf = learned[(v.learn_key, cell)] if v.learns else None
            jobs += [_Eval(cfg, cell, v, lf, k, teams[cell]) for k in range(cfg.experiment.runs)
                     if (cell.mu, cell.n_poor, v.name, k) not in done]
    return jobs


def run_validation(cfg: Config, out: Path, workers: int | None = None, executor: str = "local",
                   address: str | None = None, calibration: Path | None = None) -> dict[str, Any]:
    """Learn on both backends, evaluate on physics, write the outputs; returns
    validation.json's content. Resumes from ``out/runs.jsonl`` like ``mrta run``;
    ``calibration``: a calibration.json to read instead of the calibrate stage's."""
    t0 = time.perf_counter()
    with open_results(cfg, out) as (store, rows):
        learned = _load_learned(out / "learned_factors.json", cfg)
        if learned and set(learned) != {(k, c) for k in learn_keys(cfg) for c in cells(cfg)}:
            raise MrtaError(f"{out / 'learned_factors.json'}: learned for other learners, models "
                            "or cells than this config compares; move it away to learn again")
        teams = team_stage(cfg, calibrate_stage(cfg, out, calibration))  # stages: calibrate, teams
        n_workers = workers or cfg.experiment.workers or default_workers()
        with make_executor(executor, n_workers, address) as ex:
            # phase 1: learning phases (physics ones first: the longest) next to the
            # evaluation runs that need no learned factors
            first: list[_Learn | _Eval] = [] if learned else [
                _Learn(cfg, c, k, teams[c]) for k in learn_keys(cfg) for c in cells(cfg)]
            first += _eval_jobs(cfg, learned, set(rows), need_learned=False, teams=teams)
            fresh: Learned = {}
            for kind, value in ex.map_unordered(_job, first):
                if kind == "learn":
                    fresh[(value[0], value[1].cell)] = value[1]
                    log.info("validation: learned %s on %s (%s, %s)", value[1].cell.label, *value[0])
                else:
                    log.info("validation: %s run %d done (%d of the first stage's jobs)",
                             value["strategy"], value["run"], len(rows) + 1)
                    store.append([value])
                    rows[run_key(value)] = value
            if not learned:
                learned = fresh
                _save_learned(cfg, out, learned)
            for _, row in ex.map_unordered(_job, _eval_jobs(cfg, learned, set(rows), need_learned=True,
                                                          teams=teams)):
                store.append([row])
                rows[run_key(row)] = row
                log.info("validation: %s run %d done (%d runs stored)", row["strategy"], row["run"],
                         len(rows))
    doc = summarize_validation(cfg, list(rows.values()), learned, teams)
    _write_outputs(cfg, out, list(rows.values()), learned, doc)
    log.info("validation took %.0f s on %d %s worker(s)", time.perf_counter() - t0, n_workers, executor)
    return doc


def _ordered_keys(cfg: Config) -> list[LearnKey]:
    """Learning keys in the files' order: kinematic first, as the first validation wrote."""
    return sorted(learn_keys(cfg), key=lambda k: LEARN_BACKENDS.index(k[0]))


def _save_learned(cfg: Config, out: Path, learned: Learned) -> None:
    _, _, short = compared(cfg)
    keys = _ordered_keys(cfg)
    doc = {"cells": [{"backend": k[0], **({} if short else {"learner": k[1]}), **learned[(k, c)].to_json()}
                     for k in keys for c in cells(cfg)]}
    lines = ["backend,mu,n_poor,robot,evaluation,theta,true_factor" if short else
             "backend,learner,model,mu,n_poor,robot,evaluation,theta,true_factor"]
    for k in keys:
        tag = k[0] if short else ",".join(k)
        for c in cells(cfg):
            lf = learned[(k, c)]
            lines += [f"{tag},{c.mu!r},{c.n_poor},{r},{e},{th!r},{lf.true_factors[r]!r}" for r, e, th in lf.trace]
    atomic_write(out / "learning_trace.csv", "\n".join(lines) + "\n")
    atomic_write(out / "learned_factors.json", json.dumps(doc, indent=1) + "\n")


def _load_learned(path: Path, cfg: Config) -> Learned:
    if not path.exists():
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return {((str(d["backend"]), str(d.get("learner", cfg.learning.learner)), lf.model), lf.cell): lf
                for d in data["cells"] for lf in [LearnedFactors.from_json(d)]}
    except (ValueError, KeyError, TypeError) as exc:
        raise MrtaError(f"{path}: corrupt learned-factors file ({exc.__class__.__name__}); "
                        "move it away to learn again") from None


def summarize_validation(cfg: Config, rows: list[dict[str, Any]], learned: Learned,
                         teams: dict[Cell, Team]) -> dict[str, Any]:
    """validation.json content (see the module docstring)."""
    learners, models, _ = compared(cfg)
    first = (learners[0], models[0])  # the robots table's thetas: the first learner and model
    names = variants(cfg)
    vlist = variant_list(cfg)
    out_cells = []
    for cell in cells(cfg):
        sel = sorted((r for r in rows if float(r["mu"]) == cell.mu and int(r["n_poor"]) == cell.n_poor),
                     key=run_key)
        kin, phys = (learned[((b, *first), cell)] for b in ("kinematic", "physics"))
        n = len(kin.true_factors)
        poor = set(teams[cell].poor)
        sums, sqs, cnt = [0.0] * n, [0.0] * n, [0] * n
        for r in sel:
            for i in range(n):
                sums[i] += r["ratio_sum"][i]
                sqs[i] += r["ratio_sq"][i]
                cnt[i] += r["ratio_n"][i]
        naive = measured_ratios([r for r in sel if r["strategy"] == "naive"], cell, n)
        robots = []
        for i, f in enumerate(kin.true_factors):
            mean = sums[i] / cnt[i] if cnt[i] else math.nan
            var = (sqs[i] - cnt[i] * mean ** 2) / (cnt[i] - 1) if cnt[i] > 1 else math.nan
            robot = {"robot": i, "poor": i in poor, "true_factor": f,
                     "theta_kinematic": kin.team_view[i], "theta_physics": phys.team_view[i],
                     "ratio_physics": mean, "ratio_physics_std": math.sqrt(max(var, 0.0)),
                     "completions": cnt[i], "ratio_naive": naive[i]["measured_ratio"],
                     "ratio_naive_std": naive[i]["measured_ratio_std"]}
            if len(learners) * len(models) > 1:
                robot["theta"] = {f"{lr}+{m}@{b}": learned[((b, lr, m), cell)].team_view[i]
                                  for (b, lr, m) in _ordered_keys(cfg)}
            robots.append(robot)
        scores: dict[str, dict[str, Any]] = {}
        by_variant: dict[str, dict[int, float]] = {}
        for v in names:
            by_variant[v] = {int(r["run"]): float(r["score"]) for r in sel if r["strategy"] == v}
            m, s = mean_std([by_variant[v][k] for k in sorted(by_variant[v])])
            scores[v] = {"score_mean": m, "score_std": s, "runs": len(by_variant[v])}
        paired = [{"a": v, "b": "naive", **paired_difference(by_variant[v], by_variant["naive"])}
                  for v in names if v != "naive" and "naive" in by_variant]
        gains: dict[str, dict[str, Any]] = {}
        for variant in vlist:
            oracle = oracle_of(variant, names)
            if variant.learns and oracle is not None and "naive" in by_variant:
                gains[variant.name] = {"oracle": oracle, **oracle_gain(
                    by_variant[variant.name], by_variant["naive"], by_variant[oracle], seed=cfg.seed)}
        out_cells.append({"mu": cell.mu, "n_poor": cell.n_poor, "runs": cfg.experiment.runs,
                          "robots": robots, "scores": scores, "paired": paired,
                          "oracle_share": oracle_share(scores, vlist), "oracle_gain": gains,
                          "causes": cause_table(sel, teams[cell], seed=cfg.seed)
                          if teams[cell].physical else []})
    return {"name": cfg.name, "learn_backends": list(LEARN_BACKENDS), "eval_backend": EVAL_BACKEND,
            "seed": cfg.seed, "learning_auctions": cfg.learning.learning_auctions,
            "tasks_per_robot": cfg.tasks.per_robot, "learners": learners, "models": models,
            "cells": out_cells}


def oracle_share(scores: dict[str, dict[str, Any]], vlist: list[Variant]) -> dict[str, float]:
    """Per learner variant: (learner - naive) / (oracle - naive) of the mean scores, the
    share of the oracle's gain over naive that the learner recovers, the oracle being
    ``known_state`` of the variant's model family (:func:`~mrta.experiment.variants.oracle_of`;
    nan without naive or an oracle)."""
    out: dict[str, float] = {}
    if "naive" not in scores:
        return out
    naive = scores["naive"]["score_mean"]
    for v in vlist:
        oracle = oracle_of(v, scores)
        if v.learns and oracle is not None and v.name in scores:
            gap = scores[oracle]["score_mean"] - naive
            out[v.name] = (scores[v.name]["score_mean"] - naive) / gap if gap != 0 else math.nan
    return out


def _write_outputs(cfg: Config, out: Path, rows: list[dict[str, Any]],
                   learned: Learned, doc: dict[str, Any]) -> None:
    plain = [{k: v for k, v in r.items() if not k.startswith(("ratio_", "leg_err_"))} for r in rows]
    atomic_write(out / "runs.csv", rows_to_csv(plain))
    atomic_write(out / "validation.json", json.dumps(doc, indent=1) + "\n")
    atomic_write(out / "oracle_gain.md", oracle_gain_table(doc) + "\n")
    lines = ["mu,n_poor,robot,poor,true_factor,theta_kinematic,theta_physics,ratio_physics,"
             "ratio_physics_std,completions"]
    for c in doc["cells"]:
        lines += [f"{c['mu']!r},{c['n_poor']},{r['robot']},{int(r['poor'])},{r['true_factor']!r},"
                  f"{r['theta_kinematic']!r},{r['theta_physics']!r},{r['ratio_physics']!r},"
                  f"{r['ratio_physics_std']!r},{r['completions']}" for r in c["robots"]]
    atomic_write(out / "validation.csv", "\n".join(lines) + "\n")
    # a Fig. 5-style summary, so `mrta plot` and write_figures treat this as a results folder
    groups = [{"mu": c["mu"], "n_poor": c["n_poor"], "strategy": v, **s}
              for c in doc["cells"] for v, s in c["scores"].items()]
    summary = {"name": cfg.name, "backend": EVAL_BACKEND, "seed": cfg.seed,
               "profiles": cfg.profiles.mode,
               "runs_per_group": cfg.experiment.runs, "groups": groups,
               "paired": [{"mu": c["mu"], "n_poor": c["n_poor"], **p} for c in doc["cells"] for p in c["paired"]],
               "factors": [{"mu": c["mu"], "n_poor": c["n_poor"], **r} for c in doc["cells"] for r in c["robots"]]}
    atomic_write(out / "summary.json", json.dumps(summary, indent=1) + "\n")


def _ci_text(value: float, ci: list[float], fmt: str = "{:+.2f}") -> str:
    """``value [lo, hi]`` (``n/a`` for NaN parts)."""
    v = fmt.format(value) if math.isfinite(value) else "n/a"
    if all(math.isfinite(x) for x in ci):
        return f"{v} [{fmt.format(ci[0])}, {fmt.format(ci[1])}]"
    return f"{v} [n/a]"


def oracle_gain_table(doc: dict[str, Any]) -> str:
    """A Markdown table of a ``validation.json``: per cell and learner variant the oracle
    it is measured against, the score gains over naive (reward per 1000 s of team cost) and
    the share of the oracle's gain recovered, (learner - naive) / (oracle - naive), each
    with its paired bootstrap 95 % CI over runs; then, where the validation measured it,
    the per-cause table (:func:`cause_markdown`)."""
    lines = ["| cell | variant | oracle | runs | oracle gain vs naive | learner gain vs naive | "
             "share of oracle gain |", "|---|---|---|---|---|---|---|"]
    for c in doc.get("cells", []):
        cell = f"mu {c['mu']:g}, {c['n_poor']} poor"
        for v, g in c.get("oracle_gain", {}).items():
            scaled = {k: (g[k] * 1e3, [x * 1e3 for x in g[k + "_ci95"]]) for k in ("gain", "oracle_gain")}
            lines.append(f"| {cell} | {v} | {g.get('oracle', 'known_state')} | {g['runs']} | "
                         f"{_ci_text(*scaled['oracle_gain'])} | {_ci_text(*scaled['gain'])} | "
                         f"{_ci_text(g['share'], g['share_ci95'])} |")
    causes = cause_markdown(doc)
    return "\n".join(lines) + ("\n\n" + causes if causes else "")


def cause_markdown(doc: dict[str, Any]) -> str:
    """Per cell and physical cause: legs, rms leg-time error (s) of the nominal estimate,
    the calibrated scalar and the calibrated phase model on the evaluation runs, the share
    of the phase model's error reduction the scalar achieves (BCa 95 % CI over runs) and
    whether a scalar suffices (>= 0.9); empty when no cell has it."""
    rows = [(c, e) for c in doc.get("cells", []) for e in c.get("causes", [])]
    if not rows:
        return ""
    lines = ["| cell | cause | robots | legs | rms error nominal s | rms scalar s | rms phases s | "
             "scalar's share of the phase model's gain | scalar suffices (>= 0.9) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for c, e in rows:
        rms = [f"{e[k]:.2f}" if k in e else "n/a" for k in ("rms_naive_s", "rms_scalar_s", "rms_phases_s")]
        lines.append(f"| mu {c['mu']:g}, {c['n_poor']} poor | {e['cause']} | "
                     f"{' '.join(map(str, e['robots']))} | {e['legs']} | {' | '.join(rms)} | "
                     f"{_ci_text(e['share'], e['share_ci95'], '{:.3f}')} | {e['scalar_suffices']} |")
    return "\n".join(lines)
