"""Shaped exploration of the full-order network design (``within_cluster_gain``): the shaping matrix, the exact
record it gives, and the refusals.

The learned design itself (network25, gain 20, 24,000 intervals: learns, loop stable) is pinned in
tests/paper/test_table_2.py, which runs it once.
"""

from __future__ import annotations

import numpy as np
import pytest

from sptoolbox.errors import ModelError
from sptoolbox.experiment import LearningSettings, network_band, run_network_output_learning, within_cluster_shaping
from sptoolbox.experiment._output import _prepare_network, _simulate
from sptoolbox.experiment._steps import design_quiet_exploration
from sptoolbox.learn import FullStateADP
from sptoolbox.models import load_model
from sptoolbox.reference import lqr


@pytest.fixture(scope="module")
def plant():
    return load_model("network25")


def test_shaping_keeps_cluster_moves_and_scales_within_cluster_ones(plant):
    net = plant.network
    M = np.asarray(net.M, dtype=float)
    W = within_cluster_shaping(net, 20.0)
    assert W.shape == (net.n_inputs, net.n_inputs)
    np.testing.assert_allclose(W, W.T, atol=1e-12)
    np.testing.assert_allclose(W @ M, M, atol=1e-12)  # a cluster-wide input is left as it is
    # An input that moves agents against their cluster mates (zero cluster sum) is 20 times stronger
    first = list(net.clusters[0])[:2]
    d = np.zeros(net.n_inputs)
    d[first[0]], d[first[1]] = 1.0, -1.0
    np.testing.assert_allclose(W @ d, 20.0 * d, atol=1e-12)
    np.testing.assert_allclose(within_cluster_shaping(net, 1.0), np.eye(net.n_inputs), atol=1e-12)


@pytest.mark.parametrize("gain", [0.5, -3, float("nan"), float("inf"), "big", True, None])
def test_a_gain_below_one_or_not_a_number_is_refused(plant, gain):
    with pytest.raises(ModelError, match="within_cluster_gain must be a"):
        within_cluster_shaping(plant.network, gain)


def test_a_plant_is_taken_for_its_network_and_anything_else_refused(plant):
    np.testing.assert_allclose(within_cluster_shaping(plant, 20.0), within_cluster_shaping(plant.network, 20.0))
    with pytest.raises(ModelError, match="needs a clustered network"):
        within_cluster_shaping(load_model("chow-kokotovic"), 20.0)


def test_run_network_output_learning_refuses_what_is_not_a_network():
    with pytest.raises(ModelError, match="needs a clustered network plant.*run_output_learning"):
        run_network_output_learning(load_model("chow-kokotovic-output"), "central")


@pytest.mark.parametrize(("key", "value"), [("intra_error", -1.0), ("inter_error", "x"), ("intra_error", float("nan"))])
def test_a_bad_coupling_error_is_named(plant, key, value):
    with pytest.raises(ModelError, match=f"{key} must be a"):
        run_network_output_learning(plant, "central", LearningSettings(n_intervals=100), **{key: value})


def test_a_bad_gain_is_refused_before_anything_is_simulated(plant):
    with pytest.raises(ModelError, match="within_cluster_gain must be a number >= 1; got 'abc'"):
        run_network_output_learning(plant, "full", LearningSettings(n_intervals=100), within_cluster_gain="abc")


def test_the_reduced_design_refuses_a_shaping(plant):
    with pytest.raises(ModelError, match="shapes the agent inputs of the full-order design"):
        run_network_output_learning(plant, "central", LearningSettings(n_intervals=100), within_cluster_gain=20)


def test_the_shaped_record_is_exact(plant):
    """The record's input is what the plant received, ``-K0_q q + W e(t)``, and the state follows (A, B) under it:
    the full-state learner on the true state of the shaped record gives the full LQR."""
    settings = LearningSettings(n_intervals=2000, seed=0)
    setup = _prepare_network("full")(plant, settings, {"within_cluster_gain": 20.0})
    p = setup.parts
    W = p["shaping"]
    band = network_band(plant, "full", unknowns=950, duration=20.0)  # the default band of the full design
    exploration = design_quiet_exploration(setup.n_explore, band, 950, settings)
    traj = _simulate(plant, setup, exploration, 2200, settings)
    expected = -(traj.x @ p["C"].T) @ setup.K0.T + exploration(traj.t) @ W.T
    np.testing.assert_allclose(traj.u, expected, rtol=1e-9, atol=1e-9)
    est = FullStateADP(Q=p["Q"], R=p["R"], K0=p["K0"], discard=2.0, interval=settings.interval).fit(traj)
    K = lqr(p["A"], p["B"], p["Q"], p["R"]).K
    assert np.linalg.norm(est.K_ - K) / np.linalg.norm(K) < 1e-3
