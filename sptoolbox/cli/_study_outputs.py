"""The end of a study command's ``--out DIR`` (``gap``, ``atlas``): its files, the JSON with ``out`` in it last.

Imported only inside the commands' functions (it reaches the library's file writer), never at parse time.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any

__all__ = ["write_figure_and_json"]


def write_figure_and_json(data: dict[str, Any], paths: dict[str, Any], force: bool, draw: Any,
                          written: dict[str, Any], first: Callable[[], None] | None = None) -> dict[str, Any]:
    """The end of a study's ``--out DIR``: ``first()`` (e.g. the CSV), the figure (``draw(path)``), then
    ``paths["json"]`` with ``out`` in it; all of them or none.

    ``written`` holds the paths (as strings) of what ``first`` writes; the figure is refused if it appeared while
    the study ran (no ``force``), skipped with a ``figure_note`` when matplotlib is missing; the JSON comes last,
    so that it is the ``--json`` object with ``out`` included. ``DIR`` is created if missing, and removed again if
    the writing fails (a full disk, SIGTERM), so that a rerun finds nothing in the way.
    """
    import json

    from .._core._io import all_or_nothing
    from ..errors import OutputError
    from ..models._files import atomic_write_text

    folder = paths["json"].parent
    created = not folder.exists()
    folder.mkdir(exist_ok=True)
    try:
        with all_or_nothing():
            if first is not None:
                first()
            if paths["figure"].exists() and not force:  # it appeared while the study ran
                raise OutputError(f"{paths['figure']}: exists; refusing to overwrite it (pass --force)")
            try:
                written["figure"] = draw(paths["figure"])
            except ImportError as exc:
                written["figure"] = None
                written["figure_note"] = f"figure not written: {exc}"
            atomic_write_text(paths["json"], json.dumps({**data, "out": written}) + "\n", overwrite=force)
    except BaseException:
        if created:
            with contextlib.suppress(OSError):  # (not empty: someone else wrote there meanwhile; keep it)
                folder.rmdir()
        raise
    return written
