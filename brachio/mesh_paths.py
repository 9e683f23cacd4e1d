"""Where a URDF's meshes may come from: its own folder, the given package folders, installed robot data.

A URDF's ``<mesh filename=...>`` is a path that the viewer reads and, for a standalone
HTML file, embeds (base64) in a file meant to be shared. Left to itself, Pinocchio
looks ``package://NAME/...`` up in every folder it is given and follows ``..`` and
absolute paths, so a URDF could pull any readable file of the machine into the HTML,
or its first bytes into an error message. :func:`check_mesh_paths` refuses, before
any mesh is opened, a mesh path that

- contains ``..``, or is absolute (``/...`` or ``file:///...``) outside the allowed
  folders;
- resolves (symbolic links followed) outside the allowed folders: the URDF's own
  folder, the ``package_dirs`` given, and the installed packages' share folders
  (:func:`installed_share_dirs`: example-robot-data's).

By default (:func:`default_package_dirs`) a URDF file's meshes are looked up in its own
folder and in the installed share folders, no longer in every folder up to ``/``.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from os import PathLike
from pathlib import Path, PurePosixPath
from typing import Sequence

from .exceptions import URDFError


def installed_share_dirs() -> list[str]:
    """The share folders of installed robot-data packages (example-robot-data's), if installed."""
    try:
        import example_robot_data
    except ImportError:  # pragma: no cover - a test dependency
        return []
    robots = Path(example_robot_data.getModelPath("double_pendulum_description/urdf/double_pendulum.urdf"))
    return [os.fspath(robots.resolve().parents[1])]  # .../share/example-robot-data/robots -> .../share


def default_package_dirs(urdf_path: str | PathLike | None) -> list[str]:
    """The URDF file's own folder, then :func:`installed_share_dirs`."""
    own = [os.fspath(Path(urdf_path).resolve().parent)] if urdf_path is not None else []
    return own + installed_share_dirs()


def _inside(path: Path, roots: Sequence[Path]) -> bool:
    return any(path == root or root in path.parents for root in roots)


def check_mesh_paths(text: str, package_dirs: Sequence[str | PathLike], urdf_dir: str | PathLike | None) -> None:
    """Refuse a mesh path that climbs out with ``..`` or resolves outside the allowed folders.

    Args:
        text: The URDF's XML text.
        package_dirs: Folders searched for ``package://`` paths.
        urdf_dir: The URDF file's folder (relative paths), or None for a URDF string.

    Raises:
        URDFError: Naming the mesh path and the allowed folders (never the file's content).
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return  # not ours to report: Pinocchio's parser names the error
    roots = [Path(d).resolve() for d in package_dirs] + ([Path(urdf_dir).resolve()] if urdf_dir is not None else [])
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename") or ""
        if filename.startswith("package://"):
            relative = filename[len("package://") :]
            candidates = [Path(d) / relative for d in package_dirs]
        elif filename.startswith("file://"):
            relative = filename[len("file://") :]
            candidates = [Path(relative)]
        else:
            relative = filename
            base = Path(urdf_dir) if urdf_dir is not None else Path.cwd()
            candidates = [Path(filename) if os.path.isabs(filename) else base / filename]
        if ".." in PurePosixPath(relative).parts:
            raise URDFError(f"mesh {filename!r}: '..' is not allowed in a mesh path")
        for candidate in candidates:
            if candidate.exists() and not _inside(candidate.resolve(), roots):
                raise URDFError(
                    f"mesh {filename!r} resolves outside the allowed folders "
                    f"{[os.fspath(r) for r in roots]} (the URDF's folder, package_dirs, installed robot data)"
                )


__all__ = ["check_mesh_paths", "default_package_dirs", "installed_share_dirs"]
