"""Helpers of the recording tests: a pose counter, the rerun CLI, reading an .rrd back."""

from __future__ import annotations

import os
import re
import shutil
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pytest

from mrta.experiment.protocol import Cell
from mrta.observers import EpisodeObserver

CELL = Cell(2.0, 3)


class Counter(EpisodeObserver):
    """Counts the engine's on_poses calls; records the last theta of each robot."""

    def __init__(self, dt: float = 0.5) -> None:
        self.pose_sample_dt = dt
        self.poses = 0
        self.completions = 0
        self.last_theta: dict[int, float] = {}

    def on_poses(self, time: float, poses: np.ndarray) -> None:
        self.poses += 1

    def on_completion(self, record: Any) -> None:
        self.completions += 1

    def on_theta(self, time: float, robot: int, theta: float) -> None:
        self.last_theta[robot] = theta


def rerun_cli() -> str:
    """The ``rerun`` executable of the pinned SDK: the binary inside the ``rerun_cli``
    package when present (the ``rerun`` script next to the interpreter is a Python launcher
    that, on Ctrl-C, exits without waiting for the binary: a test's receiver would be left
    running), else the launcher next to this interpreter, else ``rerun`` on PATH."""
    try:
        import rerun_cli as package

        binary = Path(package.__file__).parent / "rerun"
        if binary.is_file() and os.access(binary, os.X_OK):
            return str(binary)
    except ImportError:
        pass
    here = Path(sys.executable).parent / "rerun"
    found = str(here) if here.exists() else shutil.which("rerun")
    if not found:
        pytest.skip("rerun CLI not found")
    return found


def read_rrd(path: Path, blueprint: bool = False) -> dict[str, dict[str, Any]]:
    """entity path -> {"rows": temporal rows, "static": bool, "columns": {name: [values]},
    "time": [sim_time s], "static_columns": {...}} (temporal rows sorted by time; a column
    missing from a chunk reads None). ``blueprint``: read the blueprint store instead."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    store = reader.blueprints()[0] if blueprint else reader.recordings()[0]
    acc: dict[str, dict[str, Any]] = defaultdict(lambda: {"rows": [], "static": False})
    for chunk in reader.stream(store=store).to_chunks():
        e = acc[chunk.entity_path]
        batch = chunk.to_record_batch()
        rb = {name: (col.cast(pa.int64()) if pa.types.is_temporal(col.type) else col).to_pylist()
              for name, col in zip(batch.schema.names, batch.columns, strict=True)
              if name != "rerun.controls.RowId"}
        if chunk.is_static:
            e["static"] = True
            for k, v in rb.items():
                e.setdefault("static_cols", {})[k] = v
            continue
        e["rows"] += [dict(zip(rb, vals)) for vals in zip(*rb.values())]
    out: dict[str, dict[str, Any]] = {}
    for path_, e in acc.items():
        rows = sorted(e["rows"], key=lambda r: r.get("sim_time") or 0)
        keys = list(dict.fromkeys(k for r in rows for k in r))
        cols = {k: [r.get(k) for r in rows] for k in keys}
        if "sim_time" in cols:
            cols["sim_time"] = [t * 1e-9 for t in cols["sim_time"]]
        out[path_] = {"rows": len(rows), "static": e["static"], "columns": cols,
                      "time": cols.get("sim_time", []), "static_columns": e.get("static_cols", {})}
    return out


_IDS = re.compile(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}"
                  r"|\[(?:\d{1,3}, ){15}\d{1,3}\]")  # uuids, as text or 16 bytes


def blueprint_rows(path: Path) -> list[str]:
    """Every row of the blueprint store as text (entity path and non-empty components),
    sorted, with the random view / container ids and the log time left out: equal for
    two files with the same layout written by different processes."""
    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    rows = []
    for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
        batch = chunk.to_record_batch()
        cols = {n: c.to_pylist() for n, c in zip(batch.schema.names, batch.columns, strict=True)
                if n not in ("rerun.controls.RowId", "log_time")}
        for vals in zip(*cols.values()):
            row = {k: v for k, v in zip(cols, vals) if v is not None}
            rows.append(_IDS.sub("*", f"{chunk.entity_path} {sorted(row.items())!r}"))
    return sorted(rows)


def store_kinds(path: Path) -> list[str]:
    """Kinds of the stores a viewer is told about (``StoreInfo`` messages, by ``rerun rrd
    print``): a blueprint whose store info is missing is in the file but not applied."""
    import subprocess

    out = subprocess.run([rerun_cli(), "rrd", "print", str(path)], capture_output=True,
                         text=True, timeout=60).stdout.splitlines()
    return [out[i + 2].strip().rstrip(",") for i, line in enumerate(out[:-2])
            if line.startswith("StoreInfo {")]
