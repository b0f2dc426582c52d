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

from .._core import _signals
from .._core._signals import Terminated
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
    "Terminated",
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
        try:
            with warnings.catch_warnings():
                if not args.debug:
                    warnings.showwarning = _show_warning
                return func(args)
        except Exception as exc:
            # A C extension (CasADi) may have turned the interrupt into an error of its own (RuntimeError,
            # SystemError): the signal decides, not the error.
            _signals.reraise_if_interrupted(exc)
            raise
    except BrokenPipeError:
        # The reader of stdout went away mid-output (`| head -1`); see _flush_stdout.
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except (SptoolboxError, ValueError, OSError) as exc:
        if args.debug:
            raise
        if isinstance(exc, OSError) and exc.filename is None and _is_stdout_error(exc):
            print(f"error: cannot write standard output: {exc.strerror}", file=sys.stderr)
            return EXIT_FAILED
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


def _is_stdout_error(exc: OSError) -> bool:
    """Whether an OSError without a file name is a failed write to stdout (every file the toolbox writes is named
    in its errors, so an unnamed ENOSPC / EIO / EFBIG is stdout's)."""
    import errno

    return exc.errno in (errno.ENOSPC, errno.EIO, errno.EFBIG, errno.EDQUOT)


# Exit status on SIGTERM: 128 + 15, what a shell reports for a process the signal ended.
EXIT_TERMINATED = 143


def _on_sigterm(signum: int, frame: Any) -> None:
    _signals.note("SIGTERM")
    raise Terminated()


def _on_sigint(signum: int, frame: Any) -> None:
    _signals.note("SIGINT")
    raise KeyboardInterrupt()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``sptoolbox`` console script (and of ``python -m sptoolbox``)."""
    import signal
    import threading

    parser = build_parser()
    args = parser.parse_args(argv)
    if not _stdout_open():
        # `sptoolbox ... >&-`: print() to a closed stdout is silently a no-op, so the results would be lost.
        print("error: standard output is closed; redirect it to a file (or to /dev/null to discard the results)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    previous: dict[int, Any] = {}
    _signals.clear()
    if threading.current_thread() is threading.main_thread():
        previous[signal.SIGTERM] = signal.signal(signal.SIGTERM, _on_sigterm)
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # (not when the caller set its own)
            previous[signal.SIGINT] = signal.signal(signal.SIGINT, _on_sigint)
    try:
        status = _run(args.func, args)
        return _flush_stdout(status, args.debug)
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


# Exit status when the reader of stdout went away (`sptoolbox ... | head -1`): 128 + SIGPIPE, as a C tool reports.
EXIT_BROKEN_PIPE = 141


def _stdout_open() -> bool:
    """Whether standard output can take the results (Python sets ``sys.stdout`` to None when fd 1 is closed)."""
    import os

    if sys.stdout is None:
        return False
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # a replaced stream (pytest's capture, io.StringIO): usable
        return True
    try:
        os.fstat(fd)
    except OSError:
        return False
    return True


def _flush_stdout(status: int, debug: bool) -> int:
    """Flush stdout now, so that a failed write (disk full, broken pipe) is reported instead of lost at exit."""
    import os

    try:
        sys.stdout.flush()
    except BrokenPipeError:
        # The reader stopped reading: not an error of ours. Point stdout at /dev/null so that the interpreter's own
        # flush at exit does not print a traceback.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except OSError as exc:
        if debug:
            raise
        print(f"error: cannot write standard output: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_FAILED
    return status
