"""RerunRecorder: an episode observer that writes one .rrd file per episode.

Hooks only append to Python lists (a few us per event); everything is written in bulk with
``send_columns`` when the episode ends or, at the latest, in :meth:`RerunRecorder.close`,
which the engine's callers run in a ``finally`` (normal end, exceptions, Ctrl-C).
Timeline ``sim_time`` (duration, s); positions in m, headings in rad.
"""

from __future__ import annotations

import json
import logging
import uuid
from dataclasses import fields
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr

from mrta.config import Config
from mrta.errors import MrtaError
from mrta.motion.base import Task
from mrta.observers import AuctionRecord, CompletionRecord, EpisodeObserver, EpisodeStart
from mrta.recording import layout as L
from mrta.recording import writers

if TYPE_CHECKING:  # pragma: no cover
    from mrta.records import EpisodeResult

log = logging.getLogger(__name__)

class RerunRecorder(EpisodeObserver):
    """Record one episode to ``path`` (.rrd) with its own ``rr.RecordingStream``.

    pose_sample_dt: pose sampling grid (s) requested from the engine. ``recording_id``
    defaults to a stable id derived from the application id, seed and file name, so equal
    inputs give equal files (log time is disabled). ``close()`` is idempotent.
    """

    def __init__(self, path: Path, cfg: Config, application_id: str = "mrta",
                 pose_sample_dt: float = 0.5, recording_id: str | None = None) -> None:
        self.path = Path(path)
        self.cfg = cfg
        self.pose_sample_dt = pose_sample_dt
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise MrtaError(f"{self.path.parent}: cannot create the recording folder "
                            f"({exc.strerror})") from None
        rid = recording_id or str(uuid.uuid5(uuid.NAMESPACE_URL,
                                             f"{application_id}/{cfg.seed}/{self.path.name}"))
        self.rec = rr.RecordingStream(application_id, recording_id=rid)
        self.rec.set_log_time_enabled(False)
        self.rec.set_log_tick_enabled(False)
        try:
            self.rec.save(self.path, default_blueprint=L.default_blueprint(cfg.team.n_robots))
        except Exception as exc:  # rerun raises its own error types
            self.rec.disconnect()
            raise MrtaError(f"{self.path}: cannot write the recording ({exc})") from None
        self._closed = False
        self._written = False
        self.start: EpisodeStart | None = None
        self.result: EpisodeResult | None = None
        self.last_time = 0.0
        # buffers (appended to by the hooks)
        self.pose_t: list[float] = []
        self.poses: list[np.ndarray] = []
        self.task_events: list[tuple[float, int, int, int]] = []  # (t, task, state code, robot)
        self.auctions: list[AuctionRecord] = []
        self.completions: list[CompletionRecord] = []
        self.failures: list[tuple[float, int, str, tuple[int, ...]]] = []
        self.theta: dict[int, tuple[list[float], list[float]]] = {}
        self.queue: dict[int, tuple[list[float], list[float]]] = {}
        self.score: list[tuple[float, float, float]] = []

    # -- hooks (append only) ------------------------------------------------------------
    def on_start(self, start: EpisodeStart) -> None:
        if self.start is not None:
            log.warning("%s: one recorder records one episode; ignoring a second on_start", self.path)
            return
        self.start = start
        for i in range(len(start.true_factors)):
            self.theta[i] = ([], [])
            self.queue[i] = ([0.0], [0.0])

    def on_announce(self, time: float, task: Task) -> None:
        self.task_events.append((time, task.task_id, 0, -1))
        self.last_time = time

    def on_auction(self, record: AuctionRecord) -> None:
        self.auctions.append(record)
        w = -1 if record.winner is None else record.winner
        self.task_events.append((record.time, record.task.task_id, 1 if w >= 0 else 3, w))
        self.last_time = record.time

    def on_completion(self, record: CompletionRecord) -> None:
        self.completions.append(record)
        self.task_events.append((record.time, record.task_id, 2, record.robot))
        self.last_time = record.time

    def on_failure(self, time: float, robot: int, reason: str, task_ids: tuple[int, ...]) -> None:
        self.failures.append((time, robot, reason, task_ids))
        self.last_time = time

    def on_theta(self, time: float, robot: int, theta: float) -> None:
        ts, vs = self.theta.setdefault(robot, ([], []))
        ts.append(time)
        vs.append(theta)

    def on_queue(self, time: float, robot: int, length: int) -> None:
        ts, vs = self.queue.setdefault(robot, ([], []))
        ts.append(time)
        vs.append(float(length))

    def on_score(self, time: float, total_cost: float, total_reward: float) -> None:
        self.score.append((time, total_cost, total_reward))

    def on_poses(self, time: float, poses: np.ndarray) -> None:
        self.pose_t.append(time)
        self.poses.append(np.array(poses[:, :3], dtype=np.float64))
        self.last_time = time

    def on_end(self, result: EpisodeResult) -> None:
        self.result = result
        self.last_time = max(self.last_time, result.sim_time)
        self._write()

    def close(self) -> None:
        """Write whatever is buffered, then finalise the file (footer). Idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            self._write()
        finally:
            try:
                self.rec.flush()
            finally:
                self.rec.disconnect()

    # -- bulk writing -------------------------------------------------------------------
    def _write(self) -> None:
        if self._written:
            return
        self._written = True
        if self.start is None:
            log.warning("%s: episode never started; the recording holds no data", self.path)
            return
        for part in writers.PARTS:
            try:
                part(self)
            except Exception:  # keep the other parts; the file must still be finalised
                log.exception("%s: could not write %s", self.path, part.__name__)

    def summary_json(self) -> str:
        """Episode result as indented JSON ('' before the end)."""
        if self.result is None:
            return ""
        skip = {"completions", "assignments"}
        doc = {f.name: getattr(self.result, f.name) for f in fields(self.result) if f.name not in skip}
        return json.dumps(doc, indent=1, sort_keys=True)
