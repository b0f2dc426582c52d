"""``sptoolbox reproduce``: rerun the paper's Section 7 and write the "paper vs sptoolbox" report.

Registered by :func:`sptoolbox.cli.build_parser`; nothing heavy is imported until the command runs. The work is
done by :mod:`sptoolbox.paper._reproduce` (experiments through :mod:`sptoolbox.paper`).
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ._common import EXIT_OK, _nonneg_int, _path, print_json

DEFAULT_OUT = "sptoolbox-report"


def register(sub: Any) -> None:
    """Add ``reproduce`` to the subparsers of the ``sptoolbox`` parser."""
    p = sub.add_parser(
        "reproduce", help="rerun the paper's Section 7 and write a report (Markdown + HTML) with its figures",
        description="Rerun Section 7 (7.1, Table 1, 7.2, 7.3 and Table 2) through sptoolbox.paper and "
        "write report.md, report.html and figures/ into DIR, with a 'paper vs sptoolbox' table for every "
        "published number. An existing report is replaced only with --force.",
    )
    p.add_argument("--out", default=DEFAULT_OUT, type=_path, metavar="DIR",
                   help=f"report directory (default ./{DEFAULT_OUT}); must not exist, be empty, or hold a report")
    p.add_argument("--force", action="store_true", help="replace an existing report in DIR")
    p.add_argument("--quick", action="store_true",
                   help="less data, no full-state 25-agent design and no shaped full output-feedback design "
                   "(seconds instead of about a minute)")
    p.add_argument("--seed", type=_nonneg_int, default=0, help="seed of every exploration design (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object (files, every row) instead of text")
    p.set_defaults(func=_cmd_reproduce)


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from ..paper._reproduce import check_output_dir, run_section_7, write_report

    check_output_dir(args.out, force=args.force)  # refuse before a minute of computing, not after
    # Progress only on a terminal: piped stderr keeps the one-line error contract.
    interactive = not args.json and sys.stderr.isatty()
    progress = (lambda msg: print(f"  {msg} ...", file=sys.stderr, flush=True)) if interactive else None
    result = run_section_7(quick=args.quick, seed=args.seed, progress=progress)
    summary = write_report(result, args.out, force=args.force)
    if args.json:
        print_json(summary)
        return EXIT_OK
    print(f"sptoolbox reproduce: {len(summary['rows'])} published numbers compared"
          + (" (quick mode)" if args.quick else ""))
    for name in ("report.md", "report.html"):
        print(f"  {summary['out']}/{name}")
    from ..paper._report_figures import LEGACY_FIG5

    figures = [f for f in summary["files"] if f.startswith("figures") and not f.endswith(LEGACY_FIG5)]
    print(f"  {summary['out']}/figures/ ({len(figures)} figures; also the deprecated {LEGACY_FIG5}, Figs. 5 and 7 "
          "in one file, for this release)")
    for key, why in summary["skipped"].items():
        print(f"  not run: {key}: {why}")
    return EXIT_OK
