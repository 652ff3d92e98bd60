"""Rerun recording (the only package that imports rerun).

``RerunRecorder(path, cfg)`` is an episode observer writing one recording per episode
(file and/or live viewer); ``episode_recorder`` builds one for an evaluation run with its
name and episode card; ``replay(path)`` opens a file in the viewer of the pinned SDK;
``record_runs`` records evaluation runs of an experiment (``mrta run --record N``);
``record_summary`` writes a sweep recording (``mrta run --record-summary PATH``).
Rerun itself is imported lazily so that ``replay`` works without loading it.
"""

from __future__ import annotations

from typing import Any

from mrta.recording.runs import episode_recorder, record_runs
from mrta.recording.viewer import replay

__all__ = ["RerunRecorder", "episode_recorder", "record_runs", "record_summary", "replay"]


def __getattr__(name: str) -> Any:
    if name == "RerunRecorder":
        from mrta.recording.recorder import RerunRecorder

        return RerunRecorder
    if name == "record_summary":
        from mrta.recording.sweep import record_summary

        return record_summary
    raise AttributeError(f"module 'mrta.recording' has no attribute {name!r}")
