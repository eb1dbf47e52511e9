"""The trace's one-record-batch-per-chunk path writes the chunks ``send_columns`` would.

Both write real ``.rrd`` files with the installed rerun-sdk; the chunks read back must have the
same components, Arrow types, Rerun metadata, timelines and values, entity by entity.
"""

from __future__ import annotations

import numpy as np
from rerun.chunk import RrdReader

from flexbed.traces.rrd import ColumnBatch, rr, time_indexes

ENTITIES = {"plant/sensors/angles": 2, "plant/time": 1, "controller/internals/gains": 5}


def _chunks(path) -> dict[str, dict[str, tuple]]:
    """``{entity: {column: (type, rerun:component, values)}}`` of every temporal chunk."""
    out: dict[str, dict[str, tuple]] = {}
    for chunk in RrdReader(path).stream().to_chunks():
        rb = chunk.to_record_batch()
        cols = {}
        for f in rb.schema:
            if f.name == "rerun.controls.RowId":
                continue
            meta = dict(f.metadata or {})
            keys = (b"rerun:kind", b"rerun:component", b"rerun:archetype", b"rerun:component_type")
            cols[f.name] = (str(f.type), tuple(meta.get(k) for k in keys),
                            rb.column(f.name).to_pylist())  # fmt: skip
        out[chunk.entity_path] = cols
    return out


def _write(path, how: str, t, step, data, poses) -> None:
    rec = rr.RecordingStream("flexbed", send_properties=False)
    rec.save(path)
    if how == "batch":
        batch = ColumnBatch(t, step)
        for entity, values in data.items():
            batch.scalars(entity, values)
        batch.columns("world/link", rr.Transform3D.columns(**poses))
        batch.send(rec)
    else:
        indexes = time_indexes(t, step)
        for entity, values in data.items():
            rec.send_columns(entity, indexes=indexes, columns=rr.Scalars.columns(scalars=values))
        rec.send_columns("world/link", indexes=indexes, columns=rr.Transform3D.columns(**poses))
    rec.flush()
    rec.disconnect()


def test_one_batch_gives_the_chunks_of_one_send_columns_per_entity(tmp_path):
    rng = np.random.default_rng(3)
    n = 257
    t = np.arange(n) * 1e-4 + 0.1  # not exact in binary: the ns rounding is exercised
    step = np.arange(n, dtype=np.int64) + 1000
    data = {e: rng.standard_normal((n, k)) for e, k in ENTITIES.items()}
    q = rng.standard_normal((n, 4))
    poses = {"translation": rng.standard_normal((n, 3)),
             "quaternion": q / np.linalg.norm(q, axis=1, keepdims=True)}  # fmt: skip
    _write(tmp_path / "batch.rrd", "batch", t, step, data, poses)
    _write(tmp_path / "cols.rrd", "cols", t, step, data, poses)
    got, want = _chunks(tmp_path / "batch.rrd"), _chunks(tmp_path / "cols.rrd")
    assert set(got) == set(want) == {f"/{e}" for e in [*ENTITIES, "world/link"]}
    for entity, cols in want.items():
        assert got[entity].keys() == cols.keys(), entity
        for name, (typ, meta, values) in cols.items():
            assert got[entity][name][:2] == (typ, meta), (entity, name)
            assert got[entity][name][2] == values, (entity, name)  # bit for bit
    angles = np.array(got["/plant/sensors/angles"]["Scalars:scalars"][2])
    np.testing.assert_array_equal(angles, data["plant/sensors/angles"])


def test_a_selection_of_columns_is_sent_as_its_own_rows(tmp_path):
    """A non-contiguous column selection (``values[:, cols]``) is laid out row by row."""
    values = np.arange(30.0).reshape(6, 5)[:, [4, 0, 2]]
    rec = rr.RecordingStream("flexbed", send_properties=False)
    rec.save(tmp_path / "sel.rrd")
    batch = ColumnBatch(np.arange(6) * 0.5, np.arange(6))
    batch.scalars("a/b", values)
    batch.send(rec)
    rec.flush()
    rec.disconnect()
    back = _chunks(tmp_path / "sel.rrd")["/a/b"]["Scalars:scalars"][2]
    np.testing.assert_array_equal(np.array(back), values)


def test_the_cost_split_writes_the_run_again_after_itself():
    """The long file of ``flexbed bench``'s per-step part: the recorded rows again and
    again, each copy after the previous one on both timelines, the values unchanged."""
    from flexbed.traces.recording import Chunk
    from flexbed.traces.rrd_cost import _repeated

    v = np.arange(8.0).reshape(4, 2)
    chunks = [Chunk(np.array([0.0, 0.1]), np.array([0, 1]), {"g": v[:2]}),
              Chunk(np.array([0.2, 0.3]), np.array([2, 3]), {"g": v[2:]})]  # fmt: skip
    out = _repeated(chunks, 3)
    t = np.concatenate([c.time for c in out])
    step = np.concatenate([c.step for c in out])
    np.testing.assert_array_equal(step, np.arange(12))
    np.testing.assert_allclose(t, np.arange(12) * 0.1, atol=1e-12)
    np.testing.assert_array_equal(np.concatenate([c.values["g"] for c in out]), np.tile(v, (3, 1)))
