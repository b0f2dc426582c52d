"""Checks of output paths, made before any work so that a refusal costs a second, not a long computation.

The writers check again when they write (atomically, never clobbering without ``force``); these checks only move
the failure to the start of a command. Standard library only.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from sptoolbox.errors import OutputError

__all__ = ["check_output", "check_output_folder"]


def check_output(path: str | os.PathLike[str], force: bool, what: str = "output file") -> None:
    """Refuse an output that exists (without ``force``) or whose folder is missing, before any work is done.

    Parameters
    ----------
    path : path
        The file to be written.
    force : bool
        Whether an existing file may be replaced.
    what : str, default "output file"
        What the file is, for the message (``"data file"``, ``"figure"``).

    Raises
    ------
    OutputError
        ``path`` is a directory or a symbolic link, exists without ``force``, or its folder does not exist or
        cannot be written.
    """
    if os.path.isdir(path):
        raise OutputError(f"{path}: is a directory; expected the name of the {what} to write")
    if str(path).endswith(("/", os.sep)):
        # (``a.csv/`` names a folder; the writer would drop the slash and write, or replace, the file a.csv)
        raise OutputError(f"{path}: ends with a slash, which names a folder; expected the name of the {what}")
    _refuse_link(path, what)
    if os.path.exists(path) and not force:
        raise OutputError(f"{path} already exists; pass --force to replace it (or choose another {what})")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise OutputError(f"cannot write {path}: folder {folder} does not exist")
    _check_writable(folder, path)


def _refuse_link(path: str | os.PathLike[str], what: str) -> None:
    """A symbolic link is not replaced by a file (the atomic rename would drop the user's link): the user names
    the target instead, which says that the target is what is meant."""
    if os.path.islink(path):
        raise OutputError(f"{path}: is a symbolic link (to {os.readlink(path)}); refusing to replace the link "
                          f"with the {what}: give the target's path, or remove the link")


def _check_writable(folder: str | os.PathLike[str], path: str | os.PathLike[str]) -> None:
    """Refuse a folder the process cannot create files in (permissions, a read-only filesystem: access(2) reports
    EROFS too), before the computation rather than after it."""
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write {path}: folder {folder} is not writable (permissions or a read-only "
                          "filesystem)")


def check_output_folder(folder: str | os.PathLike[str], names: Mapping[str, str], force: bool,
                        label: str = "--out") -> dict[str, Path]:
    """The files ``names`` (key -> file name) inside ``folder``, checked before they are written.

    ``folder`` may be missing (the caller creates it), but its parent must exist: a mistyped path is refused, not
    created. ``folder`` itself may be a link to a folder (files are written inside it, the link stays).

    Parameters
    ----------
    folder : path
    names : mapping of str to str
        Key -> file name inside ``folder``.
    force : bool
        Whether existing files may be replaced.
    label : str, default "--out"
        How the messages name the folder (``"--out DIR"``).

    Returns
    -------
    dict of str to Path
        Key -> path of the file.

    Raises
    ------
    OutputError
        ``folder`` is not a directory, its parent is missing, it (or the parent it would be created in) cannot be
        written, or one of the files is a symbolic link or exists without ``force``.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{label} {folder}: exists and is not a directory")
    if not folder.exists():
        if folder.is_symlink():
            raise OutputError(f"{label} {folder}: is a symbolic link to a missing folder ({os.readlink(folder)})")
        if not folder.resolve().parent.is_dir():
            raise OutputError(f"{label} {folder}: its parent folder {folder.resolve().parent} does not exist")
        _check_writable(folder.resolve().parent, folder)
    else:
        _check_writable(folder, folder)
    paths = {key: folder / name for key, name in names.items()}
    for p in paths.values():
        _refuse_link(p, "file")
        if p.is_dir():  # (it failed only after the computation, naming the temporary file)
            raise OutputError(f"{p}: is a directory; the command writes a file of that name in {label} {folder}")
    existing = [str(p) for p in paths.values() if p.exists()]
    if existing and not force:
        raise OutputError(f"{existing[0]}: exists; refusing to overwrite it (pass --force)")
    return paths
