"""Singularly perturbed plants learned the way ``run_learning`` does (the accuracy targets).

The phases are those of :func:`sptoolbox.experiment.run_learning` with default :class:`LearningSettings`, split so
that each is timed on its own: *simulate* designs the exploration and records the experiment, *learn* fits the
learner, *certify* checks the learned gain on the full eps-plant (closed-loop eigenvalues and the cost from
``x0``, the ``certificate`` / ``J_on_full`` of ``sptoolbox learn``). The model-based reference (Kbar or the full
LQR gain) is computed once, untimed.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ._harness import Problem, case

__all__ = ["sp_problem", "unstable_two_input_plant"]


def sp_problem(plant: Any, learner: str, settings: Any = None) -> Problem:
    """The simulate / learn / certify phases of ``run_learning(plant, learner, settings)``.

    Parameters
    ----------
    plant : sptoolbox.models.Plant
    learner : {"slow", "full"}
    settings : sptoolbox.experiment.LearningSettings, optional
        Default settings when omitted.

    Returns
    -------
    Problem
        Learns exactly the gain ``run_learning`` learns (same exploration, discard window, K0 and weights).
    """
    from sptoolbox.experiment import (
        LearningSettings,
        boundary_layer,
        default_record,
        design_quiet_exploration,
        discard_window,
        exploration_band,
        learner_weights,
        n_unknowns,
        record_length,
    )
    from sptoolbox.learn import FullStateADP, SlowStateADP
    from sptoolbox.reference import cost_of_gain, full_lqr, slow_gain_cost, slow_lqr, slow_to_full_gain
    from sptoolbox.sim import simulate

    settings = settings or LearningSettings()
    s, d = plant.system, plant.design
    weights = learner_weights(d, learner, s.n_slow)
    if weights["K0"] is None:
        # run_learning refuses a missing K0 unless the plant is Hurwitz, and then starts from zeros.
        m, dim = s.n_inputs, s.n_slow if learner == "slow" else s.n_states
        weights["K0"] = np.zeros((m, dim))
    dim = s.n_slow if learner == "slow" else s.n_states
    unknowns = n_unknowns(dim, s.n_inputs)
    band = settings.band or exploration_band(plant, learner)
    if settings.n_intervals is None:  # the record rule of the pipeline (run_learning)
        settings = dataclasses.replace(settings, n_intervals=default_record(band, unknowns, settings.interval))
    discard = discard_window(settings, boundary_layer(s.fast_decay_rate))
    n_record = record_length(settings, discard)
    cls = SlowStateADP if learner == "slow" else FullStateADP
    est_params = dict(Q=weights["Q"], R=weights["R"], K0=weights["K0"], tol=settings.tol,
                      max_iter=settings.max_iter, discard=discard, interval=settings.interval)

    def run_simulation() -> Any:
        exploration = design_quiet_exploration(s.n_inputs, band, unknowns, settings)
        return simulate(s, exploration, n_intervals=n_record, interval=settings.interval,
                        substeps=settings.substeps, K0=weights["K0"], x0=d.x0,
                        measure="slow" if learner == "slow" else "full", noise_std=settings.noise_std,
                        seed=settings.seed)

    def learn(traj: Any) -> Any:
        return cls(**est_params).fit(traj)

    full = s.full()
    if learner == "slow":
        reference_K = slow_lqr(s, d.Q, d.R).K
        what = "Kbar, the slow LQR gain on (As, Bs)"
    else:
        reference_K = full_lqr(s, d.Q_full, d.R_full).K
        what = "the full LQR gain on (A, B) with Q_full, R_full"

    def certify(K: np.ndarray) -> dict[str, Any]:
        if learner == "slow":
            K_full = slow_to_full_gain(s, K)
            J = slow_gain_cost(s, K, d.Q, d.R, x0=d.x0)
        else:
            K_full = K
            J = cost_of_gain(s, K, d.Q_full, d.R_full, x0=d.x0)
        max_re = float(np.max(np.linalg.eigvals(full.A - full.B @ K_full).real))
        return {"stable": bool(max_re < 0), "max_real_pole": max_re, "J_on_full": float(J)}

    return Problem(
        simulate=run_simulation,
        learn=learn,
        reference_K=reference_K,
        certify=certify,
        reference=what,
        notes=[f"{settings.n_intervals} intervals of {settings.interval:g} s after a {discard:.3g} s discard window, "
               f"band {band[0]:.3g}..{band[1]:.3g} rad/s, seed {settings.seed}, tol {settings.tol:g}"],
    )


def unstable_two_input_plant() -> Any:
    """Unstable slow mode, two inputs, learned under a stabilizing K0 (also used by ``tests/test_workflow.py``)."""
    from sptoolbox.models import Design, Plant, SingularlyPerturbedSystem
    from sptoolbox.reference import slow_lqr

    s = SingularlyPerturbedSystem(
        A11=[[0.3, 1.0], [0.0, -0.5]],
        A12=[[0.2, 0.0], [0.1, 0.4]],
        A21=[[0.5, 0.0], [0.0, 0.3]],
        A22=[[-1.0, 0.3], [0.0, -2.0]],
        B1=[[1.0, 0.0], [0.0, 1.0]],
        B2=[[0.5, 0.0], [0.0, 1.0]],
        eps=0.01,
    )
    K0 = slow_lqr(s, 1.0, 1.0).K  # a crude model-based design; the learner is told K0, never the model
    design = Design.build(2, 4, 2, Q=np.diag([5.0, 2.0]), R=np.eye(2), K0=K0, x0=[1.0, -1.0, 0.0, 0.0])
    return Plant(system=s, design=design, name="unstable-two-input")


@case("chow_kokotovic_slow")
def chow_kokotovic_slow(quick: bool) -> Problem:
    """Paper Section 7.1 plant at eps = 0.01, slow-state ADP (Algorithm 1) vs Kbar, default settings."""
    from sptoolbox.models import load_model

    return sp_problem(load_model("chow-kokotovic", eps=0.01), "slow")


@case("chow_kokotovic_slow_eps1e-6")
def chow_kokotovic_slow_eps1e_6(quick: bool) -> Problem:
    """Paper Section 7.1 plant at eps = 1e-6 (stiff), slow-state ADP vs Kbar, default settings."""
    from sptoolbox.models import load_model

    return sp_problem(load_model("chow-kokotovic", eps=1e-6), "slow")


@case("chow_kokotovic_full")
def chow_kokotovic_full(quick: bool) -> Problem:
    """Paper Section 7.1 plant at eps = 0.01, full-state ADP vs the full LQR, noise-free, default settings."""
    from sptoolbox.models import load_model

    return sp_problem(load_model("chow-kokotovic", eps=0.01), "full")


@case("unstable_two_input_slow")
def unstable_two_input_slow(quick: bool) -> Problem:
    """Plant with an unstable slow mode and two inputs, slow-state ADP under a stabilizing K0 vs Kbar."""
    return sp_problem(unstable_two_input_plant(), "slow")
