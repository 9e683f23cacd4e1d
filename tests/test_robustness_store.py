"""The Parquet results of a sweep (brachio.robustness.store)."""

import math

import pyarrow.parquet as pq

from brachio.robustness.cases import FIGURES
from brachio.robustness.store import ResultStore


def _row(case_id, success=True, finished_at=1.0, level=0):
    row = dict(case_id=case_id, task="reach", preset="", axis="delay", parameter="", level=level, value=0.0,
               seed=0, start="paper-1", departure="Delay(delay=0.0)", success=success, reason="",
               figures="{}", wall_time=0.5, worker="here", finished_at=finished_at)  # fmt: skip
    row.update({name: math.nan for name in FIGURES})
    return row


def test_each_run_is_readable_as_soon_as_it_is_written(tmp_path):
    """A written row is in the dataset at once, readable by pyarrow as one table."""
    store = ResultStore(tmp_path)
    store.write(_row("a"))
    store.write(_row("b", success=False, level=1))
    assert store.done() == {"a", "b"}
    assert pq.read_table(tmp_path / "results.parquet").num_rows == 2


def test_compaction_keeps_every_row_once(tmp_path):
    """Compaction merges the files into one, and a case written twice counts once, its latest row."""
    store = ResultStore(tmp_path)
    store.write(_row("a", success=False, finished_at=1.0))
    store.write(_row("b"))
    store.compact()
    store.write(_row("a", success=True, finished_at=2.0))  # rerun of a: a file next to the merged one
    rows = {row["case_id"]: row for row in store.rows()}
    assert len(store.rows()) == 2 and rows["a"]["success"]
    store.compact()
    assert len(store.files()) == 1 and store.table().num_rows == 2


def test_half_written_files_are_ignored(tmp_path):
    """A temporary file left by a killed writer is not part of the results."""
    store = ResultStore(tmp_path)
    store.write(_row("a"))
    (store.path / ".run-x.parquet.123.tmp").write_bytes(b"PAR1 broken")
    assert store.done() == {"a"} and pq.read_table(store.path).num_rows == 1
