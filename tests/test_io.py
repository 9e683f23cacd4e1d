"""Specification of brachio.io: plain .npz files with a JSON header, saved atomically, read strictly."""

import os

import numpy as np
import pytest

from brachio import ParamsError
from brachio.exceptions import FileFormatError
from brachio.io import check_output_dir, check_output_file, load_npz, save_npz, write_text


def test_arrays_and_header_round_trip(tmp_path):
    """Saved arrays and a JSON header load back as they were; a file without header gives None."""
    path = save_npz(tmp_path / "a.data", {"x": np.arange(3.0)}, {"status": "ok", "n": [1, None]})
    assert path.name == "a.data"  # the suffix is kept
    arrays, header = load_npz(path)
    np.testing.assert_array_equal(arrays["x"], [0.0, 1.0, 2.0])
    assert header == {"status": "ok", "n": [1, None]}
    assert load_npz(save_npz(tmp_path / "b.npz", {"y": np.ones(2)}))[1] is None


def test_a_failed_save_keeps_the_previous_file_and_leaves_no_temporary(tmp_path, monkeypatch):
    """A save interrupted after writing part of the new file leaves the old file whole and nothing else."""
    path = save_npz(tmp_path / "run.npz", {"x": np.zeros(4)}, {"v": 1})

    def broken(file, **arrays):
        file.write(b"PK\x03\x04 half a zip")
        raise KeyboardInterrupt  # a kill during the save

    monkeypatch.setattr(np, "savez", broken)
    with pytest.raises(KeyboardInterrupt):
        save_npz(path, {"x": np.ones(4)}, {"v": 2})
    monkeypatch.undo()
    arrays, header = load_npz(path)
    np.testing.assert_array_equal(arrays["x"], np.zeros(4))
    assert header == {"v": 1}
    assert sorted(os.listdir(tmp_path)) == ["run.npz"]


def test_a_saved_file_gets_the_usual_permissions(tmp_path):
    """The renamed temporary file has the mode a new file would have (0666 less the umask)."""
    umask = os.umask(0o022)
    try:
        path = write_text(tmp_path / "s.json", "{}\n")
    finally:
        os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o644 and path.read_text() == "{}\n"


@pytest.mark.parametrize(
    "damage",
    [
        lambda data: data[: len(data) // 2],  # truncated
        lambda data: data[:200] + bytes(100) + data[300:],  # corrupted in the middle
        lambda data: b"not an npz at all\n",
        lambda data: b"",
    ],
    ids=["truncated", "corrupted", "text", "empty"],
)
def test_a_damaged_file_is_one_file_format_error_naming_it(tmp_path, damage):
    """Whatever the damage, reading raises FileFormatError with the file's path, never a zip or EOF error."""
    path = save_npz(tmp_path / "run.npz", {"x": np.arange(1000.0)}, {"v": 1})
    path.write_bytes(damage(path.read_bytes()))
    with pytest.raises(FileFormatError, match="run.npz"):
        load_npz(path)


def test_a_header_that_is_not_json_is_named(tmp_path):
    """A header array that does not hold a JSON object is a FileFormatError."""
    np.savez(tmp_path / "h.npz", header=np.array("{not json"))
    with pytest.raises(FileFormatError, match="header is not JSON"):
        load_npz(tmp_path / "h.npz")


def test_output_paths_are_checked_before_any_work(tmp_path):
    """A folder onto a file, a file onto a folder, or an unwritable place: ParamsError naming the option."""
    (tmp_path / "file").write_text("x")
    with pytest.raises(ParamsError, match=r"--out = .*file.*is a file"):
        check_output_dir(tmp_path / "file", "--out")
    with pytest.raises(ParamsError, match=r"--json = .*is a folder"):
        check_output_file(tmp_path, "--json")
    with pytest.raises(ParamsError, match=r"--json = '/proc/brachio/bench.json'.*cannot be"):
        check_output_file("/proc/brachio/bench.json", "--json")
    assert check_output_dir(tmp_path / "new" / "deep").is_dir()
    assert os.listdir(tmp_path / "new" / "deep") == []  # the probe leaves nothing behind
