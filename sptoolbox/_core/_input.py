"""The one input layer: every file the toolbox reads (models, gains, data) goes through :func:`read_text` or
:func:`check_readable`, and JSON through :func:`loads_json`.

What it guarantees: only regular files are opened (a FIFO would block forever, a device such as ``/dev/zero`` never
ends), their size is bounded, text is UTF-8, and JSON is strict (a repeated key is refused instead of the last one
silently winning; nesting deep enough to exhaust the parser is a clear error naming the file). Standard library
only.
"""

from __future__ import annotations

import json
import os
import stat
from pathlib import Path
from typing import Any

from sptoolbox.errors import SptoolboxError

__all__ = ["MAX_DATA_BYTES", "MAX_MODEL_BYTES", "check_readable", "loads_json", "read_text"]

#: A model, design or gain file larger than this is not one (the largest built-in network file is ~1 MB).
MAX_MODEL_BYTES = 256 * 2**20
#: Trajectory records (CSV, NPZ) may be large, but not unbounded.
MAX_DATA_BYTES = 8 * 2**30

_KINDS = {stat.S_IFIFO: "a FIFO (named pipe)", stat.S_IFCHR: "a character device", stat.S_IFBLK: "a block device",
          stat.S_IFSOCK: "a socket", stat.S_IFDIR: "a directory"}


def check_readable(path: str | os.PathLike[str], *, what: str, error: type[SptoolboxError],
                   max_bytes: int = MAX_MODEL_BYTES, missing: str = "no such file",
                   expected: str | None = None) -> Path:
    """``path`` as a Path once it is known to be a regular file of at most ``max_bytes``; else ``error``.

    Parameters
    ----------
    path : path
    what : str
        What the file should be, for the message ("model file", "gain file", "data file").
    error : type
        The toolbox exception to raise (e.g. ``ModelFileError``, ``DataError``).
    max_bytes : int
    missing : str
        The message for a path that does not exist.
    expected : str, optional
        What the message says was expected instead of a directory, FIFO or device (default ``"a regular <what>"``),
        e.g. ``"a .toml or .json model file"``.
    """
    p = Path(path)
    try:
        st = p.stat()  # (follows a symbolic link: what matters is what it points to)
    except FileNotFoundError:
        raise error(f"{path}: {missing}") from None
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    if not stat.S_ISREG(st.st_mode):
        kind = _KINDS.get(stat.S_IFMT(st.st_mode), "not a regular file")
        raise error(f"{path}: is {kind}; expected {expected or 'a regular ' + what}")
    if st.st_size > max_bytes:
        raise error(f"{path}: {st.st_size:,} bytes, more than the {max_bytes:,} a {what} may have")
    return p


def read_text(path: str | os.PathLike[str], *, what: str, error: type[SptoolboxError],
              max_bytes: int = MAX_MODEL_BYTES, encoding: str = "utf-8", missing: str = "no such file",
              expected: str | None = None) -> str:
    """The text of a regular file of at most ``max_bytes`` (see :func:`check_readable`), decoded as ``encoding``."""
    p = check_readable(path, what=what, error=error, max_bytes=max_bytes, missing=missing, expected=expected)
    try:
        with open(p, "rb") as fh:
            raw = fh.read(max_bytes + 1)  # (bounded even if the file grows after the check)
    except OSError as exc:
        raise error(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    if len(raw) > max_bytes:
        raise error(f"{path}: more than the {max_bytes:,} bytes a {what} may have")
    try:
        return raw.decode(encoding)
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text (byte {exc.start}); expected a {what}") from None


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKeyError(key)
        out[key] = value
    return out


class _DuplicateKeyError(ValueError):
    def __init__(self, key: str) -> None:
        super().__init__(key)
        self.key = key


def loads_json(text: str, *, source: str, error: type[SptoolboxError]) -> Any:
    """Strict JSON: a repeated key in an object, or nesting too deep to parse, is ``error`` naming ``source``.

    A syntax error is ``error`` too, with its line and column.
    """
    try:
        return json.loads(text, object_pairs_hook=_no_duplicates)
    except _DuplicateKeyError as exc:
        raise error(f"{source}: not valid JSON: the key {exc.key!r} appears twice in one object (which value is "
                    "meant?)") from None
    except json.JSONDecodeError as exc:
        raise error(f"{source}: not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})") from None
    except RecursionError:
        raise error(f"{source}: not valid JSON: nested too deeply to read") from None
    except ValueError as exc:  # Python's cap on integer literals (4300 digits): no float is that large anyway
        raise error(f"{source}: cannot read a number in it ({str(exc).split(';')[0]}); write it as a float "
                    "such as 1e300, or smaller") from None
