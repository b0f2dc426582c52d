"""Output feedback end to end (paper Section 7.3): the output-feedback targets, the limits of any model-free observer,
networks and Table 2, figures, the tuning example."""

from __future__ import annotations

import dataclasses
import os
import runpy
from pathlib import Path

import numpy as np
import pytest

from sptoolbox.errors import AssumptionError, ConvergenceError, ModelError
from sptoolbox.experiment import (
    LearningSettings,
    ObserverSettings,
    make_observer,
    observer_error_map,
    output_behaviour_gain,
    run_network_output_learning,
    run_output_learning,
    sp_observer_prior,
)
from sptoolbox.models import SingularlyPerturbedSystem, load_model
from sptoolbox.reference import slow_lqr
from sptoolbox.sim import default_band, design_exploration, simulate

# Output-feedback targets (paper Section 7.3 plant): K within 10 % of Kbar, closed loop stable, slow-state RMS
# estimation error over the learning window <= 0.05. Measured with the defaults: 0.50 %, stable, 0.025.
K_TARGET, RMS_TARGET = 0.10, 0.05
# The low-frequency error law predicts the measured RMS error when the static term dominates (measured within 1 %
# for B unknown, 12 % for a 20 % fast-row error).
LAW_RTOL = 0.2
EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "output_feedback_tuning.py"


@pytest.fixture(scope="module", name="plant")
def plant_fixture():
    return load_model("chow-kokotovic-output")


@pytest.fixture(scope="module", name="default_run")
def default_run_fixture(plant):
    return run_output_learning(plant)


def test_section_7_3_targets(default_run):
    run = default_run
    assert run.K_rel_gap <= K_TARGET
    assert run.stable is True and run.max_real_pole < 0
    assert run.observer["rms_error_slow"] <= RMS_TARGET
    d = run.to_dict()
    assert d["learner"] == "output" and d["reference"]["what"].startswith("Kbar")
    assert set(d["observer"]) >= {"rms_error_slow", "rms_error_fast", "transient_discarded_s", "hidden_units"}
    assert d["observer"]["transient_discarded_s"] == pytest.approx(run.discard)
    assert d["timings"]["observe_s"] > 0 and d["samples"] == 2000


def test_paper_prior_misses_and_says_why(plant):
    """With B unknown (the paper's assumption) the slow estimate is off by about the signal itself: learning fails
    (P indefinite) and the error says how far off the estimate was."""
    with pytest.raises(ConvergenceError, match=r"slow-state RMS error .* % of the signal") as exc:
        run_output_learning(plant, LearningSettings(n_intervals=600), ObserverSettings(prior="paper"))
    assert exc.value.estimation_error["rms_slow_relative"] > 0.5


@pytest.mark.parametrize("settings", [ObserverSettings(prior="paper"), ObserverSettings(fast_error=0.2)])
def test_estimation_error_is_the_one_the_prior_fixes(plant, settings):
    """e = -N (A_hat N)^+ [(A - A_hat) x + (B - B_hat) u]: the measured error is the predicted one."""
    s, d = plant.system, plant.design
    full = s.full()
    A_hat, B_hat = sp_observer_prior(s, settings)
    obs = make_observer(A_hat, s.C, B_hat, settings)
    K0q = output_behaviour_gain(full.A, full.B, s.C, d.K0, s.T)
    e = design_exploration(1, band=default_band(s), n_unknowns=5, seed=0)
    traj = simulate(s, e, n_intervals=500, interval=0.01, K0=K0q, x0=d.x0, measure=s.C)
    obs.fit(traj.t, traj.y, traj.u)
    late = traj.t > 1.0
    measured = np.sqrt(np.mean(np.sum(((traj.x - obs.x_hat_) @ s.T.T)[late] ** 2, axis=1)))
    E = observer_error_map(full.A, full.B, obs)
    predicted = np.sqrt(np.mean(np.sum((np.hstack([traj.x, traj.u]) @ E.T @ s.T.T)[late] ** 2, axis=1)))
    assert measured > 2 * RMS_TARGET  # both priors miss the target ...
    assert measured == pytest.approx(predicted, rel=LAW_RTOL)  # ... by the amount the law predicts


def test_two_plants_give_identical_records_but_different_kbar(plant):
    """No observer that sees (q, u) can estimate y for every plant: x -> S x with C S = C keeps the SP structure
    and every record, while the slow coordinates and Kbar change (docs/output.md)."""
    s, d = plant.system, plant.design
    S1 = np.eye(2) + np.outer([1.0, -1.0], [0.5, 0.0])  # n1 gamma' with n1 = [1, -1] in ker [1, 1]
    S1i = np.linalg.inv(S1)
    other = SingularlyPerturbedSystem(A11=S1 @ s.A11 @ S1i, A12=S1 @ s.A12, A21=s.A21 @ S1i, A22=s.A22,
                                      B1=S1 @ s.B1, B2=s.B2, eps=s.eps, C=s.C)
    S = np.block([[S1, np.zeros((2, 2))], [np.zeros((2, 2)), np.eye(2)]])
    np.testing.assert_allclose(s.C @ np.linalg.inv(S), s.C)
    K0q = output_behaviour_gain(s.full().A, s.full().B, s.C, d.K0, s.T)
    e = design_exploration(1, band=default_band(s), n_unknowns=5, seed=0)
    a = simulate(s, e, n_intervals=300, interval=0.01, K0=K0q, x0=d.x0, measure=s.C)
    b = simulate(other, e, n_intervals=300, interval=0.01, K0=K0q, x0=S @ d.x0, measure=s.C)
    np.testing.assert_allclose(b.y, a.y, atol=1e-9)  # the same measurements ...
    np.testing.assert_allclose(b.u, a.u, atol=1e-9)  # ... and inputs
    k1, k2 = slow_lqr(s, d.Q, d.R).K, slow_lqr(other, d.Q, d.R).K
    assert np.linalg.norm(k2 - k1) / np.linalg.norm(k1) > 2 * K_TARGET  # but Kbar differs by more than 20 %


def test_bad_input_is_refused_before_simulating(plant):
    with pytest.raises(ModelError, match="output matrix C"):
        run_output_learning(load_model("chow-kokotovic"))
    with pytest.raises(ModelError, match="prior must be"):
        run_output_learning(plant, observer_settings=ObserverSettings(prior="exact"))
    with pytest.raises(AssumptionError, match="A_hat is not Hurwitz"):  # no shift: A has an eigenvalue at 0
        run_output_learning(plant, observer_settings=ObserverSettings(shift=0.0, slow_error=0.0, fast_error=0.0))
    # z2' = -z2 / eps + u / eps sees neither y nor z1: measuring it alone leaves three modes unobservable.
    unobservable = dataclasses.replace(plant, system=dataclasses.replace(plant.system, C=[[0.0, 0.0, 0.0, 1.0]]))
    with pytest.raises(AssumptionError, match="not observable"):
        run_output_learning(unobservable)
    with pytest.raises(ModelError, match="learning rate"):
        run_output_learning(plant, observer_settings=ObserverSettings(eta1=0.0))


def test_behaviour_gain_must_stabilize():
    """An unstable slow mode that C does not see: K0 T C^+ is zero, so the exploration would blow up."""
    s = SingularlyPerturbedSystem(A11=[[1.0]], A12=[[0.0]], A21=[[0.0]], A22=[[-1.0]], B1=[[1.0]], B2=[[1.0]],
                                  eps=0.1, C=[[0.0, 1.0]])
    with pytest.raises(AssumptionError, match="does not stabilize"):
        output_behaviour_gain(s.full().A, s.full().B, s.C, np.array([[1.0]]), s.T)


@pytest.fixture(scope="module", name="network_run")
def network_run_fixture():
    return run_network_output_learning(load_model("network25"), "central", LearningSettings(n_intervals=1000))


def test_network_reduced_output_feedback(network_run):
    """Paper Section 7.3, network part: A_hat 20 % (intra) / 50 % (inter) off, two agents measured per cluster."""
    run = network_run
    assert run.stable is True and run.K_rel_gap < 0.05  # measured 1.9 %
    assert run.observer["rms_error_slow_relative"] < 0.05  # measured 1.5 %
    assert "intra-cluster couplings x 1.2, inter-cluster x 1.5" in run.observer["prior"]
    d = run.to_dict()
    assert d["learner"] == "output-central" and d["unknowns"] == 40


def test_table_2_reports_both_designs(monkeypatch, network_run):
    """Plumbing of paper.table_2 (the real run takes about 20 s CPU; docs/output.md has its numbers)."""
    import sptoolbox.experiment as ex
    import sptoolbox.output_workflow as ow
    from sptoolbox import paper

    calls = []

    def fake(plant, learner, settings, observer_settings, **options):
        calls.append((learner, settings.n_intervals, options.get("closed_loop", True),
                      options.get("within_cluster_gain")))
        if learner == "full":
            raise ConvergenceError("learning from the observer's estimate failed (test)")
        return network_run

    # Wherever paper.table_2 looks it up: the former module's name or the experiment package's.
    monkeypatch.setattr(ow, "run_network_output_learning", fake)
    monkeypatch.setattr(ex, "run_network_output_learning", fake)
    out = paper.table_2(n_intervals=1900, n_intervals_reduced=1000, n_intervals_shaped=3000)
    # Every design with the observer in its loop (the CPU column leaves the loop's seconds out); the shaped one
    # with table_2's default within-cluster gain
    assert calls == [("full", 1900, True, None), ("full", 3000, True, 20.0), ("central", 1000, True, None)]
    assert out["full_shaped"]["status"] == "failed" and out["full_shaped"]["within_cluster_gain"] == 20.0
    assert out["full"]["status"] == "failed" and "test" in out["full"]["error"] and out["full"]["cpu_s"] >= 0
    assert out["full"]["unknowns"] == 950 and out["full"]["min_learning_time_s"] == pytest.approx(9.5)
    assert out["reduced"]["status"] == "ok" and out["reduced"]["unknowns"] == 40 and out["reduced"]["stable"]
    assert out["paper"]["cpu_s"] == {"full": 298.0, "reduced": 13.82}


def test_figures(default_run, tmp_path):
    pytest.importorskip("matplotlib")
    from sptoolbox.report import plot_output_feedback

    paths = plot_output_feedback(default_run.learner, default_run.trajectory, tmp_path / "of.png",
                                 reference_K=default_run.reference_K)
    assert [Path(p).name for p in paths] == ["of.png", "of-convergence.png"]
    assert all(Path(p).stat().st_size > 1000 for p in paths)


def test_tuning_example_runs_quick(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    monkeypatch.setenv("SPTOOLBOX_QUICK", "1")
    out = tmp_path / "study.png"
    monkeypatch.setattr("sys.argv", [str(EXAMPLE), str(out)])
    runpy.run_path(str(EXAMPLE), run_name="__main__")
    assert out.stat().st_size > 1000
    assert os.environ["SPTOOLBOX_QUICK"] == "1"

