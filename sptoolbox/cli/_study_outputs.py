"""The end of a study command's ``--out DIR`` (``gap``, ``atlas``): the figure, then the JSON with ``out`` in it.

Imported only inside the commands' functions (it reaches the library's file writer), never at parse time.
"""

from __future__ import annotations

from typing import Any

__all__ = ["write_figure_and_json"]


def write_figure_and_json(data: dict[str, Any], paths: dict[str, Any], force: bool, draw: Any,
                          written: dict[str, Any]) -> dict[str, Any]:
    """The end of a study's ``--out DIR``: the figure (``draw(path)``), then ``paths["json"]`` with ``out`` in it.

    ``written`` holds what was written before (paths as strings); the figure is refused if it appeared while the
    study ran (no ``force``), skipped with a ``figure_note`` when matplotlib is missing; the JSON comes last, so
    that it is the ``--json`` object with ``out`` included.
    """
    import json

    from ..errors import OutputError
    from ..models._files import atomic_write_text

    if paths["figure"].exists() and not force:  # it appeared while the study ran
        raise OutputError(f"{paths['figure']}: exists; refusing to overwrite it (pass --force)")
    try:
        written["figure"] = draw(paths["figure"])
    except ImportError as exc:
        written["figure"] = None
        written["figure_note"] = f"figure not written: {exc}"
    atomic_write_text(paths["json"], json.dumps({**data, "out": written}) + "\n", overwrite=force)
    return written
