"""``sptoolbox reference``: the model-based references of a plant (slow LQR, full LQR, composite control).

``register(subparsers)`` adds the command; nothing heavy is imported until it runs.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ._common import (
    EPS_HELP,
    EXIT_OK,
    SYSTEM_HELP,
    _fmt,
    _positive_float,
    _positive_int,
    add_min_gap,
    fmt_eigs,
    fmt_matrix,
    labelled_gain,
    print_json,
    print_table,
)

__all__ = ["register"]


def register(sub: Any) -> None:
    """Add ``reference`` to the subparsers of the ``sptoolbox`` parser."""
    p = sub.add_parser(
        "reference",
        help="model-based references of a plant: slow LQR, full LQR, composite",
        description="Compute Kbar, Pbar, Jbar, the cost of Kbar on the full plant, the full "
        "LQR optimum, the composite controller and the first-order gain perturbation.",
    )
    p.add_argument("system", metavar="SYSTEM", help=SYSTEM_HELP)
    p.add_argument("--eps", type=_positive_float, help=EPS_HELP)
    add_min_gap(p)
    p.add_argument("--max-full-states", type=_positive_int, default=MAX_FULL_STATES, metavar="N",
                   help=f"skip the full LQR and the composite controller on plants with more than N states "
                   f"(default {MAX_FULL_STATES}: they take minutes beyond; the slow references are always computed)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=_cmd_reference)


# sptoolbox.reference.MAX_FULL_STATES, repeated so that parsing imports nothing heavy (a test keeps them equal).
MAX_FULL_STATES = 500
# From this many states on, each long step is announced on stderr (below it the whole command takes seconds).
PROGRESS_STATES = 200


def _progress(text: str) -> None:
    print(f"reference: computing {text} ...", file=sys.stderr, flush=True)


def _cmd_reference(args: argparse.Namespace) -> int:
    from ..models import NetworkPlant, load_model
    from ..reference import reference_summary

    plant = load_model(args.system, eps=args.eps, min_gap=args.min_gap)
    if isinstance(plant, NetworkPlant):
        return _network_reference(plant, args)
    big = plant.system.n_states >= PROGRESS_STATES
    summary = reference_summary(plant, max_full_states=args.max_full_states, progress=_progress if big else None)
    data = summary.to_dict()
    if args.json:
        print_json(data)
        return EXIT_OK
    s = plant.system
    names = data["names"]

    def gain(label: str, K: Any, columns: str) -> list[tuple[str, str]]:
        # With names from the model file, a gain is a labelled block (rows: inputs; columns: states or slow
        # states); without them, one line as always.
        if not plant.has_names:
            return [(label, fmt_matrix(K))]
        return labelled_gain(label, K, names["inputs"], names[columns])

    rows = [
        ("plant", f"{plant.name} ({plant.source}); r = {s.n_slow} slow, {s.n_fast} fast, m = {s.n_inputs}"),
        ("eps", f"{s.eps:g}"),
        ("eig slow model As", fmt_eigs(data["eig_slow"])),
        ("eig fast A22/eps", fmt_eigs(data["eig_fast"])),
        *gain("Kbar (slow LQR)", data["K_slow"], "slow"),
        ("Jbar", f"{data['J_slow']:.6g}"),
        (
            "J of Kbar on full plant",
            f"{data['J_slow_on_full']:.6g}" if data["J_slow_on_full"] != "inf" else "inf",
        ),
    ]
    if data["full_order_skipped"] is None:
        rows += [
            *gain("K full LQR", data["K_full"], "states"),
            ("J full optimum", f"{data['J_full']:.6g}"),
            *gain("K composite", data["K_composite"], "states"),
            ("J composite", f"{data['J_composite']:.6g}" if data["J_composite"] != "inf" else "inf"),
        ]
    else:
        rows.append(("full LQR, composite", f"not computed ({s.n_states} states > --max-full-states "
                                            f"{args.max_full_states}; see the note)"))
    if "dK_first_order" in data:
        rows += gain("dK first order (Thm 2)", data["dK_first_order"], "slow")
        rows += gain("K of exact slow model", data["K_exact_slow"], "slow")
    no_x0 = " (no x0 in the design table)" if plant.design.x0 is None else ""
    rows.append(("costs", data["J_convention"] + no_x0))
    if plant.decomposition is not None:
        rows.append(("full-state gains", "on the model file's x (u = -K x)"))
    notes = []
    if "Q_full" in plant.design.defaults and data["full_order_skipped"] is None:
        notes.append("Q_full = T'QT (no weight on z): the fast gain is zero, composite = slow design")
    if {"Q", "R"} & set(plant.design.defaults):
        notes.append("no Q/R in the design table: using identity weights")
    if data["full_order_skipped"] is not None:
        notes.append(data["full_order_skipped"])
    print_table(rows, title="sptoolbox reference")
    for note in notes:
        print(f"  note: {note}")
    return EXIT_OK


def _network_reference(plant: Any, args: argparse.Namespace) -> int:
    from ..reference import network_reference_summary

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
        ("J central on full network", _fmt(data["J_central"])),
        ("slow poles, central design", fmt_eigs(data["poles_central_slow"])),
        ("K decentral (Kbar^alpha)", ", ".join(fmt_matrix(k, 5) for k in data["K_decentral"])),
        ("J decentral on full network", _fmt(data["J_decentral"])),
    ]
    print_table(rows, title="sptoolbox reference (clustered network)")
    if data["cost_initial_state"] != "x0":
        print("  note: costs are expected values over x0 ~ N(0, I) (no x0 in the design table)")
    return EXIT_OK
