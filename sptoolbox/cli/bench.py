"""``sptoolbox bench``: run the benchmark suite of a source checkout, print its table or JSON, check the targets.

The suite is the ``benchmarks/`` package at the top of the source checkout (it is not installed with the
package). It is looked for next to the package (``Path(sptoolbox.__file__).parents[1] / "benchmarks"``), then in
the current directory, unless ``--suite DIR`` names it. Nothing heavy is imported until the command runs.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

from ..errors import SptoolboxError
from ._common import EXIT_FAILED, EXIT_OK, _path, _positive_int, print_json

__all__ = ["BenchError", "SuiteNotFoundError", "find_suite", "load_suite", "register"]

# Files that make a directory a benchmark suite.
_SUITE_MARKERS = ("__init__.py", "targets.toml")
# Name the suite package is imported under (``benchmarks`` is too generic to put on sys.path).
_MODULE_NAME = "sptoolbox_benchmarks"


class SuiteNotFoundError(SptoolboxError, FileNotFoundError):
    """No benchmark suite where one was looked for (the CLI reports it in one line, exit 2)."""


class BenchError(SptoolboxError, ValueError):
    """Bad ``bench`` arguments, such as an unknown case name (exit 2)."""


def _is_suite(path: Path) -> bool:
    return path.is_dir() and all((path / marker).is_file() for marker in _SUITE_MARKERS)


def find_suite(explicit: str | os.PathLike[str] | None = None) -> Path:
    """Locate the benchmark suite directory.

    Parameters
    ----------
    explicit : path, optional
        ``--suite DIR``: used as given (and must be a suite).

    Returns
    -------
    Path
        A directory holding the suite's ``__init__.py`` and ``targets.toml``.

    Raises
    ------
    SuiteNotFoundError
        ``explicit`` is not a suite, or no suite is next to the package or in the current directory.
    """
    if explicit is not None:
        path = Path(explicit)
        if not _is_suite(path):
            what = "does not exist" if not path.exists() else (
                "is not a directory" if not path.is_dir() else "has no __init__.py and targets.toml")
            raise SuiteNotFoundError(f"--suite {path}: {what}; expected the benchmarks/ directory of a sptoolbox "
                                     "source checkout")
        return path.resolve()
    import sptoolbox

    candidates = [Path(sptoolbox.__file__).resolve().parents[1] / "benchmarks", Path.cwd() / "benchmarks"]
    for path in candidates:
        if _is_suite(path):
            return path.resolve()
    raise SuiteNotFoundError(
        f"no benchmark suite found (looked in {candidates[0]} and {candidates[1]}): the suite ships with the "
        "source checkout, not the installed package; run from a source checkout or pass --suite DIR"
    )


def load_suite(path: str | os.PathLike[str]) -> ModuleType:
    """Import the suite package at ``path`` (once per path) under the name ``sptoolbox_benchmarks``.

    Parameters
    ----------
    path : path
        A suite directory (see :func:`find_suite`).

    Returns
    -------
    module
        The suite package (``CASES``, ``run_suite``, ``load_targets``, ``RESULT_KEYS``...).
    """
    path = Path(path).resolve()
    init = path / "__init__.py"
    loaded = sys.modules.get(_MODULE_NAME)
    if loaded is not None and Path(getattr(loaded, "__file__", "")).resolve() == init:
        return loaded
    for name in [m for m in sys.modules if m == _MODULE_NAME or m.startswith(_MODULE_NAME + ".")]:
        del sys.modules[name]  # another suite directory was loaded before: replace it
    spec = importlib.util.spec_from_file_location(_MODULE_NAME, init, submodule_search_locations=[str(path)])
    if spec is None or spec.loader is None:  # pragma: no cover - spec_from_file_location on an existing .py
        raise SuiteNotFoundError(f"{path}: cannot import the benchmark suite")
    module = importlib.util.module_from_spec(spec)
    sys.modules[_MODULE_NAME] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[_MODULE_NAME]
        raise
    return module


def register(sub: Any) -> None:
    """Add ``bench`` to the subparsers of the ``sptoolbox`` parser."""
    p = sub.add_parser(
        "bench", help="run the benchmark suite (timings, accuracy, memory) against its targets",
        description="Time the simulate, learn and certify phases of each benchmark case (medians over repeats), "
        "report the gain error against the model-based reference, the data size, the unknowns and the peak "
        "memory of the learn phase, and compare with the targets in benchmarks/targets.toml. Needs a source "
        "checkout (the suite is not installed with the package).",
        epilog="Exit status: 0 ok, 1 a case failed (or, with --check, a target was missed), 2 bad input.",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object keyed by case instead of a table")
    p.add_argument("--quick", action="store_true",
                   help="one repeat per case and skip the slow paper-style baseline (a smoke run, not a measurement)")
    p.add_argument("--repeats", type=_positive_int, default=None, metavar="N",
                   help="timed runs per case; times are their medians (default 5, 1 with --quick)")
    p.add_argument("--case", dest="cases", action="extend", nargs="+", metavar="NAME",
                   help="run only these cases (repeatable; default: all; see --list)")
    p.add_argument("--check", action="store_true", help="exit 1 if a target is missed")
    p.add_argument("--suite", type=_path, metavar="DIR",
                   help="the benchmarks/ directory (default: next to the package, else ./benchmarks)")
    p.add_argument("--blas-threads", type=_positive_int, default=None, metavar="N",
                   help="set OPENBLAS_NUM_THREADS, OMP_NUM_THREADS and MKL_NUM_THREADS to N before numpy loads "
                   "(default: leave the environment alone); on a shared machine 1 gives steadier timings")
    p.add_argument("--list", action="store_true", help="list the cases and exit")
    p.set_defaults(func=_cmd_bench)


def _progress(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.blas_threads is not None:
        _set_blas_threads(args.blas_threads)
    suite = load_suite(find_suite(args.suite))
    if args.list:
        width = max(len(name) for name in suite.CASES)
        for name in suite.default_order():
            print(f"  {name:<{width}}  {suite.CASES[name].summary}")
        return EXIT_OK
    names = _case_order(suite, args.cases)
    targets = suite.load_targets()
    results = suite.run_suite(
        names, quick=args.quick, repeats=args.repeats, targets=targets,
        on_error="raise" if getattr(args, "debug", False) else "record",
        progress=_progress if sys.stderr.isatty() else None,
    )  # fmt: skip
    if args.json:
        print_json(results)
    else:
        _print_results(results, suite)
    failed = [(name, res["error"]) for name, res in results.items() if res.get("error")]
    for name, error in failed:
        print(f"error: benchmark case {name} failed: {error}", file=sys.stderr)
    if failed:
        return EXIT_FAILED
    if args.check and any(res.get("met") is False for res in results.values()):
        return EXIT_FAILED
    return EXIT_OK


def _set_blas_threads(n: int) -> None:
    """Set the BLAS thread variables; they only act before numpy (and its BLAS) is first imported."""
    names = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    if "numpy" in sys.modules and any(os.environ.get(name) != str(n) for name in names):
        raise BenchError(
            f"--blas-threads {n}: numpy is already imported in this process, so its BLAS thread count is fixed; "
            f"set OPENBLAS_NUM_THREADS={n} in the environment instead"
        )
    for name in names:
        os.environ[name] = str(n)


def _case_order(suite: ModuleType, requested: list[str] | None) -> list[str]:
    """Requested cases (deduplicated, in the order given), or all: toolbox cases first, baselines last."""
    if requested:
        unknown = [name for name in requested if name not in suite.CASES]
        if unknown:
            raise BenchError(f"unknown benchmark case {', '.join(unknown)}; known: {', '.join(suite.default_order())}")
        return list(dict.fromkeys(requested))
    return suite.default_order()


# --------------------------------------------------------------------------- table
_COLUMNS = ("case", "simulate_s", "learn_s", "certify_s", "total_s", "rel_error", "samples", "unknowns", "peak_mb",
            "target")


def _cell(key: str, value: Any) -> str:
    if value is None:
        return "-"
    if key == "rel_error":
        return f"{value:.2e}"
    if key == "peak_mb":
        return f"{value:.1f}"
    if key.startswith("speedup"):
        return f"{value:.1f}x"
    if key.endswith("_s"):
        return f"{value:.3g}" if value >= 1e-3 else f"{value:.2e}"
    return str(value)


def _status(res: dict[str, Any]) -> str:
    if res.get("error"):
        return "ERROR"
    if res.get("skipped"):
        return "skipped"
    if not res.get("targets"):
        return "no target"
    if res.get("met") is None:
        return "unchecked"
    if res["met"]:
        return "met"
    missed = []
    for key, ok in res.get("checks", {}).items():
        if ok is False:
            metric, _, bound = key.rpartition("_")
            value, limit = res.get(metric), res["targets"][key]
            missed.append(f"{metric} {_cell(metric, value)} {'>' if bound == 'max' else '<'} {_cell(metric, limit)}")
    return "MISSED " + "; ".join(missed)


def _ratio(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}x"


def _print_results(results: dict[str, dict[str, Any]], suite: ModuleType) -> None:
    rows = [[_cell(key, res.get(key)) if key != "case" else name for key in _COLUMNS[:-1]] + [_status(res)]
            for name, res in results.items()]
    widths = [max(len(col), *(len(r[i]) for r in rows)) for i, col in enumerate(_COLUMNS)]
    print("sptoolbox bench: median wall-clock seconds per phase")
    for row in [list(_COLUMNS), *rows]:
        pairs = enumerate(zip(row, widths, strict=True))
        cells = [cell.ljust(w) if i == 0 else cell.rjust(w) for i, (cell, w) in pairs]
        cells[-1] = row[-1]  # the status column is last and left-aligned: no padding
        print("  " + "  ".join(cells))
    repeats = sorted({res["repeats"] for res in results.values() if res.get("repeats")})
    loads = [res["load_avg"][0] for res in results.values() if res.get("load_avg")]
    threads = next((res["blas_threads"] for res in results.values() if res.get("repeats")), None)
    print()
    if repeats:
        load = f"; 1-min load average {min(loads):.2f}..{max(loads):.2f} at case start" if loads else ""
        blas = ", ".join(f"{k}={v}" for k, v in (threads or {}).items()) or "BLAS threads: library default"
        print(f"  repeats: {', '.join(map(str, repeats))}{load}; {os.cpu_count()} CPUs; {blas}")
    for name, res in results.items():
        if "speedup_vs" not in res:
            continue
        cpu = res.get("speedup_cpu") or {}
        if res.get("speedup_learn") is None:
            why = res.get("skipped") or (f"run it together with {res['speedup_vs']}" if not res.get("error") else
                                         "the case failed")
            print(f"  speed-up of {res['speedup_vs']} over {name}: not measured ({why})")
        else:
            print(f"  speed-up of {res['speedup_vs']} over the paper-style {name} (ratios of medians): learn "
                  f"{res['speedup_learn']:.1f}x, simulate {res['speedup_simulate']:.1f}x, total "
                  f"{res['speedup_total']:.1f}x wall clock; learn {_ratio(cpu.get('learn'))}, simulate "
                  f"{_ratio(cpu.get('simulate'))}, total {_ratio(cpu.get('total'))} CPU")
    for name, res in results.items():
        if res.get("skipped"):
            print(f"  {name}: skipped: {res['skipped']}")
        if res.get("error"):
            print(f"  {name}: {res['error']}")
    print(f"  peak_mb: {suite.PEAK_MB_METHOD}")
