"""``mrta avoidance-study`` (stalls, contacts and least gap with and without avoidance) and
``mrta failure-study`` (recoveries, robot failures and lost tasks per strategy)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from mrta.cli.common import config_options, load, positive
from mrta.config import replace
from mrta.experiment import avoidance_study, failure_study


def cmd_avoidance_study(args: argparse.Namespace) -> int:
    episodes = positive("--episodes", args.episodes)
    assert episodes is not None
    cfg = load(args)
    t0 = time.perf_counter()
    rows = avoidance_study.study(cfg, episodes)
    sys.stdout.write(avoidance_study.report(rows, time.perf_counter() - t0, as_json=args.json) + "\n")
    return 0


def add_avoidance_study(sub: Any) -> None:
    sp = sub.add_parser("avoidance-study", help="physics: stalls, contacts and least gap "
                        "without collisions, with collisions, with ORCA (naive, all-good team)")
    config_options(sp, backend=False)
    sp.add_argument("--episodes", type=int, default=5, help="scenarios per setting (default 5)")
    sp.add_argument("--json", action="store_true", help="print JSON with every episode")
    sp.set_defaults(func=cmd_avoidance_study, backend=None)


def cmd_failure_study(args: argparse.Namespace) -> int:
    runs = positive("--runs", args.runs)
    workers = positive("--workers", args.workers)
    assert runs is not None and workers is not None
    cfg = load(args)
    if args.strategies:
        cfg = replace(cfg, **{"experiment.strategies": list(args.strategies)})
    t0 = time.perf_counter()
    rows_out = args.json.with_suffix(".rows.jsonl") if args.json is not None else None
    rows = failure_study.study(cfg, runs, workers, rows_out,
                               Path(args.calibration) if args.calibration else None)
    wall = time.perf_counter() - t0
    summary = failure_study.summarize(rows)
    sys.stdout.write(failure_study.report(summary) + f"\nwall {wall:.0f} s, {len(rows)} episodes\n")
    if args.json is not None:
        args.json.write_text(json.dumps({"summary": summary, "rows": rows, "wall_s": wall},
                                        indent=1) + "\n")
    return 0


def add_failure_study(sub: Any) -> None:
    sp = sub.add_parser("failure-study", help="physics: recoveries, robot failures and lost "
                        "tasks per strategy, with 95 %% CIs (evaluation runs of every cell)")
    config_options(sp, backend=False)
    sp.add_argument("--runs", type=int, default=10, help="evaluation runs per cell (default 10)")
    sp.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    sp.add_argument("--strategies", nargs="+", default=None, metavar="S",
                    help="strategies to play (default: experiment.strategies)")
    sp.add_argument("--json", type=Path, default=None, metavar="PATH",
                    help="write the summary and every episode's row here")
    sp.add_argument("--calibration", metavar="calibration.json",
                    help="physical profiles: use this calibration instead of calibrating")
    sp.set_defaults(func=cmd_failure_study, backend=None)


ADD = {"avoidance-study": add_avoidance_study, "failure-study": add_failure_study}
"""Subcommand name -> the function that adds its parser."""
