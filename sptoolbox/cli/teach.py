"""``sptoolbox teach``: serve a teaching notebook (marimo) as a local web app, or list the notebooks.

Registered by :func:`sptoolbox.cli.build_parser`; nothing heavy is imported until the command runs, and marimo
itself runs as its own process (``python -m marimo run``), which this one becomes (``exec``) once the checks pass:
marimo installed, the notebook found and free of syntax errors, the port free. Exit status: 2 for bad input (an
unknown notebook, a notebook with a syntax error, a port in use, marimo missing); otherwise marimo's own.
"""

from __future__ import annotations

import argparse
import errno
import importlib.util
import os
import socket
import subprocess
import sys
from typing import Any

from ._common import EXIT_OK, print_json, print_table

__all__ = ["register", "DEFAULT_HOST", "DEFAULT_PORT"]

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 2718  # (marimo's own default)


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number 0..65535 (0: any free port), got {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port number 0..65535 (0: any free port), got {text!r}")
    return value


def register(sub: Any) -> None:
    """Add the ``teach`` command to an ``argparse`` subparsers object."""
    p = sub.add_parser(
        "teach",
        help="serve a teaching notebook (marimo) as a local web app; --list shows the notebooks",
        description="Serve one of the course notebooks (or, without NOTEBOOK, all of them as a gallery) as a "
        "local web app in which eps, the exploration band, the record length, ... are sliders: 1 the two time "
        "scales, 2 Algorithm 1 and its failure modes, 3 the O(eps) gap, 4 certificates, 5 clustered networks. "
        "Each notebook is also a plain script (python FILE). Needs the teach extra: pip install 'sptoolbox[teach]'.",
        epilog="Exit status: 2 bad input (unknown notebook, port in use, marimo missing); otherwise marimo's. "
        "The notebooks and exercises: docs/teaching.md.",
    )
    p.add_argument("notebook", metavar="NOTEBOOK", nargs="?", default=None,
                   help="a notebook's number (2), name (02_algorithm1) or topic (algorithm1), or the path of a "
                   "marimo notebook file (default: all of them, as a gallery)")
    p.add_argument("--port", type=_port, default=DEFAULT_PORT, metavar="P",
                   help=f"local port to serve on (default {DEFAULT_PORT}; 0: any free port)")
    p.add_argument("--host", default=DEFAULT_HOST, metavar="HOST",
                   help=f"address to listen on (default {DEFAULT_HOST}: this machine only)")
    p.add_argument("--no-browser", action="store_true", help="do not open a web browser (serve only)")
    p.add_argument("--list", action="store_true", help="list the notebooks and exit")
    p.add_argument("--json", action="store_true", help="with --list: the list as JSON")
    p.set_defaults(func=_cmd_teach)


def _free_port(host: str, port: int) -> int:
    """``port`` if it can be bound on ``host`` (0: the one the system picks), else NotebookError."""
    from ..errors import NotebookError

    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise NotebookError(f"--host {host}: not an address of this machine ({exc.strerror})") from None
    family, _, _, _, address = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as s:
        try:
            s.bind(address)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise NotebookError(f"--port {port}: already in use on {host}; choose another port, or --port 0 "
                                    "for any free one") from None
            raise NotebookError(f"--host {host} --port {port}: cannot listen there ({exc.strerror})") from None
        return int(s.getsockname()[1])


def _cmd_teach(args: argparse.Namespace) -> int:
    from ..errors import MissingExtraError
    from ..report import find_notebook, notebooks

    if args.json and not args.list:
        raise ValueError("--json goes with --list (the served notebook is a web page, not JSON)")
    if args.list and args.notebook is not None:
        raise ValueError(f"--list lists every notebook; give either --list or a NOTEBOOK ({args.notebook!r}), "
                         "not both")
    if args.list:
        found = notebooks()
        if args.json:
            print_json({"notebooks": [{"name": nb.name, "title": nb.title, "path": str(nb.path)} for nb in found]})
        else:
            print_table([(nb.name, nb.title) for nb in found], title="teaching notebooks (sptoolbox teach NAME)")
        return EXIT_OK
    target = find_notebook(args.notebook) if args.notebook is not None else None
    if target is None:
        if not notebooks():
            raise ValueError("this installation has no bundled notebooks; pass the path of a notebook file")
        from ..report._notebooks import NOTEBOOK_DIR

        target = NOTEBOOK_DIR
    if importlib.util.find_spec("marimo") is None:
        raise MissingExtraError("sptoolbox teach needs marimo: pip install 'sptoolbox[teach]'")
    port = _free_port(args.host, args.port)
    what = "the notebook gallery" if target.is_dir() else target.stem
    print(f"sptoolbox teach: serving {what} at http://{args.host}:{port} (Ctrl-C to stop)", flush=True)
    command = [sys.executable, "-m", "marimo", "run", str(target), "--host", args.host, "--port", str(port)]
    if args.no_browser:
        command.append("--headless")
    sys.stderr.flush()
    if os.name == "posix":
        os.execv(sys.executable, command)  # (marimo's own signal handling and exit status from here on)
    return subprocess.call(command)  # pragma: no cover (Windows: no exec)
