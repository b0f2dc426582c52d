"""The failure-mode atlas of the paper plant: the default grid (8 band tops x 6 record lengths x 5 seeds) on two
worker processes.

The *simulate* phase is the whole atlas as ``sptoolbox atlas chow-kokotovic --workers 2`` runs it: the worker
processes start, 245 learning runs (240 grid runs and 5 at the default settings) run on them and every cell is
classified. The *learn* phase only reads the finished atlas: the median learned gain of the default cell, whose
``rel_error`` against Kbar is reported. No certify phase.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._harness import Problem, case

__all__ = ["atlas_problem"]


@dataclass
class _AtlasSummary:
    """What the harness reads from a learner (``K_``, ``n_samples_``, ...), taken from a finished atlas."""

    K_: np.ndarray
    n_samples_: int
    unknowns_: int
    n_iter_: int
    converged_: bool


def atlas_problem(seeds: int = 5, workers: int = 2) -> Problem:
    """``atlas(chow-kokotovic, seeds=seeds)`` on ``workers`` processes, the default grid."""
    from sptoolbox.models import load_model
    from sptoolbox.reference import slow_lqr

    plant = load_model("chow-kokotovic")
    s, d = plant.system, plant.design
    Kbar = slow_lqr(s, d.Q, d.R).K

    def run_atlas() -> Any:
        from sptoolbox.study import atlas, open_executor

        with open_executor(workers=workers) as ex:
            return atlas(plant, seeds=seeds, executor=ex)

    def summarize(result: Any) -> _AtlasSummary:
        d = result.default_cell
        if d["class"] != "accurate" or "default_K_median" not in result.references:
            raise RuntimeError(f"the default settings are not accurate on the paper plant: {d}")
        return _AtlasSummary(K_=np.asarray(result.references["default_K_median"]), n_samples_=int(d["intervals"]),
                             unknowns_=5, n_iter_=0, converged_=True)

    cells = 8 * 6 * seeds + seeds
    return Problem(
        simulate=run_atlas,
        learn=summarize,
        reference_K=Kbar,
        description=f"failure-mode atlas of the paper plant, 8 band tops x 6 record lengths x {seeds} seeds on "
        f"{workers} processes",
        reference="Kbar; rel_error is that of the default cell's median learned gain",
        notes=[f"simulate_s = the whole atlas (pool start, {cells} learning runs, classification)"],
    )


@case("atlas_paper_plant", skip_quick="a 245-run atlas (about 10 s): run without --quick")
def atlas_paper_plant(quick: bool) -> Problem:
    """The default atlas of the paper plant with --workers 2."""
    return atlas_problem()
