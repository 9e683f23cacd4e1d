"""One way to save and load plain data: named arrays in an ``.npz`` file with a JSON header.

Every file brachio writes goes through here, so that every one of them is

- **plain**: arrays stored by name with NumPy's ``savez`` (no pickles, read back with
  ``allow_pickle=False``), and the rest as one JSON text in an array named
  ``header``;
- **atomic**: written to a temporary file in the same folder, flushed to disk, then
  renamed onto the destination with :func:`os.replace`. A reader, or a kill during
  the save, sees either the previous file whole or the new one whole, never a
  truncated one; a save that fails leaves the previous file as it was;
- **checked before the work**: :func:`check_output_file` and
  :func:`check_output_dir` try the destination before a long run, so that a path that
  cannot be written is refused at once, not after the run.

Reading is as strict: whatever is wrong with a file (truncated, corrupted, not an
``.npz``, a header that is not JSON) is one :class:`~brachio.exceptions.FileFormatError`
naming the file.
"""

from __future__ import annotations

import json
import os
import uuid
from contextlib import contextmanager
from os import PathLike
from pathlib import Path
from typing import IO, Any, Iterator, Mapping

import numpy as np

from .exceptions import FileFormatError, ParamsError

HEADER = "header"
"""Name of the array that holds the JSON header."""


@contextmanager
def atomic_write(path: str | PathLike, mode: str = "wb") -> Iterator[IO]:
    """Open a temporary file next to ``path``; on success, rename it onto ``path``.

    The temporary file is created with the permissions a new file would get (0666
    less the umask), flushed and synced before the rename; on any error it is removed
    and ``path`` is left untouched.
    """
    path = Path(path)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    descriptor = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(descriptor, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as file:
            yield file
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


def save_npz(path: str | PathLike, arrays: Mapping[str, np.ndarray], header: Mapping[str, Any] | None = None) -> Path:
    """Write ``arrays`` (and ``header`` as JSON) to the ``.npz`` file ``path``, atomically.

    Args:
        path: Destination; kept as given (NumPy would append ``.npz`` to another suffix).
        arrays: Named arrays; none may be called ``header``.
        header: Plain JSON data (numbers, strings, lists, mappings), or None.

    Returns:
        The path written.
    """
    if HEADER in arrays:
        raise ParamsError("arrays", HEADER, "is the header's name, not an array's")
    payload = dict(arrays)
    if header is not None:
        payload[HEADER] = np.array(json.dumps(header))
    with atomic_write(path, "wb") as file:
        np.savez(file, **payload)
    return Path(path)


def write_text(path: str | PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_write(path, "w") as file:
        file.write(text)
    return Path(path)


def load_npz(path: str | PathLike) -> tuple[dict[str, np.ndarray], dict[str, Any] | None]:
    """Read an ``.npz`` file: its arrays (all read now, so a damaged member fails here) and its header.

    Returns:
        ``(arrays, header)``, ``header`` None when the file has none.

    Raises:
        FileNotFoundError, PermissionError, IsADirectoryError: The file cannot be opened.
        FileFormatError: The file is not a readable ``.npz``, or its header is not JSON.
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            if not hasattr(data, "files"):
                raise FileFormatError(path, "is a single .npy array, not an .npz archive")
            arrays = {name: data[name] for name in data.files}
    except (FileNotFoundError, PermissionError, IsADirectoryError, FileFormatError):
        raise
    except Exception as error:  # noqa: BLE001 - BadZipFile, EOFError, zlib.error, ValueError, ...
        raise FileFormatError(path, f"is not a readable .npz file ({type(error).__name__}: {error})") from None
    raw = arrays.pop(HEADER, None)
    if raw is None:
        return arrays, None
    try:
        header = json.loads(str(raw))
    except ValueError as error:
        raise FileFormatError(path, f"its header is not JSON ({error})") from None
    if not isinstance(header, dict):
        raise FileFormatError(path, f"its header is a {type(header).__name__}, not a JSON object")
    return arrays, header


def _probe(folder: Path, field: str, shown: Any) -> None:
    """Create and remove a file in ``folder``, or raise a ParamsError naming ``field``."""
    try:
        with atomic_write(folder / ".brachio-probe", "wb"):
            pass
        (folder / ".brachio-probe").unlink()
    except OSError as error:
        raise ParamsError(field, str(shown), f"cannot be written: {error.strerror or error}") from None


def check_output_dir(path: str | PathLike, field: str = "out", shown: Any = None) -> Path:
    """Create the folder ``path`` if needed and check that files can be written in it.

    Raises:
        ParamsError: ``path`` is a file, cannot be created, or is not writable; the
            message names ``field`` and the path.
    """
    folder = Path(path)
    shown = path if shown is None else shown
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ParamsError(field, str(shown), f"{folder} is a file, not a folder") from None
    except OSError as error:
        raise ParamsError(field, str(shown), f"{folder} cannot be created: {error.strerror or error}") from None
    _probe(folder, field, shown)
    return folder


def check_output_file(path: str | PathLike, field: str = "path") -> Path:
    """Check that the file ``path`` can be written (its folder is created if needed).

    Raises:
        ParamsError: ``path`` is a folder, or its folder cannot be created or written.
    """
    target = Path(path)
    if target.is_dir():
        raise ParamsError(field, str(path), "is a folder, not a file")
    parent = target.parent
    if parent.exists() and not parent.is_dir():
        raise ParamsError(field, str(path), f"{parent} is a file, not a folder")
    check_output_dir(parent, field, shown=path)
    return target


__all__ = ["HEADER", "atomic_write", "check_output_dir", "check_output_file", "load_npz", "save_npz", "write_text"]
