"""A recording's content as a digest per entity and component column: the rows (how many,
their ``sim_time`` in whole nanoseconds) and their values rounded to float32 (text as is),
read back with rerun's own reader. Two recordings of the same session hold the same content
when their digests are equal; row ids, ``log_time`` and the recording's properties (its
start time) differ from run to run and are left out."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np

SKIPPED = ("rerun.controls.RowId", "sim_time", "wall_time", "log_time", "log_tick")
"""Columns not compared: row ids and timelines (``sim_time`` orders the rows)."""


def _values(column: Any) -> list[bytes]:
    """The leaves of an arrow column (lists flattened, their lengths kept) as bytes."""
    import pyarrow as pa
    import pyarrow.compute as pc

    parts: list[bytes] = []
    arr = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    while pa.types.is_list(arr.type) or pa.types.is_large_list(arr.type) \
            or pa.types.is_fixed_size_list(arr.type):
        if not pa.types.is_fixed_size_list(arr.type):
            parts.append(np.asarray(pc.fill_null(pc.list_value_length(arr), -1),
                                    dtype=np.int64).tobytes())
        arr = arr.flatten()
    if pa.types.is_string(arr.type) or pa.types.is_large_string(arr.type):
        parts.append("\x00".join(s or "" for s in arr.to_pylist()).encode())
    elif pa.types.is_boolean(arr.type) or pa.types.is_integer(arr.type):
        parts.append(np.asarray(arr.cast(pa.int64()).fill_null(-1), dtype=np.int64).tobytes())
    elif pa.types.is_floating(arr.type):
        parts.append(np.asarray(arr.fill_null(np.nan), dtype=np.float64)
                     .astype(np.float32).tobytes())
    else:  # structs, unions, durations: their text
        parts.append(repr(arr.to_pylist()).encode())
    return parts


def content_digest(path: Path) -> dict[str, str]:
    """``"ENTITY COMPONENT"`` -> ``"ROWS:SHA"`` for every temporal and static column of the
    recording's first store (rows of an entity in ``sim_time`` order, stable)."""
    import pyarrow as pa
    import rerun.chunk as rc

    store = rc.RrdReader(str(path)).store()
    out: dict[str, str] = {}
    for entity in sorted(store.schema().entity_paths()):
        if entity.startswith("/__"):
            continue
        tables = [pa.Table.from_batches([ch.to_record_batch()])
                  for ch in store.stream().filter(content=entity).to_chunks()]
        by_column: dict[str, list[tuple[Any, Any]]] = {}
        for table in tables:
            times = (np.asarray(table.column("sim_time").cast(pa.int64()).fill_null(-1))
                     if "sim_time" in table.schema.names else np.full(table.num_rows, -1))
            for name in table.schema.names:
                if name in SKIPPED:
                    continue
                by_column.setdefault(name, []).append((times, table.column(name)))
        for name, pieces in by_column.items():
            times = np.concatenate([t for t, _ in pieces])
            column = pa.concat_arrays([c.combine_chunks() for _, c in pieces])
            order = np.argsort(times, kind="stable")
            h = hashlib.sha256(times[order].tobytes())
            for part in _values(column.take(pa.array(order))):
                h.update(part)
            out[f"{entity} {name}"] = f"{len(times)}:{h.hexdigest()[:16]}"
    return out


def main() -> None:
    """Write the digest of the square's recording (tests/test_recording_square.py) to
    tests/data/recording_square_content.json: for a change to what the simulation does,
    after checking that the recording itself is recorded as before."""
    import json
    import tempfile

    from tests.test_recording_square import ROOT, ROUND3, record_square

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "square.rrd"
        record_square(path, profile=str(ROUND3))  # the profile the test's fixture uses
        digest = content_digest(path)
    out = ROOT / "tests" / "data" / "recording_square_content.json"
    out.write_text(json.dumps(digest, indent=1, sort_keys=True))
    print(f"{out}: {len(digest)} columns")


if __name__ == "__main__":
    main()
