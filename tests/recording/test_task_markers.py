"""Task markers at the edges of an episode: before any announcement (a live flush, an
episode interrupted at once) and with one open task."""

from __future__ import annotations

import numpy as np

from mrta.motion.base import Task
from mrta.recording import layout as L
from mrta.recording.buffer import Flush, RecordingBuffer
from mrta.recording.rows import Capture
from mrta.recording.writers import write_tasks
from mrta.records import EpisodeStart


def test_task_markers_before_and_after_the_first_announcement():
    start = EpisodeStart("naive", "kinematic", 20.0, np.zeros((2, 3)), np.ones(2),
                         (Task(0, 0, 1.0, 2.0, 5.0, 10.0), Task(1, 1, 3.0, 4.0, 5.0, 20.0)),
                         None)
    buf = RecordingBuffer("edge", 0, start=start)
    cap = Capture()
    write_tasks(buf, Flush(cap, -np.inf, np.inf, False))  # type: ignore[arg-type]
    assert cap.calls == []  # nothing announced yet: nothing to draw, and no error
    buf.task_events.append((10.0, 0, 0, -1))  # T0 announced at 10 s
    write_tasks(buf, Flush(cap, -np.inf, np.inf, False))  # type: ignore[arg-type]
    assert [c[0] for c in cap.calls] == [L.TASKS_OPEN]
    _, _, times, counts, fields = cap.calls[0]
    assert list(times) == [10.0] and list(counts) == [1]
    assert fields["labels"].to_pylist() == ["T0"]
    assert np.allclose(fields["positions"], [[1.0, 2.0, 0.05]])
