"""``sptoolbox atlas``: where the slow-state learner works, band top against record length (docs/atlas.md).

Registered by :func:`sptoolbox.cli.build_parser`; nothing heavy is imported until the command runs. Exit status:
0 when the atlas ran (its cells say where learning fails), 1 when the Dask scheduler cannot be reached, 2 for bad
input (including output files that exist without --force).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from ._common import EXIT_OK, SYSTEM_HELP, _path, _positive_int, print_json, print_table

__all__ = ["register", "OUTPUT_FILES", "DEFAULT_BAND_RATIOS", "DEFAULT_RECORD_FRACTIONS"]

# What --out DIR holds: the whole JSON object and the map.
OUTPUT_FILES = {"json": "atlas.json", "figure": "atlas.png"}
# The grid of sptoolbox.study.atlas (repeated here so that parsing imports nothing heavy; a test keeps them equal).
DEFAULT_BAND_RATIOS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 3.0)
DEFAULT_RECORD_FRACTIONS = (0.025, 0.05, 0.1, 0.25, 0.5, 1.0)


def _number_list(kind: type, what: str) -> Any:
    """argparse type: comma-separated numbers of ``kind``, each > 0 (float) or >= 1 (int), none repeated."""

    def parse(text: str) -> tuple[Any, ...]:
        items = [v.strip() for v in text.split(",")]
        if not any(items):
            raise argparse.ArgumentTypeError(f"expected at least one value, got {text!r}")
        if not all(items):
            raise argparse.ArgumentTypeError(f"empty value in {text!r}; expected comma-separated {what}")
        try:
            values = tuple(kind(v) for v in items)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected comma-separated {what}, got {text!r}") from None
        bad = [v for v in values if not (math.isfinite(v) and v > 0)]
        if bad:
            raise argparse.ArgumentTypeError(f"expected {what}; got {bad[0]!r}")
        if len(set(values)) != len(values):
            raise argparse.ArgumentTypeError(f"repeated value in {text!r}; give each once")
        return tuple(sorted(values))

    return parse


def register(sub: Any) -> None:
    """Add the ``atlas`` command to an ``argparse`` subparsers object."""
    p = sub.add_parser(
        "atlas",
        help="failure-mode atlas of the slow-state learner: band top x record length, every cell classified",
        description="For every top of the exploration band (a fraction of SYSTEM's fast bandwidth, the band one "
        "decade below it) and every record length, learn the slow gain (Algorithm 1) for several seeds and "
        "classify each run: accurate (within the O(eps) floor of Kbar), biased, rank_deficient, not_converged, "
        "destabilizing (on the full plant). The learner's default settings are one more cell.",
        epilog="Exit status: 0 the atlas ran, 1 the scheduler is unreachable, 2 bad input. JSON keys and how to "
        "read the map: docs/atlas.md.",
    )
    p.add_argument("system", metavar="SYSTEM", help=SYSTEM_HELP)
    p.add_argument("--band-ratios", type=_number_list(float, "numbers > 0"), default=DEFAULT_BAND_RATIOS,
                   metavar="LIST", help="band tops over the fast bandwidth (default "
                   + ",".join(f"{r:g}" for r in DEFAULT_BAND_RATIOS) + ")")
    p.add_argument("--intervals", type=_number_list(int, "integers >= 1"), default=None,
                   metavar="LIST", help="learning intervals of 0.01 s per run (default: "
                   + ", ".join(f"{100 * f:g} %%" for f in DEFAULT_RECORD_FRACTIONS) + " of the plant's own default "
                   "record; 50,100,200,500,1000,2000 on chow-kokotovic)")
    p.add_argument("--seeds", type=_positive_int, default=5, metavar="N",
                   help="exploration seeds 0..N-1 per cell (default 5); a cell's class is their majority")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                       help="run the learning tasks on N local processes (default: serially)")
    where.add_argument("--scheduler", metavar="ADDR",
                       help="run them on a Dask cluster, e.g. tcp://host:8786 (needs sptoolbox[dask])")
    p.add_argument("--out", type=_path, metavar="DIR",
                   help="write atlas.json (what --json prints) and atlas.png (the map)")
    p.add_argument("--force", action="store_true", help="overwrite the files in DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table (no progress bar)")
    p.set_defaults(func=_cmd_atlas)


def _cmd_atlas(args: argparse.Namespace) -> int:
    from .._core._outputs import check_output_folder
    from ..models import load_model
    from ..study import atlas, open_executor

    paths = check_output_folder(args.out, OUTPUT_FILES, args.force, label="--out") if args.out else None
    plant = load_model(args.system)
    with open_executor(workers=args.workers, scheduler=args.scheduler) as executor:
        # (the atlas refuses a clustered network itself, before any task runs)
        result = atlas(plant, band_ratios=args.band_ratios, intervals=args.intervals, seeds=args.seeds,
                       executor=executor, progress=False if args.json else None)
    data = result.to_dict()
    if paths is not None:
        data["out"] = _write_outputs(result, data, paths, args.force)
    if args.json:
        print_json(data)
    else:
        _print_text(result, data)
    return EXIT_OK


def _write_outputs(result: Any, data: dict[str, Any], paths: dict[str, Path], force: bool) -> dict[str, Any]:
    def draw(path: Path) -> str:
        from ..report import plot_atlas  # (ImportError without matplotlib: a figure_note)

        return plot_atlas(result, path)

    from ._study_outputs import write_figure_and_json

    return write_figure_and_json(data, paths, force, draw, {"json": str(paths["json"])})  # both files or neither


_SHORT = {"accurate": "ok", "biased": "bias", "not_converged": "conv", "rank_deficient": "rank",
          "destabilizing": "UNST", "error": "err"}


def _print_text(result: Any, data: dict[str, Any]) -> None:
    fb = result.fast_bandwidth
    print(f"sptoolbox atlas: {result.system}, band tops {len(result.band_ratios)} x record lengths "
          f"{len(result.intervals)} x seeds {result.seeds} ({len(result.cells) * result.seeds + result.seeds} "
          f"learning runs; {result.executor}, {result.seconds:.1f} s)")
    print(f"  fast bandwidth {fb:.4g} rad/s; accurate = within {100 * result.tolerance:.2g} % of Kbar "
          f"({result.tolerance_rule})")
    print("  cells: the majority class of the seeds (ok accurate, bias biased, conv not converged, rank rank "
          "deficient, UNST destabilizing, err error) and the median ||K - Kbar|| / ||Kbar|| of those that learned")
    header = ("intervals \\ band top / fb", *(f"{r:g}" for r in result.band_ratios))
    lines = [header]
    for n in sorted(result.intervals, reverse=True):
        row = [f"{n:,}"]
        for r in result.band_ratios:
            c = result.cell(r, n)
            gap = "" if c["K_rel_median"] is None else f" {100 * c['K_rel_median']:.2g}%"
            row.append(_SHORT[c["class"]] + gap)
        lines.append(tuple(row))
    widths = [max(len(line[i]) for line in lines) for i in range(len(header))]
    for line in lines:
        print("  " + "  ".join(cell.ljust(w) for cell, w in zip(line, widths, strict=True)).rstrip())
    d, refs = result.default_cell, result.references
    rows = [("default settings", "-" if d["band_ratio"] is None else
             f"band top {d['band_ratio']:.3g} x fb, {d['intervals']:,} intervals: {d['class']}"
             + ("" if d["K_rel_median"] is None else f", {100 * d['K_rel_median']:.2g} % from Kbar"))]
    for key, label in (("K_exact", "K(eps), exact slow model"), ("K_full_slow", "full LQR, slow columns"),
                       ("K_low_frequency", "low-frequency slow model")):
        rel, vs = refs.get(f"{key}_rel"), refs.get(f"default_vs_{key}")
        if rel is not None:
            rows.append((label, f"{100 * rel:.2g} % from Kbar"
                         + ("" if vs is None else f"; the default learned gain is {100 * vs:.2g} % from it")))
    print_table(rows, title="references")
    for note in result.notes:
        print(f"  note: {note}")
    first = next((c for c in result.cells if c["errors"] and c["class"] not in ("accurate", "biased")), None)
    if first is not None:
        print(f"  note: first failed cell (band top {first['band_ratio']:g} x fb, {first['intervals']:,} "
              f"intervals, {first['class']}): {first['errors']}")
    if "out" in data:
        out = data["out"]
        print("  note: wrote " + ", ".join(str(out[k]) for k in ("json", "figure") if out.get(k)))
        if out.get("figure_note"):
            print(f"  note: {out['figure_note']}")
