"""What every command module of the CLI shares: argument types, the parser class, printing helpers, exit codes.

Standard library only at module level (``numpy`` is imported inside :func:`fmt_matrix`), so that building the
parser, and so ``sptoolbox --help``, stays fast.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from .._core._json import json_ready

__all__ = [
    "EPS_HELP",
    "MIN_GAP_HELP",
    "add_min_gap",
    "EXIT_BAD_INPUT",
    "EXIT_FAILED",
    "EXIT_OK",
    "SYSTEM_HELP",
    "fmt_eigs",
    "fmt_matrix",
    "labelled_gain",
    "print_json",
    "print_table",
]

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2

SYSTEM_HELP = "built-in example name (chow-kokotovic, chow-kokotovic-output, network25) or a .toml/.json model file"
# On an SP plant --eps changes the physics (A21, A22, B2 are divided by it); on a network it only rescales the split
# Lap = L^I + eps L^E (the Laplacian, and so every result, stays the same).
EPS_HELP = "override the plant's eps (SP plants: the plant changes; networks: only the L^I + eps L^E scaling)"
MIN_GAP_HELP = ("kind = \"lti\" files: the smallest accepted ratio of the fast block's slowest mode to the slow "
                "model's fastest (overrides the file's min_gap; default 1.5 with T, 2 with n_slow)")


def add_min_gap(p: argparse.ArgumentParser) -> None:
    """``--min-gap G``: read by :func:`sptoolbox.models.load_model` (``min_gap``) for ``kind = "lti"`` files."""
    p.add_argument("--min-gap", type=_positive_float, default=None, metavar="G", help=MIN_GAP_HELP)


# --------------------------------------------------------------------------- argument types
def _float_type(minimum: float, *, strict: bool) -> Callable[[str], float]:
    """An argparse type: a finite float above ``minimum`` (``strict``) or at least ``minimum``."""
    sign = ">" if strict else ">="

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number {sign} {minimum:g}, got {text!r}") from None
        if not (math.isfinite(value) and (value > minimum if strict else value >= minimum)):
            raise argparse.ArgumentTypeError(f"expected a finite number {sign} {minimum:g}, got {text!r}")
        return value

    return parse


_positive_float = _float_type(0.0, strict=True)
_nonneg_float = _float_type(0.0, strict=False)
_at_least_one_float = _float_type(1.0, strict=False)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _nonneg_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def _path(text: str) -> str:
    """An argparse type: a file or folder name, not empty (``--out ''`` from an unset shell variable was taken as
    "no --out" and the command wrote nothing with exit 0)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a path, got an empty string")
    return text


def _band(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LO,HI in rad/s (e.g. 0.2,2.0), got {text!r}") from None
    if not (0 < lo < hi < float("inf")):
        raise argparse.ArgumentTypeError(f"expected 0 < LO < HI, got {text!r}")
    return lo, hi


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line ``error: ...`` and exit status 2, like every other bad input."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


# --------------------------------------------------------------------------- output helpers
def fmt_matrix(M: Any, digits: int = 5) -> str:
    """One-line rendering of a matrix or vector, e.g. ``[[3.16228, 1.9962]]``."""
    import numpy as np

    arr = np.asarray(M, dtype=float)

    def row(v: Any) -> str:
        return "[" + ", ".join(f"{x:#.{digits}g}".rstrip(".") for x in v) + "]"

    if arr.ndim <= 1:
        return row(np.atleast_1d(arr))
    return "[" + ", ".join(row(r) for r in arr) + "]"


def fmt_eigs(pairs: list[list[float]]) -> str:
    """Render ``[re, im]`` pairs as complex numbers."""
    parts = []
    for re, im in pairs:
        parts.append(f"{re:.5g}" if im == 0 else f"{re:.5g}{im:+.5g}j")
    return ", ".join(parts)


def _fmt(x: Any, spec: str = ".6g") -> str:
    """A number in ``spec``, or a string (``"inf"`` from JSON-cleaned data) as it is."""
    return x if isinstance(x, str) else format(x, spec)


def print_json(obj: dict[str, Any]) -> None:
    """One JSON object on stdout (``inf`` as ``"inf"``, NaN as ``null``: JSON has neither; see _core._json)."""
    sys.stdout.write(json.dumps(json_ready(obj)) + "\n")


def print_table(rows: Sequence[tuple[str, str]], title: str | None = None) -> None:
    """Two-column aligned table on stdout."""
    if title:
        print(title)
    width = max(len(k) for k, _ in rows) if rows else 0
    for key, value in rows:
        print(f"  {key:<{width}}  {value}")


def labelled_gain(label: str, K: Any, row_names: list[str], column_names: list[str]) -> list[tuple[str, str]]:
    """Table rows of a gain ``u = -K v`` with named rows (inputs) and columns (the entries of v).

    The first row is ``label`` with the column names; each further row (empty key) is one input.
    """
    cells = [[f"{x:.5g}" for x in row] for row in K]
    first = max(len(n) for n in row_names)
    widths = [max(len(c), *(len(r[j]) for r in cells)) for j, c in enumerate(column_names)]
    head = " " * first + "".join(f"  {c:>{w}}" for c, w in zip(column_names, widths, strict=True))
    body = [(("", f"{n:<{first}}" + "".join(f"  {c:>{w}}" for c, w in zip(r, widths, strict=True))))
            for n, r in zip(row_names, cells, strict=True)]
    return [(label, head), *body]
