"""``mrta run``, ``mrta validate-physics`` and ``mrta plot``: sweeps into a results folder."""

from __future__ import annotations

import argparse
import logging
import math
from pathlib import Path
from typing import Any

from mrta import api
from mrta.cli.common import Renamed, config_options, load, positive
from mrta.errors import MrtaError
from mrta.experiment.executors import EXECUTORS
from mrta.experiment.runner import load_results
from mrta.experiment.validation import oracle_gain_table
from mrta.reports import paired_table, write_figures

log = logging.getLogger("mrta")


def nan_check(n_nan: int, total: int, out: Path) -> None:
    """NaN scores (no robot was ever busy in a run: nothing to divide the reward by) end a
    command with a one-line error, exit 2, after every result was written."""
    if n_nan:
        raise MrtaError(f"{out}: {n_nan} of {total} runs scored NaN (no robot was ever busy: "
                        "the config's tasks leave nothing to measure); results kept in that folder")


def cmd_run(args: argparse.Namespace) -> int:
    cfg = load(args)
    result = api.run_experiment(
        cfg, args.out, workers=positive("--workers", args.workers), executor=args.executor,
        address=args.address, progress=not args.no_progress, calibration=args.calibration,
        record_runs=args.record_runs, recordings=args.recordings, record_summary=args.record_summary)
    for path in result.recordings[-1:] if args.record_summary else []:
        log.info("wrote %s", path)
    log.info("results in %s", result.out)
    print(paired_table(result.summary))
    nan_check(result.nan_runs, len(result.runs), result.out)
    return 0


def cmd_validate_physics(args: argparse.Namespace) -> int:
    cfg = load(args)
    out = Path(args.out) if args.out else Path("results") / cfg.name
    doc = api.validate_physics(cfg, out, workers=positive("--workers", args.workers),
                               executor=args.executor, address=args.address,
                               calibration=args.calibration)
    n_nan = total = 0
    for c in doc["cells"]:
        for r in c["robots"]:
            log.info("mu=%g poor=%d robot %d: f=%.3f theta kin=%.3f phys=%.3f ratio in physics=%.3f",
                     c["mu"], c["n_poor"], r["robot"], r["true_factor"], r["theta_kinematic"],
                     r["theta_physics"], r["ratio_physics"])
        for sc in c["scores"].values():
            total += sc["runs"]
            n_nan += sc["runs"] if math.isnan(sc["score_mean"]) else 0
    log.info("results in %s", out)
    print(paired_table(load_results(out)[1]))
    print(oracle_gain_table(doc))
    nan_check(n_nan, total, out)
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    out = Path(args.dir)
    cfg, summary = load_results(out)
    for p in write_figures(cfg, out, summary):
        log.info("wrote %s", p)
    return 0


def _executor_options(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--workers", type=int, help="processes (default: all cores)")
    sp.add_argument("--executor", default="local", choices=EXECUTORS)
    sp.add_argument("--address", help="Ray cluster address (with --executor ray)")


def add_run(sub: Any) -> None:
    sp = sub.add_parser("run", help="the full protocol for every (mu, n_poor) cell and strategy")
    config_options(sp, runs=True)
    _executor_options(sp)
    sp.add_argument("--out", help="results folder (default results/<config name>/<backend>/)")
    sp.add_argument("--calibration", metavar="calibration.json",
                    help="physical profiles: use this calibration instead of calibrating")
    sp.add_argument("--record-runs", type=int, default=0, metavar="N",
                    help="save the first N evaluation runs of each cell and strategy as .rrd")
    sp.add_argument("--record", action=Renamed, new="renamed --record-runs N (how many runs "
                    "of each cell and strategy to record)")
    sp.add_argument("--recordings",
                    help="folder for --record-runs (default recordings/<config name>/)")
    sp.add_argument("--record-summary", metavar="PATH.rrd",
                    help="save a sweep recording: every cell's learning curves and every run's score")
    sp.add_argument("--no-progress", action="store_true", help="log lines instead of a bar")
    sp.set_defaults(func=cmd_run)


def add_validate_physics(sub: Any) -> None:
    sp = sub.add_parser("validate-physics", help="learn on kinematic and on physics, evaluate on "
                        "physics: learned factors vs measured ratios, scores")
    config_options(sp, runs=True, backend=False)
    sp.add_argument("--backend", action=Renamed, new="not an option here: validate-physics "
                    "always learns on kinematic and on physics and evaluates on physics")
    _executor_options(sp)
    sp.add_argument("--out", help="results folder (default results/<config name>/)")
    sp.add_argument("--calibration", metavar="calibration.json",
                    help="physical profiles: use this calibration instead of calibrating")
    sp.set_defaults(func=cmd_validate_physics, backend=None)


def add_plot(sub: Any) -> None:
    sp = sub.add_parser("plot", help="redraw the figures of a results folder")
    sp.add_argument("dir")
    sp.set_defaults(func=cmd_plot)


ADD = {"run": add_run, "validate-physics": add_validate_physics, "plot": add_plot}
"""Subcommand name -> the function that adds its parser."""
