"""Parameter sweeps of the reduced design: O(eps) gaps (Theorem 2), Q scale (Remark 1, Theorem 3), data length.

Each sweep point is one plant; for each point one *reference task* computes the model-based ground truth (Kbar,
Jbar, the cost of Kbar on the full plant, the exact-slow-model gain K(eps) and the first-order dK, the composite
controller and the full optimum) and one *learning task per seed* runs :func:`sptoolbox.experiment.run_learning`
(Algorithm 1, the slow-state learner: data and weights only) and :func:`sptoolbox.certify.eps_star` of the learned
gain. The tasks go to any :class:`concurrent.futures.Executor` (see :mod:`sptoolbox.study._executors`). A task
depends only on its arguments, its exploration seed included, so the rows do not depend on the executor
(the tasks are in :mod:`sptoolbox.study._tasks`).

The rows are tidy: one per (sweep value, seed), with the reference columns of its sweep value repeated. A
learning task that fails (for instance Kleinman's iteration meeting an indefinite ``P`` at a large eps) keeps its
row with ``status = "failed"`` and the one-line ``error``; the other rows and the fits use what succeeded.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._executors import SerialExecutor, StudyError, describe_executor, run_tasks
from ._slopes import Slope, loglog_slope
from ._table import json_ready, rows_to_csv, rows_to_frame, write_csv
from ._tasks import fro, run_task

__all__ = ["SweepResult", "eps_sweep", "q_scale_sweep", "exploration_length_sweep", "with_z_weight",
           "EPS_COLUMNS", "SLOPE_COLUMNS"]

# The eps sweep's slope keys and the row column each one fits (log-log against eps).
SLOPE_COLUMNS = {
    "K_learned": "K_learned_gap",          # ||K_learned(eps) - Kbar||_F, every seed (Theorem 2: slope ~ 1)
    "K_exact_slow": "K_exact_slow_gap",    # ||K(eps) - Kbar||_F, K(eps) the LQR gain of the Chang slow model
    "J_slow_on_full": "J_slow_on_full_gap",  # |J(Kbar on the full plant) - Jbar| (Theorem 2: slope ~ 1)
    "J_composite": "J_composite_gap",      # |J_composite - J_full_opt|, both with Q_full (slope ~ 2)
}
_EXTRA_SLOPE_COLUMNS = {
    "J_learned": "J_learned_gap",                      # |J(K_learned on the full plant) - Jbar|
    "dK_second_order": "dK_second_order_residual",     # ||K(eps) - Kbar - dK||_F: dK is first order, so ~ 2
}

_LEARNED_COLUMNS = ("K_learned_gap", "K_learned_rel_gap", "J_learned_on_full", "J_learned_gap", "eps_star_learned",
                    "stable", "iterations", "converged", "samples", "rank", "condition", "exploration_time")
_LEARNED_STATS = ("K_learned_gap", "K_learned_rel_gap", "J_learned_on_full", "J_learned_gap", "eps_star_learned",
                  "iterations")
_HEAD = ("study", "system", "seed", "status", "error")
EPS_COLUMNS = (
    "study", "system", "eps", "seed", "status", "error", *_LEARNED_COLUMNS,
    "K_exact_slow_gap", "dK_first_order_norm", "dK_second_order_residual", "Jbar", "J_slow_on_full",
    "J_slow_on_full_gap", "J_composite", "J_full_opt", "J_composite_gap",
    "K_learned", "Kbar", "K_exact_slow", "dK_first_order", "reference_error", "reference_warnings", "warnings",
)
_EPS_MODEL_STATS = ("K_exact_slow_gap", "dK_first_order_norm", "dK_second_order_residual", "Jbar", "J_slow_on_full",
                    "J_slow_on_full_gap", "J_composite", "J_full_opt", "J_composite_gap")
_Q_COLUMNS = (
    "study", "system", "q", "eps", "seed", "status", "error", *_LEARNED_COLUMNS,
    "lambda_min_Q", "learning_error_term", "thm3_margin", "Jbar", "J_slow_on_full", "eps_star_Kbar",
    "K_learned", "Kbar", "reference_error", "reference_warnings", "warnings",
)
_LENGTH_COLUMNS = (
    "study", "system", "n_intervals", "eps", "seed", "status", "error", *_LEARNED_COLUMNS,
    "Jbar", "J_slow_on_full", "K_learned", "Kbar", "reference_error", "reference_warnings", "warnings",
)


# --------------------------------------------------------------------------- result
@dataclass(frozen=True, eq=False)
class SweepResult:
    """The rows of a sweep, its fitted log-log slopes, and how it ran.

    Attributes
    ----------
    study : {"eps", "q_scale", "exploration_length"}
    system : str
        Name of the plant (family).
    parameter : str
        The swept column: ``"eps"``, ``"q"`` or ``"n_intervals"``.
    values : list of float
        The sweep values, in order.
    seeds : list of int
        Exploration seeds of the learning tasks (empty: references only).
    rows : list of dict
        One per (value, seed) (one per value without seeds); columns in :attr:`columns`.
    slopes : dict of str to Slope
        For the eps sweep the keys ``K_learned``, ``K_exact_slow``, ``J_slow_on_full``, ``J_composite``
        (see :data:`SLOPE_COLUMNS`); descriptive rates for the other sweeps.
    extra_slopes : dict of str to Slope
        Further rates (eps sweep: ``J_learned``, the learned gain's cost gap; ``dK_second_order``).
    columns : tuple of str
        Column order of :attr:`rows` in tables.
    config : dict
        What was swept: learner, settings, ``Q_full``, confidence level.
    seconds : float
        Wall-clock time of the run (all tasks).
    executor : str
        Where the tasks ran (``serial``, ``processes(N)``, ``dask``...).
    task_seconds : list of float
        Wall-clock seconds of each task, in submission order (not part of the rows: they vary run to run).
    """

    study: str
    system: str
    parameter: str
    values: list[float]
    seeds: list[int]
    rows: list[dict[str, Any]]
    slopes: dict[str, Slope]
    extra_slopes: dict[str, Slope]
    columns: tuple[str, ...]
    config: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0
    executor: str = "serial"
    task_seconds: list[float] = field(default_factory=list)

    @property
    def failed(self) -> list[dict[str, Any]]:
        """Rows whose learning task failed (``status == "failed"``)."""
        return [r for r in self.rows if r["status"] != "ok"]

    def summary(self) -> list[dict[str, Any]]:
        """Monte Carlo summary per sweep value: mean, standard deviation, min and max over the seeds.

        Returns
        -------
        list of dict
            One per sweep value with ``<parameter>``, ``seeds``, ``ok``, ``failed``, ``<col>_mean``, ``<col>_std``
            (sample standard deviation; ``None`` with fewer than two values), ``<col>_min``, ``<col>_max`` of the
            learned quantities, and the model-based columns of that value as they are.
        """
        learned = _LEARNED_STATS
        model = {"eps": _EPS_MODEL_STATS, "q_scale": ("lambda_min_Q", "Jbar", "J_slow_on_full", "eps_star_Kbar"),
                 "exploration_length": ("Jbar", "J_slow_on_full")}[self.study]
        out = []
        for v in self.values:
            group = [r for r in self.rows if r[self.parameter] == v]
            ok = [r for r in group if r["status"] == "ok" and r.get("seed") is not None]
            entry: dict[str, Any] = {self.parameter: v, "seeds": sum(r.get("seed") is not None for r in group),
                                     "ok": len(ok), "failed": sum(r["status"] != "ok" for r in group)}
            for col in learned:
                vals = np.array([float(r[col]) for r in ok if r.get(col) is not None], dtype=float)
                entry[f"{col}_mean"] = float(np.mean(vals)) if vals.size else None
                spread = vals.size > 1 and bool(np.all(np.isfinite(vals)))  # no spread of an infinite eps*
                entry[f"{col}_std"] = float(np.std(vals, ddof=1)) if spread else None
                entry[f"{col}_min"] = float(np.min(vals)) if vals.size else None
                entry[f"{col}_max"] = float(np.max(vals)) if vals.size else None
            for col in model:
                entry[col] = group[0].get(col) if group else None
            out.append(entry)
        return out

    def to_csv(self, path: str | os.PathLike[str] | None = None, *, overwrite: bool = False) -> str:
        """The rows as CSV text; with ``path``, also written there atomically (refusing to overwrite)."""
        if path is not None:
            write_csv(self.rows, path, columns=self.columns, overwrite=overwrite)
        return rows_to_csv(self.rows, self.columns)

    def to_pandas(self) -> Any:
        """The rows as a ``pandas.DataFrame`` (needs pandas)."""
        return rows_to_frame(self.rows, self.columns)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary: ``rows``, ``slopes`` (each with its confidence interval), ``summary``...

        The keys are documented in docs/cli.md (``sptoolbox gap --json``).
        """
        return json_ready({
            "study": self.study,
            "system": self.system,
            "parameter": self.parameter,
            "values": list(self.values),
            "seeds": list(self.seeds),
            "tasks": len(self.rows),
            "failed": len(self.failed),
            "rows": [{c: r.get(c) for c in self.columns} for r in self.rows],
            "slopes": {k: s.to_dict() for k, s in self.slopes.items()},
            "extra_slopes": {k: s.to_dict() for k, s in self.extra_slopes.items()},
            "summary": self.summary(),
            "config": self.config,
            "executor": self.executor,
            "seconds": self.seconds,
        })


# --------------------------------------------------------------------------- shared machinery
def _resolve_family(system_family: Any) -> tuple[str, Callable[[float], Any]]:
    """A name and an ``eps -> Plant`` map from a Plant, a model name/file, or a callable."""
    from ..models import Plant, load_model

    if isinstance(system_family, str | os.PathLike):
        system_family = load_model(system_family)
    if isinstance(system_family, Plant):
        plant = system_family
        return plant.name, plant.with_eps
    if hasattr(system_family, "network"):
        raise StudyError("the gap sweeps take a singularly perturbed plant (Theorem 2, Algorithm 1); "
                         f"{getattr(system_family, 'name', 'this plant')} is a clustered network")
    if callable(system_family):
        return getattr(system_family, "__name__", "family"), system_family
    raise StudyError(f"system_family must be a Plant, a model name or file, or a callable eps -> Plant; "
                     f"got {type(system_family).__name__}")


def _check_plant(plant: Any, where: str) -> Any:
    from ..models import Plant

    if not isinstance(plant, Plant):
        raise StudyError(f"{where} must be a singularly perturbed Plant; got {type(plant).__name__}")
    return plant


def _positive_values(values: Sequence[float], name: str, *, integer: bool = False) -> list[float]:
    try:
        vals = [float(v) for v in values]
    except (TypeError, ValueError):
        raise StudyError(f"{name} must be a sequence of numbers; got {values!r}") from None
    if not vals:
        raise StudyError(f"{name} is empty; give at least one value")
    bad = [v for v in vals if not (np.isfinite(v) and v > 0) or (integer and v != int(v))]
    if bad:
        what = "positive integers" if integer else "finite numbers > 0"
        raise StudyError(f"{name} must be {what}; got {bad[0]!r}")
    if len(set(vals)) != len(vals):
        raise StudyError(f"{name} has repeated values; give each value once (seeds give the repeats)")
    return [int(v) for v in vals] if integer else vals


def _seed_list(seeds: int | Sequence[int]) -> list[int]:
    if isinstance(seeds, bool):
        raise StudyError(f"seeds must be a count >= 0 or a list of seeds; got {seeds!r}")
    if isinstance(seeds, int | np.integer):
        if seeds < 0:
            raise StudyError(f"seeds must be a count >= 0 or a list of seeds; got {seeds!r}")
        return list(range(int(seeds)))
    out = [int(s) for s in seeds]
    if any(s < 0 for s in out) or len(set(out)) != len(out):
        raise StudyError(f"seeds must be distinct non-negative integers; got {list(seeds)!r}")
    return out


def _check_learner(learner: str) -> None:
    if learner != "slow":
        raise StudyError(f"learner must be 'slow' (Algorithm 1: the slow-state design whose gap to Kbar Theorem 2 "
                         f"bounds); got {learner!r}")


def _settings(settings: Any) -> Any:
    """The sweep's settings: a record of fixed length and no jackknife unless asked for.

    A sweep compares its points, so it holds the record fixed across them (2,000 intervals unless
    ``settings.n_intervals`` is given) instead of letting each plant's modes choose it; every row is judged
    against the model, so the per-gain jackknife (``uncertainty_blocks``) is skipped unless set.
    """
    from ..experiment import DEFAULT_INTERVALS, LearningSettings

    if settings is None:
        settings = LearningSettings(uncertainty_blocks=None)
    if not isinstance(settings, LearningSettings):
        raise StudyError(f"settings must be a LearningSettings; got {type(settings).__name__}")
    if settings.n_intervals is None:
        settings = dataclasses.replace(settings, n_intervals=DEFAULT_INTERVALS)
    return settings


def with_z_weight(plant: Any, z_weight: float | None = None, Q_full: Any = None) -> Any:
    """``plant`` with another full-state weight: ``Q_full`` as given, or ``blkdiag(Q_full_yy, z_weight I)``.

    The composite controller and the full optimum use ``Q_full``; with the default ``T'QT`` (no weight on z) the
    composite controller is the slow design. ``z_weight = 1`` on the paper plant gives the
    ``Q_full = blkdiag(10 I2, I2)`` of the gap study (docs/gap.md).

    Parameters
    ----------
    plant : Plant
    z_weight : float, optional
        Weight on every fast state (>= 0), keeping the slow block of the current ``Q_full``.
    Q_full : array_like of shape (n, n), optional
        The full weight itself (give one of ``z_weight`` and ``Q_full``).

    Returns
    -------
    Plant
    """
    from ..models._checks import weight_matrix

    if z_weight is None and Q_full is None:
        return plant
    if z_weight is not None and Q_full is not None:
        raise StudyError("give z_weight or Q_full, not both")
    s, d = plant.system, plant.design
    r, n = s.n_slow, s.n_states
    if Q_full is None:
        if not (np.isfinite(z_weight) and z_weight >= 0):
            raise StudyError(f"z_weight must be a finite number >= 0; got {z_weight!r}")
        Q_full = np.zeros((n, n))
        Q_full[:r, :r] = d.Q_full[:r, :r]
        Q_full[r:, r:] = float(z_weight) * np.eye(n - r)
    Qf = weight_matrix(Q_full, n, "Q_full", definite=False)
    design = dataclasses.replace(d, Q_full=Qf, defaults=tuple(k for k in d.defaults if k != "Q_full"))
    return dataclasses.replace(plant, design=design)


def _run_study(*, study: str, parameter: str, system: str, values: list[float], plants: list[Any],
               settings_of: Callable[[int, int], Any], seeds: list[int], parts: tuple[str, ...],
               columns: tuple[str, ...], executor: Executor | None, progress: bool | None,
               extra_columns: Callable[[float, Any], dict[str, Any]]) -> tuple[list[dict[str, Any]], float,
                                                                                 list[float], str]:
    """Submit the reference and learning tasks, then merge each learning row with its reference columns."""
    tasks: list[dict[str, Any]] = []
    for i, plant in enumerate(plants):
        tasks.append({"kind": "reference", "plant": plant, "parts": parts})
        for seed in seeds:
            tasks.append({"kind": "learn", "plant": plant, "settings": settings_of(i, seed)})
    executor = executor if executor is not None else SerialExecutor()
    results, seconds = run_tasks(run_task, tasks, executor, progress=progress, desc=f"{study} sweep")
    task_seconds = [float(r.pop("_seconds", float("nan"))) for r in results]
    rows: list[dict[str, Any]] = []
    k = 0
    for value, plant in zip(values, plants, strict=True):
        ref = results[k]
        k += 1
        if "error" in ref:  # the executor could not run the reference task at all
            ref = {"reference_error": ref["error"]}
        base = {"study": study, "system": system, parameter: value, **extra_columns(value, plant)}
        learned_rows = []
        for seed in seeds:
            res = results[k]
            k += 1
            learned_rows.append({"seed": seed, **res})
        if not seeds:
            learned_rows.append({"seed": None})
        for lr in learned_rows:
            row = {**base, **ref, **lr}
            row["status"] = "failed" if lr.get("error") else "ok"
            row.setdefault("error", None)
            _derive(row)
            rows.append({c: row.get(c) for c in columns})
    return rows, seconds, task_seconds, describe_executor(executor)


def _derive(row: dict[str, Any]) -> None:
    """Gaps of the learned gain against the reference of its sweep point (when both are there)."""
    K, Kbar = row.get("K_learned"), row.get("Kbar")
    if K is not None and Kbar is not None:
        gap = fro(np.asarray(K) - np.asarray(Kbar))
        row["K_learned_gap"] = gap
        row["K_learned_rel_gap"] = gap / fro(Kbar)
    J, Jbar = row.get("J_learned_on_full"), row.get("Jbar")
    if J is not None and Jbar is not None:
        row["J_learned_gap"] = abs(float(J) - float(Jbar))


def _pooled(rows: list[dict[str, Any]], x: str, y: str, confidence: float, *, per_value: bool) -> Slope:
    """Log-log slope of column ``y`` against ``x``: every ok learning row, or one point per sweep value."""
    if per_value:
        seen: dict[float, Any] = {}
        for r in rows:
            seen.setdefault(r[x], r.get(y))
        return loglog_slope(list(seen), list(seen.values()), confidence=confidence)
    pts = [(r[x], r.get(y)) for r in rows if r["status"] == "ok" and r.get("seed") is not None]
    return loglog_slope([p[0] for p in pts], [p[1] for p in pts], confidence=confidence)


def _settings_dict(settings: Any) -> dict[str, Any]:
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(settings).items()
            if k != "seed"}


# --------------------------------------------------------------------------- the sweeps
def eps_sweep(
    system_family: Any,
    eps_values: Sequence[float],
    *,
    learner: str = "slow",
    seeds: int | Sequence[int] = 1,
    settings: Any = None,
    z_weight: float | None = None,
    Q_full: Any = None,
    band_rule: str = "fixed",
    executor: Executor | None = None,
    progress: bool | None = False,
    confidence: float = 0.95,
) -> SweepResult:
    """O(eps) gaps of the reduced design as the time-scale separation varies (paper Theorem 2).

    For each eps: the learned slow gain (one learning run per seed) and its gap to Kbar, the exact-slow-model
    gain ``K(eps)`` (LQR of the Chang decoupling's ``As(eps), Bs(eps)``) and its gap, the first-order prediction
    ``dK`` (docs/theory/singular-perturbation.md#theorem-2) and the residual ``||K(eps) - Kbar - dK||``, the
    costs on the full plant (learned gain, Kbar, composite controller, full optimum) and eps* of the learned
    gain. Then log-log slopes with confidence intervals: Theorem 2 predicts about 1 for the slow design's gaps,
    and the composite controller's cost gap is about 2 (with a weight on z).

    Parameters
    ----------
    system_family : Plant, str, path or callable
        A plant whose eps is replaced by each value (``plant.with_eps``), a model name or file (the same), or a
        callable ``eps -> Plant``.
    eps_values : sequence of float
        Distinct eps values > 0.
    learner : {"slow"}
        The slow-state learner of Algorithm 1 (the design Theorem 2 is about).
    seeds : int or sequence of int
        Exploration seeds (Monte Carlo): a count ``N`` means seeds ``0 .. N-1``; ``0`` computes the model-based
        columns only. Seed ``s`` at eps ``e`` is the run of ``sptoolbox learn SYSTEM --eps e --seed s``.
    settings : LearningSettings, optional
        Experiment and learner settings (its ``seed`` is replaced by each seed). The default discard window
        follows eps (ten fast time constants).
    z_weight, Q_full : optional
        Full-state weight for the composite controller and the full optimum (see :func:`with_z_weight`);
        default the plant's ``Q_full``.
    band_rule : {"fixed", "per-eps"}
        Exploration band when ``settings.band`` is not given. ``"fixed"`` (default): one band for every eps, the
        default band (:func:`sptoolbox.experiment.exploration_band`) of the largest eps, which is below the fast
        bandwidth of every smaller eps too. Theorem 2 compares learning runs of one experiment: with a band
        that follows eps (``"per-eps"``, what ``sptoolbox learn --eps`` picks) the exploration frequencies grow
        like ``1 / eps`` until a slow-side cap, the fast states lag the slow manifold by ``O(eps * omega)``, and the
        learned gap stops shrinking with eps on that range (measured: docs/gap.md).
    executor : concurrent.futures.Executor, optional
        Where the tasks run (default: serially in this process).
    progress : bool or None
        Progress bar on stderr: ``False`` none, ``True`` always, ``None`` when stderr is a terminal.
    confidence : float
        Level of the slopes' confidence intervals.

    Returns
    -------
    SweepResult
        Columns :data:`EPS_COLUMNS`; ``slopes`` keyed ``K_learned``, ``K_exact_slow``, ``J_slow_on_full``,
        ``J_composite`` (each fits the ``<key>_gap`` column, see :data:`SLOPE_COLUMNS`; ``K_learned`` over every
        successful (eps, seed) row, the others over one point per eps).

    Examples
    --------
    >>> from sptoolbox.study import eps_sweep
    >>> res = eps_sweep("chow-kokotovic", [0.01, 0.001], seeds=0)     # model-based columns only
    >>> round(res.slopes["K_exact_slow"].slope, 2)
    1.01
    """
    _check_learner(learner)
    name, family = _resolve_family(system_family)
    values = _positive_values(eps_values, "eps_values")
    seed_list = _seed_list(seeds)
    base = _settings(settings)
    plants = [with_z_weight(_check_plant(family(e), f"system_family({e:g})"), z_weight, Q_full) for e in values]
    if band_rule not in ("fixed", "per-eps"):
        raise StudyError(f"band_rule must be 'fixed' or 'per-eps'; got {band_rule!r}")
    if base.band is None and band_rule == "fixed":
        from ..experiment import exploration_band

        largest = int(np.argmax(values))
        base = dataclasses.replace(base, band=tuple(float(b) for b in exploration_band(plants[largest], "slow")))
    rows, seconds, task_seconds, where = _run_study(
        study="eps", parameter="eps", system=name, values=values, plants=plants,
        settings_of=lambda i, seed: dataclasses.replace(base, seed=seed), seeds=seed_list,
        parts=("exact", "composite"), columns=EPS_COLUMNS, executor=executor, progress=progress,
        extra_columns=lambda v, p: {})
    slopes = {k: _pooled(rows, "eps", col, confidence, per_value=k != "K_learned") for k, col in SLOPE_COLUMNS.items()}
    extra = {k: _pooled(rows, "eps", col, confidence, per_value=k != "J_learned")
             for k, col in _EXTRA_SLOPE_COLUMNS.items()}
    config = {"learner": learner, "settings": _settings_dict(base),
              "band": "per-eps" if base.band is None else list(base.band), "Q_full": plants[0].design.Q_full.tolist(),
              "R_full": plants[0].design.R_full.tolist(), "confidence": confidence, "norm": "Frobenius",
              "slope_columns": dict(SLOPE_COLUMNS), "extra_slope_columns": dict(_EXTRA_SLOPE_COLUMNS)}
    return SweepResult(study="eps", system=name, parameter="eps", values=values, seeds=seed_list, rows=rows,
                       slopes=slopes, extra_slopes=extra, columns=EPS_COLUMNS, config=config, seconds=seconds,
                       executor=where, task_seconds=task_seconds)


def _scaled_q(plant: Any, q: float) -> Any:
    """The plant with ``Q = q Q0`` (and ``Q_full = T' Q T`` when that was the default)."""
    d, s = plant.design, plant.system
    Q = q * d.Q
    Q_full = s.T.T @ Q @ s.T if "Q_full" in d.defaults else d.Q_full
    return dataclasses.replace(plant, design=dataclasses.replace(d, Q=Q, Q_full=Q_full))


def q_scale_sweep(
    plant: Any,
    q_values: Sequence[float],
    *,
    seeds: int | Sequence[int] = 1,
    eps: float | None = None,
    settings: Any = None,
    executor: Executor | None = None,
    progress: bool | None = False,
    confidence: float = 0.95,
) -> SweepResult:
    """The design trade-off of Remark 1 / Theorem 3: learn with ``Q = q Q0`` for each ``q``.

    A larger ``Q`` tolerates learning errors better (Theorem 3: ``K_{k+1}`` stays stabilizing when
    ``lambda_min(Q) > lambda_max(R) ||dK_k||^2``) but the resulting gain is more aggressive, and eps* of the gain
    (parasitic fast dynamics it tolerates) shrinks. Each row has the learned gain's gap to ``Kbar(q)``, its cost,
    eps* of the learned gain and of ``Kbar(q)``, and the two sides of the Theorem 3 condition with the learned gain's
    error ``K_learned - Kbar(q)`` standing for ``dK``: ``lambda_min_Q``, ``learning_error_term`` and
    ``thm3_margin`` (their difference).

    Parameters
    ----------
    plant : Plant or str
        The plant (or model name/file); ``Q0`` is its design ``Q``.
    q_values : sequence of float
        Distinct scale factors > 0.
    seeds, settings, executor, progress, confidence
        As in :func:`eps_sweep`.
    eps : float, optional
        Replace the plant's eps.

    Returns
    -------
    SweepResult
        ``parameter = "q"``; descriptive slopes against ``q``: ``K_learned_rel`` (relative gap),
        ``eps_star_learned`` and ``eps_star_Kbar``.
    """
    name, plant = _single_plant(plant, eps)
    values = _positive_values(q_values, "q_values")
    seed_list = _seed_list(seeds)
    base = _settings(settings)
    plants = [_scaled_q(plant, q) for q in values]

    def extra(q: float, p: Any) -> dict[str, Any]:
        return {"eps": p.system.eps, "lambda_min_Q": float(np.min(np.linalg.eigvalsh(p.design.Q)))}

    rows, seconds, task_seconds, where = _run_study(
        study="q_scale", parameter="q", system=name, values=values, plants=plants,
        settings_of=lambda i, seed: dataclasses.replace(base, seed=seed), seeds=seed_list,
        parts=("eps_star",), columns=_Q_COLUMNS, executor=executor, progress=progress, extra_columns=extra)
    r_max = float(np.max(np.linalg.eigvalsh(plant.design.R)))
    for row in rows:
        if row.get("K_learned") is not None and row.get("Kbar") is not None:
            err = np.linalg.norm(np.asarray(row["K_learned"]) - np.asarray(row["Kbar"]), 2)
            row["learning_error_term"] = r_max * float(err) ** 2
            row["thm3_margin"] = row["lambda_min_Q"] - row["learning_error_term"]
    slopes = {"K_learned_rel": _pooled(rows, "q", "K_learned_rel_gap", confidence, per_value=False),
              "eps_star_learned": _pooled(rows, "q", "eps_star_learned", confidence, per_value=False),
              "eps_star_Kbar": _pooled(rows, "q", "eps_star_Kbar", confidence, per_value=True)}
    config = {"learner": "slow", "settings": _settings_dict(base), "Q0": plant.design.Q.tolist(),
              "confidence": confidence, "norm": "Frobenius (thm3: spectral)"}
    return SweepResult(study="q_scale", system=name, parameter="q", values=values, seeds=seed_list, rows=rows,
                       slopes=slopes, extra_slopes={}, columns=_Q_COLUMNS, config=config, seconds=seconds,
                       executor=where, task_seconds=task_seconds)


def exploration_length_sweep(
    plant: Any,
    n_intervals: Sequence[int],
    *,
    seeds: int | Sequence[int] = 1,
    eps: float | None = None,
    settings: Any = None,
    executor: Executor | None = None,
    progress: bool | None = False,
    confidence: float = 0.95,
) -> SweepResult:
    """How much data the reduced learner needs: learn with each number of learning intervals.

    Each row has the exploration time, the rank and condition number of the data, whether the iteration
    converged, the learned gain's gap to Kbar and its cost. Without measurement noise the gap settles on the
    O(eps) bias of the slow model once the data have full rank; with noise (``settings.noise_std``) it falls
    further with more data.

    Parameters
    ----------
    plant : Plant or str
    n_intervals : sequence of int
        Distinct learning-interval counts (each at least the unknown count ``r(r+1)/2 + r m``).
    seeds, settings, executor, progress, confidence
        As in :func:`eps_sweep` (``settings.n_intervals`` is replaced by each value).
    eps : float, optional
        Replace the plant's eps.

    Returns
    -------
    SweepResult
        ``parameter = "n_intervals"``; descriptive slope ``K_learned`` (gap against ``n_intervals``).
    """
    name, plant = _single_plant(plant, eps)
    values = _positive_values(n_intervals, "n_intervals", integer=True)
    seed_list = _seed_list(seeds)
    base = _settings(settings)

    rows, seconds, task_seconds, where = _run_study(
        study="exploration_length", parameter="n_intervals", system=name, values=values,
        plants=[plant] * len(values),
        settings_of=lambda i, seed: dataclasses.replace(base, seed=seed, n_intervals=int(values[i])),
        seeds=seed_list, parts=(), columns=_LENGTH_COLUMNS, executor=executor, progress=progress,
        extra_columns=lambda v, p: {"eps": p.system.eps})
    slopes = {"K_learned": _pooled(rows, "n_intervals", "K_learned_gap", confidence, per_value=False)}
    config = {"learner": "slow", "settings": _settings_dict(base), "confidence": confidence, "norm": "Frobenius"}
    return SweepResult(study="exploration_length", system=name, parameter="n_intervals", values=values,
                       seeds=seed_list, rows=rows, slopes=slopes, extra_slopes={}, columns=_LENGTH_COLUMNS,
                       config=config, seconds=seconds, executor=where, task_seconds=task_seconds)


def _single_plant(plant: Any, eps: float | None) -> tuple[str, Any]:
    """A plant from a Plant or a model name/file, with its eps replaced when ``eps`` is given."""
    from ..models import load_model

    if isinstance(plant, str | os.PathLike):
        plant = load_model(plant)
    if hasattr(plant, "network"):
        raise StudyError("the sweeps take a singularly perturbed plant (Algorithm 1); "
                         f"{getattr(plant, 'name', 'this plant')} is a clustered network")
    plant = _check_plant(plant, "plant")
    if eps is not None:
        plant = plant.with_eps(_positive_values([eps], "eps")[0])
    return plant.name, plant
