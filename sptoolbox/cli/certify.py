"""``sptoolbox certify`` and ``sptoolbox qsize``: certificates from the command line.

``register(subparsers)`` adds both commands to the main parser (:func:`sptoolbox.cli.build_parser`). Nothing
heavy is imported until a command runs. Exit status: 0 when a verdict was reached (stable or not),
1 when the certificate has no verdict (solver failure, inaccurate answer), 2 for bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from ._common import (
    EPS_HELP,
    EXIT_FAILED,
    EXIT_OK,
    SYSTEM_HELP,
    _positive_float,
    _positive_int,
    add_min_gap,
    print_json,
)

__all__ = ["register", "certificate_dict", "Q_LIMIT"]

# The largest q (and learning error) qsize tries: beyond it Q = q Q0 overflows the Riccati and Lyapunov solves.
Q_LIMIT = 1e12


def register(sub: Any) -> None:
    """Add the ``certify`` and ``qsize`` commands to an ``argparse`` subparsers object."""
    p = sub.add_parser(
        "certify",
        help="certify a gain on the full eps-plant: stability, eps*, LMI eps_bar, cost bound",
        description="Prove what a slow-state (or full-state) gain does on the full singularly perturbed "
        "plant: a decay-rate Lyapunov LMI at the plant's eps, the exact stability bound eps* "
        "(generalized-eigenvalue pencil), the LMI bound eps_bar for every eps in (0, eps_bar] with a "
        "guaranteed-cost bound, Khalil's conservative bound, and the cost against Jbar and the full optimum.",
        epilog="Exit status: 0 a verdict was reached (stable or unstable; see 'stable' in the output), "
        "1 no verdict (solver failure or inaccurate answer), 2 bad input. JSON keys: docs/certify.md.",
    )
    p.add_argument("system", metavar="SYSTEM", help=SYSTEM_HELP)
    p.add_argument(
        "--gain", required=True, metavar="FILE", help='the gain: JSON {"K": [[...]]} or .npz holding an array K'
    )
    p.add_argument("--eps", type=_positive_float, help="certify at this eps instead of the plant's")
    add_min_gap(p)
    p.add_argument(
        "--gain-kind",
        choices=("auto", "slow", "full"),
        default="auto",
        help="slow-state gain u = -K y, or full-state gain (default: decided by the shape of K)",
    )
    p.add_argument("--no-lmi", action="store_true", help="skip the LMIs: Lyapunov equation and eigenvalues only")
    p.add_argument("--time-limit", type=_positive_float, default=120.0, help="seconds for all LMI solves (default 120)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    p.set_defaults(func=_cmd_certify)

    q = sub.add_parser(
        "qsize",
        help="size Q = q Q0 so every Kleinman iterate stays stabilizing on the full plant (Theorem 3)",
        description="For Q = q Q0 (Q0 = the design Q), find the range of q for which the Kleinman iterates "
        "stay stabilizing on the full plant: the lower end from the learning-error condition "
        "lambda_min(Q) > lambda_max(R) ||dK||^2, the upper end from eps* of the iterates.",
    )
    q.add_argument("system", metavar="SYSTEM", help=SYSTEM_HELP)
    q.add_argument("--eps", type=_positive_float, help=EPS_HELP)
    add_min_gap(q)
    q.add_argument("--q-min", type=_positive_float, default=1e-2, help="smallest q tried (default 0.01)")
    q.add_argument("--q-max", type=_positive_float, default=1e4, help="largest q tried (default 1e4)")
    q.add_argument("--points", type=_positive_int, default=25, help="grid points, geometric (default 25)")
    q.add_argument(
        "--learning-error",
        default="exact-slow",
        metavar="MODEL",
        help="'exact-slow' (gap between Kleinman steps on the exact and the reduced slow model) or a "
        "number: an assumed bound on ||dK_k||",
    )
    q.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    q.set_defaults(func=_cmd_qsize)


def certificate_dict(plant: Any, K: Any, *, eps: float | None = None, **kwargs: Any) -> dict[str, Any]:
    """``certify(plant, K, in_x=True).to_dict()``: what ``learn ... --certify`` attaches under ``certificate``.

    A full-state gain of a ``kind = "lti"`` plant is on the model file's coordinates x (as ``learn --learner full``
    learns it and ``reference`` prints it), and so are the reported ``K`` and ``K_full``.
    """
    from ..certify import certify

    return certify(plant, K, eps=eps, in_x=True, **kwargs).to_dict()


def _cmd_certify(args: argparse.Namespace) -> int:
    from ..certify import certify, load_gain
    from ..models import load_model

    plant = load_model(args.system, eps=args.eps, min_gap=args.min_gap)
    K = load_gain(args.gain)
    if not hasattr(plant, "system"):  # a clustered network: resolve_system says what to do instead
        from ..certify._closed_loop import resolve_system

        resolve_system(plant)
    # A full-state gain of a kind = "lti" plant is read, and reported, in the model file's coordinates x.
    cert = certify(plant, K, gain=args.gain_kind, lmi=not args.no_lmi, time_limit=args.time_limit, in_x=True)
    if args.json:
        print_json(cert.to_dict())
    else:
        print(cert)
    if cert.stable is None:
        # Exit status 1 comes with its one line, as every failure does (the notes above say more).
        eig = {True: "stable", False: "not stable", None: "undecided"}[cert.stable_eigenvalues]
        print(f"error: no stability verdict: the certificate's status is {cert.status!r} and the eigenvalues say "
              f"{eig} (max Re {cert.max_real_eig:.4g}); see the notes", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _cmd_qsize(args: argparse.Namespace) -> int:
    import numpy as np

    from ..certify import q_sizing
    from ..errors import ModelError
    from ..models import load_model

    if args.q_min >= args.q_max:
        raise ModelError(f"--q-min ({args.q_min:g}) must be below --q-max ({args.q_max:g})")
    if args.q_max > Q_LIMIT:
        raise ModelError(f"--q-max {args.q_max:g}: at most {Q_LIMIT:g} (Q = q Q0 beyond that overflows the Riccati "
                         "and Lyapunov solves)")
    le: str | float = args.learning_error
    if le != "exact-slow":
        try:
            le = float(le)
        except ValueError:
            raise ModelError(f"--learning-error must be 'exact-slow' or a number >= 0; got {le!r}") from None
        if not (math.isfinite(le) and 0 <= le <= Q_LIMIT):
            raise ModelError(f"--learning-error must be 'exact-slow' or a number in [0, {Q_LIMIT:g}]; got {le:g}")
    plant = load_model(args.system, eps=args.eps, min_gap=args.min_gap)
    res = q_sizing(plant, q_grid=np.geomspace(args.q_min, args.q_max, args.points), learning_error=le)
    if args.json:
        print_json(res.to_dict())
    else:
        print(res)
    return EXIT_OK
