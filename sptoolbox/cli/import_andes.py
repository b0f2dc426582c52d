"""``sptoolbox import-andes``: an ANDES grid case as a model file on its coherent areas (docs/power.md).

``register(subparsers)`` adds the command; ANDES and the library are imported only when it runs.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

from ._common import EXIT_OK, _nonneg_float, _path, _positive_float, print_json, print_table

__all__ = ["register"]

CASES_HELP = "an ANDES case: kundur, ieee14, ieee39, npcc (stock cases shipped with ANDES) or a case file"


def _areas_arg(text: str) -> int | list[list[str]]:
    """``--areas``: a count (``2``) or the areas themselves, machines by name (``G1,G2;G3,G4``)."""
    if text.strip().lstrip("+-").isdigit():
        value = int(text)
        if value < 2:
            raise argparse.ArgumentTypeError(f"expected a number of areas >= 2 (or the areas by machine name); "
                                             f"got {text!r}")
        return value
    groups = [[g.strip() for g in part.split(",") if g.strip()] for part in text.split(";")]
    if len(groups) == 1 and groups[0]:
        raise argparse.ArgumentTypeError(f"expected at least 2 areas (separated by ';'); got one: {text!r}")
    if len(groups) < 2 or any(not g for g in groups):
        raise argparse.ArgumentTypeError(
            f"expected a number of areas or machine names per area, e.g. 'GENROU_1,GENROU_2;GENROU_3,GENROU_4'; "
            f"got {text!r}")
    return groups


def _damping_arg(text: str) -> float | None:
    return None if text == "case" else _nonneg_float(text)


def register(sub: Any) -> None:
    """Add ``import-andes`` to the subparsers of the ``sptoolbox`` parser."""
    p = sub.add_parser(
        "import-andes",
        help="an ANDES grid case as a model file on its coherent areas (needs the power extra)",
        description="Load an ANDES case, run its power flow and linearization, find the coherent areas and write "
        "a kind = \"lti\" model file: A from ANDES, T = the areas' centre-of-inertia angles and speeds, one input "
        "per area back-projected to its machines by inertia, Q = I (x) diag(1, omega_s^2) (each area's angle in rad "
        "and its rate in rad/s), R = I and a stabilizing K0. The file is "
        "checked like every model file before it is written (the slow/fast split of T).",
    )
    p.add_argument("case", metavar="CASE", help=CASES_HELP)
    p.add_argument("--out", required=True, type=_path, metavar="FILE", help="model file to write, .json or .toml")
    p.add_argument("--force", action="store_true", help="overwrite FILE if it exists")
    p.add_argument("--areas", type=_areas_arg, default=None, metavar="R",
                   help="number of areas, or the areas as machine names ('G1,G2;G3,G4'); default: where the "
                        "spectrum of M^-1 K has its largest gap")
    p.add_argument("--method", choices=("chow", "kmeans"), default="chow",
                   help="coherency grouping: Chow's reference machines (default) or k-means on the slow eigenvectors")
    p.add_argument("--inputs", choices=("power", "governor", "exciter"), default="power",
                   help="where each machine's input enters: a power injection on its speed equation (default), "
                        "its governor's auxiliary power reference, its exciter's voltage reference (the last two need "
                        "--machines full)")
    p.add_argument("--machines", choices=("classical", "full"), default="classical",
                   help="classical: every machine as ANDES's classical model, controllers dropped (default; the "
                        "model slow coherency is defined on); full: the case's own machine and controller models")
    p.add_argument("--damping", type=_damping_arg, default=0.5, metavar="D",
                   help="classical machines: D_i = D M_i (1/s; default 0.5, every swing mode then decays at "
                        "0.25 1/s); 'case' keeps the case's D")
    p.add_argument("--addfile", type=_path, metavar="DYR", default=None,
                   help="the .dyr dynamic data of a .raw case file")
    p.add_argument("--min-gap", type=_positive_float, default=None, metavar="G",
                   help="write min_gap = G into the file: the smallest accepted ratio of the fast block's slowest "
                        "mode to the slow model's fastest (default 1.5)")
    p.add_argument("--input-weight", type=_positive_float, default=1.0, metavar="R",
                   help="design weight of the area inputs, R = R I (default 1; Q weights each area's angle in rad "
                        "and its rate in rad/s): smaller spends more power, damps the inter-area modes more")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=_cmd_import)


def _modes(lam: Any) -> list[dict[str, float]]:
    """Oscillatory modes (upper half-plane) with frequency (Hz) and damping ratio."""
    import numpy as np

    out = []
    for z in sorted((complex(v) for v in lam if v.imag > 1e-9), key=abs):
        out.append({"eigenvalue": [z.real, z.imag], "frequency_hz": z.imag / (2 * np.pi),
                    "damping_ratio": -z.real / abs(z)})
    return out


def _cmd_import(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    import numpy as np

    from .._core._outputs import check_output
    from ..errors import ModelFileError
    from ..models._files import atomic_write_text, dumps_toml
    from ..power import from_andes

    out = Path(args.out)
    suffix = out.suffix.lower()
    if suffix not in (".json", ".toml"):
        raise ModelFileError(f"{out}: unknown model-file extension {suffix!r}; expected .json or .toml")
    if out.exists() and not args.force:
        raise ModelFileError(f"{out}: exists; refusing to overwrite it (pass --force)")
    if not out.parent.is_dir():  # before ANDES runs, not after
        raise ModelFileError(f"{out}: folder {out.parent} does not exist")
    # A symbolic link (refused even with --force) and a folder that cannot be written, before ANDES runs too.
    check_output(out, args.force, "model file")
    t0 = time.perf_counter()
    plant = from_andes(args.case, areas=args.areas, inputs=args.inputs, machines=args.machines,
                       damping=args.damping, method=args.method, addfile=args.addfile, min_gap=args.min_gap,
                       input_weight=args.input_weight)
    t_andes = time.perf_counter() - t0
    data = plant.to_dict()
    # The file is checked as every command will read it (the split of T above all) before anything is written.
    checked = plant.model(source=str(out))
    text = dumps_toml(data) if suffix == ".toml" else json.dumps(data, indent=1) + "\n"
    atomic_write_text(out, text, overwrite=args.force)
    dec = checked.decomposition
    slow_modes = _modes(dec.slow_eigenvalues)  # the plant's 2r slowest modes: the inter-area ones among them
    k0_margin = float(np.max(np.linalg.eigvals(plant.closed_loop(plant.K0)).real))
    areas = plant.areas
    result = {
        "case": args.case,
        "out": str(out),
        "machines": args.machines,
        "inputs": args.inputs,
        "damping": args.damping,
        "n_states": int(plant.A.shape[0]),
        "n_machines": len(plant.machine_names),
        "n_areas": plant.n_areas,
        "areas": [{"name": f"area{a + 1}", "machines": [plant.machine_names[i] for i in g]}
                  for a, g in enumerate(plant.area_machines)],
        "coherency": None if areas is None else {
            "method": areas.method, "coherency": areas.coherency, "eps_spectral": areas.eps_spectral,
            "reference_machines": [plant.machine_names[i] for i in areas.reference_machines]},
        "eps": float(checked.system.eps),
        "slow_modes": slow_modes,
        "K0_max_real_pole": k0_margin,
        "pflow_iterations": plant.info.get("pflow_iterations"),
        "timings": {"andes_s": t_andes, "total_s": time.perf_counter() - t0},
    }
    if args.json:
        print_json(result)
        return EXIT_OK
    rows = [
        ("case", f"{args.case} ({args.machines} machines, {args.inputs} inputs)"),
        ("states / machines", f"{result['n_states']} / {result['n_machines']}"),
    ]
    for a in result["areas"]:
        rows.append((a["name"], ", ".join(a["machines"])))
    if areas is not None:
        rows.append(("coherency (method)", f"{areas.coherency:.3g} ({areas.method}; eps_spectral "
                                           f"{areas.eps_spectral:.3g})"))
    rows.append(("eps (slow model / fast block)", f"{result['eps']:.3g}"))
    for m in slow_modes:
        rows.append(("slow oscillatory mode", f"{m['frequency_hz']:.3f} Hz, damping ratio {m['damping_ratio']:.3f}"))
    rows.append(("K0 closed loop (max Re eig)", f"{k0_margin:.4g}"))
    rows.append(("written", f"{out} (kind = \"lti\", T = centres of inertia, areas)"))
    rows.append(("time", f"{result['timings']['total_s']:.2f} s"))
    print_table(rows, title="sptoolbox import-andes")
    return EXIT_OK
