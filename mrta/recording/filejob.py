"""Writing a recording from a buffered episode: the one code path of the writer parts.

:func:`write_parts` runs every writer (``series.PARTS`` / ``writers.PARTS``) on a
:class:`~mrta.recording.buffer.Flush`; the recorder calls it when streaming live, and
:func:`write_file` calls it in the recording writer process (:mod:`mrta.recording.writeproc`)
for a :class:`FileJob`, which carries everything a file-only recording needs.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import rerun as rr

from mrta.errors import MrtaError
from mrta.recording import series, writers
from mrta.recording.blueprints import send_layout
from mrta.recording.buffer import Flush, RecordingBuffer
from mrta.recording.layout import LayoutSpec

log = logging.getLogger(__name__)

#: the writers in the order they send (the episode card first)
PARTS = series.PARTS[:1] + writers.PARTS + series.PARTS[1:]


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


def write_parts(buf: RecordingBuffer, out: Flush) -> list[str]:
    """Run every writer on ``buf`` for the flush ``out`` (pose samples taken first); a
    failing writer is logged and skipped, so that the file is still finalised. Returns
    the failures as one-line messages."""
    buf.take_samples()
    failed: list[str] = []
    for part in PARTS:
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
    that never started, written without data)."""

    path: str
    application_id: str
    recording_id: str
    spec: LayoutSpec
    buf: RecordingBuffer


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
        failed = []
        if job.buf.start is not None:
            failed = write_parts(job.buf, Flush(rec, -np.inf, np.inf, False))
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
