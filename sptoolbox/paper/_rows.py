"""One published number beside ours (:class:`Row`) and the formatting the report's tables share."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

__all__ = ["Row"]


@dataclasses.dataclass(frozen=True)
class Row:
    """One published number beside ours.

    Attributes
    ----------
    section : str
        Where the paper reports it (``"7.1"``, ``"Table 1"``...).
    quantity : str
    paper : str
        The published value, as printed.
    ours : str
        This run's value (``"not run"`` when skipped).
    difference : str
        Relative difference (``"+1.2 %"``), ``"exact"``, or ``"-"`` when not comparable.
    why : str
        What the comparison means; where the paper's inputs are unpublished, what we used instead.
    """

    section: str
    quantity: str
    paper: str
    ours: str
    difference: str
    why: str


def _fmt(x: Any, digits: int = 4) -> str:
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    arr = np.asarray(x, dtype=float)
    if arr.ndim == 0:
        v = float(arr)
        return "inf" if math.isinf(v) else f"{v:.{digits}g}"
    return "[" + ", ".join(f"{v:.{digits}g}" for v in arr.ravel()) + "]"


def _rel(ours: Any, paper: Any) -> str:
    """``||ours - paper|| / ||paper||`` as a signed percentage for scalars, unsigned for vectors."""
    if ours is None or paper is None:
        return "-"
    a, b = np.asarray(ours, dtype=float).ravel(), np.asarray(paper, dtype=float).ravel()
    if a.shape != b.shape or not np.all(np.isfinite(a)):
        return "-"
    if a.size == 1:
        if b[0] == 0:
            return f"{a[0] - b[0]:+.2g} (abs)"
        return f"{100 * (a[0] - b[0]) / abs(b[0]):+.2f} %"
    return f"{100 * np.linalg.norm(a - b) / np.linalg.norm(b):.2f} % (norm)"


def _ratio(a: Any, b: Any) -> str:
    return "-" if a is None or b is None or not b else f"{a / b:.1f}x"


def _spread(values: Any) -> str:
    v = np.asarray(values, dtype=float)
    return f"+-{(v.max() - v.min()) / 2:.2g} of {v.mean():.3f}"


def _gap(K: Any, ref: Any) -> float:
    K, ref = np.asarray(K, dtype=float), np.asarray(ref, dtype=float)
    return float(np.linalg.norm(K - ref) / np.linalg.norm(ref))


def _get(d: Any, *keys: str) -> Any:
    for k in keys:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


def _network_slow_eigenvalues() -> list[float]:
    from ..models import load_model

    lam = load_model("network25").network.slow_eigenvalues()
    return sorted((float(np.real(v)) for v in lam), reverse=True)
