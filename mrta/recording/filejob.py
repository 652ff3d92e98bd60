"""Writing a recording from a buffered episode: the one code path of the writer parts.

:func:`write_parts` runs every writer (``series.PARTS`` / ``writers.PARTS``) on a
:class:`~mrta.recording.buffer.Flush`; the recorder calls it when streaming live, and
:func:`write_file` calls it in the recording writer process (:mod:`mrta.recording.writeproc`)
for a :class:`FileJob`, which carries everything a file-only recording needs.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from mrta.errors import MrtaError
from mrta.recording import series, writers
from mrta.recording.blueprints import send_layout
from mrta.recording.buffer import Flush, RecordingBuffer
from mrta.recording.layout import LayoutSpec
from mrta.recording.rows import Capture, replay

Part = Callable[[RecordingBuffer, Flush], None]

log = logging.getLogger(__name__)

#: the writers in the order they send (the episode card first)
PARTS = series.PARTS[:1] + writers.PARTS + series.PARTS[1:]
#: the writers the episode's process runs for the writer process (into a Capture: they
#: send only through ``send_rows``): those that read the episode's records (auctions,
#: completions, queues), which would pickle slowly. The writer process runs the others
#: (the card and the scene log archetypes; the poses are sampled there): it runs at a
#: lower priority beside the episodes, which it should hold up as little as possible
PREPARED = tuple(p for p in PARTS if p.__name__ in
                 ("write_metrics", "write_speeds", "write_events"))
HERE = tuple(p for p in PARTS if p not in PREPARED)


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message (its type name if it has none)."""
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__


def new_stream(application_id: str, recording_id: str, name: str) -> rr.RecordingStream:
    """A recording stream without wall-clock properties or log time (equal inputs give
    equal content), named ``name`` in the viewer."""
    rec = rr.RecordingStream(application_id, recording_id=recording_id, send_properties=False)
    rec.set_log_time_enabled(False)
    rec.set_log_tick_enabled(False)
    rec.send_recording_name(name)
    return rec


def write_parts(buf: RecordingBuffer, out: Flush, parts: Sequence[Part] = PARTS,
                sample: bool = True) -> list[str]:
    """Run the writers ``parts`` on ``buf`` for the flush ``out`` (pose samples taken
    first, unless not ``sample``); a failing writer is logged and skipped, so that the file
    is still finalised. Returns the failures as one-line messages."""
    if sample:
        buf.take_samples()
    failed: list[str] = []
    for part in parts:
        try:
            part(buf, out)
        except Exception as exc:  # keep the other parts
            log.exception("%s: could not write %s", buf.name, part.__name__)
            failed.append(f"{buf.name}: could not write {part.__name__} ({first_line(exc)})")
    return failed


@dataclass
class FileJob:
    """A file-only recording to write: the .rrd ``path``, the stream's application and
    recording ids, the layout and the buffered episode (``buf.start`` None: an episode
    that never started, written without data). ``calls``: the rows of the ``PREPARED``
    writers, captured already (:func:`prepare`); None: run every writer here."""

    path: str
    application_id: str
    recording_id: str
    spec: LayoutSpec
    buf: RecordingBuffer
    calls: list[Any] | None = None


def prepare(path: str, application_id: str, recording_id: str, spec: LayoutSpec,
            buf: RecordingBuffer) -> FileJob:
    """The job of a finished episode, its ``PREPARED`` writers run here (into a
    :class:`~mrta.recording.rows.Capture`): the writer process then only sends their rows,
    and receives no more of the buffer than the card, the scene, the poses and the task
    markers need (kinematic: the motion keyframes, which the writer samples; otherwise the
    pose samples as two arrays; the tasks as a table)."""
    b = replace(buf, pose_t=[], poses=[]) if buf.trace is not None else buf.sampled()
    if b.start is None:
        return FileJob(path, application_id, recording_id, spec, b)
    cap = Capture()
    write_parts(b, Flush(cap, -np.inf, np.inf, False), PREPARED,  # type: ignore[arg-type]
                sample=False)
    res = b.result
    slim = replace(b, auctions=[], completions=[], theta=[], queue=[], speed_t=[], speeds=[],
                   result=None if res is None else replace(res, completions=[], assignments={}))
    return FileJob(path, application_id, recording_id, spec, slim.without_tasks(), cap.calls)


def start_file(job: FileJob) -> tuple[rr.RecordingStream, list[str]]:
    """Open ``job``'s file, send the blueprint and every writer part; the stream (still
    to be finalised: :func:`finish_file`) and the messages of the writers that failed
    (:func:`write_parts`). Raises MrtaError if the file cannot be written."""
    path = Path(job.path)
    try:  # the file sink opens the file in rerun's own thread: fail here, with a reason
        path.open("wb").close()
    except OSError as exc:
        raise MrtaError(f"{path}: cannot write the recording ({exc.strerror})") from None
    rec = new_stream(job.application_id, job.recording_id, job.buf.name)
    try:
        try:
            rec.set_sinks(rr.FileSink(str(path)))
        except Exception as exc:  # rerun raises its own error types
            raise MrtaError(f"{path}: cannot open the recording ({first_line(exc)})") from None
        send_layout(rec, job.spec)
        failed: list[str] = []  # (a prepared writer's failure was logged where it ran)
        if job.buf.start is not None:
            out = Flush(rec, -np.inf, np.inf, False)
            if job.calls is None:
                failed += write_parts(job.buf, out)
            else:
                failed += write_parts(job.buf, out, HERE)
                replay(job.calls, out)
    except BaseException:
        rec.disconnect()
        raise
    return rec, failed


def finish_file(rec: rr.RecordingStream, path: str) -> None:
    """Flush ``rec`` and finalise its file (rerun encodes and writes the footer)."""
    try:
        rec.flush()
    except Exception as exc:
        raise MrtaError(f"{path}: cannot write the recording ({first_line(exc)})") from None
    finally:
        rec.disconnect()


def write_file(job: FileJob) -> list[str]:
    """Write ``job`` to its file and finalise it (footer); the messages of the writers
    that failed (:func:`write_parts`). Raises MrtaError if the file cannot be written."""
    rec, failed = start_file(job)
    finish_file(rec, job.path)
    return failed
