"""The sptoolbox benchmark suite: timed simulate / learn / certify phases against the targets in ``targets.toml``.

Run it with ``sptoolbox bench`` (from a source checkout) or ``python -m benchmarks``. A case is one function
decorated with :func:`case` in a module imported below; its targets are a table in ``targets.toml``.
See docs/benchmarks.md.
"""

from __future__ import annotations

from . import baseline as baseline  # noqa: F401  (registers the paper-style baseline case)
from . import chow_kokotovic as chow_kokotovic  # noqa: F401  (registers the Section 7.1 cases)
from . import gap as gap  # noqa: F401  (registers the gap-study case)
from . import large_networks as large_networks  # noqa: F401  (registers the 1,000-agent cases)
from . import networks as networks  # noqa: F401  (registers the network cases)
from . import notebooks as notebooks  # noqa: F401  (registers the teaching-notebook cases)
from . import output_feedback as output_feedback  # noqa: F401  (registers the Section 7.3 output-feedback case)
from . import power as power  # noqa: F401  (registers the ANDES grid cases)
from . import real_plants as real_plants  # noqa: F401  (registers the power-system cases of examples/plants)
from . import study_atlas as study_atlas  # noqa: F401  (registers the failure-mode atlas case)
from ._harness import (
    CASES,
    DEFAULT_REPEATS,
    PEAK_MB_METHOD,
    QUICK_REPEATS,
    RESULT_KEYS,
    TARGETS_FILE,
    Case,
    Problem,
    TargetsError,
    case,
    default_order,
    evaluate_targets,
    load_targets,
    run_case,
    run_suite,
)

__all__ = [
    "CASES",
    "DEFAULT_REPEATS",
    "PEAK_MB_METHOD",
    "QUICK_REPEATS",
    "RESULT_KEYS",
    "TARGETS_FILE",
    "Case",
    "Problem",
    "TargetsError",
    "case",
    "default_order",
    "evaluate_targets",
    "load_targets",
    "run_case",
    "run_suite",
]
