"""The results table of a batch: its columns, the running journal, results.parquet and results.csv."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ._task import SUMMARY_KEYS, step_prefix, Row

if TYPE_CHECKING:
    from ..pipeline import Step

JOURNAL = "rows.jsonl"
"""Rows as they arrive, one JSON object a line, in ``OUT/.meshforge-batch/`` (what ``--resume`` reads)."""

_FIRST = [("path", "string"), ("output", "string"), ("status", "string"), ("error", "string"),
          ("size", "int64"), ("checksum", "string"), ("retried", "bool"), ("worker", "string"),
          ("seconds", "float64"), ("load_seconds", "float64"), ("save_seconds", "float64")]
_SUMMARY_TYPES = {"vertices": "int64", "faces": "int64", "components": "int64", "boundary_loops": "int64",
                  "manifold": "bool", "oriented": "bool", "closed": "bool"}


def columns(steps: Sequence[Step]) -> list[tuple[str, str]]:
    """(name, arrow type) of every column, for a pipeline of ``steps``."""
    out = list(_FIRST)
    out += [(f"in_{k}", _SUMMARY_TYPES[k]) for k in SUMMARY_KEYS]
    for step in steps:
        prefix = step_prefix(step.index, step.command)
        out += [(f"{prefix}_seconds", "float64"), (f"{prefix}_vertices", "int64"), (f"{prefix}_faces", "int64")]
    out += [(f"out_{k}", _SUMMARY_TYPES[k]) for k in SUMMARY_KEYS]
    out.append(("steps", "string"))
    return out


def read_journal(folder: Path) -> dict[str, Row]:
    """The last row of every path in the journal (a cut-off last line is ignored)."""
    rows: dict[str, Row] = {}
    path = folder / JOURNAL
    if not path.exists():
        return rows
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and "path" in row:
            rows[row["path"]] = row
    return rows


class Journal:
    """Append-only rows file, flushed after every row (an interrupted batch keeps what it did)."""

    def __init__(self, folder: Path, *, append: bool):
        folder.mkdir(parents=True, exist_ok=True)
        self.path = folder / JOURNAL
        self._handle = open(self.path, "a" if append else "w", encoding="utf-8")

    def add(self, row: Row) -> None:
        self._handle.write(json.dumps(row, allow_nan=False) + "\n")
        self._handle.flush()

    def close(self) -> None:
        self._handle.close()


def write_tables(rows: list[Row], schema: list[tuple[str, str]], folder: Path) -> list[str]:
    """Write ``results.csv`` and (with pyarrow) ``results.parquet`` atomically; the paths written."""
    from ..io import atomic_write

    names = [name for name, _ in schema]
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=names, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in names})
    written = []
    with atomic_write(folder / "results.csv") as handle:
        handle.write(text.getvalue().encode("utf-8"))
    written.append(str(folder / "results.csv"))
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return written
    types = {"string": pa.string(), "int64": pa.int64(), "float64": pa.float64(), "bool": pa.bool_()}
    arrow_schema = pa.schema([(name, types[kind]) for name, kind in schema])
    table = pa.Table.from_pylist([{k: row.get(k) for k in names} for row in rows], schema=arrow_schema)
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    with atomic_write(folder / "results.parquet") as handle:
        handle.write(sink.getvalue().to_pybytes())
    written.append(str(folder / "results.parquet"))
    return written
