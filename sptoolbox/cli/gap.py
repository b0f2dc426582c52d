"""``sptoolbox gap``: the O(eps) gap study from the command line (paper Theorem 2).

Registered by :func:`sptoolbox.cli.build_parser`; nothing heavy is imported until the command runs. Exit status:
0 when the sweep ran (some learning runs may have failed: their rows say why), 1 when every learning run failed
or the Dask scheduler cannot be reached, 2 for bad input (including output files that exist without --force).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from ._common import (
    EXIT_FAILED,
    EXIT_OK,
    SYSTEM_HELP,
    _band,
    _nonneg_float,
    _nonneg_int,
    _path,
    _positive_int,
    print_json,
    print_table,
)

__all__ = ["register", "DEFAULT_EPS", "OUTPUT_FILES"]

DEFAULT_EPS = (0.1, 0.03, 0.01, 0.003, 0.001)
# What --out DIR holds: the tidy rows, the whole JSON object, the log-log figure.
OUTPUT_FILES = {"csv": "gap.csv", "json": "gap.json", "figure": "gap.png"}


def _eps_list(text: str) -> tuple[float, ...]:
    items = text.split(",")
    if len(items) > 1 and any(not v.strip() for v in items):
        raise argparse.ArgumentTypeError(f"an empty item in {text!r}; expected comma-separated numbers > 0 "
                                         "(e.g. 0.1,0.01)")
    try:
        values = tuple(float(v) for v in items if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers > 0 (e.g. 0.1,0.01), got {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError(f"expected at least one eps value, got {text!r}")
    bad = [v for v in values if not (math.isfinite(v) and v > 0)]
    if bad:
        raise argparse.ArgumentTypeError(f"every eps must be a finite number > 0, got {bad[0]!r}")
    if len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"repeated eps value in {text!r}; give each once (--seeds gives repeats)")
    return values


def _level(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a level in (0, 1), got {text!r}") from None
    if not 0 < value < 1:
        raise argparse.ArgumentTypeError(f"expected a level in (0, 1), got {text!r}")
    return value


def register(sub: Any) -> None:
    """Add the ``gap`` command to an ``argparse`` subparsers object."""
    p = sub.add_parser(
        "gap",
        help="O(eps) gap study: sweep eps, learn per seed, fit log-log slopes with confidence intervals",
        description="For each eps (the SYSTEM's eps is replaced by each value) and each exploration seed: learn "
        "the slow gain from simulated data (Algorithm 1) and measure its gap to Kbar; beside it the exact-slow-model "
        "gain K(eps), the cost of Kbar on the full plant against Jbar, and the composite controller against the "
        "full optimum. Fits log-log slopes with confidence intervals (Theorem 2: about 1; composite: about 2).",
        epilog="Exit status: 0 the sweep ran (failed learning runs are reported in their rows), 1 every learning "
        "run failed or the scheduler is unreachable, 2 bad input. JSON keys: docs/cli.md; the study: docs/gap.md.",
    )
    p.add_argument("system", metavar="SYSTEM", help=SYSTEM_HELP)
    p.add_argument("--eps", type=_eps_list, default=DEFAULT_EPS, metavar="LIST",
                   help="comma-separated eps values (default 0.1,0.03,0.01,0.003,0.001)")
    p.add_argument("--seeds", type=_nonneg_int, default=5, metavar="N",
                   help="exploration seeds 0..N-1 per eps, a learning run each (default 5; 0: model-based only)")
    p.add_argument("--samples", type=_positive_int, default=2000, metavar="N",
                   help="learning intervals per run (default 2000, of 0.01 s)")
    p.add_argument("--band", type=_band, default=None, metavar="LO,HI",
                   help="exploration band in rad/s for every eps (default: the default band of the largest eps)")
    p.add_argument("--band-per-eps", action="store_true",
                   help="give each eps its own default band, as `sptoolbox learn --eps` does (the exploration "
                   "then changes with eps; see docs/gap.md)")
    p.add_argument("--z-weight", type=_nonneg_float, default=None, metavar="W",
                   help="weight W on every fast state in Q_full for the composite controller and the full "
                   "optimum (default: the SYSTEM's Q_full; 1 on chow-kokotovic gives blkdiag(10 I2, I2))")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                       help="run the learning tasks on N local processes (default: serially)")
    where.add_argument("--scheduler", metavar="ADDR",
                       help="run them on a Dask cluster, e.g. tcp://host:8786 (needs sptoolbox[dask])")
    p.add_argument("--confidence", type=_level, default=0.95, metavar="LEVEL",
                   help="level of the slopes' confidence intervals (default 0.95)")
    p.add_argument("--out", type=_path, metavar="DIR",
                   help="write gap.csv (the rows), gap.json (what --json prints) and gap.png (the figure) to DIR")
    p.add_argument("--force", action="store_true", help="overwrite the files in DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table (no progress bar)")
    p.set_defaults(func=_cmd_gap)


def _output_paths(out: str, force: bool) -> dict[str, Path]:
    """The files of ``--out DIR``, checked before the sweep runs so no work is lost to a refusal.

    ``DIR`` may be missing (it is created), but its parent must exist: a mistyped path is refused, not created.
    """
    from .._core._outputs import check_output_folder

    return check_output_folder(out, OUTPUT_FILES, force, label="--out")


def _write_outputs(result: Any, data: dict[str, Any], paths: dict[str, Path], force: bool) -> dict[str, Any]:
    def draw(path: Path) -> str:
        from ..report import plot_gap_study  # (ImportError without matplotlib: a figure_note)

        return plot_gap_study(result, path)

    from ._study_outputs import write_figure_and_json

    # All three files or none (a full disk at the figure leaves no gap.csv that a rerun would refuse to replace);
    # gap.json last, so that it is the --json object, "out" included.
    return write_figure_and_json(data, paths, force, draw, {"csv": str(paths["csv"]), "json": str(paths["json"])},
                                 first=lambda: result.to_csv(paths["csv"], overwrite=force))


def _cmd_gap(args: argparse.Namespace) -> int:
    from ..experiment import LearningSettings
    from ..models import load_model
    from ..study import eps_sweep, open_executor
    from ..study._executors import StudyError

    paths = _output_paths(args.out, args.force) if args.out else None  # (before anything is loaded or computed)
    plant = load_model(args.system)
    if hasattr(plant, "network"):
        raise StudyError(f"gap takes a singularly perturbed plant (Theorem 2, Algorithm 1); {plant.name} is a "
                         "clustered network")
    if args.band is not None and args.band_per_eps:
        raise StudyError("give --band or --band-per-eps, not both")
    # Every row is judged against the model: no per-run jackknife (see sptoolbox.study._sweep._settings).
    settings = LearningSettings(n_intervals=args.samples, band=args.band, uncertainty_blocks=None)
    with open_executor(workers=args.workers, scheduler=args.scheduler) as executor:
        result = eps_sweep(plant, args.eps, seeds=args.seeds, settings=settings, z_weight=args.z_weight,
                           band_rule="per-eps" if args.band_per_eps else "fixed", executor=executor,
                           progress=False if args.json else None, confidence=args.confidence)
    data = result.to_dict()
    if paths is not None:
        data["out"] = _write_outputs(result, data, paths, args.force)
    learning = [r for r in result.rows if r["seed"] is not None]
    all_failed = bool(learning) and all(r["status"] != "ok" for r in learning)
    if args.json:
        print_json(data)
    else:
        _print_text(result, data, plant)
    if all_failed:
        print(f"error: all {len(learning)} learning runs failed (first: {learning[0]['error']})", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _g(x: Any, digits: int = 4) -> str:
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    return f"{x:.{digits}g}"


def _print_text(result: Any, data: dict[str, Any], plant: Any) -> None:
    n_learn = sum(r["seed"] is not None for r in result.rows)
    print(f"sptoolbox gap: {result.system}, {len(result.values)} eps values x {len(result.seeds)} seeds "
          f"({n_learn} learning runs, {len(result.values)} reference points; "
          f"{result.executor}, {result.seconds:.1f} s)")
    band = result.config["band"]
    print("  exploration band: " + ("the default band of each eps" if band == "per-eps" else
                                    f"{band[0]:.4g} to {band[1]:.4g} rad/s for every eps"))
    header = ("eps", "||K_learned - Kbar|| mean [min, max]", "||K(eps) - Kbar||", "|J(Kbar) - Jbar|",
              "|J_comp - J_opt|", "eps* learned (min)", "failed")
    lines = [header]
    for s in result.summary():
        learned = "-" if s["K_learned_gap_mean"] is None else (
            f"{_g(s['K_learned_gap_mean'])} [{_g(s['K_learned_gap_min'])}, {_g(s['K_learned_gap_max'])}]")
        eps_star = s["eps_star_learned_min"]
        lines.append((f"{s['eps']:g}", learned, _g(s["K_exact_slow_gap"]), _g(s["J_slow_on_full_gap"]),
                      _g(s["J_composite_gap"]), _g(eps_star if eps_star is None or math.isfinite(eps_star)
                                                     else "inf"), f"{s['failed']}/{s['seeds']}"))
    widths = [max(len(row[i]) for row in lines) for i in range(len(header))]
    for row in lines:
        print("  " + "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip())
    conf = result.config["confidence"]
    expect = {"K_learned": "Theorem 2: ~1", "K_exact_slow": "Theorem 2: ~1", "J_slow_on_full": "Theorem 2: ~1",
              "J_composite": "composite control: ~2 with a weight on z"}
    rows = []
    for key, s in result.slopes.items():
        if s.slope is None:
            rows.append((key, f"no fit ({s.note})"))
            continue
        ci = "" if s.ci_low is None else f"  [{s.ci_low:.3f}, {s.ci_high:.3f}]"
        rows.append((key, f"{s.slope:.3f}{ci}  n = {s.n}  ({expect[key]})"))
    print_table(rows, title=f"log-log slopes ({conf:.0%} confidence intervals)")
    notes = []
    r = plant.system.n_slow
    if not any(any(v != 0 for v in row[r:]) for row in data["config"]["Q_full"][r:]):
        notes.append("Q_full = T'QT (no weight on z): the composite controller is the slow design; "
                     "--z-weight W weights z")
    failed = result.failed
    if failed:
        f = failed[0]
        notes.append(f"{len(failed)} of {n_learn} learning runs failed; first: eps = {f['eps']:g}, seed {f['seed']}: "
                     f"{f['error']}")
    if "out" in data:
        out = data["out"]
        notes.append("wrote " + ", ".join(str(out[k]) for k in ("csv", "json", "figure") if out.get(k)))
        if out.get("figure_note"):
            notes.append(out["figure_note"])
    for note in notes:
        print(f"  note: {note}")
