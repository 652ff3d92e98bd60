"""``mrta bench``: timing figures (episodes, recording overhead, scaling, projections, dt)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from mrta import api
from mrta.bench import run_bench
from mrta.cli.common import Renamed, positive, set_option
from mrta.config import BACKENDS, Config, load_config
from mrta.errors import MrtaError
from mrta.experiment.projection import project_experiment

DEFAULT_BENCH_EPISODES = {"kinematic": 30, "physics": 3}  # a physics episode takes ~10 s


def cmd_bench(args: argparse.Namespace) -> int:
    sets = args.set or []
    cfg = api.override(load_config(args.config) if args.config else Config(), sets,
                       args.config or "<defaults>")
    if args.dt_study:
        ignored = [flag for flag, given in (
            ("--backend kinematic", args.backend == "kinematic"),
            ("--episodes", args.episodes is not None), ("--with-recording", args.with_recording),
            ("--scale", args.scale), ("--experiment", bool(args.experiment)),
            ("--runs", args.runs is not None)) if given]
        if ignored:
            raise MrtaError(f"--dt-study: a physics-only study (its own dt grid and episodes); "
                            f"not with {', '.join(ignored)}")
        from mrta.motion.physics.dtstudy import dt_study, dt_table  # pybullet: only for --dt-study

        doc = {"dt_study": dt_study(cfg)}
        if not args.json:
            sys.stdout.write(dt_table(doc["dt_study"]) + "\n")
            st = doc["dt_study"]
            sys.stdout.write(f"recommended dt: {st['recommended_dt']} s at "
                             f"{st['configured_iterations']} iterations (fewest iterations at "
                             f"the configured dt: {st['recommended_iterations']}); profile dt: "
                             f"{st['recommended_profile_dt']} s at "
                             f"{st['configured_profile_iterations']} iterations (fewest: "
                             f"{st['recommended_profile_iterations']})\n")
            return 0
        sys.stdout.write(json.dumps(doc, indent=1) + "\n")
        return 0
    positive("--runs", args.runs)
    if args.runs is not None and not args.experiment:
        raise MrtaError("--runs: only with --experiment CONFIG")
    for flag, value in (("--calibration", args.calibration), ("--samples", args.samples)):
        if value is not None and not args.experiment:
            raise MrtaError(f"{flag}: only with --experiment CONFIG")
    if args.experiment:

        exp_path = Path(args.experiment)
        doc = project_experiment(api.load_config(exp_path, sets), runs=args.runs, source=str(exp_path),
                                 calibration=Path(args.calibration) if args.calibration else None,
                                 samples=positive("--samples", args.samples) or 1)
    else:
        backend = args.backend or cfg.backend
        episodes = positive("--episodes", args.episodes) or DEFAULT_BENCH_EPISODES[backend]
        doc = run_bench(cfg, backend=backend, episodes=episodes, record=args.with_recording,
                        scale=args.scale)
    if args.json:
        sys.stdout.write(json.dumps(doc, indent=1) + "\n")
    else:
        for k, v in doc.items():
            sys.stdout.write(f"{k}: {v}\n")
    return 0


def add_bench(sub: Any) -> None:
    sp = sub.add_parser("bench", help="timing figures")
    sp.add_argument("config", nargs="?", help="YAML config (default: built-in defaults)")
    sp.add_argument("--backend", choices=BACKENDS)
    sp.add_argument("--episodes", type=int,
                    help="episodes to time (default 30 on kinematic, 3 on physics)")
    sp.add_argument("--with-recording", action="store_true",
                    help="also measure recording overhead")
    sp.add_argument("--record", action=Renamed, nargs=0,
                    new="renamed --with-recording (also measure recording overhead)")
    sp.add_argument("--scale", action="store_true", help="episode time against team/task size")
    sp.add_argument("--experiment", metavar="CONFIG",
                    help="project the wall time of a whole 'mrta run' of CONFIG from a sample")
    sp.add_argument("--runs", type=int, help="with --experiment: runs per cell to project for")
    sp.add_argument("--calibration", metavar="FILE",
                    help="with --experiment: read this calibration.json (made for CONFIG, e.g. by "
                         "'mrta calibrate') instead of calibrating")
    sp.add_argument("--samples", type=int, help="with --experiment: evaluation episodes sampled "
                    "per cell and strategy (runs 0..N-1; default 1)")
    sp.add_argument("--dt-study", action="store_true",
                    help="physics only: completion times against dt and solver iterations")
    sp.add_argument("--json", action="store_true", help="print JSON")
    set_option(sp)
    sp.set_defaults(func=cmd_bench)


ADD = {"bench": add_bench}
"""Subcommand name -> the function that adds its parser."""
