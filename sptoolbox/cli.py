"""The ``sptoolbox`` command: parses arguments, calls the library, prints text or ``--json``.

Arguments are parsed before anything heavy is imported, so ``sptoolbox --help`` is fast.
Exit status: 0 success, 2 bad input (one ``error: ...`` line on stderr), 1 failed computation.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def _nonneg_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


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


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line ``error: ...`` and exit status 2, like every other bad input."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"error: {self.prog}: {message} (see {self.prog} --help)\n")


SYSTEM_HELP = "built-in example name (chow-kokotovic, chow-kokotovic-output, network25) or a .toml/.json model file"
# On an SP plant --eps changes the physics (A21, A22, B2 are divided by it); on a network it only rescales the split
# Lap = L^I + eps L^E (the Laplacian, and so every result, stays the same).
EPS_HELP = "override the plant's eps (SP plants: the plant changes; networks: only the L^I + eps L^E scaling)"


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (kept free of heavy imports)."""
    parser = _Parser(
        prog="sptoolbox",
        description="Reduced-dimensional RL control for singularly perturbed systems: "
        "model-based references and model-free learners.",
        epilog="Exit status: 0 ok, 1 a computation failed, 2 bad input. See docs/cli.md for the JSON keys.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks instead of one-line errors")
    parser.add_argument("--version", action="version", version="%(prog)s 0.1.0")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser(
        "reference",
        help="model-based references of a plant: slow LQR, full LQR, composite",
        description="Compute Kbar, Pbar, Jbar, the cost of Kbar on the full plant, the full "
        "LQR optimum, the composite controller and the first-order gain perturbation.",
    )
    p.add_argument("system", metavar="SYSTEM", help=SYSTEM_HELP)
    p.add_argument("--eps", type=_positive_float, help=EPS_HELP)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=_cmd_reference)

    for module in _COMMAND_MODULES:
        importlib.import_module(f"sptoolbox.{module}").register(sub)
    return parser


# Each module adds its subcommands with register(subparsers); they import nothing heavy at module level.
_COMMAND_MODULES = ("_cli_learn", "_cli_certify", "_cli_bench", "_cli_gap", "_cli_reproduce")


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


def print_json(obj: dict[str, Any]) -> None:
    """One JSON object on stdout (``inf``/``nan`` become strings: JSON has neither)."""

    def clean(v: Any) -> Any:
        if isinstance(v, float) and not math.isfinite(v):
            return str(v)
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        return v

    sys.stdout.write(json.dumps(clean(obj)) + "\n")


def print_table(rows: Sequence[tuple[str, str]], title: str | None = None) -> None:
    """Two-column aligned table on stdout."""
    if title:
        print(title)
    width = max(len(k) for k, _ in rows) if rows else 0
    for key, value in rows:
        print(f"  {key:<{width}}  {value}")


# --------------------------------------------------------------------------- commands
def _cmd_reference(args: argparse.Namespace) -> int:
    from .models import NetworkPlant, load_model
    from .reference import reference_summary

    plant = load_model(args.system, eps=args.eps)
    if isinstance(plant, NetworkPlant):
        return _network_reference(plant, args)
    summary = reference_summary(plant)
    data = summary.to_dict()
    if args.json:
        print_json(data)
        return EXIT_OK
    s = plant.system
    rows = [
        ("plant", f"{plant.name} ({plant.source}); r = {s.n_slow} slow, {s.n_fast} fast, m = {s.n_inputs}"),
        ("eps", f"{s.eps:g}"),
        ("eig slow model As", fmt_eigs(data["eig_slow"])),
        ("eig fast A22/eps", fmt_eigs(data["eig_fast"])),
        ("Kbar (slow LQR)", fmt_matrix(data["K_slow"])),
        ("Jbar", f"{data['J_slow']:.6g}"),
        (
            "J of Kbar on full plant",
            f"{data['J_slow_on_full']:.6g}" if data["J_slow_on_full"] != "inf" else "inf",
        ),
        ("K full LQR", fmt_matrix(data["K_full"])),
        ("J full optimum", f"{data['J_full']:.6g}"),
        ("K composite", fmt_matrix(data["K_composite"])),
        ("J composite", f"{data['J_composite']:.6g}" if data["J_composite"] != "inf" else "inf"),
    ]
    if "dK_first_order" in data:
        rows.append(("dK first order (Thm 2)", fmt_matrix(data["dK_first_order"])))
        rows.append(("K of exact slow model", fmt_matrix(data["K_exact_slow"])))
    notes = []
    if plant.design.x0 is None:
        notes.append("costs are expected values over x0 ~ N(0, I) (no x0 in the design table)")
    if "Q_full" in plant.design.defaults:
        notes.append("Q_full = T'QT (no weight on z): the fast gain is zero, composite = slow design")
    if {"Q", "R"} & set(plant.design.defaults):
        notes.append("no Q/R in the design table: using identity weights")
    print_table(rows, title="sptoolbox reference")
    for note in notes:
        print(f"  note: {note}")
    return EXIT_OK


def _network_reference(plant: Any, args: argparse.Namespace) -> int:
    from .reference import network_reference_summary

    data = network_reference_summary(plant)
    if args.json:
        print_json(data)
        return EXIT_OK
    rows = [
        ("plant", f"{plant.name} ({plant.source}); {data['n_agents']} agents in {data['n_clusters']} clusters "
                  f"{data['cluster_sizes']}, state dimension {data['state_dim']}"),
        ("eps", f"{data['eps']:.4g} (coupling ratio; spectral estimate {data['eps_spectral']:.4g})"),
        ("slow eigenvalues", fmt_eigs(data["slow_eigenvalues"])),
        ("K central (aggregate Kbar)", fmt_matrix(data["K_central"], 4)),
        ("J central on full network", _fmt_cost(data["J_central"])),
        ("slow poles, central design", fmt_eigs(data["poles_central_slow"])),
        ("K decentral (Kbar^alpha)", ", ".join(fmt_matrix(k, 5) for k in data["K_decentral"])),
        ("J decentral on full network", _fmt_cost(data["J_decentral"])),
    ]
    print_table(rows, title="sptoolbox reference (clustered network)")
    if data["cost_initial_state"] != "x0":
        print("  note: costs are expected values over x0 ~ N(0, I) (no x0 in the design table)")
    return EXIT_OK


def _fmt_cost(x: Any) -> str:
    return x if isinstance(x, str) else f"{x:.6g}"


# --------------------------------------------------------------------------- entry point
def _run(func: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    from .errors import SptoolboxError

    try:
        return func(args)
    except (SptoolboxError, ValueError, OSError) as exc:
        if args.debug:
            raise
        is_bad_input = isinstance(exc, ValueError | FileNotFoundError | IsADirectoryError | PermissionError)
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT if is_bad_input else EXIT_FAILED
    except RuntimeError as exc:
        if args.debug:
            raise
        print(f"error: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sptoolbox`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    return _run(args.func, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
