"""``mrta bench --record``: wall-time overhead of recording the default episode."""

from __future__ import annotations

import logging
import statistics
import tempfile
import time
from pathlib import Path

from mrta.config import Config, replace
from mrta.experiment.protocol import Cell, cell_team, evaluation_run, learning_phase
from mrta.motion import make_backend

log = logging.getLogger(__name__)


def record_overhead(cfg: Config, episodes: int = 5, strategy: str = "policy_learner",
                    cell: Cell = Cell(2.0, 3)) -> dict[str, float]:
    """(median wall with recorder - median wall without) / median wall without.

    Same episodes (runs 0..episodes-1 of ``cell``) on ``cfg.backend``, alternating
    unrecorded and recorded so that drift affects both equally; ms are wall per episode.
    The recorded time includes opening, writing and closing the .rrd file.
    """
    from mrta.recording.runs import episode_recorder

    team = cell_team(cfg, cell)
    learned = learning_phase(replace(cfg, backend="kinematic"), cell)
    backend = make_backend(cfg.backend, cfg)
    plain: list[float] = []
    recorded: list[float] = []
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for k in range(max(1, episodes)):
                t0 = time.perf_counter()
                evaluation_run(cfg, cell, team, learned, strategy, k, backend)
                plain.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                rec = episode_recorder(cfg, cell, strategy, k, backend, learned,
                                       path=Path(tmp) / f"bench_{k}.rrd")
                try:
                    evaluation_run(cfg, cell, team, learned, strategy, k, backend, [rec])
                finally:
                    rec.close()
                recorded.append(time.perf_counter() - t0)
    finally:
        backend.close()
    off, on = statistics.median(plain), statistics.median(recorded)
    log.info("recording overhead on %s: %.1f ms -> %.1f ms per episode", cfg.backend, 1e3 * off, 1e3 * on)
    return {"record_overhead": (on - off) / off, "ms_per_episode_recorded": 1e3 * on,
            "ms_per_episode_unrecorded": 1e3 * off}
