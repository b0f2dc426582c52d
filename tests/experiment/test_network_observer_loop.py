"""The network output-feedback gains with the observer in the loop (``u = -K T x_hat``), simulated.

Targets on network25 (central design, defaults, seed 0; measured: stable, J +3.4 % over the same gain on the true
state, slow-state RMS gap 0.055, 8 % of the RMS of ``|T x|``): stable, J within 5 % of state feedback, RMS gap below
10 % of the signal. network25's design has no ``x0``: the loop starts from ``models.network_initial_state`` (seed 7).
"""

from __future__ import annotations

import types

import numpy as np
import pytest
import scipy.linalg

from sptoolbox.errors import ConvergenceError
from sptoolbox.experiment import LEARNERS, LearningSettings, closed_loop_horizon, run_network_output_learning
from sptoolbox.models import NetworkDesign, NetworkPlant, load_model, network_initial_state
from sptoolbox.models._network import ClusteredNetwork


@pytest.fixture(scope="module", name="network25")
def network25_fixture():
    return load_model("network25")


@pytest.fixture(scope="module", name="run")
def run_fixture(network25):
    """The default central output-feedback experiment on network25 (seed 0), with its closed loop."""
    return run_network_output_learning(network25, "central")


def small_network(x0=None) -> NetworkPlant:
    net = ClusteredNetwork.random([3, 3], seed=1, shuffle=True)
    return NetworkPlant(network=net, design=NetworkDesign.build(net, Q=10.0, R=1.0, K0=1.0, x0=x0), name="small")


def _state_feedback_cost(A, B, T, K, Q, R, x0):
    Acl = A - B @ K @ T
    W = T.T @ Q @ T + T.T @ K.T @ R @ K @ T
    return float(x0 @ scipy.linalg.solve_continuous_lyapunov(Acl.T, -W) @ x0)


def test_network25_central_targets(run, network25):
    loop = run.closed_loop
    assert run.stable and loop is not None and loop.failure is None
    assert loop.stable and loop.decay <= 1e-2
    assert 0.0 <= loop.J / loop.J_state_feedback - 1.0 <= 0.05
    y = loop.x_state_feedback @ network25.network.T.T
    assert loop.rms_gap < 0.1 * np.sqrt(np.mean(np.sum(y**2, axis=1)))
    assert loop.horizon == closed_loop_horizon(run.max_real_pole)
    d = run.to_dict()["closed_loop"]
    assert d["stable"] is True and d["x0_source"] == "network_initial_state(seed=7)"
    assert "closed_loop_s" in run.timings
    # The observer: 25 states, 10 hidden units, 5 reduced inputs; plus the plant and the true-state loop.
    assert "625 states" in loop.method


def test_network_loop_shapes_and_state_feedback_cost(run, network25):
    # u_tilde = -K T x_hat enters through B M (the reduced input): the applied input has r s = 5 channels, and the
    # true-state loop's finite-horizon cost is its Lyapunov cost from the same x0 (ten time constants).
    net, d = network25.network, network25.design
    loop = run.closed_loop
    x0 = network_initial_state(net, seed=7)
    assert loop.x[0] == pytest.approx(x0) and loop.x_state_feedback[0] == pytest.approx(x0)
    assert loop.u.shape == (loop.t.size, net.n_clusters * net.state_dim)
    assert np.all(loop.x_hat[0] == 0)
    A, B = net.full().A, net.full().B @ net.M
    J = _state_feedback_cost(A, B, net.T, run.learner.K_, d.Q, d.R, x0)
    assert loop.J_state_feedback == pytest.approx(J, rel=1e-6)


def test_design_x0_is_used_when_given():
    # With an x0 in the design table the loop starts there and says so (and its true-state cost is then the
    # verdict's J_on_full, from the same x0).
    x0 = np.linspace(-1.0, 1.0, 6)
    run = run_network_output_learning(small_network(x0), "central", LearningSettings(n_intervals=600))
    loop = run.closed_loop
    assert loop.x0_source == "design" and loop.x[0] == pytest.approx(x0)
    assert loop.J_state_feedback == pytest.approx(run.J_on_full, rel=1e-6)
    assert loop.stable


def test_x0_fallback_without_design_x0():
    plant = small_network()
    assert plant.design.x0 is None
    run = run_network_output_learning(plant, "central", LearningSettings(n_intervals=600))
    loop = run.closed_loop
    assert loop.x0_source == "network_initial_state(seed=7)"
    assert loop.x[0] == pytest.approx(network_initial_state(plant.network, seed=7))


def test_closed_loop_can_be_skipped():
    run = run_network_output_learning(small_network(), "central", LearningSettings(n_intervals=600),
                                      closed_loop=False)
    assert run.closed_loop is None and "closed_loop" not in run.to_dict()
    assert "closed_loop_s" not in run.timings


def test_full_design_loop_is_on_every_agent():
    # The full design does not learn here (P_0 indefinite, below); its loop step, with T = I, is checked with the
    # full LQR gain and the design's (unfitted) observer: only its design and initial state are used.
    plant = small_network()
    net = plant.network
    spec = LEARNERS[("network", "output-full")]
    setup = spec.prepare(plant, LearningSettings(n_intervals=600), {})
    K = spec.judge(plant, np.zeros((net.n_inputs, net.n_states))).reference_K
    verdict = spec.judge(plant, K)
    est = types.SimpleNamespace(K_=K, observer_=setup.parts["observer"])
    loop = spec.closed_loop(plant, setup, est, verdict)
    assert loop.stable and loop.u.shape == (loop.t.size, net.n_inputs)
    Q, R = plant.full_weights()
    A, B = net.full().A, net.full().B
    J = _state_feedback_cost(A, B, np.eye(net.n_states), K, Q, R, loop.x[0])
    assert loop.J_state_feedback == pytest.approx(J, rel=1e-6)
    assert 0.0 <= loop.J / loop.J_state_feedback - 1.0 <= 0.2


def test_full_design_failure_is_the_learners_error(network25):
    # Today the full design fails in learning (P_0 indefinite), before any loop is simulated: the toolbox's
    # ConvergenceError, nothing from the loop. Should it learn one day, its loop must come with the run.
    try:
        run = run_network_output_learning(network25, "full")
    except ConvergenceError as exc:
        assert str(exc).startswith("learning from the observer's estimate failed")
        assert "P_0 is indefinite" in str(exc)
    else:
        assert run.closed_loop is not None and run.closed_loop.u.shape[1] == network25.network.n_inputs

