"""End-to-end: simulate, learn without the model, judge against the references (the accuracy targets)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

# The benchmark suite's plant with an unstable slow mode and two inputs (one definition for both).
from benchmarks.chow_kokotovic import unstable_two_input_plant
from sptoolbox.errors import AssumptionError, DataError
from sptoolbox.experiment import LearningSettings, exploration_band, learn_from_data, run_learning
from sptoolbox.models import Design, load_model


def test_slow_learner_within_1_percent_at_eps_001(chow_kokotovic):
    # Accuracy target: paper plant, eps = 0.01, ||K - Kbar|| / ||Kbar|| <= 1 % (the paper's own K: 23.7 %).
    run = run_learning(chow_kokotovic, "slow")
    assert run.K_rel_gap <= 0.01
    assert run.stable is True
    assert run.learner.converged_
    assert_allclose(run.reference_K, [[3.16228, 1.99620]], atol=5e-6)


def test_slow_learner_at_eps_1e_6():
    # Accuracy target: within 1e-4 of Kbar at eps = 1e-6 (stiff plant, exact simulation).
    run = run_learning(load_model("chow-kokotovic", eps=1e-6), "slow")
    assert run.K_rel_gap <= 1e-4


def test_gap_shrinks_like_eps():
    # Theorem 2: K = Kbar + O(eps). Slope of log gap vs log eps about 1.
    gaps = [run_learning(load_model("chow-kokotovic", eps=e), "slow").K_rel_gap for e in (1e-2, 1e-3)]
    slope = np.log10(gaps[0] / gaps[1])
    assert 0.7 < slope < 1.3, gaps


def test_full_learner_matches_full_lqr(chow_kokotovic):
    # Accuracy target: full-state learner vs full LQR on noise-free data within 1e-4.
    run = run_learning(chow_kokotovic, "full")
    assert run.K_rel_gap <= 1e-4
    assert run.learner.unknowns_ == 4 * 5 // 2 + 4


def test_unstable_two_input_plant_learned_under_k0():
    # Accuracy target: within 2 %.
    plant = unstable_two_input_plant()
    assert np.linalg.eigvals(plant.system.slow().A).real.max() > 0
    run = run_learning(plant, "slow")
    assert run.K_rel_gap <= 0.02
    assert run.stable


def test_missing_k0_for_marginal_plant_is_refused(chow_kokotovic):
    import dataclasses

    plant = dataclasses.replace(chow_kokotovic, design=Design.build(2, 4, 1, Q=10.0, R=1.0))
    with pytest.raises(AssumptionError, match=r"not Hurwitz .* has no K0: give a stabilizing initial gain K0"):
        run_learning(plant, "slow")


def test_destabilizing_k0_is_refused(chow_kokotovic):
    import dataclasses

    plant = dataclasses.replace(chow_kokotovic, design=Design.build(2, 4, 1, Q=10.0, R=1.0, K0=[[-1.0, 0.0]]))
    with pytest.raises(AssumptionError, match="K0 does not stabilize the slow model"):
        run_learning(plant, "slow")


def test_learn_from_recorded_data_without_model(chow_kokotovic, tmp_path):
    run = run_learning(chow_kokotovic, "slow", LearningSettings(n_intervals=500))
    path = tmp_path / "data.npz"
    run.trajectory.save(path)
    from sptoolbox.sim import Trajectory

    again = learn_from_data(Trajectory.load(path), chow_kokotovic.design, "slow", discard=run.discard)
    assert again.reference_K is None and again.stable is None
    assert_allclose(again.learner.K_, run.learner.K_, rtol=1e-12)
    d = again.to_dict()
    assert d["reference"]["K"] is None and d["gap"]["K_rel"] is None


def test_learn_from_data_needs_the_right_signal(chow_kokotovic):
    run = run_learning(chow_kokotovic, "slow", LearningSettings(n_intervals=200))
    from sptoolbox.sim import Trajectory

    only_y = Trajectory(t=run.trajectory.t, u=run.trajectory.u, y=run.trajectory.y)
    with pytest.raises(DataError, match="full-state learner needs the state x"):
        learn_from_data(only_y, chow_kokotovic.design, "full")


def test_bands(chow_kokotovic):
    lo, hi = exploration_band(chow_kokotovic, "slow")
    assert hi < chow_kokotovic.system.fast_bandwidth / 10
    assert exploration_band(chow_kokotovic, "full")[1] > 100  # fastest mode of the full plant is 100 rad/s


def test_to_dict_has_the_documented_keys(chow_kokotovic):
    d = run_learning(chow_kokotovic, "slow", LearningSettings(n_intervals=300)).to_dict()
    for key in ("K", "P", "iterations", "converged", "samples", "unknowns", "rank", "condition",
                "exploration_time", "reference", "gap", "J_on_full", "certificate", "timings"):
        assert key in d
    assert set(d["timings"]) == {"simulate_s", "learn_s", "uncertainty_s"}
    assert d["samples"] == 300  # the discard window is recorded on top of the requested intervals
