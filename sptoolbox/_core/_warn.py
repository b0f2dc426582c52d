"""One way to warn: the warning points at the caller's code, not at the toolbox's inside.

``warnings.warn(..., stacklevel=k)`` needs the depth of the call chain, which differs between entry points
(``run_learning`` -> ``run_experiment`` -> the warning, or ``run_experiment`` directly); this walks the stack to
the first frame outside the package instead, as Python 3.12's ``skip_file_prefixes`` does.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

__all__ = ["warn"]

_PACKAGE = str(Path(__file__).resolve().parents[1])


def warn(message: str, category: type[Warning]) -> None:
    """Issue ``message`` as ``category``, attributed to the first caller outside the ``sptoolbox`` package."""
    level = 2  # stacklevel 1 is this function, 2 its caller
    frame = sys._getframe(1)
    while frame is not None and str(Path(frame.f_code.co_filename).resolve()).startswith(_PACKAGE):
        frame = frame.f_back
        level += 1
    warnings.warn(message, category, stacklevel=level)
