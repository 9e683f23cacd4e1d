"""The results of a sweep on disk: a Parquet dataset written one run at a time.

``DIR/results.parquet`` is a folder of Parquet files, readable whole by
``pyarrow.parquet.read_table`` (or ``pandas.read_parquet``) as one table. Every
finished run is written at once as its own small file, by an atomic rename, so a
killed sweep loses no finished run and leaves no half-written file; :meth:`compact`
merges the small files into one, and a row read twice (a crash between the merge and
the removal of its parts) is counted once, by its ``case_id``.
"""

from __future__ import annotations

import os
import time
from os import PathLike
from pathlib import Path
from typing import Any, Iterable

import pyarrow as pa
import pyarrow.parquet as pq

from .cases import FIGURES

SCHEMA = pa.schema(
    [
        ("case_id", pa.string()),
        ("task", pa.string()),
        ("preset", pa.string()),
        ("axis", pa.string()),
        ("parameter", pa.string()),
        ("level", pa.int64()),
        ("value", pa.float64()),
        ("seed", pa.int64()),
        ("start", pa.string()),
        ("departure", pa.string()),
        ("success", pa.bool_()),
        ("reason", pa.string()),
        *[(name, pa.float64()) for name in FIGURES],
        ("figures", pa.string()),
        ("wall_time", pa.float64()),
        ("worker", pa.string()),
        ("finished_at", pa.float64()),
    ]
)
"""Columns of the results: the case, its outcome, its figures, where and when it ran."""


class ResultStore:
    """The Parquet results of one sweep in ``DIR/results.parquet``.

    Args:
        out_dir: The sweep's output folder (created if missing).
    """

    def __init__(self, out_dir: str | PathLike) -> None:
        self.path = Path(out_dir) / "results.parquet"
        self.path.mkdir(parents=True, exist_ok=True)

    def write(self, row: dict[str, Any]) -> Path:
        """Write one run's row as its own file; rewriting a case replaces its file."""
        target = self.path / f"run-{row['case_id']}.parquet"
        self._write([row], target)
        return target

    def _write(self, rows: list[dict[str, Any]], target: Path) -> None:
        # Hidden while written: pyarrow's datasets skip names starting with '.'.
        temporary = target.with_name(f".{target.name}.{os.getpid()}.tmp")
        pq.write_table(pa.Table.from_pylist(rows, schema=SCHEMA), temporary)
        os.replace(temporary, target)

    def files(self) -> list[Path]:
        """The Parquet files of the dataset."""
        return sorted(p for p in self.path.glob("*.parquet") if not p.name.startswith("."))

    def rows(self) -> list[dict[str, Any]]:
        """Every run written so far, one row per case (the latest when a case is there twice)."""
        by_id: dict[str, dict[str, Any]] = {}
        for path in self.files():
            for row in pq.read_table(path, schema=SCHEMA).to_pylist():
                previous = by_id.get(row["case_id"])
                if previous is None or row["finished_at"] >= previous["finished_at"]:
                    by_id[row["case_id"]] = row
        return sorted(by_id.values(), key=lambda r: (r["axis"], r["parameter"], r["level"], r["seed"], r["start"]))

    def done(self) -> set[str]:
        """The ``case_id`` of every run written."""
        return {row["case_id"] for row in self.rows()}

    def compact(self) -> Path | None:
        """Merge all files into one ``part-*.parquet``, then remove the merged ones."""
        files = self.files()
        if len(files) <= 1:
            return files[0] if files else None
        target = self.path / f"part-{time.time_ns()}.parquet"
        self._write(self.rows(), target)
        for path in files:
            path.unlink(missing_ok=True)
        return target

    def table(self) -> pa.Table:
        """All rows as one Arrow table."""
        return pa.Table.from_pylist(self.rows(), schema=SCHEMA)


def write_rows(out_dir: str | PathLike, rows: Iterable[dict[str, Any]]) -> ResultStore:
    """Write ``rows`` into the store of ``out_dir`` (one file each) and return it."""
    store = ResultStore(out_dir)
    for row in rows:
        store.write(row)
    return store


__all__ = ["ResultStore", "SCHEMA", "write_rows"]
