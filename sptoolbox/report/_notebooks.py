"""The teaching notebooks: marimo notebooks shipped with the package (``examples/notebooks/`` in the source tree).

Each notebook is a plain Python file: ``python FILE`` runs it as a script, ``sptoolbox teach NAME`` (``marimo run``)
serves it as a web app. This module only finds them; it imports neither marimo nor the notebooks.
"""

from __future__ import annotations

import dataclasses
import os
import re
from pathlib import Path

from ..errors import NotebookError

__all__ = ["NOTEBOOK_DIR", "Notebook", "find_notebook", "notebooks"]

#: Where the bundled notebooks are (in the source tree a link to ``examples/notebooks``).
NOTEBOOK_DIR = Path(__file__).resolve().parent.parent / "notebooks"
# A notebook file is small; anything far larger is not one (and is not read whole).
_MAX_BYTES = 1_000_000
_TITLE = re.compile(r"""app_title\s*=\s*["']([^"']+)["']""")


@dataclasses.dataclass(frozen=True)
class Notebook:
    """One teaching notebook.

    Attributes
    ----------
    name : str
        The file's stem, e.g. ``"02_algorithm1"``; ``sptoolbox teach`` also accepts its number (``02`` or ``2``)
        or the part after the number (``algorithm1``).
    title : str
        The app title it shows.
    path : pathlib.Path
    """

    name: str
    title: str
    path: Path


def _read_notebook(path: Path) -> str:
    """The text of a marimo notebook file, or NotebookError naming what is wrong with it."""
    try:
        st = path.stat()
    except FileNotFoundError:
        raise NotebookError(f"notebook {path}: no such file") from None
    if not path.is_file():
        raise NotebookError(f"notebook {path}: not a regular file; expected a marimo notebook (.py)")
    if st.st_size > _MAX_BYTES:
        raise NotebookError(f"notebook {path}: {st.st_size:,} bytes, larger than a notebook "
                            f"({_MAX_BYTES:,} at most); expected a marimo notebook (.py)")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise NotebookError(f"notebook {path}: not UTF-8 text; expected a marimo notebook (.py)") from None
    if "marimo.App(" not in text:
        raise NotebookError(f"notebook {path}: not a marimo notebook (it defines no marimo.App)")
    try:
        compile(text, str(path), "exec")  # (compiled, not run: a syntax error is bad input, found before serving)
    except SyntaxError as exc:
        raise NotebookError(f"notebook {path}: line {exc.lineno}: {exc.msg}; fix the file first") from None
    except ValueError as exc:  # (a NUL byte)
        raise NotebookError(f"notebook {path}: not Python source ({exc})") from None
    return text


def notebooks() -> list[Notebook]:
    """The bundled teaching notebooks, in course order.

    Returns
    -------
    list of Notebook
        Empty when the package was installed without them.
    """
    if not NOTEBOOK_DIR.is_dir():
        return []
    out = []
    for path in sorted(NOTEBOOK_DIR.glob("[0-9]*.py")):
        match = _TITLE.search(_read_notebook(path))
        out.append(Notebook(path.stem, match.group(1) if match else path.stem, path))
    return out


def find_notebook(notebook: str | os.PathLike[str]) -> Path:
    """The file of a bundled notebook, found by name, or a notebook file given by its path.

    Parameters
    ----------
    notebook : str or path-like
        A bundled notebook's name (``02_algorithm1``), number (``02``, ``2``) or topic (``algorithm1``); or the
        path of a marimo notebook file.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    NotebookError
        No bundled notebook of that name, or the path is not a readable marimo notebook.
    """
    text = os.fspath(notebook)
    path = Path(text)
    if os.sep in text or "/" in text or path.suffix == ".py":
        _read_notebook(path)
        return path
    key = text.strip().lower()
    bundled = notebooks()
    for nb in bundled:
        number, _, topic = nb.name.partition("_")
        if key in (nb.name.lower(), number, number.lstrip("0"), topic.lower()):
            return nb.path
    if not bundled:
        raise NotebookError(f"no notebook {text!r}: this installation has no bundled notebooks "
                            f"({NOTEBOOK_DIR} is missing); pass the path of a notebook file")
    names = ", ".join(nb.name for nb in bundled)
    raise NotebookError(f"no notebook {text!r}; expected one of {names} (by number, name or topic) or a file path")
