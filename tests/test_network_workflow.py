"""Clustered networks end to end (paper Sections 5-7.2): centralized, decentralized and full designs."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sptoolbox.cli import main
from sptoolbox.errors import AssumptionError, ModelError
from sptoolbox.experiment import LearningSettings, run_network_learning
from sptoolbox.models import NetworkDesign, NetworkPlant, load_model
from sptoolbox.models._network import ClusteredNetwork


@pytest.fixture(scope="module")
def network25():
    return load_model("network25")


def test_central_design_matches_aggregate_kbar(network25):
    # Target: centralized reduced gain within 3 % of the aggregate Kbar; full closed loop stable.
    run = run_network_learning(network25, "central")
    assert run.K_rel_gap < 0.03 and run.stable
    # 40 unknowns, vs 950 for the full-state design (docs/theory/algorithm-1.md#algorithm)
    assert run.learner.unknowns_ == 5 * 6 // 2 + 25


def test_decentral_design_close_to_the_best_block_diagonal_gain(network25):
    # The cluster learners see their own cluster's external coupling, which the decoupled idealization
    # Kbar^alpha = sqrt(10) drops; the learned gains sit close to the true best block-diagonal gain (CasADi).
    run = run_network_learning(network25, "decentral")
    d = run.to_dict()
    assert d["reference"]["structured"]["status"] == "Solve_Succeeded"
    assert d["reference"]["structured"]["K_rel"] < 0.03
    gains = np.array([g[0][0] for g in d["gains"]])
    assert np.all(np.abs(gains - np.sqrt(10)) / np.sqrt(10) < 0.1)
    assert run.stable and len(d["history"]) == 5


def test_decentral_gains_follow_each_clusters_self_coupling(network25):
    # docs/networks.md: cluster alpha's average obeys y' = -a_alpha y + u + coupling, a_alpha = -(T A U)_aa, so
    # its LQR gain is -a_alpha + sqrt(a_alpha^2 + q / r), not the decoupled sqrt(10) (the 5 % target's reference).
    from sptoolbox.reference import aggregate_slow_model

    As, Bs, _ = aggregate_slow_model(network25.network)
    a, b = -np.diag(As), np.diag(Bs)
    predicted = (-a + np.sqrt(a**2 + 10.0 * b**2)) / b
    run = run_network_learning(network25, "decentral")
    gains = np.array([g[0, 0] for g in run.learner.gains_])
    assert np.all(np.abs(gains - predicted) / predicted < 0.02), (gains, predicted)
    assert np.all(predicted < np.sqrt(10)) and np.max(np.abs(gains - np.sqrt(10)) / np.sqrt(10)) > 0.04


def test_decentral_on_decoupled_clusters_recovers_sqrt_10():
    # Paper Section 7.2, "ideal decoupled clusters": without external coupling Kbar^alpha = sqrt(10) = 3.1623.
    base = ClusteredNetwork.random([4, 5, 3], seed=2, shuffle=True)
    internal = np.array([e for e in base.edges if base.cluster_of[int(e[0])] == base.cluster_of[int(e[1])]])
    # One very weak link keeps the network connected without coupling the clusters' dynamics noticeably.
    a, b = base.clusters[0][0], base.clusters[1][0]
    c = base.clusters[2][0]
    edges = np.vstack([internal, [[a, b, 1e-9], [b, c, 1e-9]]])
    net = ClusteredNetwork(base.clusters, edges)
    plant = NetworkPlant(network=net, design=NetworkDesign.build(net, Q=10.0, R=1.0, K0=1.0), name="decoupled")
    run = run_network_learning(plant, "decentral", LearningSettings(n_intervals=500))
    gains = np.array([g[0, 0] for g in run.learner.gains_])
    assert np.all(np.abs(gains - np.sqrt(10)) / np.sqrt(10) < 1e-3), gains


def test_full_design_on_network25(network25):
    run = run_network_learning(network25, "full", LearningSettings(n_intervals=1900))
    assert run.learner.unknowns_ == 25 * 26 // 2 + 25 * 25  # 950
    assert run.K_rel_gap < 1e-3 and run.stable


def test_full_design_learns_from_the_noisy_record():
    # Sensor noise must reach the full-state learner (it reads x), and with the singular P of the default
    # Q_full = T'QT a little noise must not be mistaken for a destabilizing gain (P "indefinite" at -5e-8).
    net = ClusteredNetwork.random([3, 3], seed=1, shuffle=True)
    plant = NetworkPlant(network=net, design=NetworkDesign.build(net, Q=10.0, R=1.0, K0=1.0), name="small")
    clean = run_network_learning(plant, "full", LearningSettings(n_intervals=400))
    noisy = run_network_learning(plant, "full", LearningSettings(n_intervals=400, noise_std=1e-7))
    assert np.all(noisy.trajectory.x != clean.trajectory.x)
    assert noisy.learner.residual_ > 100 * clean.learner.residual_
    assert 10 * clean.K_rel_gap < noisy.K_rel_gap < 1e-3 and noisy.stable


def test_network_without_stabilizing_k0_is_refused():
    net = ClusteredNetwork.random([3, 3], seed=1)
    plant = NetworkPlant(network=net, design=NetworkDesign.build(net, Q=1.0, R=1.0), name="no-k0")
    with pytest.raises(AssumptionError, match="consensus mode"):
        run_network_learning(plant, "central")


def test_unknown_network_learner(network25):
    with pytest.raises(ModelError, match="learner must be one of full, central, decentral"):
        run_network_learning(network25, "slow")


def test_cli_reference_and_learn_on_network(capsys):
    assert main(["reference", "network25", "--json"]) == 0
    ref = json.loads(capsys.readouterr().out)
    # Paper Section 7.1: slow eigenvalues -0.128, -0.195, -0.196, -0.2638 plus zero (fitted network, see docs)
    lam = sorted(re for re, _ in ref["slow_eigenvalues"])
    np.testing.assert_allclose(lam, [-0.2638, -0.196, -0.195, -0.128, 0.0], atol=2e-4)
    assert {"eps", "K_central", "K_decentral"} <= set(ref)
    assert ref["J_convention"] == "expected over x0 ~ N(0, I) in the model file's coordinates x"
    np.testing.assert_allclose(np.ravel(ref["K_decentral"]), np.sqrt(10), rtol=1e-12)  # paper Section 7.2
    assert main(["learn", "network25", "--learner", "central", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert np.shape(d["K"]) == (5, 5) and d["certificate"]["stable"] is True and d["gap"]["K_rel"] < 0.03


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["learn", "network25", "--learner", "slow"], "learners full, central, decentral, output and output-full"),
        (["learn", "chow-kokotovic", "--learner", "central"], "needs a clustered_network plant"),
        (["learn", "network25", "--certify"], "--certify is available for SP plants"),
    ],
)
def test_cli_network_bad_input(capsys, argv, needle):
    assert main(argv) == 2
    assert needle in capsys.readouterr().err


def test_learn_certify_attaches_the_certificate(capsys):
    assert main(["learn", "chow-kokotovic", "--samples", "500", "--certify", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    cert = d["certificate"]
    for key in ("stable", "decay_rate", "eps_star", "eps_bar_lmi", "J_bound", "J_on_full", "solver", "status",
                "method"):
        assert key in cert
    assert cert["stable"] is True and "certify_s" in d["timings"]
