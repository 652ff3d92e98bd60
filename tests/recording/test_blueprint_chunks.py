"""The cached blueprint chunks: compacted (one chunk per entity, no log time) and still
the SDK's layout, component for component."""

from __future__ import annotations

from typing import Any

import pytest

from mrta.recording import blueprints
from mrta.recording import layout as L


def _state(chunks: list[Any]) -> dict[tuple[str, str], Any]:
    """Latest value of every (entity, component) in blueprint-timeline order."""
    rows = []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        cols = {n: batch.column(n).to_pylist() for n in batch.schema.names
                if n not in ("rerun.controls.RowId", "log_time")}
        for i in range(batch.num_rows):
            rows.append((cols["blueprint"][i], chunk.entity_path,
                         {k: v[i] for k, v in cols.items() if k != "blueprint" and v[i] is not None}))
    state: dict[tuple[str, str], Any] = {}
    for _, entity, comps in sorted(rows, key=lambda r: r[0]):
        for k, v in comps.items():
            state[(entity, k)] = v
    return state


@pytest.mark.parametrize("speeds", [False, True])
def test_compacted_blueprint_is_the_sdk_layout(speeds):
    from rerun.blueprint.api import create_in_memory_blueprint

    spec = L.LayoutSpec(6, 50.0, speeds, 3000.0)
    raw = blueprints._sdk_chunks(create_in_memory_blueprint(
        application_id="test-app", blueprint=L.episode_blueprint(spec)))
    compact = blueprints._compact(raw)
    entities = [c.entity_path for c in compact]
    assert len(entities) == len(set(entities)) < len(raw)  # one chunk per entity, fewer
    assert all("log_time" not in c.timeline_names for c in compact)
    assert _state(compact) == _state(raw)  # every entity's components, the same values


def test_recordings_use_the_compacted_blueprint():
    chunks = blueprints._chunks("test-app", L.LayoutSpec(3, 20.0, False, 900.0))
    entities = [c.entity_path for c in chunks]
    assert len(entities) == len(set(entities))
    assert all("log_time" not in c.timeline_names for c in chunks)


def test_chunks_at_other_blueprint_times_are_not_merged():
    """A second row of an entity logged at a later blueprint time keeps its time: the
    SDK's chunks are kept as they are."""
    import pyarrow as pa
    from rerun.blueprint.api import create_in_memory_blueprint
    from rerun.chunk import Chunk

    spec = L.LayoutSpec(6, 50.0, False, 3000.0)
    raw = blueprints._sdk_chunks(create_in_memory_blueprint(
        application_id="test-app", blueprint=L.episode_blueprint(spec)))
    paths = [c.entity_path for c in raw]
    k = next(i for i, p in enumerate(paths) if paths.count(p) > 1 and paths.index(p) < i)
    batch = raw[k].to_record_batch()
    i = batch.schema.get_field_index("blueprint")
    later = batch.set_column(i, batch.schema.field(i), pa.array([7], type=pa.int64()))
    chunks = [*raw[:k], *Chunk.from_record_batch(later), *raw[k + 1:]]
    assert blueprints._compact(chunks) is chunks
