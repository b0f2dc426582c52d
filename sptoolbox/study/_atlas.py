"""The failure-mode atlas of the slow-state learner: exploration band against record length, every cell classified.

Algorithm 1 learns ``Kbar`` from the slow state alone only inside a region of its settings: the exploration must
stay below the fast modes (above them the slow state no longer follows the slow model and the gain is biased by
``O(eps omega)``), and the record must be long enough for the rank condition and for the boundary layer to be
dropped. :func:`atlas` sweeps the top of the band, as a fraction of the plant's fast bandwidth, against the number
of learning intervals, learns for several exploration seeds in each cell, and classifies every run:

``accurate``
    learned, stabilizes the full plant, and within the ``O(eps)`` floor of ``Kbar``
    (:attr:`AtlasResult.tolerance`);
``biased``
    learned and stabilizing, but further from ``Kbar`` than the floor;
``rank_deficient``
    the data do not determine the unknowns (:class:`~sptoolbox.errors.RankError`);
``not_converged``
    the Kleinman iteration failed (an indefinite ``P_k``, no convergence: :class:`~sptoolbox.errors.ConvergenceError`);
``destabilizing``
    learned, but the gain does not stabilize the full plant.

A cell's class is the majority over its seeds (a tie goes to the worse class). The tasks run on any executor of
:mod:`sptoolbox.study` (serially, local processes, Dask), one task per (cell, seed), seeded, so the atlas is the
same on every executor. See docs/atlas.md.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections import Counter
from collections.abc import Sequence
from concurrent.futures import Executor
from typing import Any, NamedTuple

import numpy as np

from ..errors import ConvergenceError, RankError
from ._executors import StudyError, describe_executor, run_tasks

__all__ = ["ATLAS_CLASSES", "DEFAULT_BAND_RATIOS", "DEFAULT_RECORD_FRACTIONS", "AtlasFloor", "AtlasResult", "atlas",
           "atlas_floor", "atlas_task", "classify_run"]

#: The classes, from best to worst (a tie between seeds goes to the later one).
ATLAS_CLASSES = ("accurate", "biased", "not_converged", "rank_deficient", "destabilizing", "error")
#: Top of the exploration band over the plant's fast bandwidth (the default band ends at 0.05).
DEFAULT_BAND_RATIOS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 3.0)
#: Record lengths of the default grid, as fractions of the plant's own default record (50 ... 2,000 intervals on
#: the paper plant, whose default record is 2,000): the grid follows the plant, and its top row is the default's.
DEFAULT_RECORD_FRACTIONS = (0.025, 0.05, 0.1, 0.25, 0.5, 1.0)
#: The band's bottom is its top over this ratio (as in the default band, one decade).
BAND_DECADE = 10.0


class AtlasFloor(NamedTuple):
    """The ``accurate`` floor of the atlas (:func:`atlas_floor`)."""

    #: Relative to ``||Kbar||``: twice the gap ``||K(eps) - Kbar|| / ||Kbar||`` between the exact slow-model gain
    #: and ``Kbar`` (the size of the ``O(eps)`` terms), or ``eps`` when ``K(eps)`` cannot be computed.
    tolerance: float
    #: Which of the two, in words.
    rule: str
    #: ``K(eps)``, shape (m, n_slow), or None when it could not be computed.
    K_exact: np.ndarray | None
    #: Why ``K(eps)`` could not be computed (first line), or None.
    error: str | None
    #: ``Kbar``, shape (m, n_slow): the gain the floor is measured from (and runs are judged against).
    Kbar: np.ndarray


def atlas_floor(plant: Any) -> AtlasFloor:
    """The ``accurate`` floor of the atlas for ``plant``, relative to ``||Kbar||`` (see :class:`AtlasFloor`)."""
    from ..reference import gain_perturbation, slow_lqr

    _require_sp_plant(plant, "atlas_floor")
    s, d = plant.system, plant.design
    Kbar = slow_lqr(s, d.Q, d.R).K
    try:
        K_exact = gain_perturbation(s, d.Q, d.R).K_exact
    except Exception as exc:  # (a plant without a converging exact slow model: the floor falls back to eps)
        return AtlasFloor(float(s.eps), "eps (the exact slow model K(eps) could not be computed)", None,
                          _first_line(exc), Kbar)
    return AtlasFloor(2.0 * _rel(K_exact, Kbar),
                      "twice the O(eps) gap ||K(eps) - Kbar|| / ||Kbar|| of the exact slow model", K_exact, None, Kbar)


def classify_run(plant: Any, settings: Any, *, Kbar: Any, tolerance: float) -> dict[str, Any]:
    """Learn once with the slow-state learner and classify the run as the atlas does.

    Parameters
    ----------
    plant : Plant
        A singularly perturbed or LTI plant.
    settings : LearningSettings
        The record, band, seed, ... of the run.
    Kbar : array_like, shape (m, n_slow)
        The ideal slow gain the run is judged against.
    tolerance : float
        The ``accurate`` floor relative to ``||Kbar||`` (:func:`atlas_floor`).

    Returns
    -------
    dict
        ``class`` (one of :data:`ATLAS_CLASSES`), ``K_rel`` (None when nothing was learned), ``K``, ``band``,
        ``n_intervals``, ``error`` (the failure's first line, or None) and ``run`` (the
        :class:`~sptoolbox.experiment.LearningRun`, or None when the learner raised).
    """
    from ..errors import SptoolboxError
    from ..experiment import run_learning

    _require_sp_plant(plant, "classify_run")
    if isinstance(tolerance, bool) or not isinstance(tolerance, (int, float, np.floating, np.integer)) \
            or not (math.isfinite(tolerance) and tolerance >= 0):
        raise StudyError(f"tolerance must be a number >= 0 (relative to ||Kbar||, e.g. atlas_floor(plant).tolerance); "
                         f"got {tolerance!r}")
    shape = (plant.system.n_inputs, plant.system.n_slow)
    try:
        ref = np.asarray(Kbar, dtype=float)
    except (TypeError, ValueError):
        ref = np.empty(0)
    if ref.shape != shape or not np.all(np.isfinite(ref)) or not np.any(ref):
        raise StudyError(f"Kbar must be a finite, nonzero gain of shape {shape} (m x n_slow); got {Kbar!r}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # (the class says what a warning would; the study has many runs)
        try:
            run = run_learning(plant, "slow", settings)
        except RankError as exc:
            return {"class": "rank_deficient", "error": _first_line(exc), "run": None}
        except ConvergenceError as exc:
            return {"class": "not_converged", "error": _first_line(exc), "run": None}
        except SptoolboxError as exc:
            return {"class": "error", "error": _first_line(exc), "run": None}
    K = np.asarray(run.learner.K_, dtype=float)
    K_rel = _rel(K, ref)
    if run.stable is False:
        cls = "destabilizing"
    else:
        cls = "accurate" if K_rel <= tolerance else "biased"
    return {"class": cls, "K_rel": K_rel, "K": K.tolist(), "band": [float(b) for b in run.settings.band],
            "n_intervals": int(run.settings.n_intervals), "error": None, "run": run}


def atlas_task(plant: Any, band: tuple[float, float] | None, n_intervals: int | None, seed: int,
               interval: float, tolerance: float, Kbar: list[list[float]]) -> dict[str, Any]:
    """One learning run of the atlas, classified (module level: process pools and Dask import it by name).

    ``band`` / ``n_intervals`` None: the learner's defaults (the atlas's default cell).
    """
    from ..experiment import LearningSettings

    settings = LearningSettings(n_intervals=n_intervals, band=band, seed=seed, interval=interval,
                                uncertainty_blocks=None)  # (judged against the model: no jackknife per run)
    out = classify_run(plant, settings, Kbar=Kbar, tolerance=tolerance)
    out.pop("run")  # (results cross process boundaries: the summary only)
    return out


def _require_sp_plant(plant: Any, what: str) -> None:
    """A Plant with a singularly perturbed system (from load_model), or StudyError naming ``what``."""
    from ..models import SingularlyPerturbedSystem

    if not isinstance(getattr(plant, "system", None), SingularlyPerturbedSystem) or not hasattr(plant, "design"):
        kind = "a clustered network" if hasattr(plant, "network") else type(plant).__name__
        raise StudyError(f"{what} takes a singularly perturbed or LTI plant (a Plant from load_model: Algorithm 1); "
                         f"got {kind}")


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


@dataclasses.dataclass(frozen=True)
class AtlasResult:
    """What :func:`atlas` measured.

    Attributes
    ----------
    system : str
    band_ratios, intervals : tuple
        The grid: band tops over the fast bandwidth (columns), learning intervals (rows).
    seeds : int
    fast_bandwidth : float
        rad/s; the band of a cell is ``(ratio fb / 10, ratio fb)``.
    tolerance : float
        The ``accurate`` floor, relative to ``||Kbar||``: twice the gap between the exact slow-model gain
        ``K(eps)`` and ``Kbar`` (the size of the ``O(eps)`` terms), or ``eps`` when ``K(eps)`` is not available.
    tolerance_rule : str
        Which of the two, in words.
    notes : list of str
        What the map cannot show by itself: the default settings off the grid, ``Kbar`` not stabilizing the full
        plant, the floor's fallback.
    cells : list of dict
        One per (band ratio, intervals): ``band_ratio``, ``band``, ``intervals``, ``class``, ``counts`` (per
        class), ``K_rel_median``, ``K_rel_spread`` (max - min over the seeds that learned; None when none did),
        ``errors`` (the first failure's message, or None).
    default_cell : dict
        The same for the learner's default settings, with the ``band_ratio`` and ``intervals`` they resolve to.
    references : dict
        ``Kbar``, ``K_exact`` (``K(eps)``), ``K_full_slow`` (the full LQR gain's slow columns),
        ``K_low_frequency`` (:func:`~sptoolbox.reference.low_frequency_gain`: the gain the learner tends to when
        its band is far below the fast modes), their gaps to ``Kbar`` (``*_rel``), and ``default_K_median``'s gaps
        to each (``default_vs_*``).
    seconds : float
    executor : str
    """

    system: str
    band_ratios: tuple[float, ...]
    intervals: tuple[int, ...]
    seeds: int
    fast_bandwidth: float
    tolerance: float
    tolerance_rule: str
    notes: list[str]
    cells: list[dict[str, Any]]
    default_cell: dict[str, Any]
    references: dict[str, Any]
    seconds: float
    executor: str

    def cell(self, band_ratio: float, intervals: int) -> dict[str, Any]:
        """The cell of a grid point."""
        for c in self.cells:
            if math.isclose(c["band_ratio"], band_ratio) and c["intervals"] == intervals:
                return c
        raise KeyError(f"no cell at band ratio {band_ratio:g}, {intervals} intervals")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (``sptoolbox atlas --json``)."""
        return {"system": self.system, "band_ratios": list(self.band_ratios), "intervals": list(self.intervals),
                "seeds": self.seeds, "fast_bandwidth": self.fast_bandwidth, "tolerance": self.tolerance,
                "tolerance_rule": self.tolerance_rule, "notes": list(self.notes),
                "classes": list(ATLAS_CLASSES), "cells": self.cells, "default_cell": self.default_cell,
                "references": self.references, "seconds": self.seconds, "executor": self.executor}


def atlas(plant: Any, *, band_ratios: Sequence[float] = DEFAULT_BAND_RATIOS,
          intervals: Sequence[int] | None = None, seeds: int = 5, executor: Executor | None = None,
          progress: bool | None = False) -> AtlasResult:
    """Classify the slow-state learner's runs over a grid of band tops and record lengths (docs/atlas.md).

    Parameters
    ----------
    plant : Plant
        A singularly perturbed or LTI plant (its design table's weights and ``K0``).
    band_ratios : sequence of float
        Band tops over the plant's fast bandwidth (each > 0); the band is one decade below its top.
    intervals : sequence of int, optional
        Learning intervals per run (each an integer >= 1), after the default discard window. Default:
        :data:`DEFAULT_RECORD_FRACTIONS` of the plant's own default record (50 ... 2,000 on the paper plant).
    seeds : int
        Exploration seeds ``0 .. seeds - 1`` per cell (>= 1).
    executor : concurrent.futures.Executor, optional
        :func:`~sptoolbox.study.open_executor`; default serial.
    progress : bool or None

    Returns
    -------
    AtlasResult

    Raises
    ------
    StudyError
        A clustered network, an empty or invalid grid, ``seeds < 1``.
    AssumptionError
        The learner cannot start on this plant (no stabilizing ``K0``), checked before any run: the same refusal
        as ``run_learning``'s.
    """
    from ..experiment import LearningSettings
    from ..experiment._registry import learner_spec
    from ..reference import full_lqr, low_frequency_gain

    if hasattr(plant, "network"):
        raise StudyError(f"atlas takes a singularly perturbed or LTI plant (Algorithm 1); {plant.name} is a "
                         "clustered network")
    try:
        ratios = tuple(float(r) for r in band_ratios if not isinstance(r, bool))
    except (TypeError, ValueError):
        ratios = ()
    if not ratios or len(ratios) != len(band_ratios) or any(not (math.isfinite(r) and r > 0) for r in ratios):
        raise StudyError(f"band_ratios must be numbers > 0; got {list(band_ratios)!r}")
    if intervals is not None:
        ok = all(isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n >= 1 for n in intervals)
        if not intervals or not ok:
            raise StudyError(f"intervals must be integers >= 1; got {list(intervals)!r}")
    if len(set(ratios)) != len(ratios) or (intervals is not None and len(set(intervals)) != len(intervals)):
        raise StudyError("band_ratios and intervals must not repeat a value")
    if isinstance(seeds, bool) or int(seeds) < 1:
        raise StudyError(f"seeds must be at least 1; got {seeds!r}")
    # The learner's own checks first (a K0 that stabilizes, ...): a plant it cannot start on is refused here, not
    # reported as a map of failed cells.
    learner_spec(plant, "slow").prepare(plant, LearningSettings(), {})
    s, d = plant.system, plant.design
    fb = float(s.fast_bandwidth)
    tolerance, rule, K_exact, floor_error, Kbar = atlas_floor(plant)
    refs: dict[str, Any] = {"Kbar": Kbar.tolist()}
    notes: list[str] = []
    if K_exact is not None:
        refs.update(K_exact=K_exact.tolist(), K_exact_rel=_rel(K_exact, Kbar))
    else:
        refs.update(K_exact=None, K_exact_rel=None, K_exact_error=floor_error)
        notes.append(f"the floor fell back to eps = {s.eps:.3g}: {floor_error}")
    try:
        from ..reference import slow_gain_cost

        if not math.isfinite(slow_gain_cost(s, Kbar, d.Q, d.R, S0=np.eye(s.n_states))):
            notes.append("Kbar itself does not stabilize the full plant: 'accurate' is measured against a gain "
                         "that should not be applied (the time scales are too weakly separated for the reduced "
                         "design)")
    except Exception:  # (the cost check is a courtesy; the cells' own verdicts stand)
        pass
    try:
        K_low = low_frequency_gain(s, d.Q, d.R)
        refs.update(K_low_frequency=K_low.tolist(), K_low_frequency_rel=_rel(K_low, Kbar))
    except Exception as exc:  # (eps far too large for the first-order model)
        K_low = None
        refs.update(K_low_frequency=None, K_low_frequency_rel=None, K_low_frequency_error=_first_line(exc))
    try:
        K_full = full_lqr(s, d.Q_full, d.R_full).K[:, : s.n_slow]
        refs.update(K_full_slow=K_full.tolist(), K_full_slow_rel=_rel(K_full, Kbar))
    except Exception as exc:
        K_full = None
        refs.update(K_full_slow=None, K_full_slow_rel=None, K_full_slow_error=_first_line(exc))
    interval = 0.01
    common = {"plant": plant, "interval": interval, "tolerance": tolerance, "Kbar": Kbar.tolist()}
    per = int(seeds)
    # The default cell first: its record length scales the default grid.
    last, t_default = run_tasks(atlas_task, [{**common, "band": None, "n_intervals": None, "seed": k}
                                             for k in range(per)], executor, progress=False)
    learned = [x for x in last if x.get("band") is not None]
    band = learned[0]["band"] if learned else None
    n_default = learned[0]["n_intervals"] if learned else None
    default = _cell(None if band is None else band[1] / fb, n_default, band, last)
    if intervals is None:
        if n_default is None:
            raise StudyError("the default settings did not learn on any seed, so the default record length (which "
                             f"scales the default grid) is unknown; give intervals explicitly ({default['errors']})")
        counts = tuple(dict.fromkeys(max(1, int(round(f * n_default))) for f in DEFAULT_RECORD_FRACTIONS))
    else:
        counts = tuple(int(n) for n in intervals)
    counts = tuple(sorted(counts))
    ratios = tuple(sorted(ratios))
    grid = [(r, n) for n in counts for r in ratios]
    tasks = [{**common, "band": (r * fb / BAND_DECADE, r * fb), "n_intervals": n, "seed": k}
             for r, n in grid for k in range(per)]
    results, seconds = run_tasks(atlas_task, tasks, executor, progress=progress, desc="atlas")
    seconds += t_default
    cells = [_cell(r, n, (r * fb / BAND_DECADE, r * fb), results[i * per:(i + 1) * per])
             for i, (r, n) in enumerate(grid)]
    if default["band_ratio"] is not None and not (ratios[0] <= default["band_ratio"] <= ratios[-1]
                                                  and counts[0] <= default["intervals"] <= counts[-1]):
        notes.append(f"the default settings (band top {default['band_ratio']:.3g} x the fast bandwidth, "
                     f"{default['intervals']:,} intervals) lie off the grid")
    if learned:
        K_med = np.median(np.array([x["K"] for x in learned]), axis=0)
        refs["default_K_median"] = K_med.tolist()
        refs["default_vs_Kbar"] = _rel(K_med, Kbar)
        refs["default_vs_K_exact"] = None if K_exact is None else _rel(K_med, K_exact)
        refs["default_vs_K_full_slow"] = None if K_full is None else _rel(K_med, K_full)
        refs["default_vs_K_low_frequency"] = None if K_low is None else _rel(K_med, K_low)
    return AtlasResult(system=plant.name, band_ratios=ratios, intervals=counts, seeds=per, fast_bandwidth=fb,
                       tolerance=float(tolerance), tolerance_rule=rule, notes=notes, cells=cells,
                       default_cell=default, references=refs,
                       seconds=float(seconds), executor=describe_executor(executor))


def _rel(K: np.ndarray, ref: np.ndarray) -> float:
    return float(np.linalg.norm(np.asarray(K) - np.asarray(ref)) / np.linalg.norm(ref))


def _cell(ratio: float | None, n: int | None, band: Any, runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """A cell's summary; a run the executor could not run (``{"error": ...}`` only) counts as ``error``."""
    classes = [x.get("class", "error") for x in runs]
    counts = Counter(classes)
    top = max(counts.values())
    majority = max((c for c in counts if counts[c] == top), key=ATLAS_CLASSES.index)
    rels = [x["K_rel"] for x in runs if x.get("K_rel") is not None]
    # The message of the cell's own class when that class is a failure, else the first failure's
    first_error = next((x["error"] for x in runs if x.get("error") and x.get("class", "error") == majority),
                       next((x["error"] for x in runs if x.get("error")), None))
    return {"band_ratio": ratio, "band": None if band is None else [float(b) for b in band], "intervals": n,
            "class": majority, "counts": {c: counts.get(c, 0) for c in ATLAS_CLASSES},
            "K_rel_median": float(np.median(rels)) if rels else None,
            "K_rel_spread": float(max(rels) - min(rels)) if rels else None, "errors": first_error}
