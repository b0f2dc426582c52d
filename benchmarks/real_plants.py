"""Real two-time-scale plants learned with the toolbox's defaults: the power systems of ``examples/plants/``.

Each case learns the slow gain of one plant file for seeds 0-3 exactly as ``sptoolbox learn FILE --seed S`` does
(:func:`sptoolbox.experiment.run_learning` with default :class:`~sptoolbox.experiment.LearningSettings`: band,
discard and record from the plant's modes, docs/theory/algorithm-1.md#plant-modes, and the block-jackknife
uncertainty, docs/theory/algorithm-1.md#uncertainty). The *simulate* phase is the four runs (each simulates,
learns and computes its uncertainty); the *learn* phase summarizes them: its gain is that of the seed with the
median gap to Kbar (the upper median of an even count), so ``rel_error`` is the median seed's
``||K - Kbar|| / ||Kbar||``; *certify* reports every seed's full-plant stability, gap and ``K_rel``.

The summary refuses (the case then fails with an error, and ``--check`` with it) when a seed does not converge,
does not stabilize the full plant, or misses Kbar by more than 3 % without its own uncertainty saying so
(``uncertainty.K_rel`` at most 3 %): a default that fails silently is the failure these cases exist to catch.
``--quick`` runs seed 0 only.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._harness import Problem, case

__all__ = ["PLANTS", "SEEDS", "TOLERANCE", "defaults_problem"]

PLANTS = Path(__file__).resolve().parents[1] / "examples" / "plants"
SEEDS = (0, 1, 2, 3)
#: The accuracy asked of every seed, and the jackknife level above which a seed counts as flagged (the
#: threshold of UncertaintyWarning).
TOLERANCE = 0.03


@dataclass
class _SeedsSummary:
    """What the harness reads from a learner (``K_``, ``n_samples_``, ...), taken from the median seed's run."""

    K_: np.ndarray
    n_samples_: int
    unknowns_: int
    n_iter_: int
    converged_: bool


def _row(run: Any) -> dict[str, Any]:
    u = run.uncertainty
    return {"seed": run.settings.seed, "K_rel_gap": float(run.K_rel_gap), "K_rel": float(u.K_rel),
            "stable": bool(run.stable), "max_real_pole": float(run.max_real_pole),
            "converged": bool(run.learner.converged_), "iterations": int(run.learner.n_iter_)}


def defaults_problem(path: str | Path, seeds: tuple[int, ...] = SEEDS) -> Problem:
    """Learn ``path``'s slow gain with the defaults for every seed; the median seed's gain against Kbar."""
    from sptoolbox.experiment import LearningSettings, run_learning
    from sptoolbox.models import load_model
    from sptoolbox.reference import slow_lqr

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plant = load_model(str(path))
    s, d = plant.system, plant.design
    Kbar = slow_lqr(s, d.Q, d.R).K
    runs: list[Any] = []

    def run_seeds() -> list[Any]:
        with warnings.catch_warnings():
            # A weak split (eps >= 0.5) warns on every run, an uncertain gain too: the summary judges both.
            warnings.simplefilter("ignore")
            out = [run_learning(plant, "slow", LearningSettings(seed=seed)) for seed in seeds]
        runs[:] = out
        return out

    def summarize(done: list[Any]) -> _SeedsSummary:
        rows = [_row(r) for r in done]
        bad = [f"seed {r['seed']}: " + ("did not converge" if not r["converged"] else
                                        "does not stabilize the full plant" if not r["stable"] else
                                        f"{100 * r['K_rel_gap']:.2f} % from Kbar while its K_rel is "
                                        f"{100 * r['K_rel']:.2f} %")
               for r in rows
               if not r["converged"] or not r["stable"] or (r["K_rel_gap"] > TOLERANCE and r["K_rel"] <= TOLERANCE)]
        if bad:
            raise RuntimeError(f"{plant.name} with the defaults: " + "; ".join(bad))
        order = sorted(range(len(done)), key=lambda i: rows[i]["K_rel_gap"])
        median = done[order[len(order) // 2]]
        L = median.learner
        return _SeedsSummary(K_=np.asarray(L.K_), n_samples_=int(L.n_samples_), unknowns_=int(L.unknowns_),
                             n_iter_=int(np.median([r["iterations"] for r in rows])),
                             converged_=all(r["converged"] for r in rows))

    def certify(K: np.ndarray) -> dict[str, Any]:
        rows = [_row(r) for r in runs]
        return {"stable": all(r["stable"] for r in rows), "max_real_pole": max(r["max_real_pole"] for r in rows),
                "seeds": rows}

    warned = sorted({type(w.message).__name__ for w in caught})
    settings = LearningSettings()
    which = f"seed {seeds[0]}" if len(seeds) == 1 else f"seeds {seeds[0]}-{seeds[-1]}"
    return Problem(
        simulate=run_seeds, learn=summarize, reference_K=Kbar, certify=certify,
        description=f"{plant.name} ({Path(path).name}), slow-state ADP with the defaults, {which}",
        reference="Kbar; rel_error is that of the seed with the median gap (upper median)",
        notes=[f"eps = {s.eps:.3g}; defaults: band, discard and record from the plant's modes, "
               f"interval {settings.interval:g} s, jackknife over {settings.uncertainty_blocks} blocks; "
               "simulate_s = every seed's run_learning (simulate, learn, uncertainty, judge)"]
              + ([f"on load: {', '.join(warned)} (expected: eps >= 0.5)"] if warned else []),
    )  # fmt: skip


@case("kundur_defaults")
def kundur_defaults(quick: bool) -> Problem:
    """Kundur two-area, four-machine system (examples/plants/kundur_two_area.json), defaults, seeds 0-3, vs Kbar."""
    return defaults_problem(PLANTS / "kundur_two_area.json", SEEDS[:1] if quick else SEEDS)


@case("three_area_defaults")
def three_area_defaults(quick: bool) -> Problem:
    """Three-area, six-machine system (examples/plants/three_area.json), defaults, seeds 0-3, vs Kbar."""
    return defaults_problem(PLANTS / "three_area.json", SEEDS[:1] if quick else SEEDS)
