"""The learned output-feedback gain with the observer in the loop (``u = -K T x_hat``), simulated (Theorem 4).

Targets on the paper plant (chow-kokotovic-output, defaults): the observer-in-the-loop closed loop is stable, its
cost within 5 % of the same gain on the true slow state, the slow-state RMS gap between the two loops below 0.05.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sptoolbox.experiment import (
    LearningSettings,
    closed_loop_horizon,
    run_experiment,
    run_output_learning,
    simulate_observer_loop,
)
from sptoolbox.models import load_model

CLOSED_LOOP_KEYS = {"stable", "criterion", "decay", "J", "J_state_feedback", "J_rel_gap", "rms_gap", "horizon",
                    "observer_start", "method", "failure", "x0_source", "x0"}


@pytest.fixture(scope="module", name="run")
def run_fixture():
    """The default output-feedback experiment on the Section 7.3 plant (2000 intervals, seed 0)."""
    return run_output_learning(load_model("chow-kokotovic-output"))


def _parts(run):
    s, d = run.plant.system, run.plant.design
    full = s.full()
    return full.A, full.B, s.T, d.Q, d.R, d.x0


def test_paper_plant_targets(run):
    loop = run.closed_loop
    assert loop is not None and loop.start == "initial"
    assert loop.stable and loop.decay <= 1e-2  # the criterion, measured
    assert abs(loop.J / loop.J_state_feedback - 1.0) <= 0.05
    assert loop.rms_gap < 0.05
    d = run.to_dict()["closed_loop"]
    assert set(d) == CLOSED_LOOP_KEYS
    assert d["stable"] is True and d["J"] == loop.J and d["rms_gap"] == loop.rms_gap
    assert "simulated decay" in d["criterion"] and "CVODES" in d["method"] and d["failure"] is None
    assert d["x0_source"] == "design" and d["x0"] == [1.0, 2.0, 1.0, 0.0]
    assert "closed_loop_s" in run.timings


def test_state_feedback_loop_is_the_infinite_horizon_cost(run):
    # Ten time constants of the slowest mode of A - B K T: the finite-horizon cost of the true-state loop equals
    # the Lyapunov cost J_on_full of the verdict (same x0) to ~e^-20; the CVODES run is at rtol 1e-8.
    loop = run.closed_loop
    assert loop.horizon == closed_loop_horizon(run.max_real_pole)
    assert loop.horizon >= 10 / abs(run.max_real_pole)
    assert loop.J_state_feedback == pytest.approx(run.J_on_full, rel=1e-6)
    A, B, T, _, _, x0 = _parts(run)
    KT = run.learner.K_ @ T
    # The state-feedback trajectory is the matrix exponential of A - B K T.
    import scipy.linalg

    i = np.searchsorted(loop.t, 1.0)
    assert loop.x_state_feedback[i] == pytest.approx(scipy.linalg.expm((A - B @ KT) * loop.t[i]) @ x0, abs=1e-6)
    # Both loops start at x0; the observer at the learner's initial estimate (0): u(0) = 0 with it.
    assert loop.x[0] == pytest.approx(x0) and loop.x_state_feedback[0] == pytest.approx(x0)
    assert np.all(loop.x_hat[0] == 0) and np.all(loop.u[0] == 0)
    # ... and its estimate converges: the slow estimation error after the observer's transient is small.
    late = loop.t >= run.discard
    assert np.max(np.abs((loop.x - loop.x_hat)[late] @ T.T)) < 0.05


def test_online_ode_is_the_learning_ode(run):
    # With K = 0 the input is zero and the observer runs on q = C x of the free plant: its online estimate must be
    # what fit() gives on the recorded q (linearly interpolated at 1 ms: interpolation error ~1e-6).
    A, B, T, Q, R, x0 = _parts(run)
    A = A - B @ np.array([[1.0, 0.0, 0.0, 0.0]])  # a stable plant (A itself has an eigenvalue at 0)
    obs = run.learner.observer
    loop = simulate_observer_loop(A, B, T, np.zeros((1, 2)), Q, R, obs, x0, horizon=2.0, step=1e-3)
    import copy

    fitted = copy.deepcopy(obs).fit(loop.t, loop.x @ np.asarray(obs.C).T, np.zeros((loop.t.size, 1)))
    assert np.max(np.abs(fitted.x_hat_ - loop.x_hat)) < 1e-3
    assert np.allclose(loop.x, loop.x_state_feedback, atol=1e-8)
    assert loop.rms_gap < 1e-8  # u = 0 in both loops


def test_learned_weights_start(run):
    # Starting the observer with the weights learning ended with (x_hat(0) still 0) changes little here: the
    # estimate's transient, not the network, is what costs (see docs/output.md#the-observer-in-the-loop).
    A, B, T, Q, R, x0 = _parts(run)
    loop = simulate_observer_loop(A, B, T, run.learner.K_, Q, R, run.learner.observer_, x0,
                                  horizon=run.closed_loop.horizon, start="learned")
    assert loop.stable and loop.start == "learned"
    assert loop.J == pytest.approx(run.closed_loop.J, rel=1e-3)
    with pytest.raises(ValueError, match="start must be"):
        simulate_observer_loop(A, B, T, run.learner.K_, Q, R, run.learner.observer_, x0, horizon=1.0,
                               start="warm")


def test_destabilizing_gain_is_not_stable(run):
    # u = +x1 (K = [-1, 0]) destabilizes even with the true state: the simulated decay says so.
    A, B, T, Q, R, x0 = _parts(run)
    K = np.array([[-1.0, 0.0]])
    horizon = closed_loop_horizon(0.3)
    assert horizon == 20.0
    loop = simulate_observer_loop(A, B, T, K, Q, R, run.learner.observer_, x0, horizon=horizon)
    assert not loop.stable and loop.decay > 1.0
    d = loop.to_dict()
    assert d["stable"] is False and d["J"] == "inf" and d["failure"].startswith("CVODES")  # it blows up
    # K = 0 leaves the plant's eigenvalue at 0: nothing diverges, nothing decays, not stable either.
    loop = simulate_observer_loop(A, B, T, np.zeros((1, 2)), Q, R, run.learner.observer_, x0, horizon=horizon)
    assert loop.failure is None and not loop.stable and 0.1 < loop.decay < 10


def test_horizon_rule():
    assert closed_loop_horizon(-0.5353) == 18.7
    assert closed_loop_horizon(-100.0) == 1.0 and closed_loop_horizon(-1e-4) == 1000.0
    assert closed_loop_horizon(0.0) == 20.0 and closed_loop_horizon(math.inf) == 20.0


def test_closed_loop_can_be_skipped():
    run = run_experiment(load_model("chow-kokotovic-output"), "output", LearningSettings(n_intervals=300),
                         closed_loop=False)
    assert run.closed_loop is None and "closed_loop" not in run.to_dict()
    assert "closed_loop_s" not in run.timings
