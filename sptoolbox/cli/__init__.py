"""The ``sptoolbox`` command: parses arguments, calls the library, prints text or ``--json``.

Arguments are parsed before anything heavy is imported, so ``sptoolbox --help`` is fast: each command module
(:mod:`.reference`, :mod:`.learn`, :mod:`.certify`, :mod:`.bench`, :mod:`.gap`, :mod:`.atlas`, :mod:`.reproduce`)
adds its subcommands with ``register(subparsers)`` and imports the library only inside the functions that run a
command.
The shared argument types and printing helpers live in :mod:`._common`; no command module imports this one.
Exit status: 0 success, 2 bad input (one ``error: ...`` line on stderr), 1 failed computation.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence
from typing import Any

from ._common import (
    EPS_HELP,
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_OK,
    SYSTEM_HELP,
    _Parser,
    fmt_eigs,
    fmt_matrix,
    print_json,
    print_table,
)

__all__ = [
    "EPS_HELP",
    "EXIT_BAD_INPUT",
    "EXIT_FAILED",
    "EXIT_OK",
    "SYSTEM_HELP",
    "build_parser",
    "fmt_eigs",
    "fmt_matrix",
    "main",
    "print_json",
    "print_table",
]

# The command modules, in the order their commands are listed by --help. Each adds its subcommands with
# register(subparsers); none imports anything heavy at module level.
_COMMAND_MODULES = ("reference", "learn", "certify", "bench", "gap", "atlas", "reproduce", "import_andes", "teach")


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
    for module in _COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{module}").register(sub)
    return parser


# --------------------------------------------------------------------------- entry point
def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: Any = None, line: str | None = None) -> None:
    """A warning as one ``warning:`` line on stderr: the message, not the source path and line of the library."""
    text = str(message).strip()
    print(f"warning: {text.splitlines()[0] if text else category.__name__}", file=sys.stderr)


def _run(func: Callable[[argparse.Namespace], int], args: argparse.Namespace) -> int:
    import warnings

    from ..errors import SptoolboxError

    try:
        with warnings.catch_warnings():
            if not args.debug:
                warnings.showwarning = _show_warning
            return func(args)
    except (SptoolboxError, ValueError, OSError) as exc:
        if args.debug:
            raise
        # A missing optional extra is bad input too: the user can fix it (the message says how).
        is_bad_input = isinstance(exc, ValueError | FileNotFoundError | IsADirectoryError | PermissionError
                                  | ImportError)
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        print(f"error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT if is_bad_input else EXIT_FAILED
    except (RuntimeError, ArithmeticError) as exc:  # (ArithmeticError: an overflow no check caught)
        if args.debug:
            raise
        print(f"error: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}", file=sys.stderr)
        return EXIT_FAILED
    except Terminated:
        print("error: terminated (SIGTERM)", file=sys.stderr)
        return EXIT_TERMINATED
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130


class Terminated(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM, so that it unwinds like Ctrl-C: temporary files removed, worker
    processes ended (a KeyboardInterrupt, so the same ``finally`` and ``except BaseException`` clean-ups run)."""


# Exit status on SIGTERM: 128 + 15, what a shell reports for a process the signal ended.
EXIT_TERMINATED = 143


def _on_sigterm(signum: int, frame: Any) -> None:
    raise Terminated()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sptoolbox`` console script (and of ``python -m sptoolbox``)."""
    import signal
    import threading

    parser = build_parser()
    args = parser.parse_args(argv)
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return _run(args.func, args)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
