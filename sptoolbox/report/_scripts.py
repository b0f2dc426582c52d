"""Command-line options shared by the scripts in ``examples/``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

__all__ = ["script_arguments", "quick_mode"]


def quick_mode() -> bool:
    """``True`` when ``SPTOOLBOX_QUICK=1`` (CI): less data, the same code path."""
    return os.environ.get("SPTOOLBOX_QUICK", "").strip() not in ("", "0")


def script_arguments(description: str | None, default: str, argv: list[str] | None = None) -> argparse.Namespace:
    """Parse ``[OUT] [--force]`` for an example script and refuse to overwrite ``OUT`` without ``--force``.

    Parameters
    ----------
    description : str or None
        The script's docstring (shown by ``--help``).
    default : str
        Default output file name, written in the current directory.
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    argparse.Namespace
        ``out`` (Path), ``force`` (bool), ``quick`` (bool, from ``SPTOOLBOX_QUICK``).
    """
    parser = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", nargs="?", default=default, help=f"output figure (default ./{default})")
    parser.add_argument("--force", action="store_true", help="overwrite OUT if it exists")
    args = parser.parse_args(argv)
    args.out = Path(args.out)
    args.quick = quick_mode()
    if args.out.exists() and not args.force:
        print(f"error: {args.out} exists (use --force to overwrite)", file=sys.stderr)
        raise SystemExit(2)
    if not args.out.parent.is_dir():
        print(f"error: folder {args.out.parent} does not exist", file=sys.stderr)
        raise SystemExit(2)
    return args
