"""Output feedback on the paper's Section 7.3 plant: observer + Algorithm 2, as the workflow runs it.

The phases are those of :func:`sptoolbox.experiment.run_output_learning` with its defaults: *simulate* records
the exploration under ``u = -K0 T C^+ q + e(t)``, *learn* runs the neuro-adaptive observer over the record
(CasADi CVODES) and the Kleinman iteration on ``y_hat = T x_hat``, *certify* checks the gain on the full plant.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._harness import Problem, case

__all__ = ["output_problem"]


def output_problem(plant: Any, settings: Any = None, observer_settings: Any = None) -> Problem:
    """The simulate / learn / certify phases of ``run_output_learning(plant, settings, observer_settings)``."""
    from sptoolbox.experiment import (
        LearningSettings,
        ObserverSettings,
        boundary_layer,
        design_quiet_exploration,
        discard_window,
        judge,
        make_observer,
        output_behaviour_gain,
        record_length,
        sp_observer_prior,
    )
    from sptoolbox.learn import OutputFeedbackADP
    from sptoolbox.reference import slow_lqr
    from sptoolbox.sim import default_band, simulate

    settings = settings or LearningSettings()
    observer_settings = observer_settings or ObserverSettings()
    s, d = plant.system, plant.design
    full = s.full()
    A_hat, B_hat = sp_observer_prior(s, observer_settings)
    observer = make_observer(A_hat, s.C, B_hat, observer_settings)
    design = observer.validate(n_inputs=s.n_inputs)
    K0q = output_behaviour_gain(full.A, full.B, s.C, d.K0, s.T)
    discard = discard_window(settings, boundary_layer(s.fast_decay_rate, design.slowest_rate))
    n_record = record_length(settings, discard)

    def run_simulation() -> Any:
        e = design_quiet_exploration(s.n_inputs, settings.band or default_band(s), 5, settings)
        return simulate(s, e, n_intervals=n_record, interval=settings.interval, substeps=settings.substeps,
                        K0=K0q, x0=d.x0, measure=s.C, seed=settings.seed)

    def learn(traj: Any) -> Any:
        return OutputFeedbackADP(observer=observer, T=s.T, fast_map=s.G, Q=d.Q, R=d.R, K0=d.K0, tol=settings.tol,
                                 max_iter=settings.max_iter, discard=discard, interval=settings.interval).fit(traj)

    def certify(K: np.ndarray) -> dict[str, Any]:
        verdict = judge(plant, "slow", K)
        return {key: verdict[key] for key in ("stable", "max_real_pole", "J_on_full")}

    return Problem(
        simulate=run_simulation, learn=learn, reference_K=slow_lqr(s, d.Q, d.R).K, certify=certify,
        reference="Kbar, the slow LQR gain on (As, Bs)",
        notes=[f"{settings.n_intervals} intervals of {settings.interval:g} s after a {discard:.3g} s discard window; "
               f"observer prior {observer_settings.describe()}"],
    )  # fmt: skip


@case("chow_kokotovic_output")
def chow_kokotovic_output(quick: bool) -> Problem:
    """Paper Section 7.3 plant, output feedback through the neuro-adaptive observer (Algorithm 2) vs Kbar."""
    from sptoolbox.experiment import LearningSettings
    from sptoolbox.models import load_model

    return output_problem(load_model("chow-kokotovic-output"), LearningSettings(n_intervals=600 if quick else 2000))
