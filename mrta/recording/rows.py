"""Column helpers shared by the writers: time columns, Arrow polylines, windowed rows."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import rerun as rr

from mrta.recording import layout as L

if TYPE_CHECKING:  # pragma: no cover
    from mrta.recording.buffer import Flush


def tcol(times: Sequence[float] | np.ndarray) -> list[rr.TimeColumn]:
    """The ``sim_time`` index column (s)."""
    return [rr.TimeColumn(L.TIMELINE, duration=np.asarray(times, dtype=np.float64))]


def strips_array(segs: np.ndarray) -> pa.Array:
    """(k, p, 3) polylines of p points as the Arrow list array rerun stores (no Python
    loop per strip, unlike ``LineStrips3D.columns`` on a numpy array)."""
    k, pts = segs.shape[0], segs.shape[1]
    dtype = rr.components.LineStrip3DBatch._ARROW_DATATYPE
    flat = pa.array(np.ascontiguousarray(segs, dtype=np.float32).reshape(-1), type=pa.float32())
    values = pa.FixedSizeListArray.from_arrays(flat, type=dtype.value_type)
    offsets = pa.array(np.arange(0, (k + 1) * pts, pts, dtype=np.int32))
    return pa.ListArray.from_arrays(offsets, values, type=dtype)


def send_rows(out: Flush, path: str, archetype: Any, times: Sequence[float] | np.ndarray,
              counts: Sequence[int] | np.ndarray | None = None, **fields: Any) -> None:
    """Send the rows of ``times`` that fall in the window of the flush ``out``.

    counts: instances per row (None: one per row, unpartitioned); fields: flat
    per-instance arrays (numpy, Arrow or lists) passed to ``archetype.columns``.
    """
    t = np.asarray(times, dtype=np.float64)
    mask = out.window(t)
    if not mask.any():
        return
    if counts is None:
        sel = {k: _take(v, mask) for k, v in fields.items()}
        out.rec.send_columns(path, indexes=tcol(t[mask]), columns=archetype.columns(**sel))
        return
    c = np.asarray(counts, dtype=np.int64)
    inst = np.repeat(mask, c)
    sel = {k: _take(v, inst) for k, v in fields.items()}
    out.rec.send_columns(path, indexes=tcol(t[mask]),
                       columns=archetype.columns(**sel).partition(c[mask]))


def _take(v: Any, mask: np.ndarray) -> Any:
    if mask.all():
        return v
    if isinstance(v, pa.Array):
        return v.filter(pa.array(mask))
    if isinstance(v, np.ndarray):
        return v[mask]
    return [x for x, keep in zip(v, mask) if keep]
