"""The tasks of a sweep: one reference task per sweep value, one learning task per (value, seed).

Module-level functions (picklable, for process pools and Dask workers); each depends only on its arguments, so
the rows do not depend on the executor. See :mod:`sptoolbox.study._sweep` for the sweeps built on them.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["fro", "one_line", "run_task"]


def fro(K: Any) -> float:
    """Frobenius norm of a (nested-list) matrix."""
    return float(np.linalg.norm(np.asarray(K, dtype=float)))


def one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _reference_task(plant: Any, parts: tuple[str, ...]) -> dict[str, Any]:
    """Model-based columns of one sweep point, warnings (e.g. an overflowing Chang iteration) kept in the row."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = _references(plant, parts)
    text = _warnings_text(caught)
    if text:
        out["reference_warnings"] = text
    return out


def _references(plant: Any, parts: tuple[str, ...]) -> dict[str, Any]:
    """Each part that fails leaves its columns out and says why in ``reference_error``."""
    from ..certify import eps_star
    from ..reference import composite_control, cost_of_gain, full_lqr, gain_perturbation, slow_gain_cost, slow_lqr

    s, d = plant.system, plant.design
    out: dict[str, Any] = {}
    errors: list[str] = []
    # Costs from x0, or expected over x0 ~ N(0, I) in the model file's coordinates (x for kind = "lti").
    x0, S0 = d.x0, plant.initial_covariance
    y0 = None if x0 is None else s.T @ x0
    S0_y = None if S0 is None else s.T @ S0 @ s.T.T
    try:
        slow = slow_lqr(s, d.Q, d.R, y0=y0, S0=S0_y)
    except Exception as exc:  # nothing else can be judged without Kbar
        return {"reference_error": f"slow LQR: {one_line(exc)}"}
    out.update(Kbar=slow.K.tolist(), Jbar=slow.J)
    try:
        out["J_slow_on_full"] = slow_gain_cost(s, slow.K, d.Q, d.R, x0=x0, S0=S0)
        out["J_slow_on_full_gap"] = abs(out["J_slow_on_full"] - slow.J)
    except Exception as exc:
        errors.append(f"cost of Kbar: {one_line(exc)}")
    if "exact" in parts:
        try:
            # K(eps) from the Chang exact slow model, and dK (docs/theory/singular-perturbation.md#theorem-2)
            gp = gain_perturbation(s, d.Q, d.R)
            out.update(K_exact_slow=gp.K_exact.tolist(), dK_first_order=gp.dK.tolist(),
                       K_exact_slow_gap=fro(gp.K_exact - slow.K), dK_first_order_norm=fro(gp.dK),
                       dK_second_order_residual=fro(gp.K_exact - slow.K - gp.dK))
        except Exception as exc:
            errors.append(f"exact slow model: {one_line(exc)}")
    if "composite" in parts:
        try:
            comp = composite_control(s, d.Q_full, d.R_full)
            full = full_lqr(s, d.Q_full, d.R_full, x0=x0, S0=S0)
            out["J_composite"] = cost_of_gain(s, comp.K, d.Q_full, d.R_full, x0=x0, S0=S0)
            out["J_full_opt"] = full.J
            out["J_composite_gap"] = abs(out["J_composite"] - full.J)
        except Exception as exc:
            errors.append(f"composite / full optimum: {one_line(exc)}")
    if "eps_star" in parts:
        try:
            out["eps_star_Kbar"] = eps_star(s, slow.K, gain="slow").value
        except Exception as exc:
            errors.append(f"eps* of Kbar: {one_line(exc)}")
    if errors:
        out["reference_error"] = "; ".join(errors)
    return out


def _learning_task(plant: Any, settings: Any) -> dict[str, Any]:
    """One learning run (Algorithm 1 on simulated data) and eps* of its gain; an exception becomes ``error``."""
    from ..certify import eps_star
    from ..experiment import run_learning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            run = run_learning(plant, "slow", settings)
        except Exception as exc:
            return {"error": one_line(exc), "warnings": _warnings_text(caught)}
        L = run.learner
        out: dict[str, Any] = {
            "K_learned": L.K_.tolist(), "J_learned_on_full": run.J_on_full, "stable": run.stable,
            "iterations": int(L.n_iter_), "converged": bool(L.converged_), "samples": int(L.n_samples_),
            "rank": int(L.rank_), "condition": float(L.condition_), "exploration_time": float(L.exploration_time_),
        }
        note = None
        try:
            out["eps_star_learned"] = eps_star(plant.system, L.K_, gain="slow").value
        except Exception as exc:  # the gain was learned: keep the row, say why eps* is missing
            note = f"eps* of the learned gain not computed: {one_line(exc)}"
    text = " | ".join(t for t in (_warnings_text(caught), note) if t)
    out["warnings"] = text or None
    return out


def _warnings_text(caught: Sequence[warnings.WarningMessage]) -> str | None:
    msgs = list(dict.fromkeys(f"{w.category.__name__}: {str(w.message).splitlines()[0]}" for w in caught))
    return " | ".join(msgs) if msgs else None


def run_task(kind: str, **kwargs: Any) -> dict[str, Any]:
    """Dispatch one task; the wall-clock seconds come back beside the columns."""
    t0 = time.perf_counter()
    out = (_reference_task if kind == "reference" else _learning_task)(**kwargs)
    out["_seconds"] = time.perf_counter() - t0
    return out
