"""Small helpers to make results JSON-ready and printable."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["num", "eigs", "jsonable", "fmt"]


def num(x: float | None) -> float | str | None:
    """A float for JSON: ``inf``/``nan`` become strings (JSON has neither), ``None`` stays ``None``."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else str(x)


def eigs(values: Any) -> list[list[float]]:
    """Eigenvalues as ``[re, im]`` pairs sorted by real part."""
    vals = sorted(np.asarray(values, dtype=complex).ravel(), key=lambda z: (z.real, z.imag))
    return [[float(z.real), float(z.imag)] for z in vals]


def jsonable(obj: Any) -> Any:
    """Recursively convert numpy scalars/arrays and non-finite floats for ``json.dumps``."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return num(float(obj))
    return obj


def fmt(x: float | None, digits: int = 5) -> str:
    """Short rendering of a possibly missing or infinite number."""
    if x is None:
        return "-"
    x = float(x)
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return f"{x:.{digits}g}"
