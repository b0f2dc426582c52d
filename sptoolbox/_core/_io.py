"""The one atomic file write of the toolbox, and groups of files written all or nothing.

A file is written to a fresh name in its own folder (so the final rename is atomic), flushed and fsync'ed, then
moved into place with :func:`os.replace` (or, without ``overwrite``, a hard link that fails if the target
appeared meanwhile). On any error the temporary file is removed, so nothing half-written remains, and the error
names the user's path, not the temporary one.

Inside :func:`all_or_nothing`, the writes of several files (``gap --out``: the CSV, the figure, the JSON) only
reach their temporary files; the renames happen together when the block ends without an error. A full disk while
the third file is written so leaves none of them, not two of three that a rerun would then refuse to replace.

The temporary file is created exclusively under a random name rather than with :func:`tempfile.mkstemp`:
mkstemp makes the file 0600 and the rename would hand those permissions to the user's file instead of the
usual umask ones. Standard library only.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import secrets
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from sptoolbox.errors import OutputError, SptoolboxError, WriteError

__all__ = ["all_or_nothing", "write_atomic"]

# Errors of the user's request (exit status 2 on the CLI): the folder cannot be written. Everything else while
# writing (a full disk, an I/O error) is a WriteError (exit status 1).
_REFUSED = (errno.EACCES, errno.EPERM, errno.EROFS)


@dataclass
class _Pending:
    """A file written to its temporary name, to be moved into place when its group commits."""

    tmp: Path
    path: Path
    overwrite: bool
    error: type[SptoolboxError]
    message: str


@dataclass
class _Group:
    pending: list[_Pending] = field(default_factory=list)


_GROUP: contextvars.ContextVar[_Group | None] = contextvars.ContextVar("sptoolbox_write_group", default=None)


def write_atomic(
    path: str | os.PathLike[str],
    payload: bytes | Callable[[Path], None],
    *,
    overwrite: bool,
    exists_message: str | None = None,
    error: type[SptoolboxError] = OutputError,
) -> Path:
    """Write ``payload`` to ``path`` atomically.

    Parameters
    ----------
    path : path
        The file to write.
    payload : bytes or callable
        Its whole content, or a function that writes the temporary file named by its argument (e.g. a figure's
        ``savefig``).
    overwrite : bool
        Whether an existing file may be replaced. Without it, a file that exists (or appears while writing) is
        never clobbered.
    exists_message : str, optional
        Message of the error raised when ``path`` exists without ``overwrite``; default
        ``"{path} already exists; pass --force to replace it"``.
    error : SptoolboxError subclass, default OutputError
        The toolbox error raised for an existing file, a missing folder or one that cannot be written (callers
        that document a subclass of their own, e.g. :class:`~sptoolbox.errors.ModelFileError`, pass it).

    Returns
    -------
    Path
        The path written (inside :func:`all_or_nothing`: the path it will have when the group commits).

    Raises
    ------
    error
        ``path`` exists without ``overwrite``, its folder does not exist, or the folder cannot be written
        (permissions, a read-only filesystem).
    WriteError
        Writing failed on a valid request (disk full, I/O error); nothing is left behind.
    """
    path = Path(path)
    message = exists_message if exists_message is not None else f"{path} already exists; pass --force to replace it"
    if path.exists() and not overwrite:
        raise error(message)
    folder = path.parent
    if not folder.is_dir():
        raise error(f"cannot write {path}: folder {folder} does not exist")
    tmp = folder / f".{path.name}.{secrets.token_hex(6)}.tmp"
    try:
        fh = open(tmp, "xb")  # outside the clean-up below: if creation fails there is nothing of ours to remove
    except OSError as exc:
        raise _named(exc, path, error) from exc
    group = _GROUP.get()
    try:
        with fh:
            if not callable(payload):
                fh.write(payload)
        if callable(payload):
            payload(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        if group is not None:
            group.pending.append(_Pending(tmp, path, overwrite, error, message))
            return path
        _move(_Pending(tmp, path, overwrite, error, message))
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError) and not isinstance(exc, SptoolboxError) and _about(exc, tmp):
            raise _named(exc, path, error) from exc
        raise
    return path


@contextlib.contextmanager
def all_or_nothing() -> Iterator[None]:
    """Write every file of the block, or none of them.

    The :func:`write_atomic` calls inside the block (also those made by library functions such as a result's
    ``to_csv`` or a figure's writer) write their temporary files; when the block ends without an error they are
    moved into place together, and on any error (or SIGTERM, Ctrl-C) every temporary file is removed.

    Raises
    ------
    OutputError
        A file appeared meanwhile at a path written without ``overwrite`` (no file of the group is moved then).
    """
    group = _Group()
    token = _GROUP.set(group)
    try:
        yield
        _GROUP.reset(token)
        token = None
        # First refuse a clobber of any member, then move them all: a refusal leaves none of them in place.
        for p in group.pending:
            if not p.overwrite and p.path.exists():
                raise p.error(p.message)
        for p in group.pending:
            _move(p)
    except BaseException:
        for p in group.pending:
            if p.tmp.exists():
                p.tmp.unlink(missing_ok=True)
        raise
    finally:
        if token is not None:
            _GROUP.reset(token)


def _move(p: _Pending) -> None:
    if p.overwrite:
        os.replace(p.tmp, p.path)
    else:
        _move_no_clobber(p.tmp, p.path, p.error, p.message)


def _about(exc: OSError, tmp: Path) -> bool:
    """Whether ``exc`` is about the temporary file (or names no file: a write or an fsync on it)."""
    names = {str(n) for n in (exc.filename, exc.filename2) if n is not None}
    return not names or str(tmp) in names or any(n.endswith(tmp.name) for n in names)


def _named(exc: OSError, path: Path, error: type[SptoolboxError]) -> SptoolboxError:
    """The toolbox error for a failed write, naming the user's ``path`` (not the temporary file)."""
    reason = exc.strerror or str(exc)
    if exc.errno in _REFUSED:
        return error(f"cannot write {path}: {reason} (folder {path.parent})")
    return WriteError(f"cannot write {path}: {reason}; nothing was written")


def _move_no_clobber(tmp: Path, path: Path, error: type[SptoolboxError], message: str) -> None:
    """Move ``tmp`` to ``path`` unless ``path`` exists, leaving no window for another writer to slip in."""
    try:
        # A hard link fails atomically if the target exists, unlike os.replace.
        os.link(tmp, path)
    except FileExistsError:
        raise error(message) from None
    except OSError:
        # Filesystems without hard links: check, then replace (a tiny race, but never a torn file).
        if path.exists():
            raise error(message) from None
        os.replace(tmp, path)
        return
    os.unlink(tmp)
